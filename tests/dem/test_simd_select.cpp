// The vector distance test (pass 1 of the force loop; docs/dem-force-loop.md, "Vector contact laws")
// against the scalar one: at every vector level this CPU runs, the same touching contacts in the
// same order, the same blocks, touch flags and cleared histories, on a synthetic set of lists
// (random, near-touching, exactly touching and one-ulp borderline pairs, every image code, lists
// of every length 0-13, hence every remainder modulo the lanes) and on the lists of a small
// flowing scene; and a flow whose exact passes (the distance test, the flow-flow gather and the
// kick-drift) run at a vector level is bitwise the flow whose exact passes run at the scalar
// level, at the same law level. Levels this CPU or build lacks are reported as skipped.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "basalt/dem/simd.hpp"
#include "dem_test_util.hpp"
#include "simd_levels.hpp"
#include "basalt/dem/simulation.hpp"
#include "test_scene.hpp"

using namespace basalt::dem;

namespace {

// How a synthetic candidate was made.
enum Pair : std::uint8_t {
  random_partner,  // an existing particle or base sphere anywhere (most do not touch)
  near_partner,    // a partner placed at 0.9-1.1 of the contact distance
  one_ulp,         // at the contact distance, each component moved by up to 3 units in the last place
  exact_contact,   // |d| = r_i + r_j exactly (along an axis, or Pythagorean): not touching
};

// Lists and particles owned by a test; input() views them.
struct SyntheticLists {
  std::vector<PackedParticle> P;
  std::vector<std::uint32_t> ff_start, ff_partner, fb_start, fb_partner;
  std::vector<std::uint8_t> ff_image, fb_image;
  std::vector<Pair> ff_pair, fb_pair;
  std::vector<double> bx, by, bz;
  double Rb = 0, L = 0, W = 0, wall_z = 0;
  DistanceTestInput input() const {
    DistanceTestInput in;
    in.particles = P;
    in.ff_start = ff_start;
    in.ff_partner = ff_partner;
    in.ff_image = ff_image;
    in.fb_start = fb_start;
    in.fb_partner = fb_partner;
    in.fb_image = fb_image;
    in.base_x = bx;
    in.base_y = by;
    in.base_z = bz;
    in.base_radius = Rb;
    in.flat_wall = true;
    in.wall_z = wall_z;
    in.L = L;
    in.W = W;
    return in;
  }
};

PackedParticle particle(double x, double y, double z, double r) {
  PackedParticle p{};
  p.x = x; p.y = y; p.z = z; p.r = r;
  return p;
}

// N0 particles with lists of ff: i % 14 and fb: i % 6 candidates, image codes cycling through
// all nine. Radii (multiples of 2^-13 m), positions and the box are dyadic with few bits, so that
// an exact contact is exact in floating point; the partners made for a candidate are appended
// (their lists empty).
SyntheticLists synthetic_lists(std::uint32_t N0) {
  SyntheticLists s;
  s.L = 0.0625;    // 2^-4 m
  s.W = 0.046875;  // 3 2^-6 m
  s.Rb = 0.001953125;  // 2^-9 m
  s.wall_z = -0.0078125;
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  auto dyadic = [&](double lo, double hi) { return std::ldexp(std::floor(std::ldexp(lo + (hi - lo) * u01(rng), 12)), -12); };
  for (std::uint32_t i = 0; i < N0; ++i) {
    const double r = 0.0025 * (1 + 0.125 * std::floor(4 * u(rng)) / 4);  // 0.00225 .. 0.0028
    const double rd = std::ldexp(std::round(std::ldexp(r, 13)), -13);
    double z = dyadic(0.0, 0.02);
    switch (i % 5) {  // the wall: on it exactly, one ulp into it or off it, or anywhere
      case 0: z = s.wall_z + rd; break;
      case 1: z = std::nextafter(s.wall_z + rd, -1.0); break;
      case 2: z = std::nextafter(s.wall_z + rd, 1.0); break;
      default: break;
    }
    s.P.push_back(particle(dyadic(0.0, s.L), dyadic(0.0, s.W), z, rd));
  }
  for (std::uint32_t b = 0; b < 40; ++b) {
    s.bx.push_back(dyadic(0.0, s.L));
    s.by.push_back(dyadic(0.0, s.W));
    s.bz.push_back(-s.Rb);
  }
  // d: the separation x_i - x_j + shift a candidate is to have, for a kind of pair. An exact
  // contact is rs (1, 0, 0), rs (3, 4, 0) / 5 or rs (2, 3, 6) / 7 (triple 0, 1, 2), axes and
  // signs permuted by k (triple -1: rs along x or y, for a particle whose z is not dyadic).
  auto separation = [&](Pair pair, double rs, std::uint32_t k, int triple, std::array<double, 3>& d) {
    if (pair == exact_contact) {
      constexpr double t[3][4] = {{1, 0, 0, 1}, {3, 4, 0, 5}, {2, 3, 6, 7}};
      const int row = triple < 0 ? 0 : triple;
      const std::uint32_t axes = triple < 0 ? 2 : 3;
      const double a = rs / t[row][3];  // (rs a multiple of 5 or 7 units for the triples)
      for (std::uint32_t c = 0; c < 3; ++c) d[(c + k) % axes] += (k & (4u << c) ? -1 : 1) * t[row][c] * a;
      return;
    }
    double n[3], len = 0;
    do {
      for (double& v : n) v = u(rng);
      len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    } while (len < 0.1);
    const double f = pair == near_partner ? 0.9 + 0.2 * u01(rng) : 1.0;
    for (int c = 0; c < 3; ++c) {
      d[static_cast<std::size_t>(c)] = rs * f * n[c] / len;
      if (pair == one_ulp)
        for (int m = static_cast<int>(rng() % 7) - 3; m != 0; m += m > 0 ? -1 : 1)
          d[static_cast<std::size_t>(c)] = std::nextafter(d[static_cast<std::size_t>(c)], m > 0 ? 1.0 : -1.0);
    }
  };
  auto shift = [&](std::uint8_t img, int c) { return c == 0 ? (img % 3 - 1) * s.L : (img / 3 - 1) * s.W; };
  constexpr double unit = 0.0001220703125;  // 2^-13 m
  std::uint32_t ff_k = 0, fb_k = 0;
  s.ff_start.push_back(0);
  s.fb_start.push_back(0);
  std::vector<PackedParticle> partners;  // appended after the N0
  for (std::uint32_t i = 0; i < N0; ++i) {
    const PackedParticle pi = s.P[i];
    for (std::uint32_t c = 0; c < i % 14; ++c, ++ff_k) {
      const Pair pair = static_cast<Pair>((ff_k / 9) % 4);  // the same codes for every kind of pair
      const std::uint8_t img = static_cast<std::uint8_t>(ff_k % 9);
      std::uint32_t j = static_cast<std::uint32_t>(rng() % N0);
      if (pair != random_partner) {
        double rj = s.P[j].r;  // a partner of that size, placed for the pair
        // an exact contact off the axes needs a dyadic z_i and r_i + r_j of 40 or 42 units
        const bool dyadic_z = i % 5 != 1 && i % 5 != 2;
        const int triple = !dyadic_z ? -1 : static_cast<int>(ff_k % 3);
        if (pair == exact_contact && triple > 0) rj = (triple == 1 ? 40 : 42) * unit - pi.r;
        std::array<double, 3> d{};
        separation(pair, pi.r + rj, ff_k, triple, d);
        j = N0 + static_cast<std::uint32_t>(partners.size());
        partners.push_back(particle(pi.x + shift(img, 0) - d[0], pi.y + shift(img, 1) - d[1], pi.z - d[2], rj));
      } else if (j == i) {
        j = (i + 1) % N0;
      }
      s.ff_partner.push_back(j);
      s.ff_image.push_back(img);
      s.ff_pair.push_back(pair);
    }
    for (std::uint32_t c = 0; c < i % 6; ++c, ++fb_k) {
      const Pair pair = static_cast<Pair>((fb_k / 9) % 4);
      const std::uint8_t img = static_cast<std::uint8_t>(fb_k % 9);
      std::uint32_t b = static_cast<std::uint32_t>(rng() % s.bx.size());
      if (pair != random_partner) {
        std::array<double, 3> d{};
        separation(pair, pi.r + s.Rb, fb_k, i % 5 != 1 && i % 5 != 2 ? 0 : -1, d);
        b = static_cast<std::uint32_t>(s.bx.size());
        s.bx.push_back(pi.x + shift(img, 0) - d[0]);
        s.by.push_back(pi.y + shift(img, 1) - d[1]);
        s.bz.push_back(pi.z - d[2]);
      }
      s.fb_partner.push_back(b);
      s.fb_image.push_back(img);
      s.fb_pair.push_back(pair);
    }
    s.ff_start.push_back(ff_k);
    s.fb_start.push_back(fb_k);
  }
  for (const PackedParticle& p : partners) {
    s.P.push_back(p);
    s.ff_start.push_back(ff_k);
    s.fb_start.push_back(fb_k);
  }
  return s;
}

// Flags and histories before a test: every other candidate touched, each with its own record.
DistanceTestState initial_state(const DistanceTestInput& in) {
  DistanceTestState st;
  const std::size_t n[3] = {in.ff_partner.size(), in.fb_partner.size(), in.particles.size()};
  std::mt19937_64 rng(23);
  for (int c = 0; c < 3; ++c) {
    for (std::size_t k = 0; k < n[c]; ++k) {
      st.touched[c].push_back(static_cast<std::uint8_t>(rng() & 1));
      const double v = 1.0 + static_cast<double>(k) + 0.25 * c;
      st.history[c].push_back(TangentialHistory{{v, -v, 2 * v}, st.touched[c].back() ? 3 * v : 0.0});
    }
  }
  return st;
}

bool same_record(const TangentialHistory& a, const TangentialHistory& b) {
  return a.xi[0] == b.xi[0] && a.xi[1] == b.xi[1] && a.xi[2] == b.xi[2] && a.k_t == b.k_t;
}

// The test at `level` against scalar's on the same input and capacities, with and without
// friction: the selected contacts, blocks, flags and histories equal.
void expect_same_as_scalar(SimdLevel level, const DistanceTestInput& in,
                           const std::array<std::uint32_t, 3>& cap, const std::string& what) {
  const char* kind[3] = {"flow-flow", "flow-base", "wall"};
  for (const bool friction : {false, true}) {
    DistanceTestState ss = initial_state(in), sv = ss;
    DistanceTestOutput os, ov;
    const DistanceTest test(in, cap);
    test.run(SimdLevel::scalar, friction ? &ss : nullptr, true, os);
    test.run(level, friction ? &sv : nullptr, true, ov);
    const std::string at = what + (friction ? ", friction" : "") + ", " + simd_level_name(level);
    EXPECT_EQ(ov.block_end, os.block_end) << at;
    EXPECT_GT(os.block_end.size(), 1u) << at << ": one block only";
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(ov.touching[c], os.touching[c]) << at << " " << kind[c];
      EXPECT_EQ(ov.i[c], os.i[c]) << at << " " << kind[c];
      EXPECT_EQ(ov.k[c], os.k[c]) << at << " " << kind[c];
      if (!friction) continue;
      EXPECT_EQ(sv.touched[c], ss.touched[c]) << at << " " << kind[c];
      std::size_t differ = 0;
      for (std::size_t k = 0; k < ss.history[c].size(); ++k)
        differ += !same_record(sv.history[c][k], ss.history[c][k]);
      EXPECT_EQ(differ, 0u) << at << " " << kind[c] << ": histories";
    }
  }
}

