// Protocols on a tiny scene: fill, steady-state criterion, h_stop, sampling hook, outputs,
// refusal of bad input.
#include <unistd.h>  // getpid: temporary names unique to this process
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "basalt/dem/simulation.hpp"
#include "test_scene.hpp"

using namespace basalt::dem;

namespace {
using test::Scene;
Scene tiny_scene() {
  Scene s = test::lattice_scene(0.25, 20, 3, 5, 5);
  s.r.dt = 5e-6;
  s.r.t_max = 3.0;
  s.r.steady_window = 0.1;
  return s;
}
std::string tmp(const std::string& n) {
  return (std::filesystem::temp_directory_path() / ("basalt_dem_proto_" + std::to_string(::getpid()) + "_" + n)).string();
}
}  // namespace

TEST(Protocols, SteadyRuleMustHoldForAFurtherWindow) {
  // Samples every 0.01 s, a 1 s window (101 samples), 2 % tolerance.
  const double dt = 0.01, W = 1.0, tol = 0.02;
  const std::size_t window = 101;
  // (1) A flow that keeps accelerating at 4 %/s but pauses for 0.5 s at t = 3 s: the pause
  // lets single windows pass (the trap of a single-window rule), the rule must not be fooled.
  const auto ramp_with_pause = [](double t) {
    const double run = t < 3.0 ? t : (t < 3.5 ? 3.0 : t - 0.5);
    return 1.0 + 0.04 * run;
  };
  ProtocolState p;
  int single_window_passes = 0;
  for (int k = 0; k <= 800; ++k) {
    const double t = k * dt;
    ASSERT_FALSE(steady_sample(p, t, ramp_with_pause(t), window, W, tol, dt)) << "declared at t = " << t;
    if (p.sample_t.size() == window && p.steady_measure < tol) ++single_window_passes;
  }
  EXPECT_GT(single_window_passes, 0) << "the series must contain the trap for this test to mean anything";
  EXPECT_EQ(p.phase, ProtocolPhase::none);
  // (2) A stationary signal (1 % noise, deterministic): the window fills at t = 1 s, the test
  // then passes at every sample, so steady state is declared at t = 2 s.
  ProtocolState q;
  double t_steady = -1;
  for (int k = 0; k <= 400 && t_steady < 0; ++k) {
    const double t = k * dt;
    if (steady_sample(q, t, 1.0 + 0.01 * std::sin(37.0 * k), window, W, tol, dt)) t_steady = t;
  }
  EXPECT_NEAR(t_steady, 2.0, 0.5 * dt);
  EXPECT_TRUE(q.steady.reached);
  EXPECT_EQ(q.phase, ProtocolPhase::steady);
  EXPECT_NEAR(q.steady.ke_mean, 1.0, 2e-3);
  // (3) A slow exponential approach, KE = 1 - 0.5 exp(-t/2): the trend over the window first
  // falls below 2 % at t = t1; steady state comes one window later, not at t1.
  ProtocolState r;
  double t1 = -1;
  t_steady = -1;
  for (int k = 0; k <= 3000 && t_steady < 0; ++k) {
    const double t = k * dt;
    const bool steady = steady_sample(r, t, 1.0 - 0.5 * std::exp(-t / 2.0), window, W, tol, dt);
    if (t1 < 0 && r.sample_t.size() == window && r.steady_measure < tol) t1 = t;
    if (steady) t_steady = t;
  }
  ASSERT_GT(t1, 0);
  EXPECT_NEAR(t_steady, t1 + W, 0.5 * dt);
}

