// The chute scenes along the slope (docs/dem-protocols.md, "Scenes along the slope"): the depth-averaged
// fields of a bin, a base of two lattice stretches, and the finite release (the block settled
// on its own and placed in registry, the outflow, the stop, the resume).
#include <unistd.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "basalt/dem/output.hpp"
#include "basalt/dem/simulation.hpp"
#include "test_scene.hpp"

using namespace basalt::dem;
namespace fs = std::filesystem;

// A layer of uniform density from z = 0 to h: h = 2 z_com exactly, the hold-up is the
// particle volume per area, u the momentum per mass; an empty bin is dry.
TEST(SlopeFields, BinOfAUniformLayer) {
  const double d = 0.005, g = 9.81, L = 0.1, W = 0.02, h = 4 * d;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u01(0, 1);
  std::vector<double> x, z, vx, r, m;
  const std::size_t n = 20000;
  for (std::size_t i = 0; i < n; ++i) {
    x.push_back(0.5 * L * u01(rng));  // the first half of the box only: bin 1 of 2 stays dry
    z.push_back(h * u01(rng));
    vx.push_back(0.3);
    r.push_back(0.5 * d);
    m.push_back(1e-4);
  }
  std::vector<double> sums;
  slope_bin_sums(x, z, vx, r, m, L, 2, sums);
  ASSERT_EQ(sums.size(), 2 * kSlopeSums);
  const SlopeField f = slope_field(&sums[0], 0.5 * L * W, d, g);
  EXPECT_NEAR(f.h, 4.0, 0.05);  // 2 <z> of uniform heights, sampling error ~ 4/sqrt(3 n)
  EXPECT_NEAR(f.u_mean, 0.3 / std::sqrt(g * d), 1e-12);  // a sum of 20000 equal momenta, rounded
  EXPECT_DOUBLE_EQ(f.flux, f.h * f.u_mean);
  EXPECT_NEAR(f.hold_up, n * M_PI / 6 * d * d * d / (0.5 * L * W) / d, 1e-9);
  const SlopeField dry = slope_field(&sums[kSlopeSums], 0.5 * L * W, d, g);
  EXPECT_EQ(dry.h, 0.0);
  EXPECT_EQ(dry.u_mean, 0.0);
  EXPECT_EQ(dry.hold_up, 0.0);
}

// Two lattice stretches: the first exact, the second's spacing fitted to the first's width
// (its R_a near the target), its spheres after the first's, a floor beneath both.
TEST(SlopeScenes, TwoLatticeStretches) {
  test::Scene s = test::lattice_scene(0.75, 25, 4, 40, 6);
  s.r.min_steps_per_contact = 10;
  s.b.second_from_over_d = 20;
  s.b.second_roughness = 0.25;
  Simulation sim(s.m, s.b, s.f, s.r);
  EXPECT_NEAR(sim.roughness().mean, 0.75, 1e-12);
  EXPECT_NEAR(sim.second_roughness().mean, 0.25, 0.03);
  const double from = sim.second_stretch_from();
  EXPECT_NEAR(from / s.m.d, 20, 1.2);  // a whole number of the first lattice's columns
  EXPECT_NEAR(sim.L() / s.m.d, 40, 2.0);
  EXPECT_TRUE(sim.engine().has_flat_wall());
  const auto& b = sim.engine().base_layer();
  std::size_t second = 0;
  for (std::size_t k = 0; k < b.size(); ++k) {
    EXPECT_GE(b.x[k], 0);
    EXPECT_LT(b.x[k], sim.L());
    second += b.x[k] >= from;
  }
  // the denser second lattice: (1.125 / spacing_2)^2 more spheres per area than the first
  EXPECT_GT(second, b.size() - second);
  s.b.second_from_over_d = 45;  // beyond the box
  EXPECT_THROW(Simulation(s.m, s.b, s.f, s.r), std::invalid_argument);
}

namespace {
test::Scene release_scene() {
  test::Scene s = test::small_flowing_scene(30, 50);
  s.f.release_from_over_d = 6;
  s.f.release_to_over_d = 16;
  s.f.outflow_from_over_d = 40;
  return s;
}
std::string tmp(const std::string& n) { return test::temp_path("basalt_slope_", n); }
}  // namespace

