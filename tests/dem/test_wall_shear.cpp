// The rheometer with walls (dem/include/basalt/dem/wall_shear.hpp): the momentum the walls give
// the grains and the lid's own balance, step by step; the imposed stresses carried across the gap;
// a yield stress below which the cell stops; determinism; refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "basalt/dem/wall_shear.hpp"

using namespace basalt::dem;

namespace {

Material campaign_grains() { return Material{}; }  // the paper's grains, diameters +-10 %

BaseSpec lattice(double epsilon) {
  BaseSpec b;
  b.kind = BaseKind::lattice;
  b.size_ratio = 2.0;
  b.spacing = epsilon;
  b.particle_friction = 0.5;
  return b;
}

WallShearSpec small_cell(int n, double mu, double U0) {
  WallShearSpec s;
  s.pressure = 1400.0;
  s.friction_ratio = mu;
  s.particles = n;
  s.L_over_d = 5.0;
  s.W_over_d = 5.0;
  s.initial_wall_speed = U0;
  return s;
}

double mean_of(const WallShearResult& r, double t_from, double (*f)(const WallShearRow&)) {
  double s = 0;
  int n = 0;
  for (const auto& row : r.series)
    if (row.t >= t_from) s += f(row), ++n;
  return s / n;
}

void check_momentum_balance(const BaseSpec& base) {
  WallShearSpec s = small_cell(200, 0.466, 2.0);
  s.gravity_deg = 25.0;
  s.insert_fraction = 0.35;
  s.servo_speed = 0.5;  // packed within a few hundredths of a second
  s.t_hold = 0.01;
  s.t_develop = 0.01;
  s.t_average = 0.15;
  s.sample_interval = s.dt;  // every step a row
  double lowest = 1e300, highest = -1e300;  // the grains' lowest bottom, highest top above the lid
  const WallShearResult r = run_wall_shear(campaign_grains(), base, s, [&](const WallShearFrame& f) {
    for (std::size_t i = 0; i < f.z.size(); ++i) {
      lowest = std::min(lowest, f.z[i] - f.radius[i]);
      highest = std::max(highest, f.z[i] + f.radius[i] - f.lid_z);
    }
  });
  ASSERT_GT(r.series.size(), 4000u);
  const double A = r.L * r.W, pull = s.friction_ratio * s.pressure * A;
  const double weight[3] = {r.grain_mass * 9.81 * std::sin(25.0 * M_PI / 180.0), 0.0,
                            -r.grain_mass * 9.81 * std::cos(25.0 * M_PI / 180.0)};
  double impulse[3] = {0, 0, 0}, lid_impulse = 0, scale = 0;
  std::size_t released = 0;
  for (std::size_t n = 1; n < r.series.size(); ++n) {
    const WallShearRow &a = r.series[n - 1], &b = r.series[n];
    for (int k = 0; k < 3; ++k)
      impulse[k] += s.dt * weight[k] - 0.5 * s.dt * (a.bottom_force[k] + a.lid_force[k] + b.bottom_force[k] + b.lid_force[k]);
    scale += s.dt * (std::abs(a.bottom_force[2]) + std::abs(a.lid_force[2]));
    if (b.released) {  // both half kicks of the step to b follow the force
      if (released == 0) released = n - 1;
      lid_impulse += 0.5 * s.dt * (2.0 * pull + a.lid_force[0] + b.lid_force[0]);
    }
  }
  const WallShearRow &first = r.series.front(), &last = r.series.back();
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(last.momentum[k] - first.momentum[k], impulse[k], 1e-9 * scale) << "component " << k;
  EXPECT_GT(scale, 0.5 * s.pressure * A * s.t_average);  // the walls carried the grains for most of the run
  ASSERT_GT(released, 0u) << "the lid was never released";
  EXPECT_LT(released, 3 * r.series.size() / 4);
  EXPECT_GT(std::abs(last.lid_speed - r.series[released].lid_speed), 0.01);  // the lid's speed did change
  EXPECT_NEAR(r.lid_mass * (last.lid_speed - r.series[released].lid_speed), lid_impulse, 1e-9 * pull * s.t_average);
  // no grain passed a wall: at most an overlap below the bottom's floor (the flat plane, the
  // random base's floor at -d_b, a lattice's spheres' centres at -d_b/2) and above the lid's
  const double d = campaign_grains().d, floor = base.kind == BaseKind::flat ? 0.0 : -0.5 * d;
  EXPECT_GT(lowest, floor - 0.05 * d);
  EXPECT_LT(highest, -floor + 0.05 * d);
}

}  // namespace

// Velocity Verlet changes the grains' momentum by dt (F_n + F_n+1)/2 a step, where the grains'
// forces sum to their weight minus the forces they put on the two walls (their own pairs cancel);
// the lid's speed changes by dt (mu P A + F_lid,x)/M_lid, a half step with each step's force once
// it is released. Every step is sampled, so both hold over the run to round-off: a wall force
// accounted with the wrong sign, once, or on the wrong body, or gravity applied other than once,
// fails. Gravity is tilted as on a 25 deg incline (the cell as a chute layer under a lid).
TEST(WallShear, TheWallsGiveTheGrainsTheirMomentumAndTheLidItsSpeed) { check_momentum_balance(lattice(0.299)); }

