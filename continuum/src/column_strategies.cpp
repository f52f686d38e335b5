#include "column_strategies.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace basalt::continuum::column {

bool flux_homotopy(ColumnProblem& col) {
  ColumnDomain& d = col.domain;
  NewtonDriver& newton = col.newton;
  d.lambda = 0.0;
  d.transient = false;
  // If even the adiabatic-base problem fails from the Bagnold guess, the ramped transient
  // does the whole way (it returns converged at lambda = 1).
  if (!newton.attempt("homotopy", 0.0)) return pseudo_transient(col, 0.0);
  double done = 0.0, step = 0.5;
  while (done < 1.0 && col.log.homotopy_steps < col.opt.max_homotopy_steps) {
    const double target = std::min(1.0, done + step);
    newton.save();
    d.lambda = target;
    ++col.log.homotopy_steps;
    if (newton.attempt("homotopy", target, true)) {
      done = target;
      step = std::min(1.0, step * 2.0);
    } else {
      newton.restore();
      step *= 0.5;
      if (step < 1.0 / 512.0) break;
    }
  }
  d.lambda = 1.0;
  if (done >= 1.0) return true;
  return pseudo_transient(col, done);
}

namespace {
[[noreturn]] void report_runaway(const ColumnProblem& col, const std::string& what) {
  throw NoSteadyFlow(
      "no steady column flow: the basal layer runs away (levitation) under the base energy "
      "condition: " + what + " [" + col.describe() + "]");
}

// Levitation during the transient: T_b far above the dense core's or the base emptied.
void check_runaway(const ColumnProblem& col, double time) {
  const double yb = col.state()[2 * col.nodes() - 2];
  const double Tb = std::exp(yb);
  NodeFields nf{};
  const bool ok = col.domain.base_node(yb, nf);
  const double phib = ok ? nf.phi : 0.0;
  if (Tb > 1e3 * std::max(1.0, col.ph.T_core_base) || phib < 1e-3) {
    std::ostringstream os;
    os << "after t = " << time << " sqrt(d/g) of pseudo-transient relaxation T_b = " << Tb
       << " gd, phi_b = " << phib;
    report_runaway(col, os.str());
  }
}
}  // namespace

