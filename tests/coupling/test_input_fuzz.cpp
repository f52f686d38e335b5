// Fuzzing the other inputs a user hands basalt: LAMMPS/LIGGGHTS dumps read by `basalt import`
// and sweep files read by `basalt sweep` (test_case_fuzz.cpp does case files).
//
//  * dumps: a shipped fixture (tests/data/coupling/fields_chute*.dump, atoms and contacts) and a
//    generated chute dump of three frames, truncated at many byte positions, with bytes
//    overwritten, lines deleted or duplicated, header items (timestep, atom count, box bounds)
//    and every column of an atom or contact line set to hostile values, header columns dropped,
//    added, swapped or consistently reordered, duplicate ids, frames reordered, empty files and
//    binary junk. Each variant goes through import_command (what `basalt import` calls) and
//    must either write profile.csv and summary.json without NaN or infinity, or throw an
//    exception whose message names the corrupted file. A reordering of columns that keeps each
//    value under its name must give the very same profile.
//  * sweeps: every key of the shipped sweep files (cases/sweeps/) set to hostile values, keys
//    removed, pairs of keys, axes with zero, one or a huge number of points, truncated and
//    byte-corrupted files. Each variant must be a CaseError naming the sweep file and key, or
//    be accepted; an accepted sweep is run on its first points and its table must hold no NaN.
//  * a sample of both through the `basalt` executable: exit status 0, 1 or 2, never a signal.
// A signal kills this test, which is the failure it looks for. BASALT_FUZZ_SCALE > 1 runs more
// random variants.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <new>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "basalt/coupling/case.hpp"
#include "basalt/coupling/import_fit_commands.hpp"
#include "basalt/coupling/lammps_dump.hpp"
#include "basalt/coupling/sweep_command.hpp"

using namespace basalt;
namespace fs = std::filesystem;
using coupling::CaseError;

