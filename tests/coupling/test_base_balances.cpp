// The base's traction against the layer it carries, on every base kind, through the whole chain
// DEM -> sampling hook -> coarse-graining (ProfileAccumulator's P_base and tau_base, in
// rho_p g d). Per unit base area, Newton's second law for the whole layer reads
//   normal:  P_base   = cos(theta) M + (1/(A rho_p g d)) dP_z/dt
//   shear:   tau_base = sin(theta) M - (1/(A rho_p g d)) dP_x/dt
// with M the exact hold-up (particle volume per base area, in d), P the layer's total momentum
// and A = L W: flow-flow forces cancel in pairs, gravity and the base are the only external
// forces. Averaged over a window, dP/dt becomes (P(end) - P(start)) / T, measured from the
// particle velocities at the window's ends, and the balance is exact at any time, steady or not.
// Three statements are tested:
//  * the unsteady balances, to the accuracy of the time quadrature (sampling every step);
//  * the normal balance without the momentum term, P_base = cos(theta) M within the error bar;
//  * where the flow is steady (a no-slip lattice), the shear balance without it,
//    tau_base = sin(theta) M within the error bar.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <numbers>
#include <vector>

#include "basalt/coupling/coarse_grain.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/dem/simulation.hpp"

using namespace basalt;

namespace {

constexpr double kTheta = 26.0;  // deg; the slope of test_chute_momentum, flowing on every base here

dem::BaseSpec flat_base() {
  dem::BaseSpec b;
  b.kind = dem::BaseKind::flat;  // wall friction mu_pw = 0.5
  return b;
}
dem::BaseSpec lattice_base(double R_a) {
  dem::BaseSpec b;
  b.kind = dem::BaseKind::lattice;
  b.size_ratio = 2.0;
  b.roughness = R_a;
  return b;
}
dem::BaseSpec random_base(double R_a) {
  dem::BaseSpec b;
  b.kind = dem::BaseKind::random;
  b.size_ratio = 2.0;
  b.roughness = R_a;
  return b;
}

struct Scene {
  dem::BaseSpec base;
  double H = 6.0, L = 6.0, W = 5.0;  // in d, before the lattice fit
  double t_flow = 0.5;   // s of flow after the tilt before the window opens
  double window = 1.0;   // s averaged
  std::uint64_t seed = 3;
};

struct Balance {
  double M = 0;              // exact hold-up [d]
  double weight = 0;         // cos(theta) M [rho_p g d]
  double drive = 0;          // sin(theta) M
  double a_x = 0, a_z = 0;   // (P(end) - P(start)) / (T A rho_p g d)
  double P_base = 0, P_base_err = 0, tau_base = 0, tau_base_err = 0;
  double u_start = 0, u_end = 0;  // mass-weighted mean down-slope velocity [sqrt(g d)]
  std::size_t n_flow = 0, samples = 0;
  double cpu_s = 0;
};

Balance measure(const Scene& s) {
  const std::clock_t c0 = std::clock();
  dem::Material m;  // the paper's material
  dem::FlowSpec f{kTheta, s.H, s.L, s.W};
  dem::RunSpec r;
  r.threads = 1;
  r.seed = s.seed;
  r.min_steps_per_contact = 10;  // the paper's dt = 1e-5 s gives 19 steps per worst-case contact
  // A sample at every step: then the sampled base force integrates exactly what velocity Verlet
  // integrates (see kQuadrature), and the unsteady balance holds to rounding.
  r.sample_every = 1;
  dem::Simulation sim(m, s.base, f, r);
  sim.fill();
  sim.average(s.t_flow, [](const dem::SampleView&) {});

  coupling::ProfileAccumulator acc({sim.L(), sim.W()}, {m.d, m.density, r.gravity}, {});
  std::vector<coupling::ContactSample> contacts;
  const auto momentum = [](const dem::SampleView& v, double& px, double& pz, double& mass) {
    px = pz = mass = 0;
    for (std::size_t i = 0; i < v.mass.size(); ++i) {
      px += v.mass[i] * v.vx[i];
      pz += v.mass[i] * v.vz[i];
      mass += v.mass[i];
    }
  };
  double px0, pz0, mass0;
  const double t0 = sim.view().t;
  momentum(sim.view(), px0, pz0, mass0);
  sim.average(s.window, [&](const dem::SampleView& v) {
    contacts.clear();
    for (const auto& c : v.contacts) contacts.push_back(coupling::to_contact_sample(c));
    acc.add_sample({v.x, v.y, v.z, v.vx, v.vy, v.vz, v.radius, v.mass}, contacts);
  }, /*with_contacts=*/true);
  const auto v = sim.view();
  double px1, pz1, mass1;
  momentum(v, px1, pz1, mass1);
  const auto cg = acc.result();

  Balance b;
  const double A = sim.L() * sim.W(), T = v.t - t0;
  for (double rad : v.radius) b.M += 4.0 / 3.0 * std::numbers::pi * rad * rad * rad;
  b.M /= A * m.d;
  const double th = kTheta * std::numbers::pi / 180.0;
  b.weight = std::cos(th) * b.M;
  b.drive = std::sin(th) * b.M;
  const double stress = m.density * r.gravity * m.d, vel = std::sqrt(r.gravity * m.d);
  b.a_x = (px1 - px0) / (T * A * stress);
  b.a_z = (pz1 - pz0) / (T * A * stress);
  b.P_base = cg.P_base, b.P_base_err = cg.P_base_err;
  b.tau_base = cg.tau_base, b.tau_base_err = cg.tau_base_err;
  b.u_start = px0 / mass0 / vel, b.u_end = px1 / mass1 / vel;
  b.n_flow = sim.n_flow();
  b.samples = cg.n_samples;
  b.cpu_s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  std::printf(
      "box %.2f d x %.2f d, R_a %.3f, %zu particles, window [%.2f, %.2f] s, %zu samples, u %.3f -> %.3f "
      "sqrt(gd), %.1f CPU s\n"
      "  M %.4f d | P_base %.4f +- %.4f, P_base/weight %.4f +- %.4f, a_z/weight %+.5f\n"
      "  tau_base %.4f +- %.4f, tau_base/drive %.4f +- %.4f, a_x/drive %+.5f\n"
      "  unsteady residuals / weight: normal %+.2e, shear %+.2e\n",
      sim.L() / m.d, sim.W() / m.d, sim.roughness().mean, b.n_flow, t0, v.t, b.samples, b.u_start,
      b.u_end, b.cpu_s, b.M, b.P_base, b.P_base_err, b.P_base / b.weight, b.P_base_err / b.weight,
      b.a_z / b.weight, b.tau_base, b.tau_base_err, b.tau_base / b.drive, b.tau_base_err / b.drive,
      b.a_x / b.drive, (b.P_base - b.weight - b.a_z) / b.weight,
      (b.tau_base - b.drive + b.a_x) / b.weight);
  std::fflush(stdout);
  return b;
}

// Sampled at every step, the window's mean base force differs from what velocity Verlet
// integrates (dt times the mean of the forces at each step's two ends) only by the end terms
// (F(start) - F(end)) / (2 N) over N >= 5e4 steps: 1e-3 of the weight allows instantaneous base
// forces up to 100 times the weight (the residuals measured here stay below 3e-5 of it, the
// largest on the flat wall, where impacts dominate).
constexpr double kQuadrature = 1e-3;
// The time-averaged normal traction differs from the weight by exactly a_z, the layer's mean
// normal acceleration over the window: its centre of mass cannot move far normal to the base, so
// a_z is small (measured below 0.7 % of the weight on the flat wall, the most agitated base, over
// 1 s); asserted below, and allowed for as a systematic.
constexpr double kNormalSystematic = 0.01;

void expect_normal_balance(const Balance& b) {
  EXPECT_LT(std::abs(b.P_base - b.weight - b.a_z), kQuadrature * b.weight)
      << "unsteady normal balance: P_base " << b.P_base << ", weight " << b.weight << ", a_z " << b.a_z;
  EXPECT_LT(std::abs(b.P_base - b.weight - b.a_z), 3 * b.P_base_err);
  EXPECT_LT(std::abs(b.a_z), kNormalSystematic * b.weight) << "the layer's normal momentum drifted";
  EXPECT_LT(std::abs(b.P_base - b.weight), 3 * b.P_base_err + kNormalSystematic * b.weight)
      << "P_base " << b.P_base << " +- " << b.P_base_err << ", weight cos(theta) M " << b.weight;
}

void expect_unsteady_shear_balance(const Balance& b) {
  EXPECT_LT(std::abs(b.tau_base - b.drive + b.a_x), kQuadrature * b.weight)
      << "unsteady shear balance: tau_base " << b.tau_base << ", drive " << b.drive << ", a_x " << b.a_x;
  EXPECT_LT(std::abs(b.tau_base - b.drive + b.a_x), 3 * b.tau_base_err);
}

// A slip base keeps accelerating at this slope for far longer than a test can run: the window
// must see a momentum change of many error bars for the unsteady balance to mean anything.
void expect_accelerating(const Balance& b) {
  EXPECT_GT(b.a_x, 3 * b.tau_base_err) << "the flow does not accelerate: a_x " << b.a_x;
}

}  // namespace

