// Block averaging: honest standard errors for uncorrelated and correlated series, bounded
// memory, errors of functions of means; the base energy balance helper.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "basalt/coupling/base_energy.hpp"
#include "basalt/coupling/block_average.hpp"

using namespace basalt::coupling;

TEST(FieldsBlockAverage, ConstantSeriesHasZeroError) {
  BlockAverager b(2, 64);
  for (int i = 0; i < 1000; ++i) {
    const double s[2] = {3.0, -1.5};
    b.add(s);
  }
  const auto e = b.estimate_channels();
  EXPECT_DOUBLE_EQ(e.value[0], 3.0);
  EXPECT_DOUBLE_EQ(e.value[1], -1.5);
  EXPECT_NEAR(e.error[0], 0.0, 1e-14);
  EXPECT_LE(b.stored_blocks(), 64u);
}

TEST(FieldsBlockAverage, MemoryIsBoundedAndMeanUsesAllSamples) {
  BlockAverager b(1, 16);
  double sum = 0;
  for (int i = 0; i < 1001; ++i) {
    const double v = i;
    sum += v;
    b.add(std::span<const double>(&v, 1));
    ASSERT_LT(b.stored_blocks(), 16u);
  }
  EXPECT_DOUBLE_EQ(b.mean()[0], sum / 1001.0);
  EXPECT_EQ(b.samples(), 1001u);
}

// AR(1) series x_t = r x_{t-1} + e_t: var(mean) = s^2/(1-r^2) (1+r)/(1-r) / N for large N
// (integrated autocorrelation 2 tau_int = (1+r)/(1-r) = 19 at r = 0.9). Over many independent
// realisations the z-scores (mean - 0)/error must have unit variance.
static double zscore_variance(double r, int realisations, int n, std::size_t max_blocks,
                              double* naive_variance) {
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> N01;
  double zz = 0, zn = 0;
  for (int k = 0; k < realisations; ++k) {
    BlockAverager b(1, max_blocks);
    double x = N01(rng) / std::sqrt(1 - r * r), s = 0, s2 = 0;
    for (int t = 0; t < n; ++t) {
      x = r * x + N01(rng);
      b.add(std::span<const double>(&x, 1));
      s += x, s2 += x * x;
    }
    const auto e = b.estimate_channels();
    zz += e.value[0] * e.value[0] / (e.error[0] * e.error[0]);
    const double naive = std::sqrt((s2 / n - (s / n) * (s / n)) / (n - 1));
    zn += e.value[0] * e.value[0] / (naive * naive);
  }
  if (naive_variance) *naive_variance = zn / realisations;
  return zz / realisations;
}

TEST(FieldsBlockAverage, UncorrelatedZScoresHaveUnitVariance) {
  const double v = zscore_variance(0.0, 400, 2000, 1024, nullptr);
  RecordProperty("zscore_variance", std::to_string(v));
  EXPECT_GT(v, 0.8);
  EXPECT_LT(v, 1.3);
}

TEST(FieldsBlockAverage, CorrelatedZScoresHaveUnitVarianceNaiveDoNot) {
  double naive = 0;
  const double v = zscore_variance(0.9, 400, 20000, 1024, &naive);
  RecordProperty("zscore_variance", std::to_string(v));
  RecordProperty("naive_zscore_variance", std::to_string(naive));
  EXPECT_GT(v, 0.8);
  EXPECT_LT(v, 1.35);
  EXPECT_GT(naive, 10.0);  // the naive error is sqrt(19) too small
}

// Exact variance of the mean of n consecutive values of a stationary AR(1) series
// x_t = r x_{t-1} + e_t, var(e) = 1: sigma^2 = 1/(1 - r^2), rho(t) = r^|t|,
// var(mean) = (sigma^2/n) [ (1+r)/(1-r) - 2 r (1 - r^n) / (n (1-r)^2) ].
static double ar1_variance_of_mean(double r, double n) {
  const double s2 = 1.0 / (1.0 - r * r);
  return s2 / n * ((1 + r) / (1 - r) - 2 * r * (1 - std::pow(r, n)) / (n * (1 - r) * (1 - r)));
}

// Standard error from fixed blocks of `block` samples (sample standard deviation of the block
// means / sqrt(number of blocks)): what the profile errors of the default scene used (32-sample
// blocks: 300 samples and at least 8 blocks).
static double fixed_block_error(const std::vector<double>& x, std::size_t block) {
  const std::size_t nb = x.size() / block;
  std::vector<double> m(nb, 0.0);
  for (std::size_t b = 0; b < nb; ++b) {
    for (std::size_t i = 0; i < block; ++i) m[b] += x[b * block + i];
    m[b] /= static_cast<double>(block);
  }
  double mean = 0, ss = 0;
  for (double v : m) mean += v;
  mean /= static_cast<double>(nb);
  for (double v : m) ss += (v - mean) * (v - mean);
  return std::sqrt(ss / static_cast<double>(nb - 1) / static_cast<double>(nb));
}