namespace {

int scale() {
  const char* s = std::getenv("BASALT_FUZZ_SCALE");
  return s ? std::max(1, std::atoi(s)) : 1;
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

// A scratch directory on tmpfs when there is one (the import writes with fsync).
fs::path scratch(const std::string& what) {
  const fs::path root = fs::exists("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
  const fs::path d = root / ("basalt_" + what + "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// A token of the text that spells a non-finite number (what a formatter writes for NaN or inf).
bool non_finite_token(std::string t) {
  while (!t.empty() && (t[0] == '-' || t[0] == '+')) t.erase(0, 1);
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
  return t == "nan" || t == "inf" || t == "infinity" || t.starts_with("nan(");
}
std::string first_non_finite(const std::string& text) {
  std::string tok;
  for (char c : text + "\n") {
    if (std::string_view(",:;[]{}\"' \t\r\n=").find(c) != std::string_view::npos) {
      if (non_finite_token(tok)) return tok;
      tok.clear();
    } else {
      tok += c;
    }
  }
  return "";
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}
std::string join_lines(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}
std::vector<std::string> words(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> w;
  for (std::string t; in >> t;) w.push_back(t);
  return w;
}
std::string unwords(const std::vector<std::string>& w) {
  std::string s;
  for (const auto& t : w) s += (s.empty() ? "" : " ") + t;
  return s;
}

const std::vector<std::string> kHostileNumbers = {
    "nan", "-nan", "NaN", "inf", "-inf", "infinity", "1e308", "-1e308", "1e-308", "1e400", "0", "-0",
    "-1", "1e9", "9223372036854775807", "-9223372036854775808", "18446744073709551616", "abc", "1.0.0",
    "0x10", "1e", "--1", "1,5", "\xc3\xa9", "\"\""};
const std::vector<std::string> kHostileCounts = {
    "0", "1", "-1", "-0", "abc", "1e3", "2.5", "99999999999", "4294967297", "18446744073709551615",
    "18446744073709551616", "nan", "inf", "", "3 4"};

// ---- dumps -------------------------------------------------------------------------------------

std::string fmt_line(int id, int type, double x, double y, double z, double vx, double vy, double vz,
                     double r) {
  const double mass = 2500.0 * 4.0 / 3.0 * 3.141592653589793 * r * r * r;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%d %d %.6g %.6g %.6g %.6g %.6g %.6g %.6g %.6g", id, type, x, y, z, vx, vy,
                vz, r, mass);
  return buf;
}

// A chute dump of three frames: a lattice of base particles (type 2) and a sheared layer of
// flow particles (type 1), columns as basalt's and LIGGGHTS's dumps write them plus mass; and
// its contact dump (every flow particle against the one below it, the lowest against the base).
std::pair<std::string, std::string> generated_chute() {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-1e-4, 1e-4);
  const double d = 0.005, Lx = 0.03, Ly = 0.015;
  std::string atoms, contacts;
  for (int frame = 0; frame < 3; ++frame) {
    const long long ts = 10000 + 1000 * frame;
    std::vector<std::string> lines, clines;
    int id = 0;
    std::vector<int> column_below(18, 0);
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 3; ++j) {
        const int k = i * 3 + j;
        lines.push_back(fmt_line(++id, 2, (i + 0.5) * d, (j + 0.5) * d, -0.5 * d, 0, 0, 0, 0.5 * d));
        column_below[k] = id;
      }
    for (int layer = 0; layer < 4; ++layer)
      for (int k = 0; k < 18; ++k) {
        const int i = k / 3, j = k % 3;
        const double z = (layer + 0.5) * d * 0.95 + jitter(rng), u = 0.05 + 0.1 * layer;
        lines.push_back(fmt_line(++id, 1, (i + 0.5) * d + jitter(rng), (j + 0.5) * d + jitter(rng), z,
                                 u + jitter(rng), jitter(rng), jitter(rng), 0.5 * d * (1 + 40 * jitter(rng))));
        clines.push_back(std::to_string(id) + " " + std::to_string(column_below[k]) + " " +
                         std::to_string(1e-4 * (1 + layer)) + " 0 " + std::to_string(2e-3 * (4 - layer)));
        column_below[k] = id;
      }
    atoms += "ITEM: TIMESTEP\n" + std::to_string(ts) + "\nITEM: NUMBER OF ATOMS\n" +
             std::to_string(lines.size()) + "\nITEM: BOX BOUNDS pp pp fm\n0 " + std::to_string(Lx) + "\n0 " +
             std::to_string(Ly) + "\n" + std::to_string(-d) + " " + std::to_string(6 * d) +
             "\nITEM: ATOMS id type x y z vx vy vz radius mass\n" + join_lines(lines);
    contacts += "ITEM: TIMESTEP\n" + std::to_string(ts) + "\nITEM: NUMBER OF ENTRIES\n" +
                std::to_string(clines.size()) + "\nITEM: BOX BOUNDS pp pp fm\n0 " + std::to_string(Lx) +
                "\n0 " + std::to_string(Ly) + "\n" + std::to_string(-d) + " " + std::to_string(6 * d) +
                "\nITEM: ENTRIES id1 id2 fx fy fz\n" + join_lines(clines);
  }
  return {atoms, contacts};
}

struct DumpCorpus {
  std::string name;  // also the stem of the variant files
  std::string atoms, contacts;
  coupling::ImportSettings settings;
};

std::vector<DumpCorpus> dump_corpora() {
  const fs::path data = fs::path(BASALT_SOURCE_DIR) / "tests/data/coupling";
  DumpCorpus shipped{"chute", read(data / "fields_chute.dump"), read(data / "fields_chute_contacts.dump"), {}};
  shipped.settings.flow_types = {1};
  shipped.settings.base_types = {2};
  auto [a, c] = generated_chute();
  DumpCorpus generated{"gen", a, c, {}};
  generated.settings.base_types = {2};
  return {shipped, generated};
}

struct DumpTally {
  long variants = 0, accepted = 0, refused = 0, equal_reorders = 0;
};

// What a variant is: the atom text, the contact text (empty: no contact dump) and a label.
struct DumpVariant {
  std::string atoms, contacts, what;
  bool corrupt_contacts = false;  // the contact dump is the corrupted file
};

class DumpFuzz {
 public:
  explicit DumpFuzz(const DumpCorpus& c) : c_(c), dir_(scratch("dumpfuzz_" + c.name)) {}
  ~DumpFuzz() { fs::remove_all(dir_); }

  // Runs one variant through import_command; returns the profile.csv written ("" if refused).
  std::string run(const DumpVariant& v, DumpTally& t) {
    ++t.variants;
    const std::string stem = c_.name + "_v" + std::to_string(t.variants);
    const fs::path a = dir_ / (stem + ".dump"), cf = dir_ / (stem + "_contacts.dump"), out = dir_ / stem;
    write(a, v.atoms);
    coupling::ImportRequest r;
    r.atom_dumps = {a};
    if (!v.contacts.empty()) {
      write(cf, v.contacts);
      r.contact_dumps = {cf};
    }
    r.settings = c_.settings;
    r.theta_deg = 25.0;  // the velocity-profile fits run too
    r.plot = false;
    fs::create_directories(out);
    const std::string corrupted = (v.corrupt_contacts ? cf : a).filename().string();
    std::string failure, profile;
    {
      // The import reports on stdout and stderr; keep the test's log readable.
      std::ostringstream sink;
      auto* cout = std::cout.rdbuf(sink.rdbuf());
      auto* cerr = std::cerr.rdbuf(sink.rdbuf());
      try {
        coupling::import_command(r, out);
        profile = check_outputs(out, v.what);
        ++t.accepted;
      } catch (const std::bad_alloc&) {
        failure = "std::bad_alloc (a count or size taken on trust)";
      } catch (const std::invalid_argument& e) {
        failure = refusal(e.what(), corrupted, t);
      } catch (const std::domain_error& e) {
        failure = refusal(e.what(), corrupted, t);
      } catch (const std::logic_error& e) {
        failure = std::string("logic_error (a bug, not a diagnosis): ") + e.what();
      } catch (const std::runtime_error& e) {
        failure = refusal(e.what(), corrupted, t);
      }
      std::cout.rdbuf(cout);
      std::cerr.rdbuf(cerr);
    }
    EXPECT_EQ(failure, "") << c_.name << ": " << v.what;
    fs::remove_all(out);
    fs::remove(a);
    fs::remove(cf);
    return profile;
  }

  const DumpCorpus& corpus() const { return c_; }
  const fs::path& dir() const { return dir_; }

 private:
  static std::string refusal(const std::string& msg, const std::string& file, DumpTally& t) {
    ++t.refused;
    if (msg.find(file) == std::string::npos) return "refusal does not name " + file + ": " + msg;
    return "";
  }

  // profile.csv and summary.json: no non-finite token; z, phi and (where there is mass) u in
  // every row (an empty field is how the CSV writer shows NaN: T of a slab with one particle,
  // mu where P = 0 and standard errors may be undefined, those may not); the summary's measured
  // scales and layer values present (JSON null is NaN).
  static std::string check_outputs(const fs::path& out, const std::string& what) {
    const std::string csv = read(out / "profile.csv"), json = read(out / "summary.json");
    EXPECT_FALSE(csv.empty()) << what;
    EXPECT_FALSE(json.empty()) << what;
    EXPECT_EQ(first_non_finite(csv), "") << what << ": profile.csv";
    EXPECT_EQ(first_non_finite(json), "") << what << ": summary.json";
    std::vector<std::string> header;
    for (const auto& line : split_lines(csv)) {
      if (line.empty() || line[0] == '#') continue;
      std::vector<std::string> f;
      std::stringstream s(line);
      for (std::string x; std::getline(s, x, ',');) f.push_back(x);
      if (line.size() && line.back() == ',') f.push_back("");
      if (header.empty()) {
        header = f;
        continue;
      }
      EXPECT_EQ(f.size(), header.size()) << what << ": " << line;
      for (std::size_t k = 0; k < std::min(f.size(), header.size()); ++k) {
        const bool defined = header[k] == "z_over_d" || header[k] == "phi" ||
                             (header[k] == "u" && f.size() > 1 && f[1] != "0");
        if (defined) {
          EXPECT_FALSE(f[k].empty()) << what << ": profile.csv column " << header[k] << " is NaN: " << line;
        }
      }
    }
    for (const char* key : {"d", "rho_p", "z_base", "h_over_d", "mass_flux", "u_layer"}) {
      const std::string quoted = std::string("\"") + key + "\": ";
      const auto at = json.find(quoted);
      EXPECT_NE(at, std::string::npos) << what << ": summary.json lacks " << key;
      if (at != std::string::npos) {
        EXPECT_NE(json.compare(at + quoted.size(), 4, "null"), 0) << what << ": summary.json " << key << " is NaN";
      }
    }
    return csv;
  }

  DumpCorpus c_;
  fs::path dir_;
};

}  // namespace

namespace {

// Indices of the lines that follow an ITEM line starting with `item`.
std::vector<std::size_t> after_item(const std::vector<std::string>& lines, const std::string& item) {
  std::vector<std::size_t> at;
  for (std::size_t i = 0; i + 1 < lines.size(); ++i)
    if (lines[i].starts_with(item)) at.push_back(i + 1);
  return at;
}

// Lines of data (atoms or entries): those after the columns header up to the next ITEM.
std::vector<std::size_t> data_lines(const std::vector<std::string>& lines) {
  std::vector<std::size_t> at;
  bool in = false;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].starts_with("ITEM:")) in = lines[i].starts_with("ITEM: ATOMS") || lines[i].starts_with("ITEM: ENTRIES");
    else if (in) at.push_back(i);
  }
  return at;
}

