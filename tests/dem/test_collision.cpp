// Binary normal collisions: measured restitution vs target, and the Hertz contact duration.
#include <gtest/gtest.h>

#include <cstdio>

#include "dem_test_util.hpp"

using namespace basalt::dem;
using namespace basalt::dem::test;

namespace {
// A time step giving 100 steps in the shortest contact (3 m/s) of a 5 mm pair, E = 50 MPa.
double dt_100_steps() {
  const Material m = test_material();
  const double R = 0.5 * m.d, mass = m.density * 4.0 / 3.0 * M_PI * R * R * R;
  const PairParams p = mix_pair(m, 0.8, 0.0, DampingModel::calibrated);
  return hertz_contact_time(0.5 * mass, 0.5 * R, p.E_star, 3.0) / 100.0;
}
const double kSpeeds[] = {0.01, 0.03, 0.1, 0.3, 1.0, 3.0};
const double kTargets[] = {0.1, 0.3, 0.5, 0.8, 0.9};
}  // namespace

TEST(BinaryCollision, CalibratedDampingHitsTargetRestitution) {
  const double dt = dt_100_steps();
  std::printf("dt = %.3g s\n  e_target  v[m/s]  e_measured  rel.err\n", dt);
  for (double e : kTargets)
    for (double v : kSpeeds) {
      const auto r = binary_collision(e, v, dt, DampingModel::calibrated);
      const double err = (r.restitution - e) / e;
      std::printf("  %.1f  %6.2f  %.6f  %+.2e\n", e, v, r.restitution, err);
      EXPECT_NEAR(r.restitution, e, 0.005 * e) << "e = " << e << ", v = " << v;
    }
}

TEST(BinaryCollision, ClosedFormDampingIsReportedAgainstTarget) {
  // The LIGGGHTS closed form with the attractive force clipped: documented deviation
  // (docs/dem-contact-laws.md, restitution tables). Only sanity bounds are asserted here.
  const double dt = dt_100_steps();
  for (double e : kTargets) {
    const auto r = binary_collision(e, 0.3, dt, DampingModel::closed_form);
    std::printf("closed form: e_target %.1f -> measured %.5f (%+.2f%%), continuous clipped %.5f, "
                "unclipped %.5f\n", e, r.restitution, 100 * (r.restitution - e) / e,
                restitution_for_prefactor(closed_form_damping_prefactor(e), true),
                restitution_for_prefactor(closed_form_damping_prefactor(e), false));
    EXPECT_GT(r.restitution, 0.5 * e);
    EXPECT_LT(r.restitution, 1.0);
  }
}

TEST(BinaryCollision, CalibrationSolvesTheDimensionlessCollision) {
  for (double e : kTargets) {
    const double c = calibrated_damping_prefactor(e);
    EXPECT_NEAR(restitution_for_prefactor(c, true), e, 1e-9);
  }
  EXPECT_NEAR(restitution_for_prefactor(0.0, true), 1.0, 1e-6);
}

TEST(BinaryCollision, ElasticContactDurationMatchesHertz) {
  const double dt = dt_100_steps() / 4;
  const Material m = test_material();
  const double R = 0.5 * m.d, mass = m.density * 4.0 / 3.0 * M_PI * R * R * R;
  const PairParams p = mix_pair(m, 1.0, 0.0, DampingModel::calibrated);
  for (double v : kSpeeds) {
    const auto r = binary_collision(1.0, v, dt, DampingModel::calibrated);
    const double tc = hertz_contact_time(0.5 * mass, 0.5 * R, p.E_star, v);
    std::printf("v = %5.2f: t_c measured %.6e, Hertz %.6e (%+.3f%%), e = %.7f\n", v, r.contact_time,
                tc, 100 * (r.contact_time - tc) / tc, r.restitution);
    EXPECT_NEAR(r.contact_time, tc, 0.005 * tc);
    EXPECT_NEAR(r.restitution, 1.0, 1e-4);
  }
}

TEST(BinaryCollision, RestitutionVersusStepsPerContact) {
  // How coarse may dt be? The table goes to docs/dem-contact-laws.md (time-step check). Asserted: the error
  // falls with dt, and the default e_n = 0.8 is within 0.5% at the default 20 steps per contact.
  const Material m = test_material();
  const double R = 0.5 * m.d, mass = m.density * 4.0 / 3.0 * M_PI * R * R * R;
  const PairParams p = mix_pair(m, 0.8, 0.0, DampingModel::calibrated);
  const double tc = hertz_contact_time(0.5 * mass, 0.5 * R, p.E_star, 1.0);
  std::printf("steps/contact  e=0.1     e=0.3     e=0.5     e=0.8     e=0.9   (relative error)\n");
  double prev[5] = {1, 1, 1, 1, 1};
  for (double steps : {10.0, 20.0, 50.0, 100.0, 200.0}) {
    std::printf("%8.0f     ", steps);
    for (int k = 0; k < 5; ++k) {
      const double e = kTargets[k];
      const double err = std::abs(binary_collision(e, 1.0, tc / steps, DampingModel::calibrated).restitution - e) / e;
      std::printf(" %.2e", err);
      EXPECT_LT(err, prev[k] * 1.05) << "error must fall with dt";
      prev[k] = err;
      if (steps >= 20 && e >= 0.8) { EXPECT_LT(err, 0.005); }
      if (steps >= 100) { EXPECT_LT(err, 0.005); }
    }
    std::printf("\n");
  }
}

