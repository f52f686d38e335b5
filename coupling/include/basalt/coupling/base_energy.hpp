// Energy balance at the base: time averages, per unit base area, of the work
// done by base contact forces on the flow and of the energy dissipated in base contacts, from
// numbers the DEM provides per sample interval, with block-averaging standard errors.
//
//   W_base = <sum_samples work> / (t A),   D_base = <sum dissipated> / (t A),   Q_base = W_base - D_base,
// t the summed sample durations, A the base area; reported in units of rho_p (g d)^(3/2).
// Q_base is the "energy flux into the flow at the base". What the DEM must pass as
// `work` for Q_base to be the fluctuation-energy flux of kinetic theory is discussed in
// docs/coarse-graining-base-energy.md, "Base energy balance".
#pragma once

#include <cstddef>
#include <string>

#include "basalt/coupling/block_average.hpp"
#include "basalt/coupling/coarse_grain.hpp"

namespace basalt::coupling {

struct BaseEnergyResult {
  double W_base = 0, W_base_err = 0;
  double D_base = 0, D_base_err = 0;
  double Q_base = 0, Q_base_err = 0;
  std::size_t n_samples = 0;
  bool errors_converged = false;
};

class BaseEnergyAccumulator {
 public:
  // base_area in m^2; scales give rho_p (g d)^(3/2).
  BaseEnergyAccumulator(double base_area, const Scales& scales, std::size_t max_blocks = 1024);
  // work: J done by base contact forces on flow particles during the interval; dissipated: J
  // lost in base contacts during it (>= 0); duration: s (> 0).
  void add_sample(double work, double dissipated, double duration);
  std::size_t samples() const { return avg_.samples(); }
  BaseEnergyResult result() const;  // throws std::runtime_error without samples
  // The samples' sums as bytes and back (checkpoints of an averaging window; BlockAverager).
  std::string state() const { return avg_.state(); }
  void restore_state(const std::string& bytes, const std::string& what) { avg_.restore_state(bytes, what); }

 private:
  double area_, unit_;
  BlockAverager avg_;
};

}  // namespace basalt::coupling
