#pragma once
// Parameter types of the DEM engine. dem/ reads no case files: the coupling layer maps a TOML
// case onto these structs. All values are SI (m, kg, s, Pa, rad unless a name says _deg).
#include <cstdint>
#include <string>

namespace basalt::dem {

/// Flow particle material (defaults: the paper's section 2.1).
struct Material {
  double d = 0.005;              ///< mean diameter [m]
  double size_spread = 0.1;      ///< uniform diameter spread: d*(1 +- size_spread)
  double density = 2650.0;       ///< [kg/m^3]
  double youngs_modulus = 50e6;  ///< E [Pa]
  double poisson_ratio = 0.4;    ///< nu
  double restitution = 0.8;      ///< e_n of flow-flow contacts, in (0,1]
  double friction = 0.5;         ///< mu_p (flow-flow and flow-base-particle contacts)
};

/// The materials basalt accepts: what a dry granular material can be. The case check and the
/// engine's constructor both refuse values outside, with these reasons.
struct MaterialLimits {
  static constexpr double d_min = 1e-6, d_max = 1.0;  ///< [m]
  static constexpr double density_min = 100.0, density_max = 3.0e4;  ///< [kg/m^3]
  static constexpr double E_min = 1.0e3, E_max = 1.2e12;  ///< [Pa]
  static constexpr double friction_max = 10.0;  ///< particle and wall friction
  // the reason of each range, as both refusals quote it
  static constexpr const char* d_reason =
      "below a micron cohesion dominates, which basalt does not model; above 1 m a grain is a "
      "boulder";
  static constexpr const char* density_reason = "from porous grains to the densest metals";
  static constexpr const char* E_reason = "from soft gels to diamond";
  static constexpr const char* friction_reason =
      "dry Coulomb coefficients lie below about 1.5; 10 never slides";
};
/// Why a Material's d, density, youngs_modulus or friction is outside MaterialLimits (empty
/// when inside; NaN is outside). `where` prefixes the field names (e.g. "particles.").
std::string material_problem(const Material& m, const std::string& where = "");

enum class BaseKind : std::uint8_t { flat, lattice, random };

/// The bottom boundary (paper section 2.2). Base particles are made of the flow material (E, nu,
/// density); only their contact restitution and, for the flat wall, the friction differ.
struct BaseSpec {
  BaseKind kind = BaseKind::lattice;
  double size_ratio = 2.0;        ///< r = d / d_b (lattice, random)
  double spacing = -1.0;          ///< epsilon of the lattice; < 0: derive from roughness
  double roughness = -1.0;        ///< target R_a: lattice (when spacing < 0) or random base
  double areal_fraction = 0.4;    ///< random base without roughness: N pi d_b^2/4 / (L W)
  double wall_friction = 0.5;     ///< mu_pw of the flat wall
  double restitution = 0.8;       ///< e_n of every contact that involves the base
  double particle_friction = -1;  ///< mu of flow-base-particle contacts; < 0: Material::friction
  /// A second lattice stretch along x (the roughness-step chute): from x = second_from_over_d
  /// (in mean diameters; < 0: none) to the end of the box, of roughness second_roughness, the
  /// first stretch from 0 being the lattice above. Lattice bases only.
  double second_from_over_d = -1.0;
  double second_roughness = -1.0;
};

/// The chute scene (paper section 2.1): lengths in mean diameters.
struct FlowSpec {
  double theta_deg = 25.0;
  double H_over_d = 20.0;
  double L_over_d = 20.0;
  double W_over_d = 10.0;
  /// A finite release (release_to_over_d > release_from_over_d >= 0): fill() settles a block
  /// of height H over [release_from, release_to) of x only (docs/dem-protocols.md, "Finite release"),
  /// and run_release() lets it go; particles reaching x >= outflow_from_over_d are removed.
  double release_from_over_d = 0.0, release_to_over_d = 0.0;
  double outflow_from_over_d = 0.0;
  bool is_release() const { return release_to_over_d > release_from_over_d; }
};

/// How contact damping is derived from the target restitution e.
enum class DampingModel : std::uint8_t {
  /// The closed form used by LIGGGHTS/LAMMPS hertz/material (Antypov & Elliott 2011):
  /// prefactor c = -2 sqrt(5/6) beta, beta = ln e / sqrt(ln^2 e + pi^2).
  closed_form,
  /// The prefactor c solved numerically (once per pair type) so that the clipped model
  /// (no attractive normal force) reproduces e exactly in the continuous-time limit.
  calibrated,
};

/// The instruction set of the contact laws (docs/dem-force-loop.md, "Vector contact laws"): the scalar
/// reference or one of the vector kernels, all compiled into every build and chosen at run time.
enum class SimdLevel : std::uint8_t {
  automatic,  ///< the environment variable BASALT_SIMD if set, else the widest this CPU runs
  scalar,     ///< one contact at a time: the reference
  sse2,       ///< 2 contacts per instruction (x86-64 baseline)
  avx2,       ///< 4, with FMA
  avx512,     ///< 8 (AVX-512F), with FMA
};

struct RunSpec {
  double dt = 1e-5;                ///< time step [s]
  double t_max = 100.0;            ///< upper bound on simulated time of a protocol [s]
  std::uint64_t seed = 1;          ///< random insertion / random base
  int threads = 1;                 ///< OpenMP threads (force loop, integration, list build)
  /// Fewer flow particles than this per thread: run on fewer threads (fork/join and barrier
  /// costs exceed the work). Results are deterministic for a given (threads, N).
  int min_particles_per_thread = 500;
  double gravity = 9.81;           ///< |g| [m/s^2]
  DampingModel damping = DampingModel::calibrated;
  /// Instruction set of the contact laws; a level this CPU cannot run is refused. Results are
  /// deterministic for a given build, level and thread count; levels differ by round-off.
  SimdLevel simd = SimdLevel::automatic;
  // --- time-step check (docs/dem-contact-laws.md, "Time-step check")
  double max_impact_speed = 3.0;   ///< largest expected relative impact speed [m/s]
  double min_steps_per_contact = 20.0;  ///< refuse dt when t_c(v_max)/dt is smaller
  // --- neighbour search
  double skin_over_d = 0.2;        ///< Verlet skin in mean diameters
  int sort_every_rebuilds = 20;    ///< spatial sort of particles every this many rebuilds
  // --- robustness
  /// Stop when overlap / min(radius) of a contact exceeds the larger of this and
  /// kOverlapLoadMargin x the elastic Hertz overlap of a head-on impact at max_impact_speed
  /// for that pair type (Engine::overlap_bound; docs/dem-robustness.md, "Robustness").
  double max_overlap_fraction = 0.2;
  int check_every = 100;           ///< steps between NaN / lost-particle checks
  // --- bookkeeping
  bool track_energy = true;        ///< accumulate work and dissipation channels
  // --- protocols (docs/dem-protocols.md, "Steady state")
  int sample_every = 100;          ///< steps between samples (series, observer, steady test)
  double steady_window = 2.0;      ///< the steady-state test's hold, and its span unit [s]
  /// The test fits KE over steady_blocks windows (its span) and must hold for one window: a
  /// span longer than the flow's slowest relaxation time bounds the drift still to come.
  int steady_blocks = 1;
  double steady_tolerance = 0.02;  ///< max |relative KE change over window| for "steady"
  double settle_ke_per_particle = 1e-9;  ///< fill: settled when KE / N below this [J]
  double checkpoint_interval = 0;  ///< simulated seconds between checkpoints; 0: never
  std::string checkpoint_path;     ///< file for interval / signal / failure checkpoints
};

}  // namespace basalt::dem
