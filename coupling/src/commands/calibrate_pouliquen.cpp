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
#include "basalt/coupling/scene_mapping.hpp"

namespace basalt::coupling {
namespace {

constexpr double deg = std::numbers::pi / 180.0;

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

continuum::shallow::PouliquenForterreFriction law_with(std::span<const double> p) {
  continuum::shallow::PouliquenForterreFriction f;
  f.hstop.theta1_deg = p[0];
  f.theta3_deg = p[0];
  f.beta = p[1];
  return f;
}

}  // namespace

PouliquenCalibration calibrate_pouliquen(const std::vector<TrainingRun>& runs) {
  PouliquenCalibration c;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const double R_a = continuum_scene(runs[r].scene).R_a;
    auto it = std::find_if(c.bases.begin(), c.bases.end(),
                           [&](const auto& b) { return std::abs(b.R_a - R_a) < 1e-6; });
    if (it == c.bases.end()) {
      c.bases.push_back({});
      it = c.bases.end() - 1;
      it->R_a = R_a;
    }
    it->runs.push_back(r);
  }
  std::sort(c.bases.begin(), c.bases.end(), [](const auto& a, const auto& b) { return a.R_a < b.R_a; });
  const continuum::HstopParameters paper{};
  for (auto& base : c.bases) {
    if (base.runs.size() < 3)
      throw std::runtime_error(fmt::format("calibrate --model pouliquen: roughness {:.4g} has {} run(s), at least 3 "
                                           "needed (two parameters, theta1 and beta, and one degree of freedom)",
                                           base.R_a, base.runs.size()));
    std::vector<FrictionPoint> pts;
    std::vector<double> y;
    double theta_min = 90.0;
    for (const std::size_t r : base.runs) {
      pts.push_back(friction_point(runs[r]));
      y.push_back(std::tan(pts.back().theta_deg * deg));
      theta_min = std::min(theta_min, pts.back().theta_deg);
    }
    auto model = [&](std::span<const double> p, std::size_t i) {
      return law_with(p).mu_dynamic(pts[i].h, pts[i].froude);
    };
    // theta1 below every run's slope (a layer flows above its h_stop curve), beta > 0.
    base.fit = least_squares("pouliquen-forterre dynamic branch", {"theta1_deg", "beta"},
                             {std::min(paper.theta1_deg, theta_min - 1.0), 0.136}, model, y, {},
                             {{ParameterBound::below, theta_min}, {ParameterBound::above, 0.0}});
    base.fit.require_converged();
    const auto law = law_with(base.fit.values);
    for (const auto& pt : pts) {
      base.froude.push_back(pt.froude);
      base.theta_residual_deg.push_back(std::atan(law.mu_dynamic(pt.h, pt.froude)) / deg - pt.theta_deg);
    }
  }
  return c;
}

}  // namespace basalt::coupling
