// `basalt calibrate`: fits the nonlocal model's closure constants (continuum::NonlocalClosure)
// to stored DEM runs, once, and writes them with their errors, the training set and the command
// into a TOML file (cases/calibration/nonlocal.toml is the shipped one; docs/nonlocal_model.md).
//
// A training run is a directory with case.toml and dem/profile.csv + dem/summary.json (the
// layout of cases/reference/validation/<case>/). The objective is the velocity profile: for every
// DEM bin below the top one (which the free surface cuts), the model's velocity averaged over the
// bin minus the DEM's, divided by the run's u_s, so that every run weighs the same whatever its
// speed. The model is solved on the DEM's own hold-up, as `basalt compare` does.
#pragma once

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "basalt/continuum/nonlocal_model.hpp"
#include "basalt/continuum/shallow_friction.hpp"
#include "basalt/coupling/case.hpp"
#include "basalt/coupling/fits.hpp"

namespace basalt::coupling {

struct TrainingRun {
  std::string name;              // the directory's name
  Case scene;                    // its case.toml, with the DEM's hold-up
  std::vector<double> z_lo, z_hi, u;  // the DEM bins used (edges, in d) and their velocities
  double u_s = 0, u_mean = 0, u_b = 0;
  std::vector<double> T_z, T;  // every bin with a positive T: its centre (d) and T (g d)
  // The bulk rows (4 d above the base to 4 d below h): phi, P/T and tau/(sqrt(T) gammadot).
  std::vector<double> bulk_phi, bulk_P_over_T, bulk_viscosity;
  // The wall layer, the DEM's two lowest bins: the shear kinetic theory allows at their P, T and
  // tau, tau/(f2(phi) sqrt T) with f1(phi) T = P (the column's phi at that state), summed over
  // the two bins and divided by the DEM's summed shear rate (1 where the closures hold); and the
  // two bins' mass phi dz (units of d). NaN when a bin lacks a positive P, T, tau or shear rate.
  double wall_layer_shear_ratio = std::numeric_limits<double>::quiet_NaN();
  double wall_layer_mass = std::numeric_limits<double>::quiet_NaN();
  // The depth of a layer of uniform density with the run's mass centre, 2 z_com (units of d):
  // the depth-averaged model's h, as the DEM's fields.csv measures it (docs/shallow.md).
  double h_mass = std::numeric_limits<double>::quiet_NaN();
  // The DEM's lowest bin, where the base's slip relation (R1) is measured: its velocity and
  // temperature and their standard errors (0 where the profile carries none). NaN when that bin
  // is not centred at continuum::kLowestLayerCentre (bins of d) or lacks a positive u or T.
  double lowest_u = std::numeric_limits<double>::quiet_NaN(), lowest_T = std::numeric_limits<double>::quiet_NaN();
  double lowest_u_err = 0, lowest_T_err = 0;
  // The velocity at the base surface, the lowest bin's extrapolated with its own shear rate,
  // u_b - gammadot_b z_1 (the paper's regime test); NaN without a lowest bin.
  double surface_velocity = std::numeric_limits<double>::quiet_NaN();
};
// The paper's no-slip regime: a surface velocity below this fraction of u_s.
inline constexpr double kNoSlipSurfaceVelocity = 0.02;
// The paper's regime test on a DEM run, the one definition of a base that slips: its surface
// velocity (NaN without a lowest bin: false) is at least kNoSlipSurfaceVelocity u_s.
inline bool base_slips(const TrainingRun& run) { return run.surface_velocity >= kNoSlipSurfaceVelocity * run.u_s; }
TrainingRun load_training_run(const std::filesystem::path& dir);

// The model's velocity averaged over [z_lo, z_hi] (trapezoid on the model's own mesh).
double bin_average(const continuum::Profile& p, double z_lo, double z_hi);

struct NonlocalCalibration {
  FitResult fit;                       // names A, wall_slip_factor, critical_roughness, ...
  continuum::NonlocalClosure closure;  // the fitted values
  std::vector<double> case_rms;        // rms of each run's residuals (fraction of its u_s)
};
// Throws FitError when the fit does not converge.
NonlocalCalibration calibrate_nonlocal(const std::vector<TrainingRun>& runs,
                                       const continuum::NonlocalClosure& start = {});

// `--model kinetic`: phi_c of the kinetic-theory closures (the pole of g0) fitted to the bulk
// rows' equation of state P/T = f1(phi) and viscosity tau/(sqrt(T) gammadot) = f2(phi), both in
// logarithms (each row weighs the same at any depth). Throws FitError when the fit fails.
struct KineticCalibration {
  FitResult fit;  // one parameter, phi_c
  std::vector<double> case_f1_bias, case_f2_bias;  // each run's mean log residual
};
KineticCalibration calibrate_kinetic(const std::vector<TrainingRun>& runs);

// `--model column_wall`: the column's calibrated wall (continuum::BaseCondition::calibrated_wall),
// one table node per run (docs/column-calibrated-wall.md, "The calibrated wall"). The dilation is the one whose
// column matches the DEM's T in ln over the bins centred from kWallWindowLow to kWallWindowHigh
// (above the DEM's wall layer, where the closures hold; golden-section search); the slip factor
// then shifts the column's velocity onto the DEM's bins from kWallWindowLow up (all but the top
// bin, mean difference of bin averages). Throws std::runtime_error when a run's column fails.
inline constexpr double kWallWindowLow = continuum::kInteriorReferenceHeight, kWallWindowHigh = 6.5;
// The wall layer (W3) is measured first, from the training runs whose base slips (base_slips):
// its viscosity factor is their mean wall_layer_shear_ratio, its
// mass their mean wall_layer_mass. On a base that does not slip the lowest bins are a cold layer
// held in the bumps' pockets, not a sheared wall layer (docs/column-calibrated-wall.md), and do not measure
// it. A node whose interior is already faster than the DEM gets the slip factor 0 (no slip).
struct ColumnWallCalibration {
  continuum::CalibratedWallTable table;  // nodes in increasing R_a, and the wall layer
  std::vector<std::size_t> run_of_node;  // which training run made each node
  std::vector<double> T_rms;             // each node's rms of ln(T_column/T_DEM) in the window
  std::vector<double> slip_needed;       // the slip factor each node asked for (< 0: none fits)
  std::vector<double> base_slip_coefficient_err;  // standard error of each node's C in (R1)
  std::vector<double> lowest_layer_temperature_ratio_err;  // standard error of each node's r in (R2)
  std::vector<std::size_t> layer_runs;   // the runs that measured the wall layer
  double wall_layer_viscosity_sd = 0;    // their standard deviation about the mean
};
ColumnWallCalibration calibrate_column_wall(const std::vector<TrainingRun>& runs);
// The wall's softness (docs/column-calibrated-wall.md, "The grains' softness"): each softness run
// is at a node's roughness with another softness kappa = contact_softness(P_w, E*) at the wall
// (the shipped ones: the node's case with other particles' E*). For it and for the node's own run, the dilation at
// which the column, with the node's slip factor and the wall layer, carries the run's DEM u_mean
// (bisection); their difference over the two runs' kappa is d(dilation)/d(kappa) at that
// roughness. One softness run per roughness; the table's reference softness is the mean kappa of
// the node runs. Throws std::runtime_error for a run whose roughness has no node, whose softness
// equals its node's, or whose u_mean no dilation in [0, 0.45] reaches.
struct WallSoftnessMeasurement {
  std::size_t node = 0;           // the table node (and so the run) it is measured against
  double softness = 0, node_softness = 0;    // kappa of the softness run and of the node's run
  double dilation = 0, node_dilation = 0;    // the dilation carrying each run's u_mean
};
std::vector<WallSoftnessMeasurement> calibrate_wall_softness(const std::vector<TrainingRun>& runs,
                                                             const std::vector<TrainingRun>& softness_runs,
                                                             ColumnWallCalibration& c);
// kappa of a run's case at the column's base pressure cos(theta) M (its hold-up).
double wall_softness_of(const TrainingRun& run);
// The column of a run with the calibrated wall of the given table.
continuum::ModelResult solve_calibrated_wall(const TrainingRun& run, const continuum::CalibratedWallTable& t);

// `--model pouliquen`: the basal friction of steady uniform DEM flows, measured. A steady
// uniform layer has mu_b = tan(theta) at its own depth h = 2 z_com and Froude number
// Fr = u_mean/sqrt(h cos theta); per roughness (runs grouped by their effective R_a) the
// Pouliquen-Forterre dynamic branch (continuum::shallow::PouliquenForterreFriction, docs/shallow-closures.md)
// is fitted to those points in mu: theta1 and beta free, A and theta2 the paper's h_stop fit.
// A roughness needs at least three runs (two parameters and one degree of freedom).
//
// Where the roughness also has h_stop measurements (`basalt hstop`, HstopPoint), the static
// branch comes from them instead: mu_stop(h_stop) = tan(theta_stop) fitted in theta1 and A
// (theta2 the paper's; at least three points), and the steady runs then give beta alone (at
// least two). The law's h_stop is then the DEM's own, measured by the protocol that defines it.
struct HstopPoint {
  std::string name;  // the directory's name
  double R_a = 0;    // the base's effective roughness (its case)
  double theta_stop_deg = 0, h_stop = 0;  // where the layer stopped; h_stop = 2 z_com (d)
};
// A directory with case.toml and the hstop.json of `basalt hstop` (a stop found).
HstopPoint load_hstop_point(const std::filesystem::path& dir);

struct PouliquenCalibration {
  struct Base {
    double R_a = 0;
    std::vector<std::size_t> runs;
    std::vector<std::size_t> hstop;           // the h_stop points on this roughness (may be none)
    FitResult fit;                            // theta1_deg, beta; beta alone where hstop is given
    FitResult static_fit;                     // theta1_deg, A from the h_stop points (empty without)
    continuum::shallow::PouliquenForterreFriction law;  // the measured law (theta3 = theta1)
    std::vector<double> froude;              // per run: u_mean/sqrt(h cos theta), h = 2 z_com
    std::vector<double> theta_residual_deg;  // per run: the law's slope at its (h, Fr) minus its theta
    std::vector<double> hstop_residual_deg;  // per h_stop point: the law's theta_stop at h_stop minus the DEM's
  };
  std::vector<Base> bases;  // in increasing R_a
};
PouliquenCalibration calibrate_pouliquen(const std::vector<TrainingRun>& runs,
                                         const std::vector<HstopPoint>& hstop = {});

// `--model development`: how long a layer takes to adapt to a new base (docs/shallow-closures.md,
// "Basal-layer development"). A development run is a periodic DEM layer (case.toml with
// dem.start = "profile" or "state") started from another base's layer (the start profile's or
// state's run names that base); its series.csv gives the depth-averaged velocity u(t) (mass flux, scaled by the
// steady average's u_mean/mass_flux) and depth h(t) = 2 z_com. The depth-averaged model of a
// uniform layer whose friction moves from the old base's law to the new one's,
//   du/dt = sin th - cos th [w mu_from(h, Fr) + (1 - w) mu_to(h, Fr)],  w = e^(-(t - t0)/tau),
// with the DEM's own h(t), is fitted to u(t) in u(t0) and tau from t0 = t_flow_start + skip until
// the layer has made end_fraction of its change to the steady u_mean; the laws are those of
// `--model pouliquen` files. The rms at tau = 0 (the new base's friction at once) shows what the
// development adds.
inline constexpr double kDevelopmentSmoothing = 0.1;  // s: running mean of z_com (its bounce)
inline constexpr double kDevelopmentSkip = 0.2;       // s after the flow starts: the re-seating
inline constexpr double kDevelopmentEnd = 0.95;       // of the change to the steady state
inline constexpr double kDevelopmentStartSpan = 0.2;  // s: the span the starting friction is read over
struct DevelopmentRun {
  std::string name, from_run;  // the directory's name; the run its start profile comes from
  double theta_deg = 0, R_a = 0, from_R_a = 0;  // its slope, its base and the base it left
  std::vector<double> t, u, h;  // from the flow's start: t in sqrt(d/g), u in sqrt(g d), h in d
  double u_final = 0;           // the steady average's u_mean
  double time_unit_s = 0;       // sqrt(d/g) in s
};
DevelopmentRun load_development_run(const std::filesystem::path& dir);
struct FrictionStretch {  // one [[stretch]] of a `--model pouliquen` file
  double R_a = 0;
  continuum::shallow::PouliquenForterreFriction law;
};
std::vector<FrictionStretch> load_pouliquen_file(const std::filesystem::path& file);
// The law of the roughness nearest R_a among `laws`, within kNearRoughness; throws
// std::runtime_error naming `what` without one. The file records the law's R_a.
inline constexpr double kNearRoughness = 0.05;
const FrictionStretch& stretch_at(const std::vector<FrictionStretch>& laws, double R_a, const std::string& what);
// u(t) of the model above at the run's samples first..last.
std::vector<double> developing_layer(const DevelopmentRun& run, const continuum::shallow::PouliquenForterreFriction& from,
                                     const continuum::shallow::PouliquenForterreFriction& to, std::size_t first,
                                     std::size_t last, double u0, double tau);
struct DevelopmentFit {
  // tau (sqrt(d/g)) at the least rms of u over [0, the window's length] (golden section), u(t0)
  // fitted at each tau; 0 where tau = 0 fits best
  double development_time = 0;
  double rms = 0, rms_instant = 0;               // rms of u (sqrt(g d)) there and at tau = 0
  std::vector<std::pair<double, double>> profile;  // (tau, rms) at tau = 1, 3, 10, 30, 100
  // Over the first kDevelopmentStartSpan of the window: the DEM's basal friction
  // tan th - (du/dt)/cos th (du/dt the least-squares slope of u), and both laws at the span's mean
  // depth and Froude number. Independent of the fit: a layer that has taken the new base's
  // friction at once has mu_dem_start near mu_to_start, not mu_from_start.
  double mu_dem_start = 0, mu_from_start = 0, mu_to_start = 0, h_start = 0, froude_start = 0;
  std::size_t first = 0, last = 0;  // the window's samples
};
DevelopmentFit fit_development(const DevelopmentRun& run, const continuum::shallow::PouliquenForterreFriction& from,
                               const continuum::shallow::PouliquenForterreFriction& to,
                               double skip = kDevelopmentSkip, double end_fraction = kDevelopmentEnd);

enum class CalibratedModel { nonlocal, kinetic, column_wall, pouliquen, development };

struct CalibrateRequest {
  CalibratedModel model = CalibratedModel::nonlocal;
  std::vector<std::filesystem::path> runs;
  std::filesystem::path out;   // the TOML file to write
  bool leave_one_out = false;  // also refit without each run and predict it
  std::vector<std::filesystem::path> softness_runs;  // column_wall: calibrate_wall_softness
  std::vector<std::filesystem::path> hstop_runs;     // pouliquen: h_stop measurements (HstopPoint)
  std::vector<std::filesystem::path> friction_files; // development: `--model pouliquen` files
  std::string command;         // the command line, recorded in the file
};
int calibrate_command(const CalibrateRequest& r);

}  // namespace basalt::coupling
