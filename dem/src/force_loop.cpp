// The force loop (docs/dem-contact-laws.md and docs/dem-force-loop.md): the contacts of a block of particles go
// through five passes over structure-of-arrays batches, one batch per contact kind:
//   1. select the touching candidates of the lists   (contact_select.hpp)
//   2. gather their geometry and relative velocity   (contact_gather.hpp over contact_kinds.hpp)
//   3. the normal law, 4. the tangential law         (contact_law_pass.hpp, .cpp)
//   5. scatter forces and torques onto the particles (contact_scatter.hpp)
// then the per-thread accumulators are reduced and the second half kick applied
// (Engine::reduce_and_kick, integration.cpp). Each pass is a short loop with independent
// iterations, so the processor overlaps the square roots and divisions of several contacts,
// where one long loop body per contact would wait for each in turn. How the passes are compiled
// moves a step by several per cent with GCC 12, so it is fixed, not left to its heuristics:
// pass 1 over a whole block is compiled apart, once per instruction set (contact_select.hpp says
// why), and so is pass 2 of the flow-flow batch (most of the contacts; contact_gather.hpp), while
// pass 2 of the flow-base and wall batches is [[gnu::always_inline]] into the block loop (out of
// line it reloads its pointers from the stack), pass 5 has a function of its own per kind
// (contact_scatter.hpp says why), passes 3 and 4 are compiled apart and shared by the three
// kinds (contact_law_pass.cpp says why), once per instruction set; passes 1, 2 (flow-flow), 3
// and 4 are called through the tables of the engine's levels (dem/src/simd/dispatch.cpp).
#include <omp.h>

#include <algorithm>
#include <array>
#include <sstream>
#include <stdexcept>

#include "basalt/dem/engine.hpp"
#include "contact_gather.hpp"
#include "contact_kinds.hpp"
#include "contact_law_pass.hpp"
#include "contact_scatter.hpp"
#include "contact_select.hpp"

