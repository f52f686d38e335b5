// The roughness the continuum models take of a base (continuum::effective_roughness): a
// lattice's own R_a; a random base's mean + sigma of R_a^i, measured on the realisation the DEM
// of the case stands on. A change to the base builder or its seed would move the models of
// every stored random-base case without a word: the stored runs' measured R_a pin it.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "basalt/continuum/scene.hpp"
#include "basalt/coupling/case.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/coupling/solve_command.hpp"
#include "basalt/coupling/sweep_command.hpp"
#include "basalt/dem/simulation.hpp"

namespace fs = std::filesystem;
using namespace basalt;

namespace {
const fs::path kSource = BASALT_SOURCE_DIR;
}

TEST(EffectiveRoughness, ALatticeIsItsOwnRoughness) {
  const auto c = coupling::load_case((kSource / "cases/validation/Ra0.35_th25.toml").string());
  const auto s = coupling::continuum_scene(c);
  EXPECT_EQ(s.R_a, c.base.roughness);
  EXPECT_EQ(s.R_a_mean, c.base.roughness);
  EXPECT_EQ(s.R_a_spread, 0.0);
}

TEST(EffectiveRoughness, TheFlatPlaneHasNone) {
  auto c = coupling::load_case((kSource / "cases/validation/Ra0.00_th25.toml").string());
  EXPECT_EQ(coupling::continuum_scene(c).R_a, 0.0);
}

// Ra0.34rand_th25's run.json: measured R_a = 0.3395865934 +- 0.1160569131 (806 triangles).
TEST(EffectiveRoughness, ARandomBaseIsMeasuredOnTheBaseItsDemRunStandsOn) {
  const auto c = coupling::load_case((kSource / "cases/validation/Ra0.34rand_th25.toml").string());
  const dem::RoughnessStats stats = coupling::base_roughness(c);
  EXPECT_NEAR(stats.mean, 0.3395865934, 1e-9);
  EXPECT_NEAR(stats.stddev, 0.1160569131, 1e-9);
  EXPECT_EQ(stats.triangles, 806u);
  // the DEM's own construction of the same case measures the same base
  dem::Simulation sim(coupling::dem_material(c), coupling::dem_base(c), coupling::dem_flow(c),
                      coupling::dem_run(c, fs::temp_directory_path() / "basalt_effective_roughness"));
  EXPECT_EQ(sim.roughness().mean, stats.mean);
  EXPECT_EQ(sim.roughness().stddev, stats.stddev);
  const auto s = coupling::continuum_scene(c);
  EXPECT_DOUBLE_EQ(s.R_a, stats.mean + stats.stddev);
  EXPECT_EQ(s.R_a_mean, stats.mean);
  EXPECT_EQ(s.R_a_spread, stats.stddev);
  EXPECT_GT(s.R_a, c.base.roughness + 0.1);  // the rule matters on this base
}

// The sweep's R_a axis on a random base builds a base of each target mean (its sigma grows as
// the coverage falls), and refuses a mean the generator cannot make.
TEST(EffectiveRoughness, ASweepOverARandomBaseMeasuresEachBase) {
  const std::string dir = (kSource / "cases/validation").string();
  const std::string axis = "[[axis]]\nparameter = \"R_a\"\nvalues = [0.25, 0.34, 0.45]\n";
  const auto spec = coupling::parse_sweep(
      "case = \"Ra0.34rand_th25.toml\"\nmodels = [\"nonlocal\"]\n" + axis, dir + "/probe_sweep.toml");
  const auto rows = coupling::run_sweep(spec);
  ASSERT_EQ(rows.size(), 3u);
  // the middle point is the case's own base: the same model solution as the case itself
  const auto own = coupling::solve_scene(spec.base, coupling::continuum_scene(spec.base), "nonlocal");
  EXPECT_NEAR(rows[1].point.result.summary.u_s, own.summary.u_s, 1e-12 * own.summary.u_s);
  // each point's base measured: sparser bases spread their R_a^i more
  for (const auto& r : rows) {
    EXPECT_NEAR(r.point.scene.R_a_mean, r.params[0], 0.01) << "target mean R_a " << r.params[0];
    EXPECT_DOUBLE_EQ(r.point.scene.R_a, r.point.scene.R_a_mean + r.point.scene.R_a_spread);
  }
  EXPECT_LT(rows[0].point.scene.R_a_spread, rows[1].point.scene.R_a_spread);
  EXPECT_LT(rows[1].point.scene.R_a_spread, rows[2].point.scene.R_a_spread);
  EXPECT_GT(rows[0].point.result.summary.u_s, rows[1].point.result.summary.u_s);  // slip, then none
  EXPECT_THROW(coupling::parse_sweep("case = \"Ra0.34rand_th25.toml\"\nmodels = [\"nonlocal\"]\n"
                                     "[[axis]]\nparameter = \"R_a\"\nvalues = [0.1]\n",
                                     dir + "/probe_sweep.toml"),
               coupling::CaseError);
}
