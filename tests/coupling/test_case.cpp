// Case files: every shipped case loads; malformed cases are refused with a message that names
// the line, the key and the value; every Table 1 row of the paper is checked against eq. 2.1;
// derived quantities invert exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <fstream>
#include <map>
#include <numbers>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "basalt/coupling/case.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/coupling/shallow_case.hpp"
#include "basalt/coupling/shear_command.hpp"
#include "basalt/coupling/wall_shear_command.hpp"
#include "basalt/coupling/solve_command.hpp"
#include "basalt/coupling/sweep_command.hpp"

namespace fs = std::filesystem;
using namespace basalt::coupling;

namespace {

const fs::path kSource = BASALT_SOURCE_DIR;

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A valid scene; the malformed cases below are one edit away from it.
const std::string kValid = R"(name = "probe"
[particles]
d = 0.005
size_spread = 0.1
density = 2650.0
youngs_modulus = 5.0e7
poisson_ratio = 0.4
restitution = 0.8
friction = 0.5
[base]
kind = "lattice"
size_ratio = 2.0
spacing = 0.299
[flow]
theta_deg = 25.0
H_over_d = 10.0
)";

// kValid with the first occurrence of `from` replaced by `to` (the edit must apply).
std::string edit(const std::string& from, const std::string& to, std::string text = kValid) {
  const auto pos = text.find(from);
  if (pos == std::string::npos) throw std::logic_error("edit target not found: " + from);
  return text.replace(pos, from.size(), to);
}
std::string append(const std::string& extra) { return kValid + extra; }

// 1-based line of the first line containing `marker`.
int line_containing(const std::string& text, const std::string& marker) {
  std::istringstream in(text);
  std::string l;
  for (int n = 1; std::getline(in, l); ++n)
    if (l.find(marker) != std::string::npos) return n;
  throw std::logic_error("marker not found: " + marker);
}

}  // namespace

// ---- every shipped case loads ---------------------------------------------------------------

TEST(CaseFiles, EveryFileInCasesLoadsAndDescribes) {
  std::size_t n = 0, n_calibrations = 0;
  std::set<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(kSource / "cases")) {
    if (!e.is_regular_file() || e.path().extension() != ".toml") continue;
    SCOPED_TRACE(e.path().string());
    if (e.path().parent_path().filename() == "sweeps") {  // sweep files name a case: see below
      ASSERT_NO_THROW(load_sweep(e.path().string())) << e.path();
      continue;
    }
    if (e.path().parent_path().filename() == "calibration") {  // a calibrated closure: below
      ++n_calibrations;
      continue;
    }
    if (e.path().parent_path().filename() == "shallow") {  // depth-averaged scenes (docs/shallow.md)
      ASSERT_NO_THROW(load_shallow_case(e.path().string())) << e.path();
      continue;
    }
    if (e.path().parent_path().filename() == "rheometer") {  // the rheometer's (docs/dem-simple-shear.md)
      ASSERT_NO_THROW(load_shear_case(e.path().string())) << e.path();
      continue;
    }
    if (e.path().parent_path().filename() == "wall_shear") {  // the rheometer with walls (docs/dem-wall-shear.md)
      ASSERT_NO_THROW(load_wall_shear_case(e.path().string())) << e.path();
      continue;
    }
    Case c;
    ASSERT_NO_THROW(c = load_case(e.path().string())) << e.path();
    EXPECT_FALSE(describe_case(c).empty());
    // cases/reference/ keeps, with each stored result, a copy of the case that made it
    // (provenance): it must still load, and it repeats its source's name
    if (e.path().string().find("/cases/reference/") != std::string::npos) continue;
    EXPECT_TRUE(names.insert(c.name).second) << "duplicate case name " << c.name;
    ++n;
  }
  // default + 28 main + 8 same_Ra + 4 same_H_different_d + 8 rows x 9 e_n values (more cases
  // may be added; none may go missing).
  EXPECT_GE(n, 1u + 28u + 8u + 4u + 72u);
  // nonlocal.toml, kinetic.toml, column_wall.toml, pouliquen_Ra0.25.toml, pouliquen_Ra0.75.toml,
  // pouliquen_Ra0.75_hstop.toml, pouliquen_Ra0.75_spread0.15.toml, pouliquen_Ra0.25_spread0.15.toml,
  // development_Ra0.25_from_Ra0.75.toml, development_spread0.15.toml, development_state_Ra0.27_from_Ra0.75.toml
  EXPECT_EQ(n_calibrations, 11u);
}

TEST(CaseFiles, MeasuredBasalFrictionIsTheOneTheShallowCasesUse) {
  // cases/calibration/pouliquen_Ra*.toml (`basalt calibrate --model pouliquen`): the [[stretch]]
  // each gives is the one pasted into the shallow cases that cite it, value for value.
  auto stretch_of = [](const std::string& file) {
    std::ifstream in(kSource / "cases/calibration" / file);
    std::map<std::string, double> v;
    std::string line;
    bool inside = false;
    while (std::getline(in, line)) {
      if (!line.empty() && line[0] == '[') inside = line == "[[stretch]]";
      else if (inside && !line.empty() && line[0] != '#' && line.find(" = ") != std::string::npos)
        v[line.substr(0, line.find(" = "))] = std::stod(line.substr(line.find(" = ") + 3));
    }
    return v;
  };
  auto expect_stretch = [](const ShallowCase::Stretch& st, const std::map<std::string, double>& v) {
    const auto* f = std::get_if<basalt::continuum::shallow::PouliquenForterreFriction>(&st.friction);
    ASSERT_NE(f, nullptr);
    EXPECT_EQ(f->hstop.theta1_deg, v.at("theta1_deg"));
    EXPECT_EQ(f->theta3_deg, v.at("theta3_deg"));
    EXPECT_EQ(f->beta, v.at("beta"));
    // a static branch measured from h_stop runs carries its own A and theta2
    const basalt::continuum::HstopParameters paper{};
    EXPECT_EQ(f->hstop.A, v.contains("A") ? v.at("A") : paper.A);
    EXPECT_EQ(f->hstop.theta2_deg, v.contains("theta2_deg") ? v.at("theta2_deg") : paper.theta2_deg);
  };
  // each shallow case that cites a calibration, and the calibration of each of its stretches
  struct Use {
    const char* shallow_case;
    std::vector<const char*> calibrations;  // per stretch
  };
  const std::vector<Use> uses{
      {"slope_finite_release_dem.toml", {"pouliquen_Ra0.75.toml"}},
      {"slope_roughness_step_dem.toml", {"pouliquen_Ra0.75.toml", "pouliquen_Ra0.25.toml"}},
      {"slope_finite_release_dem_hstop.toml", {"pouliquen_Ra0.75_hstop.toml"}},
      {"slope_finite_release_spread0.15_dem.toml", {"pouliquen_Ra0.75_spread0.15.toml"}},
      {"slope_release_block_start_spread0.15_dem.toml", {"pouliquen_Ra0.75_spread0.15.toml"}},
      {"slope_roughness_step_spread0.15_dem.toml", {"pouliquen_Ra0.75_spread0.15.toml", "pouliquen_Ra0.25.toml"}},
      {"slope_roughness_step_spread0.15_dem_both.toml",
       {"pouliquen_Ra0.75_spread0.15.toml", "pouliquen_Ra0.25_spread0.15.toml"}},
  };
  for (const auto& use : uses) {
    SCOPED_TRACE(use.shallow_case);
    const ShallowCase c = load_shallow_case((kSource / "cases/shallow" / use.shallow_case).string());
    ASSERT_EQ(c.stretches.size(), use.calibrations.size());
    for (std::size_t k = 0; k < c.stretches.size(); ++k) {
      const auto v = stretch_of(use.calibrations[k]);
      // R_a, theta1, theta3, beta; with a static branch measured from h_stop runs also A, theta2
      ASSERT_TRUE(v.size() == 4u || v.size() == 6u) << use.calibrations[k];
      expect_stretch(c.stretches[k], v);
    }
  }
}

