// Coarse-graining of particle data into depth profiles (docs/coarse-graining.md).
//
// Input per sample: plain arrays (structure of arrays) of the flow particles and, optionally, a
// list of contacts, so that the DEM's sampling hook and the dump reader feed the same code.
// Output: a time-averaged, dimensionless continuum::Profile with per-column standard errors.
//
// Geometry: x down-slope, z normal to the base, z = 0 the apparent base surface; the box is
// periodic in x and y (area Lx Ly). Depth points are the centres of slabs [k dz, (k+1) dz),
// k = 0, 1, ...; with dz = d the lowest point is z = 0.5 d, as in the paper.
//
// Two averaging methods share one set of per-point weights omega_ip (units 1/m):
//  * slab:   omega_ip = (V_ip / V_i) / dz, V_ip the exact sphere-slab intersection volume;
//  * kernel: omega_ip = (1/V_i) int A_i(s) psi_w(z_p - z_i - s) ds, the sphere's cross-section
//            A_i(s) = pi (R_i^2 - s^2) convolved with a Gaussian psi_w of width w (Weinhart et
//            al. 2012), mirrored at z = 0 so that no mass leaks into the base.
// Fields at point p (A = Lx Ly):
//   phi = sum V_i omega_ip / A,   rho = sum m_i omega_ip / A,   u = sum m_i omega_ip v_i / sum m_i omega_ip,
//   T_ab = [ K_ab - (du_a/dz)(du_b/dz) S_zz ] / D,   T = (T_xx + T_yy + T_zz)/3,
// with, per sample, W_i = m_i omega_ip, K_ab = sum W_i (v_ia - u_a)(v_ib - u_b) about the
// sample's own point mean, S_zz = sum W_i (z_i - zbar)^2 (in-point spread of centres) and
// D = sum W - sum W^2 / sum W (the unbiased normaliser of a weighted variance).
// Stress (compression positive): sigma_ab = rho T_ab + (1/A) sum_c f_a r_b lambda_cp, with f the
// force on particle i from j, r = x_i - x_j the branch vector and lambda_cp the share of the
// branch in slab p (fraction of its length) or the line integral of the Gaussian along it.
// P = sigma_zz, tau = -sigma_xz (> 0 when the base resists down-slope flow), mu = tau/P,
// gammadot = du_x/dz (central differences, one-sided at the ends), I = gammadot d/sqrt(P/rho_p).
// See docs/coarse-graining-fields.md for the derivations and the reasons for each choice.
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <span>
#include <vector>

#include "basalt/continuum/profile.hpp"
#include "basalt/coupling/block_average.hpp"