// The block settles on its own and is placed over [from, to) in registry with the base; at 30
// deg it slides down and the particles reaching the outflow leave; a run resumed from a
// checkpoint written during the release ends in the same state (one thread).
TEST(SlopeScenes, FiniteReleaseFlowsOutAndResumesBitwise) {
  test::Scene s = release_scene();
  s.r.checkpoint_path = tmp("a.bin");
  s.r.checkpoint_interval = 0.05;
  const std::string mid = tmp("mid.bin");
  fs::remove(mid);
  Simulation a(s.m, s.b, s.f, s.r);
  a.fill();
  const double d = s.m.d;
  const std::size_t n0 = a.n_flow();
  ASSERT_GT(n0, 100u);
  double x_min = 1e9, x_max = -1e9;
  for (double x : a.engine().x()) {
    x_min = std::min(x_min, x);
    x_max = std::max(x_max, x);
  }
  EXPECT_GT(x_min, 5.5 * d);
  EXPECT_LT(x_max, 17 * d);
  EXPECT_EQ(a.protocol().phase, ProtocolPhase::flowing);
  const ReleaseReport r1 = a.run_release(0.2, 1e-30);
  fs::copy_file(s.r.checkpoint_path, mid);  // written inside the last step, at t = 0.2 s
  const ReleaseReport r2 = a.run_release(0.4, 1e-30);  // goes on to 0.4 s after the release
  EXPECT_FALSE(r2.stopped);
  EXPECT_NEAR(r1.t_end, 0.2, 1e-9);
  EXPECT_NEAR(r2.t_end, 0.4, 1e-9);
  EXPECT_LE(a.n_flow(), n0);
  // everything moved down the slope: the front beyond the block's end
  double front = 0;
  for (double x : a.engine().x()) front = std::max(front, x);
  EXPECT_GT(front, 18 * d);

  RunSpec rb = s.r;
  rb.checkpoint_interval = 0;
  Simulation b(s.m, s.b, s.f, rb);
  EXPECT_NEAR(b.resume(mid).t, 0.2, 1e-9);
  EXPECT_EQ(b.protocol().phase, ProtocolPhase::flowing);
  const ReleaseReport rr = b.run_release(0.4, 1e-30);
  EXPECT_EQ(rr.n_left, r2.n_left);
  ASSERT_EQ(b.engine().size(), a.engine().size());
  for (std::size_t i = 0; i < a.engine().size(); ++i) {
    ASSERT_EQ(b.engine().x()[i], a.engine().x()[i]);
    ASSERT_EQ(b.engine().vx()[i], a.engine().vx()[i]);
  }
  fs::remove(mid);
  fs::remove(s.r.checkpoint_path);
}

// Particles that reach the outflow leave the box; a random base has no registry for the block.
TEST(SlopeScenes, FiniteReleaseOutflowAndRefusals) {
  test::Scene s = release_scene();
  s.f.outflow_from_over_d = 20;
  Simulation a(s.m, s.b, s.f, s.r);
  a.fill();
  const std::size_t n0 = a.n_flow();
  a.run_release(0.6, 1e-30);
  EXPECT_LT(a.n_flow(), n0) << "no particle left through the outflow";
  for (double x : a.engine().x()) EXPECT_LT(x, 20 * s.m.d + 1e-12);
  test::Scene r = release_scene();
  r.b.kind = BaseKind::random;
  r.b.roughness = 0.4;
  Simulation c(r.m, r.b, r.f, r.r);
  EXPECT_THROW(c.fill(), std::invalid_argument);
  test::Scene late = release_scene();
  late.f.outflow_from_over_d = 10;  // inside the block
  Simulation e(late.m, late.b, late.f, late.r);
  EXPECT_THROW(e.fill(), std::invalid_argument);
}

