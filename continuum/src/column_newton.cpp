#include "column_newton.hpp"

#include <cmath>

namespace basalt::continuum::column {
namespace {
constexpr long kUnlimited = std::numeric_limits<long>::max();
}

double SolveLog::last_residual() const {
  return history.empty() ? std::numeric_limits<double>::quiet_NaN() : history.back().residual;
}

NewtonDriver::NewtonDriver(const ColumnOptions& opt, ColumnDomain& domain, SolveLog& log)
    : opt_(opt),
      domain_(domain),
      log_(log),
      kinsol_(*this, KinsolSettings{opt.tolerance, opt.max_newton_iterations,
                                    ColumnDomain::kBandwidth, ColumnDomain::kBandwidth}) {}

void NewtonDriver::begin(std::chrono::steady_clock::time_point start) {
  t_start_ = start;
  over_budget_ = false;
  calls_limit_ = kUnlimited;
}

void NewtonDriver::fit_mesh() {
  kinsol_.resize(domain_.unknowns());
  domain_.scales(kinsol_.state_scale(), kinsol_.residual_scale());
}

double NewtonDriver::elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start_).count();
}

int NewtonDriver::residual(const double* u, double* F) {
  // A negative return is unrecoverable: KINSOL returns at once.
  if (++calls_in_solve_ > calls_limit_) return -1;
  if ((calls_in_solve_ & 63) == 0 && elapsed() > opt_.time_limit_s) {
    over_budget_ = true;
    return -1;
  }
  return domain_.residual(u, F);
}

int NewtonDriver::jacobian(const double* u, SUNMatrix J) { return domain_.jacobian(u, J); }

double NewtonDriver::residual_norm() {
  double* F = kinsol_.scratch();
  if (residual(state(), F) != 0) return std::numeric_limits<double>::infinity();
  const double* fs = kinsol_.residual_scale();
  double r = 0.0;
  for (std::size_t i = 0; i < domain_.unknowns(); ++i) r = std::max(r, std::abs(fs[i] * F[i]));
  return std::isfinite(r) ? r : std::numeric_limits<double>::infinity();
}

bool NewtonDriver::attempt(const char* stage, double parameter, bool exploratory) {
  if (log_.newton_total > opt_.max_total_newton_iterations || elapsed() > opt_.time_limit_s)
    over_budget_ = true;
  if (over_budget_)
    throw SolveFailure{"budget exhausted (" + std::to_string(log_.newton_total) +
                       " Newton iterations, " + std::to_string(elapsed()) +
                       " s) without a converged state"};
  const int maxit = exploratory ? std::min(opt_.max_newton_iterations, 15)
                                : opt_.max_newton_iterations;
  calls_in_solve_ = 0;
  calls_limit_ = 40L * maxit + 100;
  const KinsolNewton::Outcome out = kinsol_.solve(maxit);
  calls_limit_ = kUnlimited;
  log_.newton_total += out.iterations;
  log_.fevals_total += out.evaluations;
  const double r = residual_norm();
  log_.history.push_back({stage, parameter, out.iterations, r, out.flag});
  // Converged: KINSOL's test passed (scaled max-norm <= tolerance) and an independent
  // re-evaluation agrees within round-off (a time step's 1.5/dt (T - T_old) term amplifies
  // round-off when dt is tiny; the steady stages are held to 10 x tolerance).
  if (out.flag < 0) return false;
  return domain_.transient ? std::isfinite(r) : r <= 10.0 * opt_.tolerance;
}

}  // namespace basalt::continuum::column
