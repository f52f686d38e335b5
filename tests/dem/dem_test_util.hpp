#pragma once
// Shared helpers of the DEM tests: small scenes built directly on the Engine.
#include <cmath>

#include "basalt/dem/engine.hpp"

namespace basalt::dem::test {

inline Material test_material(double e = 0.8, double mu = 0.5) {
  Material m;
  m.restitution = e;
  m.friction = mu;
  m.size_spread = 0.0;
  return m;
}

/// RunSpec for controlled tests: the time-step check is relaxed only where a test says so.
inline RunSpec test_run(double dt) {
  RunSpec r;
  r.dt = dt;
  r.max_impact_speed = 3.0;
  r.min_steps_per_contact = 20.0;
  return r;
}

struct CollisionResult {
  double restitution = 0;
  double contact_time = 0;
};

/// Head-on collision of two equal spheres (d = 5 mm) at relative speed v, no gravity.
/// Contact start/end are found by linear interpolation of the gap between steps.
inline CollisionResult binary_collision(double e, double v, double dt, DampingModel model) {
  Material m = test_material(e, 0.0);
  RunSpec r = test_run(dt);
  r.damping = model;
  r.max_impact_speed = v;
  r.min_steps_per_contact = 1.0;
  BaseSpec b;
  Engine eng(m, b, r, 0.05, 0.05, BaseLayer{}, false);
  eng.set_gravity_vector(0, 0, 0);
  const double R = 0.5 * m.d, c = 0.025, g0 = 0.25 * v * dt;  // start just before touching
  eng.add_particle(c - R - g0, c, c, R, 0.5 * v, 0, 0);
  eng.add_particle(c + R + g0, c, c, R, -0.5 * v, 0, 0);
  auto gap = [&] { return std::abs(eng.x()[1] - eng.x()[0]) - 2 * R; };
  double prev = gap(), t_start = -1, t_end = -1;
  for (int s = 0; s < 10000000; ++s) {
    eng.step();
    const double g = gap();
    if (t_start < 0 && g < 0) t_start = eng.time() - dt * g / (g - prev);
    if (t_start >= 0 && g >= 0) {
      t_end = eng.time() - dt * g / (g - prev);
      break;
    }
    prev = g;
  }
  // velocities are constant after separation: two more steps to be safe
  eng.step();
  eng.step();
  const double vrel_after = eng.vx()[1] - eng.vx()[0];
  return {vrel_after / v, t_end - t_start};
}

}  // namespace basalt::dem::test

namespace basalt::dem::test {

/// A small chute: lattice base (r = 2, eps = 0.299), particles on a loose grid above it with
/// random velocities, gravity tilted by theta. No settling: for integrator-level tests.
inline Engine small_chute(double dt, int nx, int ny, int nz, std::uint64_t seed, double mu = 0.5,
                          double theta_deg = 25.0, int threads = 1,
                          int min_particles_per_thread = 500) {
  Material m;
  m.friction = mu;
  m.size_spread = 0.1;
  BaseSpec b;
  b.kind = BaseKind::lattice;
  RunSpec r = test_run(dt);
  r.threads = threads;
  r.min_particles_per_thread = min_particles_per_thread;
  const double d = m.d, d_b = d / 2;
  const LatticeFit fit = make_lattice_base(d_b, 0.299, 1.3 * d * nx, 1.3 * d * ny);
  Engine eng(m, b, r, fit.L, fit.W, fit.layer, false);
  eng.set_theta_deg(theta_deg);
  std::uint64_t s = seed * 6364136223846793005ULL + 1442695040888963407ULL;
  auto u01 = [&] {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(s >> 11) * 0x1.0p-53;
  };
  const double ax = fit.L / nx, ay = fit.W / ny;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double rad = 0.5 * d * (1 + 0.1 * (2 * u01() - 1));
        eng.add_particle((i + 0.5) * ax, (j + 0.5) * ay, 0.6 * d + 1.25 * d * k, rad,
                         0.2 * (2 * u01() - 1), 0.2 * (2 * u01() - 1), 0.2 * (2 * u01() - 1));
      }
  return eng;
}

}  // namespace basalt::dem::test
