// The walk along one half of a solution curve (column_arclength.hpp): predictor steps limited
// in ln T, the corrector kept near its predictor, the folds where dp/ds changes sign located by
// regula falsi, and the mesh adapted between steps, away from the folds.
#include "column_arclength.hpp"

#include <algorithm>
#include <cmath>

#include "column_branch_report.hpp"
#include "column_refine.hpp"

namespace basalt::continuum::column {

std::pair<std::vector<BranchPoint>, std::string> BranchTracer::half(
    const ColumnSolution& seed, int dir, std::vector<std::string>& notes, int curve_id) {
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

BranchPoint BranchTracer::seed_point(const ColumnSolution& seed) {
  install(seed);
  const double p = parameter_value(seed.scene, c_.parameter);
  const std::vector<double> x = x_of_state();
  std::vector<double> t, e_p(n_ + 1, 0.0);
  e_p[n_] = 1.0;
  const double dp = tangent(x, p, e_p, t) ? t[n_] : kNaN;
  return point(x, p, dp);
}

bool BranchTracer::locate_fold(const std::vector<double>& x0, double p0, const std::vector<double>& t0,
                               double step, double dp_end, BranchPoint& fold) {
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

std::optional<std::string> BranchTracer::maybe_remesh(std::vector<double>& x, double p,
                                                       std::vector<double>& t) {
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

}  // namespace basalt::continuum::column
