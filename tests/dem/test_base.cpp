// Bases: lattice fitting, R_a by periodic Delaunay triangulation, random bases, refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "basalt/dem/base.hpp"

using namespace basalt::dem;

namespace {
struct LatticeRow {
  double r, eps;
};
// The lattice rows of the paper's Table 1.
const LatticeRow kPaperRows[] = {
    {2, 0.006}, {2, 0.162}, {2, 0.299}, {2, 0.423}, {2, 0.537}, {2, 0.643}, {2, 0.743},
    {2, 0.927}, {2, 1.095}, {2, 1.250}, {5, 0.162}, {5, 0.643}, {0.67, 0.070}, {0.67, 0.164},
    {0.67, 0.250}, {2.5, 0.516}, {2.5, 1.033}, {1.67, 0.155}, {1.67, 0.549}};
constexpr double kD = 0.005;
}  // namespace

TEST(LatticeBase, MeasuredRoughnessEqualsFormulaForPaperRows) {
  for (const auto& row : kPaperRows) {
    const double d_b = kD / row.r;
    const LatticeFit fit = make_lattice_base(d_b, row.eps, 20 * kD, 10 * kD);
    const RoughnessStats s = measure_roughness(fit.layer, fit.L, fit.W, kD);
    const double expected = lattice_roughness(row.eps, row.r);
    std::printf("r = %4.2f eps = %.3f: box %.5f x %.5f m (%d x %d), R_a = %.12f (formula %.12f), "
                "std %.1e, %zu triangles, %s\n", row.r, row.eps, fit.L, fit.W, fit.n_x, fit.n_y,
                s.mean, expected, s.stddev, s.triangles, s.method.c_str());
    EXPECT_NEAR(s.mean, expected, 1e-10) << "r = " << row.r << ", eps = " << row.eps;
    EXPECT_LT(s.stddev, 1e-10);
    EXPECT_EQ(s.triangles, static_cast<std::size_t>(2 * fit.n_x * fit.n_y));
    // the fitted box differs from the requested one by less than half a lattice cell
    EXPECT_LE(std::abs(fit.L - 20 * kD), 0.5 * fit.spacing + 1e-15);
    EXPECT_LE(std::abs(fit.W - 10 * kD), fit.spacing * std::sqrt(3.0) / 2 + 1e-15);
  }
}

TEST(LatticeBase, SpacingFromRoughnessRoundTrips) {
  EXPECT_NEAR(lattice_spacing_for_roughness(0.25, 2.0), 0.299, 5e-4);
  for (double Ra : {0.15, 0.45, 0.75, 1.0}) {
    const double eps = lattice_spacing_for_roughness(Ra, 2.0);
    EXPECT_NEAR(lattice_roughness(eps, 2.0), Ra, 1e-14);
  }
}

TEST(LatticeBase, RefusesVoidFillingAndOverlap) {
  EXPECT_THROW(lattice_spacing_for_roughness(1.01, 2.0), std::invalid_argument);
  EXPECT_THROW(lattice_spacing_for_roughness(0.0, 2.0), std::invalid_argument);
  // r = 2: R_a(eps = 0) = 4/27 ~ 0.148, so R_a = 0.1 needs a negative epsilon
  EXPECT_THROW(lattice_spacing_for_roughness(0.10, 2.0), std::invalid_argument);
  EXPECT_THROW(make_lattice_base(0.0025, -0.1, 0.1, 0.05), std::invalid_argument);
}

TEST(LatticeBase, HolePassageDiameterFromTheBuiltLattice) {
  // The largest sphere through a hole, measured on the lattice make_lattice_base builds: the
  // circumcentre of three mutually neighbouring base spheres, its distance c to them, and a
  // sphere of radius c - d_b/2 touching all three in the base plane (+1 % on c for overlap).
  for (const auto& row : kPaperRows) {
    const double d_b = kD / row.r;
    const LatticeFit fit = make_lattice_base(d_b, row.eps, 20 * kD, 10 * kD);
    const auto& b = fit.layer;
    // spheres 0 and 1 (same row) and n_x (next row, shifted by half a spacing)
    const double cx = (b.x[0] + b.x[1] + b.x[fit.n_x]) / 3, cy = (b.y[0] + b.y[1] + b.y[fit.n_x]) / 3;
    const double c = std::hypot(b.x[0] - cx, b.y[0] - cy);
    EXPECT_NEAR(std::hypot(b.x[fit.n_x] - cx, b.y[fit.n_x] - cy), c, 1e-15);
    EXPECT_NEAR(lattice_hole_passage_diameter(d_b, row.eps), 2 * (1.01 * c - 0.5 * d_b), 1e-15)
        << "r = " << row.r << ", eps = " << row.eps;
  }
  // R_a = 1 is where the hole passes the mean sphere, d = r d_b (here with the 1 % allowance)
  for (double r : {0.67, 1.0, 2.0, 5.0}) {
    const double d_b = kD / r, eps = std::sqrt(3.0) / 2 * (1 + r) - 1;
    EXPECT_NEAR(lattice_hole_passage_diameter(d_b, eps), 1.01 * kD + 0.01 * d_b, 1e-15) << r;
  }
}

