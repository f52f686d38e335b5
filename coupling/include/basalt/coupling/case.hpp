// Case files: one TOML file describes one chute-flow scene completely (SI units). This header is
// the only thing the rest of basalt needs to read a case; toml++ stays inside case.cpp.
//
// API
// ---
//   Case parse_case(std::string_view toml_text, const std::string& source_name);
//   Case load_case(const std::string& path);
//       Read and validate a case. Everything is checked before anything is returned: unknown keys
//       at any level (with a "did you mean"), missing required keys, wrong types, physically
//       impossible values, and a time step that cannot resolve a Hertz contact. Every problem is
//       a CaseError; nothing else escapes (I/O and toml++ syntax errors are converted).
//   CaseDerived derive(const Case&);
//       The quantities that follow from a validated case (d_b, R_a or epsilon, psi, particle
//       count estimates, Hertz contact time, hold-up).
//   std::string describe_case(const Case&);
//       Human-readable resolved scene, for `basalt check`.
// The schema, every default and every formula are in docs/case-format.md.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "basalt/continuum/column.hpp"
#include "basalt/continuum/nonlocal_model.hpp"
#include "basalt/dem/params.hpp"
#include "basalt/geometry/base_geometry.hpp"

namespace basalt::coupling {

// ---- the one error type --------------------------------------------------------------------

// what() reads "FILE:LINE: KEY = VALUE: PROBLEM" (syntax errors: "FILE:LINE:COLUMN: ...").
// KEY is the dotted path (base.roughness); VALUE is the value as written, "(missing)" for an
// absent required key; PROBLEM says what is allowed and why.
class CaseError : public std::runtime_error {
 public:
  CaseError(std::string file, int line, int column, std::string key, std::string value,
            std::string problem);
  const std::string& file() const noexcept { return file_; }
  int line() const noexcept { return line_; }      // 1-based; 0 only when there is no file text
  int column() const noexcept { return column_; }  // 0 when not known
  const std::string& key() const noexcept { return key_; }
  const std::string& value() const noexcept { return value_; }
  const std::string& problem() const noexcept { return problem_; }

 private:
  std::string file_;
  int line_, column_;
  std::string key_, value_, problem_;
};

// ---- the scene -----------------------------------------------------------------------------

enum class BaseKind { flat, lattice, random };
// Which base key the file gave; the other base geometry fields are derived from it.
enum class RoughnessInput { none, spacing, roughness, areal_density };
enum class ContinuumModel { local, local_basal, column, nonlocal };

std::string_view to_string(BaseKind);
std::string_view to_string(RoughnessInput);
std::string_view to_string(ContinuumModel);

enum class SnapshotFormat { vtu, lammps };
// What the DEM flow starts from after the fill: rest, a continuum model's velocity profile, or a
// stored profile (a steady DEM run of a neighbouring case, scaled to this hold-up), with the
// granular temperature as random fluctuations (docs/dem-protocols.md, "Starting from a flow").
// m/s: the default largest expected impact speed (dem.max_impact_speed), which the time step is
// checked for (docs/case-format.md, "Time step")
inline constexpr double kMaxImpactSpeed = 3.0;

enum class DemStart { rest, column, local, nonlocal, profile, state };
std::string_view to_string(DemStart);
std::string_view to_string(SnapshotFormat);

// The scene. The section types are nested so that their short names (Particles, Base, ...) stay
// out of the namespace shared with the rest of coupling/.
struct Case {
  struct Particles {  // [particles]
    double d = 0;               // mean diameter, m (required)
    double size_spread = 0.1;   // s: diameters uniform in [(1-s) d, (1+s) d]; 0 <= s < 0.5
    double density = 0;         // rho_p, kg/m^3 (required)
    double youngs_modulus = 0;  // E, Pa (required)
    double poisson_ratio = 0;   // nu, -1 < nu < 0.5 (required)
    double restitution = 0;     // flow-flow e_n, (0, 1] (required)
    double friction = 0;        // mu_p >= 0 (required)
  };

