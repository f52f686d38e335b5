#include "basalt/coupling/lammps_dump.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <string_view>
#include <unordered_map>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace basalt::coupling {
namespace fs = std::filesystem;

DumpFormatError::DumpFormatError(const fs::path& file, std::size_t line, const std::string& what)
    : std::runtime_error(fmt::format("{}:{}: {}", file.string(), line, what)),
      file_(file),
      line_(line) {}

namespace {

std::vector<std::string_view> split(std::string_view s) {
  std::vector<std::string_view> t;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    const std::size_t j = i;
    while (i < s.size() && s[i] != ' ' && s[i] != '\t' && s[i] != '\r') ++i;
    if (i > j) t.push_back(s.substr(j, i - j));
  }
  return t;
}

// Line-oriented reading with the line number kept for error messages.
class Lines {
 public:
  explicit Lines(const fs::path& f) : path_(f), in_(f) {
    if (!in_) throw std::runtime_error("cannot open dump file " + f.string());
  }
  bool get(std::string& s) {
    if (!std::getline(in_, s)) return false;
    ++line_;
    return true;
  }
  // Next non-blank line, or false at the end of the file.
  bool get_nonblank(std::string& s) {
    while (get(s))
      if (s.find_first_not_of(" \t\r") != std::string::npos) return true;
    return false;
  }
  void require(std::string& s, const char* what) {
    if (!get(s)) fail(fmt::format("file ends where {} was expected", what));
  }
  [[noreturn]] void fail(const std::string& msg) const { throw DumpFormatError(path_, line_, msg); }
  std::size_t line() const { return line_; }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  std::ifstream in_;
  std::size_t line_ = 0;
};

template <class T>
T parse_number(Lines& L, std::string_view tok, const char* what) {
  T v{};
  const char* b = tok.data();
  const char* e = tok.data() + tok.size();
  if (!tok.empty() && *b == '+') ++b;
  const auto [ptr, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || ptr != e)
    L.fail(fmt::format("'{}' is not a valid {} ({})", tok, std::is_integral_v<T> ? "integer" : "number", what));
  return v;
}

// Magnitudes of dump values: no quantity of a granular simulation, in any unit system, comes
// near them, and within them the coarse-grainer's squares and sums of products stay finite.
constexpr double kMaxMagnitude = 1e100, kMinMagnitude = 1e-100;

// A number of a dump field: finite (from_chars reads "nan" and "inf") and zero or of a
// magnitude in [kMinMagnitude, kMaxMagnitude].
double finite_number(Lines& L, std::string_view tok, const char* what) {
  const double v = parse_number<double>(L, tok, what);
  if (!std::isfinite(v)) L.fail(fmt::format("'{}' is not a finite number ({})", tok, what));
  if (v != 0 && !(std::abs(v) >= kMinMagnitude && std::abs(v) <= kMaxMagnitude))
    L.fail(fmt::format("'{}' is out of range ({}: zero or a magnitude in [{:g}, {:g}])", tok, what,
                       kMinMagnitude, kMaxMagnitude));
  return v;
}

double positive_number(Lines& L, std::string_view tok, const char* what) {
  const double v = finite_number(L, tok, what);
  if (!(v > 0)) L.fail(fmt::format("{} '{}' must be > 0", what, tok));
  return v;
}

// A particle id as a dump writes it: an integer, or (compute property/local) an integral
// floating-point number, within the range of a 64-bit id.
long long particle_id(Lines& L, std::string_view tok, const char* what) {
  const double v = finite_number(L, tok, what);
  if (v != std::floor(v) || std::abs(v) > 9.0e15)
    L.fail(fmt::format("'{}' is not a particle id ({}: an integer of at most 9e15)", tok, what));
  return static_cast<long long>(v);
}

// Rows of a frame are appended as they are read: the count in the header is not trusted with
// memory before the rows are there.
constexpr std::size_t kReserveRows = 1 << 16;

