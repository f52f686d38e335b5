// The steady 1D column model of extended kinetic theory (EKT): fully developed dry granular flow
// down a slope, with conduction of fluctuation energy and roughness-dependent base conditions.
// The model and every decision behind it are written out in docs/continuum.md.
//
// API (what callers use)
// ----------------------
//   ModelResult solve_column(const ContinuumScene& scene, const ColumnOptions& options = {},
//                            const ColumnSolution* warm_start = nullptr);
//       One steady solve. Returns a ModelResult with model = "column", the profile from the base
//       (z = 0) upward in the schema of profile.hpp, summary = summarize(profile, h) with
//       h = 2 z_cm, h_b (see docs), and extras (T_wall, phi_wall, u_wall, Q_base, D_base,
//       energy_residual, newton_iterations, mesh_nodes, wall_time_s, ...).
//       Throws NoSteadyFlow (local_model.hpp) when the scene has no steady solution (below the
//       model's onset, above its steepest steady slope, flat-base sliding, basal runaway), and
//       ColumnSolveError when the solver could not converge (residual norm, iteration history and
//       the last converged state attached). Never returns an unconverged profile.
//
//   class ColumnSolver            a reusable solver for sweeps: keeps the last converged
//                                 solution, its mesh and the KINSOL/band-matrix workspace, and
//                                 continues from them (natural-parameter continuation with step
//                                 halving) to the next scene.
//   std::vector<SweepPoint> sweep(const std::vector<ContinuumScene>& path, const ColumnOptions&);
//       Solves each scene of a path in order, continuing from the previous converged point.
//   std::vector<ContinuumScene> sweep_path(const ContinuumScene& base, SweepParameter which,
//                                          const std::vector<double>& values);
//       The path that varies one of R_a, theta, hold-up, e_n, mu_p, e_n_base.
//   sweep_parallel(paths, options, threads): several independent paths on several threads.
#pragma once

#include <cstddef>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "basalt/continuum/closures.hpp"
#include "basalt/continuum/local_model.hpp"  // NoSteadyFlow
#include "basalt/continuum/profile.hpp"
#include "basalt/continuum/scene.hpp"

