// Sweep files (`basalt sweep`) are read through toml_section.hpp like every other basalt input:
// every shipped sweep gives the very spec its former, separate reader gave (the expectations
// below were printed by that reader, %.17g), and a refusal names the file, line, dotted key, the
// value as written and what is allowed, with the case files' "did you mean" for unknown keys.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "basalt/coupling/sweep_command.hpp"

namespace fs = std::filesystem;
using namespace basalt::coupling;

namespace {

const fs::path kSweeps = fs::path(BASALT_SOURCE_DIR) / "cases/sweeps";

struct ExpectedAxis {
  SweepAxisParameter parameter;
  std::string name;
  std::vector<double> values;
};
struct ExpectedSweep {
  std::string case_file;  // as the sweep file writes it
  std::string case_name;
  std::vector<std::string> models;
  unsigned threads;
  std::vector<ExpectedAxis> axes;
};

// What the former reader gave for each file under cases/sweeps/.
const std::map<std::string, ExpectedSweep> kShipped = {
    {"hstop_local.toml",
     {"../default.toml",
      "default",
      {"local"},
      0,
      {{SweepAxisParameter::hold_up_over_d,
        "hold_up_over_d",
        {0.5, 1, 1.5, 2, 2.5, 3, 3.5000000000000004, 4, 4.5, 5, 5.5, 6, 6.5000000000000009, 7,
         7.5000000000000009, 7.9999999999999991, 8.5, 9, 9.5, 10, 10.5, 11, 11.5, 12, 12.500000000000002, 13,
         13.5, 14, 14.500000000000002, 15.000000000000002, 15.499999999999998, 16, 16.5, 17, 17.5, 18, 18.5,
         19, 19.5, 20, 20.5, 21, 21.5, 21.999999999999996, 22.5, 22.999999999999996, 23.5, 24,
         24.500000000000004, 25, 25.5, 26, 26.5, 27, 27.5, 28, 28.500000000000004, 29, 29.500000000000004,
         30}},
       {SweepAxisParameter::theta_deg, "theta_deg", {21, 22, 23, 25, 27}}}}},
    {"main_grid.toml",
     {"../paper/main/Ra0.25_r2.toml",
      "paper_main_Ra0.25_r2",
      {"column", "local", "local_basal"},
      0,
      {{SweepAxisParameter::R_a,
        "R_a",
        {0, 0.050000000000000003, 0.10000000000000001, 0.14999999999999999, 0.20000000000000001, 0.25,
         0.29999999999999999, 0.34999999999999998, 0.40000000000000002, 0.45000000000000001,
         0.46999999999999997, 0.48999999999999999, 0.51000000000000001, 0.53000000000000003,
         0.55000000000000004, 0.56999999999999995, 0.58999999999999997, 0.60999999999999999, 0.63,
         0.65000000000000002, 0.67000000000000004, 0.68999999999999995, 0.70999999999999996,
         0.72999999999999998, 0.75}},
       {SweepAxisParameter::theta_deg, "theta_deg", {23, 24, 25, 26, 27}},
       {SweepAxisParameter::H_over_d, "H_over_d", {20, 40, 60}}}}},
};

}  // namespace

TEST(SweepInput, EveryShippedSweepGivesTheSpecOfTheFormerReader) {
  std::set<std::string> seen;
  for (const auto& e : fs::directory_iterator(kSweeps)) {
    const std::string file = e.path().filename().string();
    const auto it = kShipped.find(file);
    ASSERT_NE(it, kShipped.end()) << file << ": a sweep file without an expected spec here";
    seen.insert(file);
    const ExpectedSweep& x = it->second;
    const SweepSpec s = load_sweep(e.path().string());
    EXPECT_EQ(s.source, e.path().string()) << file;
    EXPECT_EQ(s.base.source, (e.path().parent_path() / x.case_file).string()) << file;
    EXPECT_EQ(s.base.name, x.case_name) << file;
    EXPECT_EQ(s.models, x.models) << file;
    EXPECT_EQ(s.threads, x.threads) << file;
    ASSERT_EQ(s.axes.size(), x.axes.size()) << file;
    for (std::size_t k = 0; k < x.axes.size(); ++k) {
      EXPECT_EQ(s.axes[k].parameter, x.axes[k].parameter) << file << " axis " << k;
      EXPECT_EQ(s.axes[k].name, x.axes[k].name) << file << " axis " << k;
      ASSERT_EQ(s.axes[k].values.size(), x.axes[k].values.size()) << file << " axis " << k;
      for (std::size_t i = 0; i < x.axes[k].values.size(); ++i)  // bit for bit
        EXPECT_EQ(s.axes[k].values[i], x.axes[k].values[i]) << file << " axis " << k << " value " << i;
    }
  }
  EXPECT_EQ(seen.size(), kShipped.size());
}

namespace {

struct Refusal {
  std::string what, text;
  int line;
  std::string key, value, problem;
};

const std::string kCase = "case = \"../default.toml\"\n";
const std::string kAxis = "[[axis]]\nparameter = \"theta_deg\"\nvalues = [23.0, 25.0]\n";

}  // namespace