TEST(Protocols, ALongerSpanBoundsTheDriftStillToCome) {
  // KE = 1 - 0.5 exp(-t/tau), tau = 5 s, relaxing more slowly than the 2-s window: the trend over
  // one window passes while the flow still has more to gain than the tolerance; a span of five
  // windows (10 s, longer than tau) held for one window leaves at most about tol tau/span.
  const double dt = 0.01, W = 2.0, tol = 0.03, tau = 5.0;
  const auto ke = [&](double t) { return 1.0 - 0.5 * std::exp(-t / tau); };
  const auto declare = [&](int blocks) {
    const auto window = static_cast<std::size_t>(std::round(blocks * W / dt)) + 1;
    ProtocolState p;
    for (int k = 0; k <= 20000; ++k) {
      const double t = k * dt;
      if (steady_sample(p, t, ke(t), window, W, tol, dt)) return t;
    }
    return -1.0;
  };
  const double t_one = declare(1), t_five = declare(5);
  ASSERT_GT(t_one, 0);
  ASSERT_GT(t_five, 0);
  const auto still_to_come = [&](double t) { return (1.0 - ke(t)) / 1.0; };  // relative to KE(inf)
  std::printf("declared at t = %.2f s (one window) and %.2f s (five); drift still to come %.4f, %.4f\n",
              t_one, t_five, still_to_come(t_one), still_to_come(t_five));
  EXPECT_GT(t_five, t_one + W);  // the span must fill first: at least 5 W, then a hold of one W
  EXPECT_GE(t_five, 6 * W - 0.5 * dt);
  // One window: the drift left exceeds the tolerance itself; five: below tol tau/span.
  EXPECT_GT(still_to_come(t_one), tol);
  EXPECT_LT(still_to_come(t_five), tol * tau / (5 * W));
}

TEST(Protocols, RelativeTrendCriterion) {
  std::vector<double> t, flat, ramp;
  for (int i = 0; i <= 100; ++i) {
    t.push_back(0.01 * i);
    flat.push_back(1.0 + 0.01 * std::sin(37.0 * i));
    ramp.push_back(1.0 + 0.5 * t.back());
  }
  EXPECT_LT(relative_trend(t, flat), 0.01);
  EXPECT_NEAR(relative_trend(t, ramp), 0.5 / 1.25, 1e-12);  // |slope| * span / mean
}