bool starts_with(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// The frame header common to `dump custom` and `dump local`: TIMESTEP, NUMBER OF ATOMS or
// ENTRIES, BOX BOUNDS (and UNITS/TIME when dump_modify wrote them), up to the ITEM line that
// names the columns. Returns false at a clean end of file.
struct Header {
  long long timestep = 0;
  std::size_t count = 0;
  DumpBox box;
  std::vector<std::string> columns;
};

bool read_header(Lines& L, Header& h, std::string_view count_item, std::string_view columns_item) {
  std::string s;
  if (!L.get_nonblank(s)) return false;
  // dump_modify units/time write ITEM: UNITS (first frame) and ITEM: TIME before TIMESTEP.
  while (trim(s) == "ITEM: UNITS" || trim(s) == "ITEM: TIME") {
    L.require(s, "a value");
    L.require(s, "'ITEM: TIMESTEP'");
  }
  if (trim(s) != "ITEM: TIMESTEP") L.fail(fmt::format("expected 'ITEM: TIMESTEP', found '{}'", trim(s)));
  L.require(s, "the timestep");
  {
    const auto t = split(s);
    if (t.size() != 1) L.fail("expected one integer timestep");
    h.timestep = parse_number<long long>(L, t[0], "timestep");
  }
  bool have_count = false, have_box = false;
  for (;;) {
    L.require(s, fmt::format("'ITEM: {}'", columns_item).c_str());
    const std::string_view line = trim(s);
    if (!starts_with(line, "ITEM:")) L.fail(fmt::format("expected an ITEM line, found '{}'", line));
    const std::string_view item = trim(line.substr(5));
    if (item == count_item) {
      L.require(s, "a count");
      const auto t = split(s);
      if (t.size() != 1) L.fail("expected one integer count");
      h.count = parse_number<std::size_t>(L, t[0], "count");
      have_count = true;
    } else if (starts_with(item, "BOX BOUNDS")) {
      const auto flags = split(item.substr(10));
      if (flags.size() == 6 || (flags.size() >= 1 && flags[0] == "xy"))
        L.fail("triclinic boxes are not supported (orthogonal chute boxes only)");
      for (int a = 0; a < 3; ++a) h.box.boundary[a] = a < static_cast<int>(flags.size()) ? std::string(flags[a]) : "pp";
      for (int a = 0; a < 3; ++a) {
        L.require(s, "box bounds");
        const auto t = split(s);
        if (t.size() != 2) L.fail("expected two numbers 'lo hi' for the box bounds");
        h.box.lo[a] = finite_number(L, t[0], "box bound lo");
        h.box.hi[a] = finite_number(L, t[1], "box bound hi");
        if (!(h.box.length(a) >= kMinMagnitude))
          L.fail(fmt::format("box bound hi must exceed lo: '{} {}' of axis {} (expected lo < hi)",
                             t[0], t[1], "xyz"[a]));
      }
      have_box = true;
    } else if (item == "UNITS" || item == "TIME") {
      L.require(s, "a value");
    } else if (starts_with(item, columns_item)) {
      if (!have_count) L.fail(fmt::format("'ITEM: {}' comes before 'ITEM: {}'", columns_item, count_item));
      if (!have_box) L.fail("'ITEM: BOX BOUNDS' is missing");
      h.columns.clear();
      for (auto c : split(item.substr(columns_item.size()))) h.columns.emplace_back(c);
      if (h.columns.empty()) L.fail(fmt::format("'ITEM: {}' names no columns", columns_item));
      return true;
    } else {
      L.fail(fmt::format("unexpected item 'ITEM: {}'", item));
    }
  }
}

int find_column(const std::vector<std::string>& cols, std::initializer_list<std::string_view> names) {
  for (auto n : names)
    for (std::size_t c = 0; c < cols.size(); ++c)
      if (cols[c] == n) return static_cast<int>(c);
  return -1;
}

// A column named by header or by position "#k" (1-based).
int resolve_column(Lines& L, const std::vector<std::string>& cols, const std::string& spec) {
  if (!spec.empty() && spec[0] == '#') {
    const auto k = parse_number<int>(L, std::string_view(spec).substr(1), "column position");
    if (k < 1 || k > static_cast<int>(cols.size()))
      L.fail(fmt::format("column {} does not exist (the dump has {})", spec, cols.size()));
    return k - 1;
  }
  const int c = find_column(cols, {spec});
  if (c < 0) L.fail(fmt::format("no column '{}' in the ENTRIES header", spec));
  return c;
}

}  // namespace

