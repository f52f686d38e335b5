// `basalt calibrate --model development`: how long a layer takes to adapt to a new base, measured
// on a periodic DEM layer started from the steady layer of another base (calibrate_command.hpp;
// docs/shallow-closures.md, "Basal-layer development").
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <toml++/toml.h>

#include "basalt/coupling/calibrate_command.hpp"
#include "basalt/dem/params.hpp"
#include "basalt/coupling/profile_reader.hpp"
#include "basalt/coupling/scene_mapping.hpp"

namespace basalt::coupling {
namespace {

constexpr double kGravity = dem::RunSpec{}.gravity;  // m/s^2, the DEM's
constexpr double deg = std::numbers::pi / 180.0;

[[noreturn]] void fail(const std::filesystem::path& where, const std::string& what) {
  throw std::runtime_error(fmt::format("calibrate --model development: {}: {}", where.string(), what));
}

// The columns t, z_com and mass_flux of a DEM series.csv (SI).
struct Series {
  std::vector<double> t, z_com, mass_flux;
};

Series read_series(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) fail(file, "cannot read");
  Series s;
  std::string line;
  int ct = -1, cz = -1, cf = -1;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> cells = split_csv(line);
    if (ct < 0) {
      for (int k = 0; k < static_cast<int>(cells.size()); ++k) {
        if (cells[k] == "t") ct = k;
        if (cells[k] == "z_com") cz = k;
        if (cells[k] == "mass_flux") cf = k;
      }
      if (ct < 0 || cz < 0 || cf < 0) fail(file, "needs the columns t, z_com and mass_flux");
      continue;
    }
    const auto need = static_cast<std::size_t>(std::max({ct, cz, cf}));
    if (cells.size() <= need) fail(file, "a row with fewer columns than its header: " + line);
    s.t.push_back(std::stod(cells[ct]));
    s.z_com.push_back(std::stod(cells[cz]));
    s.mass_flux.push_back(std::stod(cells[cf]));
  }
  if (s.t.size() < 100) fail(file, fmt::format("{} rows; a development run needs its whole transient", s.t.size()));
  return s;
}

// The mean of v over the samples within `half` of index i (a running mean that removes the
// sample-to-sample noise of the mass flux and the bounce of the centre of mass).
double window_mean(const std::vector<double>& v, std::size_t i, std::size_t half) {
  const std::size_t lo = i > half ? i - half : 0, hi = std::min(v.size() - 1, i + half);
  double s = 0;
  for (std::size_t k = lo; k <= hi; ++k) s += v[k];
  return s / static_cast<double>(hi - lo + 1);
}

}  // namespace

DevelopmentRun load_development_run(const std::filesystem::path& dir) {
  DevelopmentRun r;
  r.name = dir.filename().string();
  if (r.name.empty()) r.name = dir.parent_path().filename().string();
  const auto case_file = dir / "case.toml", dem = dir / "dem";
  for (const auto& f : {case_file, dem / "series.csv", dem / "run.json", dem / "summary.json"})
    if (!std::filesystem::is_regular_file(f))
      fail(dir, f.filename().string() + " is missing (a development run holds case.toml and the DEM's "
                "dem/series.csv, run.json and summary.json)");
  const Case c = load_case(case_file.string());
  if (c.dem.start != DemStart::profile && c.dem.start != DemStart::state)
    fail(case_file, "dem.start must be \"profile\" or \"state\": a development run starts from another base's layer");
  // the start profile lies in <run>/dem/profile.csv, the start state is <run>/dem/state.bin: that
  // run's case.toml names the base the layer came from
  const auto from_case = (c.dem.start == DemStart::state
                              ? std::filesystem::path(c.dem.start_state_path)
                              : std::filesystem::path(c.dem.start_profile_path).parent_path().parent_path()) /
                         "case.toml";
  if (!std::filesystem::is_regular_file(from_case))
    fail(case_file, fmt::format("the start profile's run has no case.toml ({}), so its base is unknown", from_case.string()));
  r.theta_deg = c.flow.theta_deg;
  r.R_a = continuum_scene(c).R_a;
  r.from_R_a = continuum_scene(load_case(from_case.string())).R_a;
  r.from_run = from_case.parent_path().filename().string();
  const double d = c.particles.d, time_unit = std::sqrt(d / kGravity);

  const auto run = read_summary_numbers(dem / "run.json"), summary = read_summary_numbers(dem / "summary.json");
  const double t_flow = get_or_nan(run, "t_flow_start"), t_steady = get_or_nan(run, "t_steady"),
               t_average = get_or_nan(run, "t_average"), u_mean = get_or_nan(summary, "u_mean");
  if (!(t_flow >= 0) || !(t_steady > t_flow) || !(t_average > 0) || !(u_mean > 0))
    fail(dem, "run.json needs t_flow_start, t_steady and t_average and summary.json u_mean (a run that reached "
              "its average)");
  const Series s = read_series(dem / "series.csv");
  // The mass does not change, so the depth-averaged velocity is the series' mass flux scaled as
  // over the averaging window, where the profile's u_mean was measured.
  double flux_sum = 0;
  std::size_t flux_n = 0;
  for (std::size_t i = 0; i < s.t.size(); ++i)
    if (s.t[i] > t_steady && s.t[i] <= t_steady + t_average) flux_sum += s.mass_flux[i], ++flux_n;
  if (flux_n == 0 || !(flux_sum > 0)) fail(dem / "series.csv", "no positive mass flux over the averaging window");
  const double u_per_flux = u_mean * static_cast<double>(flux_n) / flux_sum;
  const double dt = s.t[1] - s.t[0];
  const auto half = static_cast<std::size_t>(std::lround(kDevelopmentSmoothing / dt / 2));
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    if (s.t[i] < t_flow) continue;
    r.t.push_back((s.t[i] - t_flow) / time_unit);
    r.u.push_back(u_per_flux * s.mass_flux[i]);
    r.h.push_back(2.0 * window_mean(s.z_com, i, half) / d);
  }
  r.u_final = u_mean;
  r.time_unit_s = time_unit;
  return r;
}