struct ErrorCheck {
  double rms_ratio = 0;        // sqrt(<SE^2>) / exact SE over the realisations
  double rms_ratio_fixed = 0;  // the same for fixed blocks of 32 samples
  double zscore_variance = 0;  // <(mean/SE)^2>
  double mean_tau = 0;         // mean reported tau_int (samples)
  double mean_block = 0;       // mean block length used (samples)
  int converged = 0;           // realisations with plateau = true
};

static ErrorCheck check_ar1(double r, std::size_t n, int realisations, std::size_t max_blocks,
                            std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> N01;
  ErrorCheck c;
  const double exact = ar1_variance_of_mean(r, static_cast<double>(n));
  std::vector<double> x(n);
  for (int k = 0; k < realisations; ++k) {
    BlockAverager b(1, max_blocks);
    double v = N01(rng) / std::sqrt(1 - r * r);  // stationary start
    for (std::size_t t = 0; t < n; ++t) {
      x[t] = v;
      b.add(std::span<const double>(&v, 1));
      v = r * v + N01(rng);
    }
    const auto e = b.estimate_channels();
    c.rms_ratio += e.error[0] * e.error[0] / exact;
    const double f = fixed_block_error(x, 32);
    c.rms_ratio_fixed += f * f / exact;
    c.zscore_variance += e.value[0] * e.value[0] / (e.error[0] * e.error[0]);
    c.mean_tau += e.tau_int[0];
    c.mean_block += static_cast<double>(e.block_samples[0]);
    c.converged += e.plateau[0] ? 1 : 0;
  }
  const double R = realisations;
  c.rms_ratio = std::sqrt(c.rms_ratio / R);
  c.rms_ratio_fixed = std::sqrt(c.rms_ratio_fixed / R);
  c.zscore_variance /= R;
  c.mean_tau /= R;
  c.mean_block /= R;
  return c;
}

// The block length rule against the exact error of the mean ("standard errors from
// block averaging"): AR(1) series with tau_int = (1/2)(1+r)/(1-r) = 49.5 and 199.5 samples,
// 2^15 and 2^16 samples (660 and 330 tau_int), 200 realisations each; the first with every
// sample stored (max_blocks = N), the second with stored blocks of 64 samples (max_blocks =
// 1024, pairwise merging active). Tolerance: the RMS of the reported error is within 10 % of the
// exact standard error (expected 2.5-5 % low from blocks of 10-20 tau_int, plus ~2 % sampling
// noise of the RMS over 200 realisations). The z-scores follow Student's t with the number of
// blocks minus one (>= 15 blocks here: variance <= 1.15, ~1.25 with the 5 % low error), and the
// mean of z^2 over 200 realisations scatters by ~0.15: bound 1.7. Fixed blocks of 32 samples,
// the blocks behind the default scene's published errors, give 0.51 and 0.28 of the exact error
// here (about sqrt(32 / (2 tau_int))) and fail the same 10 % tolerance.
TEST(FieldsBlockAverage, ReportedErrorMatchesTheExactErrorOfCorrelatedSeries) {
  struct Case { double r; std::size_t n, max_blocks; };
  for (const Case& k : {Case{0.98, std::size_t{1} << 15, std::size_t{1} << 15},
                        Case{0.995, std::size_t{1} << 16, 1024}}) {
    const double tau = 0.5 * (1 + k.r) / (1 - k.r);
    const ErrorCheck c = check_ar1(k.r, k.n, 200, k.max_blocks, 2024);
    std::printf("AR(1) r = %.3f, tau_int = %.1f samples, N = %zu, max_blocks %zu: RMS SE / exact "
                "%.3f (fixed 32-sample blocks %.3f), z variance %.3f, mean tau_int estimate %.1f, "
                "mean block %.0f samples, converged %d/200\n",
                k.r, tau, k.n, k.max_blocks, c.rms_ratio, c.rms_ratio_fixed, c.zscore_variance,
                c.mean_tau, c.mean_block, c.converged);
    RecordProperty("rms_ratio_tau" + std::to_string(static_cast<int>(tau)), std::to_string(c.rms_ratio));
    RecordProperty("rms_ratio_fixed32_tau" + std::to_string(static_cast<int>(tau)), std::to_string(c.rms_ratio_fixed));
    EXPECT_NEAR(c.rms_ratio, 1.0, 0.10) << "tau_int = " << tau;
    EXPECT_GT(c.zscore_variance, 0.8);
    EXPECT_LT(c.zscore_variance, 1.7);
    EXPECT_GE(c.converged, 190);
    EXPECT_GE(c.mean_block, 10 * tau);  // blocks of at least 10 tau_int
    if (k.max_blocks >= k.n)
      EXPECT_NEAR(c.mean_tau, tau, 0.15 * tau);  // the blocking estimate of tau_int
    else
      EXPECT_GT(c.mean_tau, 0.9 * tau);  // stored blocks of several samples: an upper bound
    // Against fixed blocks of 32 samples, which underestimate the error by far on the same series.
    EXPECT_LT(c.rms_ratio_fixed, 0.9) << "tau_int = " << tau;
  }
}

