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
// together, and the bulk's own excess over the local law across half the gap). v is a function of
// the base (R_a), of mu and, weakly, of P through the grains' softness: v ~ P^beta.
#pragma once

#include <string>
#include <vector>

#include "basalt/continuum/closures.hpp"

namespace basalt::continuum {

/// One stored cell: lattice R_a, mu, P (rho_p g d), U (sqrt(g d)), gap G (d).
struct WallCellRun {
  double R_a, mu, P, U, gap;
};

/// The cells of cases/reference/wall_shear/ without gravity (compiled; the test
/// StoredWallCells.AreTheReferenceRuns checks them against the stored wall_shear.json).
const std::vector<WallCellRun>& stored_wall_cells();

struct MeasuredSlip {
  double u_eff = 0;       ///< sqrt(g d)
  bool measured = false;  ///< false: (R_a, mu) outside the cells; why says which
  std::string why;
};

/// u_eff of a base (R_a, mu) under P_b, for the bulk law mu_I. At each R_a node (the cells'
/// lattices) v is corrected to P_b with the node's beta (the slope of ln v against ln P over its
/// cells at one mu, where it has cells at several P; elsewhere linear in R_a between such nodes,
/// held beyond them), averaged over cells at one mu and interpolated linearly in mu between the
/// node's slopes; then linearly in R_a between the two nodes around it. Outside the nodes' R_a or
/// a node's mu range, measured = false.
MeasuredSlip measured_effective_slip(double R_a, double mu, double P_b, const MuIParameters& mu_I,
                                     const std::vector<WallCellRun>& cells = stored_wall_cells());

}  // namespace basalt::continuum
