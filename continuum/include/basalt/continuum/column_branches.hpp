// Steady branches of the column and their linear stability (docs/column-branches.md, "Branches and
// their stability").
//
// API (what callers use)
// ----------------------
//   BranchReport trace_branches(const ContinuumScene& scene, const ColumnOptions& options,
//                               const ContinuationOptions& continuation);
//       Pseudo-arclength (Keller) continuation of the steady column F(y, p) = 0 in one
//       parameter p (theta, R_a or the hold-up) over [from, to], through folds. It solves the
//       column cold (the Bagnold start of solve_column) at `seeds` values of p, traces the
//       solution curve through every seed that no traced curve already holds, splits each
//       curve at its folds into branches, gives every point its linear stability and a
//       levitation flag, and says which branch the cold solve reached at each seed.
//   ColumnStability column_stability(const ColumnSolution& state, const ColumnOptions& options,
//                                    StabilityCapacity capacity);
//       Eigenvalues sigma of J v = sigma B v, the column's time-dependent energy equation
//       linearised about a steady state on its own mesh.
//   double column_steady_residual(const ColumnSolution& state, const ColumnOptions& options);
//       The scaled max-norm of the steady residual at a state (the solver's convergence test).
#pragma once

#include <complex>
#include <string>
#include <vector>

#include "basalt/continuum/column.hpp"

namespace basalt::continuum {

enum class BranchParameter { theta_deg, R_a, hold_up };
std::string to_string(BranchParameter p);  // "theta_deg", "R_a", "hold_up"
double parameter_value(const ContinuumScene& s, BranchParameter p);
ContinuumScene with_parameter(ContinuumScene s, BranchParameter p, double value);

// The heat capacity of the time-dependent column per unit mass (docs/column-equations.md,
// "The time-dependent column").
enum class StabilityCapacity {
  // (3/2 + f1^2/(phi^2 f1')) dT/dt: the fluctuation energy plus the work of the dilatation
  // against the overburden, phi following T along the pressure relation (A1) at fixed m.
  isobaric,
  // 3/2 dT/dt: the fluctuation energy alone, what the pseudo-transient of the solver steps.
  isochoric,
};

struct ColumnStability {
  // The finite eigenvalues, largest real part first (units: 1/sqrt(d/g)).
  std::vector<std::complex<double>> eigenvalues;
  std::complex<double> leading{0.0, 0.0};
  int unstable_modes = 0;  // eigenvalues with a positive real part
  bool stable = false;     // every finite eigenvalue has a negative real part
};
ColumnStability column_stability(const ColumnSolution& state, const ColumnOptions& options = {},
                                 StabilityCapacity capacity = StabilityCapacity::isobaric);

double column_steady_residual(const ColumnSolution& state, const ColumnOptions& options = {});

struct ContinuationOptions {
  BranchParameter parameter = BranchParameter::theta_deg;
  double from = 0.0, to = 0.0;  // the range of p; from < to (theta in degrees, hold-up in d)
  // Cold solves (the default start of solve_column) at `seeds` values spread evenly over
  // [from, to], ends included: each says which branch the transient reaches there, and one
  // that no traced curve holds starts a new curve. At least 2.
  int seeds = 5;
  // Arclength steps in the scaled variables (p by |to - from|, ln T by 1, Q by Q_ref, the
  // state part as a mean over the unknowns).
  double initial_step = 0.02, min_step = 1e-6, max_step = 0.08;
  double max_lnT_change = 0.3;  // largest change of ln T at any node per predictor step
  int max_points = 600;         // per curve
  // The mesh is frozen along a curve (taken from the converged seed) and refined where the
  // interval error estimate (the solver's refinement test) exceeds remesh_factor times
  // ColumnOptions::refine_tolerance.
  double remesh_factor = 3.0;
  bool stability = true;
  StabilityCapacity capacity = StabilityCapacity::isobaric;
  double time_limit_s = 120.0;  // the whole trace
};

struct BranchPoint {
  double parameter = 0.0;
  double arclength = 0.0;  // along its curve, from the seed
  double dp_ds = 0.0;      // the tangent's parameter component (scaled), 0 at a fold
  double T_wall = 0.0, phi_wall = 0.0, u_wall = 0.0, u_s = 0.0, u_mean = 0.0, h = 0.0;
  // Collisional over kinetic pressure at the wall, 2 (1 + e_n) phi_wall g0(phi_wall). Below 1
  // the wall layer is a gas carried by the grains' free flights: the point is levitated.
  double collisional_ratio = 0.0;
  bool levitated = false;
  bool fold = false;       // a located fold (dp/ds = 0)
  bool stability_known = false;
  bool stable = false;
  int unstable_modes = 0;
  std::complex<double> leading_eigenvalue{0.0, 0.0};
  double residual = 0.0;   // scaled max-norm of the steady residual
  ColumnSolution state;    // the converged state on the continuation mesh
};

// A piece of a solution curve between two folds, or a fold and an end of the curve.
struct Branch {
  int id = 0, curve = 0;
  std::vector<BranchPoint> points;  // in the order of the curve
  std::string start, end;           // "fold", "range end", or why the curve stopped there
  bool stable() const;              // every point with known stability stable (folds aside)
  bool unstable() const;            // every point with known stability unstable (folds aside)
  bool levitated() const;           // every point levitated
  bool any_levitated() const;
};

// What the cold solve (the default start of solve_column) reached at one seed.
struct TransientReach {
  double parameter = 0.0;
  SweepPoint::Status status = SweepPoint::Status::failed;
  std::string message;
  int branch = -1;  // the branch it lies on (-1: none, or not converged)
  double T_wall = 0.0, phi_wall = 0.0, u_s = 0.0;
  bool levitated = false;
};

struct BranchReport {
  ContinuumScene scene;
  ContinuationOptions continuation;
  std::vector<Branch> branches;
  std::vector<BranchPoint> folds;      // every located fold
  std::vector<TransientReach> reached;  // one per seed
  std::vector<std::string> notes;      // re-meshes, curves cut short
  int curves = 0;
  double wall_time_s = 0.0;
};

// Throws std::invalid_argument for a range that is empty, not finite, or outside the
// parameter's domain (theta in (0, 90), R_a in (0, 1], the hold-up above 100 m_eps).
BranchReport trace_branches(const ContinuumScene& scene, const ColumnOptions& options,
                            const ContinuationOptions& continuation);

}  // namespace basalt::continuum
