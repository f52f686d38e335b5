// General weighted nonlinear least squares with GSL (least_squares.hpp).
#include "basalt/coupling/least_squares.hpp"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_multifit_nlinear.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace basalt::coupling {

namespace {
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// GSL's default error handler aborts the process; fits report errors through status codes, so
// the handler is switched off for the duration of a fit and restored afterwards.
struct GslHandlerOff {
  gsl_error_handler_t* old;
  GslHandlerOff() : old(gsl_set_error_handler_off()) {}
  ~GslHandlerOff() { gsl_set_error_handler(old); }
};

struct Context {
  const std::function<double(std::span<const double>, std::size_t)>* model;
  std::span<const double> y, sigma;
  const std::vector<ParameterBound>* bounds;
  std::vector<double> p;  // external parameters of the current evaluation
};

double to_external(double q, const ParameterBound& b) {
  switch (b.kind) {
    case ParameterBound::above: return b.limit + std::exp(q);
    case ParameterBound::below: return b.limit - std::exp(q);
    default: return q;
  }
}
double to_internal(double p, const ParameterBound& b) {
  switch (b.kind) {
    case ParameterBound::above: return std::log(std::max(p - b.limit, 1e-12));
    case ParameterBound::below: return std::log(std::max(b.limit - p, 1e-12));
    default: return p;
  }
}
double derivative_external(double q, const ParameterBound& b) {
  return b.kind == ParameterBound::none ? 1.0 : std::exp(q);  // |dp/dq|
}

int residuals(const gsl_vector* q, void* data, gsl_vector* f) {
  auto& c = *static_cast<Context*>(data);
  for (std::size_t j = 0; j < c.p.size(); ++j) c.p[j] = to_external(gsl_vector_get(q, j), (*c.bounds)[j]);
  for (std::size_t i = 0; i < c.y.size(); ++i) {
    const double s = c.sigma.empty() ? 1.0 : c.sigma[i];
    double r;
    try {
      r = (c.y[i] - (*c.model)(c.p, i)) / s;
    } catch (...) {  // e.g. std::domain_error of a closure: never let it cross GSL's C frames
      r = std::numeric_limits<double>::infinity();
    }
    // A trial step outside the model's domain: a huge but finite residual makes the trust
    // region reject the step instead of aborting the iteration.
    if (!std::isfinite(r)) r = 1e100;
    gsl_vector_set(f, i, r);
  }
  return GSL_SUCCESS;
}

}  // namespace

bool all_positive_finite(std::span<const double> s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](double v) { return std::isfinite(v) && v > 0; });
}

double FitResult::value(std::string_view name) const {
  for (std::size_t j = 0; j < names.size(); ++j)
    if (names[j] == name) return values[j];
  throw std::out_of_range(fmt::format("fit {}: no parameter '{}'", law, name));
}
double FitResult::error(std::string_view name) const {
  for (std::size_t j = 0; j < names.size(); ++j)
    if (names[j] == name) return errors[j];
  throw std::out_of_range(fmt::format("fit {}: no parameter '{}'", law, name));
}
const FitResult& FitResult::require_converged() const {
  if (!converged) throw FitError(fmt::format("fit of {} failed: {}", law, message));
  return *this;
}

