// The vector contact laws in a flow (docs/dem-force-loop.md, "Vector contact laws"): KE and mass flux after
// a short run from one state at every level this CPU runs, against the run-to-run noise of the
// scalar level. Levels this CPU or build lacks are reported as skipped.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "basalt/dem/simd.hpp"
#include "basalt/dem/simulation.hpp"
#include "simd_levels.hpp"
#include "test_scene.hpp"

using namespace basalt::dem;

namespace {

// KE and mass flux every `every` steps of a run from one developed state at a level; `nudge`:
// > 0, every particle's v_x moved by one unit in the last place first, up or down by a pattern
// that the value seeds (a perturbation of round-off size everywhere, as a level's own round-off
// is); 0: none.
struct FlowSeries {
  std::vector<double> ke, flux;
};
FlowSeries flow_after(const test::Scene& scene, const std::string& state, SimdLevel level,
                      std::uint64_t nudge, std::uint64_t steps, std::uint64_t every) {
  test::Scene s = scene;
  s.r.simd = level;
  Simulation sim(s.m, s.b, s.f, s.r);
  sim.resume(state);
  EXPECT_EQ(sim.engine().simd_level(), level);
  Engine& e = sim.engine();
  if (nudge > 0) {
    std::mt19937_64 rng(nudge);
    for (std::size_t i = 0; i < e.size(); ++i)
      e.set_velocity(i, std::nextafter(e.vx()[i], (rng() & 1) ? 1e300 : -1e300), e.vy()[i], e.vz()[i]);
  }
  FlowSeries f;
  for (std::uint64_t n = 0; n < steps; n += every) {
    e.run_steps(every);
    f.ke.push_back(e.kinetic_energy());
    f.flux.push_back(e.mass_flux());
  }
  return f;
}

// The flow of `s` filled and developed for 0.2 s at the scalar level, checkpointed to `path`.
void developed_state(const test::Scene& scene, const std::string& path) {
  test::Scene s = scene;
  s.r.simd = SimdLevel::scalar;
  Simulation sim(s.m, s.b, s.f, s.r);
  sim.fill();
  sim.engine().run_steps(20000);
  sim.save_checkpoint(path);
  std::printf("state: %zu flow particles, t = %.3f s\n", sim.n_flow(), sim.engine().time());
}

}  // namespace

// At every level a run is deterministic and resumes from its checkpoint bitwise: 6000 steps
// in one go and 3000 + 3000 through a checkpoint give the same particles to the last bit.
TEST(SimdFlow, ResumeIsBitwiseAtEveryLevel) {
  const test::Scene s = test::small_flowing_scene(25, 10);
  const std::string state = test::temp_path("basalt_simd_", "resume_state.bin"),
                    mid = test::temp_path("basalt_simd_", "resume_mid.bin");
  developed_state(s, state);
  int ran = 0;
  for (SimdLevel level : {SimdLevel::scalar, SimdLevel::sse2, SimdLevel::avx2, SimdLevel::avx512}) {
    if (!simd_level_supported(level)) {
      std::printf("%s: skipped (this CPU or build lacks it)\n", simd_level_name(level));
      continue;
    }
    ++ran;
    test::Scene t = s;
    t.r.simd = level;
    Simulation a(t.m, t.b, t.f, t.r);
    a.resume(state);
    a.engine().run_steps(3000);
    a.save_checkpoint(mid);
    a.engine().run_steps(3000);
    Simulation b(t.m, t.b, t.f, t.r);
    b.resume(mid);
    b.engine().run_steps(3000);
    const Engine &ea = a.engine(), &eb = b.engine();
    ASSERT_EQ(ea.size(), eb.size());
    EXPECT_EQ(ea.step_count(), eb.step_count());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < ea.size(); ++i)
      differ += ea.x()[i] != eb.x()[i] || ea.z()[i] != eb.z()[i] || ea.vx()[i] != eb.vx()[i] ||
                ea.vz()[i] != eb.vz()[i] || ea.wy()[i] != eb.wy()[i];
    EXPECT_EQ(differ, 0u) << simd_level_name(level);
    EXPECT_EQ(ea.energy().dissipation(), eb.energy().dissipation()) << simd_level_name(level);
    std::printf("%s: resumed bitwise, KE %.9e J\n", simd_level_name(level), ea.kinetic_energy());
  }
  for (const auto& p : {state, mid}) std::filesystem::remove(p);
  if (ran < 2) GTEST_SKIP() << "no vector level on this CPU";
}

