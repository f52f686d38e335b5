// `basalt calibrate --model column_wall`: the column's calibrated wall measured on stored DEM runs
// (calibrate_command.hpp; the physics and the decision are in docs/column-calibrated-wall.md, "The calibrated wall").
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <utility>

#include "basalt/coupling/calibrate_command.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/coupling/solve_command.hpp"

namespace basalt::coupling {
namespace {

// The run's column with its case's options on the calibrated wall of this table.
continuum::ModelResult solve_on_wall(const TrainingRun& run, const continuum::ContinuumScene& scene,
                                     continuum::CalibratedWallTable table) {
  auto o = column_options(run.scene);
  o.base_condition = continuum::BaseCondition::calibrated_wall;
  o.correlation_length_floor = true;  // the calibrated column's L >= d, whatever the run's case says
  o.wall_table = std::move(table);
  return continuum::solve_column(scene, o);
}

// One node (every R_a alike) on the given wall layer.
continuum::ModelResult solve_with_wall(const TrainingRun& run, const continuum::ContinuumScene& scene,
                                       const continuum::CalibratedWallTable& layer, double dilation,
                                       double slip_factor, double layer_work_dissipated) {
  continuum::CalibratedWallTable t = layer;
  t.R_a = {0.0};
  t.dilation = {dilation};
  t.slip_factor = {slip_factor};
  t.layer_work_dissipated = {layer_work_dissipated};
  t.softness_R_a.clear();  // the dilation as given, whatever the run's softness
  t.dilation_per_softness.clear();
  t.base_slip_coefficient.clear();  // the interior only
  t.lowest_layer_temperature_ratio.clear();
  return solve_on_wall(run, scene, std::move(t));
}

// rms of ln(T_column/T_DEM) over the DEM bins centred in the matching window.
double window_T_rms(const TrainingRun& run, const continuum::Profile& p) {
  double s2 = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < run.T_z.size(); ++i) {
    if (run.T_z[i] < kWallWindowLow || run.T_z[i] > kWallWindowHigh) continue;
    s2 += std::pow(std::log(continuum::interpolate(p.z, p.T, run.T_z[i]) / run.T[i]), 2);
    ++n;
  }
  if (n < 2)
    throw std::runtime_error(fmt::format("calibrate --model column_wall: run {} has {} temperature bins "
                                         "centred in [{}, {}] d, at least 2 needed",
                                         run.name, n, kWallWindowLow, kWallWindowHigh));
  return std::sqrt(s2 / n);
}

struct WallNode {
  double dilation, slip_factor, T_rms, slip_needed, layer_work_dissipated;
  double T_interior;  // the column's T at continuum::kInteriorReferenceHeight, for (R2)
};

// (W4) 1 where the run's base holds its lowest grains (the paper's no-slip regime), 0 where they slip.
double layer_work_dissipated_of(const TrainingRun& run) {
  if (!std::isfinite(run.surface_velocity))
    throw std::runtime_error(fmt::format("calibrate --model column_wall: run {} has no lowest bin of d centred at "
                                         "{} d, which the regime test (its surface velocity) needs",
                                         run.name, continuum::kLowestLayerCentre));
  return base_slips(run) ? 0.0 : 1.0;
}

WallNode measure_wall(const TrainingRun& run, const continuum::CalibratedWallTable& layer) {
  const auto scene = continuum_scene(run.scene);
  const double chi = layer_work_dissipated_of(run);
  auto misfit = [&](double dilation) {
    try {
      return window_T_rms(run, solve_with_wall(run, scene, layer, dilation, 1.0, chi).profile);
    } catch (const continuum::NoSteadyFlow&) {
      return std::numeric_limits<double>::infinity();
    } catch (const continuum::ColumnSolveError&) {
      return std::numeric_limits<double>::infinity();
    }
  };
  // Golden section on the dilation, from a dense wall (0) to a dilute one (0.45 below phi*).
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = 0.0, b = 0.45, x1 = b - g * (b - a), x2 = a + g * (b - a);
  double f1 = misfit(x1), f2 = misfit(x2);
  while (b - a > 1e-5) {
    if (f1 <= f2) {
      b = x2, x2 = x1, f2 = f1, x1 = b - g * (b - a), f1 = misfit(x1);
    } else {
      a = x1, x1 = x2, f1 = f2, x2 = a + g * (b - a), f2 = misfit(x2);
    }
  }
  const double dilation = 0.5 * (a + b);
  const auto m = solve_with_wall(run, scene, layer, dilation, 1.0, chi);
  const double T_rms = window_T_rms(run, m.profile);
  if (!std::isfinite(T_rms))
    throw std::runtime_error(fmt::format("calibrate --model column_wall: no column matches run {}", run.name));
  // The slip that puts the column's interior onto the DEM's bins above the wall layer.
  double shift = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < run.u.size(); ++i) {
    if (0.5 * (run.z_lo[i] + run.z_hi[i]) < kWallWindowLow) continue;
    shift += run.u[i] - bin_average(m.profile, run.z_lo[i], run.z_hi[i]);
    ++n;
  }
  if (n == 0) throw std::runtime_error(fmt::format("calibrate --model column_wall: run {} has no velocity bin "
                                                   "above {} d", run.name, kWallWindowLow));
  const double u_wall = m.extras.at("u_wall");  // the slip with slip_factor 1
  const double slip_needed = (u_wall + shift / n) / u_wall;
  if (!std::isfinite(slip_needed))
    throw std::runtime_error(fmt::format("calibrate --model column_wall: run {} gives no finite slip", run.name));
  // An interior faster than the DEM's with no slip at all: the wall does not slip.
  return {dilation, std::max(slip_needed, 0.0), T_rms, slip_needed, chi,
          continuum::interpolate(m.profile.z, m.profile.T, continuum::kInteriorReferenceHeight)};
}

