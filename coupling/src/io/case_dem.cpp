// The [dem] table of a case file: time step, bounds, steady-state test, averaging, the flow the
// run starts from, and the checks that a run fits the machine (docs/case-format.md, "[dem]").
#include <cmath>
#include <filesystem>
#include <string>

#include <fmt/format.h>

#include "basalt/coupling/case.hpp"
#include "basalt/coupling/profile_reader.hpp"
#include "basalt/dem/simd.hpp"
#include "case_sections.hpp"
#include "toml_section.hpp"

namespace basalt::coupling::case_sections {

using namespace toml_input;
namespace fs = std::filesystem;

namespace {

// start = "profile": the file must be a profile basalt can read, with a flowing layer in it.
void check_start_profile(const Section& s, const std::string& path) {
  if (!fs::is_regular_file(path))
    s.fail("start_profile", fmt::format("no such file: {} (paths are relative to the case file)", path));
  ProfileTable t;
  try {
    t = read_profile_csv(path);
  } catch (const std::exception& e) {
    s.fail("start_profile", fmt::format("not a profile: {}", e.what()));
  }
  const auto& p = t.profile;
  if (p.size() < 2)
    s.fail("start_profile", fmt::format("{} has {} rows; a profile of the layer needs at least 2", path, p.size()));
  // T may be slightly negative in a dilute top bin of a coarse-grained DEM profile (the kernel
  // estimate of a variance); the start takes it as 0.
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!(std::isfinite(p.z[i]) && std::isfinite(p.u[i]) && std::isfinite(p.T[i]) && std::isfinite(p.phi[i]) &&
          p.phi[i] >= 0) || (i > 0 && !(p.z[i] > p.z[i - 1])))
      s.fail("start_profile", fmt::format("{}: row {} (z/d = {}) needs finite u and T, phi >= 0 and z "
                                          "increasing", path, i + 1, p.z[i]));
  }
}

}  // namespace