// The variants of one dump text (atoms or contacts): what each is, and its text.
std::vector<std::pair<std::string, std::string>> dump_variants(const std::string& text, std::mt19937_64& rng) {
  std::vector<std::pair<std::string, std::string>> v;
  const auto lines = split_lines(text);
  const std::size_t step = std::max<std::size_t>(1, text.size() / (120 * scale()));
  // truncation: at evenly spread bytes, and at and inside every line
  for (std::size_t cut = 0; cut < text.size(); cut += step)
    v.emplace_back("truncated at byte " + std::to_string(cut), text.substr(0, cut));
  {
    std::size_t pos = 0;
    for (std::size_t i = 0; i < lines.size(); ++i) {
      v.emplace_back("truncated before line " + std::to_string(i + 1), text.substr(0, pos));
      v.emplace_back("truncated inside line " + std::to_string(i + 1), text.substr(0, pos + lines[i].size() / 2 + 1));
      pos += lines[i].size() + 1;
    }
  }
  // deleted and duplicated lines
  for (std::size_t i = 0; i < lines.size(); ++i) {
    auto del = lines, dup = lines;
    del.erase(del.begin() + static_cast<std::ptrdiff_t>(i));
    dup.insert(dup.begin() + static_cast<std::ptrdiff_t>(i), lines[i]);
    v.emplace_back("line " + std::to_string(i + 1) + " deleted", join_lines(del));
    v.emplace_back("line " + std::to_string(i + 1) + " duplicated", join_lines(dup));
  }
  // bytes overwritten with random ones, and single bits flipped
  std::uniform_int_distribution<std::size_t> pos(0, text.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255), bit(0, 7), nbytes(1, 4);
  for (int i = 0; i < 150 * scale(); ++i) {
    std::string bad = text;
    const int k = nbytes(rng);
    for (int j = 0; j < k; ++j) bad[pos(rng)] = static_cast<char>(byte(rng));
    v.emplace_back(std::to_string(k) + " random bytes (variant " + std::to_string(i) + ")", bad);
  }
  for (int i = 0; i < 60 * scale(); ++i) {
    std::string bad = text;
    bad[pos(rng)] ^= static_cast<char>(1 << bit(rng));
    v.emplace_back("a flipped bit (variant " + std::to_string(i) + ")", bad);
  }
  // header items: timestep, count, box bounds (in the first and the last frame)
  auto replace_line = [&](std::size_t at, const std::string& by, const std::string& what) {
    auto l = lines;
    l[at] = by;
    v.emplace_back(what + ": line " + std::to_string(at + 1) + " = '" + by + "'", join_lines(l));
  };
  for (const char* item : {"ITEM: TIMESTEP", "ITEM: NUMBER OF"}) {
    const auto at = after_item(lines, item);
    for (std::size_t a : {at.front(), at.back()})
      for (const auto& h : kHostileCounts) replace_line(a, h, item);
  }
  for (std::size_t b : {after_item(lines, "ITEM: BOX BOUNDS").front(), after_item(lines, "ITEM: BOX BOUNDS").back()})
    for (std::size_t axis = 0; axis < 3; ++axis) {
      const auto lh = words(lines[b + axis]);
      for (const std::string& bad : {lh[1] + " " + lh[0], lh[0] + " " + lh[0], std::string("nan 1"), std::string("0 inf"),
                                     std::string("-1e308 1e308"), std::string("-1e300 1e300"), std::string("1"),
                                     std::string("0 1 2"), std::string("")})
        replace_line(b + axis, bad, "box bounds");
    }
  // every column of the first data line, and of a random one, set to hostile values
  const auto data = data_lines(lines);
  std::uniform_int_distribution<std::size_t> pick(0, data.size() - 1);
  for (std::size_t at : {data.front(), data[pick(rng)]}) {
    const auto w = words(lines[at]);
    for (std::size_t c = 0; c < w.size(); ++c)
      for (const auto& h : kHostileNumbers) {
        auto x = w;
        x[c] = h;
        replace_line(at, unwords(x), "hostile value in column " + std::to_string(c + 1));
      }
  }
  // the columns header: a name dropped, one added, two swapped (the data unchanged)
  const std::size_t hdr = after_item(lines, "ITEM: BOX BOUNDS").front() + 3;
  const auto names = words(lines[hdr]);
  for (std::size_t c = 2; c < names.size(); ++c) {
    auto drop = names, swap = names;
    drop.erase(drop.begin() + static_cast<std::ptrdiff_t>(c));
    replace_line(hdr, unwords(drop), "column dropped");
    if (c + 1 < names.size()) {
      std::swap(swap[c], swap[c + 1]);
      replace_line(hdr, unwords(swap), "columns swapped");
    }
  }
  replace_line(hdr, lines[hdr] + " extra", "column added");
  replace_line(hdr, "ITEM: ATOMS", "no columns");
  // specials
  v.emplace_back("empty file", "");
  v.emplace_back("blank lines", "\n\n  \n\t\n");
  v.emplace_back("only an item", "ITEM: TIMESTEP\n");
  v.emplace_back("no newline at the end", text.substr(0, text.size() - 1));
  v.emplace_back("CRLF line ends", [&] {
    std::string r;
    for (const auto& l : lines) r += l + "\r\n";
    return r;
  }());
  for (int i = 0; i < 10 * scale(); ++i) {
    std::uniform_int_distribution<std::size_t> len(1, 3000);
    std::string junk(len(rng), '\0');
    for (auto& ch : junk) ch = static_cast<char>(byte(rng));
    v.emplace_back("binary junk (variant " + std::to_string(i) + ")", junk);
    v.emplace_back("binary junk after the dump (variant " + std::to_string(i) + ")", text + junk);
  }
  return v;
}

