// The Simulation's protocol state in the checkpoint's extension (docs/dem-robustness.md, "Checkpoints").
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <stdexcept>
#include <string>

#include "basalt/dem/binary_io.hpp"
#include "simulation_internal.hpp"

namespace basalt::dem::detail {

namespace {
// The protocol state as stored in the checkpoint's extension, tagged and versioned on its
// own so that it can change without touching the engine's format.
constexpr char kProtocolTag[4] = {'P', 'R', 'O', 'T'};
// Version 2 added the h_stop state, 3 the scene tag, 4 the averaging window and its
// observer's state; versions 1 to 3 are still read.
constexpr std::uint32_t kProtocolVersion = 4;
}  // namespace

std::string encode_protocol(const ProtocolState& p) {
  detail::Writer w;
  w.buf.append(kProtocolTag, sizeof(kProtocolTag));
  w.pod(kProtocolVersion);
  w.pod(p.phase);
  w.pod(p.settle_t_end); w.pod(p.settle_t_min); w.pod(p.settle_ke_stop); w.pod(p.settle_next_check);
  w.pod(p.settle_theta_deg);
  w.pod(p.t_flow_start); w.pod(p.next_sample_step);
  w.vec(p.sample_t); w.vec(p.sample_ke);
  w.pod(p.steady_measure);
  w.pod(p.below_since);
  w.pod(p.steady.reached); w.pod(p.steady.t_steady); w.pod(p.steady.relative_change); w.pod(p.steady.ke_mean);
  w.pod(static_cast<std::uint64_t>(p.snapshots.size()));
  for (const auto& s : p.snapshots) {
    w.pod(s.step);
    w.pod(s.t);
    w.str(s.file);
  }
  w.pod(static_cast<std::uint64_t>(p.hstop_stages.size()));
  for (const auto& st : p.hstop_stages) {
    w.pod(st.theta_deg); w.pod(st.state); w.pod(st.ke_start); w.pod(st.ke_end); w.pod(st.relative_change);
  }
  w.pod(p.hstop_ke_start);
  w.pod(p.hstop_theta_deg);
  w.pod(p.hstop_done);
  w.str(p.scene_tag);
  w.pod(p.average_start_step);
  w.pod(p.average_last_sample_step);
  w.str(p.observer_state);
  w.pod(p.release_ke_max);
  return std::move(w.buf);
}

// What the protocols index with or loop over, checked against the loaded engine.
void check_protocol(const ProtocolState& p, const Engine& e, const std::string& path) {
  const auto refuse = [&](const std::string& what) {
    throw std::runtime_error("checkpoint " + path + " is corrupted: the protocol state's " + what);
  };
  const std::uint64_t step = e.step_count();
  const auto finite = [](std::initializer_list<double> v) {
    for (double x : v)
      if (!std::isfinite(x)) return false;
    return true;
  };
  if (!finite({p.settle_t_end, p.settle_t_min, p.settle_ke_stop, p.t_flow_start, p.steady_measure, p.below_since,
               p.steady.t_steady, p.steady.relative_change, p.steady.ke_mean, p.hstop_ke_start}))
    refuse("times or energies (not finite)");
  for (double th : {p.settle_theta_deg, p.hstop_theta_deg})
    if (!(th >= 0 && th < 90)) refuse("slope " + std::to_string(th) + " deg");
  for (std::size_t k = 0; k < p.sample_t.size(); ++k)
    if (!finite({p.sample_t[k], p.sample_ke[k]})) refuse("kinetic-energy samples (not finite)");
  // sample and check steps lie ahead of the state, at most one sampling interval (a sample
  // owed by a checkpoint written inside its step is due now)
  const auto ahead = [&](std::uint64_t s) { return s <= step + 1000000000ULL; };
  if (!ahead(p.next_sample_step) || !ahead(p.settle_next_check)) refuse("next sample step");
  if (p.phase == ProtocolPhase::averaging &&
      !(p.average_start_step <= p.average_last_sample_step && p.average_last_sample_step <= step))
    refuse("averaging window (start " + std::to_string(p.average_start_step) + ", last sample " +
           std::to_string(p.average_last_sample_step) + ", state at step " + std::to_string(step) + ")");
}

ProtocolState decode_protocol(const std::string& bytes, const std::string& path) {
  detail::Reader r;
  r.buf = bytes;
  r.path = path;
  r.need(sizeof(kProtocolTag));
  if (std::memcmp(bytes.data(), kProtocolTag, sizeof(kProtocolTag)) != 0)
    throw std::runtime_error("checkpoint " + path + ": the protocol state is not basalt's");
  r.pos = sizeof(kProtocolTag);
  const auto version = r.pod<std::uint32_t>();
  if (version < 1 || version > kProtocolVersion)
    throw std::runtime_error("checkpoint " + path + " has protocol state version " +
                             std::to_string(version) + "; this basalt reads versions 1 to " +
                             std::to_string(kProtocolVersion));
  ProtocolState p;
  p.phase = r.pod<ProtocolPhase>();
  const ProtocolPhase last = version >= 4 ? ProtocolPhase::averaging
                             : version >= 2 ? ProtocolPhase::hstop
                                            : ProtocolPhase::steady;
  if (p.phase > last)
    throw std::runtime_error("checkpoint " + path + ": unknown protocol phase");
  p.settle_t_end = r.pod<double>(); p.settle_t_min = r.pod<double>();
  p.settle_ke_stop = r.pod<double>(); p.settle_next_check = r.pod<std::uint64_t>();
  p.settle_theta_deg = r.pod<double>();
  p.t_flow_start = r.pod<double>(); p.next_sample_step = r.pod<std::uint64_t>();
  r.vec(p.sample_t); r.vec(p.sample_ke);
  p.steady_measure = r.pod<double>();
  p.below_since = r.pod<double>();
  p.steady.reached = r.pod<bool>(); p.steady.t_steady = r.pod<double>();
  p.steady.relative_change = r.pod<double>(); p.steady.ke_mean = r.pod<double>();
  const auto n = r.pod<std::uint64_t>();
  for (std::uint64_t k = 0; k < n; ++k) {
    SnapshotEntry e;
    e.step = r.pod<std::uint64_t>();
    e.t = r.pod<double>();
    e.file = r.str();
    p.snapshots.push_back(std::move(e));
  }
  if (version >= 2) {
    const auto ns = r.pod<std::uint64_t>();
    for (std::uint64_t k = 0; k < ns; ++k) {
      HstopStage st;
      st.theta_deg = r.pod<double>();
      st.state = r.pod<FlowState>();
      if (st.state > FlowState::stopped)
        throw std::runtime_error("checkpoint " + path + ": unknown h_stop stage state");
      st.ke_start = r.pod<double>(); st.ke_end = r.pod<double>(); st.relative_change = r.pod<double>();
      p.hstop_stages.push_back(st);
    }
    p.hstop_ke_start = r.pod<double>();
    p.hstop_theta_deg = r.pod<double>();
    p.hstop_done = r.pod<bool>();
  }
  if (version >= 3) p.scene_tag = r.str();
  if (version >= 4) {
    p.average_start_step = r.pod<std::uint64_t>();
    p.average_last_sample_step = r.pod<std::uint64_t>();
    p.observer_state = r.str();
    p.release_ke_max = r.pod<double>();
  }
  if (!r.at_end() || p.sample_t.size() != p.sample_ke.size())
    throw std::runtime_error("checkpoint " + path + ": the protocol state is malformed");
  return p;
}

}  // namespace basalt::dem::detail
