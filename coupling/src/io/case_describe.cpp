// Derived quantities of a case (base geometry, particle-count estimates, the Hertz contact
// time) and describe_case, the resolved scene that `basalt check` prints.
#include <cmath>
#include <numbers>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "basalt/continuum/closures.hpp"
#include "basalt/continuum/scene.hpp"
#include "basalt/coupling/case.hpp"
#include "basalt/coupling/output.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/coupling/solve_command.hpp"
#include "basalt/dem/base.hpp"
#include "basalt/dem/contact_law.hpp"
#include "basalt/dem/simd.hpp"

namespace basalt::coupling {

namespace {
constexpr double kSqrt3 = std::numbers::sqrt3;
constexpr double kPi = std::numbers::pi;
constexpr double kMaxBaseSpheresMeasuredByCheck = 1e5;
}  // namespace

// ==== derived quantities ========================================================================
// Derived quantities of a case: base geometry (paper section 2.2), particle-count estimates and
// the Hertz contact time. Pure functions; the formulas are explained in docs/case-format.md.

double lattice_areal_density(double spacing) {
  // One particle per rhombic cell of area (sqrt3/2) a^2, a = (1+eps) d_b.
  return 2.0 / (kSqrt3 * (1.0 + spacing) * (1.0 + spacing));
}

double min_random_roughness(double size_ratio) {
  return random_roughness(dem::kRandomBaseMaxCoverage / (kPi / 4.0), size_ratio);
}

double roughness_angle_deg(double roughness) {
  return continuum::roughness_angle(roughness) * 180.0 / kPi;
}

double hertz_contact_time(double d_p, double density, double youngs_modulus,
                          double poisson_ratio, double impact_speed) {
  const double m = density * kPi * d_p * d_p * d_p / 6.0;
  const double e_eff = youngs_modulus / (2.0 * (1.0 - poisson_ratio * poisson_ratio));
  // m* = m/2 and R* = R R/(R + R) = d_p/4 of two identical spheres; the engine's own law
  return dem::hertz_contact_time(0.5 * m, 0.25 * d_p, e_eff, impact_speed);
}

CaseDerived derive(const Case& c) {
  CaseDerived out;
  const auto& p = c.particles;
  const auto& b = c.base;
  const auto& f = c.flow;
  out.roughness = b.roughness;
  out.spacing = b.spacing;
  if (b.kind != BaseKind::flat) {
    out.d_b = p.d / b.size_ratio;
    out.max_spacing = max_lattice_spacing(b.size_ratio);
    out.psi_deg = roughness_angle_deg(b.roughness);
    out.base_areal_density = b.areal_density;
    out.base_coverage = b.areal_density * kPi / 4.0;
    out.n_base_estimate = b.areal_density * f.L_over_d * f.W_over_d * b.size_ratio * b.size_ratio;
  }
  out.mean_particle_volume = mean_particle_volume(p.d, p.size_spread);
  // a finite release fills its block only
  const double filled_length = f.release.present() ? f.release.to_x_over_d - f.release.from_x_over_d : f.L_over_d;
  const double box = filled_length * f.W_over_d * f.H_over_d * p.d * p.d * p.d;
  out.n_flow_estimate = kFillPacking * box / out.mean_particle_volume;
  out.d_min = (1.0 - p.size_spread) * p.d;
  out.contact_time = hertz_contact_time(out.d_min, p.density, p.youngs_modulus, p.poisson_ratio,
                                        c.dem.max_impact_speed);
  out.steps_per_contact = out.contact_time / c.dem.dt;
  out.hold_up_over_d =
      c.continuum.hold_up_given ? c.continuum.hold_up_over_d : kFillPacking * f.H_over_d;
  return out;
}


// ==== describe_case =============================================================================
// describe_case: the resolved scene as `basalt check` prints it. Every default is shown with the
// value in force, every derived quantity with the formula it came from, so a user can see
// exactly what a run will do before it starts.


namespace {

std::string models_list(const Case::Continuum& c) {
  std::string s;
  for (auto m : c.models) {
    if (!s.empty()) s += ", ";
    s += to_string(m);
  }
  return s;
}

void line(std::string& out, std::string_view key, const std::string& value,
          std::string_view note = "") {
  out += fmt::format("  {:<22} {}", key, value);
  if (!note.empty()) out += fmt::format("   # {}", note);
  out += '\n';
}

std::string g(double x) { return fmt::format("{:.6g}", x); }

}  // namespace

std::string describe_case(const Case& c) {
  const CaseDerived dv = derive(c);
  const auto& p = c.particles;
  const auto& b = c.base;
  const auto& f = c.flow;
  const auto& m = c.dem;
  std::string out;
  out += fmt::format("case \"{}\" ({})\n", c.name, c.source);

  out += "[particles]\n";
  line(out, "d", g(p.d) + " m");
  line(out, "size_spread", g(p.size_spread), fmt::format("diameters uniform in [{}, {}] m",
                                                        g(dv.d_min), g((1 + p.size_spread) * p.d)));
  line(out, "density", g(p.density) + " kg/m^3");
  line(out, "youngs_modulus", g(p.youngs_modulus) + " Pa");
  line(out, "poisson_ratio", g(p.poisson_ratio));
  line(out, "restitution", g(p.restitution), "flow-flow e_n");
  line(out, "friction", g(p.friction), "mu_p");

  out += "[base]\n";
  line(out, "kind", std::string(to_string(b.kind)));
  if (b.kind == BaseKind::flat) {
    line(out, "roughness", "0", "R_a of a flat frictional plane");
  } else {
    const auto from = [&](RoughnessInput which) {
      return b.given == which ? std::string("given") : std::string("derived");
    };
    line(out, "size_ratio", g(b.size_ratio), fmt::format("r = d/d_b, d_b = {} m", g(dv.d_b)));
    if (b.kind == BaseKind::lattice) {
      line(out, "spacing", g(b.spacing),
           from(RoughnessInput::spacing) + fmt::format(" epsilon; allowed [0, {}] for this r",
                                                       g(dv.max_spacing)));
      line(out, "roughness", g(b.roughness),
           from(RoughnessInput::roughness) + " R_a = (4/3)((1+eps)/(1+r))^2");
      if (b.second_from_over_d > 0)
        line(out, "stretch", fmt::format("from x = {} d, R_a = {}", g(b.second_from_over_d), g(b.second_roughness)),
             "a second lattice to the end of the box (its spacing fitted to the width)");
    } else {
      line(out, "areal_density", g(b.areal_density),
           from(RoughnessInput::areal_density) + " base particles per d_b^2");
      line(out, "roughness", g(b.roughness),
           from(RoughnessInput::roughness) + " target mean R_a = 1/(2 n A_m), "
                                             "A_m = (3 sqrt3/16)(1+r)^2 d_b^2");
      line(out, "equivalent spacing", g(b.spacing), "epsilon of the lattice with the same mean R_a");
      // Measuring builds the base; `check` stays quick on a box of millions of base spheres.
      if (dv.n_base_estimate <= kMaxBaseSpheresMeasuredByCheck) {
        const dem::RoughnessStats ra = base_roughness(c);
        line(out, "measured roughness", fmt::format("{} +- {}", g(ra.mean), g(ra.stddev)),
             "mean and standard deviation of R_a^i of the base this case builds (seed, box)");
        line(out, "effective roughness", g(continuum::effective_roughness(ra.mean, ra.stddev)),
             "mean + sigma: the R_a the continuum models take (docs/nonlocal_model.md)");
      } else {
        line(out, "effective roughness", "measured when a model or the DEM builds the base",
             fmt::format("about {:.3g} base spheres: more than `check` builds", dv.n_base_estimate));
      }
      line(out, "generator",
           dv.base_coverage <= dem::kRandomSequentialMaxCoverage ? "random sequential addition"
                                                                 : "overlap relaxation",
           "the spheres stand on a floor at z = -d_b that holds what falls into a gap");
    }
    line(out, "psi", g(dv.psi_deg) + " deg", "roughness angle, sin psi = sqrt(3 R_a/4)");
    line(out, "coverage", g(dv.base_coverage), "base area covered by base particle sections");
  }
  line(out, "wall_friction", g(b.wall_friction), "mu_pw of flow-base contacts");
  line(out, "restitution", g(b.restitution), "e_n of flow-base contacts");

  out += "[flow]\n";
  line(out, "theta_deg", g(f.theta_deg));
  line(out, "H_over_d", g(f.H_over_d), fmt::format("H = {} m", g(f.H_over_d * p.d)));
  line(out, "L_over_d", g(f.L_over_d), fmt::format("L = {} m", g(f.L_over_d * p.d)));
  line(out, "W_over_d", g(f.W_over_d), fmt::format("W = {} m", g(f.W_over_d * p.d)));

  out += "[dem]\n";
  line(out, "dt", g(m.dt) + " s");
  line(out, "max_impact_speed", g(m.max_impact_speed) + " m/s", "dt is checked for it; a flow start's impacts are held to it");
  line(out, "t_max", g(m.t_max) + " s", fmt::format("{} steps at most", g(m.t_max / m.dt)));
  line(out, "seed", fmt::format("{}", m.seed));
  line(out, "threads", fmt::format("{}", m.threads), m.threads == 0 ? "OpenMP default" : "");
  line(out, "simd", dem::simd_level_name(m.simd), dem::simd_report(m.simd));
  line(out, "steady_window", g(m.steady_window) + " s");
  line(out, "steady_blocks", fmt::format("{}", m.steady_blocks),
       fmt::format("KE trend fitted over {} s, held for {} s", g(m.steady_blocks * m.steady_window),
                   g(m.steady_window)));
  line(out, "steady_tolerance", g(m.steady_tolerance));
  line(out, "average_time", g(m.average_time) + " s");
  line(out, "sample_interval", g(m.sample_interval) + " s");
  line(out, "checkpoint_interval", g(m.checkpoint_interval) + " s");
  line(out, "start", std::string(to_string(m.start)));
  if (m.start == DemStart::profile) line(out, "start_profile", m.start_profile);
  if (m.start == DemStart::state) line(out, "start_state", m.start_state);
  line(out, "target_error", g(m.target_error), m.target_error > 0 ? "stop averaging when every bin's u and T errors are below it" : "off");

  const auto& cc = c.continuum;
  out += "[continuum]\n";
  line(out, "models", models_list(cc));
  line(out, "hold_up_over_d", g(dv.hold_up_over_d),
       cc.hold_up_given ? "given" : fmt::format("default {} x H_over_d", kFillPacking));
  line(out, "alpha", g(cc.alpha));
  line(out, "beta", g(cc.beta));
  line(out, "berzi_lambda", cc.berzi_lambda ? "true" : "false");
  line(out, "kinetic_phi_c", g(cc.kinetic_phi_c), "pole of g0 (calibrated: cases/calibration/kinetic.toml)");
  line(out, "column.mesh_density", g(cc.column.mesh_density));
  line(out, "column.max_nodes", fmt::format("{}", cc.column.max_nodes));
  line(out, "column.tolerance", g(cc.column.tolerance));
  line(out, "column.m_eps", g(cc.column.m_eps));
  line(out, "column.base_condition",
       cc.column.base_condition == continuum::BaseCondition::calibrated_wall ? "calibrated_wall" : "energy_flux",
       "wall state measured on the DEM, or slip law + base energy flux");
  const auto& wall = continuum::calibrated_wall_table();
  line(out, "column.wall_R_a", toml_number_array(wall.R_a), "calibrated wall nodes (cases/calibration/column_wall.toml)");
  line(out, "column.wall_dilation", toml_number_array(wall.dilation), "phi* - phi_w");
  line(out, "column.wall_slip_factor", toml_number_array(wall.slip_factor), "u_w = factor l_s0 gammadot_w");
  line(out, "column.wall_layer_viscosity", g(wall.wall_layer_viscosity), "factor on f2 in the wall layer (W3)");
  line(out, "column.wall_layer_mass", g(wall.wall_layer_mass), "mass of the wall layer (d)");
  line(out, "column.wall_base_slip_coefficient", toml_number_array(wall.base_slip_coefficient),
       "(R1) tan(theta) = C u_b/sqrt(T_b) in the lowest layer");
  line(out, "column.wall_lowest_layer_temperature_ratio", toml_number_array(wall.lowest_layer_temperature_ratio),
       "(R2) T_b = r T(2.5 d) in the lowest layer");
  line(out, "column.wall_layer_work_dissipated", toml_number_array(wall.layer_work_dissipated),
       "(W4) share of the layer's extra shear work dissipated in place");
  line(out, "column.wall_softness_R_a", toml_number_array(wall.softness_R_a), "where the softness slope was measured");
  line(out, "column.wall_dilation_per_softness", toml_number_array(wall.dilation_per_softness),
       "d dilation / d kappa, kappa = (P_w/E*)^(2/3)");
  line(out, "column.wall_reference_softness", g(wall.reference_softness), "kappa of the calibration runs");
  {
    const auto scene = continuum_scene(c);
    const double kappa = continuum::base_softness(scene);
    line(out, "column.wall_softness", g(kappa),
         fmt::format("this case's kappa at the base; dilation here {}",
                     g(continuum::calibrated_wall_state(wall, scene.R_a, kappa).dilation)));
  }
  line(out, "column.base_energy",
       cc.column.base_energy == continuum::BaseEnergyModel::maxwellian_bumpy ? "maxwellian_bumpy" : "reconstructed_richman",
       "bumpy base (R_a > 0)");
  line(out, "column.frictional_base_restitution", cc.column.frictional_base_restitution ? "true" : "false");
  line(out, "column.correlation_length_floor", column_options(c).correlation_length_floor ? "true" : "false",
       cc.column.correlation_length_floor ? "as set" : "L >= d with the calibrated wall, the paper's L with the energy flux");
  line(out, "nonlocal.A", g(cc.nonlocal.A), "xi = A d / sqrt(mu - mu_s)");
  line(out, "nonlocal.wall_slip_factor", g(cc.nonlocal.wall_slip_factor), "lambda: l_w = lambda l_s0 (1 - R_a/R_c)");
  line(out, "nonlocal.critical_roughness", g(cc.nonlocal.critical_roughness), "R_c");
  line(out, "nonlocal.wall_fluidity_rough", g(cc.nonlocal.wall_fluidity_rough), "G_0");
  line(out, "nonlocal.wall_fluidity_slip", g(cc.nonlocal.wall_fluidity_slip), "G_1");

  const auto& o = c.output;
  out += "[output]\n";
  line(out, "bin_over_d", g(o.bin_over_d));
  line(out, "kernel_width_over_d", g(o.kernel_width_over_d));
  line(out, "snapshot_interval", g(o.snapshot_interval) + " s", o.snapshot_interval == 0 ? "none" : "");
  line(out, "snapshot_format", std::string(to_string(o.snapshot_format)));
  line(out, "snapshot_base", o.snapshot_base ? "true" : "false");
  line(out, "plot", o.plot ? "true" : "false");

  out += "derived\n";
  line(out, "flow particles", fmt::format("{:.0f}", dv.n_flow_estimate),
       fmt::format("estimate {} L W H / V_mean, V_mean = (pi/6) d^3 (1+s^2) = {} m^3",
                   kFillPacking, g(dv.mean_particle_volume)));
  line(out, "base particles", fmt::format("{:.0f}", dv.n_base_estimate),
       b.kind == BaseKind::flat ? "flat plane" : "estimate n L W / d_b^2");
  line(out, "contact time", g(dv.contact_time) + " s",
       fmt::format("Hertz, two spheres of d_min = {} m at {} m/s", g(dv.d_min), c.dem.max_impact_speed));
  line(out, "steps per contact", fmt::format("{:.3g}", dv.steps_per_contact),
       fmt::format("t_c/dt, must be >= {}", kMinStepsPerContact));
  if (!c.series.name.empty()) {
    out += "[series]\n";
    line(out, "name", c.series.name);
    if (!c.series.row.empty()) line(out, "row", c.series.row);
    if (c.series.table_R_a >= 0) line(out, "table_R_a", g(c.series.table_R_a));
  }
  return out;
}

}  // namespace basalt::coupling