// Variants that need to know what the dump means: frames reordered or repeated, a frame of
// zero atoms, duplicate ids, every particle of the base type, consistent column orders.
std::vector<std::pair<std::string, std::string>> frame_variants(const std::string& text) {
  std::vector<std::pair<std::string, std::string>> v;
  std::vector<std::string> frames;
  for (std::size_t at = 0; at != std::string::npos;) {
    const std::size_t next = text.find("ITEM: TIMESTEP", at + 1);
    frames.push_back(text.substr(at, next == std::string::npos ? std::string::npos : next - at));
    at = next;
  }
  std::string reversed;
  for (auto it = frames.rbegin(); it != frames.rend(); ++it) reversed += *it;
  v.emplace_back("frames in reverse order", reversed);
  v.emplace_back("every frame twice", text + text);
  v.emplace_back("first frame repeated at the end", text + frames.front());
  {  // the first frame with zero atoms
    auto l = split_lines(frames.front());
    l[after_item(l, "ITEM: NUMBER OF").front()] = "0";
    const auto d = data_lines(l);
    l.erase(l.begin() + static_cast<std::ptrdiff_t>(d.front()), l.end());
    v.emplace_back("first frame with zero atoms", join_lines(l) + text.substr(frames.front().size()));
    v.emplace_back("only a frame with zero atoms", join_lines(l));
  }
  {  // the same timestep in every frame
    auto l = split_lines(text);
    for (std::size_t a : after_item(l, "ITEM: TIMESTEP")) l[a] = "5";
    v.emplace_back("every frame at timestep 5", join_lines(l));
  }
  auto l = split_lines(text);
  const auto d = data_lines(l);
  {  // the second atom takes the first one's id
    auto x = l;
    auto w = words(x[d[1]]);
    const std::size_t cid = [&] {
      const auto names = words(l[d.front() - 1]);
      return static_cast<std::size_t>(std::find(names.begin(), names.end(), "id") - names.begin() - 2);
    }();
    if (cid < w.size()) {
      w[cid] = words(x[d[0]])[cid];
      x[d[1]] = unwords(w);
      v.emplace_back("duplicate atom id", join_lines(x));
    }
  }
  return v;
}

