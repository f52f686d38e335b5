// Coarse-graining: exact geometry, lattices of known phi, imposed velocity profiles with noise
// of known variance (u, gammadot, T within their standard errors, z-scores of unit variance),
// and agreement of kernel and slab methods.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <vector>

#include "basalt/coupling/coarse_grain.hpp"

using namespace basalt::coupling;
constexpr double pi = std::numbers::pi;

// ---- geometry --------------------------------------------------------------------------------
TEST(FieldsGeometry, SphereSlabVolumesAreExactCaps) {
  const double R = 0.7, V = 4.0 / 3.0 * pi * R * R * R;
  EXPECT_NEAR(sphere_slab_volume(0.0, R, -1, 1), V, 1e-14);
  EXPECT_NEAR(sphere_slab_volume(0.0, R, 0, 5), 0.5 * V, 1e-14);
  // Cap of height hc: pi hc^2 (3R - hc)/3.
  const double hc = 0.3;
  EXPECT_NEAR(sphere_slab_volume(0.0, R, R - hc, 2), pi * hc * hc * (3 * R - hc) / 3, 1e-14);
  // Slabs of any width partition the sphere.
  double sum = 0;
  for (int k = -5; k < 5; ++k) sum += sphere_slab_volume(0.123, R, 0.17 * k, 0.17 * (k + 1));
  EXPECT_NEAR(sum, V, 1e-14);
  EXPECT_EQ(sphere_slab_volume(0.0, R, 1.0, 2.0), 0.0);
}

TEST(FieldsGeometry, KernelDensityIntegratesToOneAndHasTheRightLimits) {
  const double R = 0.5;
  for (double w : {0.05, 0.3, 1.0}) {
    double sum = 0, h = 1e-3;
    for (double t = -8; t < 8; t += h) sum += sphere_kernel_density(t + 0.5 * h, R, w) * h;
    EXPECT_NEAR(sum, 1.0, 1e-6) << "w = " << w;
  }
  // w -> 0: normalised cross-section 3 (R^2 - t^2)/(4 R^3).
  EXPECT_NEAR(sphere_kernel_density(0.2, R, 1e-4), 3 * (R * R - 0.04) / (4 * R * R * R), 1e-6);
  // R -> 0: the Gaussian itself.
  const double w = 0.4, t = 0.3;
  EXPECT_NEAR(sphere_kernel_density(t, 1e-4, w), std::exp(-t * t / (2 * w * w)) / (std::sqrt(2 * pi) * w), 1e-6);
}

TEST(FieldsGeometry, SegmentSharesAndLineKernel) {
  EXPECT_DOUBLE_EQ(segment_fraction_in_slab(0.5, 2.5, 1.0, 2.0), 0.5);
  EXPECT_DOUBLE_EQ(segment_fraction_in_slab(2.5, 0.5, 0.0, 1.0), 0.25);
  EXPECT_DOUBLE_EQ(segment_fraction_in_slab(1.5, 1.5, 1.0, 2.0), 1.0);
  EXPECT_DOUBLE_EQ(segment_fraction_in_slab(2.0, 2.0, 1.0, 2.0), 0.0);  // half-open slabs
  double sum = 0, h = 1e-3;
  for (double z = -6; z < 8; z += h) sum += segment_kernel_density(z + 0.5 * h, 0.2, 1.4, 0.3) * h;
  EXPECT_NEAR(sum, 1.0, 1e-9);
  EXPECT_NEAR(segment_kernel_density(0.8, 0.8, 0.8, 0.3), 1.0 / (std::sqrt(2 * pi) * 0.3), 1e-12);
}

// ---- lattices --------------------------------------------------------------------------------
struct Particles {
  std::vector<double> x, y, z, vx, vy, vz, r, m;
  void add(double x_, double y_, double z_, double R, double mass, double u = 0, double v = 0, double w = 0) {
    x.push_back(x_), y.push_back(y_), z.push_back(z_), r.push_back(R), m.push_back(mass);
    vx.push_back(u), vy.push_back(v), vz.push_back(w);
  }
  ParticleSample sample() const { return {x, y, z, vx, vy, vz, r, m}; }
  void clear() { for (auto* c : {&x, &y, &z, &vx, &vy, &vz, &r, &m}) c->clear(); }
};

