// `basalt calibrate --model pouliquen`: the basal friction of steady uniform DEM flows, measured
// and fitted with the Pouliquen-Forterre law per roughness (calibrate_command.hpp; docs/shallow-closures.md,
// "Closures measured from the DEM").
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "basalt/continuum/shallow_friction.hpp"
#include "basalt/coupling/calibrate_command.hpp"
#include "basalt/coupling/profile_reader.hpp"
#include "basalt/coupling/scene_mapping.hpp"

namespace basalt::coupling {
namespace {

constexpr double deg = std::numbers::pi / 180.0;
// Two runs are on the same base when their effective R_a agree to this: a lattice given by its
// spacing to three decimals (cases/validation/) and the same lattice given by its roughness
// (cases/hstop/) differ by about 2e-5 (0.249985 and 0.25).
constexpr double kSameRoughness = 1e-3;

// One steady uniform layer: mu_b = tan(theta) at (h, Fr).
struct FrictionPoint {
  double h, froude, theta_deg;
};

FrictionPoint friction_point(const TrainingRun& run) {
  const double theta = run.scene.flow.theta_deg;
  if (!(run.h_mass > 0.0))
    throw std::runtime_error(fmt::format("calibrate --model pouliquen: run {} has no positive mass in its "
                                         "profile (its depth 2 z_com is undefined)", run.name));
  return {run.h_mass, run.u_mean / std::sqrt(run.h_mass * std::cos(theta * deg)), theta};
}

// The law of a roughness: the paper's h_stop fit, with what was measured in place of its values.
continuum::shallow::PouliquenForterreFriction law_of(double theta1_deg, double A, double beta) {
  continuum::shallow::PouliquenForterreFriction f;
  f.hstop.theta1_deg = theta1_deg;
  f.hstop.A = A;
  f.theta3_deg = theta1_deg;
  f.beta = beta;
  return f;
}

// The static branch from h_stop points: tan(theta_stop) = mu_stop(h_stop) in theta1 and A.
FitResult fit_static_branch(const std::vector<HstopPoint>& hstop, const std::vector<std::size_t>& on_base,
                            double R_a) {
  if (on_base.size() < 3)
    throw std::runtime_error(fmt::format("calibrate --model pouliquen: roughness {:.4g} has {} h_stop point(s), at "
                                         "least 3 needed (two parameters, theta1 and A, and one degree of freedom)",
                                         R_a, on_base.size()));
  const continuum::HstopParameters paper{};
  std::vector<double> y;
  double theta_min = 90.0;
  for (const std::size_t k : on_base) {
    y.push_back(std::tan(hstop[k].theta_stop_deg * deg));
    theta_min = std::min(theta_min, hstop[k].theta_stop_deg);
  }
  auto model = [&](std::span<const double> p, std::size_t i) {
    return law_of(p[0], p[1], 1.0).mu_stop(hstop[on_base[i]].h_stop);
  };
  // theta1 below every stop angle (h_stop is infinite at theta1), A > 0.
  auto fit = least_squares("pouliquen-forterre static branch", {"theta1_deg", "A"},
                           {std::min(paper.theta1_deg, theta_min - 1.0), paper.A}, model, y, {},
                           {{ParameterBound::below, theta_min}, {ParameterBound::above, 0.0}});
  fit.require_converged();
  return fit;
}

}  // namespace

HstopPoint load_hstop_point(const std::filesystem::path& dir) {
  HstopPoint h;
  h.name = dir.filename().string();
  if (h.name.empty()) h.name = dir.parent_path().filename().string();
  const auto case_file = dir / "case.toml", result = dir / "hstop.json";
  for (const auto& f : {case_file, result})
    if (!std::filesystem::is_regular_file(f))
      throw std::runtime_error(fmt::format("h_stop run {}: {} is missing (an h_stop directory holds case.toml and "
                                           "the hstop.json of `basalt hstop`)",
                                           dir.string(), f.string()));
  h.R_a = continuum_scene(load_case(case_file.string())).R_a;
  const auto numbers = read_summary_numbers(result);
  h.theta_stop_deg = get_or_nan(numbers, "theta_stop_deg");
  h.h_stop = get_or_nan(numbers, "h_stop_over_d");
  if (!(h.theta_stop_deg > 0.0 && h.theta_stop_deg < 90.0 && h.h_stop > 0.0))
    throw std::runtime_error(fmt::format("h_stop run {}: {} has no stop (theta_stop_deg = {}, h_stop_over_d = {}; "
                                         "a layer that never stopped gives no point of h_stop)",
                                         dir.string(), result.string(), h.theta_stop_deg, h.h_stop));
  return h;
}

PouliquenCalibration calibrate_pouliquen(const std::vector<TrainingRun>& runs, const std::vector<HstopPoint>& hstop) {
  PouliquenCalibration c;
  auto base_at = [&](double R_a) {
    auto it = std::find_if(c.bases.begin(), c.bases.end(),
                           [&](const auto& b) { return std::abs(b.R_a - R_a) < kSameRoughness; });
    if (it != c.bases.end()) return it;
    c.bases.push_back({});
    c.bases.back().R_a = R_a;
    return c.bases.end() - 1;
  };
  for (std::size_t r = 0; r < runs.size(); ++r) base_at(continuum_scene(runs[r].scene).R_a)->runs.push_back(r);
  for (std::size_t k = 0; k < hstop.size(); ++k) base_at(hstop[k].R_a)->hstop.push_back(k);
  std::sort(c.bases.begin(), c.bases.end(), [](const auto& a, const auto& b) { return a.R_a < b.R_a; });
  const continuum::HstopParameters paper{};
  for (auto& base : c.bases) {
    const bool measured_hstop = !base.hstop.empty();
    const std::size_t needed = measured_hstop ? 2 : 3;
    if (base.runs.size() < needed)
      throw std::runtime_error(fmt::format(
          "calibrate --model pouliquen: roughness {:.4g} has {} steady run(s), at least {} needed ({})", base.R_a,
          base.runs.size(), needed,
          measured_hstop ? "beta, with theta1 and A from its h_stop points, and one degree of freedom"
                         : "two parameters, theta1 and beta, and one degree of freedom"));
    double theta1 = paper.theta1_deg, A = paper.A;
    if (measured_hstop) {
      base.static_fit = fit_static_branch(hstop, base.hstop, base.R_a);
      theta1 = base.static_fit.value("theta1_deg");
      A = base.static_fit.value("A");
    }
    std::vector<FrictionPoint> pts;
    std::vector<double> y;
    double theta_min = 90.0;
    for (const std::size_t r : base.runs) {
      pts.push_back(friction_point(runs[r]));
      y.push_back(std::tan(pts.back().theta_deg * deg));
      theta_min = std::min(theta_min, pts.back().theta_deg);
    }
    if (measured_hstop) {
      auto model = [&](std::span<const double> p, std::size_t i) {
        return law_of(theta1, A, p[0]).mu_dynamic(pts[i].h, pts[i].froude);
      };
      base.fit = least_squares("pouliquen-forterre dynamic branch, h_stop measured", {"beta"}, {0.136}, model, y,
                               {}, {{ParameterBound::above, 0.0}});
      base.fit.require_converged();
      base.law = law_of(theta1, A, base.fit.value("beta"));
    } else {
      auto model = [&](std::span<const double> p, std::size_t i) {
        return law_of(p[0], paper.A, p[1]).mu_dynamic(pts[i].h, pts[i].froude);
      };
      // theta1 below every run's slope (a layer flows above its h_stop curve), beta > 0.
      base.fit = least_squares("pouliquen-forterre dynamic branch", {"theta1_deg", "beta"},
                               {std::min(paper.theta1_deg, theta_min - 1.0), 0.136}, model, y, {},
                               {{ParameterBound::below, theta_min}, {ParameterBound::above, 0.0}});
      base.fit.require_converged();
      base.law = law_of(base.fit.value("theta1_deg"), paper.A, base.fit.value("beta"));
    }
    for (const auto& pt : pts) {
      base.froude.push_back(pt.froude);
      base.theta_residual_deg.push_back(std::atan(base.law.mu_dynamic(pt.h, pt.froude)) / deg - pt.theta_deg);
    }
    for (const std::size_t k : base.hstop)
      base.hstop_residual_deg.push_back(std::atan(base.law.mu_stop(hstop[k].h_stop)) / deg - hstop[k].theta_stop_deg);
  }
  return c;
}

}  // namespace basalt::coupling