std::vector<FrictionStretch> load_pouliquen_file(const std::filesystem::path& file) {
  toml::table t;
  try {
    t = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    fail(file, std::string("not TOML: ") + std::string(e.description()));
  }
  const auto* stretches = t["stretch"].as_array();
  if (!stretches) fail(file, "no [[stretch]] (a file of `basalt calibrate --model pouliquen`)");
  std::vector<FrictionStretch> out;
  for (const auto& node : *stretches) {
    const auto* s = node.as_table();
    FrictionStretch f;
    auto number = [&](const char* key, double fallback, bool required) {
      const auto v = (*s)[key].value<double>();
      if (!v && required) fail(file, fmt::format("a [[stretch]] without {}", key));
      return v.value_or(fallback);
    };
    f.R_a = number("R_a", 0, true);
    f.law.hstop.theta1_deg = number("theta1_deg", 0, true);
    f.law.theta3_deg = number("theta3_deg", f.law.hstop.theta1_deg, false);
    f.law.beta = number("beta", 0, true);
    f.law.hstop.A = number("A", f.law.hstop.A, false);
    f.law.hstop.theta2_deg = number("theta2_deg", f.law.hstop.theta2_deg, false);
    out.push_back(f);
  }
  return out;
}

const FrictionStretch& stretch_at(const std::vector<FrictionStretch>& laws, double R_a, const std::string& what) {
  // the law of the nearest roughness within kNearRoughness: a lattice fitted to another box (the
  // chute's R_a = 0.27 for the 0.25 lattice) takes its lattice's law, as the chute's cases do
  const FrictionStretch* best = nullptr;
  for (const auto& f : laws)
    if (std::abs(f.R_a - R_a) < kNearRoughness && (!best || std::abs(f.R_a - R_a) < std::abs(best->R_a - R_a))) best = &f;
  if (best) return *best;
  throw std::runtime_error(fmt::format("calibrate --model development: no friction law within {} of R_a = {:.4g} ({}) "
                                       "in the --friction files",
                                       kNearRoughness, R_a, what));
}

// The uniform layer of the depth-averaged model, with the DEM's own depth h(t):
//   du/dt = sin th - cos th [w mu_from(h, Fr) + (1 - w) mu_to(h, Fr)],  w = e^(-(t - t0)/tau),
// integrated by RK4 over the DEM's sample times from u(t0) = u0 (h linear between samples).
std::vector<double> developing_layer(const DevelopmentRun& run, const continuum::shallow::PouliquenForterreFriction& from,
                                     const continuum::shallow::PouliquenForterreFriction& to, std::size_t first,
                                     std::size_t last, double u0, double tau) {
  const double s = std::sin(run.theta_deg * deg), c = std::cos(run.theta_deg * deg), t0 = run.t[first];
  auto rate = [&](double t, double h, double u) {
    const double w = tau > 0 ? std::exp(-(t - t0) / tau) : 0.0;
    const double fr = std::max(u, 0.0) / std::sqrt(h * c);
    return s - c * (w * from.mu_b(h, fr) + (1 - w) * to.mu_b(h, fr));
  };
  std::vector<double> u{u0};
  for (std::size_t i = first; i < last; ++i) {
    const double t = run.t[i], dt = run.t[i + 1] - t, h0 = run.h[i], h1 = run.h[i + 1], hm = 0.5 * (h0 + h1);
    const double v = u.back();
    const double k1 = rate(t, h0, v), k2 = rate(t + dt / 2, hm, v + dt / 2 * k1), k3 = rate(t + dt / 2, hm, v + dt / 2 * k2),
                 k4 = rate(t + dt, h1, v + dt * k3);
    u.push_back(v + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4));
  }
  return u;
}

