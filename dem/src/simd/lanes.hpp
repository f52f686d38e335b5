#pragma once
// Lanes<V> (contact_law_pass.hpp) for xsimd batches of doubles: one contact (one list entry) per
// lane. Included only by the vector translation units (law_kernels.cpp, select_kernels.cpp);
// everything here is a template on the batch type, hence specific to one instruction set.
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

  // The distance test (contact_kinds.hpp, lanes_touch). A Row holds the four components
  // (x, y, z, r) of one entry: one batch of four lanes (AVX2), or two of two, (x, y) and (z, r)
  // (SSE2); the separations of `width` entries are computed row by row and transposed into one
  // batch per component, lane l the entry of row l. Four components: widths 2 and 4 only
  // (select_kernels.cpp).
  struct Row {
    static_assert(width == 2 || width == 4, "rows of four doubles in one or two batches");
    V a[4 / width];
    friend Row operator-(const Row& p, const Row& q) {
      Row d;
      for (std::uint32_t h = 0; h < 4 / width; ++h) d.a[h] = p.a[h] - q.a[h];
      return d;
    }
    friend Row operator+(const Row& p, const Row& q) {
      Row d;
      for (std::uint32_t h = 0; h < 4 / width; ++h) d.a[h] = p.a[h] + q.a[h];
      return d;
    }
  };
  /// The row at p: four doubles, p aligned to the batch.
  static Row row(const double* p) {
    Row w;
    for (std::uint32_t h = 0; h < 4 / width; ++h) w.a[h] = V::load_aligned(p + width * h);
    return w;
  }
  /// The row (x, y, z, r), built in registers (through memory, the wide load would wait for
  /// the four narrow stores).
  static Row row(double x, double y, double z, double r) {
    Row w;
    if constexpr (width == 2) {
      w.a[0] = xsimd::zip_lo(V(x), V(y));
      w.a[1] = xsimd::zip_lo(V(z), V(r));
    } else {  // (x y | x y) and (z r | z r): the low half of the one, the high of the other
      using Low = xsimd::batch_bool_constant<V, true, true, false, false>;
      w.a[0] = xsimd::select(Low(), xsimd::zip_lo(V(x), V(y)), xsimd::zip_lo(V(z), V(r)));
    }
    return w;
  }
  /// The row with its last component's sign changed.
  static Row negate_last(const Row& w) {
    alignas(A::alignment()) static constexpr double sign[4] = {0.0, 0.0, 0.0, -0.0};
    Row v = w;
    v.a[4 / width - 1] = xsimd::bitwise_xor(w.a[4 / width - 1], V::load_aligned(sign + 4 - width));
    return v;
  }
  /// Lane l of x, y, z, r: the components of t[l].
  static void columns(const Row t[width], V& x, V& y, V& z, V& r) {
    if constexpr (width == 2) {  // (x0, y0), (x1, y1) -> (x0, x1), (y0, y1); the same for (z, r)
      x = xsimd::zip_lo(t[0].a[0], t[1].a[0]);
      y = xsimd::zip_hi(t[0].a[0], t[1].a[0]);
      z = xsimd::zip_lo(t[0].a[1], t[1].a[1]);
      r = xsimd::zip_hi(t[0].a[1], t[1].a[1]);
    } else {
      // xsimd's zips interleave within each half (128 bits): (x0 x1 | z0 z1), (y0 y1 | r0 r1)
      // from rows 0 and 1, the same from rows 2 and 3 with their halves swapped, (z2 z3 | x2 x3)
      // and (r2 r3 | y2 y3); a lane select takes x and y whole, z and r with their halves
      // swapped back.
      using U = xsimd::batch<std::uint64_t, A>;
      using Swap = xsimd::batch_constant<U, 2, 3, 0, 1>;
      using Low = xsimd::batch_bool_constant<V, true, true, false, false>;
      const V xz01 = xsimd::zip_lo(t[0].a[0], t[1].a[0]), yr01 = xsimd::zip_hi(t[0].a[0], t[1].a[0]);
      const V zx23 = xsimd::swizzle(xsimd::zip_lo(t[2].a[0], t[3].a[0]), Swap());
      const V ry23 = xsimd::swizzle(xsimd::zip_hi(t[2].a[0], t[3].a[0]), Swap());
      x = xsimd::select(Low(), xz01, zx23);
      y = xsimd::select(Low(), yr01, ry23);
      z = xsimd::swizzle(xsimd::select(Low(), zx23, xz01), Swap());
      r = xsimd::swizzle(xsimd::select(Low(), ry23, yr01), Swap());
    }
  }
  /// The inverse of columns: lane l of x, y, z, r as the row of four doubles at row[l] (aligned
  /// to 32 bytes).
  static void store_rows(const V& x, const V& y, const V& z, const V& r, double* const row[width]) {
    if constexpr (width == 2) {  // (x0, x1), (y0, y1) -> (x0, y0), (x1, y1); the same for (z, r)
      xsimd::zip_lo(x, y).store_aligned(row[0]);
      xsimd::zip_lo(z, r).store_aligned(row[0] + 2);
      xsimd::zip_hi(x, y).store_aligned(row[1]);
      xsimd::zip_hi(z, r).store_aligned(row[1] + 2);
    } else {  // a 4 x 4 transposition is its own inverse
      Row t[width];
      t[0].a[0] = x; t[1].a[0] = y; t[2].a[0] = z; t[3].a[0] = r;
      V p[width];
      columns(t, p[0], p[1], p[2], p[3]);
      for (std::uint32_t l = 0; l < width; ++l) p[l].store_aligned(row[l]);
    }
  }
  /// Lane l's mask as 0 or 1 in flag[l].
  static void flags(const xsimd::batch_bool<double, A>& mask, std::uint64_t flag[width]) {
    using U = xsimd::batch<std::uint64_t, A>;
    (xsimd::bitwise_cast<U>(xsimd::bitwise_cast(mask)) >> 63).store_unaligned(flag);
  }
};

}  // namespace basalt::dem::contact