// (W3) measured on the runs whose base slips (calibrate_command.hpp).
void measure_wall_layer(const std::vector<TrainingRun>& runs, ColumnWallCalibration& c) {
  double sum = 0.0, sum2 = 0.0, mass = 0.0;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const auto& run = runs[r];
    if (!base_slips(run)) continue;
    if (!std::isfinite(run.wall_layer_shear_ratio))
      throw std::runtime_error(fmt::format("calibrate --model column_wall: run {} slips but its two lowest bins "
                                           "lack a positive P, T, tau or shear rate (the wall layer)", run.name));
    c.layer_runs.push_back(r);
    sum += run.wall_layer_shear_ratio;
    sum2 += run.wall_layer_shear_ratio * run.wall_layer_shear_ratio;
    mass += run.wall_layer_mass;
  }
  const double n = static_cast<double>(c.layer_runs.size());
  if (n == 0) return;  // no base slips: no wall layer to measure (omega = 1)
  const double mean = sum / n;
  c.table.wall_layer_viscosity = std::min(mean, 1.0);
  c.table.wall_layer_mass = mass / n;
  c.wall_layer_viscosity_sd = n > 1 ? std::sqrt(std::max(0.0, (sum2 - n * mean * mean) / (n - 1))) : 0.0;
}

// The dilation at which the run's column (slip factor and wall layer of the node) carries the
// DEM's u_mean: u_mean grows with the dilation (a more dilute wall slips more and shears faster),
// so a scan in steps of 0.01 brackets it and bisection refines it to 1e-6.
double dilation_carrying_u_mean(const TrainingRun& run, const continuum::CalibratedWallTable& layer,
                                double slip_factor, double layer_work_dissipated) {
  const auto scene = continuum_scene(run.scene);
  auto excess = [&](double dilation) {
    try {
      return solve_with_wall(run, scene, layer, dilation, slip_factor, layer_work_dissipated).summary.u_mean -
             run.u_mean;
    } catch (const continuum::NoSteadyFlow&) {
      return std::numeric_limits<double>::quiet_NaN();
    } catch (const continuum::ColumnSolveError&) {
      return std::numeric_limits<double>::quiet_NaN();
    }
  };
  double a = 0.0, fa = excess(a);
  for (double b = 0.01; b <= 0.45 + 1e-12; b += 0.01) {
    const double fb = excess(b);
    if (std::isfinite(fa) && std::isfinite(fb) && fa * fb <= 0.0) {
      while (b - a > 1e-6) {
        const double m = 0.5 * (a + b), fm = excess(m);
        if (!std::isfinite(fm)) break;
        if (fa * fm <= 0.0) {
          b = m;
        } else {
          a = m, fa = fm;
        }
      }
      return 0.5 * (a + b);
    }
    a = b, fa = fb;
  }
  throw std::runtime_error(fmt::format("calibrate --model column_wall: no wall dilation in [0, 0.45] gives run {} "
                                       "its u_mean {:.4g}", run.name, run.u_mean));
}

// (R1) on the run's lowest bin: C = tan(theta) sqrt(T_b)/u_b, with its standard error from the
// bin's (u and T independent).
std::pair<double, double> measure_base_slip_coefficient(const TrainingRun& run) {
  if (!std::isfinite(run.lowest_u))
    throw std::runtime_error(fmt::format("calibrate --model column_wall: run {} has no lowest bin centred at {} d "
                                         "with a positive u and T (the base slip relation needs bins of d)",
                                         run.name, continuum::kLowestLayerCentre));
  const double tan_t = std::tan(continuum_scene(run.scene).theta_deg * std::numbers::pi / 180.0);
  const double C = tan_t * std::sqrt(run.lowest_T) / run.lowest_u;
  const double rel_err = std::hypot(0.5 * run.lowest_T_err / run.lowest_T, run.lowest_u_err / run.lowest_u);
  return {C, C * rel_err};
}