// A slow component of small variance under fast noise (AR(1) r = 0.9, sd 0.05, plus white
// noise of sd 0.2: the slow part is 6 % of the variance but 54 % of the variance of the mean).
// The blocking curve at short blocks sees mostly the white noise (tau(8) ~ 0.8): the test
// B >= 10 tau(B) alone stops at 8-16 samples and the errors are ~20 % low (z variance 1.5,
// measured); with the Lee-Needs-Towler condition as well the blocks are ~36 samples and the
// z variance is 1.13 (400 realisations of 4000 samples; t with ~100 blocks: 1.02).
TEST(FieldsBlockAverage, SlowComponentUnderFastNoise) {
  const double r = 0.9;
  std::mt19937_64 rng(77);
  std::normal_distribution<double> N01;
  double zz = 0;
  const int R = 400;
  for (int k = 0; k < R; ++k) {
    BlockAverager b(1, 4096);
    double v = 0.05 * N01(rng);
    for (int t = 0; t < 4000; ++t) {
      v = r * v + 0.05 * std::sqrt(1 - r * r) * N01(rng);
      const double x = v + 0.2 * N01(rng);
      b.add(std::span<const double>(&x, 1));
    }
    const auto e = b.estimate_channels();
    zz += e.value[0] * e.value[0] / (e.error[0] * e.error[0]);
  }
  RecordProperty("zscore_variance", std::to_string(zz / R));
  EXPECT_GT(zz / R, 0.8);
  EXPECT_LT(zz / R, 1.35);
}

// A run too short for its correlation time is flagged, not silently given a small error:
// tau_int = 49.5 samples, 300 samples (the default scene's 3 s at 0.01 s) allow 37 samples per
// block with 8 blocks, far below the 495 the rule asks for.
TEST(FieldsBlockAverage, TooShortRunIsFlagged) {
  const ErrorCheck c = check_ar1(0.98, 300, 100, 1024, 99);
  std::printf("AR(1) tau_int = 49.5, N = 300: converged %d/100, RMS SE / exact %.3f\n",
              c.converged, c.rms_ratio);
  EXPECT_LE(c.converged, 5);
  EXPECT_LT(c.rms_ratio, 0.8);  // a lower bound, as documented
}

TEST(FieldsBlockAverage, ErrorOfARatioByJackknife) {
  // y/x with x, y independent normal: delta-method error of the ratio of means.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> X(10.0, 1.0), Y(5.0, 1.0);
  BlockAverager b(2, 256);
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const double s[2] = {X(rng), Y(rng)};
    b.add(s);
  }
  const auto e = b.estimate([](std::span<const double> m) { return std::vector<double>{m[1] / m[0]}; });
  const double expected = std::sqrt((1.0 / 100.0 + 25.0 / 10000.0) / n);  // var(y/x) ~ (sy^2 + r^2 sx^2)/x^2
  EXPECT_NEAR(e.value[0], 0.5, 4 * expected);
  EXPECT_NEAR(e.error[0], expected, 0.3 * expected);
}

TEST(FieldsBaseEnergy, RatesPerAreaInDimensionlessUnits) {
  Scales s{0.005, 2650.0, 9.81};
  const double area = 0.1 * 0.05, unit = s.rho_p * std::pow(s.g * s.d, 1.5);
  BaseEnergyAccumulator acc(area, s);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noiseW(0.0, 0.2e-3), noiseD(0.0, 0.1e-3);
  const double dt = 0.01, W = 2.0e-3, D = 1.5e-3;  // J per interval
  for (int i = 0; i < 3000; ++i) acc.add_sample(W + noiseW(rng), D + noiseD(rng), dt);
  const auto r = acc.result();
  const double W_expected = W / dt / area / unit, D_expected = D / dt / area / unit;
  EXPECT_NEAR(r.W_base, W_expected, 4 * r.W_base_err);
  EXPECT_NEAR(r.D_base, D_expected, 4 * r.D_base_err);
  EXPECT_NEAR(r.Q_base, W_expected - D_expected, 4 * r.Q_base_err);
  const double se_W = 0.2e-3 / std::sqrt(3000.0) / dt / area / unit;
  EXPECT_NEAR(r.W_base_err, se_W, 0.3 * se_W);
  EXPECT_THROW(acc.add_sample(1, 1, 0), std::invalid_argument);
}
