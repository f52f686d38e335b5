// Stress from contacts: static packings whose contact forces carry the weight exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "basalt/coupling/coarse_grain.hpp"

using namespace basalt::coupling;
constexpr double pi = std::numbers::pi;

namespace {
std::string sci(double x) {
  std::ostringstream o;
  o << std::scientific << x;
  return o.str();
}
struct Column {
  std::vector<double> x, y, z, v0, r, m;
  std::vector<ContactSample> contacts;
  ParticleSample sample() const { return {x, y, z, v0, v0, v0, r, m}; }
};

// Square layers (spacing a) stacked in the hollows of the layer below (offset a/2, a/2), so
// every particle rests on four below; the lowest layer rests on the flat wall at z = 0. Static
// equilibrium under gravity g (0, 0, -g): a particle of layer k passes (layers - k) m g down,
// a quarter along each of its four branches (normal forces along the branch).
Column layered_column(double d, double rho, double g, double a, int n, int layers) {
  Column c;
  const double R = d / 2, mass = rho * 4.0 / 3.0 * pi * R * R * R, L = n * a;
  const double dzl = std::sqrt(d * d - a * a / 2);
  for (int k = 0; k < layers; ++k)
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const double off = (k % 2) * a / 2;
        c.x.push_back(i * a + off), c.y.push_back(j * a + off), c.z.push_back(R + k * dzl);
        c.r.push_back(R), c.m.push_back(mass), c.v0.push_back(0.0);
      }
  auto index = [n](int k, int i, int j) { return static_cast<std::size_t>((k * n + (i + n) % n) * n + (j + n) % n); };
  for (int k = 0; k < layers; ++k)
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const std::size_t p = index(k, i, j);
        const double load = (layers - k) * mass * g;
        if (k == 0) {
          c.contacts.push_back({p, {0, 0, load}, {0, 0, c.z[p]}, true});
          continue;
        }
        // Neighbours below: for odd k at (i, j), (i+1, j), (i, j+1), (i+1, j+1); even k shifted back.
        const int s = (k % 2) ? 0 : -1;
        for (int di = 0; di < 2; ++di)
          for (int dj = 0; dj < 2; ++dj) {
            const std::size_t q = index(k - 1, i + di + s, j + dj + s);
            double br[3] = {c.x[p] - c.x[q], c.y[p] - c.y[q], c.z[p] - c.z[q]};
            br[0] -= L * std::round(br[0] / L), br[1] -= L * std::round(br[1] / L);
            const double len = std::sqrt(br[0] * br[0] + br[1] * br[1] + br[2] * br[2]);
            EXPECT_NEAR(len, d, 1e-12 * d);
            const double fn = load / 4 / (br[2] / len);
            c.contacts.push_back({p, {fn * br[0] / len, fn * br[1] / len, fn * br[2] / len},
                                  {br[0], br[1], br[2]}, false});
          }
      }
  return c;
}

// Slab average over [lo, hi) of the weight per area of the particles whose centres lie above z
// (what the contact forces must carry), and of the weight of the sphere volumes above z.
double weight_above_centres(const Column& c, double g, double area, double lo, double hi) {
  double s = 0;
  for (std::size_t i = 0; i < c.z.size(); ++i) s += c.m[i] * g * std::clamp(c.z[i] - lo, 0.0, hi - lo);
  return s / (area * (hi - lo));
}
double weight_above_volumes(const Column& c, double g, double area, double lo, double hi) {
  double s = 0;
  const int N = 400;
  for (int k = 0; k < N; ++k) {
    const double z = lo + (k + 0.5) * (hi - lo) / N;
    for (std::size_t i = 0; i < c.z.size(); ++i) {
      const double R = c.r[i];
      s += c.m[i] * g * sphere_slab_volume(c.z[i], R, z, c.z[i] + R) / (4.0 / 3.0 * pi * R * R * R);
    }
  }
  return s / (area * N);
}
}  // namespace

TEST(FieldsStress, StaticLayeredColumnCarriesItsWeight) {
  const double d = 0.005, rho = 2650, g = 9.81, a = 1.2 * d;
  const int n = 4, layers = 40;
  const Column c = layered_column(d, rho, g, a, n, layers);
  const double area = n * a * n * a;
  ProfileAccumulator acc({n * a, n * a}, {d, rho, g}, {});
  acc.add_sample(c.sample(), c.contacts);
  const auto r = acc.result();
  const double unit = rho * g * d;
  double worst_centres = 0, worst_volumes = 0;
  const double top = c.z.back();
  for (std::size_t b = 0; b < r.profile.size(); ++b) {
    const double lo = static_cast<double>(b) * d, hi = lo + d;
    const double expect = weight_above_centres(c, g, area, lo, hi) / unit;
    // The line split makes the slab stress the exact slab average of the force across planes.
    EXPECT_NEAR(r.profile.P[b], expect, 1e-9 * std::max(expect, 1.0)) << "slab " << b;
    EXPECT_NEAR(r.profile.tau[b], 0.0, 1e-9);
    EXPECT_DOUBLE_EQ(r.P_contact[b], r.profile.P[b]);
    worst_centres = std::max(worst_centres, std::abs(r.profile.P[b] / expect - 1));
    if (hi < top - 5 * d) {
      const double w = weight_above_volumes(c, g, area, lo, hi) / unit;
      EXPECT_NEAR(r.profile.P[b], w, 0.01 * w) << "slab " << b;
      worst_volumes = std::max(worst_volumes, std::abs(r.profile.P[b] / w - 1));
    }
  }
  RecordProperty("max_rel_dev_weight_of_centres_above", sci(worst_centres));
  RecordProperty("max_rel_dev_weight_of_volumes_above", sci(worst_volumes));
  // The base carries the whole weight.
  double total = 0;
  for (double m : c.m) total += m * g;
  EXPECT_NEAR(r.P_base, total / area / unit, 1e-9 * total / area / unit);
  EXPECT_NEAR(r.tau_base, 0.0, 1e-12);
}