TEST(Protocols, FillHStopObserverAndOutputs) {
  Scene s = tiny_scene();
  Simulation sim(s.m, s.b, s.f, s.r);
  std::printf("%s\n", sim.base_report().c_str());
  EXPECT_NEAR(sim.roughness().mean, 0.25, 1e-3);
  int progress_calls = 0;
  sim.set_progress([&](const Progress&) { ++progress_calls; }, 0.0);
  const std::string series = tmp("series.csv"), dump = tmp("dump.lammpstrj");
  std::filesystem::remove(dump);
  sim.open_series(series, "case tiny\nunits SI");
  sim.fill();
  const double H = s.f.H_over_d * s.m.d;
  ASSERT_GT(sim.n_flow(), 30u);
  for (double z : sim.engine().z()) EXPECT_LE(z, H);
  std::printf("filled: %zu flow, %zu base particles, z_com = %.2f d, t = %.3f s\n", sim.n_flow(),
              sim.n_base(), sim.engine().z_center_of_mass() / s.m.d, sim.engine().time());
  EXPECT_GT(progress_calls, 0);

  // h_stop from 20 deg on a thin layer: the pile stops at once
  HstopSpec hs;
  hs.hold_time = 0.05;
  const HstopResult h = sim.run_hstop(hs);
  ASSERT_TRUE(h.found);
  EXPECT_LE(h.theta_stop_deg, 20.0 + 1e-12);
  EXPECT_GT(h.h_stop_over_d, 1.0);
  EXPECT_LT(h.h_stop_over_d, 2 * s.f.H_over_d);
  std::printf("h_stop: theta_stop %.1f deg, h_stop %.2f d after %zu stage(s)\n", h.theta_stop_deg,
              h.h_stop_over_d, h.stages.size());

  // sampling hook with contacts: at rest the base carries the weight normal to it
  int calls = 0;
  double base_fz = 0, weight_n = 0;
  bool branches_ok = true;
  sim.average(0.005, [&](const SampleView& v) {
    ++calls;
    base_fz = 0;
    for (const auto& c : v.contacts) {
      if (c.kind != ContactKind::flow_flow) base_fz += c.f[2];
      if (c.kind == ContactKind::flow_flow) {
        double dx = v.x[c.i] - v.x[c.j], dy = v.y[c.i] - v.y[c.j];
        const double dz = v.z[c.i] - v.z[c.j];
        dx -= v.L * std::round(dx / v.L);
        dy -= v.W * std::round(dy / v.W);
        const double bx = c.branch_j[0] - c.branch_i[0], by = c.branch_j[1] - c.branch_i[1],
                     bz = c.branch_j[2] - c.branch_i[2];
        if (std::abs(bx - dx) > 1e-12 || std::abs(by - dy) > 1e-12 || std::abs(bz - dz) > 1e-12)
          branches_ok = false;
      }
    }
    double m = 0;
    for (double mi : v.mass) m += mi;
    weight_n = m * 9.81 * std::cos(sim.theta_deg() * M_PI / 180);
    EXPECT_EQ(v.type.size(), v.x.size());
  }, true);
  EXPECT_EQ(calls, static_cast<int>(std::lround(0.005 / s.r.dt)) / s.r.sample_every);
  EXPECT_TRUE(branches_ok);
  std::printf("base normal force %.6e N vs weight normal component %.6e N\n", base_fz, weight_n);
  EXPECT_NEAR(base_fz, weight_n, 0.02 * weight_n);

  sim.write_snapshot(dump);
  std::ifstream in(dump);
  std::string line;
  int atoms = -1, lines = 0;
  bool header = false;
  while (std::getline(in, line)) {
    if (line == "ITEM: ATOMS id type x y z vx vy vz radius") header = true;
    else if (header) ++lines;
    if (line == "ITEM: NUMBER OF ATOMS") { std::getline(in, line); atoms = std::stoi(line); }
  }
  EXPECT_TRUE(header);
  EXPECT_EQ(atoms, static_cast<int>(sim.n_flow() + sim.n_base()));
  EXPECT_EQ(lines, atoms);
  std::ifstream sc(series);
  std::getline(sc, line);
  EXPECT_EQ(line, "# case tiny");
  std::getline(sc, line);
  std::getline(sc, line);
  EXPECT_EQ(line, "t,kinetic_energy,z_com,mass_flux");
  const RunStats st = sim.stats();
  EXPECT_GT(st.particle_steps_per_s, 0);
  EXPECT_EQ(st.n_base, sim.n_base());
  std::printf("stats: %llu steps, %.3g particle-steps/s, %.2f s wall\n",
              static_cast<unsigned long long>(st.steps), st.particle_steps_per_s, st.wall_time_s);
  std::filesystem::remove(series);
  std::filesystem::remove(dump);
}

TEST(Protocols, RunToSteadyReportsTheCriterion) {
  // A layer on a rough base well above its h_stop (paper eq. 2.2: about 3.5 d at 26 deg) reaches
  // a steady flow; the report must say so, at a time within t_max, with the criterion met.
  // (At 24 deg, 1.6 h_stop, this box flows intermittently: KE swings by a factor 1.7.)
  Scene s = tiny_scene();
  s.b.roughness = 0.75;
  s.f.theta_deg = 26;
  s.f.H_over_d = 8;
  s.f.L_over_d = 8;
  s.f.W_over_d = 6;
  s.r.seed = 3;
  s.r.dt = 1e-5;
  s.r.min_steps_per_contact = 10;
  s.r.t_max = 8.0;
  // ~430 particles: after the ramp (KE x 10 in 3 s) the KE still swings by +-10 % over seconds
  // (measured: 0.0131-0.0180 J between t = 3 and 8 s), so a 2 % test is never held for a
  // window. 20 % over 1 s still refuses the ramp (a factor 2 per second) and is what a box this
  // small resolves; the 2 % tolerance is for scenes of thousands (docs/dem-protocols.md).
  s.r.steady_window = 1.0;
  s.r.steady_tolerance = 0.2;
  Simulation sim(s.m, s.b, s.f, s.r);
  sim.fill();
  const double t0 = sim.engine().time();
  const SteadyReport rep = sim.run_to_steady();
  std::printf("steady reached %d at t = %.3f s, relative change %.3g, KE %.3g J\n", rep.reached,
              rep.t_steady, rep.relative_change, rep.ke_mean);
  ASSERT_TRUE(rep.reached);
  EXPECT_LT(rep.relative_change, s.r.steady_tolerance);
  EXPECT_GE(rep.t_steady, t0 + 2 * s.r.steady_window);  // a full window, then held for another
  EXPECT_LE(rep.t_steady, s.r.t_max + s.r.dt * s.r.sample_every);
  // Steady means flowing here, not stopped: the mean speed is well above zero.
  const double v_mean = std::sqrt(2.0 * rep.ke_mean / sim.engine().total_mass());
  EXPECT_GT(v_mean, 0.05);
}

