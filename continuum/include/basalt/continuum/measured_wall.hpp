// The base measured on its own, for a model with a local bulk: the effective slip of a lattice
// base from the rheometer with walls (docs/dem-wall-shear.md; docs/local_model.md, "The measured
// wall").
//
// A cell of gap G (d) between two copies of the base, sheared at the imposed mu and P (rho_p g d)
// with no gravity, moves its lid at U (sqrt(g d)). A local bulk at that (mu, P) shears at
// gammadot = I(mu) sqrt(P) everywhere, so what the two walls add to U, each its half by
// symmetry, is the wall's effective slip for that bulk law:
//
//     u_eff = (U - I(mu) sqrt(P) G) / 2,        v = u_eff / sqrt(P)
//
// the velocity at which a local profile leaves the base (slip and the basal layer's excess shear
// together, and the bulk's own excess over the local law across half the gap). Without gravity the
// cell has one stress ratio besides mu, P/E* (E* the grains' contact modulus): v is a function of
// the base (R_a), of mu and of the grains' softness P/E*, v ~ (P/E*)^beta, and of their material
// (size spread, restitutions, frictions, the base's size ratio), which all stored cells share.
#pragma once

#include <string>
#include <vector>

#include "basalt/continuum/closures.hpp"

namespace basalt::continuum {

/// One stored cell: lattice R_a, mu, P (rho_p g d), U (sqrt(g d)), gap G (d), and the grains'
/// stiffness E*/(rho_p g d).
struct WallCellRun {
  double R_a, mu, P, U, gap, stiffness;
};

/// The material every stored cell is made of (the validation campaign's): diameters d (1 +- spread),
/// flow-flow restitution and friction, the base's restitution and friction (wall_friction, every
/// flow-base contact's), the base's size ratio d/d_b.
struct WallCellMaterial {
  double size_spread, e_n, mu_p, e_n_base, mu_pw, size_ratio;
};
const WallCellMaterial& stored_wall_cell_material();

/// The cells of cases/reference/wall_shear/ without gravity (compiled; the test
/// StoredWallCells.AreTheReferenceRuns checks them against the stored wall_shear.json).
const std::vector<WallCellRun>& stored_wall_cells();

struct MeasuredSlip {
  double u_eff = 0;       ///< sqrt(g d)
  bool measured = false;  ///< false: (R_a, mu) outside the cells; why says which
  std::string why;
};

/// u_eff of a base (R_a, mu) under P_b for grains of the given stiffness (E*/(rho_p g d)), for the
/// bulk law mu_I. At each R_a node (the cells' lattices) v is corrected to the scene's softness
/// P_b/stiffness with the node's beta (the slope of ln v against ln (P/E*) over its
/// cells at one mu, where it has cells at several P; elsewhere linear in R_a between such nodes,
/// held beyond them), averaged over cells at one mu and interpolated linearly in mu between the
/// node's slopes; then linearly in R_a between the two nodes around it. Outside the nodes' R_a or
/// a node's mu range, measured = false.
MeasuredSlip measured_effective_slip(double R_a, double mu, double P_b, double stiffness, const MuIParameters& mu_I,
                                     const std::vector<WallCellRun>& cells = stored_wall_cells());

}  // namespace basalt::continuum
