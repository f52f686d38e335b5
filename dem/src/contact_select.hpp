#pragma once
// Pass 1 of the force loop (docs/dem-force-loop.md, "Vector contact laws"): the distance test of every
// candidate in a block of particles' lists, which writes the touching ones to the batches. The
// scalar level (contact_select.cpp) tests particle by particle, entry by entry; a vector level
// (an xsimd batch V, compiled per instruction set in dem/src/simd/select_kernels.cpp, where the
// avx512 level is given AVX2's) tests runs of consecutive list entries, one per lane, with each
// entry's particle from the engine's owner arrays (Engine::ff_owner_). The force loop calls the
// kernel of the exact passes' level (Engine::exact_level, the laws' unless a test sets it apart)
// through select_kernels().
//
// Every level selects what the scalar level selects, in the same order: a lane computes the
// scalar test's operations in the same order (contact_kinds.hpp, lanes_touch), and the
// translation units of this pass are compiled without contraction of a * b + c
// (-ffp-contract=off, dem/CMakeLists.txt), so a lane's |d|^2 is rounded as the scalar one is at
// every level and in every build; the outcomes are then compacted in list order, and a block
// ends where the scalar one ends (select_block). The batches, hence the forces and the
// trajectory, are bitwise those of the scalar test.
//
// What a vector translation unit compiles of this header is a template on V or
// [[gnu::always_inline]] (contact_kinds.hpp says why).
#include <array>
#include <cstdint>
#include <span>
#include <type_traits>

#include "basalt/dem/contact_law.hpp"
#include "basalt/dem/force_buffers.hpp"
#include "basalt/dem/simd.hpp"
#include "contact_gather.hpp"
#include "contact_kinds.hpp"