namespace basalt::dem {

namespace {

struct alignas(64) ThreadAccum {
  // [0..3] ff: normal damping, tangential damping, sliding, stiffness work; [4..7] the same
  // for flow-base and wall contacts; [8] work of base forces on the flow
  double e[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  double max_overlap[3] = {0, 0, 0};  // largest overlap / (min radius x overlap_bound), per kind
  double max_approach = 0;  // largest normal approach speed -v_n over the contacts
  double contacts_s = 0, wait_s = 0, reduce_s = 0;  // this evaluation's phases on this thread
};

/// Passes 3-5 for one kind's batch, the laws at the engine's level (RunSpec::simd). e: the kind's energy channels (ThreadAccum::e or e + 4);
/// e[4] is the work of base forces on the flow, accumulated by the one-sided kinds.
template <bool Friction, bool Energy, bool Record, class Kind>
[[gnu::always_inline]] inline void evaluate_contacts(const contact::LawKernels& laws,
                                                     ContactBatch& b, std::uint32_t nc,
                                                     const PairParams& p, TangentialHistory* H,
                                                     double dt, double* e, const contact::ScatterTarget& F,
                                                     std::vector<ContactRecord>& rec) {
  const LawSums sums = laws.fn[Friction][Energy][Energy && !Kind::two_sided](
      p, contact::law_columns(b), nc, H, dt);
  const bool tangential = Friction && p.mu > 0.0;
  if constexpr (Energy) {
    if (tangential) {
      e[1] += sums.tangential.damping;
      e[2] += sums.tangential.sliding;
      e[3] += sums.tangential.stiffness;
    }
    e[0] += sums.normal_damping;
    if (!Kind::two_sided) e[4] += sums.power * dt;
  }
  contact::scatter<Friction, Record, Kind>(b, nc, tangential, F, rec);
}

}  // namespace

template <bool Friction, bool Energy, bool Record>
void Engine::force_loop(bool kick) {
  using namespace contact;
  const std::size_t N = size();
  const int T = threads_eff_;
  // a re-evaluation (forces_valid_ false) advances no spring and accumulates no energy
  const double dt_hist = forces_valid_ ? run_.dt : 0.0;
  const std::size_t n_acc = (T > 1 ? static_cast<std::size_t>(T) + 1 : 1) * N;
  if (facc_.size() != n_acc) {
    facc_.resize(n_acc);
    facc_primed_ = false;
  }
  if (!ghosts_valid_ || ghosts_.size() != static_cast<std::size_t>(T)) assign_ghosts();
  const bool primed = facc_primed_;
  ThreadAccum acc[64];
  // Locals, not members: stores through the double* accumulators could alias members, which
  // would force reloads in the inner loops.
  const ImageShifts shift = image_shifts(L_, W_);
  const PairParams pff = pair_[0], pfb = pair_[1], pw = pair_[2];
  const bool wall = flat_wall_;
  const contact::LawKernels& laws = contact::law_kernels(simd_);
  const SelectFn select = select_kernels(select_simd_).fn[Friction];
  const GatherFn gather_ff = select_kernels(select_simd_).gather_ff[Friction];

#pragma omp parallel num_threads(T) if (T > 1)
  {
    const int t = omp_get_thread_num();
    const std::uint32_t own_begin = thread_begin_[static_cast<std::size_t>(t)];
    const std::uint32_t own_end = thread_begin_[static_cast<std::size_t>(t) + 1];
    ForceAccumulator* const own = facc_.data();
    ForceAccumulator* const ghosts = T > 1 ? facc_.data() + static_cast<std::size_t>(t + 1) * N : own;
    const contact::ScatterTarget F{own, ghosts, own_begin, own_end - own_begin};
    // Each particle's own accumulator starts at its weight, the ghosts at zero; the reduction at
    // the end of the previous evaluation already left them so (facc_primed_), unless gravity,
    // the particles or their order changed since. A barrier follows: a thread's ghosts are
    // read by the owners.
    if (!primed) {
      for (std::size_t i = own_begin; i < own_end; ++i)
        own[i] = ForceAccumulator{{mass_[i] * g_[0], mass_[i] * g_[1], mass_[i] * g_[2]}, {0, 0, 0}, {0, 0}};
      if (T > 1) {
        std::fill(ghosts, ghosts + N, ForceAccumulator{});
#pragma omp barrier
      }
    }
    ThreadAccum a;  // thread-local (register-friendly); copied to acc[t] after the loop
    std::vector<ContactRecord>& rec = thread_contacts_[static_cast<std::size_t>(t)];
    if constexpr (Record) rec.clear();
    const PackedParticle* P = jdata_.data();
    const FlowFlowContacts ff{P, ff_start_.data(), ff_j_.data(), ff_img_.data(), &shift,
                              overlap_bound_[0], ff_owner_.data()};
    const FlowBaseContacts fb{fb_start_.data(), fb_j_.data(), fb_img_.data(), &shift,
                              base_.x.data(), base_.y.data(), base_.z.data(),
                              base_.x.empty() ? 0.0 : base_.radius, overlap_bound_[1], P,
                              fb_owner_.data()};
    const FlatWallContacts wl{wall_z_, overlap_bound_[2], P};
    const ContactState sff{ff_touch_.data(), Friction ? ff_hist_.data() : nullptr};
    const ContactState sfb{fb_touch_.data(), Friction ? fb_hist_.data() : nullptr};
    const ContactState swl{wall_touch_.data(), Friction ? wall_hist_.data() : nullptr};
    ContactBatches& tb = touch_[static_cast<std::size_t>(t)];
    const SelectionPass pass1{P, ff, fb, wl, wall, selection_of(tb.ff), selection_of(tb.fb),
                              selection_of(tb.wall), sff, sfb, swl};
    const double t_contacts = omp_get_wtime();
    for (std::uint32_t i = own_begin; i < own_end;) {
      // pass 1 over a block of particles: as many as the batches hold
      SelectedCounts n;
      i = select(pass1, i, own_end, n);
      const std::uint32_t nff = n.ff, nfb = n.fb, nwl = n.wall;
      // pass 2
      gather_ff(ff, tb.ff, nff, a.max_approach, a.max_overlap[0]);
      gather<Friction>(fb, P, tb.fb, nfb, a.max_approach, a.max_overlap[1]);
      gather<Friction>(wl, P, tb.wall, nwl, a.max_approach, a.max_overlap[2]);
      // passes 3-5
      evaluate_contacts<Friction, Energy, Record, FlowFlowContacts>(laws, tb.ff, nff, pff, sff.history,
                                                                    dt_hist, a.e, F, rec);
      evaluate_contacts<Friction, Energy, Record, FlowBaseContacts>(laws, tb.fb, nfb, pfb, sfb.history,
                                                                    dt_hist, a.e + 4, F, rec);
      evaluate_contacts<Friction, Energy, Record, FlatWallContacts>(laws, tb.wall, nwl, pw, swl.history,
                                                                    dt_hist, a.e + 4, F, rec);
    }
    const double t_wait = omp_get_wtime();
    a.contacts_s = t_wait - t_contacts;
    // the j-contributions of every thread must be in before the reduction
    if (T > 1) {
#pragma omp barrier
    }
    const double t_reduce = omp_get_wtime();
    a.wait_s = t_reduce - t_wait;
    reduce_and_kick<Friction>(t, kick);
    a.reduce_s = omp_get_wtime() - t_reduce;
    acc[t] = a;
  }
  facc_primed_ = true;
  double max_overlap[3] = {0, 0, 0};
  for (int t = 0; t < T; ++t) {
    for (int k = 0; k < 3; ++k) max_overlap[k] = std::max(max_overlap[k], acc[t].max_overlap[k]);
    perf_.max_approach_speed = std::max(perf_.max_approach_speed, acc[t].max_approach);
    if (kick && t < PerformanceCounters::kTimedThreads) {  // (a re-evaluation is the drift's)
      perf_.contacts_s[t] += acc[t].contacts_s;
      perf_.wait_s[t] += acc[t].wait_s;
      perf_.reduce_s[t] += acc[t].reduce_s;
    }
    if constexpr (Energy) {
      ledger_.normal_damping_ff += acc[t].e[0];
      ledger_.tangential_damping_ff += acc[t].e[1];
      ledger_.sliding_ff += acc[t].e[2];
      ledger_.tangential_stiffness_work += acc[t].e[3] + acc[t].e[7];
      ledger_.normal_damping_fb += acc[t].e[4];
      ledger_.tangential_damping_fb += acc[t].e[5];
      ledger_.sliding_fb += acc[t].e[6];
      ledger_.base_work_on_flow += acc[t].e[8];
    }
  }
  if constexpr (Record) {
    contacts_.clear();
    for (auto& r : thread_contacts_) contacts_.insert(contacts_.end(), r.begin(), r.end());
  }
  for (int k = 0; k < 3; ++k)
    if (max_overlap[k] > 1.0) fail_overlap(k, max_overlap[k]);
}

void Engine::fail_overlap(int k, double max_overlap) {
  static const char* const kind[3] = {"flow-flow", "flow-base", "flow-wall"};
  std::ostringstream why;
  why << "overlap of " << max_overlap * overlap_bound_[k] << " x the smaller radius in a "
      << kind[k] << " contact exceeds the bound " << overlap_bound_[k] << " (the larger of "
      << "max_overlap_fraction = " << run_.max_overlap_fraction << " and " << kOverlapLoadMargin
      << " x the Hertz overlap of a head-on impact at max_impact_speed = " << run_.max_impact_speed
      << " m/s) at t = " << time_ << " s (step " << step_ << "); largest approach speed so far "
      << perf_.max_approach_speed << " m/s: impacts faster than the time-step check assumed, "
      << "or dt too large";
  fail(why.str());
}

void Engine::compute_forces(bool kick) {
  if (!images_valid_ || ff_img_.size() != ff_j_.size() || fb_img_.size() != fb_j_.size() ||
      ff_owner_.size() != ff_j_.size() || fb_owner_.size() != fb_j_.size() ||
      wall_touch_.size() != size())
    assign_images();
  const bool fr = any_friction_, en = run_.track_energy && forces_valid_, rc = record_contacts_;
  if (fr) {
    if (en) { rc ? force_loop<true, true, true>(kick) : force_loop<true, true, false>(kick); }
    else { rc ? force_loop<true, false, true>(kick) : force_loop<true, false, false>(kick); }
  } else {
    if (en) { rc ? force_loop<false, true, true>(kick) : force_loop<false, true, false>(kick); }
    else { rc ? force_loop<false, false, true>(kick) : force_loop<false, false, false>(kick); }
  }
  if (!rc) contacts_.clear();
  record_contacts_ = false;
}

void Engine::size_touch_buffers() {
  // Blocks of particles are cut so that a block's list entries fit; one particle's list must
  // fit whole, hence at least the longest list.
  const std::array<std::uint32_t, 3> cap = contact::block_capacities(ff_start_, fb_start_);
  touch_.resize(static_cast<std::size_t>(std::max(run_.threads, threads_eff_)));
  for (auto& b : touch_) {
    if (b.ff.cap < cap[0]) b.ff.reserve(cap[0]);
    if (b.fb.cap < cap[1]) b.fb.reserve(cap[1]);
    if (b.wall.cap < cap[2]) b.wall.reserve(cap[2]);
  }
}

void Engine::refresh_jdata() {
  size_touch_buffers();
  facc_primed_ = false;  // (particles reordered, added, removed or loaded)
  const std::size_t N = size();
  layers_valid_ = false;  // (after load_checkpoint: z_ref_ may be another state's)
  images_valid_ = false;
  // outside a step the predicted velocity is the velocity (a re-evaluation, or a state just
  // loaded, whose next step recomputes both)
  jdata_.resize(N);
  for (std::size_t i = 0; i < N; ++i)
    jdata_[i] = PackedParticle{x_[i], y_[i], z_[i], radius_[i], vx_[i], vy_[i], vz_[i], mass_[i],
                               vx_[i], vy_[i], vz_[i], 0.0, wx_[i], wy_[i], wz_[i], 0.0};
}

DistanceTestInput Engine::distance_test_input() const {
  if (!lists_valid_ || !images_valid_ || jdata_.size() != size() || ff_img_.size() != ff_j_.size() ||
      fb_img_.size() != fb_j_.size() || ff_start_.size() != size() + 1 || fb_start_.size() != size() + 1)
    throw std::logic_error("distance_test_input: no lists yet (step the engine first)");
  DistanceTestInput in;
  in.particles = jdata_;
  in.ff_start = ff_start_;
  in.ff_partner = ff_j_;
  in.ff_image = ff_img_;
  in.fb_start = fb_start_;
  in.fb_partner = fb_j_;
  in.fb_image = fb_img_;
  in.base_x = base_.x;
  in.base_y = base_.y;
  in.base_z = base_.z;
  in.base_radius = base_.x.empty() ? 0.0 : base_.radius;
  in.flat_wall = flat_wall_;
  in.wall_z = wall_z_;
  in.L = L_;
  in.W = W_;
  return in;
}

}  // namespace basalt::dem