TEST(CaseFiles, CalibratedClosurePastesIntoACase) {
  // cases/calibration/nonlocal.toml: its [nonlocal] table, pasted as [continuum.nonlocal], is
  // read by the case parser with the values the file gives.
  std::ifstream in(kSource / "cases/calibration/nonlocal.toml");
  ASSERT_TRUE(in);
  std::string line, table;
  bool inside = false;
  std::map<std::string, double> values;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '[') inside = line == "[nonlocal]";
    else if (inside && !line.empty() && line[0] != '#' && line.find(" = ") != std::string::npos) {
      table += line + "\n";
      values[line.substr(0, line.find(" = "))] = std::stod(line.substr(line.find(" = ") + 3));
    }
  }
  ASSERT_EQ(values.size(), 5u);
  const Case c = parse_case(kValid + "\n[continuum.nonlocal]\n" + table, "probe.toml");
  const auto& nl = c.continuum.nonlocal;
  EXPECT_EQ(nl.A, values.at("A"));
  EXPECT_EQ(nl.wall_slip_factor, values.at("wall_slip_factor"));
  EXPECT_EQ(nl.critical_roughness, values.at("critical_roughness"));
  EXPECT_EQ(nl.wall_fluidity_rough, values.at("wall_fluidity_rough"));
  EXPECT_EQ(nl.wall_fluidity_slip, values.at("wall_fluidity_slip"));
}

TEST(CaseFiles, DefaultIsThePaperSceneAtHOverD10) {
  const Case c = load_case((kSource / "cases/default.toml").string());
  EXPECT_EQ(c.name, "default");
  EXPECT_DOUBLE_EQ(c.particles.d, 0.005);
  EXPECT_DOUBLE_EQ(c.particles.size_spread, 0.1);
  EXPECT_DOUBLE_EQ(c.particles.density, 2650);
  EXPECT_DOUBLE_EQ(c.particles.youngs_modulus, 5e7);
  EXPECT_DOUBLE_EQ(c.particles.poisson_ratio, 0.4);
  EXPECT_DOUBLE_EQ(c.particles.restitution, 0.8);
  EXPECT_DOUBLE_EQ(c.particles.friction, 0.5);
  EXPECT_EQ(c.base.kind, BaseKind::lattice);
  EXPECT_EQ(c.base.given, RoughnessInput::spacing);
  EXPECT_NEAR(c.base.roughness, 0.25, 5e-5);
  EXPECT_DOUBLE_EQ(c.base.wall_friction, 0.5);
  EXPECT_DOUBLE_EQ(c.flow.theta_deg, 25);
  EXPECT_DOUBLE_EQ(c.flow.H_over_d, 10);
  EXPECT_DOUBLE_EQ(c.flow.L_over_d, 20);
  EXPECT_DOUBLE_EQ(c.flow.W_over_d, 10);
  EXPECT_GT(c.dem.t_max, 0);
  // A bound, not the run length. Measured realisations were steady at 27.2 s (1 thread) and
  // 37.6 s (2 threads); the rule needs a further 6 s, then 3 s of averaging: leave room for
  // the spread. At most 90 s keeps a flow that never settles within about 25 min on 2 cores.
  EXPECT_GE(c.dem.t_max, 60);
  EXPECT_LE(c.dem.t_max, 90);
  EXPECT_GE(c.dem.steady_window, 2.0);  // docs/dem-protocols.md: shorter windows pass accelerating flows
  const CaseDerived dv = derive(c);
  // 0.6 * 20 * 10 * 10 / ((pi/6)(1 + 0.01)) = 2269.1
  EXPECT_NEAR(dv.n_flow_estimate, 1200.0 / (std::numbers::pi / 6 * 1.01), 1e-9);
  EXPECT_NEAR(dv.hold_up_over_d, 6.0, 1e-12);
}

TEST(CaseFiles, DefaultsOfOptionalKeys) {
  const Case c = parse_case(kValid, "probe.toml");
  EXPECT_DOUBLE_EQ(c.base.wall_friction, 0.5);
  EXPECT_DOUBLE_EQ(c.base.restitution, 0.8);
  EXPECT_DOUBLE_EQ(c.flow.L_over_d, 20);
  EXPECT_DOUBLE_EQ(c.flow.W_over_d, 10);
  EXPECT_DOUBLE_EQ(c.dem.dt, 1e-5);
  EXPECT_EQ(c.dem.seed, 1u);
  EXPECT_EQ(c.dem.threads, 0);
  ASSERT_EQ(c.continuum.models.size(), 4u);
  EXPECT_EQ(c.continuum.models.back(), ContinuumModel::nonlocal);
  EXPECT_DOUBLE_EQ(c.continuum.kinetic_phi_c, basalt::continuum::kCalibratedKineticPhiC);
  EXPECT_FALSE(c.continuum.hold_up_given);
  EXPECT_DOUBLE_EQ(c.continuum.hold_up_over_d, 0.6 * 10);
  EXPECT_DOUBLE_EQ(c.continuum.alpha, 0.72);
  EXPECT_DOUBLE_EQ(c.continuum.beta, 1.42);
  EXPECT_TRUE(c.continuum.berzi_lambda);
  EXPECT_EQ(c.continuum.local_wall, basalt::continuum::LocalWall::measured);
  EXPECT_EQ(c.continuum.nonlocal_wall, basalt::continuum::NonlocalWallSource::measured);
  EXPECT_DOUBLE_EQ(c.output.bin_over_d, 1.0);
  EXPECT_EQ(c.output.snapshot_format, SnapshotFormat::vtu);
  EXPECT_TRUE(c.output.snapshot_base);
  // size_spread is optional too
  const Case c2 = parse_case(edit("size_spread = 0.1\n", ""), "probe.toml");
  EXPECT_DOUBLE_EQ(c2.particles.size_spread, 0.1);
}

TEST(CaseFiles, CorrelationLengthFloorFollowsTheBaseConditionUnlessSet) {
  // unset: L >= d with the calibrated wall (its table was measured so), the paper's L with the
  // energy flux (the paper's model); set, it is what the key says under either condition
  const Case wall = parse_case(kValid, "probe.toml");
  EXPECT_FALSE(wall.continuum.column.correlation_length_floor.has_value());
  EXPECT_TRUE(column_options(wall).correlation_length_floor);
  const Case flux = parse_case(append("[continuum.column]\nbase_condition = \"energy_flux\"\n"), "probe.toml");
  EXPECT_FALSE(column_options(flux).correlation_length_floor);
  const Case wall_off = parse_case(append("[continuum.column]\ncorrelation_length_floor = false\n"), "probe.toml");
  EXPECT_FALSE(column_options(wall_off).correlation_length_floor);
  const Case flux_on = parse_case(
      append("[continuum.column]\nbase_condition = \"energy_flux\"\ncorrelation_length_floor = true\n"), "probe.toml");
  EXPECT_TRUE(column_options(flux_on).correlation_length_floor);
  EXPECT_THROW(parse_case(append("[continuum.column]\ncorrelation_length_floor = 1\n"), "probe.toml"), CaseError);
}

TEST(CaseFiles, IntegerIsAcceptedWhereAFloatIsExpected) {
  const Case c = parse_case(edit("theta_deg = 25.0", "theta_deg = 25"), "probe.toml");
  EXPECT_DOUBLE_EQ(c.flow.theta_deg, 25.0);
}

