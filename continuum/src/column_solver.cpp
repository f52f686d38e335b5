// The column solver: the strategy sequence of one solve over the units that do the work,
// column_problem (the state being solved, its starting guesses), column_domain (box scheme,
// residual and Jacobian), column_kinsol (SUNDIALS), column_newton (one Newton stage under the
// budgets), column_strategies (homotopy, pseudo-transient, continuation), column_refine
// (adaptive mesh) and column_result (outputs). See docs/column-numerics.md, "Numerics".
#include <chrono>
#include <sstream>

#include "column_problem.hpp"
#include "column_refine.hpp"
#include "column_result.hpp"
#include "column_strategies.hpp"

namespace basalt::continuum {
using column::ColumnProblem;
using column::SolveFailure;

struct ColumnSolver::Impl {
  ColumnOptions opt;
  ColumnProblem col{opt};
  ColumnSolution last;  // the last converged solution, the next solve's default start
  bool have_last = false;

  explicit Impl(ColumnOptions o) : opt(std::move(o)) {}

  ModelResult solve(const ContinuumScene& target, const ColumnSolution* warm) {
    const auto t0 = std::chrono::steady_clock::now();
    col.newton.begin(t0);
    col.log = {};
    try {
      ModelResult r = solve_stages(target, warm);
      r.extras["wall_time_s"] =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return r;
    } catch (const SolveFailure& f) {
      fail(f.why);
    }
  }

  ModelResult solve_stages(const ContinuumScene& target, const ColumnSolution* warm) {
    col.set_scene(target);  // throws NoSteadyFlow for scenes without a steady state
    const ColumnSolution* source = warm ? warm : (have_last ? &last : nullptr);
    bool converged = source && !source->m.empty() && from_solution(*source, target);
    if (!converged) converged = from_guess(target);
    if (!converged)
      throw SolveFailure{"Newton, homotopy and pseudo-transient continuation did not converge"};
    for (int pass = 0; pass < opt.max_refinements; ++pass) {
      auto finer = column::refined_mesh(col);
      if (!finer) break;
      col.install(std::move(*finer));
      ++col.log.refinements;
      col.domain.lambda = 1.0;
      if (!col.newton.attempt("refine", static_cast<double>(col.nodes())) &&
          !column::pseudo_transient(col))
        throw SolveFailure{"no convergence after mesh refinement to " +
                           std::to_string(col.nodes()) + " nodes"};
    }
    last = col.snapshot();
    have_last = true;
    return column::assemble_result(col);
  }

  // Warm start: Newton from the solution, then continuation from its scene.
  bool from_solution(const ColumnSolution& source, const ContinuumScene& target) {
    column::seed_from(col, source);
    col.domain.lambda = 1.0;
    col.domain.transient = false;
    if (col.newton.attempt("newton", 1.0, true)) return true;
    if (column::same_scene(source.scene, target)) return false;
    return column::parameter_continuation(col, source, target);
  }

  // Cold start from the Bagnold guess on a fresh graded mesh.
  bool from_guess(const ContinuumScene& target) {
    col.set_scene(target);
    col.set_mesh(column::graded_mesh(target.hold_up, opt.m_eps, opt.mesh_density));
    column::seed_bagnold(col);
    col.domain.lambda = 1.0;
    if (opt.manufactured) return col.newton.attempt("newton", 1.0) || column::pseudo_transient(col);
    return column::flux_homotopy(col);
  }

  [[noreturn]] void fail(const std::string& why) {
    std::ostringstream os;
    os << "column solve failed: " << why << " [" << col.describe() << "]";
    throw ColumnSolveError(os.str(), col.log.last_residual(), col.log.history,
                           have_last ? column::describe(last.scene) : std::string("none"));
  }
};

ColumnSolver::ColumnSolver(ColumnOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
ColumnSolver::~ColumnSolver() = default;
ColumnSolver::ColumnSolver(ColumnSolver&&) noexcept = default;
ColumnSolver& ColumnSolver::operator=(ColumnSolver&&) noexcept = default;

ModelResult ColumnSolver::solve(const ContinuumScene& scene, const ColumnSolution* warm_start) {
  return impl_->solve(scene, warm_start);
}
const ColumnSolution& ColumnSolver::solution() const { return impl_->last; }
const ColumnOptions& ColumnSolver::options() const { return impl_->opt; }
const std::vector<IterationRecord>& ColumnSolver::history() const { return impl_->col.log.history; }
void ColumnSolver::reset() {
  impl_->have_last = false;
  impl_->last = ColumnSolution{};
}

ModelResult solve_column(const ContinuumScene& scene, const ColumnOptions& options,
                         const ColumnSolution* warm_start) {
  ColumnSolver solver(options);
  return solver.solve(scene, warm_start);
}

}  // namespace basalt::continuum
