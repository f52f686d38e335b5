// The ways to a converged state when a plain Newton solve from the guess is not enough
// (docs/column-numerics.md, "Getting there"). Each returns true with the converged state of the
// problem's scene in place, false when it gave up; the pseudo-transient throws NoSteadyFlow
// on a basal runaway.
#pragma once

#include "column_problem.hpp"

namespace basalt::continuum::column {

// Base-flux homotopy Q_b = lambda (S_b u_b - D_b), lambda 0 -> 1 with step doubling and
// halving; the pseudo-transient takes over from the last lambda reached.
bool flux_homotopy(ColumnProblem& col);

// Damped implicit Euler steps of the column's own energy equation from the current state
// (converged at lambda_from), the base flux ramped to lambda = 1, with steady Newton attempts
// once there.
bool pseudo_transient(ColumnProblem& col, double lambda_from = 1.0);

// Natural-parameter continuation along the straight line from the converged solution `from`
// to `target`, with step halving; on giving up the problem is left at the target scene.
bool parameter_continuation(ColumnProblem& col, const ColumnSolution& from,
                            const ContinuumScene& target);

}  // namespace basalt::continuum::column
