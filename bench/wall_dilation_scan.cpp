// The calibrated wall's dilation that a stored DEM run asks for, and the contact time at that
// wall (docs/validation-campaign-models.md, "The wall and the particles' stiffness").
//
// For each run the column is solved at the DEM's hold-up with the table's slip factor and wall
// layer, and a single dilation delta scanned over [from, to]; each row gives the column's u_mean
// against the DEM's, its wall slip u_w and the flow-base contact number
//   Pi = t_c(u_w) u_w / ((1 + eps) d_b),
// the Hertz contact time of a flow sphere on a fixed base sphere at the impact speed u_w (the
// engine's law, dem::hertz_contact_time) against the time the grains at the base surface take
// to pass one base sphere. Rigid particles have Pi = 0. bench/wall_contact_time.py reads the
// rows. A run is RUN_DIR (case.toml, dem/summary.json) or RUN_DIR:CASE.toml, the latter to solve
// another case (its particles, say) at RUN_DIR's hold-up.
//
//   basalt_wall_dilation_scan FROM TO STEP RUN[:CASE] ... > scan.csv
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>

#include "basalt/continuum/column.hpp"
#include "basalt/coupling/case.hpp"
#include "basalt/coupling/profile_reader.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/coupling/solve_command.hpp"
#include "basalt/dem/contact_law.hpp"

using namespace basalt;

namespace {

// Flow sphere (diameter d) on a fixed base sphere (d_b): m* = m, R* = R R_b/(R + R_b).
// E* is the engine's mixing of the pair (dem::mix_pair; the damping model does not enter it).
double contact_number(const coupling::Case& c, double u_w) {
  const auto& p = c.particles;
  const coupling::CaseDerived g = coupling::derive(c);
  if (!(g.d_b > 0)) return 0.0;  // flat base: no bumps to pass
  const double m = p.density * std::numbers::pi / 6.0 * p.d * p.d * p.d;
  const double R = 0.5 * p.d, R_b = 0.5 * g.d_b;
  const double E_star = dem::mix_pair(coupling::dem_material(c), c.base.restitution, c.base.wall_friction,
                                      dem::DampingModel::closed_form).E_star;
  const double v = std::max(u_w, 1e-9) * std::sqrt(9.81 * p.d);  // u_w in sqrt(g d)
  const double t_c = dem::hertz_contact_time(m, R * R_b / (R + R_b), E_star, v);
  return t_c * v / ((1.0 + g.spacing) * g.d_b);
}

}  // namespace

int main(int argc, char** argv) try {
  if (argc < 5) {
    std::fprintf(stderr, "usage: %s FROM TO STEP RUN_DIR[:CASE.toml] ...\n", argv[0]);
    return 2;
  }
  const double from = std::stod(argv[1]), to = std::stod(argv[2]), step = std::stod(argv[3]);
  std::printf("run,case,youngs_modulus,theta_deg,H_over_d,hold_up,dem_u_mean,delta,status,u_mean,u_w,Pi\n");
  for (int a = 4; a < argc; ++a) {
    const std::string arg = argv[a];
    const auto colon = arg.find(':');
    const std::string dir = arg.substr(0, colon);
    const std::string case_file = colon == std::string::npos ? dir + "/case.toml" : arg.substr(colon + 1);
    const coupling::Case c = coupling::load_case(case_file, {});
    continuum::ContinuumScene scene = coupling::continuum_scene(c);
    const std::string summary_file = dir + "/dem/summary.json";
    const auto dem = coupling::read_summary_numbers(summary_file);
    scene.hold_up = coupling::get_or_nan(dem, "hold_up");
    const double dem_u_mean = coupling::get_or_nan(dem, "u_mean");
    if (!(scene.hold_up > 0) || !std::isfinite(dem_u_mean))
      throw std::runtime_error(summary_file + ": no DEM run (hold_up and u_mean needed)");
    const continuum::ColumnOptions base_options = coupling::column_options(c);
    const double slip = continuum::calibrated_wall_state(base_options.wall_table, scene.R_a).slip_factor;
    for (double delta = from; delta <= to + 1e-9; delta += step) {
      continuum::ColumnOptions o = base_options;
      o.wall_table.R_a = {scene.R_a};
      o.wall_table.dilation = {delta};
      o.wall_table.slip_factor = {slip};
      std::printf("%s,%s,%.6g,%.6g,%.6g,%.6g,%.6g,%.5f,", dir.c_str(), case_file.c_str(),
                  c.particles.youngs_modulus, scene.theta_deg, c.flow.H_over_d, scene.hold_up,
                  dem_u_mean, delta);
      try {
        const continuum::ModelResult r = continuum::solve_column(scene, o);
        const double u_w = r.extras.at("u_wall");
        std::printf("converged,%.6g,%.6g,%.6g\n", r.summary.u_mean, u_w, contact_number(c, u_w));
      } catch (const std::exception&) {
        std::printf("no_solution,,,\n");
      }
    }
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "basalt_wall_dilation_scan: %s\n", e.what());
  return 1;
}