namespace basalt::coupling {

using Vec3 = std::array<double, 3>;

// ---- geometry (SI or any consistent length unit) ---------------------------------------------
// Exact volume of the part of a sphere (centre height zc, radius R) with a <= z <= b:
// V = F(clamp(b - zc)) - F(clamp(a - zc)),  F(s) = pi (R^2 s - s^3/3),  clamp to [-R, R].
double sphere_slab_volume(double zc, double R, double a, double b);
// Gaussian-smoothed share density (1/length) of a sphere at height t below the evaluation point:
// (1/V) int_{-R}^{R} pi (R^2 - s^2) psi_w(t - s) ds, closed form with erf and exp. Integrates
// to 1 over t. Tends to the normalised cross-section as w -> 0 and to psi_w(t) as R -> 0.
double sphere_kernel_density(double t, double R, double w);
// Fraction of the length of the segment z0 -> z1 that lies in [a, b); a horizontal segment
// (z0 == z1) counts wholly in the slab that contains it.
double segment_fraction_in_slab(double z0, double z1, double a, double b);
// Line integral int_0^1 psi_w(z - z0 - s (z1 - z0)) ds of the Gaussian along a segment.
double segment_kernel_density(double z, double z0, double z1, double w);

// ---- inputs ----------------------------------------------------------------------------------
struct Box {
  double Lx = 0, Ly = 0;  // periodic lengths (m)
  double area() const { return Lx * Ly; }
};

// Flow particles of one sample, SI units. All spans have the same length.
struct ParticleSample {
  std::span<const double> x, y, z;     // centres (m); z = 0 at the apparent base surface
  std::span<const double> vx, vy, vz;  // velocities (m/s)
  std::span<const double> radius;      // (m)
  std::span<const double> mass;        // (kg)
  std::size_t size() const { return z.size(); }
};

// One contact, counted once. For a flow-flow pair, i is either particle, force the force on i
// from the other and branch = x_i - x_j (minimum image in x and y). For a base contact
// (base = true), i is the flow particle, force the force on it from the base particle or the
// flat wall, and branch = x_i minus the base particle's centre (minimum image) or minus the
// contact point on the wall. The branch starts at z_i - branch[2].
struct ContactSample {
  std::size_t i = 0;
  Vec3 force{};   // N
  Vec3 branch{};  // m
  bool base = false;
};

// Branch x_i - x_j with the minimum-image convention in the periodic x and y.
Vec3 minimum_image_branch(const Vec3& xi, const Vec3& xj, const Box& box);

// Scales of the dimensionless output (docs/user-guide.md, "Outputs").
struct Scales {
  double d = 0;       // mean flow-particle diameter (m)
  double rho_p = 0;   // particle density (kg/m^3)
  double g = 9.81;    // m/s^2
};

enum class Averaging { slab, gaussian_kernel };

struct CoarseGrainSettings {
  Averaging method = Averaging::slab;
  double bin_width = 1.0;      // slab thickness dz (and point spacing), in d
  std::size_t n_points = 0;    // number of depth points; 0: from the first sample (see docs)
  double kernel_width = 0.5;   // Gaussian width w, in d (kernel method only)
  bool subtract_mean_shear = true;  // remove (du/dz)^2 S_zz from T (see header comment)
  double min_phi = 0.01;       // rows above the last point with phi >= min_phi are dropped
  std::size_t max_blocks = 4096;    // block-average memory (BlockAverager): samples kept individually
};

// ---- output ----------------------------------------------------------------------------------
struct CoarseGrainedProfile {
  continuum::Profile profile;  // dimensionless, docs/user-guide.md "Outputs" (rows trimmed at min_phi)
  ProfileErrors errors;        // standard errors of every column
  std::vector<double> Txx, Tyy, Tzz, Txx_err, Tyy_err, Tzz_err;  // T components, g d
  std::vector<double> P_contact, tau_contact;  // contact parts of P and tau (rho_p g d)
  std::vector<double> uy, uz, uy_err, uz_err;  // the other velocity components (sqrt(g d))
  // Other stress components (rho_p g d, compression positive): the normal stresses and
  // tau_zx = -sigma_zx, the transpose of tau (the contact part f r^T is not symmetric sample
  // by sample; tau_zx = tau on average when the particles' torques balance).
  std::vector<double> sigma_xx, sigma_yy, tau_zx, sigma_xx_err, sigma_yy_err, tau_zx_err;
  double h = 0;  // flow thickness h/d: z of the uppermost row
  // Mean traction of the base on the flow per unit base area (rho_p g d): tau_base > 0 resists
  // down-slope flow, P_base > 0 pushes up; mu_w = tau_base / P_base. NaN without base contacts.
  double tau_base = 0, tau_base_err = 0, P_base = 0, P_base_err = 0, mu_w = 0, mu_w_err = 0;
  // Whole-layer means (sums over every slab, so every particle mass above z = 0 counts):
  // mass flux q = sum m v_x / (L W) in rho_p d sqrt(g d), hold-up M = particle volume per base
  // area in d, and the mass-weighted mean velocity u_layer = sum m v_x / sum m in sqrt(g d)
  // (continuum::summarize's u_mean is the trapezoid rule over the rows; the two differ by the
  // discretisation). Standard errors by the same block jackknife as the profile columns.
  double mass_flux = 0, mass_flux_err = 0, hold_up = 0, hold_up_err = 0, u_layer = 0, u_layer_err = 0;
  // Integrated autocorrelation times in samples (BlockedEstimate::tau_int): of the mass flux and
  // per row of u, T and phi; block_mass_flux: samples per jackknife block of the flux's error.
  double tau_mass_flux = 0;
  std::size_t block_mass_flux = 0;
  bool mass_flux_converged = false;  // the block length rule was met for the flux's error
  std::vector<double> tau_u, tau_T, tau_phi;
  std::size_t n_samples = 0;
  std::size_t longest_block = 0;  // samples per jackknife block, largest over all columns
  std::size_t fewest_blocks = 0;  // jackknife blocks behind an error, fewest over all columns
                                  // (z-scores follow Student's t with fewest_blocks - 1 dof)
  bool errors_converged = true;   // the block length rule was met for every column (each
                                  // block >= 10 integrated correlation times, >= 8 blocks)
  std::size_t clipped_particles = 0;  // particle-samples that reached above the top point
};

// Accumulates samples one at a time; memory does not grow with the number of samples.
class ProfileAccumulator {
 public:
  ProfileAccumulator(const Box& box, const Scales& scales, const CoarseGrainSettings& settings);
  ~ProfileAccumulator();
  ProfileAccumulator(ProfileAccumulator&&) noexcept;
  ProfileAccumulator& operator=(ProfileAccumulator&&) noexcept;

  // Adds one sample; contacts may be empty (then the stress is the kinetic part only).
  // Throws std::invalid_argument on inconsistent spans or a contact index out of range.
  void add_sample(const ParticleSample& particles, std::span<const ContactSample> contacts = {});

  std::size_t samples() const;
  std::size_t n_points() const;  // 0 until the first sample when settings.n_points == 0

  // Time-averaged profile with standard errors; throws std::runtime_error without samples.
  CoarseGrainedProfile result() const;

  // Everything the samples so far have accumulated, as bytes (checkpoints of an averaging
  // window); restore_state() takes them back into an accumulator made with the same box,
  // scales and settings, so that further samples give what an uninterrupted one would, and
  // throws std::runtime_error, naming `what`, on bytes that are not such a state.
  std::string state() const;
  void restore_state(const std::string& bytes, const std::string& what);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The profile as a "dem" ModelResult for summary_json(): summary from continuum::summarize()
// with h = profile.h and the basal point at the lowest row; h_b as given (e.g. 3 z_c of the
// u_Bag2 fit, NaN when unknown).
continuum::ModelResult dem_model_result(const CoarseGrainedProfile& cg, double h_b);

}  // namespace basalt::coupling
