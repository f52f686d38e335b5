// The rheometer (dem/include/basalt/dem/simple_shear.hpp): its Lees-Edwards geometry, what a
// sheared box must conserve, and a dilute gas against the Enskog equation of state.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "basalt/dem/simple_shear.hpp"

using namespace basalt::dem;

namespace {

Material campaign_grains() { return Material{}; }  // the paper's grains, diameters +-10 %

SimpleShearSpec short_run(double phi, int n) {
  SimpleShearSpec s;
  s.solid_fraction = phi;
  s.shear_rate = 20.0;
  s.particles = n;
  s.insert_fraction = std::min(0.25, phi);
  s.strain_grow = 1.0;
  s.strain_develop = 2.0;
  s.strain_average = 4.0;
  return s;
}

struct Means {
  double P = 0, tau = 0, T = 0, S_xz = 0, S_zx = 0;
};
Means means(const SimpleShearResult& r) {
  Means m;
  for (const auto& s : r.samples) {
    m.P += (s.S[0] + s.S[4] + s.S[8]) / 3.0;
    m.S_xz += s.S[2];
    m.S_zx += s.S[6];
    m.T += s.T;
  }
  const double n = static_cast<double>(r.samples.size());
  m.P /= n; m.S_xz /= n; m.S_zx /= n; m.T /= n;
  m.tau = -m.S_xz;
  return m;
}

}  // namespace

TEST(LeesEdwards, TheImageAcrossTheTopIsShiftedByTheOffset) {
  const double B = 10.0, delta = 3.0;
  // b near the bottom, a near the top: b's nearest image is the box above, at x_b + delta
  const double a[3] = {1.0, 2.0, 9.5}, b[3] = {4.2, 2.5, 0.3};
  double s[3];
  EXPECT_EQ(lees_edwards_separation(a, b, B, delta, s), 1);
  EXPECT_NEAR(s[0], 1.0 - (4.2 + 3.0) + B, 1e-12);  // -6.2, wrapped into the nearest x image
  EXPECT_NEAR(s[1], -0.5, 1e-12);
  EXPECT_NEAR(s[2], 9.5 - 10.3, 1e-12);
  // seen from b, a is in the box below, at x_a - delta, wrapped into the nearest x image
  double t[3];
  EXPECT_EQ(lees_edwards_separation(b, a, B, delta, t), -1);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(t[c], -s[c], 1e-12);
  // within the box no offset enters, and x and y take the nearest periodic image
  const double c1[3] = {0.5, 9.8, 5.0}, c2[3] = {9.7, 0.1, 5.5};
  EXPECT_EQ(lees_edwards_separation(c1, c2, B, delta, s), 0);
  EXPECT_NEAR(s[0], 0.8, 1e-12);
  EXPECT_NEAR(s[1], -0.3, 1e-12);
  EXPECT_NEAR(s[2], -0.5, 1e-12);
}

// The cell search finds exactly the pairs of a search over every pair, for shifts of the box
// above that are and are not whole cells, and for boxes of three cells and more per side.
TEST(LeesEdwards, TheCellSearchFindsEveryPairWithinReach) {
  std::mt19937_64 rng(7);
  for (const double B : {4.3, 7.9, 12.0}) {
    std::uniform_real_distribution<double> pos(0.0, B), rad(0.45, 0.55);
    std::vector<double> x(400), y(400), z(400), r(400);
    for (std::size_t i = 0; i < x.size(); ++i) { x[i] = pos(rng); y[i] = pos(rng); z[i] = pos(rng); r[i] = rad(rng); }
    for (const double delta : {0.0, 0.37, 1.4, B - 0.01}) {
      std::vector<std::pair<std::uint32_t, std::uint32_t>> all;
      for (std::uint32_t i = 0; i < x.size(); ++i)
        for (std::uint32_t j = i + 1; j < x.size(); ++j) {
          const double a[3] = {x[i], y[i], z[i]}, b[3] = {x[j], y[j], z[j]};
          double s[3];
          lees_edwards_separation(a, b, B, delta, s);
          const double rc = r[i] + r[j] + 0.3;
          if (s[0] * s[0] + s[1] * s[1] + s[2] * s[2] < rc * rc) all.emplace_back(i, j);
        }
      ASSERT_GT(all.size(), 100u);
      EXPECT_EQ(lees_edwards_pairs(x, y, z, r, B, delta, 0.3, 0.55), all) << "B " << B << " delta " << delta;
    }
  }
}