// The small flowing scene (test_scene.hpp) on a lattice base or a random one with its floor.
test::Scene flowing_scene(BaseKind base) {
  test::Scene sc = test::small_flowing_scene(25, 10);
  sc.b.kind = base;
  if (base == BaseKind::random) sc.b.roughness = 0.45;
  sc.r.simd = SimdLevel::scalar;
  return sc;
}

// The scene filled and flowing for 1000 steps at the scalar level, checkpointed once per
// process (removed at its end).
const std::string& flowing_state(BaseKind base) {
  struct States {
    std::string path[3];
    ~States() {
      for (const std::string& p : path)
        if (!p.empty()) std::filesystem::remove(p);
    }
  };
  static States states;
  std::string& path = states.path[static_cast<int>(base)];
  if (path.empty()) {
    const test::Scene sc = flowing_scene(base);
    Simulation sim(sc.m, sc.b, sc.f, sc.r);
    sim.fill();
    sim.engine().run_steps(1000);
    path = test::temp_path("basalt_select_", std::to_string(static_cast<int>(base)) + ".bin");
    sim.save_checkpoint(path);
  }
  return path;
}

class SimdDistanceTest : public test::VectorLevelTest {};

}  // namespace

// The scalar test itself on the synthetic lists: it selects what |x_i - x_j + s|^2 < (r_i + r_j)^2
// (and r - (z - wall_z) > 0) selects, in list order, an exact contact is not touching, a contact
// that opened loses its history, and the set has pairs on both sides of the border.
TEST(SimdDistanceTestScalar, SelectsTheOverlappingPairsInListOrder) {
  const SyntheticLists s = synthetic_lists(300);
  const DistanceTestInput in = s.input();
  DistanceTestState st = initial_state(in);
  const DistanceTestState before = st;
  DistanceTestOutput out;
  DistanceTest(in, {16, 8, 4}).run(SimdLevel::scalar, &st, true, out);
  std::vector<std::uint32_t> want_i[3], want_k[3];
  int border_in = 0, border_out = 0, exact_in = 0, exact_n = 0;
  for (std::uint32_t i = 0; i < in.particles.size(); ++i) {
    const PackedParticle& p = in.particles[i];
    for (int c = 0; c < 2; ++c) {
      const auto& start = c == 0 ? s.ff_start : s.fb_start;
      for (std::uint32_t k = start[i]; k < start[i + 1]; ++k) {
        const std::uint8_t img = c == 0 ? s.ff_image[k] : s.fb_image[k];
        const std::uint32_t j = c == 0 ? s.ff_partner[k] : s.fb_partner[k];
        const double xj = c == 0 ? s.P[j].x : s.bx[j], yj = c == 0 ? s.P[j].y : s.by[j],
                     zj = c == 0 ? s.P[j].z : s.bz[j], rj = c == 0 ? s.P[j].r : s.Rb;
        const double dx = p.x - xj + (img % 3 - 1) * s.L, dy = p.y - yj + (img / 3 - 1) * s.W,
                     dz = p.z - zj, rs = p.r + rj;
        const double d2 = dx * dx + dy * dy + dz * dz;  // (the portable build does not contract)
        const bool touch = d2 < rs * rs;
        if (touch) {
          want_i[c].push_back(i);
          want_k[c].push_back(k);
        }
        const Pair pair = c == 0 ? s.ff_pair[k] : s.fb_pair[k];
        if (pair == one_ulp) (touch ? border_in : border_out) += 1;
        if (pair == exact_contact) {
          ++exact_n;
          exact_in += touch;
          EXPECT_EQ(d2, rs * rs) << "exact contact " << k << " of kind " << c << " is not exact";
        }
        EXPECT_EQ(st.touched[c][k], touch ? 1 : 0);
        const bool opened = before.touched[c][k] && !touch;
        EXPECT_TRUE(same_record(st.history[c][k], opened ? TangentialHistory{} : before.history[c][k]))
            << "kind " << c << " entry " << k;
      }
    }
    if (p.r - (p.z - s.wall_z) > 0.0) {
      want_i[2].push_back(i);
      want_k[2].push_back(i);
    }
  }
  std::printf("flow-flow %zu of %zu touch, flow-base %zu of %zu, wall %zu of %zu; one-ulp pairs: "
              "%d in, %d out; %d exact contacts; %zu blocks\n",
              out.touching[0], s.ff_partner.size(), out.touching[1], s.fb_partner.size(),
              out.touching[2], in.particles.size(), border_in, border_out, exact_n, out.block_end.size());
#if !defined(__FMA__)
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(out.i[c], want_i[c]) << c;
    EXPECT_EQ(out.k[c], want_k[c]) << c;
  }
