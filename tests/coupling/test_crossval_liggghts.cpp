// Cross-validation of basalt's DEM against LIGGGHTS 3.8 without the peer:
// a LIGGGHTS run of the same scene from the same flowing state, imported by
// `basalt import`, is stored as a small fixture (tests/data/crossval/: profile.csv and
// summary.json of the import, the window statistics of both codes' long runs, and basalt's
// starting state). This test continues the same state in basalt for a short window,
// coarse-grains it and compares layer quantities with the fixture within the combined
// statistical errors. Provenance and the numbers behind the bounds: tests/data/crossval/README.md
// and docs/validation-peers.md ("Cross-validation fixture").
//
// Power check (not in CI; docs/validation-peers.md): BASALT_CROSSVAL_CASE and BASALT_CROSSVAL_STATE
// name another case file and starting state (e.g. mu_p = 0.4), and the test must fail.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "basalt/coupling/case.hpp"
#include "basalt/coupling/coarse_grain.hpp"
#include "basalt/coupling/export_deck.hpp"
#include "basalt/coupling/profile_reader.hpp"
#include "basalt/dem/simulation.hpp"

namespace fs = std::filesystem;
using namespace basalt;

namespace {

const fs::path kData = fs::path(BASALT_SOURCE_DIR) / "tests/data/crossval";

fs::path from_env(const char* name, const fs::path& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? fs::path(v) : fallback;
}

}  // namespace

TEST(CrossvalLiggghts, SameStateGivesTheSameLayerAsLiggghts) {
  const auto fixture = coupling::read_summary_numbers(kData / "liggghts_summary.json");
  const auto window = coupling::read_summary_numbers(kData / "window_stats.json");
  const auto profile = coupling::read_profile_csv(kData / "liggghts_profile.csv");
  ASSERT_FALSE(fixture.empty());
  ASSERT_FALSE(window.empty());
  ASSERT_TRUE(profile.has_errors);

  const coupling::Case c = coupling::load_case(from_env("BASALT_CROSSVAL_CASE", kData / "scene.toml"));
  coupling::DemSpecs s = coupling::dem_specs(c);
  s.run.threads = 1;  // deterministic for a given build
  dem::Simulation sim(s.material, s.base, s.flow, s.run);
  sim.resume(from_env("BASALT_CROSSVAL_STATE", kData / "state.bin").string());

  // The window: the first basalt_window_samples samples after the state, the window of the
  // LIGGGHTS fixture and of the window SDs in window_stats.json.
  const double window_s = coupling::get_or_nan(window, "basalt_window_samples") * c.dem.sample_interval;
  ASSERT_TRUE(window_s > 0);
  coupling::ProfileAccumulator acc({sim.L(), sim.W()}, {c.particles.d, c.particles.density, 9.81}, {});
  sim.average(window_s, [&](const dem::SampleView& v) {
    acc.add_sample({v.x, v.y, v.z, v.vx, v.vy, v.vz, v.radius, v.mass});
  });
  const coupling::CoarseGrainedProfile cg = acc.result();
  ASSERT_GE(cg.profile.size(), 5u);

  // Quantities compared: the layer's mass flux, the slip velocity u_b and the temperature T_b
  // of the basal row (z = 0.5 d), phi in the bulk (z = 3.5 d), and two ratios in which the
  // layer's slow speed-ups and slow-downs cancel (docs/validation-peers.md): the slip ratio
  // u_b / u_layer and u_b / sqrt(T_b) (the paper's). The ratios' own errors are not computed
  // here (NaN); their window SDs come from the long records as for the others.
  struct Quantity {
    std::string name;
    double basalt, basalt_own_err, liggghts, liggghts_err;
  };
  const std::size_t bulk = 3;
  const double nan = std::nan("");
  const double l_ub = profile.profile.u[0], l_Tb = profile.profile.T[0];
  const double l_ul = coupling::get_or_nan(fixture, "u_layer");
  const double b_ub = cg.profile.u[0], b_Tb = cg.profile.T[0];
  const std::vector<Quantity> q = {
      {"mass_flux", cg.mass_flux, cg.mass_flux_err, coupling::get_or_nan(fixture, "mass_flux"),
       coupling::get_or_nan(fixture, "mass_flux_err")},
      {"u_b", b_ub, cg.errors.u[0], l_ub, profile.errors.u[0]},
      {"T_b", b_Tb, cg.errors.T[0], l_Tb, profile.errors.T[0]},
      {"phi_bulk", cg.profile.phi[bulk], cg.errors.phi[bulk], profile.profile.phi[bulk],
       profile.errors.phi[bulk]},
      {"slip_ratio", b_ub / cg.u_layer, nan, l_ub / l_ul, nan},
      {"u_b_over_sqrt_T_b", b_ub / std::sqrt(b_Tb), nan, l_ub / std::sqrt(l_Tb), nan},
  };
  EXPECT_NEAR(profile.profile.z[bulk], 3.5, 1e-9);
  // The window is too short for the blocking rule to converge for the slow layer quantities
  // (tau_int ~ 3-5 s for the flux: the rule needs > 80 tau_int), so each side's own error alone
  // would be a lower bound (errors_converged = false); the window SDs of the long records are
  // the honest errors.
  std::printf("window %.1f s (%zu samples), basalt errors converged: %s, longest block %zu samples\n",
              window_s, cg.n_samples, cg.errors_converged ? "yes" : "no", cg.longest_block);
  std::printf("%18s %11s %9s %9s %11s %9s %7s\n", "quantity", "basalt", "own SE", "window SD",
              "LIGGGHTS", "its SE", "z");
  double z_max = 0;
  for (const auto& x : q) {
    // Each side's error: the SD of a mean over this window, measured on the long records of
    // both codes (the larger of the two: under the null hypothesis they estimate the same SD,
    // each from 7 windows), or that side's own blocking error if larger.
    const double sd_b = coupling::get_or_nan(window, "basalt_sd_window_" + x.name);
    const double sd_l = coupling::get_or_nan(window, "liggghts_sd_window_" + x.name);
    ASSERT_TRUE(std::isfinite(sd_b) && std::isfinite(sd_l)) << x.name;
    ASSERT_TRUE(std::isfinite(x.liggghts)) << x.name;
    const double sd = std::max(sd_b, sd_l);
    const double sb = std::max(sd, std::isfinite(x.basalt_own_err) ? x.basalt_own_err : 0.0);
    const double sl = std::max(sd, std::isfinite(x.liggghts_err) ? x.liggghts_err : 0.0);
    const double z = (x.basalt - x.liggghts) / std::hypot(sb, sl);
    std::printf("%18s %11.5g %9.3g %9.3g %11.5g %9.3g %+7.2f\n", x.name.c_str(), x.basalt,
                x.basalt_own_err, sd, x.liggghts, x.liggghts_err, z);
    RecordProperty("z_" + x.name, std::to_string(z));
    z_max = std::max(z_max, std::abs(z));
    // |z| < 4 for each of six correlated quantities: under the null hypothesis (same dynamics)
    // a false alarm has a probability below ~0.5 % per quantity even with window SDs 25 % too
    // small (the scatter of their estimate from 7 windows); docs/validation-peers.md gives the power
    // (mu_p 0.5 -> 0.4, e_n 0.8 -> 0.6).
    EXPECT_LT(std::abs(z), 4.0) << x.name << ": basalt " << x.basalt << ", LIGGGHTS " << x.liggghts;
  }
  RecordProperty("z_max", std::to_string(z_max));
}