TEST(CaseFiles, EveryOptionalSectionParses) {
  const Case c = parse_case(append(R"([dem]
dt = 5e-6
t_max = 30
seed = 42
threads = 2
steady_window = 1.5
simd = "scalar"
steady_blocks = 3
steady_tolerance = 0.05
average_time = 4
sample_interval = 0.02
checkpoint_interval = 0
[continuum]
models = ["column", "local"]
hold_up_over_d = 7.5
alpha = 0.7
beta = 1.5
berzi_lambda = false
local_wall = "paper"
nonlocal_wall = "calibrated"
[continuum.column]
mesh_density = 2.0
max_nodes = 800
tolerance = 1e-9
m_eps = 1e-5
base_condition = "energy_flux"
base_energy = "maxwellian_bumpy"
frictional_base_restitution = true
[output]
bin_over_d = 0.5
kernel_width_over_d = 0.5
snapshot_interval = 0.1
snapshot_format = "lammps"
snapshot_base = false
plot = false
[series]
name = "main"
row = "R_a = 0.25"
table_R_a = 0.25
H_over_d = [20, 40, 60]
theta_deg = [23, 24.5]
note = "n"
)"),
                            "probe.toml");
  EXPECT_DOUBLE_EQ(c.dem.dt, 5e-6);
  EXPECT_EQ(c.dem.seed, 42u);
  EXPECT_EQ(c.dem.threads, 2);
  EXPECT_EQ(c.dem.steady_blocks, 3);
  EXPECT_EQ(c.dem.simd, basalt::dem::SimdLevel::scalar);
  EXPECT_DOUBLE_EQ(c.dem.checkpoint_interval, 0);
  ASSERT_EQ(c.continuum.models.size(), 2u);
  EXPECT_EQ(c.continuum.models[0], ContinuumModel::column);
  EXPECT_TRUE(c.continuum.hold_up_given);
  EXPECT_DOUBLE_EQ(c.continuum.hold_up_over_d, 7.5);
  EXPECT_FALSE(c.continuum.berzi_lambda);
  EXPECT_EQ(c.continuum.local_wall, basalt::continuum::LocalWall::paper);
  EXPECT_EQ(c.continuum.nonlocal_wall, basalt::continuum::NonlocalWallSource::calibrated);
  EXPECT_EQ(c.continuum.column.max_nodes, 800);
  EXPECT_DOUBLE_EQ(c.continuum.column.m_eps, 1e-5);
  EXPECT_EQ(c.continuum.column.base_condition, basalt::continuum::BaseCondition::energy_flux);
  EXPECT_EQ(c.continuum.column.base_energy, basalt::continuum::BaseEnergyModel::maxwellian_bumpy);
  EXPECT_TRUE(c.continuum.column.frictional_base_restitution);
  EXPECT_EQ(c.output.snapshot_format, SnapshotFormat::lammps);
  EXPECT_FALSE(c.output.snapshot_base);
  EXPECT_FALSE(c.output.plot);
  EXPECT_EQ(c.series.H_over_d, (std::vector<double>{20, 40, 60}));
  EXPECT_EQ(c.series.theta_deg, (std::vector<double>{23, 24.5}));
}

TEST(CaseFiles, DescribeNamesTheDerivedQuantities) {
  const std::string s = describe_case(parse_case(kValid, "probe.toml"));
  for (const char* word : {"d_b = 0.0025", "roughness", "psi", "flow particles", "base particles",
                           "contact time", "steps per contact", "hold_up_over_d", "19.2"})
    EXPECT_NE(s.find(word), std::string::npos) << word << "\n" << s;
}

// ---- malformed cases: inline ------------------------------------------------------------------