TEST(FieldsLattice, SimpleCubicPhiIsExactInTheBulk) {
  const double d = 0.005, R = d / 2, rho = 2650, mass = rho * 4.0 / 3.0 * pi * R * R * R;
  const int n = 4, layers = 12;
  Particles P;
  for (int k = 0; k < layers; ++k)  // layers offset by 0.3 d so that spheres straddle slabs
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) P.add((i + 0.5) * d, (j + 0.5) * d, (0.8 + k) * d, R, mass);
  ProfileAccumulator acc({n * d, n * d}, {d, rho, 9.81}, {});
  acc.add_sample(P.sample());
  const auto r = acc.result();
  // Slabs [1, 12) d lie inside the lattice [0.3, 12.3] d: one period each.
  for (std::size_t b = 1; b < 12; ++b) EXPECT_NEAR(r.profile.phi[b], pi / 6, 1e-10) << "slab " << b;
  EXPECT_LT(r.profile.phi[0], pi / 6);
  EXPECT_DOUBLE_EQ(r.profile.z[0], 0.5);
}

TEST(FieldsLattice, FccPhiIsExactInTheBulk) {
  // Conventional cell a = sqrt(2) d; (001) layers a/2 apart; slabs of thickness a/2.
  const double d = 1.0, R = 0.5, a = std::sqrt(2.0) * d;
  const int n = 3, cells = 8;
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  Particles P;
  for (int k = 0; k < cells; ++k)
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (const auto& b : basis) P.add((i + b[0]) * a, (j + b[1]) * a, 0.6 + (k + b[2]) * a, R, 1.0);
  CoarseGrainSettings s;
  s.bin_width = a / 2;
  ProfileAccumulator acc({n * a, n * a}, {d, 1.0 / (4.0 / 3.0 * pi * R * R * R), 1.0}, s);
  acc.add_sample(P.sample());
  const auto r = acc.result();
  const double phi_fcc = pi / (3 * std::sqrt(2.0));
  int checked = 0;
  for (std::size_t b = 0; b < r.profile.size(); ++b) {
    const double lo = static_cast<double>(b) * a / 2, hi = lo + a / 2;
    if (lo >= 0.6 - R && hi <= 0.6 + (cells - 0.5) * a + R) {
      EXPECT_NEAR(r.profile.phi[b], phi_fcc, 1e-10) << "slab " << b;
      ++checked;
    }
  }
  EXPECT_GE(checked, 12);
}

TEST(FieldsLattice, KernelPhiOnALatticeIsSmooth) {
  // A Gaussian of width w = 0.5 d damps the period-d lattice harmonic by exp(-2 pi^2 w^2) ~ 0.007.
  const double d = 1.0, R = 0.5;
  Particles P;
  for (int k = 0; k < 16; ++k)
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) P.add(i + 0.5, j + 0.5, 0.5 + k, R, 1.0);
  CoarseGrainSettings s;
  s.method = Averaging::gaussian_kernel;
  s.kernel_width = 0.5;
  s.bin_width = 0.25;
  ProfileAccumulator acc({4, 4}, {d, 1.0 / (pi / 6), 1.0}, s);
  acc.add_sample(P.sample());
  const auto r = acc.result();
  for (std::size_t b = 0; b < r.profile.size(); ++b) {
    if (r.profile.z[b] > 3 && r.profile.z[b] < 13) {
      EXPECT_NEAR(r.profile.phi[b], pi / 6, 5e-3);
    }
  }
}

// ---- imposed velocity profiles ---------------------------------------------------------------
// Particles of diameter 1 at uniformly random heights in [zlo, zhi], fresh every sample,
// velocity (u(z) + s N, s N, s N). Units: d = g = rho_p = 1, so profiles are in raw numbers.
struct Synthetic {
  std::function<double(double)> u;
  double sigma = 0.3, zlo = 0.5, zhi = 11.5, L = 8;
  int n = 300;
};

