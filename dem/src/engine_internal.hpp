#pragma once
// Helpers shared by the engine's translation units (engine.cpp, neighbour_list.cpp,
// force_loop.cpp, integration.cpp).
#include <cstddef>

#include "basalt/dem/contact_law.hpp"

namespace basalt::dem::detail {

/// Thread partition: [chunk(n, t, T), chunk(n, t + 1, T)) is thread t's share of n items.
inline std::size_t chunk(std::size_t n, int t, int T) {
  return n * static_cast<std::size_t>(t) / static_cast<std::size_t>(T);
}

/// The history of a flow-flow contact as seen from the other particle. xi is the displacement
/// of the listing particle relative to its partner (the force on the listing particle is
/// -k_t xi - ...), so a pair listed under its other particle after a rebuild, sort or removal
/// carries -xi.
inline TangentialHistory reversed(const TangentialHistory& h) {
  return TangentialHistory{{-h.xi[0], -h.xi[1], -h.xi[2]}, h.k_t};
}

}  // namespace basalt::dem::detail