#endif
  EXPECT_EQ(exact_in, 0);
  EXPECT_GT(exact_n, 50);
  EXPECT_GT(border_in, 30);
  EXPECT_GT(border_out, 30);
  for (int c = 0; c < 3; ++c) EXPECT_GT(out.touching[c], 20u) << c;
  EXPECT_GT(out.block_end.size(), 20u);
  EXPECT_EQ(out.block_end.back(), in.particles.size());
}

// Every level against scalar on the synthetic lists, in small blocks and in the force loop's.
TEST_P(SimdDistanceTest, SyntheticListsSameContactsInTheSameOrder) {
  const SyntheticLists s = synthetic_lists(300);
  const DistanceTestInput in = s.input();
  expect_same_as_scalar(GetParam(), in, {16, 8, 4}, "synthetic, small blocks");
  expect_same_as_scalar(GetParam(), in, {13, 5, 1}, "synthetic, blocks of the longest lists");
  expect_same_as_scalar(GetParam(), in, distance_test_capacities(in), "synthetic, force loop's blocks");
}

// Every level against scalar on the lists of a flowing scene (lattice base), and the scalar test
// counts the contacts the engine counts.
TEST_P(SimdDistanceTest, SceneListsSameContactsInTheSameOrder) {
  const test::Scene sc = flowing_scene(BaseKind::lattice);
  Simulation sim(sc.m, sc.b, sc.f, sc.r);
  sim.resume(flowing_state(BaseKind::lattice));
  sim.engine().run_steps(100);
  const DistanceTestInput in = sim.engine().distance_test_input();
  DistanceTestOutput out;
  DistanceTest(in, distance_test_capacities(in)).run(SimdLevel::scalar, nullptr, false, out);
  EXPECT_EQ(out.touching[0] + out.touching[1] + out.touching[2], sim.engine().contact_count());
  std::printf("%zu flow particles: %zu of %zu flow-flow entries touch, %zu of %zu flow-base\n",
              in.particles.size(), out.touching[0], in.ff_partner.size(), out.touching[1],
              in.fb_partner.size());
  EXPECT_GT(out.touching[0], 100u);
  EXPECT_GT(out.touching[1], 20u);
  expect_same_as_scalar(GetParam(), in, distance_test_capacities(in), "scene");
  expect_same_as_scalar(GetParam(), in, {64, 16, 8}, "scene, small blocks");
}

