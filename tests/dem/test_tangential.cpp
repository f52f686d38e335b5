// Tangential contact law (docs/dem-contact-laws.md T1-T4 and docs/dem-peers.md):
// oblique impacts on the flat wall against rigid-body theory, the Coulomb bound in every step,
// and the tangential spring and damping of a resting sphere against the linear oscillator.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "dem_test_util.hpp"

using namespace basalt::dem;
using namespace basalt::dem::test;

namespace {

constexpr double kR = 0.0025, kC = 0.025;  // sphere radius, centre of the 0.05 m box
constexpr double kK = 0.4;                 // I / (m R^2) of a solid sphere

Engine wall_engine(double e, double mu, double dt) {
  Material m = test_material(e, mu);
  BaseSpec b;
  b.kind = BaseKind::flat;
  b.restitution = e;
  b.wall_friction = mu;
  RunSpec r = test_run(dt);
  r.min_steps_per_contact = 1.0;
  r.max_impact_speed = 1.0;
  return Engine(m, b, r, 0.05, 0.05, BaseLayer{}, true);
}

struct Impact {
  double e_n = 0, e_t = 0;       // -v_n'/v_n, -v_t'/v_t of the contact point
  double dvt_over_mu_dvn = 0;    // |change of the centre's tangential velocity| / (mu |change of v_n|)
  double spin_over_rigid = 0;    // R |change of w| / ((1/K) mu |change of v_n|)
  double coulomb_max = 0;        // max over the contact of |F_t| / (mu F_n)
  double delta_max = 0;          // largest overlap
};

// A sphere without spin hits the wall z = 0 at speed v with tan(theta) = v_t / v_n; the contact
// starts after 3 steps. No gravity.
Impact wall_impact(double tan_theta, double v, double e, double mu, double dt) {
  Engine eng = wall_engine(e, mu, dt);
  eng.set_gravity_vector(0, 0, 0);
  const double th = std::atan(tan_theta), vn = v * std::cos(th), vt = v * std::sin(th);
  const double t0 = 3 * dt;
  eng.add_particle(kC - vt * t0, kC, kR + vn * t0, kR, vt, 0, -vn);
  Impact out;
  bool touched = false;
  for (int s = 0; s < 10000000; ++s) {
    eng.step();
    const double fz = eng.fz()[0], ft = std::hypot(eng.fx()[0], eng.fy()[0]);
    const bool in_contact = eng.z()[0] < kR;
    if (in_contact && fz > 0.0) out.coulomb_max = std::max(out.coulomb_max, ft / (mu * fz));
    out.delta_max = std::max(out.delta_max, kR - eng.z()[0]);
    touched = touched || in_contact;
    if (touched && !in_contact) break;
  }
  eng.step();
  const double vx = eng.vx()[0], vz = eng.vz()[0], wy = eng.wy()[0];
  const double vc = vx - kR * wy;  // contact point on z = 0: v - R (w x e_z)
  out.e_n = vz / vn;
  out.e_t = -vc / vt;
  out.dvt_over_mu_dvn = (vt - vx) / (mu * (vz + vn));
  out.spin_over_rigid = kR * wy * kK / (mu * (vz + vn));
  return out;
}

}  // namespace

TEST(TangentialContact, GrossSlidingImpactMatchesRigidBodyTheory) {
  // Gross sliding (psi >= 1): the friction impulse is mu times the normal impulse (Walton;
  // Di Renzo & Di Maio 2004), whatever the stiffness and damping. So the centre's tangential
  // velocity changes by exactly mu times the change of v_n, and the spin by (1/K) times that
  // over R, less the lever-arm effect: the torque arm is R - delta (the contact point on the
  // plane), so R dw / ((1/K) mu dv_n) lies in [1 - delta_max/R, 1]. The contact point's
  // tangential restitution is then the rigid-body e_t = mu (1 + e_n)(1 + 1/K) / tan(theta) - 1
  // = 1/psi - 1 (psi = tan(theta) / (mu (1 + e_n)(1 + 1/K)), measured e_n), within
  // (1/psi)(1/K)/(1 + 1/K) delta_max/R from the lever arm (0.35 % at psi = 1.2 here).
  const double e = 0.8, mu = 0.5, dt = 2e-6;
  for (double psi : {1.2, 1.5, 2.0, 4.0}) {
    const double tan_theta = psi * mu * (1 + e) * (1 + 1 / kK);
    const Impact r = wall_impact(tan_theta, 0.5, e, mu, dt);
    const double theory = mu * (1 + r.e_n) * (1 + 1 / kK) / tan_theta - 1;
    const double lever = r.delta_max / kR;
    std::printf("psi %.2f: e_n %.5f  e_t %+.5f (rigid %+.5f)  dv_t/(mu dv_n) %.7f  spin/rigid %.5f "
                "(delta_max/R %.4f)  max|Ft|/(mu Fn) %.6f\n", psi, r.e_n, r.e_t, theory,
                r.dvt_over_mu_dvn, r.spin_over_rigid, lever, r.coulomb_max);
    EXPECT_NEAR(r.dvt_over_mu_dvn, 1.0, 1e-4) << "psi = " << psi;
    EXPECT_LE(r.spin_over_rigid, 1.0 + 1e-4) << "psi = " << psi;
    EXPECT_GE(r.spin_over_rigid, 1.0 - lever - 1e-4) << "psi = " << psi;
    EXPECT_NEAR(r.e_t, theory, (1 / psi) * (1 / kK) / (1 + 1 / kK) * lever + 1e-4) << "psi = " << psi;
  }
}

