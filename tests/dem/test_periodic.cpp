// Periodic images: a contact that crosses x = L and y = W keeps its tangential history.
#include <gtest/gtest.h>

#include <cstdio>

#include "dem_test_util.hpp"

using namespace basalt::dem;
using namespace basalt::dem::test;

namespace {
struct Outcome {
  double v[2][3], w[2][3];
  std::uint64_t rebuilds;
  bool crossed;
};
/// Oblique frictional collision of two spheres that drift together at (1, 0.7) m/s; the
/// contact point starts at (cx, cy). The relative motion is the same wherever the pair is.
Outcome oblique(double cx, double cy, double skin_over_d) {
  Material m = test_material(0.8, 0.5);
  RunSpec r = test_run(1e-6);
  r.skin_over_d = skin_over_d;
  r.sort_every_rebuilds = 1;  // sort at every rebuild: indices change during the contact
  const double L = 0.04, W = 0.035;
  Engine eng(m, BaseSpec{}, r, L, W, BaseLayer{}, false);
  eng.set_gravity_vector(0, 0, 0);
  const double R = 0.5 * m.d, gap = 1e-7;
  // centres offset along a tilted line; relative velocity mostly normal with a shear part
  const double nx = 0.8, nz = 0.6;
  eng.add_particle(cx - (R + gap) * nx, cy, 0.02 - (R + gap) * nz, R, 1.0 + 0.15, 0.7 + 0.05, 0.0);
  eng.add_particle(cx + (R + gap) * nx, cy, 0.02 + (R + gap) * nz, R, 1.0 - 0.15, 0.7 - 0.05, -0.1);
  bool crossed = false;
  for (int s = 0; s < 2000; ++s) {
    eng.step();
    for (std::size_t i = 0; i < 2; ++i)
      if (eng.x()[i] < 0.5 * L && cx > 0.5 * L) crossed = true;
  }
  Outcome o{};
  for (std::size_t i = 0; i < 2; ++i) {
    const std::size_t k = eng.id()[i];  // report by id: sorting may swap indices
    o.v[k][0] = eng.vx()[i]; o.v[k][1] = eng.vy()[i]; o.v[k][2] = eng.vz()[i];
    o.w[k][0] = eng.wx()[i]; o.w[k][1] = eng.wy()[i]; o.w[k][2] = eng.wz()[i];
  }
  o.rebuilds = eng.performance().rebuilds;
  o.crossed = crossed;
  return o;
}
}  // namespace

TEST(PeriodicImages, CrossingContactKeepsTangentialHistory) {
  // reference: box interior, skin so large that the lists never change during the contact
  const Outcome ref = oblique(0.02, 0.017, 1.0);
  // the same collision centred on the corner (x = L, y = W), small skin: many rebuilds, wraps
  // and re-sorts while the two spheres touch
  const Outcome cross = oblique(0.04 - 1e-5, 0.035 - 1e-5, 0.005);
  std::printf("rebuilds: reference %llu, crossing %llu; crossed %d\n",
              static_cast<unsigned long long>(ref.rebuilds),
              static_cast<unsigned long long>(cross.rebuilds), cross.crossed);
  EXPECT_TRUE(cross.crossed);
  EXPECT_GT(cross.rebuilds, 10u);
  double spin = 0;
  for (int k = 0; k < 2; ++k)
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(cross.v[k][c], ref.v[k][c], 1e-9) << "particle " << k << " v" << c;
      EXPECT_NEAR(cross.w[k][c], ref.w[k][c], 1e-6) << "particle " << k << " w" << c;
      spin += std::abs(ref.w[k][c]);
    }
  EXPECT_GT(spin, 1.0) << "the collision must exercise the tangential spring";
}

TEST(PeriodicImages, DroppingHistoryWouldBeDetected) {
  // Sanity of the test above: a frictionless collision spins nothing, the frictional one does
  // (so equal spins in the crossing run are evidence that the spring survived).
  const Outcome ref = oblique(0.02, 0.017, 1.0);
  EXPECT_GT(std::abs(ref.w[0][1]) + std::abs(ref.w[1][1]), 1.0);
}

TEST(OpenTop, ParticleFarAboveThePackCostsNoMemory) {
  // A pack on a lattice plus one particle launched to ~1 km: the z cells are folded, so the
  // grid stays O(N), and the far particle follows its free-flight parabola exactly.
  Engine eng = small_chute(5e-6, 5, 4, 3, 9, 0.5, 0.0);
  const std::size_t far = eng.add_particle(0.01, 0.01, 1000.0, 0.0025, 0.0, 0.0, 50.0);
  const std::uint32_t far_id = eng.id()[far];
  eng.run_steps(2000);
  std::size_t k = 0;
  while (eng.id()[k] != far_id) ++k;
  const double t = eng.time();
  const double z_expected = 1000.0 + 50.0 * t - 0.5 * 9.81 * t * t;
  std::printf("cells %zu for %zu particles; far particle z = %.9f (expected %.9f)\n",
              eng.performance().cells, eng.size(), eng.z()[k], z_expected);
  EXPECT_LT(eng.performance().cells, 4 * eng.size() + 1000);
  EXPECT_NEAR(eng.z()[k], z_expected, 1e-9 * z_expected);
  EXPECT_GT(eng.contact_count(), 0u);
}

TEST(PerformanceCounters, ThePhasesAddUpToTheStepsWallTime) {
  // The profile bench/dem_steps.cpp prints: drift + rebuild + force loop is the steps' wall time,
  // and on each thread the contact passes, the wait and the reduction fit inside the force loop.
  for (int threads : {1, 2}) {
    Engine eng = small_chute(5e-6, 8, 6, 6, 3, 0.5, 25.0, threads, 100);
    eng.run_steps(400);
    const PerformanceCounters& p = eng.performance();
    EXPECT_GT(p.rebuilds, 0u);
    EXPECT_GT(p.drift_s, 0.0);
    EXPECT_GT(p.rebuild_s, 0.0);
    EXPECT_GT(p.forces_s, 0.0);
    EXPECT_NEAR(p.drift_s + p.rebuild_s + p.forces_s, p.wall_time_s, 1e-9 * p.wall_time_s + 1e-12);
    for (int t = 0; t < threads; ++t) {
      EXPECT_GT(p.contacts_s[t], 0.0) << "thread " << t;
      EXPECT_GE(p.wait_s[t], 0.0) << "thread " << t;
      EXPECT_GT(p.reduce_s[t], 0.0) << "thread " << t;
      EXPECT_LE(p.contacts_s[t] + p.wait_s[t] + p.reduce_s[t], p.forces_s) << "thread " << t;
    }
    for (int t = threads; t < PerformanceCounters::kTimedThreads; ++t) EXPECT_EQ(p.contacts_s[t], 0.0);
  }
}
