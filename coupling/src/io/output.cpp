#include "basalt/coupling/output.hpp"

#include "basalt/dem/binary_io.hpp"

#include <dlfcn.h>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "basalt_version.hpp"

namespace basalt::coupling {
namespace fs = std::filesystem;

std::string code_version() { return BASALT_VERSION_STRING; }

OutputDirLock::OutputDirLock(const std::filesystem::path& dir) {
  const std::filesystem::path file = dir / ".basalt.lock";
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw std::runtime_error(fmt::format("{}: cannot create the lock file of the output directory",
                                         file.string()));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    char buf[32] = {};
    const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
    const std::string holder = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "unknown";
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(fmt::format(
        "{} is being written by another basalt process (pid {}): two runs into one output "
        "directory would overwrite each other's checkpoint and profiles; wait for it, stop it "
        "(it checkpoints on SIGTERM), or use another --out",
        dir.string(), holder.substr(0, holder.find('\n'))));
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    [[maybe_unused]] const ssize_t w = ::pwrite(fd_, pid.data(), pid.size(), 0);
  }
  // Holding the lock, no other basalt process writes here: a temporary left in the directory
  // (or its snapshots/) is one a killed process was writing when it died (name.tmp.<pid>).
  for (const fs::path& d : {dir, dir / "snapshots"}) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(d, ec)) {
      const std::string name = e.path().filename().string();
      const auto at = name.rfind(".tmp");
      const bool temporary = at != std::string::npos && at > 0 &&
                             (at + 4 == name.size() ||
                              (name[at + 4] == '.' && at + 5 < name.size() &&
                               name.find_first_not_of("0123456789", at + 5) == std::string::npos));
      if (temporary && e.is_regular_file(ec)) fs::remove(e.path(), ec);
    }
  }
}

OutputDirLock::~OutputDirLock() {
  if (fd_ >= 0) ::close(fd_);  // closing releases the lock
}

std::string toml_number_array(const std::vector<double>& v) {
  std::string s;
  for (double x : v) s += fmt::format("{}{:.6g}", s.empty() ? "" : ", ", x);
  return "[" + s + "]";
}

void write_file_atomically(const fs::path& path, const std::string& text) {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  dem::detail::write_atomically(path.string(), text, "file");
}

namespace {
// An undefined value (mu and I where P = 0, an error that could not be estimated) is an empty
// field: profile.csv never holds NaN or infinity (docs/user-guide.md, "Outputs").
std::string number(double x) {
  if (!std::isfinite(x)) return "";
  return fmt::format("{:.10g}", x);
}
}  // namespace

std::string profile_csv(const OutputHeader& h, const continuum::Profile& p,
                        const ProfileErrors* errors) {
  std::string out;
  out += fmt::format("# case: {}\n# model: {}\n# source: {}\n# code: basalt {}\n", h.case_name,
                     h.model, h.source, code_version());
  out += "# units: z/d, phi, u/sqrt(g d), gammadot*sqrt(d/g), T/(g d) with T = <|u_p - u|^2>/3, "
         "P/(rho_p g d), tau/(rho_p g d), mu = tau/P, I = gammadot d/sqrt(P/rho_p)\n";
  const std::vector<std::pair<const char*, const std::vector<double>*>> cols = {
      {"phi", &p.phi}, {"u", &p.u},     {"gammadot", &p.gammadot}, {"T", &p.T},
      {"P", &p.P},     {"tau", &p.tau}, {"mu", &p.mu},             {"I", &p.I}};
  std::vector<const std::vector<double>*> errs;
  if (errors)
    errs = {&errors->phi, &errors->u, &errors->gammadot, &errors->T,
            &errors->P,   &errors->tau, &errors->mu,     &errors->I};
  out += "z_over_d";
  for (std::size_t c = 0; c < cols.size(); ++c) {
    out += fmt::format(",{}", cols[c].first);
    if (errors) out += fmt::format(",{}_err", cols[c].first);
  }
  out += "\n";
  for (std::size_t i = 0; i < p.size(); ++i) {
    out += number(p.z[i]);
    for (std::size_t c = 0; c < cols.size(); ++c) {
      out += ',';
      out += number((*cols[c].second)[i]);
      if (errors) {
        out += ',';
        out += number(errs[c]->size() > i ? (*errs[c])[i] : NAN);
      }
    }
    out += "\n";
  }
  return out;
}

JsonObject& JsonObject::set(const std::string& key, Value v) {
  for (auto& e : entries_)
    if (e.first == key) {
      e.second = std::move(v);
      return *this;
    }
  entries_.emplace_back(key, std::move(v));
  return *this;
}

namespace {
std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (c == '\n') {
      o += "\\n";
    } else if (static_cast<unsigned char>(c) < 0x20) {
      o += fmt::format("\\u{:04x}", static_cast<int>(c));
    } else {
      o += c;
    }
  }
  return o + "\"";
}
}  // namespace

