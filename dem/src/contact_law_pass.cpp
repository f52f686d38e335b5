// Passes 3 and 4 of the force loop, compiled apart from it: in a translation unit this small
// GCC inlines the per-contact laws into the passes by its own heuristics. In force_loop.cpp,
// grown by the passes it forces inline, GCC 12 may leave them out of line (a step is then 12 %
// slower), and forced inline there they are partly vectorised at a loss (3 %).
#include "contact_law_pass.hpp"

namespace basalt::dem::contact {

template <bool Friction, bool Energy, bool Power>
LawSums contact_law_passes(const PairParams& p, ContactBatch& b, std::uint32_t nc,
                           TangentialHistory* H, double dt) {
  const PairParams pl = p;  // a local: the history stores cannot alias it, no reload per contact
  const NormalPassSums normal = normal_law_pass<Energy, Power>(pl, b, nc, dt);
  LawSums sums;
  sums.normal_damping = normal.damping;
  double power = normal.power;
  if constexpr (Friction) {
    if (pl.mu > 0.0) sums.tangential = tangential_law_pass<Energy, Power>(pl, b, nc, H, dt, power);
  }
  sums.power = power;
  return sums;
}

// the instances the force loop uses: Power only with Energy
template LawSums contact_law_passes<false, false, false>(const PairParams&, ContactBatch&,
                                                         std::uint32_t, TangentialHistory*, double);
template LawSums contact_law_passes<false, true, false>(const PairParams&, ContactBatch&,
                                                        std::uint32_t, TangentialHistory*, double);
template LawSums contact_law_passes<false, true, true>(const PairParams&, ContactBatch&,
                                                       std::uint32_t, TangentialHistory*, double);
template LawSums contact_law_passes<true, false, false>(const PairParams&, ContactBatch&,
                                                        std::uint32_t, TangentialHistory*, double);
template LawSums contact_law_passes<true, true, false>(const PairParams&, ContactBatch&,
                                                       std::uint32_t, TangentialHistory*, double);
template LawSums contact_law_passes<true, true, true>(const PairParams&, ContactBatch&,
                                                      std::uint32_t, TangentialHistory*, double);

}  // namespace basalt::dem::contact
