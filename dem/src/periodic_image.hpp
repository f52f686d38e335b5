#pragma once
// The image of a separation along a periodic length nearest zero, for the rheometers' separations
// (dem/src/wall_shear.cpp, dem/src/simple_shear.cpp).

namespace basalt::dem {

/// dv - n L with n = round(dv / L), for |dv| < 2.5 L (positions in [0, L), an offset of the lid or
/// of the Lees-Edwards image up to one box more), found by comparisons instead of a call to round,
/// which took a tenth of a rheometer's run. A separation of exactly half the box may take the other
/// image than round would: such a pair is half a box apart either way, beyond every contact's reach.
inline double nearest_image(double dv, double L) {
  const double h = 0.5 * L;
  const double n = dv > h ? (dv > 3.0 * h ? 2.0 : 1.0) : dv < -h ? (dv < -3.0 * h ? -2.0 : -1.0) : 0.0;
  return dv - L * n;
}

}  // namespace basalt::dem