namespace {
struct Malformed {
  const char* label;
  std::string text;
  std::string marker;  // text on the line the error must name ("" = line 1)
  std::string key;     // dotted key the message must name ("" for syntax errors)
  std::string value;   // the value as the message must show it
  std::string hint;    // a phrase of what is allowed / why
};

// gtest prints a parameter by its label, not as bytes.
void PrintTo(const Malformed& m, std::ostream* os) { *os << m.label; }

std::vector<Malformed> malformed_cases() {
  return {
      // unknown keys, one per level
      {"UnknownTopLevelKey", edit("name = \"probe\"", "name = \"probe\"\nnmae = \"x\""), "nmae", "nmae", "\"x\"", "did you mean 'name'"},
      {"UnknownTopLevelTable", edit("[particles]", "[partciles]"), "[partciles]", "partciles",
       "(table)", "did you mean 'particles'"},
      {"UnknownParticlesKey", edit("youngs_modulus", "young_modulus"), "young_modulus",
       "particles.young_modulus", "5.0e7", "did you mean 'particles.youngs_modulus'"},
      {"UnknownBaseKey", edit("spacing = 0.299", "roughnes = 0.25"), "roughnes", "base.roughnes",
       "0.25", "did you mean 'base.roughness'"},
      {"UnknownFlowKey", edit("theta_deg = 25.0", "theta = 25.0"), "theta =", "flow.theta", "25.0",
       "did you mean 'flow.theta_deg'"},
      {"UnknownDemKey", append("[dem]\ntimestep = 1e-5\n"), "timestep", "dem.timestep", "1e-5",
       "unknown key in [dem]"},
      {"UnknownContinuumKey", append("[continuum]\nalpa = 0.7\n"), "alpa", "continuum.alpa", "0.7",
       "did you mean 'continuum.alpha'"},
      {"UnknownColumnKey", append("[continuum.column]\nmesh_size = 100\n"), "mesh_size",
       "continuum.column.mesh_size", "100", "unknown key in [continuum.column]"},
      {"UnknownOutputKey", append("[output]\nbin_over = 1.0\n"), "bin_over", "output.bin_over",
       "1.0", "did you mean 'output.bin_over_d'"},
      {"UnknownSeriesKey", append("[series]\nrows = \"x\"\n"), "rows", "series.rows", "\"x\"",
       "did you mean 'series.row'"},
      // missing required keys
      {"MissingName", edit("name = \"probe\"\n", ""), "", "name", "(missing)", "required"},
      {"MissingParticlesD", edit("d = 0.005\n", ""), "[particles]", "particles.d", "(missing)",
       "mean particle diameter"},
      {"MissingFlowTable", edit("[flow]\ntheta_deg = 25.0\nH_over_d = 10.0\n", ""), "", "flow",
       "(missing)", "theta_deg and H_over_d"},
      {"MissingBaseKind", edit("kind = \"lattice\"\n", ""), "[base]", "base.kind", "(missing)",
       "\"flat\", \"lattice\", \"random\""},
      {"MissingTheta", edit("theta_deg = 25.0\n", ""), "[flow]", "flow.theta_deg", "(missing)",
       "0 < theta_deg < 90"},
      {"MissingLatticeGeometry", edit("spacing = 0.299\n", ""), "[base]", "base.spacing",
       "(missing)", "exactly one of base.spacing and base.roughness"},
      {"MissingRandomGeometry", edit("kind = \"lattice\"\nsize_ratio = 2.0\nspacing = 0.299",
                                     "kind = \"random\"\nsize_ratio = 2.0"),
       "[base]", "base.areal_density", "(missing)", "exactly one of base.areal_density and base.roughness"},
      {"MissingSizeRatio", edit("size_ratio = 2.0\n", ""), "[base]", "base.size_ratio", "(missing)",
       "r = d/d_b"},
      // wrong types
      {"StringForNumber", edit("d = 0.005", "d = \"5mm\""), "d = ", "particles.d", "\"5mm\"",
       "must be a number, got a string"},
      {"BoolForNumber", edit("theta_deg = 25.0", "theta_deg = true"), "theta_deg", "flow.theta_deg",
       "true", "must be a number, got a boolean"},
      {"FloatForInteger", append("[dem]\nseed = 1.5\n"), "seed", "dem.seed", "1.5",
       "must be an integer, got a float"},
      {"StringForArray", append("[continuum]\nmodels = \"local\"\n"), "models", "continuum.models",
       "\"local\"", "must be an array"},
      {"StringForBool", append("[continuum]\nberzi_lambda = \"yes\"\n"), "berzi_lambda",
       "continuum.berzi_lambda", "\"yes\"", "must be a boolean"},
      {"UnknownLocalWall", append("[continuum]\nlocal_wall = \"cells\"\n"), "local_wall", "continuum.local_wall",
       "\"cells\"", "must be \"measured\""},
      {"UnknownNonlocalWall", append("[continuum]\nnonlocal_wall = \"fitted\"\n"), "nonlocal_wall",
       "continuum.nonlocal_wall", "\"fitted\"", "must be \"measured\""},
      {"NumberForName", edit("name = \"probe\"", "name = 5"), "name", "name", "5",
       "must be a string, got an integer"},
      {"IntegerInModels", append("[continuum]\nmodels = [\"local\", 3]\n"), "models",
       "continuum.models", "[\"local\", 3]", "array of strings"},
      {"TableForValue", append("[flow.L_over_d]\nx = 1\n"), "[flow.L_over_d]", "flow.L_over_d",
       "(table)", "must be a number, got a table"},
      {"MisspelledKind", edit("\"lattice\"", "\"lattise\""), "kind", "base.kind", "\"lattise\"",
       "did you mean \"lattice\""},
      {"UnknownModel", append("[continuum]\nmodels = [\"colum\"]\n"), "models", "continuum.models",
       "[\"colum\"]", "did you mean \"column\""},
      {"DuplicateModel", append("[continuum]\nmodels = [\"local\", \"local\"]\n"), "models",
       "continuum.models", "[\"local\", \"local\"]", "twice"},
      {"UnknownSnapshotFormat", append("[output]\nsnapshot_format = \"vtk\"\n"), "snapshot_format",
       "output.snapshot_format", "\"vtk\"", "\"vtu\""},
      // physically impossible values
      {"RoughnessAboveOne", edit("spacing = 0.299", "roughness = 1.2"), "roughness",
       "base.roughness", "1.2", "must be in (0, 1] (R_a > 1 means flowing particles fill the base voids"},
      {"SpacingTooLargeForR", edit("spacing = 0.299", "spacing = 1.7"), "spacing", "base.spacing",
       "1.7", "[0, 1.59808] for size_ratio r = 2"},
      {"NegativeSpacing", edit("spacing = 0.299", "spacing = -0.1"), "spacing", "base.spacing",
       "-0.1", "must be >= 0"},
      {"RoughnessBelowTouchingLattice", edit("spacing = 0.299", "roughness = 0.1"), "roughness",
       "base.roughness", "0.1", "[0.148148, 1]"},
      {"SizeRatioTooSmallForLattice", edit("size_ratio = 2.0", "size_ratio = 0.1"), "size_ratio",
       "base.size_ratio", "0.1", "must be >= 0.1547"},
      {"ZeroSizeRatio", edit("size_ratio = 2.0", "size_ratio = 0"), "size_ratio", "base.size_ratio",
       "0", "must be > 0"},
      {"NegativeDiameter", edit("d = 0.005", "d = -0.005"), "d = ", "particles.d", "-0.005",
       "must be > 0 (m)"},
      {"ZeroDiameter", edit("d = 0.005", "d = 0.0"), "d = ", "particles.d", "0.0", "must be > 0"},
      {"NanDiameter", edit("d = 0.005", "d = nan"), "d = ", "particles.d", "nan", "finite"},
      {"ZeroDensity", edit("density = 2650.0", "density = 0"), "density", "particles.density", "0",
       "must be > 0"},
      {"ThetaNinety", edit("theta_deg = 25.0", "theta_deg = 90"), "theta_deg", "flow.theta_deg",
       "90", "(0, 90)"},
      {"ThetaZero", edit("theta_deg = 25.0", "theta_deg = 0.0"), "theta_deg", "flow.theta_deg",
       "0.0", "(0, 90)"},
      {"RestitutionAboveOne", edit("restitution = 0.8", "restitution = 1.2"), "restitution",
       "particles.restitution", "1.2", "(0, 1]"},
      {"BaseRestitutionZero", edit("spacing = 0.299", "spacing = 0.299\nrestitution = 0.0"),
       "restitution = 0.0", "base.restitution", "0.0", "(0, 1]"},
      {"NegativeFriction", edit("friction = 0.5", "friction = -0.1"), "friction",
       "particles.friction", "-0.1", "must be >= 0"},
      {"NegativeWallFriction", edit("spacing = 0.299", "spacing = 0.299\nwall_friction = -1"),
       "wall_friction", "base.wall_friction", "-1", "must be >= 0"},
      {"PoissonHalf", edit("poisson_ratio = 0.4", "poisson_ratio = 0.5"), "poisson_ratio",
       "particles.poisson_ratio", "0.5", "(-1, 0.5)"},
      {"PoissonMinusOne", edit("poisson_ratio = 0.4", "poisson_ratio = -1"), "poisson_ratio",
       "particles.poisson_ratio", "-1", "(-1, 0.5)"},
      {"SizeSpreadHalf", edit("size_spread = 0.1", "size_spread = 0.5"), "size_spread",
       "particles.size_spread", "0.5", "[0, 0.5)"},
      {"NegativeSizeSpread", edit("size_spread = 0.1", "size_spread = -0.1"), "size_spread",
       "particles.size_spread", "-0.1", "[0, 0.5)"},
      // R_a = 0.75 holds the mean sphere, but with a +-20 % spread the 0.8 d spheres fall through
      {"SmallestSpheresFallThroughLattice",
       edit("size_spread = 0.1", "size_spread = 0.2", edit("spacing = 0.299", "spacing = 1.25")),
       "size_spread", "particles.size_spread", "0.2", "fall through the holes of the [base] lattice"},
      {"SpreadFallsThroughOpenLattice", edit("spacing = 0.299", "spacing = 1.5"), "size_spread",
       "particles.size_spread", "0.1", "size_spread must be < 0.04219"},
      {"ZeroThickness", edit("H_over_d = 10.0", "H_over_d = 0"), "H_over_d", "flow.H_over_d", "0",
       "must be > 0"},
      // values no granular material has (dem::MaterialLimits) and runs no machine finishes
      {"DiameterOfAPlanet", edit("d = 0.005", "d = 1e308"), "d", "particles.d", "1e308",
       "must be in [1e-06, 1] m"},
      {"DensityBeyondMetals", edit("density = 2650.0", "density = 1e308"), "density",
       "particles.density", "1e308", "must be in [100, 30000] kg/m^3"},
      {"ModulusOfNothing", edit("youngs_modulus = 5.0e7", "youngs_modulus = 1e-30"),
       "youngs_modulus", "particles.youngs_modulus", "1e-30", "from soft gels to diamond"},
      {"FrictionThatNeverSlides", edit("friction = 0.5", "friction = 1e308"), "friction",
       "particles.friction", "1e308", "must be in [0, 10]"},
      {"TimeStepOfNothing", edit("H_over_d = 10.0", "H_over_d = 10.0\n[dem]\ndt = 1e-30"), "dt",
       "dem.dt", "1e-30", "more than 10000 only multiplies the cost"},
      {"RunOfAges", edit("H_over_d = 10.0", "H_over_d = 10.0\n[dem]\nt_max = 1e308"), "t_max",
       "dem.t_max", "1e308", "set dem.allow_long_run = true"},
      {"BoxOfAContinent", edit("H_over_d = 10.0", "H_over_d = 10.0\nL_over_d = 1e30"), "L_over_d",
       "flow.L_over_d", "1e30", "more than the 2e+07 basalt runs"},
      {"BoxTooShort", edit("H_over_d = 10.0", "H_over_d = 10.0\nL_over_d = 2"), "L_over_d",
       "flow.L_over_d", "2", "must be >= 3"},
      {"BothSpacingAndRoughness", edit("spacing = 0.299", "spacing = 0.299\nroughness = 0.25"),
       "roughness", "base.roughness", "0.25", "exactly one of base.spacing and base.roughness"},
      {"FlatWithSizeRatio", edit("kind = \"lattice\"\nsize_ratio = 2.0\nspacing = 0.299",
                                 "kind = \"flat\"\nsize_ratio = 2.0"),
       "size_ratio", "base.size_ratio", "2.0", "not allowed for a flat base"},
      {"FlatWithRoughness", edit("kind = \"lattice\"\nsize_ratio = 2.0\nspacing = 0.299",
                                 "kind = \"flat\"\nroughness = 0.1"),
       "roughness", "base.roughness", "0.1", "not allowed for a flat base"},
      {"LatticeWithArealDensity", edit("spacing = 0.299", "spacing = 0.299\nareal_density = 0.5"),
       "areal_density", "base.areal_density", "0.5", "only for a random base"},
      {"RandomWithSpacing", edit("kind = \"lattice\"", "kind = \"random\""), "spacing",
       "base.spacing", "0.299", "only for a lattice base"},
      {"RandomDenserThanClosePacking",
       edit("kind = \"lattice\"\nsize_ratio = 2.0\nspacing = 0.299",
            "kind = \"random\"\nsize_ratio = 2.0\nareal_density = 2.0"),
       "areal_density", "base.areal_density", "2.0", "densest random base"},
      {"RandomSparserThanVoidFilling",
       edit("kind = \"lattice\"\nsize_ratio = 2.0\nspacing = 0.299",
            "kind = \"random\"\nsize_ratio = 2.0\nareal_density = 0.1"),
       "areal_density", "base.areal_density", "0.1", "fill the base voids"},
      {"RandomRoughnessAboveOne",
       edit("kind = \"lattice\"\nsize_ratio = 2.0\nspacing = 0.299",
            "kind = \"random\"\nsize_ratio = 2.0\nroughness = 1.5"),
       "roughness", "base.roughness", "1.5", "(0, 1]"},
      {"DtTooLarge", append("[dem]\ndt = 1e-4\n"), "dt = ", "dem.dt", "1e-4",
       "too large to resolve a Hertz contact"},
      {"DefaultDtTooLargeForStiffParticles", edit("youngs_modulus = 5.0e7", "youngs_modulus = 5.0e11"),
       "youngs_modulus", "dem.dt", "1e-05 (default)", "t_c/dt >= 10"},
      {"TMaxShorterThanProtocol", append("[dem]\nt_max = 1.0\n"), "t_max", "dem.t_max", "1.0",
       "(steady_blocks + 1) steady_window + average_time"},
      {"StartProfileWithoutProfileStart", append("[dem]\nstart_profile = \"p.csv\"\n"), "start_profile",
       "dem.start_profile", "\"p.csv\"", "only with start = \"profile\""},
      {"ProfileStartWithoutItsFile", append("[dem]\nstart = \"profile\"\n"), "[dem]", "dem.start_profile",
       "(missing)", "the profile.csv to start from"},
      {"ProfileStartFromAMissingFile", append("[dem]\nstart = \"profile\"\nstart_profile = \"no/such.csv\"\n"),
       "start_profile", "dem.start_profile", "\"no/such.csv\"", "no such file"},
      {"UnknownSimdLevel", append("[dem]\nsimd = \"avx1024\"\n"), "simd", "dem.simd", "\"avx1024\"",
       "the contact laws' vector level"},
      {"SteadyBlocksZero", append("[dem]\nsteady_blocks = 0\n"), "steady_blocks", "dem.steady_blocks",
       "0", "[1, 100]"},
      {"TMaxShorterThanTheSpanOfTheSteadyTest",
       append("[dem]\nt_max = 40.0\nsteady_window = 6.0\nsteady_blocks = 5\naverage_time = 6.0\n"),
       "t_max", "dem.t_max", "40.0", "= 42 s"},
      {"StressFieldsWithoutFields", append("[output]\nfields_stress = true\n"), "fields_stress",
       "output.fields_stress", "true", "needs output.fields_bin_over_d > 0"},
      {"StressFieldsInNarrowBins", append("[output]\nfields_bin_over_d = 1.0\nfields_stress = true\n"),
       "fields_stress", "output.fields_stress", "true", "must not cross two bin faces"},
      {"ImpactSpeedOfNothing", append("[dem]\nmax_impact_speed = 0.0\n"), "max_impact_speed",
       "dem.max_impact_speed", "0.0", "[0.1, 30] m/s"},
      {"NegativeThreads", append("[dem]\nthreads = -1\n"), "threads", "dem.threads", "-1",
       "[0, 1024]"},
      {"NegativeSeed", append("[dem]\nseed = -3\n"), "seed", "dem.seed", "-3", ">= 0"},
      {"NegativeHoldUp", append("[continuum]\nhold_up_over_d = -1.0\n"), "hold_up_over_d",
       "continuum.hold_up_over_d", "-1.0", "must be > 0"},
      {"KineticPhiCAtRandomClosePacking", append("[continuum]\nkinetic_phi_c = 0.64\n"), "kinetic_phi_c",
       "continuum.kinetic_phi_c", "0.64", "must be in (0.5, 0.64)"},
      {"UnknownNonlocalKey", append("[continuum.nonlocal]\nxi = 2.0\n"), "xi", "continuum.nonlocal.xi",
       "2.0", "unknown key in [continuum.nonlocal]"},
      {"ZeroNonlocalAmplitude", append("[continuum.nonlocal]\nA = 0\n"), "A", "continuum.nonlocal.A", "0",
       "must be > 0 (nonlocal amplitude"},
      {"NegativeWallFluidity", append("[continuum.nonlocal]\nwall_fluidity_slip = -20.0\n"),
       "wall_fluidity_slip", "continuum.nonlocal.wall_fluidity_slip", "-20.0",
       "wall_fluidity_rough + wall_fluidity_slip must be > 0"},
      {"MisspeltNonlocalModel", append("[continuum]\nmodels = [\"nonlocl\"]\n"), "models", "continuum.models",
       "[\"nonlocl\"]", "did you mean \"nonlocal\"?"},
      {"UnknownBaseEnergy", append("[continuum.column]\nbase_condition = \"energy_flux\"\nbase_energy = \"richman\"\n"),
       "base_energy", "continuum.column.base_energy", "\"richman\"", "\"maxwellian_bumpy\""},
      {"UnknownBaseCondition", append("[continuum.column]\nbase_condition = \"flux\"\n"), "base_condition",
       "continuum.column.base_condition", "\"flux\"", "\"energy_flux\""},
      {"BaseEnergyOnCalibratedWall", append("[continuum.column]\nbase_energy = \"maxwellian_bumpy\"\n"),
       "base_energy", "continuum.column.base_energy", "\"maxwellian_bumpy\"",
       "applies to base_condition = \"energy_flux\" only"},
      {"MEpsTooLarge", append("[continuum.column]\nm_eps = 1.0\n"), "m_eps",
       "continuum.column.m_eps", "1.0", "hold_up/100"},
      {"BinThickerThanFlow", append("[output]\nbin_over_d = 20\n"), "bin_over_d",
       "output.bin_over_d", "20", "(0, flow.H_over_d]"},
      {"EmptyName", edit("name = \"probe\"", "name = \"\""), "name", "name", "\"\"", "non-empty"},
  };
}
}  // namespace