void fill(Particles& P, const Synthetic& S, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> X(0, S.L), Z(S.zlo, S.zhi);
  std::normal_distribution<double> N01;
  P.clear();
  const double m = pi / 6;
  for (int i = 0; i < S.n; ++i) {
    const double z = Z(rng);
    P.add(X(rng), X(rng), z, 0.5, m, S.u(z) + S.sigma * N01(rng), S.sigma * N01(rng), S.sigma * N01(rng));
  }
}

// Expected slab or kernel average of f over particle centres uniform in [zlo, zhi].
double expected_average(const std::function<double(double)>& f, const Synthetic& S, double zp, double dz,
                        bool kernel, double w) {
  double num = 0, den = 0;
  const int N = 20000;
  const double h = (S.zhi - S.zlo) / N;
  for (int k = 0; k < N; ++k) {
    const double zc = S.zlo + (k + 0.5) * h;
    const double om = kernel ? sphere_kernel_density(zp - zc, 0.5, w) + sphere_kernel_density(zp + zc, 0.5, w)
                             : sphere_slab_volume(zc, 0.5, zp - dz / 2, zp + dz / 2);
    num += om * f(zc), den += om;
  }
  return num / den;
}

CoarseGrainedProfile run(const Synthetic& S, int samples, std::uint64_t seed, const CoarseGrainSettings& s = {}) {
  std::mt19937_64 rng(seed);
  ProfileAccumulator acc({S.L, S.L}, {1.0, 1.0, 1.0}, s);
  Particles P;
  for (int k = 0; k < samples; ++k) {
    fill(P, S, rng);
    acc.add_sample(P.sample());
  }
  return acc.result();
}

// Linear and Bagnold-like profiles: interior bins z = 2.5 .. 8.5.
const Synthetic linear_flow{[](double z) { return 0.4 * z + 1.0; }};
const Synthetic bagnold_flow{[](double z) { return 0.5 + 0.2 * (std::pow(12.0, 1.5) - std::pow(12.0 - z, 1.5)); }};

void check_recovered(const Synthetic& S, const CoarseGrainedProfile& r, double* max_z) {
  std::vector<double> zs(r.profile.size());
  for (std::size_t b = 0; b < zs.size(); ++b) zs[b] = r.profile.z[b];
  *max_z = 0;
  for (std::size_t b = 2; b + 3 < r.profile.size(); ++b) {
    const double zp = r.profile.z[b];
    const double u_true = expected_average(S.u, S, zp, 1.0, false, 0);
    const double gd_true = (expected_average(S.u, S, zp + 1, 1.0, false, 0) -
                            expected_average(S.u, S, zp - 1, 1.0, false, 0)) / 2.0;
    const double T_true = S.sigma * S.sigma;
    const double zu = (r.profile.u[b] - u_true) / r.errors.u[b];
    const double zg = (r.profile.gammadot[b] - gd_true) / r.errors.gammadot[b];
    const double zT = (r.profile.T[b] - T_true) / r.errors.T[b];
    EXPECT_LT(std::abs(zu), 4.0) << "u at z = " << zp;
    EXPECT_LT(std::abs(zg), 4.0) << "gammadot at z = " << zp;
    EXPECT_LT(std::abs(zT), 4.0) << "T at z = " << zp;
    *max_z = std::max({*max_z, std::abs(zu), std::abs(zg), std::abs(zT)});
    for (const auto* c : {&r.Txx, &r.Tyy, &r.Tzz}) EXPECT_NEAR((*c)[b], T_true, 5 * r.errors.T[b] * std::sqrt(3.0));
    EXPECT_NEAR(r.uy[b], 0.0, 4 * r.uy_err[b]);
    EXPECT_NEAR(r.uz[b], 0.0, 4 * r.uz_err[b]);
    EXPECT_NEAR(r.sigma_xx[b], r.profile.phi[b] * r.Txx[b], 1e-12);
  }
}

