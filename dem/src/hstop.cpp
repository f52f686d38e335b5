// The h_stop protocol (paper section 2.3; docs/dem-protocols.md, "h_stop"): hold, classify the trend,
// lower the slope, until the layer stops.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

#include "basalt/dem/simulation.hpp"
#include "simulation_internal.hpp"

namespace basalt::dem {

using detail::steps_until;
using detail::time_left_or_sample_owed;

HstopResult Simulation::run_hstop(const HstopSpec& spec) {
  Engine& e = *engine_;
  ProtocolState& p = proto_;
  const auto chunk = static_cast<std::uint64_t>(run_.sample_every);
  const auto hold_chunks = static_cast<std::size_t>(std::max(3.0, std::round(spec.hold_time / (static_cast<double>(chunk) * e.dt()))));
  const double n = static_cast<double>(std::max<std::size_t>(1, e.size()));
  const double ke_unit = e.total_mass() / n * run_.gravity * material_.d * n;  // N m g d
  // A stage's state lives in proto_ (sample_t / sample_ke, next_sample_step), so that a
  // checkpoint written during a hold resumes it.
  const auto begin_stage = [&] {
    p.sample_t.clear();
    p.sample_ke.clear();
    p.hstop_ke_start = e.kinetic_energy();
    p.hstop_theta_deg = theta_deg_;
    p.next_sample_step = e.step_count() + chunk;
  };
  if (p.phase != ProtocolPhase::hstop) {
    p.phase = ProtocolPhase::hstop;
    p.hstop_stages.clear();
    p.hstop_done = false;
    begin_stage();
  }
  while (!p.hstop_done && time_left_or_sample_owed(e, run_.t_max, p.next_sample_step, chunk) &&
         theta_deg_ > 0) {
    while (p.sample_t.size() < hold_chunks &&
           time_left_or_sample_owed(e, run_.t_max, p.next_sample_step, chunk)) {
      advance(steps_until(e, p.next_sample_step), "hstop", run_.t_max, nullptr, false);
      p.sample_t.push_back(e.time());
      p.sample_ke.push_back(e.kinetic_energy());
      p.next_sample_step += chunk;
    }
    HstopStage st;
    st.theta_deg = theta_deg_;
    st.ke_start = p.hstop_ke_start;
    st.ke_end = e.kinetic_energy();
    // Trend over the second half of the hold (the first half relaxes from the previous angle).
    const auto& ts = p.sample_t;
    const auto& ke = p.sample_ke;
    const std::size_t h = ts.size() / 2;
    st.relative_change = relative_trend(std::span<const double>(ts.data() + h, ts.size() - h),
                                        std::span<const double>(ke.data() + h, ke.size() - h));
    const double slope_sign = (ke.back() - ke[h]);
    if (st.ke_end < spec.ke_negligible * ke_unit) st.state = FlowState::stopped;
    else if (st.relative_change < spec.trend_tolerance) st.state = FlowState::steady;
    else st.state = slope_sign > 0 ? FlowState::accelerating : FlowState::decelerating;
    p.hstop_stages.push_back(st);
    if (st.state == FlowState::stopped) {
      p.hstop_done = true;
      break;
    }
    set_theta_deg(theta_deg_ - spec.step_deg);
    begin_stage();
  }
  HstopResult res;
  res.stages = p.hstop_stages;
  if (p.hstop_done) {
    res.found = true;
    res.theta_stop_deg = p.hstop_stages.back().theta_deg;
    res.h_stop = 2.0 * e.z_center_of_mass();
    res.h_stop_over_d = res.h_stop / material_.d;
  }
  return res;
}

}  // namespace basalt::dem
