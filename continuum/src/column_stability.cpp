// The linear stability of a steady column state: the generalised eigenproblem J v = sigma B v of
// the time-dependent energy equation linearised about it (column_stability.hpp), and the public
// evaluations of a stored state (column_branches.hpp).
#include "column_stability.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <stdexcept>

namespace basalt::continuum {
namespace column {
namespace {

// Heat capacity per unit mass of node state (phi, T): 3/2 + f1^2/(phi^2 f1') (isobaric) or 3/2.
double capacity(double phi, const KineticConstants& k, StabilityCapacity c) {
  if (c == StabilityCapacity::isochoric) return 1.5;
  const double h = 1e-6 * std::min(phi, k.phi_c - phi);
  const double f1 = transport_coefficients(phi, k).f1;
  const double df1 = (transport_coefficients(phi + h, k).f1 - transport_coefficients(phi - h, k).f1) / (2.0 * h);
  return 1.5 + f1 * f1 / (phi * phi * df1);
}

}  // namespace

ColumnStability stability_at(ColumnProblem& col, const std::vector<double>& x, BandJacobian& band,
                             StabilityCapacity cap) {
  const std::size_t N = col.nodes(), n = 2 * N;
  col.domain.transient = false;
  col.domain.lambda = 1.0;
  SUNMatrix Jm = band.fit(n);
  std::vector<double> xx = x;
  if (col.domain.jacobian(xx.data(), Jm) != 0)
    throw std::runtime_error("column stability: the Jacobian cannot be evaluated at this state");
  std::vector<double> du, df;
  scales_for(N, col.ph.Q_ref, col.ph.wall_dirichlet, du, df);
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(5 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t lo = i >= 2 ? i - 2 : 0, hi = std::min(n - 1, i + 2);
    for (std::size_t j = lo; j <= hi; ++j) {
      const double v = band.at(i, j);
      if (v != 0.0)
        trip.emplace_back(static_cast<int>(i), static_cast<int>(j), df[i] * v);
    }
  }
  const auto ni = static_cast<Eigen::Index>(n);
  Eigen::SparseMatrix<double> J(ni, ni);
  J.setFromTriplets(trip.begin(), trip.end());
  // B on the energy rows 2k+2 (interval k): (h_k/2) C T at the columns of y_k and y_{k+1}.
  const std::size_t r = N - 1;
  std::vector<double> cT(N);
  NodeFields nf{};
  for (std::size_t j = 0; j < N; ++j) {
    if (!col.domain.node(xx.data(), j, nf))
      throw std::runtime_error("column stability: invalid state");
    cT[j] = capacity(nf.phi, col.ph.k, cap) * nf.T;
  }
  const std::vector<double>& m = col.domain.m();
  SparseLU lu;
  lu.compute(J);
  if (lu.info() != Eigen::Success)
    throw std::runtime_error("column stability: the Jacobian is singular at this state");
  const auto ri = static_cast<Eigen::Index>(r);
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(ni, ri);
  for (std::size_t k = 0; k < r; ++k) E(static_cast<Eigen::Index>(2 * k + 2), static_cast<Eigen::Index>(k)) = 1.0;
  const Eigen::MatrixXd X = lu.solve(E);
  Eigen::MatrixXd K(ri, ri);
  for (std::size_t k = 0; k < r; ++k) {
    const double h = m[k + 1] - m[k];
    const double b0 = df[2 * k + 2] * 0.5 * h * cT[k], b1 = df[2 * k + 2] * 0.5 * h * cT[k + 1];
    const auto kk = static_cast<Eigen::Index>(k);
    K.row(kk) = b0 * X.row(static_cast<Eigen::Index>(2 * k)) + b1 * X.row(static_cast<Eigen::Index>(2 * k + 2));
  }
  Eigen::EigenSolver<Eigen::MatrixXd> es(K, false);
  if (es.info() != Eigen::Success) throw std::runtime_error("column stability: eigenvalue iteration failed");
  const Eigen::VectorXcd mu = es.eigenvalues();
  double mu_max = 0.0;
  for (Eigen::Index i = 0; i < mu.size(); ++i) mu_max = std::max(mu_max, std::abs(mu(i)));
  ColumnStability out;
  for (Eigen::Index i = 0; i < mu.size(); ++i) {
    if (std::abs(mu(i)) <= 1e-13 * mu_max) continue;  // infinite sigma (unresolved)
    out.eigenvalues.push_back(1.0 / mu(i));
  }
  std::sort(out.eigenvalues.begin(), out.eigenvalues.end(),
            [](const std::complex<double>& a, const std::complex<double>& b) { return a.real() > b.real(); });
  for (const auto& s : out.eigenvalues) out.unstable_modes += s.real() > 0.0 ? 1 : 0;
  out.stable = !out.eigenvalues.empty() && out.unstable_modes == 0;
  if (!out.eigenvalues.empty()) out.leading = out.eigenvalues.front();
  return out;
}

void load_state(ColumnProblem& col, const ColumnSolution& s) {
  col.set_scene(s.scene);
  col.set_mesh(s.m);
  col.domain.lambda = 1.0;
  col.domain.transient = false;
  double* u = col.state();
  for (std::size_t j = 0; j < s.m.size(); ++j) {
    u[2 * j] = s.lnT[j];
    u[2 * j + 1] = s.Q[j];
    if (!s.phi.empty()) col.domain.zeta()[j] = column::phi_logit(s.phi[j], col.ph.k.phi_c);
  }
}

void check_solution(const ColumnSolution& s) {
  if (s.m.size() < 3 || s.lnT.size() != s.m.size() || s.Q.size() != s.m.size() ||
      (!s.phi.empty() && s.phi.size() != s.m.size()))
    throw std::invalid_argument("column: a state needs m, lnT and Q of one length (>= 3 nodes)");
}

}  // namespace column

using column::BandJacobian;
using column::check_solution;
using column::ColumnProblem;
using column::load_state;
using column::stability_at;

ColumnStability column_stability(const ColumnSolution& state, const ColumnOptions& options,
                                 StabilityCapacity capacity) {
  check_solution(state);
  ColumnProblem col(options);
  load_state(col, state);
  std::vector<double> x(col.state(), col.state() + 2 * col.nodes());
  BandJacobian band;
  return stability_at(col, x, band, capacity);
}

double column_steady_residual(const ColumnSolution& state, const ColumnOptions& options) {
  check_solution(state);
  ColumnProblem col(options);
  load_state(col, state);
  col.newton.begin(std::chrono::steady_clock::now());
  return col.newton.residual_norm();
}

}  // namespace basalt::continuum