TEST(FieldsStress, BaseTractionCountsContactsBelowTheBaseSurface) {
  // The static column with its lowest layer lowered into the base (centres at -0.1 d, as the
  // smallest spheres of a +-15 % spread sit in the holes of an R_a = 0.75 lattice): those
  // spheres' base contacts lie wholly below z = 0 and the base must still carry the whole weight.
  const double d = 0.005, rho = 2650, g = 9.81, a = 1.2 * d;
  const int n = 4, layers = 10;
  Column c = layered_column(d, rho, g, a, n, layers);
  const double shift = d / 2 + 0.1 * d;
  for (double& z : c.z) z -= shift;
  for (auto& k : c.contacts)
    if (k.base) k.branch[2] = 0.2 * d;  // base sphere centre 0.2 d below the flow sphere's
  ProfileAccumulator acc({n * a, n * a}, {d, rho, g}, {});
  acc.add_sample(c.sample(), c.contacts);
  const auto r = acc.result();
  double total = 0;
  for (double m : c.m) total += m * g;
  const double area = n * a * n * a, unit = rho * g * d;
  EXPECT_NEAR(r.P_base, total / area / unit, 1e-9 * total / area / unit);
}

TEST(FieldsStress, TiltedChainsGiveMuEqualTanTheta) {
  // Vertical chains on an incline at rest: each contact pushes the upper particle against
  // gravity (g sin th, 0, -g cos th), so tau/P = tan th in every slab and tau > 0.
  const double d = 1.0, g = 1.0, rho = 1.0, th = 25.0 * pi / 180;
  const int chains = 9, layers = 20;
  Column c;
  const double m = rho * pi / 6;
  for (int i = 0; i < chains; ++i)
    for (int k = 0; k < layers; ++k) {
      c.x.push_back(i % 3 + 0.5), c.y.push_back(i / 3 + 0.5), c.z.push_back(0.5 + k);
      c.r.push_back(0.5), c.m.push_back(m), c.v0.push_back(0.0);
      const double load = (layers - k) * m * g;
      c.contacts.push_back({c.z.size() - 1, {-load * std::sin(th), 0, load * std::cos(th)}, {0, 0, k == 0 ? 0.5 : 1.0},
                            k == 0});
    }
  ProfileAccumulator acc({3, 3}, {d, rho, g}, {});
  acc.add_sample(c.sample(), c.contacts);
  const auto r = acc.result();
  for (std::size_t b = 0; b < r.profile.size(); ++b) {
    EXPECT_GT(r.profile.tau[b], 0.0);
    EXPECT_NEAR(r.profile.mu[b], std::tan(th), 1e-12);
    EXPECT_NEAR(r.tau_zx[b], 0.0, 1e-12);  // vertical branches: f_z r_x = 0
    EXPECT_NEAR(r.sigma_xx[b], 0.0, 1e-12);
    // P = cos th times the slab-averaged weight of the centres above.
    double expect = 0;
    for (double z : c.z) expect += m * g * std::cos(th) * std::clamp(z - static_cast<double>(b) * d, 0.0, d);
    expect /= 9.0 * d;
    EXPECT_NEAR(r.profile.P[b], expect, 1e-12);
  }
  EXPECT_NEAR(r.mu_w, std::tan(th), 1e-12);
}

TEST(FieldsStress, KernelStressIntegratesTheForceAcrossPlanes) {
  // Gaussian line kernel: away from the base and the top it equals the slab value on smooth
  // load profiles (the layered column's load varies linearly at scales >> w).
  const double d = 0.005, rho = 2650, g = 9.81, a = 1.2 * d;
  const int n = 4, layers = 40;
  const Column c = layered_column(d, rho, g, a, n, layers);
  CoarseGrainSettings ks;
  ks.method = Averaging::gaussian_kernel;
  ks.kernel_width = 0.5;
  ProfileAccumulator slab({n * a, n * a}, {d, rho, g}, {}), kern({n * a, n * a}, {d, rho, g}, ks);
  slab.add_sample(c.sample(), c.contacts);
  kern.add_sample(c.sample(), c.contacts);
  const auto rs = slab.result(), rk = kern.result();
  for (std::size_t b = 3; b + 5 < rs.profile.size(); ++b)
    EXPECT_NEAR(rk.profile.P[b], rs.profile.P[b], 0.01 * rs.profile.P[b]) << "z = " << rs.profile.z[b];
}
