#include "basalt/coupling/fits_json.hpp"

#include <limits>

namespace basalt::coupling {

JsonObject law_fits_json(const LawFits& f) {
  JsonObject j;
  long long used = 0, failed = 0;
  for (const auto& r : f.runs) (r.ok ? used : failed) += 1;
  j.set("runs_used", used).set("runs_failed", failed);
  add_fit_to_json(j, f.alpha, "alpha_");
  add_fit_to_json(j, f.mu_of_I, "muI_");
  add_fit_to_json(j, f.phi_of_I_linear, "phiI_linear_");
  add_fit_to_json(j, f.phi_of_I_cubic, "phiI_cubic_");
  add_fit_to_json(j, f.slip.flat, "slip_flat_");
  add_fit_to_json(j, f.slip.roughness, "slip_Ra_");
  add_fit_to_json(j, f.beta, "beta_");
  return j;
}

void add_fit_to_json(JsonObject& j, const FitResult& r, const std::string& prefix) {
  // A fit that did not converge reports no values: its starting guess (often the paper's
  // value) must never be read as a result.
  const double none = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = 0; k < r.names.size(); ++k) {
    j.set(prefix + r.names[k], r.converged ? r.values[k] : none);
    j.set(prefix + r.names[k] + "_err", r.converged ? r.errors[k] : none);
  }
  j.set(prefix + "converged", r.converged);
  j.set(prefix + "residual_norm", r.residual_norm);
  j.set(prefix + "reduced_chi2", r.reduced_chi2);
  j.set(prefix + "n_points", static_cast<long long>(r.n_points));
  if (!r.converged) j.set(prefix + "message", r.message);
}

}  // namespace basalt::coupling