DevelopmentFit fit_development(const DevelopmentRun& run, const continuum::shallow::PouliquenForterreFriction& from,
                               const continuum::shallow::PouliquenForterreFriction& to, double skip, double end_fraction) {
  DevelopmentFit f;
  const double t_start = skip / run.time_unit_s;
  std::size_t first = 0;
  while (first < run.t.size() && run.t[first] < t_start) ++first;
  const std::size_t half = 5;
  if (first + 2 * half >= run.t.size())
    throw std::runtime_error("calibrate --model development: " + run.name + ": no samples after the skip");
  const double u_start = window_mean(run.u, first, half);
  // the window ends where the layer has made end_fraction of its change to the final state
  std::size_t last = first;
  const double change = run.u_final - u_start;
  while (last + 1 < run.t.size() && std::abs(window_mean(run.u, last, half) - u_start) < end_fraction * std::abs(change))
    ++last;
  if (last + 1 >= run.t.size() || last < first + 20)
    throw std::runtime_error(fmt::format("calibrate --model development: {}: the layer does not make {:.0f} % of its change "
                                         "from u = {:.3g} to {:.3g} within its series",
                                         run.name, 100 * end_fraction, u_start, run.u_final));
  f.first = first;
  f.last = last;
  const std::vector<double> y(run.u.begin() + static_cast<std::ptrdiff_t>(first),
                              run.u.begin() + static_cast<std::ptrdiff_t>(last) + 1);
  // rms of u at a given tau, with u(t0) fitted
  auto rms_at = [&](double tau) {
    double cached_u0 = std::numeric_limits<double>::quiet_NaN();
    std::vector<double> cached;  // the trajectory of the last u0 (the fit asks for it point by point)
    const auto fit = least_squares(
        "basal-layer development", {"u0"}, {u_start},
        [&](std::span<const double> p, std::size_t i) {
          if (!(p[0] == cached_u0)) cached_u0 = p[0], cached = developing_layer(run, from, to, first, last, p[0], tau);
          return cached[i];
        },
        y);
    fit.require_converged();
    return std::sqrt(fit.chi2 / static_cast<double>(fit.n_points));
  };
  // golden-section search of rms(tau) over [0, the window's length]
  double a = 0, b = run.t[last] - run.t[first];
  const double g = (std::sqrt(5.0) - 1) / 2;
  double c = b - g * (b - a), d = a + g * (b - a), fc = rms_at(c), fd = rms_at(d);
  while (b - a > 1e-3 * (run.t[last] - run.t[first])) {
    if (fc < fd) {
      b = d, d = c, fd = fc, c = b - g * (b - a), fc = rms_at(c);
    } else {
      a = c, c = d, fc = fd, d = a + g * (b - a), fd = rms_at(d);
    }
  }
  f.rms_instant = rms_at(0.0);
  f.development_time = 0.5 * (a + b);
  f.rms = rms_at(f.development_time);
  if (f.rms_instant <= f.rms) f.development_time = 0, f.rms = f.rms_instant;  // the minimum is at the bound
  for (double tau : {1.0, 3.0, 10.0, 30.0, 100.0}) f.profile.push_back({tau, rms_at(tau)});
  // the DEM's friction over the first kDevelopmentStartSpan: the slope of u (least squares) in the
  // momentum balance of a uniform layer, against both laws at the mean state of that span
  std::size_t end = first;
  while (end + 1 < run.t.size() && run.t[end + 1] - run.t[first] <= kDevelopmentStartSpan / run.time_unit_s) ++end;
  double st = 0, su = 0, sh = 0, stt = 0, stu = 0;
  const double n = static_cast<double>(end - first + 1);
  for (std::size_t k = first; k <= end; ++k)
    st += run.t[k], su += run.u[k], sh += run.h[k], stt += run.t[k] * run.t[k], stu += run.t[k] * run.u[k];
  const double slope = (n * stu - st * su) / (n * stt - st * st), h = sh / n, u = su / n;
  const double cth = std::cos(run.theta_deg * deg), fr = u / std::sqrt(h * cth);
  f.mu_dem_start = std::tan(run.theta_deg * deg) - slope / cth;
  f.mu_from_start = from.mu_b(h, fr);
  f.mu_to_start = to.mu_b(h, fr);
  f.h_start = h;
  f.froude_start = fr;
  return f;
}

}  // namespace basalt::coupling
