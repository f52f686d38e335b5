// Checkpoints: resume reproduces the uninterrupted trajectory bitwise (one thread); a stop
// request writes a checkpoint and stops; a failing run stops with a diagnosis.
#include <unistd.h>  // getpid: temporary names unique to this process
#include <gtest/gtest.h>

#include <cstdio>
#include <csignal>
#include <filesystem>

#include "dem_test_util.hpp"

using namespace basalt::dem;
using namespace basalt::dem::test;

namespace {
std::string tmp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("basalt_dem_" + std::to_string(::getpid()) + "_" + name)).string();
}
void expect_bitwise_equal(const Engine& a, const Engine& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.time(), b.time());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.id()[i], b.id()[i]);
    ASSERT_EQ(a.x()[i], b.x()[i]) << i;
    ASSERT_EQ(a.y()[i], b.y()[i]) << i;
    ASSERT_EQ(a.z()[i], b.z()[i]) << i;
    ASSERT_EQ(a.vx()[i], b.vx()[i]) << i;
    ASSERT_EQ(a.vz()[i], b.vz()[i]) << i;
    ASSERT_EQ(a.wy()[i], b.wy()[i]) << i;
  }
  EXPECT_EQ(a.energy().dissipation(), b.energy().dissipation());
}
}  // namespace

TEST(Checkpoint, ResumeIsBitwiseIdenticalWithOneThread) {
  const std::string path = tmp_path("resume.bin");
  Engine full = small_chute(5e-6, 5, 4, 4, 3);
  full.run_steps(9000);
  full.save_checkpoint(path);
  full.run_steps(9000);

  Engine resumed = small_chute(5e-6, 5, 4, 4, 3);  // same scene, then overwritten
  resumed.load_checkpoint(path);
  EXPECT_EQ(resumed.step_count(), 9000u);
  resumed.run_steps(9000);
  std::printf("contacts at end: %zu, rebuilds %llu\n", full.contact_count(),
              static_cast<unsigned long long>(full.performance().rebuilds));
  EXPECT_GT(full.contact_count(), 10u);
  expect_bitwise_equal(full, resumed);
  std::filesystem::remove(path);
}

TEST(Checkpoint, RefusesCheckpointOfAnotherScene) {
  const std::string path = tmp_path("other.bin");
  Engine a = small_chute(5e-6, 5, 4, 2, 3);
  a.save_checkpoint(path);
  Engine b = small_chute(4e-6, 5, 4, 2, 3);
  EXPECT_THROW(b.load_checkpoint(path), std::runtime_error);
  EXPECT_THROW(b.load_checkpoint(path + ".missing"), std::runtime_error);
  std::filesystem::remove(path);
}

TEST(Checkpoint, StopRequestWritesCheckpointAndThrows) {
  Material m;
  BaseSpec b;
  RunSpec r = test_run(5e-6);
  r.checkpoint_path = tmp_path("signal.bin");
  std::filesystem::remove(r.checkpoint_path);
  const LatticeFit fit = make_lattice_base(m.d / 2, 0.299, 0.04, 0.04);
  Engine eng(m, b, r, fit.L, fit.W, fit.layer, false);
  eng.set_theta_deg(25);
  eng.add_particle(0.01, 0.01, 0.01, 0.0025);
  eng.run_steps(10);
  install_signal_handlers();
  std::raise(SIGINT);  // the handler only sets the flag
  EXPECT_TRUE(stop_requested());
  EXPECT_THROW(eng.step(), Interrupted);
  clear_stop_request();
  EXPECT_TRUE(std::filesystem::exists(r.checkpoint_path));
  Engine again(m, b, r, fit.L, fit.W, fit.layer, false);
  again.load_checkpoint(r.checkpoint_path);
  EXPECT_EQ(again.step_count(), 11u);
  EXPECT_EQ(again.z()[0], eng.z()[0]);
  std::filesystem::remove(r.checkpoint_path);
}

TEST(Checkpoint, NaNStopsWithDiagnosisAndCheckpoint) {
  Material m;
  RunSpec r = test_run(5e-6);
  r.check_every = 1;
  r.checkpoint_path = tmp_path("nan.bin");
  Engine eng(m, BaseSpec{}, r, 0.04, 0.04, BaseLayer{}, false);
  eng.add_particle(0.01, 0.01, 0.01, 0.0025, std::nan(""), 0, 0);
  try {
    eng.run_steps(5);
    FAIL() << "expected SimulationError";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite"), std::string::npos) << e.what();
    EXPECT_TRUE(std::filesystem::exists(e.checkpoint()));
    std::filesystem::remove(e.checkpoint());
  }
}

TEST(Checkpoint, ExcessiveOverlapStopsTheRun) {
  Material m;
  RunSpec r = test_run(5e-6);
  Engine eng(m, BaseSpec{}, r, 0.04, 0.04, BaseLayer{}, false);
  eng.add_particle(0.02, 0.02, 0.02, 0.0025);
  eng.add_particle(0.0215, 0.02, 0.02, 0.0025);  // 70% overlap
  EXPECT_THROW(eng.step(), SimulationError);
}

