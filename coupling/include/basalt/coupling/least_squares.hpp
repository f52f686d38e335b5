// General weighted nonlinear least squares with GSL (gsl_multifit_nlinear, trust region with
// Levenberg-Marquardt steps, central-difference Jacobian), the engine of every fit of the paper's
// laws (fits.hpp) and of the calibrations. A fit returns its values, standard errors
// sqrt(diag C) with C = (J^T J)^-1 chi^2/(n - p) (the covariance scaled by the residual
// variance; J the Jacobian of the residuals r_i = (y_i - f_i)/sigma_i), the residual norm, and
// whether it converged. A fit that does not converge, has fewer points than parameters or
// parameters the data cannot determine (singular J^T J) returns converged = false with the
// reason in `message`; require_converged() turns that into a FitError. See docs/fits.md.
#pragma once

#include <cstddef>
#include <functional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace basalt::coupling {

class FitError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct FitResult {
  std::string law;
  std::vector<std::string> names;
  std::vector<double> values, errors;
  std::vector<double> covariance;  // p x p, row-major, scaled by chi^2/(n - p)
  double chi2 = 0;                 // sum of squared (weighted) residuals
  double residual_norm = 0;        // sqrt(chi2)
  double reduced_chi2 = 0;         // chi2/(n - p); ~1 when sigma_i are honest
  std::size_t n_points = 0, iterations = 0;
  bool weighted = false;           // sigma_i were used
  bool converged = false;
  std::string message;

  double value(std::string_view name) const;
  double error(std::string_view name) const;
  const FitResult& require_converged() const;  // throws FitError with law and message
};

struct FitOptions {
  std::size_t max_iterations = 500;
  double xtol = 1e-10, gtol = 1e-10, ftol = 0.0;
};

// A parameter kept on one side of a limit by fitting q with p = limit +- exp(q); its error is
// mapped back with dp/dq (delta method).
struct ParameterBound {
  enum Kind { none, above, below } kind = none;  // above: p > limit; below: p < limit
  double limit = 0;
};

// General weighted least squares: minimise sum_i ((y_i - model(p, i))/sigma_i)^2.
// sigma empty: unweighted (all 1). Throws std::invalid_argument on mismatched sizes or
// non-finite data; never throws for a fit that merely fails (see converged).
FitResult least_squares(std::string law, std::vector<std::string> names,
                        std::vector<double> initial,
                        const std::function<double(std::span<const double>, std::size_t)>& model,
                        std::span<const double> y, std::span<const double> sigma = {},
                        std::vector<ParameterBound> bounds = {}, const FitOptions& options = {});

// True when sigma is a usable set of weights: non-empty, every entry finite and positive.
bool all_positive_finite(std::span<const double> sigma);

}  // namespace basalt::coupling
