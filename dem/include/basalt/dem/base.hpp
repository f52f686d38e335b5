#pragma once
// Bases of the chute (paper section 2.2): the fixed base particles and their roughness R_a.
#include <cstdint>
#include <string>
#include <vector>

#include "basalt/dem/params.hpp"
#include "basalt/geometry/base_geometry.hpp"

namespace basalt::dem {

/// Fixed base spheres, all of diameter d_b, centred at z = -d_b/2 (z = 0 is the apparent bottom).
struct BaseLayer {
  std::vector<double> x, y, z;
  double radius = 0;  ///< d_b / 2
  std::size_t size() const { return x.size(); }
};

/// A periodic triangular lattice fitted to the box. The spacing (1+eps) d_b is kept exactly
/// (so R_a is exact) and the box is adjusted: L = n_x a, W = n_y a sqrt(3)/2 with n_y even.
struct LatticeFit {
  BaseLayer layer;
  double L = 0, W = 0;      ///< adjusted box [m]
  int n_x = 0, n_y = 0;     ///< lattice columns and rows
  double spacing = 0;       ///< (1+eps) d_b [m]
};
LatticeFit make_lattice_base(double d_b, double epsilon, double L, double W);
/// The same in a box of exactly the width W (a second stretch beside a first lattice): the
/// spacing is the one nearest (1+eps) d_b whose rows (an even number) fill W exactly, so its
/// R_a is close to, not exactly, the one of epsilon; the length is adjusted as above.
LatticeFit make_lattice_base_of_width(double d_b, double epsilon, double L, double W);

/// Random sequential addition stays practical up to this coverage (it jams at 0.547).
inline constexpr double kRandomSequentialMaxCoverage = 0.5;
/// The densest random base made: the overlap relaxation converges quickly well below random
/// jamming of disks (about 0.84).
inline constexpr double kRandomBaseMaxCoverage = 0.7;

/// Non-overlapping spheres of diameter d_b at random positions covering the areal fraction
/// N pi d_b^2 / (4 L W): random sequential addition up to kRandomSequentialMaxCoverage, an
/// overlap relaxation of uniformly placed spheres above it (up to kRandomBaseMaxCoverage;
/// refused beyond).
BaseLayer make_random_base(double d_b, double areal_fraction, double L, double W,
                           std::uint64_t seed);

/// epsilon from R_a and r: eps = (1+r) sqrt(3 R_a / 4) - 1. Throws for R_a > 1 (void
/// filling), R_a <= 0 or a negative epsilon (base spheres would overlap).
double lattice_spacing_for_roughness(double R_a, double size_ratio);

/// R_a of a perfect lattice, (4/3)((1+eps)/(1+r))^2 (paper eq. 2.1).
using geometry::lattice_roughness;

/// The largest flow-sphere diameter that passes a triangular hole of a lattice of base spheres of
/// diameter d_b at spacing (1 + epsilon) d_b: a sphere of radius a passes when a + d_b/2 <=
/// (1 + epsilon) d_b / sqrt(3), the hole's in-plane circumradius; 1 % of allowance on that radius
/// covers the contact overlap. R_a = 1 (eq. 2.1) is exactly where this diameter reaches d for
/// r = d/d_b without the allowance; a size spread lets the smallest spheres through earlier.
inline double lattice_hole_passage_diameter(double d_b, double epsilon) {
  return 2.0 * (1.01 * (1.0 + epsilon) * d_b / 1.7320508075688772 - 0.5 * d_b);
}

struct RoughnessStats {
  double mean = 0;          ///< mean of R_a^i = A_i / A_m
  double stddev = 0;        ///< population standard deviation of R_a^i
  std::size_t triangles = 0;
  std::string method;       ///< "periodic_delaunay" (CGAL P2T2 on a square tiling) or
                            ///< "delaunay_3x3_images" (CGAL DT2 on periodic images)
};

enum class RoughnessMethod : std::uint8_t {
  automatic,   ///< periodic when the box tiles a square, else images_3x3
  periodic,    ///< CGAL Periodic_2_Delaunay_triangulation_2 on the box tiled to a square
  images_3x3,  ///< CGAL Delaunay_triangulation_2 of 3x3 periodic images, triangles by centroid
};

/// R_a of any base from the periodic Delaunay triangulation of the centres (x, y), with
/// A_m = (3 sqrt3 / 16) (1+r)^2 d_b^2, r = d / d_b. Implemented with CGAL (roughness_cgal.cpp).
RoughnessStats measure_roughness(const BaseLayer& base, double L, double W, double d_flow,
                                 RoughnessMethod method = RoughnessMethod::automatic);

/// The base of a chute as the Simulation builds it (paper section 2.2): the box is the flow's
/// L x W, adjusted to a lattice's period; a random base (from seed) and the two-stretch
/// lattice stand on a floor at z = -d_b that holds what passes their gaps. Throws
/// std::invalid_argument, naming the key, for a base that cannot be built.
struct ChuteBase {
  BaseLayer layer;
  double L = 0, W = 0;          ///< the box [m]
  bool flat = false;            ///< a flat wall (the plane itself, or the floor beneath)
  double wall_z = 0;            ///< its height [m]
  double lattice_spacing = 0;   ///< of the (first) lattice [m]; 0 for other bases
  double second_from = 0;       ///< where a second lattice stretch begins [m]; 0: none
  RoughnessStats roughness;     ///< R_a = 0 for the flat plane; the first stretch's
  RoughnessStats second_roughness;
  std::string report;           ///< one line for run.json and the log
};
ChuteBase build_chute_base(const Material& material, const BaseSpec& base, const FlowSpec& flow,
                           std::uint64_t seed);

}  // namespace basalt::dem
