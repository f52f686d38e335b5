// The nonlocal granular fluidity model ("nonlocal") of a steady layer on an incline: mu(I) in
// the bulk, a cooperativity length that spreads the fluidity from the boundaries into the flow,
// and two base closures (the wall's fluidity and its Navier slip). Theory, closures, calibration
// and results: docs/nonlocal_model.md.
//
// Steady fully developed flow has mu = tau/P = tan(theta) at every depth. The fluidity
// g = gammadot/mu obeys (Kamrin & Koval 2012, Henann & Kamrin 2013)
//     xi^2 g'' = g - g_loc(z),   g_loc = I(mu) sqrt(P)/mu,   xi = A d / sqrt(mu - mu_s),
// with P = cos(theta) phi (h - z) and phi = phi(I(mu)) (linear law, as the local model), so
// h = M/phi. Boundary conditions: no fluidity flux through the free surface, g'(h) = 0; at the
// base the wall fluidity g(0) = G g_loc(0) and the slip u(0) = l_w gammadot(0), with
//     l_w = lambda l_s0(tan(theta)/mu_pw) (1 - R_a/R_c)_+,   G = G_0 + G_1 (1 - R_a/R_c)_+
// (l_s0 the paper's flat-base slip length, eq. 3.5, so the wall slip has the slope and wall
// friction dependence of the paper's slip law; the slip length and the excess fluidity it brings
// vanish together at R_c; G_0 is the fluidity of a base that does not slip).
// u = u(0) + int_0^z mu g dz'.
#pragma once

#include <limits>

#include "basalt/continuum/closures.hpp"
#include "basalt/continuum/local_model.hpp"  // NoSteadyFlow
#include "basalt/continuum/measured_wall.hpp"
#include "basalt/continuum/profile.hpp"
#include "basalt/continuum/scene.hpp"

namespace basalt::continuum {

// The calibrated constants: `basalt calibrate` on the theta = 25 deg roughness series of
// cases/reference/validation/ (cases/calibration/nonlocal.toml records the fit, its errors and
// the command; a test checks that these defaults are that file's values).
struct NonlocalClosure {
  double A = 0.631451;                  // nonlocal amplitude: xi = A d / sqrt(mu - mu_s)
  double wall_slip_factor = 0.986597;   // lambda: wall slip length over the paper's l_s0
  double critical_roughness = 0.421325; // R_c: no wall slip from here on
  double wall_fluidity_rough = 4.48338; // G_0: g(0)/g_loc(0) on a base that does not slip
  double wall_fluidity_slip = 7.81878;  // G_1: the excess that comes with the slip
};

// Where the base closures come from: the calibrated closure (N6) above, or the rheometer with
// walls (measured_wall.hpp): each cell's G and wall slip are those of this model's own solution in
// the cell (fluidity_wall_of_cell), interpolated over the cells as local's effective slip is; the
// calibrated closure where the cells do not reach the base, the slope or the grains.
enum class NonlocalWallSource { calibrated, measured };

struct NonlocalModelParameters {
  MuIParameters mu_I{};
  PhiIParameters phi_I{};
  HstopParameters hstop{};
  SlipLawParameters slip{};  // the paper's flat-base law l_s0 (eq. 3.5): a, b, c
  NonlocalClosure closure{};
  // The T column only: sqrt(T) = alpha gammadot d. NaN (default): alpha of homogeneous shear in
  // the kinetic theory at the slope, sqrt((f2/f3) X) at phi*(theta) of the scene's kinetic
  // closures (0.73, 0.67, 0.61 at 23, 25, 27 deg with the calibrated phi_c); a number: that alpha.
  double alpha = std::numeric_limits<double>::quiet_NaN();
  int nodes = 1601;        // uniform mesh from z = 0 to h (second-order finite differences)
  NonlocalWallSource wall = NonlocalWallSource::calibrated;
  // the wall cells and their material; nullptr: stored_wall_cells(), stored_wall_cell_material()
  const std::vector<WallCellRun>* cells = nullptr;
  const WallCellMaterial* cell_material = nullptr;
};

// The model in a cell of the rheometer with walls (no gravity: mu, P, g_loc and xi uniform; both
// walls alike): g = g_loc [1 + (G - 1) cosh((z - G_gap/2)/xi) / cosh(G_gap/(2 xi))], and the lid
// moves at U = 2 u_w + gammadot_loc G_gap + 2 mu (G - 1) g_loc xi tanh(G_gap/(2 xi)). The cell's U
// and its walls' slip u_b at z_b = kLowestSlabCentre fix the two wall closures: G and the slip
// u_w, returned as u_w/sqrt(P) (negative where the cell's wall grips harder than this profile can
// follow to z = 0).
struct CellFluidityWall {
  double fluidity_ratio, slip_per_sqrt_pressure;
};
CellFluidityWall fluidity_wall_of_cell(const WallCellRun& c, double A, const MuIParameters& mu_I);

// The base closures of a scene: the wall slip length l_w/d and the wall fluidity ratio G.
// Throws NoSteadyFlow where the base slips (R_a < R_c) and l_s0 diverges (tan(theta)/mu_pw >= c).
struct NonlocalWall {
  double slip_length, fluidity_ratio;
};
NonlocalWall nonlocal_wall(const ContinuumScene& scene, const NonlocalClosure& c,
                           const SlipLawParameters& slip = {});

// Throws NoSteadyFlow where the model has no steady flow (mu <= mu_s, mu >= mu_inf, h below the
// paper's h_stop, a flat base that cannot hold the layer, a slipping base whose l_s0 diverges),
// std::invalid_argument on bad input.
ModelResult solve_nonlocal(const ContinuumScene& scene, const NonlocalModelParameters& p);

}  // namespace basalt::continuum