  struct Base {  // [base]
    BaseKind kind = BaseKind::flat;
    RoughnessInput given = RoughnessInput::none;  // the key the file used
    double size_ratio = 0;     // r = d/d_b (lattice, random); 0 for flat
    // Resolved geometry, all three filled whatever was given (0 for flat):
    double spacing = 0;        // epsilon; random: the lattice spacing of equal number density
    double roughness = 0;      // R_a; random: the target mean over the Delaunay triangles
    double areal_density = 0;  // base particles per d_b^2 of base area
    double wall_friction = 0.5;  // mu_pw of every flow-base contact (plane or base particle)
    double restitution = 0.8;    // e_n of every flow-base contact
    // [base.stretch] (lattice only): a second lattice from x = second_from_over_d to the end of
    // the box, of roughness second_roughness (the roughness-step chute); < 0: none
    double second_from_over_d = -1;
    double second_roughness = -1;
  };

  struct Flow {  // [flow]
    double theta_deg = 0;   // slope, 0 < theta < 90 (required)
    double H_over_d = 0;    // initial (fill) thickness H/d > 0 (required)
    double L_over_d = 20;   // periodic length, >= 3
    double W_over_d = 10;   // periodic width, >= 3
    struct Release {  // [flow.release]: a finite release (docs/dem-protocols.md, "Finite release")
      double from_x_over_d = 0, to_x_over_d = 0;  // the block; to > from when present
      double outflow_from_over_d = 0;             // particles reaching it are removed
      double t_end = 0;                           // s after the release
      double stop_ke = 1e-6;                      // KE / (N m_mean g d) below which it has stopped
      bool present() const { return to_x_over_d > from_x_over_d; }
    } release;
  };

  struct Dem {  // [dem], all optional
    double dt = 1e-5;                  // s
    // m/s: the largest relative impact speed the run expects; dt is checked for it, the engine's
    // overlap bound and a flow start's predicted impacts are held to it
    double max_impact_speed = kMaxImpactSpeed;
    double t_max = 60;                 // s, upper bound on simulated time (fill + run + average)
    std::uint64_t seed = 1;            // fill and random-base generator
    int threads = 0;                   // OpenMP threads; 0 = OpenMP's default
    dem::SimdLevel simd = dem::SimdLevel::automatic;  // the contact laws' vector level
    double steady_window = 2.0;        // s, window of the kinetic-energy stationarity test
    int steady_blocks = 1;             // the test's span in windows (its hold is one window)
    double steady_tolerance = 0.02;    // relative change of windowed mean KE counted as steady
    double average_time = 10.0;        // s, averaging time after steady state
    double sample_interval = 0.01;     // s, between profile samples and series.csv rows
    double checkpoint_interval = 5.0;  // s of simulated time; 0 = only at the end and on signals
    DemStart start = DemStart::rest;   // initial flow after the fill
    std::string start_profile;         // start = profile: the profile.csv, as written in the case
    std::string start_profile_path;    // ... resolved against the case file's directory
    // start = state: a run directory holding case.toml and dem/state.bin (a checkpoint of that
    // case), whose flow particles this run re-seats on its own base; as written, and resolved
    std::string start_state, start_state_path;
    // > 0: stop averaging once the standard error of u and of T/(u-scale) in every bin is below
    // it (units of sqrt(g d)); average_time is then the upper bound. 0: average average_time.
    double target_error = 0.0;
    bool allow_long_run = false;  // accept a run beyond kMaxRunCoreSeconds or kMaxStepsPerContact
  };