// The same dump with its columns in another order (each value kept under its name).
std::string permuted_columns(const std::string& text, std::mt19937_64& rng) {
  auto l = split_lines(text);
  std::vector<std::size_t> perm;
  for (std::size_t i = 0; i < l.size(); ++i) {
    if (l[i].starts_with("ITEM: ATOMS") || l[i].starts_with("ITEM: ENTRIES")) {
      auto w = words(l[i]);
      const std::vector<std::string> head(w.begin(), w.begin() + 2), names(w.begin() + 2, w.end());
      if (perm.empty()) {
        perm.resize(names.size());
        for (std::size_t k = 0; k < perm.size(); ++k) perm[k] = k;
        std::shuffle(perm.begin(), perm.end(), rng);
      }
      std::vector<std::string> out = head;
      for (auto k : perm) out.push_back(names[k]);
      l[i] = unwords(out);
    }
  }
  for (std::size_t i : data_lines(l)) {
    const auto w = words(l[i]);
    std::vector<std::string> out;
    for (auto k : perm) out.push_back(w[k]);
    l[i] = unwords(out);
  }
  return join_lines(l);
}

}  // namespace

TEST(InputFuzz, CorruptedDumpsAreRefusedWithTheFileOrImportedWithoutNaN) {
  const auto t0 = std::chrono::steady_clock::now();
  DumpTally total;
  std::mt19937_64 rng(2027);
  for (const DumpCorpus& c : dump_corpora()) {
    DumpFuzz fuzz(c);
    DumpTally t;
    const std::string baseline = fuzz.run({c.atoms, c.contacts, "baseline"}, t);
    ASSERT_FALSE(baseline.empty()) << c.name << ": the uncorrupted dumps must import";
    ASSERT_EQ(t.accepted, 1);
    for (const auto& [what, text] : dump_variants(c.atoms, rng)) fuzz.run({text, c.contacts, "atoms " + what}, t);
    for (const auto& [what, text] : frame_variants(c.atoms)) fuzz.run({text, c.contacts, "atoms " + what}, t);
    for (const auto& [what, text] : frame_variants(c.atoms)) fuzz.run({text, "", "atoms only, " + what}, t);
    for (const auto& [what, text] : dump_variants(c.contacts, rng))
      fuzz.run({c.atoms, text, "contacts " + what, true}, t);
    // Columns in another order, values under their names: the very same profile.
    for (int i = 0; i < 5; ++i) {
      const std::string p = fuzz.run({permuted_columns(c.atoms, rng), permuted_columns(c.contacts, rng),
                                      "columns reordered " + std::to_string(i)}, t);
      EXPECT_EQ(p.substr(p.find("z_over_d")), baseline.substr(baseline.find("z_over_d"))) << c.name;
      t.equal_reorders += p.substr(p.find("z_over_d")) == baseline.substr(baseline.find("z_over_d"));
    }
    std::printf("dumps %-6s %ld variants, %ld accepted, %ld refused\n", c.name.c_str(), t.variants, t.accepted,
                t.refused);
    EXPECT_GT(t.refused, 0);
    EXPECT_EQ(t.variants, t.accepted + t.refused);
    total.variants += t.variants, total.accepted += t.accepted, total.refused += t.refused;
    total.equal_reorders += t.equal_reorders;
  }
  std::printf("dumps: %ld variants, %ld accepted, %ld refused (%ld column reorders identical) in %.1f s\n",
              total.variants, total.accepted, total.refused, total.equal_reorders,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  EXPECT_GE(total.variants, 2000);
  EXPECT_EQ(total.equal_reorders, 10);
}

// ---- sweep files -------------------------------------------------------------------------------
namespace {

const std::vector<std::string> kShippedSweeps = {"cases/sweeps/hstop_local.toml", "cases/sweeps/main_grid.toml"};

// The hostile values of test_case_fuzz.cpp, as TOML.
const std::vector<std::string> kHostile = {
    "nan", "inf", "-inf", "1e308", "-1e308", "1e-308", "0", "-1", "-0.0", "0.5", "3", "1e9",
    "\"\"", "\"x\"", "\"\xc3\xa9\xe2\x88\x9e\"", "true", "[]", "[[1, 2], [3]]", "[1.0, \"a\"]",
    "{ a = 1 }", "9223372036854775807", "-9223372036854775808"};

toml::node* node_at(toml::table& root, const std::string& path) {
  toml::node* n = &root;
  std::size_t at = 0;
  while (n && at <= path.size()) {
    const std::size_t dot = path.find('.', at);
    std::string part = path.substr(at, dot == std::string::npos ? std::string::npos : dot - at);
    at = dot == std::string::npos ? path.size() + 1 : dot + 1;
    std::size_t index = std::string::npos;
    if (const auto b = part.find('['); b != std::string::npos) {
      index = std::stoul(part.substr(b + 1));
      part = part.substr(0, b);
    }
    n = n->is_table() ? n->as_table()->get(part) : nullptr;
    if (n && index != std::string::npos) n = n->is_array() ? n->as_array()->get(index) : nullptr;
  }
  return n;
}

// Every key of the sweep file (axis[i].key for the axes' keys, key[k] for array elements).
std::vector<std::string> sweep_keys(const toml::table& root, bool elements) {
  std::vector<std::string> keys;
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (const auto* arr = v.as_array(); arr && key == "axis") {
      for (std::size_t i = 0; i < arr->size(); ++i)
        for (const auto& [ak, av] : *(*arr)[i].as_table()) {
          const std::string sub = "axis[" + std::to_string(i) + "]." + std::string(ak.str());
          keys.push_back(sub);
          if (elements && av.is_array() && !av.as_array()->empty()) {
            keys.push_back(sub + "[0]");
            keys.push_back(sub + "[" + std::to_string(av.as_array()->size() - 1) + "]");
          }
        }
    } else {
      keys.push_back(key);
    }
  }
  return keys;
}

constexpr const char* kInt64Min = "-9223372036854775808";
constexpr const char* kInt64MinSentinel = "-4242424242424242424";

// The sweep text with `key` set to the TOML value `value` ("" removes it); the case path made
// absolute when `absolute_case` (a copy written elsewhere).
std::string with_value(const std::string& text, const std::string& source,
                       const std::vector<std::pair<std::string, std::string>>& changes, bool absolute_case = false) {
  toml::table root = toml::parse(text, source);
  for (const auto& [key, value] : changes) {
    const auto dot = key.rfind('.');
    std::string parent = dot == std::string::npos ? "" : key.substr(0, dot), leaf = key.substr(dot + 1);
    std::size_t index = std::string::npos;
    if (const auto b = leaf.find('['); b != std::string::npos) {
      index = std::stoul(leaf.substr(b + 1));
      leaf = leaf.substr(0, b);
    }
    toml::node* p = parent.empty() ? &root : node_at(root, parent);
    if (!p || !p->is_table()) continue;
    toml::table& t = *p->as_table();
    if (value.empty() && index == std::string::npos) {
      t.erase(leaf);
      continue;
    }
    // toml++'s printer negates integers to count their digits, undefined for INT64_MIN: that
    // one value goes in as a sentinel and is put back as text after printing.
    const bool int64_min = value == kInt64Min;
    toml::table parsed = toml::parse("v = " + (int64_min ? std::string(kInt64MinSentinel) : value));
    parsed.get("v")->visit([&](auto&& v) {
      if (index == std::string::npos) t.insert_or_assign(leaf, v);
      else if (auto* arr = t.get(leaf) ? t.get(leaf)->as_array() : nullptr; arr && index < arr->size())
        arr->replace(arr->cbegin() + static_cast<std::ptrdiff_t>(index), v);
    });
  }
  if (absolute_case)
    if (auto* c = root.get("case"); c && c->is_string())
      root.insert_or_assign("case", (fs::path(source).parent_path() / c->as_string()->get()).lexically_normal().string());
  std::ostringstream s;
  s << root << "\n";
  std::string out = s.str();
  for (std::size_t at; (at = out.find(kInt64MinSentinel)) != std::string::npos;)
    out.replace(at, std::string_view(kInt64MinSentinel).size(), kInt64Min);
  return out;
}

struct SweepTally {
  long variants = 0, refused = 0, accepted = 0, runs = 0, points = 0;
};

class SweepFuzz {
 public:
  // One variant: refused with the sweep file, key and problem named, or accepted and run on its
  // first points (two along the first axis, the first of every other) to a table without NaN.
  void one(const std::string& text, const std::string& source, const std::string& what, SweepTally& t) {
    ++t.variants;
    coupling::SweepSpec s;
    try {
      s = coupling::parse_sweep(text, source);
    } catch (const CaseError& e) {
      ++t.refused;
      EXPECT_EQ(e.file(), source) << what << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find(fs::path(source).filename().string()), std::string::npos) << what;
      EXPECT_FALSE(e.problem().empty()) << what;
      if (!e.problem().starts_with("TOML syntax error")) {
        EXPECT_FALSE(e.key().empty()) << what << ": " << e.what();
        EXPECT_FALSE(e.value().empty()) << what << ": " << e.what();
        EXPECT_GT(e.line(), 0) << what << ": " << e.what();  // a missing key: the line of its table
      }
      return;
    } catch (const std::exception& e) {
      ADD_FAILURE() << what << ": not a CaseError: " << e.what();
      return;
    }
    ++t.accepted;
    EXPECT_FALSE(s.axes.empty()) << what;
    std::size_t solves = s.models.size();
    for (const auto& a : s.axes) {
      EXPECT_FALSE(a.values.empty()) << what;
      for (double v : a.values) EXPECT_TRUE(std::isfinite(v)) << what << ": axis " << a.name;
      solves *= a.values.size();
    }
    EXPECT_LE(solves, coupling::kMaxSweepSolves) << what;
    // The first points only, one thread: the test stays fast, and equal specs run once.
    s.threads = 1;
    for (std::size_t k = 0; k < s.axes.size(); ++k) s.axes[k].values.resize(std::min<std::size_t>(s.axes[k].values.size(), k == 0 ? 2 : 1));
    std::string key = s.source;
    for (const auto& m : s.models) key += " " + m;
    for (const auto& a : s.axes) key += fmt_axis(a);
    if (!seen_.insert(key).second) return;
    ++t.runs;
    const coupling::SweepRows rows = coupling::run_sweep(s);
    t.points += static_cast<long>(rows.size());
    coupling::SweepTally tally;
    const std::string csv = coupling::sweep_table_csv(s, rows, &tally);
    EXPECT_EQ(first_non_finite(csv), "") << what << ":\n" << csv;
    EXPECT_EQ(tally.converged + tally.no_steady_flow + tally.failed, rows.size()) << what;
    for (const auto& r : rows) {
      if (r.point.status == continuum::SweepPoint::Status::converged) {
        const auto& m = r.point.result.summary;
        for (double x : {m.h, m.u_b, m.u_s, m.u_mean})
          EXPECT_TRUE(std::isfinite(x)) << what << ": model " << r.model << " converged to NaN";
      } else {
        EXPECT_FALSE(r.point.message.empty()) << what << ": model " << r.model << " without a diagnosis";
      }
    }
  }

 private:
  static std::string fmt_axis(const coupling::SweepAxis& a) {
    std::string s = " " + a.name;
    for (double v : a.values) s += " " + std::to_string(v);
    return s;
  }
  std::set<std::string> seen_;
};

}  // namespace