// The base flux is switched on gradually (lambda rises to 1 by at most dlambda per step), so
// that the transient, not an algebraic jump, carries the state past a fold of the homotopy.
bool pseudo_transient(ColumnProblem& col, double lambda_from) {
  if (!col.opt.pseudo_transient) return false;
  ColumnDomain& d = col.domain;
  NewtonDriver& newton = col.newton;
  const std::size_t N = col.nodes();
  const bool was_transient = d.transient;
  double step = 0.02, dlambda = 0.02, lam = lambda_from;
  int accepted = 0, next_try = 4, last_try = 0;
  double time = 0.0;
  const double Tb_start = std::exp(col.state()[2 * N - 2]);
  for (int k = 0; k < col.opt.max_time_steps; ++k) {
    const double* u = col.state();
    for (std::size_t j = 0; j < N; ++j) d.T_old[j] = std::exp(u[2 * j]);
    newton.save();
    const double lam_try = std::min(1.0, lam + dlambda);
    d.lambda = lam_try;
    d.transient = true;
    d.dt = step;
    ++col.log.time_steps;
    const bool ok = newton.attempt("pseudo-transient", step, true);
    d.transient = false;
    // A step may change ln T by at most 0.7 anywhere: a larger jump means Newton found
    // another root of the implicit step, not the transient.
    double jump = 0.0;
    if (ok)
      for (std::size_t j = 0; j < N; ++j)
        jump = std::max(jump, std::abs(col.state()[2 * j] - newton.saved()[2 * j]));
    constexpr double max_jump = 0.7;
    if (!ok || jump > max_jump) {
      newton.restore();
      // Newton failure: cut hard; too large a change: cut in proportion
      step *= ok ? std::max(0.1, 0.5 * max_jump / jump) : 0.25;
      dlambda *= 0.25;
      if (step < 1e-9) break;
      continue;
    }
    lam = lam_try;
    time += step;
    ++accepted;
    check_runaway(col, time);
    // grow the step in proportion to the room left under max_jump (at most doubling)
    step = std::min(step * std::clamp(0.6 * max_jump / std::max(jump, 1e-12), 0.5, 2.0), 1e6);
    dlambda = std::min(0.1, dlambda * 2.0);
    // Steady Newton attempts at lambda = 1: each failed attempt doubles the wait.
    if (lam >= 1.0 && (accepted >= next_try || step > 1e3)) {
      newton.save();
      d.lambda = 1.0;
      if (newton.attempt("newton", 1.0, true)) {
        d.transient = was_transient;
        return true;
      }
      newton.restore();
      next_try = accepted + 2 * (next_try - last_try);
      last_try = accepted;
    }
  }
  d.lambda = 1.0;
  d.transient = was_transient;
  // The relaxation stalled. A basal temperature that grew tenfold while the base thinned
  // out, or rose so fast (d ln T_b/dt > 10 per sqrt(d/g)) that the time step collapsed (a
  // blow-up of the basal heating, e.g. R_a -> 0 where the slip ratio diverges), is a column
  // without a steady state it can reach.
  const double yb = col.state()[2 * N - 2];
  const double Tb_end = std::exp(yb);
  NodeFields nf{};
  const double phib = d.base_node(yb, nf) ? nf.phi : 0.0;
  const double rate = time > 0.0 ? std::log(Tb_end / Tb_start) / time : 0.0;
  if ((Tb_end > 10.0 * Tb_start && phib < 0.1) || (Tb_end > 1.01 * Tb_start && rate > 10.0)) {
    std::ostringstream os;
    os << "during t = " << time << " sqrt(d/g) of pseudo-transient relaxation T_b grew from "
       << Tb_start << " to " << Tb_end << " gd (phi_b = " << phib << ", d ln T_b/dt = " << rate
       << ") without settling";
    report_runaway(col, os.str());
  }
  return false;
}

namespace {
ContinuumScene blend(const ContinuumScene& a, const ContinuumScene& b, double f) {
  auto mix = [f](double x, double y) { return x + f * (y - x); };
  ContinuumScene s = b;
  s.theta_deg = mix(a.theta_deg, b.theta_deg);
  s.hold_up = mix(a.hold_up, b.hold_up);
  s.R_a = mix(a.R_a, b.R_a);
  s.mu_pw = mix(a.mu_pw, b.mu_pw);
  s.e_n_base = mix(a.e_n_base, b.e_n_base);
  s.kinetic.e_n = mix(a.kinetic.e_n, b.kinetic.e_n);
  s.kinetic.mu_p = mix(a.kinetic.mu_p, b.kinetic.mu_p);
  s.kinetic.phi_c = mix(a.kinetic.phi_c, b.kinetic.phi_c);
  return s;
}
}  // namespace

// Halving stops at a quarter of the way: below that more halving costs more than a cold
// start, and in sweeps the failures are mostly points without a steady flow.
bool parameter_continuation(ColumnProblem& col, const ColumnSolution& from,
                            const ContinuumScene& target) {
  if ((from.scene.R_a == 0.0) != (target.R_a == 0.0)) return false;  // different base models
  ColumnSolution cur = from;
  double done = 0.0, step = 0.5;
  while (done < 1.0) {
    const double f = std::min(1.0, done + step);
    const ContinuumScene s = blend(from.scene, target, f);
    bool ok = false;
    try {
      col.set_scene(s);
      seed_from(col, cur);
      col.domain.lambda = 1.0;
      ++col.log.continuation_steps;
      ok = col.newton.attempt("continuation", f, true);
    } catch (const NoSteadyFlow&) {
      ok = false;
    }
    if (ok) {
      cur = col.snapshot();
      done = f;
      step = std::min(1.0 - done, 2.0 * step);
    } else {
      step *= 0.5;
      if (step < 0.25) {
        col.set_scene(target);
        return false;
      }
    }
  }
  return true;
}

}  // namespace basalt::continuum::column
