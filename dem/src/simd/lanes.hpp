#pragma once
// Lanes<V> (contact_law_pass.hpp) for xsimd batches of doubles: one contact per lane. Included
// only by the vector translation units (law_kernels.cpp); everything here is a template on the
// batch type, hence specific to one instruction set.
#include <cstdint>

#include <xsimd/xsimd.hpp>

#include "../contact_law_pass.hpp"

namespace basalt::dem::contact {

template <class A>
struct Lanes<xsimd::batch<double, A>> {
  using V = xsimd::batch<double, A>;
  static constexpr std::uint32_t width = static_cast<std::uint32_t>(V::size);
  static V load(const double* p) { return V::load_unaligned(p); }
  static void store(double* p, const V& v) { v.store_unaligned(p); }
  static double sum(const V& v) { return xsimd::hadd(v); }
  static V seed(double first) {
    alignas(A::alignment()) double a[width] = {};
    a[0] = first;
    return V::load_aligned(a);
  }
  // The records of `lanes` contacts, transposed into one batch per component through the
  // stack; lanes past `lanes` (the tail of a batch) read and write nothing.
  static void load_history(const TangentialHistory* H, const std::uint32_t* k,
                           std::uint32_t lanes, V xi[3], V& k_t) {
    alignas(A::alignment()) double a[4][width];
    for (std::uint32_t l = 0; l < width; ++l) {
      const bool in = l < lanes;
      const TangentialHistory& h = H[in ? k[l] : k[0]];
      a[0][l] = in ? h.xi[0] : 0.0;
      a[1][l] = in ? h.xi[1] : 0.0;
      a[2][l] = in ? h.xi[2] : 0.0;
      a[3][l] = in ? h.k_t : 0.0;
    }
    for (int c = 0; c < 3; ++c) xi[c] = V::load_aligned(a[c]);
    k_t = V::load_aligned(a[3]);
  }
  static void store_history(TangentialHistory* H, const std::uint32_t* k, std::uint32_t lanes,
                            const V xi[3], const V& k_t) {
    alignas(A::alignment()) double a[4][width];
    for (int c = 0; c < 3; ++c) xi[c].store_aligned(a[c]);
    k_t.store_aligned(a[3]);
    for (std::uint32_t l = 0; l < lanes; ++l) {
      TangentialHistory& h = H[k[l]];
      h.xi[0] = a[0][l];
      h.xi[1] = a[1][l];
      h.xi[2] = a[2][l];
      h.k_t = a[3][l];
    }
  }
};

}  // namespace basalt::dem::contact