TEST(InputFuzz, HostileSweepFilesAreRefusedWithFileAndKeyOrRun) {
  const auto t0 = std::chrono::steady_clock::now();
  SweepTally t;
  SweepFuzz fuzz;
  std::mt19937_64 rng(99);
  for (const std::string& rel : kShippedSweeps) {
    const std::string source = std::string(BASALT_SOURCE_DIR) + "/" + rel;
    const std::string text = read(source);
    ASSERT_FALSE(text.empty()) << rel;
    const long accepted_before = t.accepted;
    fuzz.one(text, source, rel, t);
    ASSERT_EQ(t.accepted, accepted_before + 1) << rel << " must be accepted";
    const toml::table root = toml::parse(text, source);
    const auto keys = sweep_keys(root, true);
    // every key and end element set to every hostile value, and removed
    for (const auto& key : keys) {
      for (const auto& h : kHostile) fuzz.one(with_value(text, source, {{key, h}}), source, rel + ": " + key + " = " + h, t);
      if (key.find('[', key.find(']') + 1) == std::string::npos)
        fuzz.one(with_value(text, source, {{key, ""}}), source, rel + ": " + key + " removed", t);
    }
    // keys the file does not have
    for (const auto& h : kHostile) {
      fuzz.one(with_value(text, source, {{"threads", h}}), source, rel + ": threads = " + h, t);
      fuzz.one(with_value(text, source, {{"unknown", h}}), source, rel + ": unknown = " + h, t);
      fuzz.one(with_value(text, source, {{"axis[0].step", h}}), source, rel + ": axis[0].step = " + h, t);
    }
    // axes of zero, one, many and too many points; ranges reversed, empty or NaN
    for (const char* count : {"0", "1", "2", "100000", "100001", "1000000000"})
      fuzz.one(with_value(text, source, {{"axis[0].values", ""}, {"axis[0].start", "0.4"}, {"axis[0].stop", "0.6"},
                                         {"axis[0].count", count}}),
               source, rel + ": axis[0] of " + count + " points", t);
    for (const std::string range : {"0.6, 0.4", "0.5, 0.5", "nan, 0.5", "0.5, nan", "-inf, inf", "0.4, 1e308"}) {
      const auto comma = range.find(',');
      fuzz.one(with_value(text, source, {{"axis[0].values", ""}, {"axis[0].start", range.substr(0, comma)},
                                         {"axis[0].stop", range.substr(comma + 2)}, {"axis[0].count", "5"}}),
               source, rel + ": axis[0] from " + range, t);
    }
    fuzz.one(with_value(text, source, {{"axis[0].start", "0.5"}}), source, rel + ": values and start", t);
    fuzz.one(with_value(text, source, {{"axis[1].parameter", "\"" + root["axis"][0]["parameter"].value_or(std::string()) + "\""}}),
             source, rel + ": two axes of one parameter", t);
    fuzz.one(with_value(text, source, {{"axis[1].parameter", "\"H_over_d\""}, {"axis[0].parameter", "\"hold_up_over_d\""}}),
             source, rel + ": H_over_d and hold_up_over_d", t);
    for (const char* models : {"[\"column\", \"foo\"]", "[\"local\", \"local\"]", "[\"LOCAL\"]", "[\"nonlocal\"]",
                                      "[\"column\", \"local\", \"local_basal\", \"nonlocal\"]", "\"local\""})
      fuzz.one(with_value(text, source, {{"models", models}}), source, rel + ": models = " + models, t);
    for (const std::string p : {"R_a", "theta_deg", "hold_up_over_d", "H_over_d", "e_n", "mu_p", "e_n_base", "phi"})
      for (const char* v : {"[1e-9]", "[0.99999]", "[10.0]", "[1e5]"})
        fuzz.one(with_value(text, source, {{"axis[0].parameter", "\"" + p + "\""}, {"axis[0].values", v},
                                           {"axis[0].start", ""}, {"axis[0].stop", ""}, {"axis[0].count", ""}}),
                 source, rel + ": axis[0] " + p + " = " + v, t);
    // pairs of keys
    const auto plain = sweep_keys(root, false);
    std::uniform_int_distribution<std::size_t> pk(0, plain.size() - 1), pv(0, kHostile.size() - 1);
    for (int i = 0; i < 150 * scale(); ++i) {
      const std::string a = plain[pk(rng)], va = kHostile[pv(rng)], b = plain[pk(rng)], vb = kHostile[pv(rng)];
      fuzz.one(with_value(text, source, {{a, va}, {b, vb}}), source, rel + ": " + a + " = " + va + ", " + b + " = " + vb, t);
    }
    // truncated at every 3rd byte, and bytes replaced by random ones
    for (std::size_t cut = 0; cut < text.size(); cut += 3)
      fuzz.one(text.substr(0, cut), source, rel + " truncated at " + std::to_string(cut), t);
    std::uniform_int_distribution<std::size_t> pos(0, text.size() - 1);
    std::uniform_int_distribution<int> byte(0, 255);
    for (int i = 0; i < 200 * scale(); ++i) {
      std::string bad = text;
      for (int k = 0; k < 3; ++k) bad[pos(rng)] = static_cast<char>(byte(rng));
      fuzz.one(bad, source, rel + " with 3 corrupted bytes (variant " + std::to_string(i) + ")", t);
    }
  }
  std::printf("sweeps: %ld variants, %ld refused, %ld accepted (%ld distinct first-point runs, %ld points) in %.1f s\n",
              t.variants, t.refused, t.accepted, t.runs, t.points,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  EXPECT_GE(t.variants, 1000);
  EXPECT_GT(t.refused, 0);
  EXPECT_GT(t.accepted, static_cast<long>(kShippedSweeps.size()));
}

// ---- the executable ----------------------------------------------------------------------------
namespace {

struct Exit {
  bool signalled = false;
  int code = -1;
  std::string err;
};

Exit run_basalt(const std::string& args, const fs::path& dir) {
  const fs::path err = dir / "stderr.txt";
  const std::string cmd = std::string(BASALT_EXE) + " " + args + " > /dev/null 2> " + err.string();
  const int status = std::system(cmd.c_str());
  Exit e;
  e.signalled = status == -1 || !WIFEXITED(status);
  e.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  e.err = read(err);
  return e;
}

// Exit status 0, 1 (failure) or 2 (bad input), never a signal (the shell reports a child's
// signal as 128 + n); a non-zero status names the file on stderr.
void expect_clean_exit(const Exit& e, const std::string& file, const std::string& what) {
  EXPECT_FALSE(e.signalled) << what;
  EXPECT_TRUE(e.code == 0 || e.code == 1 || e.code == 2) << what << ": exit " << e.code << "\n" << e.err;
  if (e.code != 0) {
    EXPECT_NE(e.err.find(file), std::string::npos) << what << ": " << e.err;
  }
}

}  // namespace

TEST(InputFuzz, TheExecutableExitsWithAStatusAndNamesTheFile) {
  const fs::path dir = scratch("exefuzz");
  std::mt19937_64 rng(5);
  long runs = 0, failures = 0;
  for (const DumpCorpus& c : dump_corpora()) {
    const fs::path contacts = dir / (c.name + "_contacts.dump");
    write(contacts, c.contacts);
    auto variants = dump_variants(c.atoms, rng);
    std::shuffle(variants.begin(), variants.end(), rng);
    variants.resize(20);
    variants.insert(variants.begin(), {"baseline", c.atoms});
    for (const auto& [what, text] : variants) {
      const fs::path f = dir / (c.name + "_exe" + std::to_string(runs) + ".dump");
      write(f, text);
      std::string types = c.settings.flow_types.empty() ? "" : " --flow-types 1";
      types += " --base-types 2";
      const Exit e = run_basalt("import " + f.string() + " --contacts " + contacts.string() + types +
                                    " --theta 25 --no-plot --out " + (dir / "out").string(), dir);
      expect_clean_exit(e, f.filename().string(), c.name + " atoms " + what);
      if (what == "baseline") {
        EXPECT_EQ(e.code, 0) << e.err;
      }
      ++runs, failures += e.code != 0;
    }
  }
  for (const std::string& rel : kShippedSweeps) {
    const std::string source = std::string(BASALT_SOURCE_DIR) + "/" + rel;
    const std::string text = read(source);
    std::vector<std::pair<std::string, std::string>> variants = {
        {"axis[0].values", "[nan]"}, {"axis[0].start", "inf"}, {"axis[0].count", "1000000000"},
        {"models", "[\"foo\"]"}, {"case", "\"missing.toml\""}, {"axis[0].parameter", "\"phi\""}};
    for (const auto& [key, value] : variants) {
      const fs::path f = dir / ("sweep_exe" + std::to_string(runs) + ".toml");
      write(f, with_value(text, source, {{key, value}}, true));
      const Exit e = run_basalt("sweep " + f.string() + " --no-plot --out " + (dir / "sweep_out").string(), dir);
      expect_clean_exit(e, f.filename().string(), rel + ": " + key + " = " + value);
      ++runs, failures += e.code != 0;
    }
    const fs::path t = dir / ("sweep_exe_truncated" + std::to_string(runs) + ".toml");
    write(t, text.substr(0, text.size() / 2));
    expect_clean_exit(run_basalt("sweep " + t.string() + " --no-plot --out " + (dir / "sweep_out").string(), dir),
                      t.filename().string(), rel + " truncated");
    ++runs, ++failures;
  }
  // An accepted sweep runs (the h_stop example: 300 points of the local model, milliseconds).
  const fs::path ok = dir / "hstop_local.toml";
  const std::string src = std::string(BASALT_SOURCE_DIR) + "/cases/sweeps/hstop_local.toml";
  write(ok, with_value(read(src), src, {}, true));
  const Exit e = run_basalt("sweep " + ok.string() + " --no-plot --out " + (dir / "sweep_ok").string(), dir);
  EXPECT_EQ(e.code, 0) << e.err;
  EXPECT_EQ(first_non_finite(read(dir / "sweep_ok" / "table.csv")), "");
  std::printf("executable: %ld runs, %ld with a non-zero status, none signalled\n", runs + 1, failures);
  fs::remove_all(dir);
}