// The same on the chute's other bases: the flat plane (its own friction mu_pw), and a random base
// standing on its floor, where the spheres and the floor both push back.
TEST(WallShear, OnTheFlatPlaneAndOnARandomBaseTheBalancesHoldToo) {
  BaseSpec flat;
  flat.kind = BaseKind::flat;
  flat.wall_friction = 0.5;
  check_momentum_balance(flat);
  BaseSpec random = lattice(-1.0);
  random.kind = BaseKind::random;
  random.roughness = 0.34;
  check_momentum_balance(random);
}

// In steady shear the shear stress is the same on every plane parallel to the walls: the bottom,
// held at rest, carries the mu P pulling the lid, and the servo makes the grains carry P. The
// R_a = 0.55 lattice holds its lowest grains, so the cell reaches its steady state quickly.
TEST(WallShear, CarriesTheImposedStressesAcrossTheGap) {
  WallShearSpec s = small_cell(400, 0.466, 2.5);
  s.L_over_d = 6.0;
  s.W_over_d = 6.0;
  s.t_hold = 0.2;
  s.t_develop = 0.6;
  s.t_average = 0.6;
  s.sample_interval = 0.0005;  // the contact forces are instantaneous: many samples for their means
  const WallShearResult r = run_wall_shear(campaign_grains(), lattice(0.927), s);
  const double PA = s.pressure * r.L * r.W;
  const double lid_z = mean_of(r, s.t_develop, [](const WallShearRow& w) { return w.lid_force[2]; });
  const double bottom_z = mean_of(r, s.t_develop, [](const WallShearRow& w) { return w.bottom_force[2]; });
  const double bottom_x = mean_of(r, s.t_develop, [](const WallShearRow& w) { return w.bottom_force[0]; });
  EXPECT_NEAR(lid_z / PA, 1.0, 0.05);
  EXPECT_NEAR(-bottom_z / PA, 1.0, 0.05);
  EXPECT_NEAR(bottom_x / -bottom_z, s.friction_ratio, 0.04);
  EXPECT_GT(r.series.back().lid_speed, 1.0);  // flowing
}

// A layer of frictional grains has a yield stress: pulled at mu = 0.15, far below the grains'
// mu_s (0.35), the lid comes to rest from 1 m/s; at tan(25 deg) (above) it keeps moving.
TEST(WallShear, StopsBelowTheGrainsYieldStress) {
  WallShearSpec s = small_cell(300, 0.15, 1.0);
  s.t_hold = 0.05;
  s.t_develop = 0.5;
  s.t_average = 0.1;
  const WallShearResult r = run_wall_shear(campaign_grains(), lattice(0.927), s);
  EXPECT_LT(std::abs(r.series.back().lid_speed), 0.05);
}

TEST(WallShear, IsBitwiseReproducibleForASeedAndDiffersForAnother) {
  WallShearSpec s = small_cell(150, 0.466, 1.0);
  s.t_hold = 0.01;
  s.t_develop = 0.01;
  s.t_average = 0.02;
  s.sample_interval = 0.001;
  const WallShearResult a = run_wall_shear(campaign_grains(), lattice(0.299), s);
  const WallShearResult b = run_wall_shear(campaign_grains(), lattice(0.299), s);
  s.seed = 2;
  const WallShearResult c = run_wall_shear(campaign_grains(), lattice(0.299), s);
  ASSERT_EQ(a.series.size(), b.series.size());
  bool differs = false;
  for (std::size_t n = 0; n < a.series.size(); ++n) {
    EXPECT_EQ(a.series[n].lid_speed, b.series[n].lid_speed);
    EXPECT_EQ(a.series[n].kinetic_energy, b.series[n].kinetic_energy);
    EXPECT_EQ(a.series[n].lid_force[2], b.series[n].lid_force[2]);
    differs = differs || a.series[n].kinetic_energy != c.series[n].kinetic_energy;
  }
  EXPECT_TRUE(differs);
}

TEST(WallShear, RefusesWallsAndSpecsOutsideItsRanges) {
  BaseSpec striped = lattice(0.299);  // two lattice stretches: not one base
  striped.second_from_over_d = 5.0;
  striped.second_roughness = 0.5;
  EXPECT_THROW(run_wall_shear(campaign_grains(), striped, small_cell(100, 0.4, 1.0)), std::invalid_argument);
  WallShearSpec s = small_cell(100, 0.4, 1.0);
  s.t_hold = s.t_develop + 1.0;
  EXPECT_THROW(run_wall_shear(campaign_grains(), lattice(0.299), s), std::invalid_argument);
  s = small_cell(100, 0.4, 1.0);
  s.L_over_d = 3.0;  // fewer than 3 neighbour distances across
  EXPECT_THROW(run_wall_shear(campaign_grains(), lattice(0.299), s), std::invalid_argument);
  s = small_cell(100, 2.5, 1.0);
  EXPECT_THROW(run_wall_shear(campaign_grains(), lattice(0.299), s), std::invalid_argument);
  s = small_cell(100, 0.4, 1.0);
  s.gravity_deg = 75.0;
  EXPECT_THROW(run_wall_shear(campaign_grains(), lattice(0.299), s), std::invalid_argument);
  s = small_cell(100, 0.4, 1.0);
  s.pressure = 0;
  EXPECT_THROW(run_wall_shear(campaign_grains(), lattice(0.299), s), std::invalid_argument);
}