namespace basalt::continuum {

// What the base sees when its energy condition is evaluated (dimensionless, at m = M, z = 0).
struct BaseConditions {
  double T_b, phi_b;   // temperature and volume fraction at the base
  double u_b;          // slip velocity (from the slip condition)
  double N_b, S_b;     // normal and shear stress: cos(theta) M and sin(theta) M
  double R_a, psi;     // roughness and roughness angle (0 for the flat base)
  double e_w;          // particle-base restitution
  double mu_pw;        // particle-wall friction (flat base)
};

// The base energy condition is Q_b = S_b u_b - D_b (flux of fluctuation energy into the flow =
// the slip work of the base traction minus the energy the base collisions dissipate).
enum class BaseEnergyModel {
  // D_b = sqrt(2/pi) (1 - e_w) N_b sqrt(T_b) 2/(1 + cos psi): Jenkins-Richman structure with the
  // reconstructed bumpy-wall factor of COLUMN_BVP.md 4.2 (factor 1 on the flat base); it is the
  // no-slip limit of maxwellian_bumpy. Default for bumpy bases (R_a > 0).
  reconstructed_richman,
  // Flat frictional wall in the small-friction limit (Jenkins & Louge 1997, via MFiX):
  // Q_b = [(21/16) mu_pw^2 (1 + e_w) - (3/8)(1 - e_w)] sqrt(3 T_b) N_b; only for R_a = 0,
  // where it is the default.
  jenkins_louge_flat,
  // Bumpy wall of fixed smooth spheres struck by a Maxwellian gas that slips over it (the
  // collision model behind Jenkins & Richman 1986 / Richman 1988, at the Maxwellian order;
  // derived in docs/column-base-energy.md, "Base energy condition"):
  //   D_b = (1 - e_w)/2 * N_b sqrt(T_b) * impact(s, psi) / normal(s, psi),  s = u_b/sqrt(T_b)
  // (bumpy_wall_integrals). At s = 0 it is reconstructed_richman exactly; the slip adds the
  // energy lost in the impacts of the slipping grains on the faces of the bumps.
  maxwellian_bumpy,
};
double base_dissipation(BaseEnergyModel model, const BaseConditions& b);

// Collision integrals of the Maxwellian bumpy-wall model. The flow next to the wall is a
// Maxwellian of temperature T shifted by the slip u along x; the wall is the exposed caps of
// fixed spheres, contact normals k at polar angle a <= psi from the wall normal n (the caps'
// projections taken to tile the wall: weight w = 1/(pi sin^2 psi) per unit solid angle, so that
// int w cos(a) dOmega = 1). A face of normal k is struck at the normal speed v = -c.k, which
// is Gaussian with mean -u k_x and variance T. With t = -s k_x, s = u/sqrt(T), and the
// half-range moments j2(t) = (1+t^2)Phi(t) + t phi(t), j3(t) = (t^3+3t)Phi(t) + (t^2+2)phi(t)
// of the unit normal distribution, per unit wall area:
//   normal stress  N = n m (1+e_w) T        * normal,   normal = int w j2 cos(a) dOmega
//   shear stress   S = n m (1+e_w) T        * shear,    shear  = -int w j2 k_x dOmega
//   dissipation    D = n m (1-e_w^2)/2 T^1.5 * impact,   impact = int w j3 dOmega
// (n the number density at contact). At s = 0: normal = 1/2, shear = 0,
// impact = sqrt(2/pi) 2/(1 + cos psi); for small s, shear = (sqrt(2/pi)/3) K(psi) s with
// Richman's K(psi) = 2(1 - cos psi)/sin^2 psi - cos psi. psi = 0 is the flat frictionless wall.
struct BumpyWallIntegrals {
  double normal, shear, impact;
};
BumpyWallIntegrals bumpy_wall_integrals(double s, double psi);

// How the base closes the column. The DEM's lowest ~2 d shear 1.5-2.2 times faster than kinetic
// theory allows at their T and phi, while above them the closures hold to a few per cent on every
// base; so the column's interior is closed either by the base's own collisions or by the wall
// state the interior sees, measured on the DEM (docs/column-calibrated-wall.md, "The calibrated wall").
enum class BaseCondition {
  // The slip law (B1) (flat base: (B2)) and the fluctuation-energy flux Q_b = S_b u_b - D_b (B3).
  energy_flux,
  // (W1) phi(wall) = phi*(theta) - dilation(R_a): the wall temperature T_w = N_b / f1(phi_w);
  // (W2) u(wall) = slip_factor(R_a) l_s0(tan(theta)/mu_pw) gammadot(wall), Navier slip with the
  //      paper's eq. 3.5 slope dependence. Q_b is then what the interior draws from the wall
  //      (base and wall layer together); the base's own dissipation is not modelled (D_base NaN).
  calibrated_wall,
};

// The measured wall state of calibrated_wall: dilation and slip factor at roughness nodes,
// interpolated piecewise linearly in R_a (the slip factor in its logarithm, linearly where a node
// does not slip) and held constant outside the nodes; and the wall layer, in which the DEM's
// grains shear faster than kinetic theory allows at their P and T (docs/column-calibrated-wall.md, "The wall
// layer"): over the first wall_layer_mass of mass above the base (units of d) f2 carries the
// factor wall_layer_viscosity, as (W3) omega(x) = 1 - (1 - omega)/(1 + exp((x - x_w)/w)), x the
// mass below the point, w = kWallLayerWidth. Defaults: calibrated_wall_table(), the values of
// cases/calibration/column_wall.toml; a table built without them has no wall layer (omega = 1).
//
// On a base that slips the wall's dilation depends on the grains' softness under the wall's load,
// kappa = contact_softness(P_w, E*) (docs/column-calibrated-wall.md, "The grains' softness"): the
// dilation moves by dilation_per_softness (kappa - reference_softness), d(dilation)/d(kappa)
// measured at the roughnesses softness_R_a (piecewise linear in R_a, held outside) about the
// softness of the runs the nodes were measured on. Empty: the dilation does not depend on it.
//
// The lowest layer (the DEM's lowest bin, z < d) is not a kinetic-theory state, so its
// temperature is not the column's T there. Two measured relations give it (docs/column-calibrated-wall.md,
// "The lowest layer's temperature"): (R2) T_b = r(R_a) T(kInteriorReferenceHeight), the layer's
// temperature in units of the interior's where the column's T is the DEM's, r =
// lowest_layer_temperature_ratio at each node (its logarithm piecewise linear in R_a, held
// outside); and the base's slip relation (R1) mu = C(R_a) u_b/sqrt(T_b), with mu = tan(theta) in
// steady flow, u_b the velocity at 0.5 d and C = base_slip_coefficient at each node (piecewise
// linear in R_a, held outside). Empty: not modelled.
//
// (W4) Where the base holds its lowest grains, the wall layer's extra shear work (1 - omega) S
// gammadot (the work beyond what kinetic theory's viscosity produces at that shear rate) is
// dissipated in place, in the grains' enduring contacts with the bumps, instead of feeding the
// fluctuation energy: the fraction layer_work_dissipated at each node (1 on a base that does not
// slip, 0 on one that does; piecewise linear in R_a, held outside). Empty: 0 everywhere.
struct CalibratedWallTable {
  std::vector<double> R_a, dilation, slip_factor;
  double wall_layer_viscosity = 1.0, wall_layer_mass = 0.8;
  std::vector<double> softness_R_a{}, dilation_per_softness{};
  double reference_softness = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> base_slip_coefficient{};
  std::vector<double> layer_work_dissipated{};
  std::vector<double> lowest_layer_temperature_ratio{};
};
// The logistic edge of the wall layer, in units of d of mass: a smooth step for Newton, narrow
// against the layer (its mass 0.6-1 d).
inline constexpr double kWallLayerWidth = 0.1;
const CalibratedWallTable& calibrated_wall_table();
struct CalibratedWallState {
  double dilation, slip_factor;
  double layer_work_dissipated = 0;  // (W4)
};
// The wall at roughness R_a and softness kappa (NaN: the reference softness). The softness moves
// the dilation at most down to 0 (a wall as dense as the core). Throws std::invalid_argument for a
// table that is not strictly increasing in R_a, has fewer than one node, or holds a dilation
// outside [0, 0.6), a slip factor < 0, a wall-layer viscosity outside (0, 1], a wall-layer mass
// <= 0, or softness nodes without a finite positive reference softness.
CalibratedWallState calibrated_wall_state(const CalibratedWallTable& table, double R_a,
                                          double softness = std::numeric_limits<double>::quiet_NaN());
// The centre of the lowest layer, where (R1) holds: the middle of the DEM's lowest bin of d.
inline constexpr double kLowestLayerCentre = 0.5;
// The lowest height at which the calibrated column's T is the DEM's: the centre of the lowest bin
// of the window the wall's dilation is fitted on (the layers below are the wall layer's).
inline constexpr double kInteriorReferenceHeight = 2.5;
// (R2) the lowest layer's temperature from the interior's: T_b = r(R_a) T_interior, T_interior the
// column's T at kInteriorReferenceHeight. NaN when the table has no lowest_layer_temperature_ratio.
// Throws std::invalid_argument for ratios that are not one per node, finite and > 0, or a
// T_interior that is not finite and > 0.
double lowest_layer_temperature_from_interior(const CalibratedWallTable& table, double R_a, double T_interior);
// (R1) solved for the lowest layer's temperature: T_b = (C(R_a) u_b / tan(theta))^2, u_b the
// velocity at kLowestLayerCentre. NaN when the table has no base_slip_coefficient. Throws
// std::invalid_argument for coefficients that are not one per node and > 0, or tan(theta) <= 0.
double lowest_layer_temperature_from_slip(const CalibratedWallTable& table, double R_a, double u_b, double tan_theta);

// Verification only: the method of manufactured solutions adds sources to the two ODEs and
// prescribes the end fluxes. With it set the solve is a pure numerical test.
struct ManufacturedSource {
  std::function<double(double m)> s_lnT;  // added to d(ln T)/dm
  std::function<double(double m)> s_Q;    // added to dQ/dm
  double Q_top = 0.0, Q_base = 0.0;       // flux prescribed at m_eps and at M
  std::function<double(double m)> lnT_guess;  // initial guess of ln T (Q guess: linear)
};

struct ColumnOptions {
  // ---- model -----------------------------------------------------------------------------
  double m_eps = 1e-6;              // free-surface cutoff in mass coordinate (Q = 0 there)
  double conductivity_scale = 1.0;  // multiplies f4 (the no-conduction limit test uses << 1)
  bool correlation_length_floor = false;  // L = max(L, d); off = the seed's L
  BaseEnergyModel base_energy = BaseEnergyModel::reconstructed_richman;        // R_a > 0
  BaseEnergyModel flat_base_energy = BaseEnergyModel::jenkins_louge_flat;     // R_a = 0
  // When set, replaces the built-in condition on every base: D_b as a function of the base state.
  std::function<double(const BaseConditions&)> custom_base_dissipation;
  double e_w = std::numeric_limits<double>::quiet_NaN();  // NaN: use scene.e_n_base
  // On a bumpy base (R_a > 0) replace e_w by the effective restitution of frictional
  // collisions, effective_restitution(e_w, scene.mu_pw) (the Chialvo-Sundaresan rule the bulk
  // uses for e_eff): 0.633 at e_w = 0.8, mu_pw = 0.5. Off by default (docs/column-base-energy.md).
  bool frictional_base_restitution = false;
  BaseCondition base_condition = BaseCondition::energy_flux;
  CalibratedWallTable wall_table = calibrated_wall_table();  // used by calibrated_wall
  SlipLawParameters flat_slip{};    // Navier slip length of the flat base (paper eq. 3.5)
  double h_b_factor = 3.0;          // h_b = factor * z_c (the paper's 3 z_c)
  // ---- numerics --------------------------------------------------------------------------
  double mesh_density = 1.0;        // scales the node density of the initial graded mesh
  double refine_tolerance = 2e-6;   // local trapezoid error per interval that triggers a split
  int max_refinements = 8;          // refinement passes (0: keep the initial mesh)
  std::size_t max_nodes = 6000;
  double tolerance = 1e-10;         // scaled max-norm of the residual at convergence
  int max_newton_iterations = 60;
  int max_homotopy_steps = 60;      // steps of the base-flux homotopy lambda: 0 -> 1
  bool pseudo_transient = true;     // damped implicit time stepping when Newton fails
  int max_time_steps = 800;
  // Hard budget of one solve (guarantees termination on any input): total Newton iterations
  // over all stages and wall time. Exceeding either is reported as ColumnSolveError.
  long max_total_newton_iterations = 6000;
  double time_limit_s = 10.0;
  const ManufacturedSource* manufactured = nullptr;
};

// A converged state that can seed another solve: mesh in m (top to base), ln T and Q per node.
struct ColumnSolution {
  ContinuumScene scene;
  std::vector<double> m, lnT, Q, phi;
};

struct IterationRecord {
  std::string stage;   // "newton", "homotopy", "pseudo-transient", "refine", "continuation"
  double parameter;    // lambda, time step or continuation fraction
  long iterations;     // Newton iterations of that attempt
  double residual;     // scaled residual norm at its end
  int flag;            // KINSOL return flag (>= 0 success)
};

// The solver could not converge; nothing is returned as a result.
class ColumnSolveError : public std::runtime_error {
 public:
  ColumnSolveError(const std::string& what, double residual, std::vector<IterationRecord> history,
                   std::string last_converged);
  double residual_norm() const { return residual_; }
  const std::vector<IterationRecord>& history() const { return history_; }
  const std::string& last_converged() const { return last_converged_; }