TEST(TangentialContact, ForceNeverExceedsTheCoulombLimit) {
  // |F_t| <= mu F_n in every step of impacts from near-normal to grazing (docs/dem-contact-laws.md T4: the
  // damping is part of the Coulomb test). LIGGGHTS 3.8 tests the spring alone and adds the
  // damping on top: there the ratio reaches 1.2-5 in these impacts (bench/contact_compare.py).
  const double e = 0.8, mu = 0.5, dt = 1e-5;
  for (double psi : {0.1, 0.2, 0.3, 0.5, 0.7, 0.9, 1.5, 4.0}) {
    const double tan_theta = psi * mu * (1 + e) * (1 + 1 / kK);
    const Impact r = wall_impact(tan_theta, 0.5, e, mu, dt);
    std::printf("psi %.2f: max|Ft|/(mu Fn) = %.12f, e_t %+.4f\n", psi, r.coulomb_max, r.e_t);
    EXPECT_LE(r.coulomb_max, 1.0 + 1e-9) << "psi = " << psi;
    EXPECT_GT(r.coulomb_max, 0.0);
  }
}

TEST(TangentialContact, RestingSphereSpringAndDampingMatchTheLinearOscillator) {
  // A sphere resting on the wall under gravity gets a small tangential kick (it sticks). The
  // contact point oscillates like a damped linear oscillator: k_t = 8 G* sqrt(R delta_0),
  // effective mass m_t = m K/(1+K) = 2m/7 (translation and spin), damping
  // gamma_t = c_t sqrt(k_t m), c_t = -2 sqrt(5/6) beta(e_n) (T1). The period checks k_t, the
  // logarithmic decrement checks c_t: c_t = c_n (LIGGGHTS with the exported e) would give a
  // 5 % larger decrement; tolerance 1 % on both (measured: 0.05 % at dt = 1e-6 s).
  const double e = 0.8, mu = 0.5, dt = 1e-6, g = 9.81, v0 = 1e-3;
  Engine eng = wall_engine(e, mu, dt);
  eng.set_gravity_vector(0, 0, -g);
  const PairParams& p = eng.pair_params(ContactKind::flow_wall);
  const double m = test_material().density * 4.0 / 3.0 * M_PI * kR * kR * kR;
  const double d0 = std::pow(m * g / (4.0 / 3.0 * p.E_star * std::sqrt(kR)), 2.0 / 3.0);
  eng.add_particle(kC, kC, kR - d0, kR, v0, 0, 0);
  const double kt = 8.0 * p.G_star * std::sqrt(kR * d0), mt = m * kK / (1 + kK);
  const double c_t = closed_form_damping_prefactor(e);  // T1, not the engine's value
  const double w0 = std::sqrt(kt / mt), zeta = c_t * std::sqrt(kt * m) / (2.0 * mt * w0);
  const double period = 2 * M_PI / (w0 * std::sqrt(1 - zeta * zeta));
  const double decrement = 2 * M_PI * zeta / std::sqrt(1 - zeta * zeta);
  // contact-point velocity about its final (rolling) value: peaks of the oscillation
  const int steps = static_cast<int>(8 * period / dt);
  std::vector<double> vc(static_cast<std::size_t>(steps));
  double coulomb_max = 0;
  for (int s = 0; s < steps; ++s) {
    eng.step();
    vc[static_cast<std::size_t>(s)] = eng.vx()[0] - kR * eng.wy()[0];
    coulomb_max = std::max(coulomb_max, std::abs(eng.fx()[0]) / (mu * (eng.fz()[0] + m * g)));
  }
  ASSERT_LT(coulomb_max, 0.9) << "the kick must not make the contact slide";
  // The contact point comes to rest (rolling without slip): oscillation about zero.
  std::vector<double> t_peak, a_peak;
  for (int s = 1; s + 1 < steps; ++s) {
    const auto k = static_cast<std::size_t>(s);
    if (vc[k] > vc[k - 1] && vc[k] >= vc[k + 1] && vc[k] > 0) {
      t_peak.push_back(s * dt);
      a_peak.push_back(vc[k]);
    }
  }
  ASSERT_GE(t_peak.size(), 4u);
  const double per = (t_peak[3] - t_peak[0]) / 3.0;
  const double dec = std::log(a_peak[0] / a_peak[3]) / 3.0;
  std::printf("period %.6e s (theory %.6e, %+.3f%%), log decrement %.5f (theory %.5f, %+.3f%%), "
              "c_t = %.5f, max|Ft|/(mu Fn) %.3f\n", per, period, 100 * (per - period) / period, dec,
              decrement, 100 * (dec - decrement) / decrement, c_t, coulomb_max);
  EXPECT_NEAR(per, period, 0.01 * period);
  EXPECT_NEAR(dec, decrement, 0.01 * decrement);
}