// A flow with the exact passes (distance test, flow-flow gather, kick-drift) at the level is
// bitwise the flow with them at scalar, at the same law level: positions, velocities, spins and
// the contact energy channels after 4000 steps of a flow that starts (contacts opening and
// closing, rebuilds), on a lattice base (flow-flow and flow-base) and a random one with its floor
// (the wall too), on one thread and two; the gravity work (a sum over the particles in lanes) to
// round-off.
TEST_P(SimdDistanceTest, FlowBitwiseWithTheExactPassesAtScalar) {
  const SimdLevel level = GetParam();
  for (const BaseKind base : {BaseKind::lattice, BaseKind::random}) {
    for (const int threads : {1, 2}) {
      test::Scene sc = flowing_scene(base);
      sc.r.simd = level;
      sc.r.threads = threads;
      sc.r.min_particles_per_thread = 1;
      Simulation a(sc.m, sc.b, sc.f, sc.r), b(sc.m, sc.b, sc.f, sc.r);
      b.engine().set_exact_level(SimdLevel::scalar);
      a.resume(flowing_state(base));
      b.resume(flowing_state(base));
      ASSERT_EQ(a.engine().exact_level(), level);
      ASSERT_EQ(b.engine().exact_level(), SimdLevel::scalar);
      ASSERT_EQ(b.engine().simd_level(), level);
      a.engine().run_steps(4000);
      b.engine().run_steps(4000);
      const Engine &ea = a.engine(), &eb = b.engine();
      const std::string at = std::string(simd_level_name(level)) +
                             (base == BaseKind::random ? ", random base" : ", lattice base") + ", " +
                             std::to_string(threads) + " thread(s)";
      ASSERT_EQ(ea.size(), eb.size()) << at;
      EXPECT_GT(ea.contact_count(), ea.size()) << at;
      std::size_t differ = 0;
      for (std::size_t i = 0; i < ea.size(); ++i)
        differ += ea.x()[i] != eb.x()[i] || ea.y()[i] != eb.y()[i] || ea.z()[i] != eb.z()[i] ||
                  ea.vx()[i] != eb.vx()[i] || ea.vy()[i] != eb.vy()[i] || ea.vz()[i] != eb.vz()[i] ||
                  ea.wx()[i] != eb.wx()[i] || ea.wy()[i] != eb.wy()[i] || ea.wz()[i] != eb.wz()[i];
      EXPECT_EQ(differ, 0u) << at;
      EXPECT_EQ(ea.energy().dissipation(), eb.energy().dissipation()) << at;
      EXPECT_EQ(ea.energy().base_work_on_flow, eb.energy().base_work_on_flow) << at;
      EXPECT_EQ(ea.step_count(), eb.step_count()) << at;
      EXPECT_NEAR(ea.energy().gravity_work, eb.energy().gravity_work,
                  1e-13 * std::abs(eb.energy().gravity_work)) << at;
      EXPECT_GT(std::abs(eb.energy().gravity_work), 0.0) << at;
      std::printf("%s: %zu particles, %zu contacts, t = %.4f s, KE %.9e J, bitwise\n", at.c_str(),
                  ea.size(), ea.contact_count(), ea.time(), ea.kinetic_energy());
    }
  }
}

// The kick-drift's check of the positions at every level: a particle with a non-finite velocity,
// in any lane of a vector or in the tail of the 55 particles (55 = 13 x 4 + 3 = 27 x 2 + 1), stops
// the step with a diagnosis.
TEST_P(SimdDistanceTest, ANonFiniteVelocityStopsTheStepInAnyLane) {
  for (std::size_t bad = 0; bad < 55; ++bad) {
    Engine eng = test::small_chute(5e-6, 11, 5, 1, 7);
    eng.set_exact_level(GetParam());
    ASSERT_EQ(eng.size(), 55u);
    eng.run_steps(3);
    eng.set_velocity(bad, std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0);
    try {
      eng.step();
      ADD_FAILURE() << "particle " << bad << ": a NaN velocity went unnoticed";
    } catch (const SimulationError& e) {
      EXPECT_NE(std::string(e.what()).find("non-finite position"), std::string::npos)
          << "particle " << bad << ": " << e.what();
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Levels, SimdDistanceTest, ::testing::ValuesIn(test::kVectorLevels), test::level_name);