TEST(Protocols, RefusesBadInput) {
  Scene s = tiny_scene();
  {
    Scene t = s;
    t.r.dt = 1e-4;  // ~2 steps per contact
    try {
      Simulation sim(t.m, t.b, t.f, t.r);
      FAIL();
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("time step"), std::string::npos) << e.what();
    }
  }
  {
    Scene t = s;
    t.b.roughness = 1.2;
    EXPECT_THROW(Simulation(t.m, t.b, t.f, t.r), std::invalid_argument);
  }
  {
    Scene t = s;
    t.b.roughness = -1;
    t.b.spacing = 2.0;  // r = 2: epsilon <= 1.598
    EXPECT_THROW(Simulation(t.m, t.b, t.f, t.r), std::invalid_argument);
  }
  {
    Scene t = s;
    t.f.theta_deg = 90;
    EXPECT_THROW(Simulation(t.m, t.b, t.f, t.r), std::invalid_argument);
  }
  {
    // R_a = 0.75 holds the mean sphere, not the smallest of a +-20 % spread (0.8 d < 0.812 d)
    Scene t = s;
    t.b.kind = BaseKind::lattice;
    t.b.size_ratio = 2.0;
    t.b.spacing = -1;
    t.b.roughness = 0.75;
    t.m.size_spread = 0.2;
    try {
      Simulation sim(t.m, t.b, t.f, t.r);
      FAIL();
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("fall through the holes"), std::string::npos) << e.what();
    }
    t.m.size_spread = 0.15;  // 0.85 d passes no hole
    EXPECT_NO_THROW(Simulation(t.m, t.b, t.f, t.r));
  }
  {
    Scene t = s;
    t.m.restitution = 1.5;
    EXPECT_THROW(Simulation(t.m, t.b, t.f, t.r), std::invalid_argument);
  }
}

TEST(Protocols, FrictionlessSceneFillsWithoutHistory) {
  Scene s = tiny_scene();
  s.m.friction = 0;
  s.b.particle_friction = 0;
  s.f.H_over_d = 2;
  Simulation sim(s.m, s.b, s.f, s.r);
  sim.fill();
  EXPECT_GT(sim.n_flow(), 10u);
  sim.engine().run_steps(200);
  // no friction anywhere: no spin can arise
  double spin = 0;
  for (double w : sim.engine().wy()) spin += std::abs(w);
  EXPECT_EQ(spin, 0.0);
  EXPECT_EQ(sim.engine().energy().sliding_ff + sim.engine().energy().tangential_damping_fb, 0.0);
}

TEST(Protocols, RandomBaseHitsRequestedMeanRoughness) {
  // The mean R_a of a periodic triangulation is L W / (2 N A_m): a target R_a fixes N.
  Scene s = tiny_scene();
  s.b.kind = BaseKind::random;
  s.b.roughness = 0.45;
  s.f.L_over_d = 20;
  s.f.W_over_d = 10;
  Simulation sim(s.m, s.b, s.f, s.r);
  std::printf("%s\n", sim.base_report().c_str());
  EXPECT_EQ(sim.roughness().method, "periodic_delaunay");
  EXPECT_NEAR(sim.roughness().mean, 0.45, 0.002);  // N is rounded to an integer
  EXPECT_GT(sim.roughness().stddev, 0.05);
}