  struct ColumnNumerics {  // [continuum.column], all optional (names follow ColumnOptions)
    double mesh_density = 1.0;  // scales the node density of the initial graded mesh
    int max_nodes = 6000;       // upper bound on mesh nodes after refinement
    double tolerance = 1e-10;   // scaled residual max-norm at convergence
    double m_eps = 1e-6;        // free-surface cutoff in the mass coordinate (units of d)
    // how the base closes the column (docs/column-calibrated-wall.md, "The calibrated wall")
    continuum::BaseCondition base_condition = continuum::BaseCondition::calibrated_wall;
    // the bumpy-base energy condition of energy_flux (docs/column-base-energy.md, "The base energy condition")
    continuum::BaseEnergyModel base_energy = continuum::BaseEnergyModel::reconstructed_richman;
    bool frictional_base_restitution = false;  // e_w -> effective restitution with mu_pw
    // L >= d in the dissipation (docs/column-equations.md, "The correlation length"); unset: on with
    // the calibrated wall, off (the paper's L) with the energy flux
    std::optional<bool> correlation_length_floor;
  };

  struct Continuum {  // [continuum], all optional
    std::vector<ContinuumModel> models{ContinuumModel::local, ContinuumModel::local_basal,
                                       ContinuumModel::column, ContinuumModel::nonlocal};
    bool hold_up_given = false;
    double hold_up_over_d = 0;  // particle volume per base area / d; default 0.60 H/d
    double alpha = 0.72;        // sqrt(T) = alpha gammadot d
    double beta = 1.42;         // h_b = beta d / sqrt(1 - e_n)
    bool berzi_lambda = true;   // the paper's extra factor on J
    // local's base: the effective slip measured by the rheometer with walls, or the paper's slip law
    continuum::LocalWall local_wall = continuum::LocalWall::measured;
    continuum::NonlocalWallSource nonlocal_wall = continuum::NonlocalWallSource::measured;
    // phi_c of the kinetic-theory closures (the pole of g0), for every model that uses them
    double kinetic_phi_c = continuum::kCalibratedKineticPhiC;
    ColumnNumerics column;
    // [continuum.nonlocal]: the nonlocal model's closure; the defaults are the calibrated values
    // (cases/calibration/nonlocal.toml, docs/nonlocal_model.md)
    continuum::NonlocalClosure nonlocal;
  };

  struct Output {  // [output], all optional
    double bin_over_d = 1.0;           // slab thickness of the profiles
    double kernel_width_over_d = 0.0;  // Gaussian coarse-graining width w/d; 0 = slabs only
    double snapshot_interval = 0.0;    // s of simulated time; 0 = no snapshots
    SnapshotFormat snapshot_format = SnapshotFormat::vtu;
    bool snapshot_base = true;         // snapshots include the fixed base particles (type 2)
    bool plot = true;                  // write the PNG plot of the profiles
    // fields.csv (depth-averaged fields along x, the schema of `basalt shallow`): bins of
    // fields_bin_over_d (0 = none), every fields_interval s of simulated time
    double fields_bin_over_d = 0.0;
    double fields_interval = 0.05;
    // fields_stress.csv beside fields.csv: the terms of the depth-averaged momentum balance
    // (base traction, longitudinal contact stress, momentum flux) in the same bins and rows
    bool fields_stress = false;
  };

  struct Hstop {  // [hstop], all optional: the h_stop protocol (paper section 2.3)
    double hold_time = 1.0;        // s at each slope
    double step_deg = 0.1;         // decrement of the slope between holds
    double ke_negligible = 1e-6;   // KE / (N m_mean g d) below which the flow has stopped
    double trend_tolerance = 0.05; // relative KE trend over the hold's second half: steady
  };

  // [series]: optional metadata for the paper's series files; no model reads it.
  struct Series {
    std::string name;                // e.g. "main"
    std::string row;                 // the Table 1 row, as printed
    double table_R_a = -1;           // the row's R_a as printed; -1 when absent
    std::vector<double> H_over_d;    // thicknesses the paper ran this row at
    std::vector<double> theta_deg;   // slopes the paper ran this row at
    std::string note;
  };

