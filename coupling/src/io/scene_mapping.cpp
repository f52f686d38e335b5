#include "basalt/coupling/scene_mapping.hpp"

#include <fmt/format.h>

#include <omp.h>

#include <cmath>
#include <numbers>

#include "basalt/dem/contact_law.hpp"

namespace basalt::coupling {

dem::RoughnessStats base_roughness(const Case& c) {
  dem::RoughnessStats r;
  if (c.base.kind == BaseKind::flat) return r;
  if (c.base.kind == BaseKind::lattice) {
    // R_a of a lattice is exact (its box is adjusted to the period), its R_a^i all equal
    r.mean = c.base.roughness;
    return r;
  }
  // A random base is the realisation the DEM of this case stands on: the same builder, box and seed.
  return dem::build_chute_base(dem_material(c), dem_base(c), dem_flow(c), c.dem.seed).roughness;
}

continuum::KineticParameters kinetic_parameters(const Case& c) {
  continuum::KineticParameters k;
  k.e_n = c.particles.restitution;
  k.mu_p = c.particles.friction;
  k.berzi_lambda = c.continuum.berzi_lambda;
  k.phi_c = c.continuum.kinetic_phi_c;
  return k;
}

continuum::ContinuumScene continuum_scene(const Case& c) {
  continuum::ContinuumScene s;
  s.theta_deg = c.flow.theta_deg;
  s.hold_up = derive(c).hold_up_over_d;
  const dem::RoughnessStats ra = base_roughness(c);
  s.R_a_mean = ra.mean;
  s.R_a_spread = ra.stddev;
  s.R_a = continuum::effective_roughness(ra.mean, ra.stddev);
  s.base = c.base.kind == BaseKind::flat     ? continuum::BaseGeometry::flat
           : c.base.kind == BaseKind::random ? continuum::BaseGeometry::random
                                             : continuum::BaseGeometry::lattice;
  s.mu_pw = c.base.wall_friction;
  s.e_n_base = c.base.restitution;
  s.kinetic = kinetic_parameters(c);
  const double E_star = dem::mix_pair(dem_material(c), c.particles.restitution, c.particles.friction,
                                      dem::DampingModel::closed_form).E_star;  // flow-flow pair
  s.stiffness = E_star / (c.particles.density * 9.81 * c.particles.d);  // the engine's g
  s.size_spread = c.particles.size_spread;
  if (c.base.kind != BaseKind::flat) s.size_ratio = c.base.size_ratio;
  return s;
}

continuum::LocalModelParameters local_parameters(const Case& c) {
  continuum::LocalModelParameters p;
  p.alpha = c.continuum.alpha;
  p.beta = c.continuum.beta;
  p.slip_height = 0.5 * c.output.bin_over_d;  // centre of the lowest bin, where u_b is read
  p.wall = c.continuum.local_wall;
  return p;
}

continuum::NonlocalModelParameters nonlocal_parameters(const Case& c) {
  continuum::NonlocalModelParameters p;
  p.closure = c.continuum.nonlocal;  // T from the kinetic theory's alpha at the slope (NaN)
  p.wall = c.continuum.nonlocal_wall;
  return p;
}

dem::Material dem_material(const Case::Particles& p) {
  dem::Material m;
  m.d = p.d;
  m.size_spread = p.size_spread;
  m.density = p.density;
  m.youngs_modulus = p.youngs_modulus;
  m.poisson_ratio = p.poisson_ratio;
  m.restitution = p.restitution;
  m.friction = p.friction;
  return m;
}

dem::Material dem_material(const Case& c) { return dem_material(c.particles); }

dem::BaseSpec dem_base(const Case& c) { return dem_base(c.base); }

dem::BaseSpec dem_base(const Case::Base& base) {
  dem::BaseSpec b;
  switch (base.kind) {
    case BaseKind::flat: b.kind = dem::BaseKind::flat; break;
    case BaseKind::lattice: b.kind = dem::BaseKind::lattice; break;
    case BaseKind::random: b.kind = dem::BaseKind::random; break;
  }
  b.size_ratio = base.size_ratio > 0 ? base.size_ratio : 1.0;
  if (base.kind == BaseKind::lattice) b.spacing = base.spacing;
  if (base.kind == BaseKind::random) {
    b.roughness = base.roughness;
    // areal density per d_b^2 -> covered area fraction N pi d_b^2/4 / A
    b.areal_fraction = base.areal_density * std::numbers::pi / 4.0;
  }
  b.wall_friction = base.wall_friction;
  // docs/case-format.md: base.wall_friction is the friction of every flow-base contact, the
  // flat plane's and the base particles' alike.
  b.particle_friction = base.wall_friction;
  b.restitution = base.restitution;
  b.second_from_over_d = base.second_from_over_d;
  b.second_roughness = base.second_roughness;
  return b;
}

ContactSample to_contact_sample(const dem::ContactRecord& r) {
  ContactSample s;
  s.i = r.i;
  s.base = r.kind != dem::ContactKind::flow_flow;
  for (int a = 0; a < 3; ++a) {
    s.force[a] = r.f[a];
    s.branch[a] = r.branch_j[a] - r.branch_i[a];
  }
  return s;
}

dem::FlowSpec dem_flow(const Case& c) {
  dem::FlowSpec f{c.flow.theta_deg, c.flow.H_over_d, c.flow.L_over_d, c.flow.W_over_d};
  if (c.flow.release.present()) {
    f.release_from_over_d = c.flow.release.from_x_over_d;
    f.release_to_over_d = c.flow.release.to_x_over_d;
    f.outflow_from_over_d = c.flow.release.outflow_from_over_d;
  }
  return f;
}

dem::RunSpec dem_run(const Case& c, const std::filesystem::path& out) {
  dem::RunSpec r;
  r.dt = c.dem.dt;
  r.t_max = c.dem.t_max;
  r.seed = c.dem.seed;
  r.threads = c.dem.threads > 0 ? c.dem.threads : omp_get_max_threads();  // 0: OpenMP default
  r.simd = c.dem.simd;
  r.steady_window = c.dem.steady_window;
  r.steady_blocks = c.dem.steady_blocks;
  r.steady_tolerance = c.dem.steady_tolerance;
  r.sample_every = std::max(1, static_cast<int>(std::lround(c.dem.sample_interval / c.dem.dt)));
  r.checkpoint_interval = c.dem.checkpoint_interval;
  r.checkpoint_path = (out / "checkpoint.bin").string();
  // One rule for the whole program: the case check (docs/case-format.md, "Time step").
  r.min_steps_per_contact = kMinStepsPerContact;
  r.max_impact_speed = c.dem.max_impact_speed;
  return r;
}

dem::SnapshotSpec dem_snapshots(const Case& c, const std::filesystem::path& out) {
  dem::SnapshotSpec s;
  s.dir = (out / "snapshots").string();
  s.interval = c.output.snapshot_interval;
  s.format = c.output.snapshot_format == SnapshotFormat::lammps ? dem::SnapshotFormat::lammps
                                                                 : dem::SnapshotFormat::vtu;
  s.include_base = c.output.snapshot_base;
  return s;
}

std::string dem_scene_tag(const Case& c) {
  const auto& p = c.particles;
  const auto& b = c.base;
  const auto& f = c.flow;
  std::string base = fmt::format("base={}", to_string(b.kind));
  if (b.kind != BaseKind::flat)
    base += fmt::format(" r={:.12g} {}", b.size_ratio,
                        b.kind == BaseKind::lattice ? fmt::format("eps={:.12g}", b.spacing)
                                                    : fmt::format("n={:.12g}", b.areal_density));
  if (b.second_from_over_d > 0)
    base += fmt::format(" then from x/d={:.12g} R_a={:.12g}", b.second_from_over_d, b.second_roughness);
  if (f.release.present())
    base += fmt::format("; release x/d={:.12g}..{:.12g} out {:.12g}", f.release.from_x_over_d, f.release.to_x_over_d,
                        f.release.outflow_from_over_d);
  return fmt::format(
      "d={:.12g}; size_spread={:.12g}; density={:.12g}; E={:.12g}; nu={:.12g}; e_n={:.12g}; "
      "mu_p={:.12g}; {}; mu_pw={:.12g}; e_n_base={:.12g}; theta_deg={:.12g}; H/d={:.12g}; "
      "L/d={:.12g}; W/d={:.12g}; dt={:.12g}; seed={}",
      p.d, p.size_spread, p.density, p.youngs_modulus, p.poisson_ratio, p.restitution, p.friction,
      base, b.wall_friction, b.restitution, f.theta_deg, f.H_over_d, f.L_over_d, f.W_over_d,
      c.dem.dt, c.dem.seed);
}

}  // namespace basalt::coupling
