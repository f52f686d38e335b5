// One Newton stage of a column solve: KINSOL on the domain's residual under the solve's
// budgets, recorded in the solve's log, judged converged by an independent re-evaluation.
#pragma once

#include <algorithm>
#include <chrono>
#include <limits>
#include <string>
#include <vector>

#include "column_domain.hpp"
#include "column_kinsol.hpp"

namespace basalt::continuum::column {

// What one solve did: its attempts and the work of each strategy (ModelResult's extras).
struct SolveLog {
  std::vector<IterationRecord> history;
  long newton_total = 0, fevals_total = 0;
  int homotopy_steps = 0, time_steps = 0, refinements = 0, continuation_steps = 0;
  double last_residual() const;
};

// The solve cannot go on: reported to the caller as ColumnSolveError, with the scene and the
// last converged state that only the solver knows.
struct SolveFailure {
  std::string why;
};

class NewtonDriver final : public NonlinearSystem {
 public:
  NewtonDriver(const ColumnOptions& opt, ColumnDomain& domain, SolveLog& log);

  // Starts the wall-time budget of a solve.
  void begin(std::chrono::steady_clock::time_point start);
  // Sizes the workspace and scales for the domain's current mesh.
  void fit_mesh();
  double* state() { return kinsol_.state(); }
  const double* state() const { return kinsol_.state(); }

  // One KINSOL attempt from the current state, recorded in the log under stage/parameter.
  // Exploratory attempts (continuation and time steps, homotopy probes) are capped at 15
  // iterations: from a good guess Newton converges in fewer than 10. Throws SolveFailure
  // when the solve's iteration or time budget is spent.
  bool attempt(const char* stage, double parameter, bool exploratory = false);
  // Scaled max-norm of the residual at the current state; infinity if it cannot be evaluated.
  double residual_norm();

  void save() { backup_.assign(state(), state() + domain_.unknowns()); }
  void restore() { std::copy(backup_.begin(), backup_.end(), state()); }
  const std::vector<double>& saved() const { return backup_; }

 private:
  int residual(const double* u, double* F) override;
  int jacobian(const double* u, SUNMatrix J) override;
  double elapsed() const;

  const ColumnOptions& opt_;
  ColumnDomain& domain_;
  SolveLog& log_;
  KinsolNewton kinsol_;
  std::vector<double> backup_;
  std::chrono::steady_clock::time_point t_start_;
  // Residual evaluations within one KINSol call: a line search that keeps shortening its step
  // is cut off at a limit, the only way to stop KINSOL from inside.
  long calls_in_solve_ = 0, calls_limit_ = std::numeric_limits<long>::max();
  bool over_budget_ = false;
};

}  // namespace basalt::continuum::column
