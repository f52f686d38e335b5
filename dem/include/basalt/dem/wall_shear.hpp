#pragma once
// A rheometer with walls: plane shear of the flow material between two bumpy walls under an
// imposed normal stress P and an imposed shear stress mu P (docs/dem-wall-shear.md). No gravity:
// the stress is uniform across the gap, tau/P = mu everywhere, as tau/P = tan(theta) at every
// depth of a steady chute flow. So the state the grains take next to a wall at (mu, P) is the
// chute base's at tan(theta) = mu under the weight P, measured without a free surface, without
// the layer's depth and without the chute runs the continuum models predict.
//
// Geometry (x along the shear, z across the gap, periodic in x and y): the bottom wall is the
// chute's base (a lattice's spheres of diameter d_b centred at z = -d_b/2, so z = 0 is its
// apparent surface; a random base's the same on a floor at z = -d_b; or the flat plane z = 0) and
// stays at rest; the lid is the same base turned over, its spheres centred at Z + d_b/2, its
// plane at Z + d_b (Z for the flat plane), translated by X along x. The lid is a rigid body: along x it obeys M_lid dU/dt = mu P A + F_x
// (F the grains' force on it, F_x < 0 resisting), so the wall speed U is what the flow gives at
// the imposed stress;
// along z a servo moves it at dZ/dt = servo_speed (F_z - P A)/(P A), so that the grains carry P
// on average. The contact laws are the chute engine's (one contact at a time).
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "basalt/dem/params.hpp"

namespace basalt::dem {

struct WallShearSpec {
  double pressure = 1400.0;       ///< P [Pa] held on the lid
  /// Gravity of 9.81 m/s^2 tilted as on an incline of this slope, (sin, 0, -cos) (deg; < 0: none, the
  /// default). With it and mu = tan(theta) the cell is a chute layer under a lid: tau/P = tan(theta)
  /// on every plane, P growing from the lid's to the lid's plus the grains' weight at the bottom.
  double gravity_deg = -1.0;
  double friction_ratio = 0.466;  ///< mu = tau/P pulling the lid
  int particles = 2000;           ///< N
  double L_over_d = 10.0, W_over_d = 10.0;  ///< the box, adjusted to the lattice's period
  double insert_fraction = 0.3;   ///< solid fraction of the loose start between the walls
  double initial_wall_speed = 0;  ///< U at t = 0 [m/s]; the grains start on the linear profile to it
  /// [s] the lid keeps initial_wall_speed until then, and until the grains have carried P once,
  /// while the servo packs them (free, the lid would run away before they carry the shear
  /// stress); it follows mu P A after
  double t_hold = 0.3;
  double lid_mass_over_grains = 0.25;  ///< M_lid over the grains' mass
  double servo_speed = 0.2;       ///< [m/s] the lid's normal speed at a force imbalance of P A
  double t_develop = 2.0;         ///< [s] before samples are kept (>= t_hold)
  double t_average = 4.0;         ///< [s] over which samples are kept
  double sample_interval = 0.005; ///< [s]
  double dt = 1e-5;               ///< [s]
  /// [m/s] the largest relative impact speed expected (the grains strike a slipping wall's bumps):
  /// an overlap a head-on impact at it can make stops nothing, as in the chute engine
  double max_impact_speed = 3.0;
  double skin_over_d = 0.3;       ///< Verlet skin in mean diameters
  std::uint64_t seed = 1;
  DampingModel damping = DampingModel::calibrated;
};

/// Which body a grain touches in a contact of a sample.
enum class WallShearPartner : std::uint8_t { grain, bottom, lid };

/// One touching contact of a sample: the force on grain i and the branch x_i - x_partner
/// (minimum image in x and y; the partner a grain j, a bottom sphere or a lid sphere).
struct WallShearContact {
  std::uint32_t i = 0;
  WallShearPartner partner = WallShearPartner::grain;
  double force[3] = {0, 0, 0};
  double branch[3] = {0, 0, 0};
};

/// The state at a sample, SI. Spans point into the running cell: valid during the call only.
struct WallShearFrame {
  double t = 0;
  double L = 0, W = 0;
  double lid_z = 0;       ///< Z, the lid's apparent surface (its spheres' bottoms)
  double lid_speed = 0;   ///< U along x
  double lid_z_speed = 0; ///< dZ/dt
  std::span<const double> x, y, z, vx, vy, vz, radius, mass;
  std::span<const WallShearContact> contacts;
};

/// One row of the time series (every sample, developing ones too).
struct WallShearRow {
  double t = 0, lid_speed = 0, lid_z = 0;
  bool released = false;  ///< the lid follows the stresses (t > t_hold, the grains packed)
  double bottom_force[3] = {0, 0, 0};  ///< the grains' force on the bottom wall [N]
  double lid_force[3] = {0, 0, 0};     ///< the grains' force on the lid [N]
  double momentum[3] = {0, 0, 0};      ///< the grains', sum m v [kg m/s]
  double kinetic_energy = 0;           ///< translational, sum m |v|^2 / 2 [J]
  double max_overlap = 0;              ///< largest overlap / smaller radius
};

struct WallShearResult {
  double L = 0, W = 0;            ///< adjusted box [m]
  double wall_sphere_diameter = 0;
  double roughness = 0;           ///< R_a of the walls: a lattice's (4/3)((1+eps)/(1+r))^2, a random base's
                                  ///< measured mean, 0 for the flat plane
  double roughness_stddev = 0;    ///< the standard deviation of its R_a^i (0 for a lattice)
  double mean_diameter = 0;       ///< of the grains drawn [m]
  double grain_mass = 0;          ///< [kg]
  double lid_mass = 0;            ///< [kg]
  std::uint64_t steps = 0, rebuilds = 0;
  std::vector<WallShearRow> series;
};

/// Checkpoints of a run (all optional). Every `interval` seconds of simulated time, at the end of
/// the run, and at the step after SIGINT or SIGTERM set dem::stop_requested() (the run then throws
/// Interrupted), the cell's whole state goes to `path`, written atomically and closed by a checksum,
/// with the caller's own state (`save`: its accumulators of the kept samples) inside it. With
/// `resume` and the file present the run continues from it as the uninterrupted run would, bitwise,
/// after handing `restore` the caller's state. A checkpoint resumes only the cell that wrote it:
/// every input but t_average must be the same (a longer t_average extends the averaging).
struct WallShearCheckpoints {
  std::string path;     ///< empty: no checkpoint (a signal still stops the run)
  double interval = 0;  ///< [s] of simulated time between checkpoints; 0: at the end and on a signal only
  bool resume = false;
  std::function<std::string()> save;
  std::function<void(const std::string&)> restore;
};

/// Runs the cell on a base as the chute builds it (build_chute_base: a lattice with its spacing
/// resolved, a random base on its floor, the flat plane; not a two-stretch base). `sample` (may
/// be empty) is called at every kept sample (t >= t_develop); `progress` at every sample.
/// Throws std::invalid_argument for a spec outside its ranges, std::runtime_error when an overlap
/// exceeds the chute engine's bound for its kind (Engine::overlap_bound: max(0.2, 1.5 x the Hertz
/// overlap of a head-on impact at max_impact_speed) of the smaller radius) or a value stops being
/// finite; std::runtime_error naming the file for a checkpoint that is damaged or of another cell.
WallShearResult run_wall_shear(const Material& material, const BaseSpec& base, const WallShearSpec& spec,
                               const std::function<void(const WallShearFrame&)>& sample = {},
                               const std::function<void(double t)>& progress = {},
                               const WallShearCheckpoints& checkpoints = {});

}  // namespace basalt::dem