TEST(FieldsProfile, LinearProfileRecoveredWithinErrors) {
  const auto r = run(linear_flow, 800, 1);
  double mz;
  check_recovered(linear_flow, r, &mz);
  RecordProperty("max_abs_zscore", std::to_string(mz));
  // Analytic values too: u = 0.4 z + 1, gammadot = 0.4, T = 0.09.
  EXPECT_NEAR(r.profile.gammadot[5], 0.4, 4 * r.errors.gammadot[5]);
  EXPECT_NEAR(r.profile.T[5], 0.09, 4 * r.errors.T[5]);
  EXPECT_TRUE(r.errors_converged);
}

TEST(FieldsProfile, BagnoldProfileRecoveredWithinErrors) {
  const auto r = run(bagnold_flow, 800, 2);
  double mz;
  check_recovered(bagnold_flow, r, &mz);
  RecordProperty("max_abs_zscore", std::to_string(mz));
}

TEST(FieldsProfile, ShearArtefactIsRemovedOnlyWhenAsked) {
  // Without the correction Txx carries (du/dz)^2 times the spread of centres in a slab.
  CoarseGrainSettings s;
  s.subtract_mean_shear = false;
  const Synthetic steep{[](double z) { return 1.5 * z; }, 0.3};
  const auto raw = run(steep, 400, 3, s);
  const auto cor = run(steep, 400, 3);
  const std::size_t b = 5;
  EXPECT_GT(raw.Txx[b] - 0.09, 10 * raw.Txx_err[b]);
  EXPECT_NEAR(cor.Txx[b], 0.09, 4 * cor.Txx_err[b]);
  // Tyy changes only by the square of the (noise) gradient of u_y: negligible.
  EXPECT_NEAR(raw.Tyy[b], cor.Tyy[b], 1e-4 * raw.Tyy[b]);
}

TEST(FieldsProfile, StandardErrorsAreHonest) {
  // z-scores of u, gammadot and T in the interior, over independent realisations.
  const int realisations = 60;
  double s2 = 0;
  int count = 0;
  for (int k = 0; k < realisations; ++k) {
    Synthetic S = bagnold_flow;
    S.n = 150;
    const auto r = run(S, 600, 100 + k);
    for (std::size_t b = 2; b + 3 < r.profile.size(); ++b) {
      const double zp = r.profile.z[b];
      const double u_true = expected_average(S.u, S, zp, 1.0, false, 0);
      const double gd_true = (expected_average(S.u, S, zp + 1, 1.0, false, 0) -
                              expected_average(S.u, S, zp - 1, 1.0, false, 0)) / 2.0;
      const double zs[3] = {(r.profile.u[b] - u_true) / r.errors.u[b],
                            (r.profile.gammadot[b] - gd_true) / r.errors.gammadot[b],
                            (r.profile.T[b] - S.sigma * S.sigma) / r.errors.T[b]};
      for (double z : zs) s2 += z * z, ++count;
    }
  }
  const double var = s2 / count;
  RecordProperty("zscore_variance", std::to_string(var));
  RecordProperty("zscores", std::to_string(count));
  EXPECT_GT(var, 0.8);
  EXPECT_LT(var, 1.3);
}

TEST(FieldsProfile, StandardErrorsAreHonestForCorrelatedSamples) {
  // DEM samples are correlated in time: here the whole flow carries a common velocity offset
  // that follows an AR(1) process with r = 0.9 (2 tau_int = 19 samples), like the slow
  // kinetic-energy oscillations of a chute. The blocking analysis must widen the errors of u
  // (the naive error would give a z-score variance of ~10 here). With ~10-20 jackknife blocks the
  // z-scores follow a t distribution (E z^2 = 1.1-1.25), and the bins of one realisation share
  // the offset, so the pooled variance has only ~60 independent entries: hence the wide band.
  const int realisations = 60, samples = 4000;
  const double r = 0.9, s_off = 0.05;
  double s2 = 0;
  int count = 0;
  for (int k = 0; k < realisations; ++k) {
    std::mt19937_64 rng(500 + k);
    std::normal_distribution<double> N01;
    Synthetic S = linear_flow;
    S.n = 40;
    ProfileAccumulator acc({S.L, S.L}, {1.0, 1.0, 1.0}, {});
    Particles P;
    double off = s_off * N01(rng);
    for (int t = 0; t < samples; ++t) {
      off = r * off + s_off * std::sqrt(1 - r * r) * N01(rng);
      fill(P, S, rng);
      for (double& v : P.vx) v += off;
      acc.add_sample(P.sample());
    }
    const auto res = acc.result();
    for (std::size_t b = 2; b + 3 < res.profile.size(); ++b) {
      const double u_true = expected_average(S.u, S, res.profile.z[b], 1.0, false, 0);
      s2 += std::pow((res.profile.u[b] - u_true) / res.errors.u[b], 2), ++count;
    }
  }
  const double var = s2 / count;
  RecordProperty("zscore_variance", std::to_string(var));
  EXPECT_GT(var, 0.7);
  EXPECT_LT(var, 1.6);
}

