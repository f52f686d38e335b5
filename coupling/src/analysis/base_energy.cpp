#include "basalt/coupling/base_energy.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

namespace basalt::coupling {

BaseEnergyAccumulator::BaseEnergyAccumulator(double base_area, const Scales& s, std::size_t max_blocks)
    : area_(base_area), unit_(s.rho_p * std::pow(s.g * s.d, 1.5)), avg_(3, max_blocks) {
  if (!(base_area > 0)) throw std::invalid_argument("base energy: base area must be > 0");
  if (!(unit_ > 0)) throw std::invalid_argument("base energy: d, rho_p and g must be > 0");
}

void BaseEnergyAccumulator::add_sample(double work, double dissipated, double duration) {
  if (!(duration > 0) || !std::isfinite(work) || !std::isfinite(dissipated))
    throw std::invalid_argument("base energy: duration must be > 0 and energies finite");
  const double s[3] = {work, dissipated, duration};
  avg_.add(s);
}

BaseEnergyResult BaseEnergyAccumulator::result() const {
  if (avg_.samples() == 0) throw std::runtime_error("base energy: no samples");
  // Rates as ratios of time sums (intervals of unequal length weigh by their duration).
  const double a = area_, u = unit_;
  const BlockedEstimate e = avg_.estimate([a, u](std::span<const double> m) {
    const double W = m[0] / (m[2] * a) / u, D = m[1] / (m[2] * a) / u;
    return std::vector<double>{W, D, W - D};
  });
  BaseEnergyResult r;
  r.W_base = e.value[0], r.W_base_err = e.error[0];
  r.D_base = e.value[1], r.D_base_err = e.error[1];
  r.Q_base = e.value[2], r.Q_base_err = e.error[2];
  r.n_samples = avg_.samples();
  r.errors_converged = e.plateau[0] && e.plateau[1] && e.plateau[2];
  return r;
}

}  // namespace basalt::coupling