TEST(SweepInput, RefusalsNameFileLineKeyValueAndWhatIsAllowed) {
  const std::string models = "local, local_basal, column, nonlocal";
  const std::string params = "H_over_d, R_a, e_n, e_n_base, hold_up_over_d, mu_p, theta_deg";
  std::string many = "values = [25.0";
  for (int i = 1; i <= static_cast<int>(kMaxAxisPoints); ++i) many += ", 25.0";
  many += "]\n";
  const std::vector<Refusal> cases = {
      {"no case", kAxis, 1, "case", "(missing)",
       "required: the path of the base case file, relative to the sweep file"},
      {"no case file", "case = 'nope.toml'\n" + kAxis, 1, "case", "'nope.toml'",
       (kSweeps / "nope.toml").string() + " is not a case file (no such file, or not a regular file)"},
      {"top-level typo", kCase + "modle = [\"local\"]\n" + kAxis, 2, "modle", "[\"local\"]",
       "unknown key at the top level; did you mean 'models'? (allowed: case, models, threads, axis)"},
      {"axis typo", kCase + "[[axis]]\nparamter = \"R_a\"\n", 3, "axis[0].paramter", "\"R_a\"",
       "unknown key in [axis[0]]; did you mean 'axis[0].parameter'? (allowed: parameter, values, start, stop, "
       "count)"},
      {"unknown model, its own line", kCase + "models = [\"local\",\n  \"LOCAL\"]\n" + kAxis, 3, "models",
       "\"LOCAL\"", "allowed: " + models},
      {"a model twice", kCase + "models = [\"local\", \"local\"]\n" + kAxis, 2, "models", "\"local\"",
       "names the model twice"},
      {"threads", kCase + "threads = 2000\n" + kAxis, 2, "threads", "2000",
       "must be an integer in [0, 1024] (0: all cores)"},
      {"no axis", kCase, 1, "axis", "(missing)",
       "required: at least one [[axis]] table with parameter and values (or start, stop, count)"},
      {"unknown parameter", kCase + "[[axis]]\nparameter = \"phi\"\nvalues = [0.1]\n", 3, "axis[0].parameter",
       "\"phi\"", "allowed: " + params},
      {"no parameter", kCase + "[[axis]]\nvalues = [0.1]\n", 2, "axis[0].parameter", "(missing)",
       "allowed: " + params},
      {"value out of range, as written", kCase + "[[axis]]\nparameter = \"R_a\"\nvalues = [0.2,\n   1.50]\n", 5,
       "axis[0].values", "1.50", "must be in [0, 1] (base roughness; 0 = flat base)"},
      {"NaN element", kCase + "[[axis]]\nparameter = \"R_a\"\nvalues = [0.1, nan]\n", 4, "axis[0].values", "nan",
       "must be a finite number"},
      {"too many values", kCase + "[[axis]]\nparameter = \"theta_deg\"\n" + many, 4, "axis[0].values",
       "(100001 values)", "at most 100000 values per axis"},
      {"values and a range", kCase + "[[axis]]\nparameter = \"R_a\"\nvalues = [0.1]\nstart = 0.5\n", 4,
       "axis[0].values", "[0.1]", "give values or start/stop/count, not both"},
      {"neither", kCase + "[[axis]]\nparameter = \"R_a\"\n", 2, "axis[0].values", "(missing)",
       "give values = [...] or start, stop and count"},
      {"range without count", kCase + "[[axis]]\nparameter = \"R_a\"\nstart = 0.1\nstop = 0.5\n", 2,
       "axis[0].count", "(missing)", "needed with start/stop/count (or give values)"},
      {"count", kCase + "[[axis]]\nparameter = \"R_a\"\nstart = 0.1\nstop = 0.5\ncount = 0\n", 6, "axis[0].count",
       "0", "must be an integer in [1, 100000]"},
      {"range end", kCase + "[[axis]]\nparameter = \"R_a\"\nstart = 0.1\nstop = 1.5\ncount = 3\n", 5,
       "axis[0].stop", "1.5", "must be in [0, 1] (base roughness; 0 = flat base)"},
      {"below the column's cutoff", kCase + "[[axis]]\nparameter = \"H_over_d\"\nstart = 1e-4\nstop = 10.0\ncount = 3\n",
       4, "axis[0].start", "1e-4",
       "gives a hold-up of 6e-05 d, below 100 m_eps = 0.0001 d (the column model's free-surface cutoff, "
       "[continuum.column] m_eps of the case)"},
      {"one quantity twice",
       kCase + "[[axis]]\nparameter = \"hold_up_over_d\"\nvalues = [10.0]\n[[axis]]\nparameter = \"H_over_d\"\n"
               "values = [20.0]\n",
       6, "axis[1].parameter", "\"H_over_d\"", "axis[0] (hold_up_over_d) sweeps the same quantity already"},
      {"too many solves",
       kCase + "[[axis]]\nparameter = \"R_a\"\nstart = 0.0\nstop = 0.7\ncount = 100000\n[[axis]]\n"
               "parameter = \"theta_deg\"\nstart = 20.0\nstop = 30.0\ncount = 11\n",
       7, "axis[1]", "(11 points)",
       "the sweep would solve 1.1e+06 points (points of every axis times 1 model(s)); at most 1000000 are "
       "allowed: split the sweep or use fewer points"},
  };
  const std::string path = (kSweeps / "probe.toml").string();
  for (const Refusal& r : cases) {
    try {
      parse_sweep(r.text, path);
      ADD_FAILURE() << r.what << ": accepted";
    } catch (const CaseError& e) {
      EXPECT_EQ(e.file(), path) << r.what;
      EXPECT_EQ(e.line(), r.line) << r.what << ": " << e.what();
      EXPECT_EQ(e.key(), r.key) << r.what << ": " << e.what();
      EXPECT_EQ(e.value(), r.value) << r.what << ": " << e.what();
      EXPECT_EQ(e.problem(), r.problem) << r.what << ": " << e.what();
    }
  }
}