  std::string name;    // required, non-empty
  std::string source;  // the file (or source name) it was read from
  Particles particles;
  Base base;
  Flow flow;
  Dem dem;
  Continuum continuum;
  Output output;
  Hstop hstop;
  Series series;
};

// A key of the file replaced (or added) before validation: key is the dotted path
// (flow.theta_deg), value the TOML text of the new value ("26.0", "\"random\"", "[\"column\"]").
// A refused override is reported with file "SOURCE (override)", line 0, its key and value.
struct CaseOverride {
  std::string key, value;
};
Case parse_case(std::string_view toml_text, const std::string& source_name,
                const std::vector<CaseOverride>& overrides = {});
Case load_case(const std::string& path, const std::vector<CaseOverride>& overrides = {});

// ---- derived quantities (docs/case-format.md, "Derived quantities") -------------------------

inline constexpr double kFillPacking = 0.60;        // phi_fill of the fill estimate and hold-up
// Refuse dt when t_c/dt is below this: 10 steps keep a Verlet-integrated collision's e_n within
// about 1 %; 20 would refuse the paper's own dt = 1e-5 s (19.2 steps). docs/case-format.md.
inline constexpr double kMinStepsPerContact = 10.0;
// More steps per contact than this only multiply the cost (refused unless dem.allow_long_run).
inline constexpr double kMaxStepsPerContact = 1.0e4;
// The run's cost: refused beyond a month of one core at the DEM's rate, or beyond the particles
// a machine holds.
inline constexpr double kParticleStepsPerCoreSecond = 1.0e7;
inline constexpr double kMaxRunCoreSeconds = 30.0 * 86400.0;
inline constexpr double kMaxParticles = 2.0e7;

// The base and grain geometry (paper eq. 2.1 and its inverse, the lattice's largest spacing,
// the trapping area, the random base's mean R_a, the mean sphere volume): one definition in
// basalt/geometry/base_geometry.hpp.
using geometry::lattice_roughness;
using geometry::lattice_spacing;
using geometry::max_lattice_spacing;
using geometry::mean_particle_volume;
using geometry::random_areal_density;
using geometry::random_roughness;
using geometry::trap_area_over_db2;
// The lowest mean R_a of a random base basalt generates (its densest coverage,
// dem::kRandomBaseMaxCoverage) at size ratio r.
double min_random_roughness(double size_ratio);
// Number of base particles per d_b^2 of a triangular lattice of spacing (1+eps) d_b.
double lattice_areal_density(double spacing);
// Roughness angle: sin psi = (1+eps)/(1+r) = sqrt(3 R_a / 4); degrees.
double roughness_angle_deg(double roughness);
// Hertz contact time of two identical spheres of diameter d_p colliding at speed v, the
// engine's law (dem::hertz_contact_time) with m* = m/2, R* = d_p/4, E* = E/(2(1-nu^2)).
double hertz_contact_time(double d_p, double density, double youngs_modulus,
                          double poisson_ratio, double impact_speed);

struct CaseDerived {
  double d_b = 0;                   // base particle diameter d/r, m (0: flat)
  double roughness = 0;             // R_a
  double spacing = 0;               // epsilon (random: equivalent lattice spacing)
  double max_spacing = 0;           // (sqrt3/2)(1+r) - 1 (0: flat)
  double psi_deg = 0;               // roughness angle
  double base_areal_density = 0;    // per d_b^2
  double base_coverage = 0;         // fraction of base area covered by disk sections
  double mean_particle_volume = 0;  // m^3
  double n_flow_estimate = 0;       // phi_fill L W H / V_mean
  double n_base_estimate = 0;       // areal density x L W / d_b^2
  double d_min = 0;                 // (1 - s) d
  double contact_time = 0;          // s, smallest pair at kMaxImpactSpeed
  double steps_per_contact = 0;     // contact_time / dt
  double hold_up_over_d = 0;        // resolved
};

CaseDerived derive(const Case&);
std::string describe_case(const Case&);

}  // namespace basalt::coupling