// The momentum-balance sums of a hand-made sample: a contact across a face inside the box, one
// across the periodic face x = 0 (= L), one inside a bin, one with the base.
TEST(SlopeStress, SumsOfAHandMadeSample) {
  const double L = 4.0;  // four bins of width 1
  const std::vector<double> x = {0.9, 1.3, 3.8, 0.2, 2.2, 2.6}, z = {1, 2, 3, 4, 5, 6};
  const std::vector<double> vx = {1, 2, 3, 4, 5, 6}, m = {1, 1, 2, 1, 1, 1};
  std::vector<ContactRecord> c(4);
  // 0 (bin 0) - 1 (bin 1): branch 0 -> 1 is +0.4 in x; f on 0 is -3 (pushed back): compression 3
  c[0].i = 0; c[0].j = 1; c[0].f[0] = -3; c[0].branch_i[0] = 0.2; c[0].branch_j[0] = -0.2;
  // 2 (x = 3.8, bin 3) - 3 (x = 0.2, bin 0) through the periodic face: j's image at 4.2. f on
  // the downstream particle (3's image) from 2 is 5, so f on 2 is -5.
  c[1].i = 2; c[1].j = 3; c[1].f[0] = -5; c[1].branch_i[0] = 0.2; c[1].branch_j[0] = -0.2;
  // 4 and 5 share bin 2: nothing crosses a face
  c[2].i = 4; c[2].j = 5; c[2].f[0] = 7; c[2].branch_i[0] = 0.2; c[2].branch_j[0] = -0.2;
  // the base pushes 5 back and up
  c[3].i = 5; c[3].kind = ContactKind::flow_base; c[3].f[0] = -0.5; c[3].f[2] = 2.0;
  std::vector<double> s;
  slope_stress_sums(c, x, z, vx, m, L, 4, s);
  ASSERT_EQ(s.size(), 4 * kSlopeStressSums);
  const auto at = [&](std::size_t k, std::size_t q) { return s[kSlopeStressSums * k + q]; };
  EXPECT_EQ(at(1, 2), 3.0);  // face x = 1
  EXPECT_EQ(at(0, 2), 5.0);  // face x = 0: the periodic one
  EXPECT_EQ(at(2, 2), 0.0);
  EXPECT_EQ(at(3, 2), 0.0);
  EXPECT_EQ(at(2, 0), -0.5);
  EXPECT_EQ(at(2, 1), 2.0);
  EXPECT_EQ(at(0, 0) + at(1, 0) + at(3, 0), 0.0);
  EXPECT_EQ(at(0, 3), 1.0 + 16.0);  // m v^2 of particles 0 and 3
  EXPECT_EQ(at(3, 3), 18.0);
  EXPECT_EQ(at(2, 4), 5.0 + 6.0);  // m z
  // units: rho_p g d tractions, rho_p g d^2 integrated stresses, over a bin of area W dx
  const SlopeStress t = slope_stress(&s[kSlopeStressSums * 2], 2.0, 2.0, 1.0, 1.0, 1.0, 0.5);
  EXPECT_EQ(t.tau_b, -0.25);
  EXPECT_EQ(t.sigma_b, 1.0);
  EXPECT_EQ(t.momentum_flux, 61.0 / 2.0);
  EXPECT_EQ(t.S_hydrostatic, 0.5 * 11.0 / 2.0);
  EXPECT_EQ(slope_stress(&s[kSlopeStressSums], 2.0, 2.0, 1.0, 1.0, 1.0, 0.5).S_face, 1.5);
}

// On a flowing layer the sums close the contact forces exactly: for every bin, the x-force of
// all contacts on its particles (the engine's force less gravity) is the base's force plus the
// face sums' difference, to round-off; over the box the faces cancel and the base's force is
// the layer's contact force.
TEST(SlopeStress, FacesAndBaseCarryEveryContactForceOfABin) {
  test::Scene s = test::small_flowing_scene(28, 30);
  Simulation sim(s.m, s.b, s.f, s.r);
  sim.fill();
  Engine& e = sim.engine();
  e.run_steps(3000);  // flowing, contacts sliding and colliding
  e.request_contacts();
  e.run_steps(1);
  const std::size_t n_bins = 10;  // 3 d each
  std::vector<double> sums;
  slope_stress_sums(e.contacts(), e.x(), e.z(), e.vx(), e.mass(), e.L(), n_bins, sums);
  std::vector<double> contact_force(n_bins, 0.0), scale(n_bins, 0.0);
  const double gx = e.gravity()[0], dx = e.L() / static_cast<double>(n_bins);
  for (std::size_t i = 0; i < e.size(); ++i) {
    const double xf = e.x()[i] - e.L() * std::floor(e.x()[i] / e.L());
    const auto k = std::min(n_bins - 1, static_cast<std::size_t>(xf / dx));
    contact_force[k] += e.fx()[i] - e.mass()[i] * gx;
    scale[k] += e.mass()[i] * std::abs(e.gravity()[2]);
  }
  double base_total = 0, force_total = 0;
  int crossing = 0;
  for (std::size_t k = 0; k < n_bins; ++k) {
    const double* b = &sums[kSlopeStressSums * k];
    const double next_face = sums[kSlopeStressSums * ((k + 1) % n_bins) + 2];
    EXPECT_NEAR(contact_force[k], b[0] + b[2] - next_face, 1e-9 * scale[k]) << "bin " << k;
    crossing += b[2] != 0;
    base_total += b[0];
    force_total += contact_force[k];
  }
  EXPECT_EQ(crossing, static_cast<int>(n_bins));  // every face carries contacts
  EXPECT_NEAR(force_total, base_total, 1e-9 * std::accumulate(scale.begin(), scale.end(), 0.0));
  EXPECT_LT(base_total, 0.0);  // the base holds the layer back
}