TEST(RandomBase, NoOverlapAndStableRoughnessAcrossSeeds) {
  // 0.40: random sequential addition; 0.56: the overlap relaxation (the paper's R_a = 0.24 row
  // at r = 2). Each: no overlap, the target count, the mean R_a = 1/(2 n A_m) exactly (Euler),
  // and a width of the R_a distribution that is a property of the generator, not of the seed
  // (seed-to-seed relative scatter below 15 %; measured over 20 seeds: 4 % and 9 %).
  const double d_b = kD / 2, L = 20 * kD, W = 10 * kD;
  constexpr int kSeeds = 6;
  for (double coverage : {0.40, 0.56}) {
    double sum = 0, sum2 = 0;
    for (int s = 0; s < kSeeds; ++s) {
      const BaseLayer b = make_random_base(d_b, coverage, L, W, 1000 + static_cast<std::uint64_t>(s));
      EXPECT_EQ(b.size(), static_cast<std::size_t>(std::lround(coverage * L * W / (M_PI * d_b * d_b / 4))));
      for (std::size_t i = 0; i < b.size(); ++i)
        for (std::size_t j = i + 1; j < b.size(); ++j) {
          double dx = b.x[i] - b.x[j], dy = b.y[i] - b.y[j];
          dx -= L * std::round(dx / L);
          dy -= W * std::round(dy / W);
          ASSERT_GE(dx * dx + dy * dy, d_b * d_b * (1 - 1e-12));
        }
      const RoughnessStats st = measure_roughness(b, L, W, kD);
      // same points through the other CGAL path: identical triangulation
      const RoughnessStats st2 = measure_roughness(b, L, W, kD, RoughnessMethod::images_3x3);
      EXPECT_EQ(st.method, "periodic_delaunay");
      EXPECT_NEAR(st.mean, st2.mean, 1e-12);
      EXPECT_NEAR(st.stddev, st2.stddev, 1e-12);
      EXPECT_EQ(st.triangles, st2.triangles);
      EXPECT_EQ(st.triangles, 2 * b.size());  // Euler: a periodic triangulation has 2N triangles
      const double A_m = 3 * std::sqrt(3.0) / 16 * 9 * d_b * d_b;  // r = 2
      EXPECT_NEAR(st.mean, L * W / (2.0 * static_cast<double>(b.size()) * A_m), 1e-9);
      sum += st.stddev;
      sum2 += st.stddev * st.stddev;
      std::printf("coverage %.2f seed %d: %zu spheres, R_a = %.4f +- %.4f (%zu triangles)\n",
                  coverage, s, b.size(), st.mean, st.stddev, st.triangles);
    }
    const double mean = sum / kSeeds, sd = std::sqrt(std::max(0.0, sum2 / kSeeds - mean * mean));
    EXPECT_LT(sd, 0.15 * mean) << "coverage " << coverage;
    // The relaxed base's width is the paper's (Table 1, note b: R_a = 0.24 +- 0.06 at r = 2); the
    // relaxation's inflated coverage (0.75, dem/src/base.cpp) was chosen for it.
    if (coverage > kRandomSequentialMaxCoverage) {
      EXPECT_NEAR(mean, 0.06, 0.012);
    }
  }
}

TEST(RandomBase, RelaxedPackingBoundsTheVoids) {
  // Above random sequential addition the spheres are relaxed at the inflated diameter of
  // coverage 0.7: no two centres closer than d_b sqrt(0.7/coverage), so no void is large
  // enough to swallow the holes RSA leaves. Checked on the smallest pair distance.
  const double d_b = kD / 2, L = 20 * kD, W = 10 * kD, coverage = 0.56;
  const BaseLayer b = make_random_base(d_b, coverage, L, W, 7);
  double dmin = 1e300;
  for (std::size_t i = 0; i < b.size(); ++i)
    for (std::size_t j = i + 1; j < b.size(); ++j) {
      double dx = b.x[i] - b.x[j], dy = b.y[i] - b.y[j];
      dx -= L * std::round(dx / L);
      dy -= W * std::round(dy / W);
      dmin = std::min(dmin, std::sqrt(dx * dx + dy * dy));
    }
  EXPECT_GE(dmin, d_b * std::sqrt(kRandomBaseMaxCoverage / coverage) * (1 - 1e-6));
}

TEST(RandomBase, RefusesCoverageAboveTheDensestGenerated) {
  EXPECT_THROW(make_random_base(0.0025, 0.71, 0.1, 0.05, 1), std::invalid_argument);
  EXPECT_NO_THROW(make_random_base(0.0025, 0.7, 0.1, 0.05, 1));
}