TEST(SimpleShear, ConservesPeculiarMomentumAndShearsAgainstTheFlow) {
  const auto r = run_simple_shear(campaign_grains(), short_run(0.56, 300));
  ASSERT_GE(r.samples.size(), 70u);
  EXPECT_NEAR(r.solid_fraction, 0.56, 1e-12);  // the box volume holds it exactly
  for (const auto& s : r.samples)
    for (double p : s.mean_peculiar_momentum) EXPECT_LT(std::abs(p), 1e-12 * 20.0 * 0.005);
  const Means m = means(r);
  EXPECT_GT(m.P, 0.0);
  EXPECT_GT(m.tau, 0.0);            // the layer above drags the one below forward
  const double mu = m.tau / m.P;
  EXPECT_GT(mu, 0.3);               // a frictional dense packing: mu well above 0,
  EXPECT_LT(mu, 0.8);               // and below a grain's own friction plus its rolling lock
  // the stress is symmetric: the torques on the grains balance on average
  EXPECT_LT(std::abs(m.S_zx - m.S_xz), 0.05 * m.tau);
  // the slabs hold every grain, and none moves as a band would
  ASSERT_GE(r.slab_z.size(), 4u);
  double phi = 0;
  for (std::size_t b = 0; b < r.slab_z.size(); ++b) {
    phi += r.slab_phi[b] / static_cast<double>(r.slab_z.size());
    EXPECT_LT(std::abs(r.slab_u[b]), 0.05 * 20.0 * r.box) << "slab " << b;
    EXPECT_GT(r.slab_T[b], 0.0);
  }
  EXPECT_NEAR(phi, 0.56, 1e-12);
}

TEST(SimpleShear, IsBitwiseReproducibleForASeedAndDiffersForAnother) {
  const auto a = run_simple_shear(campaign_grains(), short_run(0.55, 200));
  const auto b = run_simple_shear(campaign_grains(), short_run(0.55, 200));
  auto spec = short_run(0.55, 200);
  spec.seed = 2;
  const auto c = run_simple_shear(campaign_grains(), spec);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t k = 0; k < a.samples.size(); ++k) {
    for (int i = 0; i < 9; ++i) EXPECT_EQ(a.samples[k].S[i], b.samples[k].S[i]);
    EXPECT_EQ(a.samples[k].T, b.samples[k].T);
  }
  EXPECT_NE(a.samples.back().T, c.samples.back().T);
}

// A dilute frictionless gas (phi = 0.1, e = 0.8): the pressure's trace is the kinetic part phi T
// plus the collisional transfer of Enskog's theory, 2 (1 + e) phi^2 g0 T with the Carnahan-Starling
// g0, to within the 5 % the anisotropy of a sheared gas's velocities can move it.
TEST(SimpleShear, ADiluteGasFollowsTheEnskogEquationOfState) {
  Material gas;
  gas.friction = 0.0;
  SimpleShearSpec s = short_run(0.1, 300);
  s.insert_fraction = 0.1;
  s.strain_develop = 4.0;
  s.strain_average = 16.0;
  const auto r = run_simple_shear(gas, s);
  const Means m = means(r);
  const double phi = 0.1, e = gas.restitution, g0 = (1.0 - 0.5 * phi) / std::pow(1.0 - phi, 3);
  const double enskog = phi * (1.0 + 2.0 * (1.0 + e) * phi * g0);
  const double measured = m.P / (gas.density * m.T);
  EXPECT_NEAR(measured / enskog, 1.0, 0.05) << "P/(rho T) = " << measured << ", Enskog " << enskog;
}

TEST(SimpleShear, RefusesSpecsOutsideItsRanges) {
  auto s = short_run(0.7, 300);
  EXPECT_THROW(run_simple_shear(campaign_grains(), s), std::invalid_argument);
  s = short_run(0.56, 20);
  EXPECT_THROW(run_simple_shear(campaign_grains(), s), std::invalid_argument);
  s = short_run(0.56, 300);
  s.shear_rate = -1;
  EXPECT_THROW(run_simple_shear(campaign_grains(), s), std::invalid_argument);
}
