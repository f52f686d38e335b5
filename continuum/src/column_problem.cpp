#include "column_problem.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "column_refine.hpp"

namespace basalt::continuum::column {

ColumnProblem::ColumnProblem(const ColumnOptions& o)
    : opt(o), domain(o, ph), newton(o, domain, log) {}

void ColumnProblem::set_scene(const ContinuumScene& s) {
  scene = s;
  ph = make_physics(s, opt);
  domain.Q_top = opt.manufactured ? opt.manufactured->Q_top : 0.0;
}

void ColumnProblem::set_mesh(std::vector<double> mesh) {
  domain.set_mesh(std::move(mesh));
  newton.fit_mesh();
}

void ColumnProblem::install(MeshState next) {
  set_mesh(std::move(next.m));
  double* v = state();
  std::vector<double>& zeta = domain.zeta();
  for (std::size_t j = 0; j < nodes(); ++j) {
    v[2 * j] = next.lnT[j];
    v[2 * j + 1] = next.Q[j];
    zeta[j] = next.zeta[j];
  }
}

ColumnSolution ColumnProblem::snapshot() const {
  const std::size_t N = nodes();
  ColumnSolution s;
  s.scene = scene;
  s.m = domain.m();
  s.lnT.resize(N);
  s.Q.resize(N);
  s.phi.resize(N);
  const double* u = state();
  NodeFields nf{};
  for (std::size_t j = 0; j < N; ++j) {
    s.lnT[j] = u[2 * j];
    s.Q[j] = u[2 * j + 1];
    domain.node(u, j, nf);
    s.phi[j] = nf.phi;
  }
  return s;
}

std::string ColumnProblem::describe() const { return column::describe(scene); }

void seed_bagnold(ColumnProblem& col) {
  // Dense core: T = cos(theta) (m + m0)/f1(phi*), no flux. m0 keeps the top finite.
  const ColumnOptions& opt = col.opt;
  const std::vector<double>& m = col.domain.m();
  double* u = col.state();
  const double f1 = transport_coefficients(col.ph.phi_star, col.ph.k).f1;
  for (std::size_t j = 0; j < col.nodes(); ++j) {
    const double y = opt.manufactured && opt.manufactured->lnT_guess
                         ? opt.manufactured->lnT_guess(m[j])
                         : std::log(col.ph.c * (m[j] + 0.5) / f1);
    u[2 * j] = y;
    u[2 * j + 1] = opt.manufactured ? opt.manufactured->Q_top +
                                          (opt.manufactured->Q_base - opt.manufactured->Q_top) *
                                              (m[j] - m.front()) / (m.back() - m.front())
                                    : 0.0;
  }
}

namespace {
// T scales like m and Q like Q_ref when the hold-up changes, so a previous solution is
// carried onto the current mesh in the similarity variable m/M.
void map_solution(ColumnProblem& col, const ColumnSolution& s) {
  const double ratio = s.m.back() / col.ph.M;
  Physics old = col.ph;
  double q_scale = 1.0;
  try {
    old = make_physics(s.scene, col.opt);
    q_scale = col.ph.Q_ref / old.Q_ref;
  } catch (const std::exception&) {
  }
  std::vector<double> lm(s.m.size());
  for (std::size_t i = 0; i < s.m.size(); ++i) lm[i] = std::log(s.m[i]);
  const std::vector<double>& m = col.domain.m();
  double* u = col.state();
  for (std::size_t j = 0; j < col.nodes(); ++j) {
    const double at = std::log(m[j] * ratio);
    u[2 * j] = interp(lm, s.lnT, at) - std::log(ratio);
    u[2 * j + 1] = interp(lm, s.Q, at) * q_scale;
  }
}
}  // namespace

void seed_from(ColumnProblem& col, const ColumnSolution& s) {
  const bool mesh_matches =
      !s.m.empty() && s.m.back() == col.scene.hold_up && s.m.front() == col.opt.m_eps;
  if (!mesh_matches) {
    col.set_mesh(graded_mesh(col.scene.hold_up, col.opt.m_eps, col.opt.mesh_density));
    map_solution(col, s);
    return;
  }
  col.set_mesh(s.m);
  double* u = col.state();
  std::vector<double>& zeta = col.domain.zeta();
  for (std::size_t j = 0; j < col.nodes(); ++j) {
    u[2 * j] = s.lnT[j];
    u[2 * j + 1] = s.Q[j];
    if (!s.phi.empty()) zeta[j] = phi_logit(s.phi[j], col.ph.k.phi_c);
  }
  if (same_scene(s.scene, col.scene)) return;
  // Q scales with the flux scale when theta or M change.
  Physics old = col.ph;
  try {
    old = make_physics(s.scene, col.opt);
  } catch (const std::exception&) {
  }
  const double qs = col.ph.Q_ref / old.Q_ref;
  for (std::size_t j = 0; j < col.nodes(); ++j) u[2 * j + 1] *= qs;
  if (auto coarser = pruned_mesh(col)) col.install(std::move(*coarser));
}

std::string describe(const ContinuumScene& s) {
  std::ostringstream os;
  os << "theta=" << s.theta_deg << " M=" << s.hold_up << " R_a=" << s.R_a
     << " e_n=" << s.kinetic.e_n << " mu_p=" << s.kinetic.mu_p << " e_n_base=" << s.e_n_base
     << " mu_pw=" << s.mu_pw << " lambda_switch=" << (s.kinetic.berzi_lambda ? 1 : 0);
  return os.str();
}

bool same_scene(const ContinuumScene& a, const ContinuumScene& b) {
  return a.theta_deg == b.theta_deg && a.hold_up == b.hold_up && a.R_a == b.R_a &&
         a.mu_pw == b.mu_pw && a.e_n_base == b.e_n_base && a.kinetic.e_n == b.kinetic.e_n &&
         a.kinetic.mu_p == b.kinetic.mu_p && a.kinetic.phi_c == b.kinetic.phi_c &&
         a.kinetic.phi_rcp == b.kinetic.phi_rcp &&
         a.kinetic.berzi_lambda == b.kinetic.berzi_lambda;
}

double interp(const std::vector<double>& x, const std::vector<double>& f, double at) {
  if (at <= x.front()) return f.front();
  if (at >= x.back()) return f.back();
  const auto it = std::upper_bound(x.begin(), x.end(), at);
  const std::size_t i = static_cast<std::size_t>(it - x.begin());
  const double w = (at - x[i - 1]) / (x[i] - x[i - 1]);
  return (1.0 - w) * f[i - 1] + w * f[i];
}

}  // namespace basalt::continuum::column