 private:
  double residual_;
  std::vector<IterationRecord> history_;
  std::string last_converged_;
};

class ColumnSolver {
 public:
  explicit ColumnSolver(ColumnOptions options = {});
  ~ColumnSolver();
  ColumnSolver(ColumnSolver&&) noexcept;
  ColumnSolver& operator=(ColumnSolver&&) noexcept;
  ColumnSolver(const ColumnSolver&) = delete;
  ColumnSolver& operator=(const ColumnSolver&) = delete;

  // Solves the scene, starting from warm_start, else from the last converged solution (with
  // step-halving continuation from its scene), else from the Bagnold guess with the flux
  // homotopy. Throws NoSteadyFlow / ColumnSolveError as solve_column does.
  ModelResult solve(const ContinuumScene& scene, const ColumnSolution* warm_start = nullptr);
  // The last converged solution (empty m when there is none).
  const ColumnSolution& solution() const;
  const ColumnOptions& options() const;
  // The attempts of the last solve (stage, parameter, Newton iterations, residual, flag).
  const std::vector<IterationRecord>& history() const;
  void reset();  // forget the last solution (the next solve starts cold)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

ModelResult solve_column(const ContinuumScene& scene, const ColumnOptions& options = {},
                         const ColumnSolution* warm_start = nullptr);

// ---- sweeps ------------------------------------------------------------------------------
enum class SweepParameter { R_a, theta_deg, hold_up, e_n, mu_p, e_n_base };
std::vector<ContinuumScene> sweep_path(const ContinuumScene& base, SweepParameter which,
                                       const std::vector<double>& values);

struct SweepPoint {
  ContinuumScene scene;
  enum class Status { converged, no_steady_flow, failed } status = Status::failed;
  std::string message;  // the diagnosis when not converged
  ModelResult result;   // valid only when converged
};
std::vector<SweepPoint> sweep(const std::vector<ContinuumScene>& path,
                              const ColumnOptions& options = {});
// Independent continuation paths solved concurrently (one ColumnSolver per thread; threads = 0
// uses std::thread::hardware_concurrency()). Result i belongs to paths[i]. The options (and
// any custom_base_dissipation) are shared read-only by the threads.
std::vector<std::vector<SweepPoint>> sweep_parallel(
    const std::vector<std::vector<ContinuumScene>>& paths, const ColumnOptions& options = {},
    unsigned threads = 0);

// ---- model pieces exposed for tests and the independent implementation -----------------------
namespace column {
// phi from the algebraic pressure relation f1(phi) = p (p = cos(theta) m / T), by Newton in
// the logit of phi/phi_c (safeguarded by a bracket); guess_logit <= -1e300 means "no guess".
double solve_phi(double p, const KineticConstants& k, double guess_logit = -1e301);
double phi_logit(double phi, double phi_c);
// Dense-core volume fraction phi*(theta): root of kt_friction(phi) = tan(theta) on the dense
// branch (phi above the local maximum of mu_EKT). Throws NoSteadyFlow when tan(theta) is outside
// the dense branch's range (below onset or steeper than its maximum).
double dense_core_phi(double theta_deg, const KineticConstants& k);
}  // namespace column

}  // namespace basalt::continuum
