// Pseudo-arclength (Keller) continuation of the steady column F(x, p) = 0 in one parameter p on
// a frozen mesh (docs/column-branches.md, "Branches and their stability"). One tracer per curve:
//   column_arclength.cpp     the bordered system in scaled variables: the state and parameter
//                            installed, the residual, the augmented matrix [J~ F~_p; row], the
//                            tangent and the Newton corrector (Eigen SparseLU);
//   column_branch_trace.cpp  the walk along one half of a curve: predictor steps, the fold
//                            located by regula falsi, the mesh adapted off the folds;
//   column_branch_report.cpp the report's quantities of a converged point, stability included.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Sparse>

#include "basalt/continuum/column_branches.hpp"
#include "column_band_jacobian.hpp"
#include "column_problem.hpp"

namespace basalt::continuum::column {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

class BranchTracer {
 public:
  BranchTracer(const ContinuumScene& base, const ColumnOptions& opt, const ContinuationOptions& c,
               std::chrono::steady_clock::time_point t0)
      : base_(base), opt_(opt), c_(c), col_(opt), t0_(t0) {
    lo_ = std::min(c.from, c.to);
    hi_ = std::max(c.from, c.to);
    sp_ = hi_ - lo_;
    col_.newton.begin(t0);
  }

  // One half of a curve from a converged seed, in the direction of dp/ds = dir. Returns the
  // points after the seed and why it stopped.
  std::pair<std::vector<BranchPoint>, std::string> half(const ColumnSolution& seed, int dir,
                                                       std::vector<std::string>& notes, int curve_id);
  // The seed itself as a point of its curve.
  BranchPoint seed_point(const ColumnSolution& seed);
  // The report's quantities of a converged state (stability included).
  BranchPoint point(const std::vector<double>& x, double p, double dp_ds);

 private:
  // ---- state and parameter (column_arclength.cpp) ----
  void install(const ColumnSolution& s);
  std::vector<double> x_of_state() const { return x_seed_; }
  // Moves the problem to parameter p (the hold-up moves the mesh: m = m_eps + (M - m_eps) xi).
  void set_parameter(double p);
  // set_parameter, with a scene the parameter makes invalid reported as a failed evaluation.
  bool try_set_parameter(double p);

  // ---- the bordered system (column_arclength.cpp) ----
  // Scaled residual at (x, p); false when it cannot be evaluated (no steady flow, closures out
  // of their domain).
  bool residual(const std::vector<double>& x, double p, std::vector<double>& F);
  // The augmented matrix [J~ F~_p; row] in the scaled variables, J~ = D_F J D_u^{-1}.
  bool augmented(const std::vector<double>& x, double p, const std::vector<double>& row,
                 Eigen::SparseMatrix<double>& A);

  std::vector<double> scaled(const std::vector<double>& x, double p) const {
    std::vector<double> z(n_ + 1);
    for (std::size_t i = 0; i < n_; ++i) z[i] = du_[i] * x[i];
    z[n_] = p / sp_;
    return z;
  }
  void unscale(const std::vector<double>& z, std::vector<double>& x, double& p) const {
    x.resize(n_);
    for (std::size_t i = 0; i < n_; ++i) x[i] = z[i] / du_[i];
    p = z[n_] * sp_;
  }
  // The arclength metric: the mean square of ln T over the nodes plus p scaled by the range. Q
  // has no weight: it follows ln T through the conduction law, and its scale grows by orders
  // of magnitude towards a levitated base, where it would take over the step.
  double weight(std::size_t i) const { return i == n_ ? 1.0 : (i % 2 == 0 ? 1.0 / double(N_) : 0.0); }
  double dot(const std::vector<double>& a, const std::vector<double>& b) const {
    double s = 0.0;
    for (std::size_t i = 0; i <= n_; ++i) s += weight(i) * a[i] * b[i];
    return s;
  }

  // Tangent at a converged point: [J~ F~_p; prev] t = e_{n+1}, normalised, oriented along prev.
  bool tangent(const std::vector<double>& x, double p, const std::vector<double>& prev,
               std::vector<double>& t);
  // Newton on F(x, p) = 0 with <t, z - z_pred> = 0 (pseudo-arclength) or p = fixed.
  bool correct(const std::vector<double>& z_pred, const std::vector<double>& t, std::optional<double> fixed_p,
               std::vector<double>& x, double& p, std::string& why);

  // ---- along the curve (column_branch_trace.cpp) ----
  // The fold between (x, p) with tangent t and the point at step `step` whose tangent has
  // dp/ds = dp_end of the other sign: regula falsi (Illinois) on dp/ds along the arclength.
  bool locate_fold(const std::vector<double>& x0, double p0, const std::vector<double>& t0, double step,
                   double dp_end, BranchPoint& fold);
  // Refines the mesh when the interval error estimate exceeds remesh_factor x refine_tolerance;
  // re-converges at fixed p and carries the tangent over. Returns what it did.
  std::optional<std::string> maybe_remesh(std::vector<double>& x, double p, std::vector<double>& t);

  double elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }

  const ContinuumScene& base_;
  const ColumnOptions& opt_;
  const ContinuationOptions& c_;
  ColumnProblem col_;
  BandJacobian band_;
  std::chrono::steady_clock::time_point t0_;
  double lo_ = 0, hi_ = 0, sp_ = 1;
  std::size_t N_ = 0, n_ = 0;
  std::vector<double> du_, df_, xi_, x_seed_;
  double q_ref_ = kNaN;
  bool wall_ = false;
  double p_cur_ = kNaN;
  std::string last_fail_;
  int last_iterations_ = 0;
};

}  // namespace basalt::continuum::column