class MalformedCase : public ::testing::TestWithParam<Malformed> {};

TEST_P(MalformedCase, IsRefusedNamingLineKeyAndValue) {
  const Malformed& m = GetParam();
  const int line = m.marker.empty() ? 1 : line_containing(m.text, m.marker);
  try {
    parse_case(m.text, "probe.toml");
    FAIL() << "accepted:\n" << m.text;
  } catch (const CaseError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.line(), line) << what;
    EXPECT_EQ(e.key(), m.key) << what;
    EXPECT_EQ(e.value(), m.value) << what;
    EXPECT_EQ(what.rfind("probe.toml:" + std::to_string(line) + ": " + m.key + " = " + m.value +
                             ": ",
                         0),
              0u)
        << what;
    EXPECT_NE(what.find(m.hint), std::string::npos) << "hint '" << m.hint << "' not in: " << what;
  }
}

INSTANTIATE_TEST_SUITE_P(Inline, MalformedCase, ::testing::ValuesIn(malformed_cases()),
                         [](const auto& p) { return std::string(p.param.label); });

TEST(MalformedCase, AtLeastThirtyDistinctCases) {
  std::set<std::string> labels;
  for (const auto& m : malformed_cases()) labels.insert(m.label);
  EXPECT_GE(labels.size(), 30u);
  EXPECT_EQ(labels.size(), malformed_cases().size());
}