TEST(BaseBalances, FlatFrictionalPlane) {
  const Balance b = measure({flat_base()});
  expect_normal_balance(b);
  expect_unsteady_shear_balance(b);
  expect_accelerating(b);
}

TEST(BaseBalances, LatticeSlipBase) {
  const Balance b = measure({lattice_base(0.25)});
  expect_normal_balance(b);
  expect_unsteady_shear_balance(b);
  expect_accelerating(b);
}

// Mean R_a 0.3: a random base slips like a lattice of R_a = mean + sigma
// (docs/validation-campaign-models.md), and accelerates here like the slip lattice.
TEST(BaseBalances, RandomBase) {
  const Balance b = measure({random_base(0.3)});
  expect_normal_balance(b);
  expect_unsteady_shear_balance(b);
  expect_accelerating(b);
}

// In this box the layer is steady from about 3 s after the tilt (u = 1.3 +- 0.15 sqrt(g d) from
// there on, over seeds 3, 5, 7, 11): over 2 s its momentum change is below 1 % of the drive,
// inside the error bar of tau_base, so the base alone carries the drive.
TEST(BaseBalances, LatticeNoSlipBaseSteady) {
  Scene s{lattice_base(0.75)};
  s.t_flow = 3.0;
  s.window = 2.0;
  const Balance b = measure(s);
  expect_normal_balance(b);
  expect_unsteady_shear_balance(b);
  EXPECT_LT(std::abs(b.tau_base - b.drive), 3 * b.tau_base_err)
      << "steady shear balance: tau_base " << b.tau_base << " +- " << b.tau_base_err << ", drive sin(theta) M "
      << b.drive << " (a_x " << b.a_x << ")";
}

// Four times the base area (the lattice refitted to it): the error bars of a window half as long
// are smaller than the small box's.
TEST(BaseBalances, LatticeSlipBaseLargerBox) {
  Scene s{lattice_base(0.25)};
  s.L = 12.0;
  s.W = 10.0;
  s.window = 0.5;
  const Balance b = measure(s);
  expect_normal_balance(b);
  expect_unsteady_shear_balance(b);
  expect_accelerating(b);
}