// (R2) on the run's lowest bin: r = T_b / T_interior, with its standard error from the bin's (the
// column's T at the reference height is the node's, fitted on many bins).
std::pair<double, double> measure_lowest_layer_temperature_ratio(const TrainingRun& run, double T_interior) {
  if (!(run.lowest_T > 0.0) || !(T_interior > 0.0))
    throw std::runtime_error(fmt::format("calibrate --model column_wall: run {} has no positive T in its lowest bin "
                                         "or none in its column at {} d", run.name, continuum::kInteriorReferenceHeight));
  const double r = run.lowest_T / T_interior;
  return {r, r * run.lowest_T_err / run.lowest_T};
}

}  // namespace

double wall_softness_of(const TrainingRun& run) { return continuum::base_softness(continuum_scene(run.scene)); }

std::vector<WallSoftnessMeasurement> calibrate_wall_softness(const std::vector<TrainingRun>& runs,
                                                             const std::vector<TrainingRun>& softness_runs,
                                                             ColumnWallCalibration& c) {
  std::vector<WallSoftnessMeasurement> out;
  if (softness_runs.empty()) return out;
  auto& t = c.table;
  double sum = 0.0;
  for (const std::size_t r : c.run_of_node) sum += wall_softness_of(runs[r]);
  t.reference_softness = sum / static_cast<double>(c.run_of_node.size());
  std::vector<std::pair<double, double>> nodes;  // (R_a, d dilation / d kappa)
  for (const auto& s : softness_runs) {
    const double R_a = continuum_scene(s.scene).R_a;
    std::size_t i = 0;
    while (i < t.R_a.size() && std::abs(t.R_a[i] - R_a) > 1e-6) ++i;
    if (i == t.R_a.size())
      throw std::runtime_error(fmt::format("calibrate --model column_wall: softness run {} has roughness {}, "
                                           "which no training run has", s.name, R_a));
    for (const auto& m : out)
      if (m.node == i)
        throw std::runtime_error(fmt::format("calibrate --model column_wall: two softness runs at roughness {}; "
                                             "one per roughness", R_a));
    const TrainingRun& node_run = runs[c.run_of_node[i]];
    WallSoftnessMeasurement m;
    m.node = i;
    m.softness = wall_softness_of(s);
    m.node_softness = wall_softness_of(node_run);
    if (!(std::abs(m.softness - m.node_softness) > 1e-3 * m.node_softness))
      throw std::runtime_error(fmt::format("calibrate --model column_wall: softness run {} has the softness of "
                                           "run {} ({:.4g}); it needs another softness (other particles or another depth)",
                                           s.name, node_run.name, m.softness));
    m.dilation = dilation_carrying_u_mean(s, t, t.slip_factor[i], t.layer_work_dissipated[i]);
    m.node_dilation = dilation_carrying_u_mean(node_run, t, t.slip_factor[i], t.layer_work_dissipated[i]);
    nodes.emplace_back(t.R_a[i], (m.dilation - m.node_dilation) / (m.softness - m.node_softness));
    out.push_back(m);
  }
  std::sort(nodes.begin(), nodes.end());
  for (const auto& [R_a, k] : nodes) {
    t.softness_R_a.push_back(R_a);
    t.dilation_per_softness.push_back(k);
  }
  return out;
}

continuum::ModelResult solve_calibrated_wall(const TrainingRun& run, const continuum::CalibratedWallTable& t) {
  return solve_on_wall(run, continuum_scene(run.scene), t);
}

ColumnWallCalibration calibrate_column_wall(const std::vector<TrainingRun>& runs) {
  if (runs.empty()) throw std::invalid_argument("calibrate: no training runs");
  std::vector<std::pair<double, std::size_t>> by_roughness;
  for (std::size_t r = 0; r < runs.size(); ++r)
    by_roughness.emplace_back(continuum_scene(runs[r].scene).R_a, r);
  std::sort(by_roughness.begin(), by_roughness.end());
  ColumnWallCalibration c;
  measure_wall_layer(runs, c);
  for (const auto& [R_a, r] : by_roughness) {
    if (!c.table.R_a.empty() && !(R_a > c.table.R_a.back()))
      throw std::runtime_error(fmt::format("calibrate --model column_wall: runs {} and {} have the same "
                                           "roughness {}; one run per roughness",
                                           runs[c.run_of_node.back()].name, runs[r].name, R_a));
    const WallNode w = measure_wall(runs[r], c.table);
    c.table.R_a.push_back(R_a);
    c.table.dilation.push_back(w.dilation);
    c.table.slip_factor.push_back(w.slip_factor);
    c.table.layer_work_dissipated.push_back(w.layer_work_dissipated);
    c.run_of_node.push_back(r);
    c.T_rms.push_back(w.T_rms);
    c.slip_needed.push_back(w.slip_needed);
    const auto [C, C_err] = measure_base_slip_coefficient(runs[r]);
    c.table.base_slip_coefficient.push_back(C);
    c.base_slip_coefficient_err.push_back(C_err);
    const auto [ratio, ratio_err] = measure_lowest_layer_temperature_ratio(runs[r], w.T_interior);
    c.table.lowest_layer_temperature_ratio.push_back(ratio);
    c.lowest_layer_temperature_ratio_err.push_back(ratio_err);
  }
  return c;
}

}  // namespace basalt::coupling