TEST(MalformedCase, SyntaxErrorNamesLineAndColumn) {
  const std::string text = edit("[base]", "[base");
  try {
    parse_case(text, "probe.toml");
    FAIL();
  } catch (const CaseError& e) {
    EXPECT_EQ(e.line(), line_containing(text, "[base"));
    EXPECT_GT(e.column(), 0);
    const std::string what = e.what();
    const std::string prefix = "probe.toml:" + std::to_string(e.line()) + ":" +
                               std::to_string(e.column()) + ": TOML syntax error: ";
    EXPECT_EQ(what.rfind(prefix, 0), 0u) << what;
  }
}

TEST(MalformedCase, EmptyFileIsRefused) {
  for (const char* text : {"", "\n\n", "# only a comment\n"}) {
    try {
      parse_case(text, "empty.toml");
      FAIL() << "accepted an empty file";
    } catch (const CaseError& e) {
      EXPECT_EQ(e.line(), 1);
      EXPECT_EQ(e.key(), "name");
      EXPECT_NE(std::string(e.what()).find("empty.toml:1: name = (missing): the case file is empty"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(MalformedCase, DuplicateKeyIsASyntaxError) {
  const std::string text = edit("d = 0.005", "d = 0.005\nd = 0.006");
  try {
    parse_case(text, "probe.toml");
    FAIL();
  } catch (const CaseError& e) {
    EXPECT_EQ(e.line(), line_containing(text, "d = 0.006"));
    EXPECT_NE(std::string(e.what()).find("TOML syntax error"), std::string::npos);
  }
}

TEST(MalformedCase, MissingFileIsACaseError) {
  EXPECT_THROW(load_case((kSource / "tests/coupling/malformed/does_not_exist.toml").string()),
               CaseError);
}

// ---- malformed cases: fixture files ---------------------------------------------------------
// Each file's first line says what the refusal must name:
//   # expect: line=N key=KEY value=VALUE
// (key and value may be empty for syntax errors; VALUE runs to the end of the line).

TEST(MalformedFiles, EachFixtureIsRefusedAsItsHeaderSays) {
  const std::regex header(R"(# expect: line=(\d+) key=(\S*) value=(.*))");
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(kSource / "tests/coupling/malformed")) {
    if (e.path().extension() != ".toml") continue;
    SCOPED_TRACE(e.path().string());
    const std::string text = read_text(e.path());
    std::smatch m;
    const std::string first = text.substr(0, text.find('\n'));
    ASSERT_TRUE(std::regex_match(first, m, header)) << "bad header: " << first;
    const int line = std::stoi(m[1]);
    try {
      load_case(e.path().string());
      ADD_FAILURE() << "accepted";
    } catch (const CaseError& err) {
      const std::string what = err.what();
      EXPECT_EQ(err.file(), e.path().string());
      EXPECT_EQ(err.line(), line) << what;
      EXPECT_EQ(err.key(), m[2].str()) << what;
      EXPECT_EQ(err.value(), m[3].str()) << what;
      EXPECT_EQ(what.rfind(e.path().string() + ":" + std::to_string(line) + ":", 0), 0u) << what;
    }
    ++n;
  }
  EXPECT_GE(n, 8u);
}

// ---- Table 1 of the paper, one test per row -------------------------------------------------
// For each row: eq. 2.1 on the printed (r, eps) gives the printed R_a to the table's two
// decimals, and the shipped case file for the row carries that geometry.

namespace {

const fs::path kPaper = kSource / "cases/paper";

// The table prints r = 0.67 and 1.67 for what are 2/3 and 5/3 (d_b = 1.5 d and 0.6 d); the
// case files use the exact fractions. Both satisfy the two-decimal check.
double file_r(double printed_r) {
  if (printed_r == 0.67) return 2.0 / 3.0;
  if (printed_r == 1.67) return 5.0 / 3.0;
  return printed_r;
}

void check_lattice_file(const fs::path& file, double table_ra, double r, double eps) {
  SCOPED_TRACE(file.string());
  const Case c = load_case(file.string());
  EXPECT_EQ(c.base.kind, BaseKind::lattice);
  EXPECT_EQ(c.base.given, RoughnessInput::spacing);
  EXPECT_DOUBLE_EQ(c.base.size_ratio, file_r(r));
  EXPECT_DOUBLE_EQ(c.base.spacing, eps);
  EXPECT_NEAR(c.base.roughness, table_ra, 0.005);
  EXPECT_DOUBLE_EQ(c.series.table_R_a, table_ra);
}

void check_row(const char* series, double table_ra, double r, double eps, double d,
               const std::vector<fs::path>& files) {
  EXPECT_NEAR(lattice_roughness(eps, r), table_ra, 0.005)
      << series << ": (4/3)((1+" << eps << ")/(1+" << r << "))^2";
  EXPECT_NEAR(lattice_roughness(eps, file_r(r)), table_ra, 0.005);
  for (const auto& f : files) {
    check_lattice_file(f, table_ra, r, eps);
    EXPECT_DOUBLE_EQ(load_case(f.string()).particles.d, d);
  }
}

std::string num(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}
std::string ra2(double x) {  // two decimals, as the file names print R_a
  char buf[16];
  std::snprintf(buf, sizeof buf, "%.2f", x);
  return buf;
}

void main_row(double ra, double r, double eps) {
  check_row("main", ra, r, eps, 0.005, {kPaper / "main" / ("Ra" + ra2(ra) + "_r" + num(r) + ".toml")});
  const Case c = load_case((kPaper / "main" / ("Ra" + ra2(ra) + "_r" + num(r) + ".toml")).string());
  EXPECT_DOUBLE_EQ(c.flow.H_over_d, 40);
  EXPECT_DOUBLE_EQ(c.flow.theta_deg, 25);
  EXPECT_EQ(c.series.H_over_d, (std::vector<double>{20, 40, 60}));
  EXPECT_EQ(c.series.theta_deg, (std::vector<double>{23, 24, 25, 26, 27}));
}

void same_ra_row(double ra, double r, double eps) {
  check_row("same_Ra", ra, r, eps, 0.005, {kPaper / "same_Ra" / ("Ra" + ra2(ra) + "_r" + num(r) + ".toml")});
}

void same_h_row(double ra, double r, double eps) {
  const fs::path f = kPaper / "same_H_different_d" / ("Ra" + ra2(ra) + "_r" + num(r) + "_d10mm.toml");
  check_row("same_H_different_d", ra, r, eps, 0.010, {f});
  const Case c = load_case(f.string());
  // The physical thickness of the 5 mm runs at H/d = 40: 0.2 m.
  EXPECT_NEAR(c.flow.H_over_d * c.particles.d, 40 * 0.005, 1e-15);
}

std::vector<fs::path> en_files(double ra, double r) {
  std::vector<fs::path> v;
  for (int k = 1; k <= 9; ++k)
    v.push_back(kPaper / "e_n" / ("Ra" + ra2(ra) + "_r" + num(r) + "_en0." + std::to_string(k) + ".toml"));
  return v;
}

void en_row(double ra, double r, double eps) {
  const auto files = en_files(ra, r);
  check_row("e_n", ra, r, eps, 0.005, files);
  for (int k = 1; k <= 9; ++k) {
    const Case c = load_case(files[static_cast<std::size_t>(k - 1)].string());
    EXPECT_NEAR(c.particles.restitution, 0.1 * k, 1e-12);
    EXPECT_DOUBLE_EQ(c.base.restitution, 0.8);  // base contacts keep e_n = 0.8
  }
}

}  // namespace

TEST(Table1Main, Row_Ra0_flat) {
  const Case c = load_case((kPaper / "main/flat_Ra0.toml").string());
  EXPECT_EQ(c.base.kind, BaseKind::flat);
  EXPECT_EQ(c.base.roughness, 0.0);
  EXPECT_EQ(derive(c).roughness, 0.0);
  EXPECT_DOUBLE_EQ(c.base.wall_friction, 0.5);
  EXPECT_DOUBLE_EQ(c.series.table_R_a, 0.0);
}
TEST(Table1Main, Row_Ra0_05_r5_eps0_162) { main_row(0.05, 5, 0.162); }
TEST(Table1Main, Row_Ra0_10_r5_eps0_643) { main_row(0.10, 5, 0.643); }
TEST(Table1Main, Row_Ra0_15_r2_eps0_006) { main_row(0.15, 2, 0.006); }
TEST(Table1Main, Row_Ra0_20_r2_eps0_162) { main_row(0.20, 2, 0.162); }
TEST(Table1Main, Row_Ra0_25_r2_eps0_299) { main_row(0.25, 2, 0.299); }
TEST(Table1Main, Row_Ra0_30_r2_eps0_423) { main_row(0.30, 2, 0.423); }
TEST(Table1Main, Row_Ra0_35_r2_eps0_537) { main_row(0.35, 2, 0.537); }
TEST(Table1Main, Row_Ra0_40_r2_eps0_643) { main_row(0.40, 2, 0.643); }
TEST(Table1Main, Row_Ra0_45_r2_eps0_743) { main_row(0.45, 2, 0.743); }
TEST(Table1Main, Row_Ra0_47_r2_eps0_781) { main_row(0.47, 2, 0.781); }
TEST(Table1Main, Row_Ra0_49_r2_eps0_819) { main_row(0.49, 2, 0.819); }
TEST(Table1Main, Row_Ra0_51_r2_eps0_855) { main_row(0.51, 2, 0.855); }
TEST(Table1Main, Row_Ra0_53_r2_eps0_891) { main_row(0.53, 2, 0.891); }
TEST(Table1Main, Row_Ra0_55_r2_eps0_927) { main_row(0.55, 2, 0.927); }
TEST(Table1Main, Row_Ra0_55a_r0_67_eps0_070) { main_row(0.55, 0.67, 0.070); }
TEST(Table1Main, Row_Ra0_57_r2_eps0_961) { main_row(0.57, 2, 0.961); }
TEST(Table1Main, Row_Ra0_59_r2_eps0_996) { main_row(0.59, 2, 0.996); }
TEST(Table1Main, Row_Ra0_61_r2_eps1_029) { main_row(0.61, 2, 1.029); }
TEST(Table1Main, Row_Ra0_63_r2_eps1_062) { main_row(0.63, 2, 1.062); }
TEST(Table1Main, Row_Ra0_65_r2_eps1_095) { main_row(0.65, 2, 1.095); }
TEST(Table1Main, Row_Ra0_65a_r0_67_eps0_164) { main_row(0.65, 0.67, 0.164); }
TEST(Table1Main, Row_Ra0_67_r2_eps1_127) { main_row(0.67, 2, 1.127); }
TEST(Table1Main, Row_Ra0_69_r2_eps1_158) { main_row(0.69, 2, 1.158); }
TEST(Table1Main, Row_Ra0_71_r2_eps1_189) { main_row(0.71, 2, 1.189); }
TEST(Table1Main, Row_Ra0_73_r2_eps1_220) { main_row(0.73, 2, 1.220); }
TEST(Table1Main, Row_Ra0_75_r2_eps1_250) { main_row(0.75, 2, 1.250); }
TEST(Table1Main, Row_Ra0_75a_r0_67_eps0_250) { main_row(0.75, 0.67, 0.250); }

TEST(Table1SameRa, Row_Ra0_25_r2_5_eps0_516) { same_ra_row(0.25, 2.5, 0.516); }
TEST(Table1SameRa, Row_Ra0_25_r2_eps0_299) { same_ra_row(0.25, 2, 0.299); }
TEST(Table1SameRa, Row_Ra0_25_r1_67_eps0_155) { same_ra_row(0.25, 1.67, 0.155); }
TEST(Table1SameRa, Row_Ra0_45_r2_5_eps1_033) { same_ra_row(0.45, 2.5, 1.033); }
TEST(Table1SameRa, Row_Ra0_45_r2_eps0_743) { same_ra_row(0.45, 2, 0.743); }
TEST(Table1SameRa, Row_Ra0_45_r1_67_eps0_549) { same_ra_row(0.45, 1.67, 0.549); }

namespace {
void random_row(double ra, const char* file) {
  const Case c = load_case((kPaper / "same_Ra" / file).string());
  EXPECT_EQ(c.base.kind, BaseKind::random);
  EXPECT_EQ(c.base.given, RoughnessInput::roughness);
  EXPECT_DOUBLE_EQ(c.base.size_ratio, 2.0);
  EXPECT_DOUBLE_EQ(c.base.roughness, ra);
  EXPECT_NEAR(random_roughness(c.base.areal_density, 2.0), ra, 1e-12);
  EXPECT_DOUBLE_EQ(c.series.table_R_a, ra);
  EXPECT_DOUBLE_EQ(c.flow.theta_deg, 23);
}
}  // namespace
TEST(Table1SameRa, Row_Ra0_24pm0_06_random_r2) { random_row(0.24, "Ra0.24_random_r2.toml"); }
TEST(Table1SameRa, Row_Ra0_45pm0_19_random_r2) { random_row(0.45, "Ra0.45_random_r2.toml"); }

TEST(Table1SameHDifferentD, Row_Ra0_15_r2_eps0_006_d10mm) { same_h_row(0.15, 2, 0.006); }
TEST(Table1SameHDifferentD, Row_Ra0_25_r2_eps0_299_d10mm) { same_h_row(0.25, 2, 0.299); }
TEST(Table1SameHDifferentD, Row_Ra0_35_r2_eps0_537_d10mm) { same_h_row(0.35, 2, 0.537); }
TEST(Table1SameHDifferentD, Row_Ra0_45_r2_eps0_743_d10mm) { same_h_row(0.45, 2, 0.743); }

TEST(Table1En, Row_Ra0_05_r5_eps0_162) { en_row(0.05, 5, 0.162); }
TEST(Table1En, Row_Ra0_15_r2_eps0_006) { en_row(0.15, 2, 0.006); }
// The row prints R_a = 0.25, r = 2, eps = 0.006; eq. 2.1 gives 0.15 for that eps. The files keep
// the stated intent R_a = 0.25, i.e. eps = 0.299 (docs/case-format.md, "The paper's cases").
TEST(Table1En, Row_Ra0_25_r2_eps0_006_printed_is_inconsistent_files_use_0_299) {
  EXPECT_NEAR(lattice_roughness(0.006, 2), 0.15, 0.005);
  EXPECT_GT(std::abs(lattice_roughness(0.006, 2) - 0.25), 0.09);
  EXPECT_NEAR(lattice_spacing(0.25, 2), 0.299, 0.0005);
  en_row(0.25, 2, 0.299);
}
TEST(Table1En, Row_Ra0_35_r2_eps0_537) { en_row(0.35, 2, 0.537); }
TEST(Table1En, Row_Ra0_45_r2_eps0_743) { en_row(0.45, 2, 0.743); }
TEST(Table1En, Row_Ra0_55_r2_eps0_927) { en_row(0.55, 2, 0.927); }
TEST(Table1En, Row_Ra0_65_r2_eps1_095) { en_row(0.65, 2, 1.095); }
TEST(Table1En, Row_Ra0_75_r2_eps1_250) { en_row(0.75, 2, 1.250); }

// ---- derived quantities ---------------------------------------------------------------------

TEST(CaseDerived, LatticeSpacingAndRoughnessInvertTo1e12) {
  for (double r : {0.5, 2.0 / 3.0, 1.0, 5.0 / 3.0, 2.0, 2.5, 5.0}) {
    for (double eps : {0.0, 0.006, 0.299, 0.5}) {
      if (eps > max_lattice_spacing(r)) continue;
      EXPECT_NEAR(lattice_spacing(lattice_roughness(eps, r), r), eps, 1e-12) << r << " " << eps;
    }
    for (double ra : {0.05, 0.25, 0.45, 0.75, 1.0}) {
      if (lattice_spacing(ra, r) < 0) continue;
      EXPECT_NEAR(lattice_roughness(lattice_spacing(ra, r), r), ra, 1e-12) << r << " " << ra;
    }
    EXPECT_NEAR(lattice_roughness(max_lattice_spacing(r), r), 1.0, 1e-12);
  }
}

TEST(CaseDerived, RandomArealDensityAndRoughnessInvertTo1e12) {
  for (double r : {2.0 / 3.0, 2.0, 5.0}) {
    for (double ra : {0.24, 0.45, 0.9}) {
      EXPECT_NEAR(random_roughness(random_areal_density(ra, r), r), ra, 1e-12);
    }
    for (double n : {0.1, 0.38, 0.71}) {
      EXPECT_NEAR(random_areal_density(random_roughness(n, r), r), n, 1e-12);
    }
  }
  // By hand: r = 2, A_m/d_b^2 = (3 sqrt3/16) 9 = 2.922690...; R_a = 0.45 -> n = 1/(0.9 A_m).
  EXPECT_NEAR(trap_area_over_db2(2.0), 27.0 * std::numbers::sqrt3 / 16.0, 1e-15);
  EXPECT_NEAR(random_areal_density(0.45, 2.0), 1.0 / (0.9 * 27.0 * std::numbers::sqrt3 / 16.0), 1e-15);
}

TEST(CaseDerived, LatticeIsTheRandomFormulaAtLatticeDensity) {
  // The 2N-triangles identity applied to a lattice must reproduce eq. 2.1 exactly.
  for (double r : {2.0 / 3.0, 2.0, 5.0})
    for (double eps : {0.0, 0.07, 0.299, 0.927})
      EXPECT_NEAR(random_roughness(lattice_areal_density(eps), r), lattice_roughness(eps, r), 1e-12);
}

TEST(CaseDerived, CaseResolvesAllGeometryWhateverIsGiven) {
  const Case by_eps = parse_case(kValid, "a.toml");
  std::ostringstream ra;
  ra << std::setprecision(17) << by_eps.base.roughness;
  const Case by_ra = parse_case(edit("spacing = 0.299", "roughness = " + ra.str()), "b.toml");
  EXPECT_NEAR(by_ra.base.spacing, 0.299, 1e-12);
  EXPECT_NEAR(by_ra.base.areal_density, by_eps.base.areal_density, 1e-12);
  const Case rnd = parse_case(edit("kind = \"lattice\"\nsize_ratio = 2.0\nspacing = 0.299",
                                   "kind = \"random\"\nsize_ratio = 2.0\nareal_density = 0.38"),
                              "c.toml");
  EXPECT_NEAR(rnd.base.roughness, random_roughness(0.38, 2.0), 1e-15);
  EXPECT_NEAR(lattice_roughness(rnd.base.spacing, 2.0), rnd.base.roughness, 1e-12);
}

TEST(CaseDerived, RoughnessAngle) {
  // sin psi = (1+eps)/(1+r) and R_a = (4/3) sin^2 psi.
  const double eps = 0.299, r = 2;
  EXPECT_NEAR(roughness_angle_deg(lattice_roughness(eps, r)),
              std::asin((1 + eps) / (1 + r)) * 180 / std::numbers::pi, 1e-12);
  EXPECT_NEAR(roughness_angle_deg(1.0), 60.0, 1e-12);
}

TEST(CaseDerived, MeanParticleVolumeOfTheUniformSpread) {
  // Midpoint-rule integral of (pi/6) D^3 over D uniform on [0.9 d, 1.1 d].
  const double d = 0.005, s = 0.1;
  const int n = 100000;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const double D = d * (1 - s + 2 * s * (i + 0.5) / n);
    sum += std::numbers::pi / 6 * D * D * D;
  }
  EXPECT_NEAR(mean_particle_volume(d, s) / (sum / n), 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(mean_particle_volume(d, 0.0), std::numbers::pi / 6 * d * d * d);
}

TEST(CaseDerived, HertzContactTimeOfThePaperScene) {
  // By hand (python): d_min = 4.5 mm, rho 2650, E 50 MPa, nu 0.4, v = 3 m/s
  //   m* = 6.321964e-5 kg, R* = 1.125e-3 m, E* = 2.976190e7 Pa; the exact Hertz duration is
  //   2 (15/16)^(2/5) int_0^1 dx / sqrt(1 - x^(5/2)) (m*^2/(R* E*^2 v))^(1/5) = 2.8682657 (...)
  //   = 1.9179671e-4 s; the engine's law rounds the constant to 2.868 (1.9177894e-4 s).
  EXPECT_NEAR(hertz_contact_time(0.0045, 2650, 5e7, 0.4, 3.0), 1.9177894239e-4, 1e-13);
  EXPECT_NEAR(hertz_contact_time(0.0045, 2650, 5e7, 0.4, 3.0) / 1.9179670931e-4, 1.0, 1e-4);
  const CaseDerived dv = derive(parse_case(kValid, "probe.toml"));
  EXPECT_NEAR(dv.steps_per_contact, 19.177894239, 1e-6);
  // The stated rule: refuse when t_c/dt < kMinStepsPerContact.
  EXPECT_NO_THROW(parse_case(append("[dem]\ndt = 1.9e-5\n"), "ok.toml"));
  EXPECT_THROW(parse_case(append("[dem]\ndt = 1.95e-5\n"), "bad.toml"), CaseError);
}

TEST(CaseDerived, TheTimeStepIsCheckedAtTheStatedImpactSpeed) {
  // t_c ~ v^(-1/5): at 4.5 m/s the paper's scene has 19.178 (3/4.5)^(1/5) = 17.68 steps per
  // contact, so dt = 1.75e-5 s (10.1 steps) passes and 1.8e-5 s (9.8) is refused, where at the
  // default 3 m/s both pass.
  const Case c = parse_case(append("[dem]\nmax_impact_speed = 4.5\n"), "fast.toml");
  EXPECT_DOUBLE_EQ(c.dem.max_impact_speed, 4.5);
  EXPECT_NEAR(derive(c).steps_per_contact, 19.177894239 * std::pow(3.0 / 4.5, 0.2), 1e-6);
  EXPECT_DOUBLE_EQ(dem_run(c, "out").max_impact_speed, 4.5);  // the engine's check and bound
  EXPECT_DOUBLE_EQ(dem_run(parse_case(kValid, "probe.toml"), "out").max_impact_speed, kMaxImpactSpeed);
  EXPECT_NO_THROW(parse_case(append("[dem]\nmax_impact_speed = 4.5\ndt = 1.75e-5\n"), "ok.toml"));
  EXPECT_NO_THROW(parse_case(append("[dem]\ndt = 1.8e-5\n"), "ok3.toml"));
  try {
    parse_case(append("[dem]\nmax_impact_speed = 4.5\ndt = 1.8e-5\n"), "bad.toml");
    ADD_FAILURE() << "dt = 1.8e-5 s at 4.5 m/s (9.8 steps per contact) was accepted";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("at 4.5 m/s"), std::string::npos) << e.what();
  }
}

TEST(CaseDerived, ParticleCountEstimates) {
  const CaseDerived dv = derive(parse_case(kValid, "probe.toml"));
  EXPECT_NEAR(dv.n_flow_estimate, 0.6 * 20 * 10 * 10 / (std::numbers::pi / 6 * 1.01), 1e-9);
  // Lattice r = 2, eps = 0.299: n d_b^2 = 2/(sqrt3 1.299^2); box area 20 x 10 d^2 = 800 d_b^2.
  EXPECT_NEAR(dv.n_base_estimate, 800 * 2 / (std::numbers::sqrt3 * 1.299 * 1.299), 1e-9);
  EXPECT_DOUBLE_EQ(dv.d_b, 0.0025);
}

TEST(CaseFile, LongRunNeedsTheExplicitOverride) {
  // a run of ages is refused, and accepted once dem.allow_long_run says it is meant
  const std::string ages = edit("H_over_d = 10.0", "H_over_d = 10.0\n[dem]\nt_max = 1e9");
  EXPECT_THROW(parse_case(ages, "probe.toml"), CaseError);
  const Case c = parse_case(edit("t_max = 1e9", "t_max = 1e9\nallow_long_run = true", ages), "probe.toml");
  EXPECT_TRUE(c.dem.allow_long_run);
  EXPECT_EQ(c.dem.t_max, 1e9);
}
