// Energy bookkeeping on a small chute: gravity work = dissipation + change of kinetic and
// elastic energy, with the flow-flow / flow-base split.
#include <gtest/gtest.h>

#include <cstdio>

#include "dem_test_util.hpp"

using namespace basalt::dem;
using namespace basalt::dem::test;

namespace {
// t_off > 0: the ledger is switched off for the first t_off seconds (nothing may accumulate)
// and the balance is taken over the window after it, as `basalt run` does while averaging.
double check_balance(double mu, double dt, double tol, double t_off = 0) {
  Engine eng = small_chute(dt, 5, 4, 4, 5, mu, 25.0);
  if (t_off > 0) {
    eng.set_energy_tracking(false);
    eng.run_steps(static_cast<std::uint64_t>(t_off / dt));
    const EnergyLedger off = eng.energy();
    EXPECT_EQ(off.gravity_work, 0.0);
    EXPECT_EQ(off.dissipation(), 0.0);
    EXPECT_EQ(off.base_work_on_flow, 0.0);
    EXPECT_EQ(off.tangential_stiffness_work, 0.0);
    EXPECT_GT(eng.kinetic_energy(), 0.0) << "the chute must be flowing while the ledger is off";
    eng.set_energy_tracking(true);
  }
  const double K0 = eng.kinetic_energy(), U0 = eng.elastic_energy().total();
  eng.run_steps(static_cast<std::uint64_t>(0.12 / dt));
  const auto& L = eng.energy();
  const double K1 = eng.kinetic_energy();
  const ElasticEnergy U1 = eng.elastic_energy();
  const double lhs = L.gravity_work + L.tangential_stiffness_work;
  const double rhs = (K1 - K0) + (U1.total() - U0) + L.dissipation();
  const double err = (lhs - rhs) / L.gravity_work;
  std::printf("mu = %.1f dt = %.1e: W_g = %.6e J, dKE = %.4e, dU = %.3e (tangential %.2e),\n"
              "  dissipation ff: normal %.4e tangential %.4e sliding %.4e;\n"
              "  fb: normal %.4e tangential %.4e sliding %.4e; base work on flow %.4e;\n"
              "  stiffness work %.3e; balance error %.3e of W_g, contacts %zu\n", mu, dt, L.gravity_work, K1 - K0,
              U1.total() - U0, U1.tangential, L.normal_damping_ff, L.tangential_damping_ff,
              L.sliding_ff, L.normal_damping_fb, L.tangential_damping_fb, L.sliding_fb,
              L.base_work_on_flow, L.tangential_stiffness_work, err, eng.contact_count());
  EXPECT_GT(L.dissipation_fb(), 0.0);
  EXPECT_GT(L.dissipation_ff(), 0.0);
  if (mu > 0) {
    EXPECT_GT(L.sliding_ff + L.sliding_fb, 0.0);
    EXPECT_GT(L.tangential_damping_ff + L.tangential_damping_fb, 0.0);
  } else {
    EXPECT_EQ(L.sliding_ff + L.sliding_fb + L.tangential_damping_ff, 0.0);
  }
  EXPECT_GT(L.dissipation(), 0.2 * lhs) << "the test must dissipate a fair share";
  EXPECT_LT(std::abs(err), tol);
  // The base removes energy from the flow: its work is the negative of the base-contact
  // dissipation plus the elastic energy stored in base contacts.
  EXPECT_LT(L.base_work_on_flow, 0.0);
  return err;
}
}  // namespace

TEST(EnergyBalance, FrictionlessChute) {
  const double e1 = check_balance(0.0, 5e-6, 1e-3);
  const double e2 = check_balance(0.0, 2.5e-6, 5e-4);
  EXPECT_LT(std::abs(e2), 0.6 * std::abs(e1)) << "the balance error must fall with dt";
}
TEST(EnergyBalance, FrictionalChuteClosesToFirstOrderInDt) {
  // The tangential spring is advanced explicitly: its energy closes to O(dt)
  // (docs/dem-robustness.md, "Energy bookkeeping").
  const double e1 = check_balance(0.5, 5e-6, 0.02);
  const double e2 = check_balance(0.5, 2.5e-6, 0.01);
  EXPECT_LT(std::abs(e2), 0.6 * std::abs(e1)) << "the balance error must fall with dt";
}

// basalt run sums the ledger only while averaging: switched off, nothing may accumulate;
// switched on mid-flow, the ledger's differences over the window must close the balance as
// in a run tracked from the start (a channel left out, or gravity work summed while off,
// breaks one of the two). Same tolerance as the tracked-from-the-start chute at this dt.
TEST(EnergyBalance, LedgerSwitchedOnMidRunBalancesOverItsWindow) {
  check_balance(0.5, 5e-6, 0.02, 0.06);
}