FitResult least_squares(std::string law, std::vector<std::string> names, std::vector<double> initial,
                        const std::function<double(std::span<const double>, std::size_t)>& model,
                        std::span<const double> y, std::span<const double> sigma,
                        std::vector<ParameterBound> bounds, const FitOptions& options) {
  const std::size_t n = y.size(), p = initial.size();
  if (names.size() != p) throw std::invalid_argument("least_squares: names and initial values differ in size");
  if (!sigma.empty() && sigma.size() != n) throw std::invalid_argument("least_squares: sigma and y differ in size");
  if (bounds.empty()) bounds.assign(p, {});
  if (bounds.size() != p) throw std::invalid_argument("least_squares: bounds and parameters differ in size");
  for (double v : y)
    if (!std::isfinite(v)) throw std::invalid_argument("fit of " + law + ": non-finite data value");
  if (!sigma.empty() && !all_positive_finite(sigma))
    throw std::invalid_argument("fit of " + law + ": standard errors must be finite and > 0");

  FitResult r;
  r.law = std::move(law);
  r.names = std::move(names);
  r.values = initial;
  r.errors.assign(p, nan);
  r.covariance.assign(p * p, nan);
  r.n_points = n;
  r.weighted = !sigma.empty();
  if (n <= p) {
    r.message = fmt::format("{} data points for {} parameters: nothing to fit", n, p);
    return r;
  }
  for (std::size_t j = 0; j < p; ++j) {
    if (bounds[j].kind == ParameterBound::above && !(initial[j] > bounds[j].limit))
      initial[j] = bounds[j].limit + 0.1 * std::max(1.0, std::abs(bounds[j].limit));
    if (bounds[j].kind == ParameterBound::below && !(initial[j] < bounds[j].limit))
      initial[j] = bounds[j].limit - 0.1 * std::max(1.0, std::abs(bounds[j].limit));
  }

  GslHandlerOff guard;
  Context ctx{&model, y, sigma, &bounds, std::vector<double>(p)};
  gsl_multifit_nlinear_fdf fdf;
  fdf.f = residuals;
  fdf.df = nullptr;  // Jacobian by finite differences
  fdf.fvv = nullptr;
  fdf.n = n;
  fdf.p = p;
  fdf.params = &ctx;
  gsl_multifit_nlinear_parameters fp = gsl_multifit_nlinear_default_parameters();
  fp.trs = gsl_multifit_nlinear_trs_lm;
  fp.fdtype = GSL_MULTIFIT_NLINEAR_CTRDIFF;
  gsl_multifit_nlinear_workspace* w = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &fp, n, p);
  std::vector<double> q(p);
  for (std::size_t j = 0; j < p; ++j) q[j] = to_internal(initial[j], bounds[j]);
  gsl_vector_view q0 = gsl_vector_view_array(q.data(), p);
  int status = gsl_multifit_nlinear_init(&q0.vector, &fdf, w);
  int info = 0;
  if (status == GSL_SUCCESS)
    status = gsl_multifit_nlinear_driver(options.max_iterations, options.xtol, options.gtol, options.ftol,
                                         nullptr, nullptr, &info, w);
  const gsl_vector* x = gsl_multifit_nlinear_position(w);
  const gsl_vector* f = gsl_multifit_nlinear_residual(w);
  gsl_matrix* J = gsl_multifit_nlinear_jac(w);
  r.iterations = gsl_multifit_nlinear_niter(w);
  const double norm = gsl_blas_dnrm2(f);
  r.chi2 = norm * norm;
  r.residual_norm = norm;
  r.reduced_chi2 = r.chi2 / static_cast<double>(n - p);
  for (std::size_t j = 0; j < p; ++j) r.values[j] = to_external(gsl_vector_get(x, j), bounds[j]);

  // "No progress" is also how GSL ends at an exact stationary point; accept it there, judged by
  // the gradient test of gsl_multifit_nlinear_test: max_j |g_j| max(|x_j|, 1) <= gtol' max(chi2/2, 1).
  // The driver also reports GSL_EMAXITER with info = GSL_ENOPROG when not even the first
  // step improved on the start (a start at the optimum, e.g. the linear fits' closed-form guess).
  const bool no_progress = status == GSL_ENOPROG || (status == GSL_EMAXITER && info == GSL_ENOPROG);
  bool ok = status == GSL_SUCCESS;
  if (no_progress) {
    gsl_vector* g = gsl_vector_alloc(p);
    gsl_blas_dgemv(CblasTrans, 1.0, J, f, 0.0, g);
    double gmax = 0;
    for (std::size_t j = 0; j < p; ++j)
      gmax = std::max(gmax, std::abs(gsl_vector_get(g, j)) * std::max(std::abs(gsl_vector_get(x, j)), 1.0));
    gsl_vector_free(g);
    ok = gmax <= 1e-6 * std::max(0.5 * r.chi2, 1.0);
  }
  if (!ok) {
    r.message = no_progress ? std::string("no step reduces the residual, and the start is not a stationary point")
                : status == GSL_EMAXITER
                    ? fmt::format("no convergence in {} iterations", options.max_iterations)
                    : fmt::format("GSL stopped: {}", gsl_strerror(status));
  } else if (r.chi2 >= 1e100) {
    ok = false;
    r.message = "the model is undefined at the data for every parameter tried";
  } else {
    gsl_matrix* C = gsl_matrix_alloc(p, p);
    gsl_multifit_nlinear_covar(J, 1e-12, C);
    const double scale = r.chi2 / static_cast<double>(n - p);
    for (std::size_t a = 0; a < p; ++a) {
      const double da = derivative_external(gsl_vector_get(x, a), bounds[a]);
      for (std::size_t b = 0; b < p; ++b) {
        const double db = derivative_external(gsl_vector_get(x, b), bounds[b]);
        r.covariance[a * p + b] = gsl_matrix_get(C, a, b) * da * db * scale;
      }
    }
    gsl_matrix_free(C);
    for (std::size_t j = 0; j < p; ++j) {
      const double v = r.covariance[j * p + j];
      // gsl_multifit_nlinear_covar zeroes the rows of parameters J cannot resolve.
      if (!(v > 0) && scale > 0) {
        ok = false;
        r.message = fmt::format("parameter '{}' is not determined by the data (singular J^T J)", r.names[j]);
      }
      r.errors[j] = v >= 0 ? std::sqrt(v) : nan;
    }
    if (ok) r.message = fmt::format("converged in {} iterations", r.iterations);
  }
  r.converged = ok;
  gsl_multifit_nlinear_free(w);
  return r;
}

}  // namespace basalt::coupling
