// Steady branches of the column: pseudo-arclength continuation through folds on a frozen mesh,
// the linear stability of every point and which branch the cold solve reaches
// (docs/column-branches.md, "Branches and their stability"). The driver; its parts:
//   column_branch_parameter.cpp  the continuation parameter and the range a trace accepts
//   column_arclength.cpp         the bordered Newton of the continuation (column_arclength.hpp)
//   column_branch_trace.cpp      one half of a curve: steps, folds, re-meshing
//   column_stability.cpp         the eigenproblem J v = sigma B v of each point
//   column_branch_report.cpp     the points' quantities, levitation, branches and their seeds
//   column_band_jacobian.cpp     the band Jacobian and scales the linear algebra reads
#include "basalt/continuum/column_branches.hpp"

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <utility>
#include <vector>

#include "column_arclength.hpp"
#include "column_branch_parameter.hpp"
#include "column_branch_report.hpp"

namespace basalt::continuum {

using column::branch_of;
using column::BranchTracer;
using column::check_range;
using column::collisional_ratio;
using column::Curve;
using column::fmt_num;
using column::split_curve;

BranchReport trace_branches(const ContinuumScene& scene, const ColumnOptions& options,
                            const ContinuationOptions& copt) {
  check_range(scene, options, copt);
  const auto t0 = std::chrono::steady_clock::now();
  BranchReport rep;
  rep.scene = scene;
  rep.continuation = copt;
  // Cold solves at the seeds: the default start (Bagnold guess, flux homotopy, pseudo-transient).
  std::vector<ColumnSolution> seed_states(static_cast<std::size_t>(copt.seeds));
  ColumnSolver solver(options);
  for (int k = 0; k < copt.seeds; ++k) {
    const double p = k + 1 == copt.seeds ? copt.to : copt.from + (copt.to - copt.from) * k / (copt.seeds - 1);
    TransientReach r;
    r.parameter = p;
    solver.reset();
    try {
      const ModelResult res = solver.solve(with_parameter(scene, copt.parameter, p));
      r.status = SweepPoint::Status::converged;
      r.T_wall = res.extras.at("T_wall");
      r.phi_wall = res.extras.at("phi_wall");
      r.u_s = res.summary.u_s;
      r.levitated = collisional_ratio(r.phi_wall, KineticConstants::from(scene.kinetic)) < 1.0;
      seed_states[static_cast<std::size_t>(k)] = solver.solution();
    } catch (const NoSteadyFlow& e) {
      r.status = SweepPoint::Status::no_steady_flow;
      r.message = e.what();
    } catch (const ColumnSolveError& e) {
      r.status = SweepPoint::Status::failed;
      r.message = e.what();
    }
    rep.reached.push_back(std::move(r));
  }
  // A curve through every converged seed that no traced branch holds.
  for (std::size_t k = 0; k < rep.reached.size(); ++k) {
    TransientReach& r = rep.reached[k];
    if (r.status != SweepPoint::Status::converged) continue;
    if (branch_of(rep.branches, r.parameter, r.T_wall, r.phi_wall, r.u_s) >= 0) continue;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (el > copt.time_limit_s) {
      rep.notes.push_back("time limit reached: no curve traced from the seed at p = " + fmt_num(r.parameter));
      continue;
    }
    const int curve_id = rep.curves++;
    BranchTracer tr(scene, options, copt, t0);
    auto [fwd, why_f] = tr.half(seed_states[k], +1, rep.notes, curve_id);
    auto [bwd, why_b] = tr.half(seed_states[k], -1, rep.notes, curve_id);
    BranchPoint sp = tr.seed_point(seed_states[k]);
    Curve c;
    c.start = why_b;
    c.end = why_f;
    std::reverse(bwd.begin(), bwd.end());
    c.points = std::move(bwd);
    c.points.push_back(std::move(sp));
    for (auto& q : fwd) c.points.push_back(std::move(q));
    split_curve(c, curve_id, rep.branches, rep.folds);
  }
  for (auto& r : rep.reached)
    if (r.status == SweepPoint::Status::converged)
      r.branch = branch_of(rep.branches, r.parameter, r.T_wall, r.phi_wall, r.u_s);
  rep.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace basalt::continuum