Case::Dem read_dem(const Section& s, const Section& particles_section, const Case::Particles& p) {
  s.only({"dt", "max_impact_speed", "t_max", "seed", "threads", "simd", "steady_window", "steady_blocks", "steady_tolerance", "average_time",
          "sample_interval", "checkpoint_interval", "start", "start_profile", "start_state", "target_error",
          "allow_long_run"});
  Case::Dem m;
  if (auto b = s.boolean("allow_long_run")) m.allow_long_run = *b;
  if (auto x = s.number("dt")) m.dt = positive(s, "dt", *x, "s");
  if (auto x = s.number("max_impact_speed")) {
    // Above a few tens of m/s these spheres would not stay elastic; below 0.1 m/s the settling
    // of the fill alone exceeds it.
    if (!(*x >= 0.1 && *x <= 30))
      s.fail("max_impact_speed", fmt::format("= {} must be in [0.1, 30] m/s (the largest relative impact speed the "
                                             "time step is checked for)", *x));
    m.max_impact_speed = *x;
  }
  if (auto x = s.number("t_max")) m.t_max = positive(s, "t_max", *x, "s");
  if (auto i = s.integer("seed")) {
    if (*i < 0) s.fail("seed", "must be an integer >= 0");
    m.seed = static_cast<std::uint64_t>(*i);
  }
  if (auto i = s.integer("threads")) {
    if (*i < 0 || *i > 1024) s.fail("threads", "must be an integer in [0, 1024] (0 = OpenMP default)");
    m.threads = static_cast<int>(*i);
  }
  if (auto f = s.string("simd")) {
    const auto level = dem::parse_simd_level(*f);
    std::string runs;
    for (dem::SimdLevel l : dem::supported_simd_levels()) runs += std::string(runs.empty() ? "" : ", ") + dem::simd_level_name(l);
    if (!level)
      s.fail("simd", "must be \"auto\", \"scalar\", \"sse2\", \"avx2\" or \"avx512\" (the contact laws' vector "
                     "level; this machine runs " + runs + ")");
    if (*level != dem::SimdLevel::automatic && !dem::simd_level_supported(*level))
      s.fail("simd", "is not run by this machine or build (it runs " + runs + ")");
    m.simd = *level;
  }
  if (auto x = s.number("steady_window")) m.steady_window = positive(s, "steady_window", *x, "s");
  if (auto i = s.integer("steady_blocks")) {
    if (*i < 1 || *i > 100)
      s.fail("steady_blocks", "must be an integer in [1, 100] (the span of the steady-state test in "
                              "steady_window units)");
    m.steady_blocks = static_cast<int>(*i);
  }
  if (auto x = s.number("steady_tolerance")) {
    if (!(*x > 0 && *x < 1))
      s.fail("steady_tolerance", "must be in (0, 1) (relative change of the windowed mean kinetic energy)");
    m.steady_tolerance = *x;
  }
  if (auto x = s.number("average_time")) m.average_time = positive(s, "average_time", *x, "s");
  if (auto x = s.number("sample_interval")) m.sample_interval = positive(s, "sample_interval", *x, "s");
  if (auto x = s.number("checkpoint_interval"))
    m.checkpoint_interval = non_negative(s, "checkpoint_interval", *x, " s (0 = only at the end)");
  if (auto f = s.string("start")) {
    if (*f == "rest") m.start = DemStart::rest;
    else if (*f == "column") m.start = DemStart::column;
    else if (*f == "local") m.start = DemStart::local;
    else if (*f == "nonlocal") m.start = DemStart::nonlocal;
    else if (*f == "profile") m.start = DemStart::profile;
    else if (*f == "state") m.start = DemStart::state;
    else s.fail("start", "must be \"rest\", \"column\", \"local\", \"nonlocal\", \"profile\" or \"state\" (the "
                         "flow the DEM starts from)");
  }
  if (auto f = s.string("start_profile")) {
    if (m.start != DemStart::profile)
      s.fail("start_profile", "is read only with start = \"profile\"");
    m.start_profile = *f;
    const fs::path file = fs::path(*f).is_absolute() ? fs::path(*f) : fs::path(s.file()).parent_path() / *f;
    m.start_profile_path = file.lexically_normal().string();
    check_start_profile(s, m.start_profile_path);
  } else if (m.start == DemStart::profile) {
    s.fail_missing("start_profile", "the profile.csv to start from (start = \"profile\"; relative to the case file)");
  }
  if (auto f = s.string("start_state")) {
    if (m.start != DemStart::state) s.fail("start_state", "is read only with start = \"state\"");
    m.start_state = *f;
    const fs::path dir = fs::path(*f).is_absolute() ? fs::path(*f) : fs::path(s.file()).parent_path() / *f;
    m.start_state_path = dir.lexically_normal().string();
    for (const char* need : {"case.toml", "dem/state.bin"})
      if (!fs::is_regular_file(dir / need))
        s.fail("start_state", fmt::format("{} has no {} (a run directory with its case.toml and dem/state.bin, a "
                                          "checkpoint of that case; relative to the case file)",
                                          m.start_state_path, need));
  } else if (m.start == DemStart::state) {
    s.fail_missing("start_state", "the run directory whose particles to start from (start = \"state\": case.toml "
                                  "and dem/state.bin; relative to the case file)");
  }
  if (auto x = s.number("target_error"))
    m.target_error = non_negative(s, "target_error", *x, " (standard error of u in sqrt(g d); 0 = average for average_time)");

  // Consistency: what the run protocol needs must fit into the bounds given.
  if (m.sample_interval < m.dt)
    s.fail("sample_interval", fmt::format("must be >= dem.dt = {} s", m.dt));
  if (m.sample_interval > m.average_time)
    s.fail("sample_interval", fmt::format("must be <= dem.average_time = {} s (no sample would be "
                                          "taken)", m.average_time));
  const double t_needed = (m.steady_blocks + 1) * m.steady_window + m.average_time;
  if (m.t_max < t_needed) {
    const std::string problem = fmt::format(
        "must be >= (steady_blocks + 1) steady_window + average_time = {} s (the test's span and "
        "its hold to detect steady state, then the averaging time)", t_needed);
    if (s.has("t_max")) s.fail("t_max", problem);
    s.fail_default("t_max", fmt::format("{}", m.t_max), s.line(), problem);
  }

  // The time step must resolve the shortest collision: two of the smallest spheres meeting at
  // the largest expected impact speed. Base contacts last longer (m* = m, larger R*).
  const double d_min = (1.0 - p.size_spread) * p.d;
  const double t_c = hertz_contact_time(d_min, p.density, p.youngs_modulus, p.poisson_ratio,
                                        m.max_impact_speed);
  if (t_c / m.dt > kMaxStepsPerContact && !m.allow_long_run) {
    const std::string problem = fmt::format(
        "resolves the shortest Hertz contact (t_c = {:.4g} s) with {:.3g} steps; more than {:g} "
        "only multiplies the cost (10-50 suffice), so dt should be >= {:.4g} s (or set "
        "dem.allow_long_run = true)",
        t_c, t_c / m.dt, kMaxStepsPerContact, t_c / kMaxStepsPerContact);
    if (s.has("dt")) s.fail("dt", problem);
    s.fail_default("dt", fmt::format("{}", m.dt), particles_section.line_of_key("youngs_modulus"),
                   problem + " (set dem.dt)");
  }
  if (t_c / m.dt < kMinStepsPerContact) {
    const std::string problem = fmt::format(
        "too large to resolve a Hertz contact: two spheres of the smallest diameter (1 - "
        "size_spread) d = {:.4g} m meeting at {} m/s touch for t_c = {:.4g} s, i.e. {:.3g} steps; "
        "the rule is t_c/dt >= {}, so dt must be <= {:.4g} s",
        d_min, m.max_impact_speed, t_c, t_c / m.dt, kMinStepsPerContact, t_c / kMinStepsPerContact);
    if (s.has("dt")) s.fail("dt", problem);
    // The default dt is at fault: point at the stiffness that makes the contact so short.
    s.fail_default("dt", fmt::format("{}", m.dt), particles_section.line_of_key("youngs_modulus"),
                   problem + " (set dem.dt)");
  }
  return m;
}