namespace {
// The largest flow particle (d (1 + spread) / 2) dropped head-on onto one sphere of the
// paper's r = 2 lattice at speed v, no gravity; returns the peak overlap / R_b. Throws what
// the engine throws.
double head_on_base_impact(double v, double& bound) {
  Material m;
  m.size_spread = 0.1;
  BaseSpec b;
  b.kind = BaseKind::lattice;
  RunSpec r = test_run(1e-5);  // the paper's step; max_impact_speed = 3 m/s
  r.min_steps_per_contact = 10;
  const LatticeFit fit = make_lattice_base(m.d / 2, 0.299, 0.04, 0.04);
  Engine eng(m, b, r, fit.L, fit.W, fit.layer, false);
  bound = eng.overlap_bound(ContactKind::flow_base);
  eng.set_gravity_vector(0, 0, 0);
  const double R = 0.5 * m.d * 1.1, Rb = fit.layer.radius;
  const double xb = fit.layer.x[7], yb = fit.layer.y[7], zb = fit.layer.z[7];
  eng.add_particle(xb, yb, zb + R + Rb + 2 * v * r.dt, R, 0, 0, -v);
  double peak = 0;
  for (int s = 0; s < 400; ++s) {
    eng.step();
    const double dx = eng.x()[0] - xb, dy = eng.y()[0] - yb, dz = eng.z()[0] - zb;
    peak = std::max(peak, R + Rb - std::sqrt(dx * dx + dy * dy + dz * dz));
  }
  EXPECT_GT(eng.vz()[0], 0.0) << "the particle must have rebounded";
  return peak / Rb;
}
}  // namespace

// An impact at the speed the case declares possible (max_impact_speed, which the time-step
// check resolves) is physics, not a failure, even where it overlaps the small base spheres
// by more than max_overlap_fraction (a campaign run at R_a = 0.25 was stopped so).
TEST(Checkpoint, BaseImpactAtTheDeclaredSpeedDoesNotStopTheRun) {
  double bound = 0, peak = 0;
  ASSERT_NO_THROW(peak = head_on_base_impact(2.9, bound));
  std::printf("head-on at 2.9 m/s: peak overlap %.4f R_b, bound %.4f\n", peak, bound);
  EXPECT_GT(peak, 0.2) << "the scene must exceed the plain max_overlap_fraction to test anything";
  // the Hertz peak (elastic) bounds the damped one from above; e_n = 0.8 takes off little
  Material m;
  const double R = 0.5 * m.d * 1.1, Rb = 0.25 * m.d, mass = m.density * 4.0 / 3.0 * M_PI * R * R * R;
  const double E_star = m.youngs_modulus / (2 * (1 - m.poisson_ratio * m.poisson_ratio));
  const double hertz = hertz_peak_overlap(mass, R * Rb / (R + Rb), E_star, 2.9) / Rb;
  EXPECT_LT(peak, hertz);
  EXPECT_GT(peak, 0.85 * hertz);
  EXPECT_LT(peak, bound);
}

TEST(Checkpoint, BaseImpactFarAboveTheDeclaredSpeedStopsWithDiagnosis) {
  double bound = 0;
  try {
    head_on_base_impact(9.0, bound);
    FAIL() << "a 9 m/s impact, 3x the declared speed, must stop the run";
  } catch (const SimulationError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("flow-base contact exceeds the bound"), std::string::npos) << w;
    EXPECT_NE(w.find("max_impact_speed = 3"), std::string::npos) << w;
    std::filesystem::remove(e.checkpoint());
  }
}

TEST(Checkpoint, LostParticleStopsTheRun) {
  Material m;
  BaseSpec b;
  RunSpec r = test_run(5e-6);
  r.check_every = 1;
  const LatticeFit fit = make_lattice_base(m.d / 2, 0.299, 0.04, 0.04);
  Engine eng(m, b, r, fit.L, fit.W, fit.layer, false);
  eng.add_particle(0.02, 0.02, -0.02, 0.0025);  // fell through the base
  try {
    eng.step();
    FAIL();
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("lost"), std::string::npos) << e.what();
  }
}

TEST(Threads, TwoThreadRunIsReproducibleAndAgreesWithOneThread) {
  Engine a = small_chute(5e-6, 5, 4, 4, 3, 0.5, 25.0, 2, 10);
  Engine b = small_chute(5e-6, 5, 4, 4, 3, 0.5, 25.0, 2, 10);
  Engine c = small_chute(5e-6, 5, 4, 4, 3, 0.5, 25.0, 1);
  // short run (OpenMP barriers cost much for 80 particles on a shared machine); the random
  // initial velocities make the particles collide within it
  a.run_steps(1500);
  b.run_steps(1500);
  c.run_steps(1500);
  expect_bitwise_equal(a, b);
  // different summation order: equal to round-off growth only (short run, few contacts)
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a.z()[i] - c.z()[i]));
  std::printf("max |z(2 threads) - z(1 thread)| after 1500 steps: %.2e m\n", worst);
  EXPECT_LT(worst, 1e-6);
  EXPECT_GT(a.energy().dissipation(), 0.0) << "contacts must have happened";
}

TEST(Checkpoint, IntervalCheckpointsAreWrittenAtomically) {
  Material m;
  BaseSpec b;
  RunSpec r = test_run(5e-6);
  r.checkpoint_path = tmp_path("interval.bin");
  r.checkpoint_interval = 1e-3;  // every 200 steps
  std::filesystem::remove(r.checkpoint_path);
  const LatticeFit fit = make_lattice_base(m.d / 2, 0.299, 0.04, 0.04);
  Engine eng(m, b, r, fit.L, fit.W, fit.layer, false);
  eng.add_particle(0.01, 0.01, 0.01, 0.0025);
  eng.run_steps(199);
  EXPECT_FALSE(std::filesystem::exists(r.checkpoint_path));
  eng.run_steps(1);
  EXPECT_TRUE(std::filesystem::exists(r.checkpoint_path));
  EXPECT_FALSE(std::filesystem::exists(r.checkpoint_path + ".tmp." + std::to_string(::getpid())));
  Engine again(m, b, r, fit.L, fit.W, fit.layer, false);
  again.load_checkpoint(r.checkpoint_path);
  EXPECT_EQ(again.step_count(), 200u);
  std::filesystem::remove(r.checkpoint_path);
}
