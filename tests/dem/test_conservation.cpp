// Elastic frictionless gas: energy drift and momentum conservation in a periodic box.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "dem_test_util.hpp"

using namespace basalt::dem;
using namespace basalt::dem::test;

namespace {
/// A planar gas: all centres at the same height, velocities in the plane, no gravity, no
/// base. Collisions keep the motion in the plane, so the open top is never reached.
Engine planar_gas(double dt, int n, std::uint64_t seed) {
  Material m = test_material(1.0, 0.0);
  m.size_spread = 0.1;
  RunSpec r = test_run(dt);
  r.track_energy = true;
  const double L = 10 * m.d;
  Engine eng(m, BaseSpec{}, r, L, L, BaseLayer{}, false);
  eng.set_gravity_vector(0, 0, 0);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const int side = static_cast<int>(std::ceil(std::sqrt(n)));
  for (int k = 0; k < n; ++k) {
    const double rad = 0.5 * m.d * (1 + 0.1 * u(rng));
    eng.add_particle((k % side + 0.5) * L / side, (k / side + 0.5) * L / side, 0.05, rad,
                     0.5 * u(rng), 0.5 * u(rng), 0.0);
  }
  return eng;
}
}  // namespace

TEST(Conservation, ElasticGasEnergyDriftBelow1e6Over1e5Steps) {
  const double dt = 1e-6;  // ~190 steps in the shortest contact at 1 m/s
  Engine eng = planar_gas(dt, 40, 7);
  const double E0 = eng.kinetic_energy() + eng.elastic_energy().total();
  double worst = 0;
  std::size_t contacts_seen = 0;
  for (int chunk = 0; chunk < 1000; ++chunk) {
    eng.run_steps(100);
    const double E = eng.kinetic_energy() + eng.elastic_energy().total();
    worst = std::max(worst, std::abs(E - E0) / E0);
    contacts_seen += eng.contact_count();
  }
  const double E1 = eng.kinetic_energy() + eng.elastic_energy().total();
  const double drift = std::abs(E1 - E0) / E0;
  std::printf("1e5 steps, 40 spheres: relative energy drift %.2e, max deviation %.2e, "
              "contacts seen at samples %zu, rebuilds %llu\n", drift, worst, contacts_seen,
              static_cast<unsigned long long>(eng.performance().rebuilds));
  EXPECT_GT(contacts_seen, 20u) << "the gas must actually collide";
  EXPECT_LT(drift, 1e-6);
  EXPECT_LT(worst, 1e-5);
}

TEST(Conservation, LinearMomentumConservedToRoundOff) {
  Engine eng = planar_gas(1e-6, 40, 11);
  auto momentum = [&](double& px, double& py, double& scale) {
    px = py = scale = 0;
    for (std::size_t i = 0; i < eng.size(); ++i) {
      px += eng.mass()[i] * eng.vx()[i];
      py += eng.mass()[i] * eng.vy()[i];
      scale += eng.mass()[i] * std::hypot(eng.vx()[i], eng.vy()[i]);
    }
  };
  double px0, py0, s0, px1, py1, s1;
  momentum(px0, py0, s0);
  eng.run_steps(20000);
  momentum(px1, py1, s1);
  std::printf("momentum change (%.2e, %.2e) relative to sum m|v| = %.2e\n", px1 - px0, py1 - py0, s0);
  EXPECT_LT(std::abs(px1 - px0), 1e-13 * s0);
  EXPECT_LT(std::abs(py1 - py0), 1e-13 * s0);
}
