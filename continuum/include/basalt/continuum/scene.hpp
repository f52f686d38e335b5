// What every continuum model needs to know about a scene, in the continuum's own terms
// (the coupling layer maps a case file onto it; continuum/ never reads files).
#pragma once

#include <cmath>
#include <limits>
#include <numbers>

#include "basalt/continuum/closures.hpp"

namespace basalt::continuum {

// What the base is made of: the flat frictional plane, a lattice of spheres, or spheres at random
// on a floor (the chute's bases, dem/include/basalt/dem/base.hpp).
enum class BaseGeometry { flat, lattice, random };

struct ContinuumScene {
  double theta_deg = 25.0;
  // Hold-up M: particle volume per unit base area, in units of d. It fixes the amount of
  // material (the DEM knows it exactly from its particle count); h follows from the model.
  double hold_up = 24.0;
  // The base roughness the models see, effective_roughness() of its R_a^i; 0 is the flat
  // frictional plane. R_a_mean and R_a_spread record what it came from (for a report).
  double R_a = 0.25;
  double R_a_mean = 0.25, R_a_spread = 0.0;
  BaseGeometry base = BaseGeometry::lattice;  // only the measured wall reads it
  double mu_pw = 0.5;           // particle-wall friction of a flat base
  double e_n_base = 0.8;        // restitution of flow-base contacts
  KineticParameters kinetic{};  // flow-flow e_n, mu_p, phi_c, the Lambda switch
  // The grains' contact stiffness E*/(rho_p g d), E* = E/(2(1 - nu^2)) of two flow spheres. The
  // kinetic theory is a rigid-particle theory; only the calibrated wall reads it (its dilation
  // depends on the grains' softness under the wall's load). NaN: not known.
  double stiffness = std::numeric_limits<double>::quiet_NaN();
  // The grains' diameters uniform in d (1 +- size_spread), the base spheres' d_b = d/size_ratio
  // (a lattice's or random base's; NaN: not known). Only the measured wall reads them: its cells
  // are of one material.
  double size_spread = std::numeric_limits<double>::quiet_NaN();
  double size_ratio = std::numeric_limits<double>::quiet_NaN();
};

// The grains' softness under a pressure P: the Hertz overlap scale kappa = (P/E*)^(2/3) (a sphere
// pair pressed by a force ~ P d^2 overlaps by ~ kappa d). P and E* in the same units (rho_p g d);
// NaN when the stiffness is not known.
inline double contact_softness(double pressure, double stiffness) {
  return std::cbrt((pressure / stiffness) * (pressure / stiffness));
}

// The softness at the base of a scene's layer, under the weight of its hold-up, P = cos(theta) M.
inline double base_softness(const ContinuumScene& s) {
  return contact_softness(std::cos(s.theta_deg * std::numbers::pi / 180.0) * s.hold_up, s.stiffness);
}

// The roughness of a base as the base closures take it, from the statistics of its R_a^i
// (the void areas of its Delaunay triangles over the densest ones, paper eq. 2.1): the mean
// plus one standard deviation. A lattice's R_a^i are all equal, so it is the lattice's R_a;
// a random base slips less than the lattice of its mean R_a, because the flow's lowest grains
// sink into its largest voids, and two random bases (a calibration of the rule and a test of
// it committed before the run) flow within 10 % of the lattice of mean + sigma
// (docs/nonlocal_model.md, "Random bases").
inline double effective_roughness(double mean, double stddev) { return mean + stddev; }

}  // namespace basalt::continuum
