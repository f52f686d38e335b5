// Steady branches of the column: pseudo-arclength continuation through folds on a frozen mesh,
// the linear stability of every point and which branch the cold solve reaches
// (docs/continuum.md, "Branches and their stability").
#include "basalt/continuum/column_branches.hpp"

#include <sundials/sundials_context.h>
#include <sunmatrix/sunmatrix_band.h>

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseLU>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "column_problem.hpp"
#include "column_refine.hpp"
#include "column_result.hpp"

#if SUNDIALS_VERSION_MAJOR >= 7
#define BASALT_BRANCH_SUN_COMM SUN_COMM_NULL
#else
#define BASALT_BRANCH_SUN_COMM nullptr
#endif

namespace basalt::continuum {
namespace {
using column::ColumnProblem;
using column::NodeFields;
using SparseLU = Eigen::SparseLU<Eigen::SparseMatrix<double>, Eigen::COLAMDOrdering<int>>;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Two states of one parameter are the same when ln T_wall, u_s (relative) and phi_wall / 0.1
// differ by less than this: above the discretisation differences between the continuation's
// mesh and a fresh solve's, below the distance between the branches away from a fold.
constexpr double kSameState = 2e-2;

std::string fmt_num(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

// A band matrix in its own SUNDIALS context, for ColumnDomain::jacobian.
class BandJacobian {
 public:
  BandJacobian() {
    SUNContext c = nullptr;
    if (SUNContext_Create(BASALT_BRANCH_SUN_COMM, &c) != 0)
      throw std::runtime_error("column branches: SUNContext_Create failed");
    ctx_ = c;
  }
  ~BandJacobian() {
    if (J_) SUNMatDestroy(J_);
    SUNContext_Free(&ctx_);
  }
  BandJacobian(const BandJacobian&) = delete;
  BandJacobian& operator=(const BandJacobian&) = delete;

  SUNMatrix fit(std::size_t n) {
    if (n != n_) {
      if (J_) SUNMatDestroy(J_);
      J_ = SUNBandMatrix(static_cast<sunindextype>(n), column::ColumnDomain::kBandwidth,
                         column::ColumnDomain::kBandwidth, ctx_);
      if (!J_) throw std::runtime_error("column branches: SUNBandMatrix failed");
      n_ = n;
    }
    return J_;
  }
  double at(std::size_t i, std::size_t j) const {
    return SM_ELEMENT_B(J_, static_cast<sunindextype>(i), static_cast<sunindextype>(j));
  }

 private:
  SUNContext ctx_ = nullptr;
  SUNMatrix J_ = nullptr;
  std::size_t n_ = 0;
};

// Row and state scales of the solver (ColumnDomain::scales) for a fixed flux scale q_ref.
void scales_for(std::size_t N, double q_ref, bool wall_dirichlet, std::vector<double>& du,
                std::vector<double>& df) {
  du.assign(2 * N, 1.0);
  df.assign(2 * N, 1.0);
  for (std::size_t j = 0; j < N; ++j) {
    du[2 * j + 1] = 1.0 / q_ref;
    df[2 * j] = 1.0 / q_ref;
  }
  df[2 * N - 1] = wall_dirichlet ? 1.0 : 1.0 / q_ref;
}

// Heat capacity per unit mass of node state (phi, T): 3/2 + f1^2/(phi^2 f1') (isobaric) or 3/2.
double capacity(double phi, const KineticConstants& k, StabilityCapacity c) {
  if (c == StabilityCapacity::isochoric) return 1.5;
  const double h = 1e-6 * std::min(phi, k.phi_c - phi);
  const double f1 = transport_coefficients(phi, k).f1;
  const double df1 = (transport_coefficients(phi + h, k).f1 - transport_coefficients(phi - h, k).f1) / (2.0 * h);
  return 1.5 + f1 * f1 / (phi * phi * df1);
}

// Eigenvalues of J v = sigma B v at state x of the problem's current scene and mesh. B has rows
// only at the N-1 energy rows, so the finite eigenvalues are sigma = 1/mu for the eigenvalues mu
// of the (N-1) x (N-1) matrix K = B_E J^{-1} E (E: the energy rows' unit vectors).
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

// Collisional over kinetic (streaming) pressure at volume fraction phi: f1/phi - 1 =
// 2 (1 + e_n) phi g0. Below 1 the layer is a gas carried by free flights: levitated.
double collisional_ratio(double phi, const KineticConstants& k) {
  return transport_coefficients(phi, k).f1 / phi - 1.0;
}

// ---- continuation ---------------------------------------------------------------------------

struct Curve {
  std::vector<BranchPoint> points;  // in arclength order
  std::string start = "range end", end = "range end";
};

class Tracer {
 public:
  Tracer(const ContinuumScene& base, const ColumnOptions& opt, const ContinuationOptions& c,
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
                                                       std::vector<std::string>& notes, int curve_id) {
    install(seed);
    double p = parameter_value(seed.scene, c_.parameter);
    std::vector<double> x = x_of_state();
    std::vector<double> t;
    std::vector<double> e_p(n_ + 1, 0.0);
    e_p[n_] = 1.0;
    if (!tangent(x, p, e_p, t)) return {{}, "no tangent at the seed (singular augmented matrix)"};
    if (t[n_] * dir < 0) for (auto& v : t) v = -v;
    std::vector<BranchPoint> out;
    double ds = c_.initial_step, s = 0.0;
    std::string why = "maximum number of points";
    for (int k = 0; k < c_.max_points; ++k) {
      if (elapsed() > c_.time_limit_s) {
        why = "time limit of the trace";
        break;
      }
      // the mesh: refined where the solution has left its accuracy, before the next step, so
      // that a step and its fold test stay on one mesh
      if (!out.empty()) {
        const double tp_before = t[n_];
        if (auto note = maybe_remesh(x, p, t)) {
          notes.push_back("curve " + std::to_string(curve_id) + ": " + *note);
          if (tp_before * t[n_] < 0.0) {  // the fold moved across the point with the mesh
            out.back().fold = true;
            notes.push_back("curve " + std::to_string(curve_id) + ": a fold at p = " + fmt_num(p) +
                            " located to the mesh's accuracy only (dp/ds changed sign with the refinement)");
          }
        }
      }
      // the range end in the direction of travel
      const double pz = p / sp_;
      const double tp = t[n_];
      if ((tp > 0 && p >= hi_) || (tp < 0 && p <= lo_)) {
        why = "range end";
        break;
      }
      // limit the predictor's change of ln T at any node
      double dy = 0.0;
      for (std::size_t j = 0; j < n_; j += 2) dy = std::max(dy, std::abs(t[j] / du_[j]));
      double step = std::min(ds, dy > 0 ? c_.max_lnT_change / dy : ds);
      bool at_end = false;
      double p_end = 0.0;
      if (tp != 0.0) {
        const double pe = tp > 0 ? hi_ : lo_;
        const double s_end = (pe / sp_ - pz) / tp;
        if (s_end <= step) {
          step = s_end;
          at_end = true;
          p_end = pe;
        }
      }
      std::vector<double> zp = scaled(x, p);
      for (std::size_t i = 0; i <= n_; ++i) zp[i] += step * t[i];
      std::vector<double> xn;
      double pn = 0.0;
      std::string fail;
      const bool ok = correct(zp, t, at_end ? std::optional<double>(p_end) : std::nullopt, xn, pn, fail);
      bool accept = ok;
      if (ok) {  // no jump to another branch: the corrected point stays near the predictor
        double jump = 0.0;
        for (std::size_t j = 0; j < n_; j += 2) jump = std::max(jump, std::abs(xn[j] - x[j]));
        const std::vector<double> zc = scaled(xn, pn);
        double dist = 0.0;
        for (std::size_t i = 0; i <= n_; ++i) dist += weight(i) * (zc[i] - zp[i]) * (zc[i] - zp[i]);
        if (jump > 2.0 * c_.max_lnT_change || std::sqrt(dist) > std::max(0.5 * step, 1e-4)) {
          accept = false;
          fail = "the corrector left the predictor's neighbourhood";
        }
      }
      if (!accept) {
        last_fail_ = fail;
        ds = 0.5 * std::min(ds, step);
        if (ds < c_.min_step) {
          why = "step below the minimum: " + last_fail_;
          break;
        }
        continue;
      }
      std::vector<double> tn;
      if (!tangent(xn, pn, t, tn)) {
        why = "no tangent (singular augmented matrix)";
        break;
      }
      if (dot(tn, t) < 0) for (auto& v : tn) v = -v;
      // a fold between the two points: dp/ds changes sign
      if (tn[n_] * t[n_] < 0.0 && !at_end) {
        BranchPoint f;
        if (locate_fold(x, p, t, step, tn[n_], f)) {
          f.arclength = dir * (s + f.arclength);
          out.push_back(std::move(f));
        } else {
          notes.push_back("curve " + std::to_string(curve_id) + ": a fold between p = " + fmt_num(p) +
                          " and " + fmt_num(pn) + " could not be located");
        }
      }
      s += step;
      x = std::move(xn);
      p = pn;
      t = std::move(tn);
      BranchPoint bp = point(x, p, t[n_]);
      bp.arclength = dir * s;
      const bool runaway = bp.T_wall > 1e3 * std::max(1.0, col_.ph.T_core_base) || bp.phi_wall < 1e-3;
      out.push_back(std::move(bp));
      if (at_end) {
        why = "range end";
        break;
      }
      if (runaway) {
        why = "basal runaway (T_wall above 1e3 T_core or phi_wall below 1e-3, the solver's levitation bound)";
        break;
      }
      const int its = last_iterations_;
      ds = std::clamp(step * (its <= 3 ? 1.6 : its <= 5 ? 1.0 : 0.6), c_.min_step, c_.max_step);
    }
    return {std::move(out), why};
  }

  // The seed itself as a point of its curve.
  BranchPoint seed_point(const ColumnSolution& seed) {
    install(seed);
    const double p = parameter_value(seed.scene, c_.parameter);
    const std::vector<double> x = x_of_state();
    std::vector<double> t, e_p(n_ + 1, 0.0);
    e_p[n_] = 1.0;
    const double dp = tangent(x, p, e_p, t) ? t[n_] : kNaN;
    return point(x, p, dp);
  }

  // The report's quantities of a converged state (stability included).
  BranchPoint point(const std::vector<double>& x, double p, double dp_ds) {
    set_parameter(p);
    std::copy(x.begin(), x.end(), col_.state());
    col_.log = {};
    BranchPoint b;
    b.parameter = p;
    b.dp_ds = dp_ds;
    const ModelResult r = column::assemble_result(col_);
    b.T_wall = r.extras.at("T_wall");
    b.phi_wall = r.extras.at("phi_wall");
    b.u_wall = r.extras.at("u_wall");
    b.u_s = r.summary.u_s;
    b.u_mean = r.summary.u_mean;
    b.h = r.summary.h;
    b.collisional_ratio = collisional_ratio(b.phi_wall, col_.ph.k);
    b.levitated = b.collisional_ratio < 1.0;
    b.residual = col_.newton.residual_norm();
    b.state = col_.snapshot();
    if (c_.stability) {
      try {
        const ColumnStability st = stability_at(col_, x, band_, c_.capacity);
        b.stability_known = !st.eigenvalues.empty();
        b.stable = st.stable;
        b.unstable_modes = st.unstable_modes;
        b.leading_eigenvalue = st.leading;
      } catch (const std::exception&) {
        b.stability_known = false;
      }
    }
    return b;
  }

 private:
  // ---- state and parameter ----
  void install(const ColumnSolution& s) {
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
  std::vector<double> x_of_state() const { return x_seed_; }

  // Moves the problem to parameter p (the hold-up moves the mesh: m = m_eps + (M - m_eps) xi).
  void set_parameter(double p) {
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

  // set_parameter, with a scene the parameter makes invalid reported as a failed evaluation.
  bool try_set_parameter(double p) {
    try {
      set_parameter(p);
    } catch (const std::exception& e) {
      last_fail_ = e.what();
      p_cur_ = kNaN;
      return false;
    }
    return true;
  }

  // Scaled residual at (x, p); false when it cannot be evaluated (no steady flow, closures out
  // of their domain).
  bool residual(const std::vector<double>& x, double p, std::vector<double>& F) {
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

  // The augmented matrix [J~ F~_p; row] in the scaled variables, J~ = D_F J D_u^{-1}.
  bool augmented(const std::vector<double>& x, double p, const std::vector<double>& row,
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

  // Newton on F(x, p) = 0 with <t, z - z_pred> = 0 (pseudo-arclength) or p = fixed.
  bool correct(const std::vector<double>& z_pred, const std::vector<double>& t, std::optional<double> fixed_p,
               std::vector<double>& x, double& p, std::string& why) {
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

  // The fold between (x, p) with tangent t and the point at step `step` whose tangent has
  // dp/ds = dp_end of the other sign: regula falsi (Illinois) on dp/ds along the arclength.
  bool locate_fold(const std::vector<double>& x0, double p0, const std::vector<double>& t0, double step,
                   double dp_end, BranchPoint& fold) {
    double a = 0.0, fa = t0[n_], b = step, fb = dp_end;
    int side = 0;
    std::vector<double> xb, tb;
    double pb = 0.0, fm = 0.0;
    for (int it = 0; it < 40; ++it) {
      const double sm = (a * fb - b * fa) / (fb - fa);
      std::vector<double> zp = scaled(x0, p0);
      for (std::size_t i = 0; i <= n_; ++i) zp[i] += sm * t0[i];
      std::string why;
      std::vector<double> xm, tm;
      double pm = 0.0;
      if (!correct(zp, t0, std::nullopt, xm, pm, why)) return false;
      if (!tangent(xm, pm, t0, tm)) return false;
      fm = tm[n_];
      xb = xm;
      pb = pm;
      tb = tm;
      if (std::abs(fm) < 1e-9 || std::abs(b - a) < 1e-12) break;
      if (fm * fa > 0) {
        a = sm;
        fa = fm;
        if (side == -1) fb *= 0.5;
        side = -1;
      } else {
        b = sm;
        fb = fm;
        if (side == 1) fa *= 0.5;
        side = 1;
      }
    }
    if (xb.empty()) return false;
    fold = point(xb, pb, fm);
    fold.fold = true;
    fold.arclength = (a + b) * 0.5;
    return true;
  }

  // Refines the mesh when the interval error estimate exceeds remesh_factor x refine_tolerance;
  // re-converges at fixed p and carries the tangent over. Returns what it did.
  std::optional<std::string> maybe_remesh(std::vector<double>& x, double p, std::vector<double>& t) {
    if (opt_.max_refinements <= 0) return std::nullopt;
    set_parameter(p);
    std::copy(x.begin(), x.end(), col_.state());
    std::vector<double> e;
    if (!column::interval_errors(col_, e)) return std::nullopt;
    const double emax = *std::max_element(e.begin(), e.end());
    const double limit = c_.remesh_factor * opt_.refine_tolerance;
    if (emax <= limit) return std::nullopt;
    // near a fold (small dp/ds) the refinement waits, up to ten times the limit, so that it
    // cannot move the fold across the point
    if (std::abs(t[n_]) < 0.05 && emax <= 10.0 * limit) return std::nullopt;
    const std::vector<double> lm_old = col_.domain.lnm();
    const std::vector<double> m_old = col_.domain.m();
    // a mesh adapted to the current state: pruned of the nodes it no longer needs, refined
    std::optional<column::MeshState> pruned = column::pruned_mesh(col_);
    if (pruned) col_.install(*pruned);
    std::optional<column::MeshState> finer = column::refined_mesh(col_);
    if (!finer) finer = pruned;
    if (!finer) return "mesh not refined at p = " + fmt_num(p) + " (max_nodes reached)";
    // carry the tangent onto the new mesh (per node, in ln m)
    std::vector<double> ty(N_), tq(N_);
    for (std::size_t j = 0; j < N_; ++j) {
      ty[j] = t[2 * j];
      tq[j] = t[2 * j + 1];
    }
    const double tp = t[n_];
    const std::size_t N_old = N_;
    ColumnSolution s;
    s.scene = with_parameter(base_, c_.parameter, p);
    s.m = finer->m;
    s.lnT = finer->lnT;
    s.Q = finer->Q;
    const std::vector<double> saved_x = x;
    install(s);
    std::vector<double> xn = x_of_state(), xc;
    double pc = p;
    std::vector<double> z0 = scaled(xn, p), dummy(n_ + 1, 0.0);
    std::string why;
    if (!correct(z0, dummy, p, xc, pc, why)) {
      // keep the old mesh
      ColumnSolution back;
      back.scene = s.scene;
      back.m = m_old;
      back.lnT.resize(N_old);
      back.Q.resize(N_old);
      for (std::size_t j = 0; j < N_old; ++j) {
        back.lnT[j] = saved_x[2 * j];
        back.Q[j] = saved_x[2 * j + 1];
      }
      install(back);
      return "refinement at p = " + fmt_num(p) + " did not re-converge (" + why + "); mesh kept";
    }
    std::vector<double> tin(n_ + 1);
    const std::vector<double>& lm = col_.domain.lnm();
    for (std::size_t j = 0; j < N_; ++j) {
      tin[2 * j] = column::interp(lm_old, ty, lm[j]);
      tin[2 * j + 1] = column::interp(lm_old, tq, lm[j]);
    }
    tin[n_] = tp;
    std::vector<double> tn;
    if (!tangent(xc, pc, tin, tn)) return "refinement at p = " + fmt_num(p) + ": no tangent";
    x = xc;
    t = tn;
    return "mesh adapted from " + std::to_string(N_old) + " to " + std::to_string(N_) +
           " nodes at p = " + fmt_num(p) + " (interval error " + fmt_num(emax) + ")";
  }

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

// The branch a state (p, T_wall, phi_wall, u_s) lies on, -1 for none: linear interpolation in p
// between the neighbouring points of each branch.
int branch_of(const std::vector<Branch>& branches, double p, double T_wall, double phi_wall, double u_s) {
  int best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  for (const Branch& b : branches) {
    for (std::size_t i = 0; i + 1 < b.points.size(); ++i) {
      const BranchPoint& a = b.points[i];
      const BranchPoint& c = b.points[i + 1];
      const double lo = std::min(a.parameter, c.parameter), hi = std::max(a.parameter, c.parameter);
      if (p < lo - 1e-12 * std::max(1.0, std::abs(p)) || p > hi + 1e-12 * std::max(1.0, std::abs(p))) continue;
      const double w = hi > lo ? (p - a.parameter) / (c.parameter - a.parameter) : 0.0;
      const double lt = std::log(a.T_wall) + w * (std::log(c.T_wall) - std::log(a.T_wall));
      const double ph = a.phi_wall + w * (c.phi_wall - a.phi_wall);
      const double us = a.u_s + w * (c.u_s - a.u_s);
      const double d = std::max({std::abs(lt - std::log(T_wall)), std::abs(ph - phi_wall) / 0.1,
                                 std::abs(us - u_s) / std::max(1.0, std::abs(u_s))});
      if (d < best_d) {
        best_d = d;
        best = b.id;
      }
    }
    if (b.points.size() == 1 && std::abs(b.points[0].parameter - p) <= 1e-12 * std::max(1.0, std::abs(p))) {
      const BranchPoint& a = b.points[0];
      const double d = std::abs(std::log(a.T_wall) - std::log(T_wall));
      if (d < best_d) {
        best_d = d;
        best = b.id;
      }
    }
  }
  return best_d < kSameState ? best : -1;
}

// Splits a curve at its folds into branches.
void split_curve(Curve& c, int curve_id, std::vector<Branch>& out, std::vector<BranchPoint>& folds) {
  Branch cur;
  cur.curve = curve_id;
  cur.start = c.start;
  for (std::size_t i = 0; i < c.points.size(); ++i) {
    cur.points.push_back(c.points[i]);
    if (c.points[i].fold && i > 0 && i + 1 < c.points.size()) {
      folds.push_back(c.points[i]);
      cur.end = "fold";
      cur.id = static_cast<int>(out.size());
      out.push_back(cur);
      cur = Branch{};
      cur.curve = curve_id;
      cur.start = "fold";
      cur.points.push_back(c.points[i]);
    }
  }
  cur.end = c.end;
  cur.id = static_cast<int>(out.size());
  out.push_back(std::move(cur));
}

void check_range(const ContinuumScene& scene, const ColumnOptions& opt, const ContinuationOptions& c) {
  const std::string name = to_string(c.parameter);
  if (!std::isfinite(c.from) || !std::isfinite(c.to) || !(c.from < c.to))
    throw std::invalid_argument("column branches: the range of " + name + " must be finite with from < to, got [" +
                                fmt_num(c.from) + ", " + fmt_num(c.to) + "]");
  auto in = [&](double lo, bool lo_open, double hi, bool hi_open, const std::string& what) {
    for (double v : {c.from, c.to})
      if ((lo_open ? !(v > lo) : !(v >= lo)) || (hi_open ? !(v < hi) : !(v <= hi)))
        throw std::invalid_argument("column branches: " + name + " = " + fmt_num(v) + " is outside " + what);
  };
  switch (c.parameter) {
    case BranchParameter::theta_deg: in(0.0, true, 90.0, true, "(0, 90) degrees"); break;
    case BranchParameter::R_a:
      in(0.0, true, 1.0, false, "(0, 1] (R_a = 0 is the flat base, another base model)");
      if (scene.R_a == 0.0) throw std::invalid_argument("column branches: R_a continuation needs a bumpy base");
      break;
    case BranchParameter::hold_up:
      in(100.0 * opt.m_eps, true, 1e4, false, "(100 m_eps, 1e4] d (the free-surface cutoff is m_eps = " +
                                                  fmt_num(opt.m_eps) + ")");
      break;
  }
  if (c.seeds < 2 || c.seeds > 1000)
    throw std::invalid_argument("column branches: seeds must lie in [2, 1000], got " + std::to_string(c.seeds));
  if (!(c.min_step > 0.0 && c.initial_step >= c.min_step && c.max_step >= c.initial_step && c.max_step <= 1.0))
    throw std::invalid_argument("column branches: steps must satisfy 0 < min_step <= initial_step <= max_step <= 1");
  if (!(c.max_lnT_change > 0.0) || !(c.remesh_factor >= 1.0) || c.max_points < 1 ||
      !(c.time_limit_s > 0.0))
    throw std::invalid_argument("column branches: max_lnT_change > 0, remesh_factor >= 1, "
                                "max_points >= 1 and time_limit_s > 0 are required");
}

}  // namespace

std::string to_string(BranchParameter p) {
  switch (p) {
    case BranchParameter::theta_deg: return "theta_deg";
    case BranchParameter::R_a: return "R_a";
    case BranchParameter::hold_up: return "hold_up";
  }
  return "";
}

double parameter_value(const ContinuumScene& s, BranchParameter p) {
  switch (p) {
    case BranchParameter::theta_deg: return s.theta_deg;
    case BranchParameter::R_a: return s.R_a;
    case BranchParameter::hold_up: return s.hold_up;
  }
  return kNaN;
}

ContinuumScene with_parameter(ContinuumScene s, BranchParameter p, double value) {
  switch (p) {
    case BranchParameter::theta_deg: s.theta_deg = value; break;
    case BranchParameter::R_a:
      s.R_a = value;
      s.R_a_mean = value;
      s.R_a_spread = 0.0;
      break;
    case BranchParameter::hold_up: s.hold_up = value; break;
  }
  return s;
}

bool Branch::stable() const {
  bool any = false;
  for (const auto& p : points)
    if (p.stability_known && !p.fold) {
      if (!p.stable) return false;
      any = true;
    }
  return any;
}
bool Branch::unstable() const {
  bool any = false;
  for (const auto& p : points)
    if (p.stability_known && !p.fold) {
      if (p.stable) return false;
      any = true;
    }
  return any;
}
bool Branch::levitated() const {
  if (points.empty()) return false;
  for (const auto& p : points)
    if (!p.levitated) return false;
  return true;
}
bool Branch::any_levitated() const {
  for (const auto& p : points)
    if (p.levitated) return true;
  return false;
}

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
    Tracer tr(scene, options, copt, t0);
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
