// Velocity Verlet (docs/dem-force-loop.md, "Integration and neighbour search"): the first half kick and
// the drift of a step, and, fused into the reduction of the force loop's per-thread
// accumulators, the second half kick.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "basalt/dem/engine.hpp"
#include "engine_internal.hpp"
#include "kick_drift.hpp"

namespace basalt::dem {

void Engine::step() {
  const double wall0 = omp_get_wtime();
  if (!lists_valid_) rebuild_lists();
  if (!forces_valid_) {
    refresh_jdata();
    const bool rec = record_contacts_;
    record_contacts_ = false;
    compute_forces(false);  // a re-evaluation: advances no spring, accumulates no energy
    record_contacts_ = rec;
    forces_valid_ = true;
  }
  const std::size_t N = size();
  const double dt = run_.dt, hdt = 0.5 * dt;
  const int T = threads_eff_;
  const bool rot = any_friction_;
  if (jdata_.size() != N) jdata_.resize(N);
  if (!layers_valid_ || layer_of_.size() != N) assign_layers();
  const int nl = n_layers_;
  layer_box_.assign(static_cast<std::size_t>(T) * 6 * static_cast<std::size_t>(nl),
                    std::numeric_limits<double>::infinity());
  double gw[64] = {0}, md[64] = {0}, bad[64] = {0};
  // first half kick + drift (velocity Verlet), gravity work with the mid-step velocity
  const kick::DriftArrays arrays{x_.data(), y_.data(), z_.data(), vx_.data(), vy_.data(), vz_.data(),
                                 wx_.data(), wy_.data(), wz_.data(), fx_.data(), fy_.data(), fz_.data(),
                                 tx_.data(), ty_.data(), tz_.data(), radius_.data(), mass_.data(),
                                 inv_mass_.data(), inv_inertia_.data(), x_ref_.data(), y_ref_.data(),
                                 z_ref_.data(), layer_of_.data(), jdata_.data()};
  const kick::DriftStep drift{dt, hdt, {g_[0], g_[1], g_[2]}, z_base_reach_};
  const kick::KickDriftFn kick_drift = kick::drift_kernels(select_simd_).kick_drift[rot];
#pragma omp parallel num_threads(T) if (T > 1)
  {
    const int t = omp_get_thread_num();
    double* box = layer_box_.data() + static_cast<std::size_t>(t) * 6 * static_cast<std::size_t>(nl);
    const kick::DriftSums s = kick_drift(arrays, drift, detail::chunk(N, t, T), detail::chunk(N, t + 1, T), box);
    gw[t] = s.work * dt;
    md[t] = s.max_low2;
    bad[t] = s.d2_sum;
  }
  double max_low2 = 0;
  bool finite = true;
  for (int t = 0; t < T; ++t) {
    if (run_.track_energy) ledger_.gravity_work += gw[t];
    max_low2 = std::max(max_low2, md[t]);
    finite = finite && bad[t] == bad[t];
  }
  for (int t = 1; t < T; ++t) {
    const double* b = layer_box_.data() + static_cast<std::size_t>(t) * 6 * static_cast<std::size_t>(nl);
    for (std::size_t q = 0; q < 6 * static_cast<std::size_t>(nl); ++q) layer_box_[q] = std::min(layer_box_[q], b[q]);
  }
  time_ += dt;
  ++step_;
  if (!finite) fail("non-finite position at t = " + std::to_string(time_));
  const double wall_drift = omp_get_wtime();
  // Verlet skin: the lists stay valid while no unlisted pair can have come into contact.
  if (lists_need_rebuild(max_low2)) rebuild_lists();
  const double wall_rebuild = omp_get_wtime();
  compute_forces(true);  // forces at t_{n+1}, then the second half kick
  const double wall_forces = omp_get_wtime();
  ++perf_.steps;
  perf_.particle_steps += N;
  perf_.drift_s += wall_drift - wall0;
  perf_.rebuild_s += wall_rebuild - wall_drift;
  perf_.forces_s += wall_forces - wall_rebuild;
  perf_.wall_time_s += wall_forces - wall0;
  if (step_ % static_cast<std::uint64_t>(run_.check_every) == 0) check_health();
  if (run_.checkpoint_interval > 0 && !run_.checkpoint_path.empty()) {
    const auto every = static_cast<std::uint64_t>(std::max(1.0, std::round(run_.checkpoint_interval / dt)));
    if (step_ % every == 0) save_checkpoint(run_.checkpoint_path);
  }
  if (stop_requested()) {
    std::string msg = "stopped by signal at t = " + std::to_string(time_) + " s";
    if (!run_.checkpoint_path.empty()) {
      save_checkpoint(run_.checkpoint_path);
      msg += "; checkpoint written to " + run_.checkpoint_path;
    }
    throw Interrupted(msg);
  }
}

void Engine::run_steps(std::uint64_t n) {
  for (std::uint64_t s = 0; s < n; ++s) step();
}

template <bool Friction>
void Engine::reduce_and_kick(int t, bool kick) {
  // Runs inside the force loop's parallel region, after its barrier: thread t adds the other
  // threads' ghost contributions to the particles it owns, in thread order (deterministic for a
  // given thread count), zeroing them, then takes its particles' forces, leaves their
  // accumulators primed for the next evaluation and kicks (kick_drift.hpp).
  const std::size_t N = size();
  const int T = threads_eff_;
  const std::uint32_t b = thread_begin_[static_cast<std::size_t>(t)], e = thread_begin_[static_cast<std::size_t>(t) + 1];
  ForceAccumulator* const own = facc_.data();
  for (int q = 0; q < T; ++q) {
    if (q == t) continue;
    ForceAccumulator* const G = facc_.data() + static_cast<std::size_t>(q + 1) * N;
    const std::vector<std::uint32_t>& gq = ghosts_[static_cast<std::size_t>(q)];
    for (auto it = std::lower_bound(gq.begin(), gq.end(), b); it != gq.end() && *it < e; ++it) {
      ForceAccumulator& f = own[*it];
      ForceAccumulator& g = G[*it];
      for (int c = 0; c < 3; ++c) { f.f[c] += g.f[c]; f.t[c] += g.t[c]; }
      g = ForceAccumulator{};
    }
  }
  const kick::KickArrays arrays{own, fx_.data(), fy_.data(), fz_.data(), tx_.data(),
                                ty_.data(), tz_.data(), vx_.data(), vy_.data(), vz_.data(),
                                wx_.data(), wy_.data(), wz_.data(), mass_.data(), inv_mass_.data(),
                                inv_inertia_.data()};
  const kick::DriftStep s{run_.dt, 0.5 * run_.dt, {g_[0], g_[1], g_[2]}, z_base_reach_};
  kick::drift_kernels(select_simd_).reduce_kick[Friction](arrays, s, b, e, kick);
}

template void Engine::reduce_and_kick<true>(int, bool);
template void Engine::reduce_and_kick<false>(int, bool);

}  // namespace basalt::dem