TEST(FieldsProfile, KernelAndSlabAgreeOnSmoothFields) {
  CoarseGrainSettings k;
  k.method = Averaging::gaussian_kernel;
  k.kernel_width = 0.5;
  const auto slab = run(linear_flow, 600, 4);
  const auto kern = run(linear_flow, 600, 4, k);
  ASSERT_EQ(slab.profile.size(), kern.profile.size());
  for (std::size_t b = 3; b + 4 < slab.profile.size(); ++b) {
    const double tol_u = 3 * std::hypot(slab.errors.u[b], kern.errors.u[b]);
    EXPECT_NEAR(slab.profile.u[b], kern.profile.u[b], tol_u) << "z = " << slab.profile.z[b];
    EXPECT_NEAR(slab.profile.phi[b], kern.profile.phi[b], 3 * std::hypot(slab.errors.phi[b], kern.errors.phi[b]));
    EXPECT_NEAR(slab.profile.T[b], kern.profile.T[b], 3 * std::hypot(slab.errors.T[b], kern.errors.T[b]));
    EXPECT_NEAR(slab.profile.gammadot[b], kern.profile.gammadot[b],
                3 * std::hypot(slab.errors.gammadot[b], kern.errors.gammadot[b]));
  }
  // And the kernel against its own expectation (mirrored weights).
  for (std::size_t b = 3; b + 4 < kern.profile.size(); ++b) {
    const double zp = kern.profile.z[b];
    EXPECT_NEAR(kern.profile.u[b], expected_average(linear_flow.u, linear_flow, zp, 1, true, 0.5),
                4 * kern.errors.u[b]);
  }
}

TEST(FieldsProfile, KineticPressureIsDensityTimesTzz) {
  const auto r = run(linear_flow, 400, 5);
  for (std::size_t b = 2; b + 3 < r.profile.size(); ++b) {
    // No contacts: P = rho Tzz with rho = phi rho_p (rho_p = 1); tau = -rho <v'x v'z> ~ 0.
    EXPECT_NEAR(r.profile.P[b], r.profile.phi[b] * r.Tzz[b], 1e-12);
    EXPECT_NEAR(r.profile.tau[b], 0.0, 4 * r.errors.tau[b]);
    EXPECT_DOUBLE_EQ(r.P_contact[b], 0.0);
  }
}

TEST(FieldsProfile, RejectsInconsistentInput) {
  ProfileAccumulator acc({1, 1}, {1, 1, 1}, {});
  std::vector<double> a{0.5}, b{0.5, 0.6}, r{0.5}, m{1};
  EXPECT_THROW(acc.add_sample({a, a, b, a, a, a, r, m}), std::invalid_argument);
  std::vector<double> z{0.5};
  ContactSample c;
  c.i = 3;
  std::vector<ContactSample> cs{c};
  EXPECT_THROW(acc.add_sample({a, a, z, a, a, a, r, m}, cs), std::invalid_argument);
  EXPECT_THROW(ProfileAccumulator({0, 1}, {1, 1, 1}, {}), std::invalid_argument);
  ProfileAccumulator empty({1, 1}, {1, 1, 1}, {});
  EXPECT_THROW(empty.result(), std::runtime_error);
}