// A run the machine cannot hold or finish is refused before it starts: the particle count
// against memory, and the step count times the particles against a month of one core (unless
// dem.allow_long_run). The DEM's rate is about 1e7 particle-steps per second and core
// (docs/performance.md), 2 kB a particle with its neighbour lists.
void check_run_cost(const Section& dem, const Section& flow, const Case& c) {
  const CaseDerived dv = derive(c);
  const double particles = dv.n_flow_estimate + dv.n_base_estimate;
  if (!(particles <= kMaxParticles)) {
    const std::string problem = fmt::format(
        "the box L x W x H = {:g} x {:g} x {:g} d holds about {:.3g} particles, more than the {:g} "
        "basalt runs (memory: about 2 kB each)",
        c.flow.L_over_d, c.flow.W_over_d, c.flow.H_over_d, particles, kMaxParticles);
    // name the dimension that makes the box so large (the largest in d)
    const Case::Flow& f = c.flow;
    const char* key = f.L_over_d >= f.W_over_d && f.L_over_d >= f.H_over_d ? "L_over_d"
                      : f.W_over_d >= f.H_over_d                            ? "W_over_d"
                                                                            : "H_over_d";
    if (flow.has(key)) flow.fail(key, problem);
    flow.fail("H_over_d", problem);
  }
  const double steps = c.dem.t_max / c.dem.dt;
  const double core_seconds = steps * particles / kParticleStepsPerCoreSecond;
  if (!(core_seconds <= kMaxRunCoreSeconds) && !c.dem.allow_long_run) {
    const std::string problem = fmt::format(
        "{:.3g} steps of dt = {:g} s for about {:.3g} particles would take about {:.3g} core-days "
        "at {:g} particle-steps per second; more than {:g} days is refused (set "
        "dem.allow_long_run = true to run it anyway)",
        steps, c.dem.dt, particles, core_seconds / 86400.0, kParticleStepsPerCoreSecond,
        kMaxRunCoreSeconds / 86400.0);
    if (dem.has("t_max")) dem.fail("t_max", problem);
    dem.fail_default("t_max", fmt::format("{}", c.dem.t_max), dem.line(), problem);
  }
}

}  // namespace basalt::coupling::case_sections
