// The steady-state detector of Simulation::run_to_steady (docs/dem-protocols.md, "steady state"): the KE
// trend over the test's span, held for a window, one sample at a time.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>

#include "basalt/dem/simulation.hpp"
#include "simulation_internal.hpp"

namespace basalt::dem {

using detail::steps_until;
using detail::time_left_or_sample_owed;

double relative_trend(std::span<const double> t, std::span<const double> y) {
  const std::size_t n = t.size();
  if (n < 3) return 1e300;
  double mt = 0, my = 0;
  for (std::size_t i = 0; i < n; ++i) { mt += t[i]; my += y[i]; }
  mt /= static_cast<double>(n);
  my /= static_cast<double>(n);
  double sty = 0, stt = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sty += (t[i] - mt) * (y[i] - my);
    stt += (t[i] - mt) * (t[i] - mt);
  }
  if (stt <= 0 || my == 0) return 1e300;
  return std::abs(sty / stt) * (t[n - 1] - t[0]) / std::abs(my);
}

void Simulation::begin_flowing() {
  proto_.phase = ProtocolPhase::flowing;
  proto_.t_flow_start = engine_->time();
  reset_detector();
}

void Simulation::reset_detector() {
  ProtocolState& p = proto_;
  p.next_sample_step = engine_->step_count() + static_cast<std::uint64_t>(run_.sample_every);
  p.sample_t.clear();
  p.sample_ke.clear();
  p.steady_measure = 0;
  p.below_since = -1;
  p.steady = SteadyReport{};
}


// One KE sample of the detector: keep the last `window` samples (the test's span), and once the
// span is full test the criterion. True when steady.
bool steady_sample(ProtocolState& p, double t, double ke, std::size_t window, double steady_window,
                   double tolerance, double dt_sample) {
  p.sample_t.push_back(t);
  p.sample_ke.push_back(ke);
  if (p.sample_t.size() > window) {  // (a checkpoint of a longer span may hold more than one extra)
    const auto drop = static_cast<std::ptrdiff_t>(p.sample_t.size() - window);
    p.sample_t.erase(p.sample_t.begin(), p.sample_t.begin() + drop);
    p.sample_ke.erase(p.sample_ke.begin(), p.sample_ke.begin() + drop);
  }
  if (p.sample_t.size() < window) return false;
  p.steady_measure = relative_trend(p.sample_t, p.sample_ke);
  if (p.steady_measure >= tolerance) {
    p.below_since = -1;
    return false;
  }
  // One window that passes is not enough: the test is repeated at every sample, and a slowly
  // accelerating flow (time scale of seconds) passes it now and then by chance when its
  // fluctuations flatten the fitted line for a moment (the default case did so at t = 7.8 s and
  // then gained 7 % in mass flux). The criterion must hold at every sample for a further window.
  if (p.below_since < 0) p.below_since = t;
  if (t - p.below_since < steady_window - 0.5 * dt_sample) return false;
  p.phase = ProtocolPhase::steady;
  p.steady.reached = true;
  p.steady.t_steady = t;
  p.steady.relative_change = p.steady_measure;
  double m = 0;
  for (double k : p.sample_ke) m += k;
  p.steady.ke_mean = m / static_cast<double>(window);
  return true;
}

bool Simulation::take_steady_sample(std::size_t window) {
  const Engine& e = *engine_;
  proto_.next_sample_step += static_cast<std::uint64_t>(run_.sample_every);
  const bool steady = steady_sample(proto_, e.time(), e.kinetic_energy(), window, run_.steady_window,
                                    run_.steady_tolerance, static_cast<double>(run_.sample_every) * e.dt());
  if (proto_.steady_measure > 0 && std::isfinite(proto_.steady_measure)) {
    measure_history_.emplace_back(e.time(), std::log(proto_.steady_measure));
    const double oldest = e.time() - run_.steady_window;
    std::size_t drop = 0;
    while (drop < measure_history_.size() && measure_history_[drop].first < oldest) ++drop;
    measure_history_.erase(measure_history_.begin(), measure_history_.begin() + static_cast<std::ptrdiff_t>(drop));
  }
  return steady;
}

double Simulation::expected_steady_time() const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double hold = run_.steady_window;
  if (proto_.below_since >= 0) return proto_.below_since + hold;
  if (measure_history_.size() < 8) return nan;
  // least-squares slope of ln(measure) against t over the last window
  double st = 0, sy = 0, stt = 0, sty = 0;
  for (const auto& [t, y] : measure_history_) { st += t; sy += y; stt += t * t; sty += t * y; }
  const double n = static_cast<double>(measure_history_.size());
  const double den = n * stt - st * st;
  if (!(den > 0)) return nan;
  const double slope = (n * sty - st * sy) / den;
  if (!(slope < 0)) return nan;  // not decaying: no estimate
  const auto& [t_now, y_now] = measure_history_.back();
  return t_now + (std::log(run_.steady_tolerance) - y_now) / slope + hold;
}

SteadyReport Simulation::run_to_steady() {
  Engine& e = *engine_;
  ProtocolState& p = proto_;
  if (p.phase == ProtocolPhase::settling)
    throw std::logic_error("run_to_steady: the fill is still settling (call fill() to finish it)");
  // e.g. resumed after steady state
  if (p.phase == ProtocolPhase::steady || p.phase == ProtocolPhase::averaging) return p.steady;
  if (p.phase == ProtocolPhase::none) begin_flowing();
  // Another protocol advanced the flow since the detector's last sample (say average() or
  // run_hstop() in between): its window would span a gap, so it starts afresh from here.
  if (e.step_count() > p.next_sample_step) reset_detector();
  const auto chunk = static_cast<std::uint64_t>(run_.sample_every);
  const double dt_sample = static_cast<double>(chunk) * e.dt();
  // The fit spans steady_blocks windows; the hold (in steady_sample) stays one window.
  const double span = static_cast<double>(run_.steady_blocks) * run_.steady_window;
  const auto window = static_cast<std::size_t>(std::max(3.0, std::round(span / dt_sample)) + 1);
  bool steady = false;
  while (!steady && time_left_or_sample_owed(e, run_.t_max, p.next_sample_step, chunk)) {
    advance(steps_until(e, p.next_sample_step), "steady", run_.t_max, nullptr, false);
    steady = take_steady_sample(window);
  }
  SteadyReport rep = p.steady;
  if (!rep.reached) rep.relative_change = p.steady_measure;
  report_progress("steady", run_.t_max, true);
  return rep;
}

}  // namespace basalt::dem