std::string JsonObject::str() const {
  std::string o = "{\n";
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const auto& [k, v] = entries_[i];
    o += "  " + json_string(k) + ": ";
    if (const double* d = std::get_if<double>(&v))
      o += std::isfinite(*d) ? fmt::format("{:.10g}", *d) : "null";
    else if (const auto* s = std::get_if<std::string>(&v))
      o += json_string(*s);
    else if (const bool* b = std::get_if<bool>(&v))
      o += *b ? "true" : "false";
    else
      o += std::to_string(std::get<long long>(v));
    o += i + 1 < entries_.size() ? ",\n" : "\n";
  }
  return o + "}\n";
}

JsonObject summary_json(const OutputHeader& h, const continuum::ModelResult& r, double theta_deg,
                        double R_a, double H_over_d, double wall_time_s) {
  const auto& s = r.summary;
  JsonObject j;
  j.set("case", h.case_name)
      .set("model", r.model)
      .set("code_version", code_version())
      .set("units", std::string("velocities in sqrt(g d), lengths in d, T in g d"))
      .set("theta_deg", theta_deg)
      .set("R_a", R_a)
      .set("H_over_d", H_over_d)
      .set("h_over_d", s.h)
      .set("u_b", s.u_b)
      .set("u_s", s.u_s)
      .set("u_b_over_u_s", s.u_b_over_u_s)
      .set("l_s", s.l_s)
      .set("u_b_over_sqrt_T_b", s.u_b_over_sqrt_T_b)
      .set("h_b_over_d", r.h_b)
      .set("u_mean", s.u_mean)
      .set("wall_time_s", wall_time_s)
      .set("gammadot_b", s.gammadot_b)
      .set("T_b", s.T_b)
      .set("phi_b", s.phi_b);
  for (const auto& [k, v] : r.extras) j.set(k, v);
  return j;
}

namespace {

// The directory of the file this code was loaded from: the executable, or the Python module's
// shared object.
fs::path loaded_from_dir() {
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&loaded_from_dir), &info) == 0 || !info.dli_fname) return {};
  std::error_code ec;
  const fs::path p = fs::canonical(info.dli_fname, ec);
  return ec ? fs::path(info.dli_fname).parent_path() : p.parent_path();
}

// Where the plotting scripts are: BASALT_SCRIPT_DIR, else beside the binary (the build tree, a
// private copy of the executable, the Python package), else the installed share/basalt/scripts.
std::vector<fs::path> script_dirs() {
  if (const char* env = std::getenv("BASALT_SCRIPT_DIR")) return {fs::path(env)};
  const fs::path d = loaded_from_dir();
  return {d / "scripts", d.parent_path() / "share" / "basalt" / "scripts"};
}

}  // namespace

fs::path find_script(const std::string& script_name, std::string* looked) {
  std::string tried;
  for (const auto& dir : script_dirs()) {
    tried += (tried.empty() ? "" : ", ") + (dir / script_name).string();
    if (fs::exists(dir / script_name)) return dir / script_name;
  }
  if (looked) *looked = tried;
  return {};
}

bool run_plot_script(const std::string& script_name, const std::vector<std::string>& args,
                     std::string* why_not) {
  const char* env_python = std::getenv("BASALT_PYTHON");
  const std::string python = env_python ? env_python : BASALT_PLOT_PYTHON;
  std::string looked;
  const std::string script = find_script(script_name, &looked).string();
  if (script.empty()) {
    if (why_not) *why_not = "plotting script not found (looked for " + looked + "; BASALT_SCRIPT_DIR sets the folder)";
    return false;
  }
  if (python.find('/') != std::string::npos && !fs::exists(python)) {
    if (why_not) *why_not = "plotting needs " + python + " (BASALT_PYTHON sets the interpreter)";
    return false;
  }
  auto quoted = [](const std::string& a) {
    std::string q = "'";
    for (char ch : a) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
    return q + "'";
  };
  std::string cmd = quoted(python);
  cmd += ' ';
  cmd += quoted(script);
  for (const auto& a : args) {
    cmd += ' ';
    cmd += quoted(a);
  }
  cmd += " 2>&1";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) {
    if (why_not) *why_not = "cannot start " + python;
    return false;
  }
  std::string output;
  char buf[512];
  while (std::fgets(buf, sizeof buf, pipe)) output += buf;
  if (::pclose(pipe) != 0) {
    if (why_not) *why_not = script_name + " failed: " + output;
    return false;
  }
  return true;
}

bool plot_profiles(const std::vector<fs::path>& csv_files, const fs::path& png,
                   const std::string& title, std::string* why_not) {
  std::vector<std::string> args{"--out", png.string(), "--title", title};
  for (const auto& f : csv_files) args.push_back(f.string());
  return run_plot_script("plot_profiles.py", args, why_not);
}

}  // namespace basalt::coupling
