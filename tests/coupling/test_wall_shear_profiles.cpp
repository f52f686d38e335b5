// The rheometer with walls' profiles from each wall (coupling/include/basalt/coupling/wall_shear_command.hpp):
// the lid's frame is the bottom's turned over about y and moving with the lid, so a sample made
// of grains and their images under that map gives the two walls the same profile.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "basalt/coupling/wall_shear_command.hpp"

using namespace basalt;

TEST(WallShearProfiles, TheLidSeesTheTurnedOverSampleAsTheBottomSeesItsOwn) {
  const double d = 0.005, L = 4 * d, W = 4 * d, Z = 8 * d, U = 2.0, Zdot = 0.01;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<double> x, y, z, vx, vy, vz, r, m;
  std::vector<dem::WallShearContact> contacts;
  auto grain = [&](double xi, double yi, double zi, double vxi, double vyi, double vzi, double ri) {
    x.push_back(xi), y.push_back(yi), z.push_back(zi), vx.push_back(vxi), vy.push_back(vyi), vz.push_back(vzi);
    r.push_back(ri), m.push_back(2650.0 * 4.0 / 3.0 * M_PI * ri * ri * ri);
  };
  const int K = 40;
  for (int k = 0; k < K; ++k) {
    const double xi = L * u01(rng), yi = W * u01(rng), zi = 0.5 * Z * u01(rng), ri = 0.5 * d * (0.9 + 0.2 * u01(rng));
    const double v[3] = {U * u01(rng), u01(rng) - 0.5, u01(rng) - 0.5};
    grain(xi, yi, zi, v[0], v[1], v[2], ri);
    grain(L - xi, yi, Z - zi, U - v[0], v[1], Zdot - v[2], ri);  // its image in the lid's frame
  }
  for (int k = 0; k < K; ++k) {  // a contact of each grain with the bottom, and its image's with the lid
    dem::WallShearContact c;
    c.i = static_cast<std::uint32_t>(2 * k);
    c.partner = dem::WallShearPartner::bottom;
    for (int a = 0; a < 3; ++a) c.force[a] = u01(rng) - 0.5, c.branch[a] = 0.5 * d * (u01(rng) - 0.5);
    c.force[2] = std::abs(c.force[2]);
    c.branch[2] = 0.25 * d + std::abs(c.branch[2]);
    contacts.push_back(c);
    dem::WallShearContact img = c;
    img.i = c.i + 1;
    img.partner = dem::WallShearPartner::lid;
    img.force[0] = -c.force[0], img.force[2] = -c.force[2];
    img.branch[0] = -c.branch[0], img.branch[2] = -c.branch[2];
    contacts.push_back(img);
  }
  dem::WallShearFrame f;
  f.L = L, f.W = W, f.lid_z = Z, f.lid_speed = U, f.lid_z_speed = Zdot;
  f.x = x, f.y = y, f.z = z, f.vx = vx, f.vy = vy, f.vz = vz, f.radius = r, f.mass = m, f.contacts = contacts;
  coupling::WallShearProfiles p(L, W, coupling::Scales{d, 2650.0, 9.81}, 8);
  p.add(f);
  p.add(f);
  const auto b = p.bottom(), t = p.top();
  ASSERT_EQ(b.profile.size(), t.profile.size());
  ASSERT_GT(b.profile.size(), 4u);
  for (std::size_t k = 0; k < b.profile.size(); ++k) {
    SCOPED_TRACE(k);
    EXPECT_NEAR(b.profile.phi[k], t.profile.phi[k], 1e-12);
    EXPECT_NEAR(b.profile.u[k], t.profile.u[k], 1e-9 * (1 + std::abs(b.profile.u[k])));
    EXPECT_NEAR(b.profile.T[k], t.profile.T[k], 1e-9 * (1 + b.profile.T[k]));
    EXPECT_NEAR(b.profile.P[k], t.profile.P[k], 1e-9 * (1 + std::abs(b.profile.P[k])));
    EXPECT_NEAR(b.profile.tau[k], t.profile.tau[k], 1e-9 * (1 + std::abs(b.profile.tau[k])));
  }
  EXPECT_NEAR(b.P_base, t.P_base, 1e-9 * std::abs(b.P_base));
  EXPECT_NEAR(b.tau_base, t.tau_base, 1e-9 * std::abs(b.tau_base) + 1e-12);
  EXPECT_GT(std::abs(b.tau_base), 0.0);
  EXPECT_GT(b.profile.u[0], 0.0);
}