// A short flow from one state at every level, against the run-to-run noise of the scalar level.
// A perturbation of round-off size grows to the size of the flow's own fluctuations in these 276
// particles within about 10000 steps, and so do the differences of the FMA levels (avx2,
// avx512) from scalar; from then on every run is another realisation of the flow from that
// state. The statistics are taken there: KE and mass flux after N = 30000 steps, and their
// means over steps 15000-30000. Seven scalar runs (unperturbed, and six with every particle's
// v_x moved by one unit in the last place at the start, a perturbation of the kind a level's
// round-off is) give the mean m and the sample standard deviation s of each; a level must lie
// within 5 s of m. For a further realisation, (x - m) / (s sqrt(1 + 1/7)) follows Student's t
// with 6 degrees of freedom: 5 s is t = 4.7, exceeded with probability 0.3 %. (A perturbation
// of one particle only spreads more slowly than the levels' round-off: such runs are not yet
// independent realisations at 10000 steps and understate the noise.) SSE2 has no FMA and
// gives the scalar run bitwise (test_simd.cpp), so it is compared without a tolerance.
TEST(SimdFlow, KineticEnergyAndMassFluxWithinRunToRunNoise) {
  const test::Scene s = test::small_flowing_scene(25, 10);
  const std::string state = test::temp_path("basalt_simd_", "state.bin");
  developed_state(s, state);
  const std::uint64_t steps = 30000, every = 1000;
  // the four statistics of a run: KE and flux at the end, their means over the second half
  auto stats = [&](const FlowSeries& f) {
    std::array<double, 4> x{f.ke.back(), f.flux.back(), 0, 0};
    const std::size_t half = f.ke.size() / 2;
    for (std::size_t k = half; k < f.ke.size(); ++k) {
      x[2] += f.ke[k] / static_cast<double>(f.ke.size() - half);
      x[3] += f.flux[k] / static_cast<double>(f.ke.size() - half);
    }
    return x;
  };
  const char* const names[4] = {"KE after N", "flux after N", "mean KE", "mean flux"};
  std::vector<std::array<double, 4>> runs;
  runs.push_back(stats(flow_after(s, state, SimdLevel::scalar, 0, steps, every)));
  for (std::uint64_t p = 1; p <= 6; ++p)
    runs.push_back(stats(flow_after(s, state, SimdLevel::scalar, p, steps, every)));
  std::array<double, 4> m{}, sd{};
  for (const auto& r : runs)
    for (int c = 0; c < 4; ++c) m[c] += r[c] / static_cast<double>(runs.size());
  for (const auto& r : runs)
    for (int c = 0; c < 4; ++c) sd[c] += (r[c] - m[c]) * (r[c] - m[c]) / static_cast<double>(runs.size() - 1);
  for (int c = 0; c < 4; ++c) {
    sd[c] = std::sqrt(sd[c]);
    std::printf("scalar, %zu runs: %-12s mean %.6e  s %.3e (%.2f %%)\n", runs.size(), names[c], m[c],
                sd[c], 100 * sd[c] / m[c]);
    EXPECT_GT(sd[c], 0.0) << "the perturbed runs did not diverge: no noise to compare with";
  }
  int ran = 0;
  for (SimdLevel level : test::kVectorLevels) {
    if (!simd_level_supported(level)) {
      std::printf("%s: skipped (this CPU or build lacks it)\n", simd_level_name(level));
      continue;
    }
    ++ran;
    const std::array<double, 4> v = stats(flow_after(s, state, level, 0, steps, every));
    for (int c = 0; c < 4; ++c) {
      std::printf("%-7s %-12s %.6e  (x - m) / s = %+.2f\n", simd_level_name(level), names[c], v[c],
                  (v[c] - m[c]) / sd[c]);
      if (level == SimdLevel::sse2) {
#if !defined(__FMA__)
        EXPECT_EQ(v[c], runs[0][c]) << "sse2 " << names[c];
#endif
      } else {
        EXPECT_LE(std::abs(v[c] - m[c]), 5 * sd[c]) << simd_level_name(level) << " " << names[c];
      }
    }
  }
  std::filesystem::remove(state);
  if (ran == 0) GTEST_SKIP() << "no vector level on this CPU";
}
