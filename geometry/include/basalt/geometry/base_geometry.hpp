#pragma once
// The geometry of a chute's base and of its grains (paper section 2.2), defined once for the
// DEM, the continuum models and the case check. Header only; no dependency but the standard
// library. Lengths in units of the base spheres' diameter d_b unless named otherwise; r = d/d_b.
#include <cmath>
#include <numbers>

namespace basalt::geometry {

/// R_a of a triangular lattice of base spheres at spacing (1 + epsilon) d_b (paper eq. 2.1):
/// the area of its triangles over A_m, the area a flow sphere of size ratio r can sit in,
/// R_a = (4/3)((1 + epsilon)/(1 + r))^2 = (4/3) sin^2 psi.
inline double lattice_roughness(double epsilon, double size_ratio) {
  const double s = (1.0 + epsilon) / (1.0 + size_ratio);
  return 4.0 / 3.0 * s * s;
}

/// The inverse of eq. 2.1, unchecked: epsilon = (1 + r) sqrt(3 R_a / 4) - 1 (negative where
/// the lattice would need overlapping base spheres).
inline double lattice_spacing(double roughness, double size_ratio) {
  return (1.0 + size_ratio) * std::sqrt(0.75 * roughness) - 1.0;
}

/// The largest spacing with R_a <= 1 (a flow sphere still held by the lattice): (sqrt3/2)(1+r) - 1.
inline double max_lattice_spacing(double size_ratio) {
  return 0.5 * std::numbers::sqrt3 * (1.0 + size_ratio) - 1.0;
}

/// The trapping area A_m / d_b^2 = (3 sqrt3 / 16)(1 + r)^2 of eq. 2.1.
inline double trap_area_over_db2(double size_ratio) {
  return 3.0 * std::numbers::sqrt3 / 16.0 * (1.0 + size_ratio) * (1.0 + size_ratio);
}

/// A random base of n spheres per d_b^2: a periodic Delaunay triangulation of N points has
/// exactly 2N triangles (Euler), so the mean triangle area is A/(2N) and mean R_a = 1/(2 n A_m).
inline double random_roughness(double areal_density, double size_ratio) {
  return 1.0 / (2.0 * areal_density * trap_area_over_db2(size_ratio));
}
inline double random_areal_density(double roughness, double size_ratio) {
  return 1.0 / (2.0 * roughness * trap_area_over_db2(size_ratio));
}

/// The roughness angle psi (radians) of R_a = (4/3) sin^2 psi, R_a in [0, 1].
inline double roughness_angle(double roughness) { return std::asin(std::sqrt(0.75 * roughness)); }

/// Mean volume of a sphere whose diameter is uniform in [(1-s)d, (1+s)d]:
/// E[D^3] = d^3 ((1+s)^4 - (1-s)^4)/(8 s) = d^3 (1 + s^2), times pi/6.
inline double mean_particle_volume(double d, double size_spread) {
  return std::numbers::pi / 6.0 * d * d * d * (1.0 + size_spread * size_spread);
}

}  // namespace basalt::geometry
