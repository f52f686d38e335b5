// What the Simulation's protocol files share (simulation.cpp, protocol_state.cpp,
// steady_state.cpp, hstop.cpp): the checkpointed protocol state's encoding and the stepping
// helpers of the sampling loops. Internal to dem/src.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include "basalt/dem/engine.hpp"
#include "basalt/dem/simulation.hpp"

namespace basalt::dem::detail {

inline double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Steps from now to `target` (0 when it is now: a sample owed by a resumed checkpoint).
inline std::uint64_t steps_until(const Engine& e, std::uint64_t target) {
  return target > e.step_count() ? target - e.step_count() : 0;
}

// Whether a sampling loop goes on: time is left before t_end, or the sample due at step
// `next` lies inside the current chunk (a checkpoint written inside that chunk resumes it and
// takes its sample whatever the time, as the uninterrupted run did).
inline bool time_left_or_sample_owed(const Engine& e, double t_end, std::uint64_t next, std::uint64_t chunk) {
  return e.time() < t_end || e.step_count() + chunk > next;
}

// The protocol state in the checkpoint's extension (protocol_state.cpp): encoded, decoded, and
// checked against the engine it is restored into.
std::string encode_protocol(const ProtocolState& p);
ProtocolState decode_protocol(const std::string& bytes, const std::string& path);
void check_protocol(const ProtocolState& p, const Engine& e, const std::string& path);

}  // namespace basalt::dem::detail