TEST(BinaryCollision, BaseContactsUseTheirOwnRestitution) {
  // Flow-flow e_n = 0.9 but base contacts e_n = 0.5: a sphere hitting the flat wall and a
  // sphere hitting a fixed base sphere head-on must rebound with 0.5.
  for (bool wall : {true, false}) {
    Material m = test_material(0.9, 0.0);
    BaseSpec b;
    b.restitution = 0.5;
    b.kind = wall ? BaseKind::flat : BaseKind::lattice;
    RunSpec r = test_run(dt_100_steps());
    r.min_steps_per_contact = 1;
    BaseLayer layer;
    if (!wall) {
      layer.radius = 0.00125;
      layer.x = {0.025};
      layer.y = {0.025};
      layer.z = {-0.00125};
    }
    Engine eng(m, b, r, 0.05, 0.05, layer, wall);
    eng.set_gravity_vector(0, 0, 0);
    const double R = 0.0025, v = 0.5;
    eng.add_particle(0.025, 0.025, R + 1e-6, R, 0, 0, -v);
    for (int s = 0; s < 200000 && !(eng.vz()[0] > 0 && eng.z()[0] > R + 2e-6); ++s) eng.step();
    const double e = eng.vz()[0] / v;
    std::printf("%s: rebound e = %.5f (target 0.5)\n", wall ? "flat wall" : "base sphere", e);
    EXPECT_NEAR(e, 0.5, 0.0025);
  }
}

TEST(BinaryCollision, FloorUnderBaseSpheresHoldsWhatPassesAGap) {
  // A random base stands on a floor at z = -d_b. A flow sphere released over a gap (no base
  // sphere within reach) must land on the floor, rebound with the base restitution and come to
  // rest on it with its centre at -d_b + R; the floor is of the base spheres' material, so its
  // friction is theirs (0.5), not the flat base's wall_friction (0.1). Without the floor the same
  // sphere falls through.
  const double d_b = 0.0025, R = 0.0025, floor_z = -d_b;
  for (bool floor : {true, false}) {
    Material m = test_material(0.9, 0.5);
    BaseSpec b;
    b.kind = BaseKind::random;
    b.restitution = 0.5;
    b.wall_friction = 0.1;
    RunSpec r = test_run(dt_100_steps());
    r.min_steps_per_contact = 1;
    BaseLayer layer;
    layer.radius = 0.5 * d_b;
    layer.x = {0.005};
    layer.y = {0.005};
    layer.z = {-0.5 * d_b};
    Engine eng(m, b, r, 0.05, 0.05, layer, floor, floor_z);
    if (floor) {
      EXPECT_EQ(eng.wall_z(), floor_z);
      EXPECT_EQ(eng.pair_params(ContactKind::flow_wall).mu, eng.pair_params(ContactKind::flow_base).mu);
      EXPECT_EQ(eng.pair_params(ContactKind::flow_wall).c_n, eng.pair_params(ContactKind::flow_base).c_n);
    }
    eng.set_gravity_vector(0, 0, 0);
    const double v = 0.5;
    eng.add_particle(0.03, 0.03, floor_z + R + 1e-6, R, 0, 0, -v);
    bool through = false;
    try {
      for (int s = 0; s < 200000 && !(eng.vz()[0] > 0 && eng.z()[0] > floor_z + R + 2e-6); ++s) {
        eng.step();
        if (eng.z()[0] < floor_z) { through = true; break; }
      }
    } catch (const std::runtime_error&) {
      through = true;  // the engine's health check: lost below the base
    }
    if (!floor) {
      EXPECT_TRUE(through) << "without a floor the sphere must fall through the gap";
      continue;
    }
    ASSERT_FALSE(through);
    EXPECT_NEAR(eng.vz()[0] / v, 0.5, 0.0025);  // the base restitution
    // under gravity it settles on the floor
    eng.set_gravity_vector(0, 0, -9.81);
    for (int s = 0; s < 400000; ++s) eng.step();
    EXPECT_NEAR(eng.z()[0], floor_z + R, 1e-3 * R);
    EXPECT_LT(std::abs(eng.vz()[0]), 1e-3);
  }
}

TEST(EngineGuards, RefusesMaterialsNoGrainHas) {
  // The library entry point refuses what the case check refuses: a caller who builds the Engine
  // directly cannot crash it with a planet-sized grain or a modulus of nothing.
  RunSpec r = test_run(dt_100_steps());
  BaseSpec b;
  for (auto bad : {+[](Material& m) { m.d = 1e308; }, +[](Material& m) { m.density = 1e308; },
                   +[](Material& m) { m.youngs_modulus = 1e-30; },
                   +[](Material& m) { m.friction = 1e308; },
                   +[](Material& m) { m.d = std::nan(""); }}) {
    Material m = test_material();
    bad(m);
    EXPECT_THROW(Engine(m, b, r, 0.05, 0.05, BaseLayer{}, true), std::invalid_argument);
  }
  EXPECT_NO_THROW(Engine(test_material(), b, r, 0.05, 0.05, BaseLayer{}, true));
}