// ---- particles -------------------------------------------------------------------------------
struct AtomDumpReader::Impl {
  Lines L;
  explicit Impl(const fs::path& f) : L(f) {}
};

AtomDumpReader::AtomDumpReader(const fs::path& file) : impl_(std::make_unique<Impl>(file)) {}
AtomDumpReader::~AtomDumpReader() = default;
const fs::path& AtomDumpReader::file() const { return impl_->L.path(); }

bool AtomDumpReader::next(AtomFrame& f) {
  Lines& L = impl_->L;
  Header h;
  if (!read_header(L, h, "NUMBER OF ATOMS", "ATOMS")) return false;
  const auto& c = h.columns;
  const int cid = find_column(c, {"id"}), ctype = find_column(c, {"type"});
  // Position: wrapped, unwrapped, or scaled (x = lo + s (hi - lo)).
  int cpos[3];
  bool scaled[3];
  const char* axis_names[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    const std::string n = axis_names[a];
    cpos[a] = find_column(c, {n, n + "u"});
    scaled[a] = cpos[a] < 0;
    if (scaled[a]) cpos[a] = find_column(c, {n + "s", n + "su"});
  }
  const int cv[3] = {find_column(c, {"vx"}), find_column(c, {"vy"}), find_column(c, {"vz"})};
  const int crad = find_column(c, {"radius"}), cdiam = find_column(c, {"diameter"});
  const int cmass = find_column(c, {"mass"}), cdens = find_column(c, {"density"});
  std::vector<std::string> missing;
  if (cid < 0) missing.push_back("id");
  if (ctype < 0) missing.push_back("type");
  for (int a = 0; a < 3; ++a)
    if (cpos[a] < 0) missing.push_back(axis_names[a]);
  for (int a = 0; a < 3; ++a)
    if (cv[a] < 0) missing.push_back(std::string("v") + axis_names[a]);
  if (crad < 0 && cdiam < 0) missing.push_back("radius (or diameter)");
  if (!missing.empty()) {
    std::string m;
    for (const auto& s : missing) {
      if (!m.empty()) m += ", ";
      m += s;
    }
    L.fail("ITEM: ATOMS lacks the column(s) " + m);
  }

  f.timestep = h.timestep;
  f.box = h.box;
  const std::size_t n = h.count;
  for (auto* v : {&f.x, &f.y, &f.z, &f.vx, &f.vy, &f.vz, &f.radius, &f.mass, &f.density}) v->clear();
  f.id.clear();
  f.type.clear();
  for (auto* v : {&f.x, &f.y, &f.z, &f.vx, &f.vy, &f.vz, &f.radius}) v->reserve(std::min(n, kReserveRows));
  std::vector<double>* pos[3] = {&f.x, &f.y, &f.z};
  std::vector<double>* vel[3] = {&f.vx, &f.vy, &f.vz};
  std::unordered_map<long long, std::size_t> line_of_id;  // duplicate ids: a corrupted dump
  line_of_id.reserve(std::min(n, kReserveRows));
  const double largest_box = std::max({h.box.length(0), h.box.length(1), h.box.length(2)});
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    if (!L.get(s))
      L.fail(fmt::format("file ends after {} of {} atoms of timestep {}", i, n, h.timestep));
    const auto t = split(s);
    if (t.size() != c.size())
      L.fail(fmt::format("atom line has {} values, the ATOMS header names {} columns", t.size(), c.size()));
    f.id.push_back(particle_id(L, t[cid], "id"));
    if (const auto [it, fresh] = line_of_id.emplace(f.id.back(), L.line()); !fresh)
      L.fail(fmt::format("atom id {} appears twice in timestep {} (also on line {})", f.id.back(),
                         h.timestep, it->second));
    f.type.push_back(parse_number<int>(L, t[ctype], "type"));
    for (int a = 0; a < 3; ++a) {
      double v = finite_number(L, t[cpos[a]], axis_names[a]);
      if (scaled[a]) v = h.box.lo[a] + v * h.box.length(a);
      if (!std::isfinite(v)) L.fail(fmt::format("scaled position '{}' lies outside any box", t[cpos[a]]));
      pos[a]->push_back(v);
      vel[a]->push_back(finite_number(L, t[cv[a]], "velocity"));
    }
    const double r = crad >= 0 ? finite_number(L, t[crad], "radius")
                               : 0.5 * finite_number(L, t[cdiam], "diameter");
    if (!(r > 0 && r < largest_box))
      L.fail(fmt::format("radius must be > 0 and smaller than the box ({:g}), got {:g}", largest_box, r));
    f.radius.push_back(r);
    if (cmass >= 0) f.mass.push_back(positive_number(L, t[cmass], "mass"));
    if (cdens >= 0) f.density.push_back(positive_number(L, t[cdens], "density"));
  }
  return true;
}

