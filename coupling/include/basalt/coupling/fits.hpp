// Fits of the paper's laws, each a least_squares fit (least_squares.hpp: GSL nonlinear least
// squares, values with standard errors, converged or the reason why not).
// Units: dimensionless as in profiles (lengths in d, velocities in sqrt(g d), T in g d).
// See docs/fits.md.
#pragma once

#include <cstddef>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "basalt/continuum/closures.hpp"
#include "basalt/continuum/profile.hpp"
#include "basalt/coupling/block_average.hpp"
#include "basalt/coupling/least_squares.hpp"

namespace basalt::coupling {

// ---- velocity profiles (paper eqs. 3.1 and 3.3) ----------------------------------------------
struct BagnoldBulk {
  double I_bar = 0, phi_bar = 0, theta_deg = 0, h = 0;  // h: z of the uppermost data point
  // The paper fixes I_bar at the bulk mean of I. With free_I_bar the fits add a parameter
  // "I_bar" (started at I_bar): use it when the bulk I is not consistent with the curvature
  // of u (e.g. P(z) vanishing above the uppermost point), which otherwise leaks into z_c.
  bool free_I_bar = false;
};
// (2/3) I sqrt(phi cos theta) [h^1.5 - (h - z)^1.5]
double bagnold_velocity(double z, const BagnoldBulk& b);
// u_Bag1 = u_b1 + bagnold_velocity (one parameter u_b1; plus I_bar when b.free_I_bar).
FitResult fit_u_bag1(std::span<const double> z, std::span<const double> u, std::span<const double> sigma,
                     const BagnoldBulk& b, const FitOptions& o = {});
// u_Bag2 = u_b2 + du (1 - exp(-z/z_c)) + bagnold_velocity; z_c > 0. Started from
// z_c = 0.3, 1 and 3 (u_b2, du from the linear least squares at that z_c); the best
// converged start is returned. Parameters u_b2, du, z_c (and I_bar when b.free_I_bar).
FitResult fit_u_bag2(std::span<const double> z, std::span<const double> u, std::span<const double> sigma,
                     const BagnoldBulk& b, const FitOptions& o = {});

// Automatic separation of basal layer, bulk and saltating top (docs/fits.md):
//   top: z > h - top_exclusion;  bulk: z_lo <= z <= h - top_exclusion;  basal: z < z_lo,
//   z_lo = max(bulk_min, basal_factor z_c) from the u_Bag2 fit, iterated with I_bar and
//   phi_bar (means over the bulk) until the bulk rows stop changing.
struct LayerSelection {
  double bulk_min = 3.0;       // the bulk never starts below this (d)
  double top_exclusion = 3.0;  // rows within this of the top are neither bulk nor basal
  double basal_factor = 3.0;   // h_b = basal_factor z_c (paper: 3)
  int max_iterations = 10;
  bool free_I_bar = false;     // see BagnoldBulk::free_I_bar
};
struct VelocityProfileAnalysis {
  double theta_deg = 0, h = 0, I_bar = 0, phi_bar = 0;
  FitResult bag1, bag2;
  double u_b1 = 0, u_b1_err = 0, u_b2 = 0, u_b2_err = 0, h_b = 0, h_b_err = 0;  // h_b = 3 z_c
  double z_bulk_lo = 0, z_bulk_hi = 0;
  std::vector<bool> bulk, basal;  // per profile row
  int iterations = 0;
  bool converged = false;  // both fits converged and the bulk rows settled
  // Consistency check of the fixed-I_bar recipe: I_bar fitted to the bulk velocities (u_Bag1
  // with I_bar free) against the bulk mean of I. When they differ by more than 3 standard
  // errors and 1%, h_b from the fixed-I_bar u_Bag2 is unreliable (the misfit leaks into z_c):
  // rerun with LayerSelection::free_I_bar. docs/fits.md shows an example (h_b 31.7 vs 3.06).
  double I_bar_fit = 0, I_bar_fit_err = 0;
  bool I_bar_consistent = true;
};
// errors: standard errors of u used as sigma when all are finite and > 0 (else unweighted).
// Throws FitError when fewer than 3 rows form the bulk.
VelocityProfileAnalysis analyse_velocity_profile(const continuum::Profile& p, const ProfileErrors* errors,
                                                 double theta_deg, const LayerSelection& sel = {},
                                                 const FitOptions& o = {});

// ---- pointwise laws (pooled data, e.g. bulk or basal rows of several runs) -------------------
// sqrt(T) = alpha gammadot d (through the origin); sigma_T (of T) may be empty.
FitResult fit_alpha(std::span<const double> gammadot, std::span<const double> T,
                    std::span<const double> sigma_T = {}, const FitOptions& o = {});
// mu = mu_s + (mu_inf - mu_s)/(I0/I + 1)  (continuum::mu_of_I), I0 > 0.
FitResult fit_mu_of_I(std::span<const double> I, std::span<const double> mu,
                      std::span<const double> sigma = {}, const FitOptions& o = {});
// phi = phi_c - kappa I.
FitResult fit_phi_of_I_linear(std::span<const double> I, std::span<const double> phi,
                              std::span<const double> sigma = {}, const FitOptions& o = {});
// phi = phi_c/(kappa' I + 1)^3; phi_c fixed at the given value (the paper's use: phi_c from the
// linear fit of the bulk) or, when unset, fitted together with kappa'.
FitResult fit_phi_of_I_cubic(std::span<const double> I, std::span<const double> phi,
                             std::span<const double> sigma = {}, std::optional<double> phi_c_fixed = {},
                             const FitOptions& o = {});
// h_b/d = beta/sqrt(1 - e_n) (through the origin in 1/sqrt(1 - e_n)).
FitResult fit_beta(std::span<const double> e_n, std::span<const double> h_b,
                   std::span<const double> sigma = {}, const FitOptions& o = {});
// h_stop/d = A (tan theta2 - tan theta)/(tan theta - tan theta1), angles in degrees;
// theta1 < min theta and theta2 > max theta of the data.
FitResult fit_hstop(std::span<const double> theta_deg, std::span<const double> h_stop,
                    std::span<const double> sigma = {}, const FitOptions& o = {});

// ---- Navier slip law over a set of runs (paper eqs. 3.4-3.5) ---------------------------------
struct SlipRun {
  double R_a = 0;
  double mu = 0;        // tan theta (= tau/P in steady flow)
  double mu_pw = 0.5;   // particle-wall friction
  double l_s = 0;       // u_b/(gammadot_b d)
  double l_s_err = 0;   // standard error; <= 0 or NaN: unweighted fit
};
struct SlipLawFit {
  FitResult flat;       // a, b, c from the flat-base runs (R_a = 0): l_s0 = a (x/(c - x))^b, x = mu/mu_pw, c > max x
  FitResult roughness;  // R_a_cr from the rough runs: l_s = l_s0(x) max(0, 1 - R_a/R_a_cr)
  continuum::SlipLawParameters parameters() const;
};
// Two steps, as in the paper: the flat fit needs >= 3 flat runs, the roughness fit >= 1 rough
// run; l_s0 enters the second step at the fitted a, b, c (its uncertainty is not propagated).
SlipLawFit fit_slip_law(std::span<const SlipRun> runs, const FitOptions& o = {});

// ---- all laws over a set of runs (what `basalt fit` calls) -----------------------------------
struct RunProfile {
  std::string name;
  continuum::Profile profile;
  ProfileErrors errors;  // empty columns: unweighted fits
  double theta_deg = 0;
  double R_a = std::numeric_limits<double>::quiet_NaN();  // NaN: not used for the slip law
  double mu_pw = 0.5;
  double e_n = std::numeric_limits<double>::quiet_NaN();  // NaN: not used for beta
};
struct RunAnalysis {
  std::string name;
  bool ok = false;       // the velocity profile analysis ran (it may still not have converged)
  std::string message;   // why not, when !ok
  VelocityProfileAnalysis analysis;
  double l_s = 0, l_s_err = 0;  // u_b/(gammadot_b d) of the lowest row
};
// Points that went into one pooled fit (y_err empty when unweighted).
struct FitData {
  std::vector<double> x, y, y_err;
};
struct LawFits {
  std::vector<RunAnalysis> runs;
  // The pooled points: alpha (gammadot, sqrt T), mu(I) (I, mu), phi(I) linear and cubic (I, phi),
  // flat-base slip (mu/mu_pw, l_s), rough slip (R_a, l_s), beta (e_n, h_b).
  FitData alpha_data, mu_data, phi_linear_data, phi_cubic_data, slip_flat_data, slip_rough_data, beta_data;
  double slip_rough_mu_ratio = 0;  // mean mu/mu_pw of the rough runs (for the plotted curve)
  FitResult alpha;            // all rows below the saltating top with gammadot, T > 0
  FitResult mu_of_I;          // bulk rows
  FitResult phi_of_I_linear;  // bulk rows
  FitResult phi_of_I_cubic;   // bulk and basal rows, phi_c fixed at the linear fit's (free if that failed)
  SlipLawFit slip;            // runs with R_a given
  FitResult beta;             // runs with e_n given and a converged u_Bag2 fit
};
// Runs whose analysis throws (too thin) are reported in runs[k].message and left out.
LawFits fit_laws(std::span<const RunProfile> runs, const LayerSelection& sel = {}, const FitOptions& o = {});

// For the figures of `basalt fit`: one CSV text per law ("alpha", "mu_I", "phi_I_linear",
// "phi_I_cubic", "slip_flat", "slip_roughness", "beta") with the header kind,x,y,y_err and rows
// kind = data (the pooled points) and kind = fit (200 points of the fitted curve, when converged;
// for slip_roughness x is R_a and the curve is drawn at the mean mu of the rough runs).
std::vector<std::pair<std::string, std::string>> law_fits_plot_csv(const LawFits& f);

}  // namespace basalt::coupling
