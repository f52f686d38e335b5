// The bordered system of the pseudo-arclength continuation (column_arclength.hpp): the state
// and the parameter installed in the problem, the scaled residual and the augmented matrix on
// the band Jacobian, the tangent and the Newton corrector, each solved by Eigen's SparseLU.
#include "column_arclength.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>

#include "column_stability.hpp"

namespace basalt::continuum::column {

void BranchTracer::install(const ColumnSolution& s) {
  p_cur_ = kNaN;
  load_state(col_, s);
  N_ = col_.nodes();
  n_ = 2 * N_;
  if (std::isnan(q_ref_)) {
    q_ref_ = col_.ph.Q_ref;
    wall_ = col_.ph.wall_dirichlet;
  }
  scales_for(N_, q_ref_, wall_, du_, df_);
  xi_.resize(N_);
  const double M = s.m.back(), me = s.m.front();
  for (std::size_t j = 0; j < N_; ++j) xi_[j] = (s.m[j] - me) / (M - me);
  p_cur_ = parameter_value(s.scene, c_.parameter);
  x_seed_.assign(col_.state(), col_.state() + n_);
}

void BranchTracer::set_parameter(double p) {
  if (p == p_cur_) return;
  col_.set_scene(with_parameter(base_, c_.parameter, p));
  if (c_.parameter == BranchParameter::hold_up) {
    std::vector<double> m(N_);
    for (std::size_t j = 0; j < N_; ++j) m[j] = opt_.m_eps + (p - opt_.m_eps) * xi_[j];
    m.front() = opt_.m_eps;
    m.back() = p;
    col_.set_mesh(std::move(m));
  }
  col_.domain.lambda = 1.0;
  col_.domain.transient = false;
  p_cur_ = p;
}

bool BranchTracer::try_set_parameter(double p) {
  try {
    set_parameter(p);
  } catch (const std::exception& e) {
    last_fail_ = e.what();
    p_cur_ = kNaN;
    return false;
  }
  return true;
}

bool BranchTracer::residual(const std::vector<double>& x, double p, std::vector<double>& F) {
  if (!try_set_parameter(p)) return false;
  F.resize(n_);
  std::vector<double> xx = x;
  if (col_.domain.residual(xx.data(), F.data()) != 0) {
    last_fail_ = "the residual cannot be evaluated (ln T or a closure out of its domain)";
    return false;
  }
  for (std::size_t i = 0; i < n_; ++i) {
    F[i] *= df_[i];
    if (!std::isfinite(F[i])) {
      last_fail_ = "non-finite residual";
      return false;
    }
  }
  return true;
}

bool BranchTracer::augmented(const std::vector<double>& x, double p, const std::vector<double>& row,
                             Eigen::SparseMatrix<double>& A) {
  std::vector<double> Fp, Fm;
  const double dp = 1e-6 * sp_;
  if (!residual(x, p + dp, Fp) || !residual(x, p - dp, Fm)) return false;
  if (!try_set_parameter(p)) return false;
  SUNMatrix Jm = band_.fit(n_);
  std::vector<double> xx = x;
  if (col_.domain.jacobian(xx.data(), Jm) != 0) {
    last_fail_ = "the Jacobian cannot be evaluated";
    return false;
  }
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(7 * n_ + 1);
  for (std::size_t i = 0; i < n_; ++i) {
    const std::size_t lo = i >= 2 ? i - 2 : 0, hi = std::min(n_ - 1, i + 2);
    for (std::size_t j = lo; j <= hi; ++j) {
      const double v = band_.at(i, j);
      if (v != 0.0) trip.emplace_back(int(i), int(j), df_[i] * v / du_[j]);
    }
    // dF~/dp~ with p~ = p / span
    trip.emplace_back(int(i), int(n_), (Fp[i] - Fm[i]) / (2.0 * dp) * sp_);
  }
  for (std::size_t j = 0; j <= n_; ++j)
    if (row[j] * weight(j) != 0.0) trip.emplace_back(int(n_), int(j), row[j] * weight(j));
  const auto sz = static_cast<Eigen::Index>(n_ + 1);
  A.resize(sz, sz);
  A.setFromTriplets(trip.begin(), trip.end());
  return true;
}

bool BranchTracer::tangent(const std::vector<double>& x, double p, const std::vector<double>& prev,
                           std::vector<double>& t) {
  Eigen::SparseMatrix<double> A;
  if (!augmented(x, p, prev, A)) return false;
  SparseLU lu;
  lu.compute(A);
  if (lu.info() != Eigen::Success) return false;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n_ + 1));
  rhs(static_cast<Eigen::Index>(n_)) = 1.0;
  const Eigen::VectorXd v = lu.solve(rhs);
  t.assign(v.data(), v.data() + v.size());
  const double nrm = std::sqrt(dot(t, t));
  if (!(nrm > 0.0) || !std::isfinite(nrm)) return false;
  for (auto& q : t) q /= nrm;
  if (dot(t, prev) < 0.0) for (auto& q : t) q = -q;
  return true;
}

bool BranchTracer::correct(const std::vector<double>& z_pred, const std::vector<double>& t,
                           std::optional<double> fixed_p, std::vector<double>& x, double& p, std::string& why) {
  std::vector<double> z = z_pred;
  std::vector<double> row = t;
  if (fixed_p) {
    std::fill(row.begin(), row.end(), 0.0);
    row[n_] = 1.0;
    z[n_] = *fixed_p / sp_;
  }
  const double tol = 10.0 * opt_.tolerance;
  double prev_norm = std::numeric_limits<double>::infinity();
  for (int it = 0; it < 12; ++it) {
    unscale(z, x, p);
    if (fixed_p) p = *fixed_p;
    std::vector<double> F;
    if (!residual(x, p, F)) {
      why = last_fail_;
      return false;
    }
    double nrm = 0.0;
    for (double f : F) nrm = std::max(nrm, std::abs(f));
    double g = 0.0;
    if (!fixed_p) {
      for (std::size_t i = 0; i <= n_; ++i) g += weight(i) * t[i] * (z[i] - z_pred[i]);
    }
    if (nrm <= tol && std::abs(g) <= 1e-10) {
      last_iterations_ = it;
      return true;
    }
    if (it >= 3 && nrm > 2.0 * prev_norm) {
      why = "the corrector diverges";
      return false;
    }
    prev_norm = nrm;
    Eigen::SparseMatrix<double> A;
    if (!augmented(x, p, row, A)) {
      why = last_fail_;
      return false;
    }
    SparseLU lu;
    lu.compute(A);
    if (lu.info() != Eigen::Success) {
      why = "singular augmented matrix";
      return false;
    }
    Eigen::VectorXd rhs(static_cast<Eigen::Index>(n_ + 1));
    for (std::size_t i = 0; i < n_; ++i) rhs(static_cast<Eigen::Index>(i)) = -F[i];
    rhs(static_cast<Eigen::Index>(n_)) = -g;
    const Eigen::VectorXd d = lu.solve(rhs);
    double dmax = 0.0;
    for (std::size_t i = 0; i <= n_; ++i) {
      const double di = d(static_cast<Eigen::Index>(i));
      if (!std::isfinite(di)) {
        why = "non-finite Newton step";
        return false;
      }
      z[i] += di;
      dmax = std::max(dmax, std::abs(di));
    }
    if (fixed_p) z[n_] = *fixed_p / sp_;
    if (dmax > 5.0) {
      why = "Newton step too large";
      return false;
    }
  }
  why = "the corrector did not converge in 12 iterations";
  return false;
}

}  // namespace basalt::continuum::column