namespace basalt::dem::contact {

/// Per list entry of one kind: whether it touched at the last evaluation, and its history.
struct ContactState {
  std::uint8_t* touched;
  TangentialHistory* history;
};

/// Where pass 1 writes one kind's candidates: the batch's particle and entry columns, fixed for
/// a force evaluation, and the vector levels' scratch (ContactBatch::touch).
struct Selection {
  std::uint32_t* i;
  std::uint32_t* k;
  std::uint32_t cap;
  std::uint64_t* touch;
  /// Whether the candidates fit behind the `n` already selected.
  [[gnu::always_inline]] bool fits(std::uint32_t n, Candidates c) const { return n + c.count() <= cap; }
};
inline Selection selection_of(ContactBatch& b) {
  return {b.i.data(), b.k.data(), static_cast<std::uint32_t>(b.cap), b.touch.data()};
}

/// Pass 1's inputs for one thread: the particles, the three kinds' lists, where their touching
/// entries go, their touch flags and histories.
struct SelectionPass {
  const PackedParticle* P;
  FlowFlowContacts ff;
  FlowBaseContacts fb;
  FlatWallContacts wl;
  bool wall;  ///< the scene has the flat wall
  Selection off, ofb, owl;
  ContactState sff, sfb, swl;
};

/// The touching contacts of a block, per kind.
struct SelectedCounts {
  std::uint32_t ff = 0, fb = 0, wall = 0;
};

/// Entry k touched (1) or not (0) now: its flag, and a contact that opened loses its history
/// (rare: one predictable branch, and the flag byte instead of the 32-byte record).
[[gnu::always_inline]] inline void update_state(ContactState state, std::uint32_t k, unsigned touch) {
  const unsigned was = state.touched[k];
  state.touched[k] = static_cast<std::uint8_t>(touch);
  if (was > touch) state.history[k] = TangentialHistory{};
}

/// Pass 1 for particle i at the scalar level: every candidate is written behind the `n` already
/// selected and the count advances over those that touch, without a branch on the outcome
/// (about a third of the flow-flow entries touch). A contact that opened loses its history.
/// Returns the new count.
template <bool Friction, class Kind>
[[gnu::always_inline]] inline std::uint32_t select_touching(const Kind& kind, Candidates range,
                                                            std::uint32_t i, Centre c,
                                                            std::uint32_t* __restrict CI,
                                                            std::uint32_t* __restrict CK,
                                                            std::uint32_t n, ContactState state) {
  for (std::uint32_t k = range.begin; k < range.end; ++k) {
    const bool touch = kind.touches(c, k);
    CI[n] = i;
    CK[n] = k;
    n += touch ? 1u : 0u;
    if constexpr (Friction) update_state(state, k, touch);
  }
  return n;
}

/// Pass 1 on a batch V for the entries [k0, k1) of one kind (consecutive particles' candidates,
/// at most the batch's capacity): first the distance test, `width` entries at a time (the last
/// few one by one), into the scratch; then the touching ones are written behind the `n` already
/// selected, in list order (the compaction of the lanes), and the flags and histories updated as
/// select_touching does. Returns the new count.
template <class V, bool Friction, class Kind>
[[gnu::always_inline]] inline std::uint32_t select_entries(const Kind& kind, std::uint32_t k0,
                                                           std::uint32_t k1, const Selection& sel,
                                                           std::uint32_t n, ContactState state) {
  using L = Lanes<V>;
  std::uint64_t* __restrict const T = sel.touch;
  std::uint32_t* __restrict const CI = sel.i;
  std::uint32_t* __restrict const CK = sel.k;
  std::uint32_t k = k0;
  for (; k1 - k >= L::width; k += L::width) L::flags(kind.template touches<V>(k), T + (k - k0));
  for (; k < k1; ++k) T[k - k0] = kind.touches(centre_of(kind.P[kind.owner_of(k)]), k);
  for (k = k0; k < k1; ++k) {
    const std::uint32_t touch = static_cast<std::uint32_t>(T[k - k0]);
    CI[n] = kind.owner_of(k);
    CK[n] = k;
    n += touch;
    if constexpr (Friction) update_state(state, k, touch);
  }
  return n;
}

/// Pass 1 over a block of particles from i (before i_end): as many as the batches hold (a
/// particle's candidates go into one block whole; the wall's one slot is kept free also in a
/// scene without a wall). Returns the particle the block ends before; n: what it selected.
///
/// The scalar level tests particle by particle. A vector level cuts the block into groups of
/// particles that fit even if every candidate touched, and tests a group's candidates kind by
/// kind as one run of list entries (select_entries): every particle of a group fits behind what
/// its predecessors selected, and a particle that does not fit behind what the groups before it
/// selected ends the block, where the scalar level ends it.
template <class V, bool Friction>
std::uint32_t select_block(const SelectionPass& s, std::uint32_t i, std::uint32_t i_end,
                           SelectedCounts& n) {
  // locals: the stores through the batches and flags cannot alias them
  const PackedParticle* const P = s.P;
  const FlowFlowContacts ff = s.ff;
  const FlowBaseContacts fb = s.fb;
  const FlatWallContacts wl = s.wl;
  const bool wall = s.wall;
  const Selection off = s.off, ofb = s.ofb, owl = s.owl;
  const ContactState sff = s.sff, sfb = s.sfb, swl = s.swl;
  std::uint32_t nff = 0, nfb = 0, nwl = 0;
  if constexpr (std::is_same_v<V, double>) {
    for (; i < i_end; ++i) {
      const Candidates cff = ff.candidates(i), cfb = fb.candidates(i), cwl = wl.candidates(i);
      if (!off.fits(nff, cff) || !ofb.fits(nfb, cfb) || !owl.fits(nwl, cwl)) break;
      const Centre c = centre_of(P[i]);
      nff = select_touching<Friction>(ff, cff, i, c, off.i, off.k, nff, sff);
      nfb = select_touching<Friction>(fb, cfb, i, c, ofb.i, ofb.k, nfb, sfb);
      if (wall) nwl = select_touching<Friction>(wl, cwl, i, c, owl.i, owl.k, nwl, swl);
    }
  } else {
    while (i < i_end) {
      std::uint32_t g = i, wff = nff, wfb = nfb, wwl = nwl;  // the counts if all touched
      for (; g < i_end; ++g) {
        const Candidates cff = ff.candidates(g), cfb = fb.candidates(g), cwl = wl.candidates(g);
        if (!off.fits(wff, cff) || !ofb.fits(wfb, cfb) || !owl.fits(wwl, cwl)) break;
        wff += cff.count();
        wfb += cfb.count();
        if (wall) wwl += cwl.count();
      }
      if (g == i) break;
      nff = select_entries<V, Friction>(ff, ff.start[i], ff.start[g], off, nff, sff);
      nfb = select_entries<V, Friction>(fb, fb.start[i], fb.start[g], ofb, nfb, sfb);
      if (wall) nwl = select_entries<V, Friction>(wl, i, g, owl, nwl, swl);
      i = g;
    }
  }
  n.ff = nff;
  n.fb = nfb;
  n.wall = nwl;
  return i;
}

/// One level's instances of select_block and of the flow-flow gather (pass 2, contact_gather.hpp,
/// compiled with pass 1 and like it without contraction), by [Friction].
using SelectFn = std::uint32_t (*)(const SelectionPass&, std::uint32_t, std::uint32_t,
                                   SelectedCounts&);
using GatherFn = void (*)(const FlowFlowContacts&, ContactBatch&, std::uint32_t, double&, double&);
struct SelectKernels {
  SelectFn fn[2];
  GatherFn gather_ff[2];
};

template <class V>
constexpr SelectKernels make_select_kernels() {
  return {{&select_block<V, false>, &select_block<V, true>},
          {&gather_flow_flow<V, false>, &gather_flow_flow<V, true>}};
}

/// The kernels of one level, defined in its own translation unit (scalar: contact_select.cpp;
/// the others: dem/src/simd/select_kernels.cpp compiled once per instruction set).
template <SimdLevel L>
const SelectKernels& level_select_kernels();
template <> const SelectKernels& level_select_kernels<SimdLevel::scalar>();
template <> const SelectKernels& level_select_kernels<SimdLevel::sse2>();
template <> const SelectKernels& level_select_kernels<SimdLevel::avx2>();  // (avx512 runs avx2's)

/// The kernels of a resolved level (not automatic; dem/src/simd/dispatch.cpp).
const SelectKernels& select_kernels(SimdLevel level);

/// The most candidates of one particle in a list (start: its entries by particle).
std::uint32_t longest_list(std::span<const std::uint32_t> start);
/// The batch capacities of the force loop's blocks, by kind (Engine::size_touch_buffers): 256
/// flow-flow entries, a quarter of that for the other kinds, and at least the longest list of
/// each kind (start: a list's entries by particle, as Engine::ff_start_).
std::array<std::uint32_t, 3> block_capacities(std::span<const std::uint32_t> ff_start,
                                              std::span<const std::uint32_t> fb_start);

}  // namespace basalt::dem::contact