// ---- contacts --------------------------------------------------------------------------------
ContactColumns parse_contact_columns(const std::string& spec) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto comma = spec.find(',', start);
    parts.push_back(spec.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  const auto allowed = "five comma-separated column names or positions #k (k >= 1): id1,id2,fx,fy,fz";
  if (parts.size() != 5)
    throw std::invalid_argument(fmt::format("--contact-columns '{}': {} entries; expected {}", spec,
                                            parts.size(), allowed));
  for (const auto& p : parts) {
    bool ok = !p.empty() && p.find_first_of(" \t") == std::string::npos;
    if (ok && p[0] == '#') {
      ok = p.size() > 1 && p.find_first_not_of("0123456789", 1) == std::string::npos && p != "#0" &&
           p[1] != '0';
    }
    if (!ok)
      throw std::invalid_argument(fmt::format("--contact-columns '{}': entry '{}' is not a column "
                                              "name or position; expected {}", spec, p, allowed));
  }
  ContactColumns c;
  c.id1 = parts[0];
  c.id2 = parts[1];
  c.fx = parts[2];
  c.fy = parts[3];
  c.fz = parts[4];
  return c;
}

struct ContactDumpReader::Impl {
  Lines L;
  ContactColumns cols;
  Impl(const fs::path& f, ContactColumns c) : L(f), cols(std::move(c)) {}
};

ContactDumpReader::ContactDumpReader(const fs::path& file, ContactColumns columns)
    : impl_(std::make_unique<Impl>(file, std::move(columns))) {}
ContactDumpReader::~ContactDumpReader() = default;
const fs::path& ContactDumpReader::file() const { return impl_->L.path(); }

bool ContactDumpReader::next(ContactFrame& f) {
  Lines& L = impl_->L;
  const ContactColumns& cc = impl_->cols;
  Header h;
  if (!read_header(L, h, "NUMBER OF ENTRIES", "ENTRIES")) return false;
  const int i1 = resolve_column(L, h.columns, cc.id1), i2 = resolve_column(L, h.columns, cc.id2);
  const int fc[3] = {resolve_column(L, h.columns, cc.fx), resolve_column(L, h.columns, cc.fy),
                     resolve_column(L, h.columns, cc.fz)};
  const double sign = cc.force_on_first ? 1.0 : -1.0;
  f.timestep = h.timestep;
  const std::size_t n = h.count;
  for (auto* v : {&f.fx, &f.fy, &f.fz}) {
    v->clear();
    v->reserve(std::min(n, kReserveRows));
  }
  f.id1.clear();
  f.id2.clear();
  f.line.clear();
  std::vector<double>* F[3] = {&f.fx, &f.fy, &f.fz};
  std::string s;
  for (std::size_t k = 0; k < n; ++k) {
    if (!L.get(s))
      L.fail(fmt::format("file ends after {} of {} entries of timestep {}", k, n, h.timestep));
    const auto t = split(s);
    if (t.size() != h.columns.size())
      L.fail(fmt::format("entry line has {} values, the ENTRIES header names {} columns", t.size(),
                         h.columns.size()));
    // Ids are often written as floating-point numbers by compute property/local.
    f.id1.push_back(particle_id(L, t[i1], "id1"));
    f.id2.push_back(particle_id(L, t[i2], "id2"));
    for (int c = 0; c < 3; ++c) F[c]->push_back(sign * finite_number(L, t[fc[c]], "force"));
    f.line.push_back(L.line());
  }
  return true;
}

}  // namespace basalt::coupling
