// The whole chain DEM -> sampling hook -> coarse-graining checked against the momentum balance
// of a steady chute flow: tau/P = tan(theta) in the bulk, and P(z) = the weight of
// the material above, cos(theta) int_z^h phi dz'. A small rough-base scene that reaches steady
// state in about a second of simulated time.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "basalt/coupling/coarse_grain.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/dem/simulation.hpp"

using namespace basalt;

TEST(ChuteMomentumBalance, SteadyFlowOnARoughBaseCarriesItsWeight) {
  dem::Material m;  // the paper's material
  dem::BaseSpec b;
  b.kind = dem::BaseKind::lattice;
  b.size_ratio = 2.0;
  b.roughness = 0.75;  // no-slip regime: steady quickly
  const double theta = 26.0;  // 24 deg (1.6 h_stop at H = 8 d) flows intermittently in this box
  dem::FlowSpec f{theta, 8.0, 8.0, 6.0};
  dem::RunSpec r;
  r.threads = 1;
  r.min_steps_per_contact = 10;
  r.t_max = 8.0;
  // An 8 d x 6 d box of ~400 particles swings by +-20 % in KE over seconds after its ramp
  // (tests/dem/test_protocols.cpp, RunToSteady...): 30 % over 1 s refuses the ramp, 2 % is
  // never held by a box this small. The balance is tested on the time average.
  r.steady_window = 1.0;
  r.steady_tolerance = 0.3;
  r.seed = 3;
  // The balance is checked on one realisation of this small box over 1.5 s, whose noise is
  // about as large as the tolerance (bulk tau/P over seeds 3-6: 0.474-0.496 with the scalar laws,
  // 0.477-0.493 with avx512, tan theta = 0.488): the realisation is the scalar contact laws' (the
  // vector levels follow other trajectories from round-off on; tests/dem/test_simd*.cpp test them).
  r.simd = dem::SimdLevel::scalar;
  dem::Simulation sim(m, b, f, r);
  sim.fill();
  const auto steady = sim.run_to_steady();
  ASSERT_TRUE(steady.reached) << "no steady state within " << r.t_max << " s";

  coupling::ProfileAccumulator acc({sim.L(), sim.W()}, {m.d, m.density, 9.81}, {});
  std::vector<coupling::ContactSample> contacts;
  sim.average(1.5, [&](const dem::SampleView& v) {
    contacts.clear();
    for (const auto& c : v.contacts) contacts.push_back(coupling::to_contact_sample(c));
    acc.add_sample({v.x, v.y, v.z, v.vx, v.vy, v.vz, v.radius, v.mass}, contacts);
  }, /*with_contacts=*/true);
  const auto cg = acc.result();
  const auto& p = cg.profile;
  const double tan_theta = std::tan(theta * std::numbers::pi / 180.0);
  const double cos_theta = std::cos(theta * std::numbers::pi / 180.0);
  // Weight above each slab centre from the coarse-grained phi (slabs of 1 d: the half slab
  // above the centre plus every slab above).
  std::vector<double> weight(p.size(), 0.0);
  double above = 0.0;
  for (std::size_t i = p.size(); i-- > 0;) {
    weight[i] = cos_theta * (above + 0.5 * p.phi[i]);
    above += p.phi[i];
  }
  // Bulk: away from the base and from the saltating top. tau/P = tan(theta) is tested on the
  // bulk mean (each row carries about 1 % statistical error); P against the weight row by row.
  int bulk_rows = 0;
  double tau_sum = 0, P_sum = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    std::printf("z %.1f phi %.3f P %.4f weight %.4f mu %.4f (+-%.4f)\n", p.z[i], p.phi[i], p.P[i],
                weight[i], p.mu[i], cg.errors.mu[i]);
    if (p.z[i] < 2.0 || p.z[i] > cg.h - 2.5) continue;
    ++bulk_rows;
    tau_sum += p.tau[i];
    P_sum += p.P[i];
    EXPECT_NEAR(p.P[i], weight[i], 0.02 * weight[i]) << "z = " << p.z[i];
  }
  ASSERT_GE(bulk_rows, 3);
  EXPECT_NEAR(tau_sum / P_sum, tan_theta, 0.02 * tan_theta);
  // The base carries the whole weight, including the particles that sit in the base's voids
  // below z = 0 (not in any slab): P_base = cos(theta) M with the exact hold-up M.
  const auto v = sim.view();
  double M = 0;
  for (double rad : v.radius) M += 4.0 / 3.0 * std::numbers::pi * rad * rad * rad;
  M /= sim.L() * sim.W() * m.d;
  std::printf("hold-up %.4f, sum of slab phi %.4f, P_base %.4f (+-%.4f), mu_w %.4f, tau/P bulk %.4f\n",
              M, above, cg.P_base, cg.P_base_err, cg.mu_w, tau_sum / P_sum);
  EXPECT_NEAR(cg.P_base, cos_theta * M, 0.01 * cos_theta * M);
  EXPECT_NEAR(cg.mu_w, tan_theta, 0.02 * tan_theta);
}
