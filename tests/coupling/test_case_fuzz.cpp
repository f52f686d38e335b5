// Fuzzing the case reader and what runs on an accepted case: every key of the shipped cases set
// to hostile values (wrong types, NaN, infinities, huge, tiny, negative, zero, empty and nested
// arrays, strings, unicode), pairs of keys, truncated and byte-corrupted files. Each variant
// must end as a CaseError (with file, key and problem) or as a valid case; an accepted case
// must solve every continuum model to a result without NaN or to a diagnosis (NoSteadyFlow,
// ColumnSolveError), and build its DEM scene or be refused with std::invalid_argument. A signal
// kills this test, which is the failure it looks for. BASALT_FUZZ_SCALE > 1 runs more variants.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "basalt/continuum/column.hpp"
#include "basalt/coupling/case.hpp"
#include "basalt/coupling/output.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/coupling/solve_command.hpp"
#include "basalt/dem/simulation.hpp"

using namespace basalt;
using coupling::Case;
using coupling::CaseError;
using coupling::CaseOverride;

namespace {

const std::vector<std::string> kShipped = {
    "cases/default.toml", "cases/validation/Ra0.00_th25.toml",
    "cases/validation/Ra0.24rand_th25.toml", "cases/validation/Ra0.75_th25.toml",
    "cases/hstop/Ra0.75_H6.toml"};

const std::vector<std::string> kHostile = {
    "nan", "inf", "-inf", "1e308", "-1e308", "1e-308", "0", "-1", "-0.0", "0.5", "3", "1e9",
    "\"\"", "\"x\"", "\"\xc3\xa9\xe2\x88\x9e\"", "true", "[]", "[[1, 2], [3]]", "[1.0, \"a\"]",
    "{ a = 1 }", "9223372036854775807", "-9223372036854775808"};

std::string read(const std::string& rel) {
  std::ifstream in(std::string(BASALT_SOURCE_DIR) + "/" + rel, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void collect_keys(const toml::table& t, const std::string& prefix, std::vector<std::string>& out) {
  for (const auto& [k, v] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = v.as_table()) collect_keys(*sub, key, out);
    else out.push_back(key);
  }
}

struct Tally {
  long variants = 0, refused = 0, accepted = 0, solved = 0, diagnosed = 0, scenes = 0;
};

bool no_nan(const continuum::ModelResult& r) {
  const std::string csv = coupling::profile_csv({"fuzz", r.model, "fuzz"}, r.profile);
  return csv.find("nan") == std::string::npos && csv.find("inf") == std::string::npos;
}

// What runs on an accepted case: every model, and the DEM scene (base, box, engine guards).
void exercise(const Case& c, Tally& t, const std::string& what) {
  ++t.accepted;
  continuum::ContinuumScene scene;
  try {
    scene = coupling::continuum_scene(c);  // a random base is built and measured here
  } catch (const std::invalid_argument&) {
    ++t.diagnosed;
    return;
  } catch (const std::runtime_error&) {
    ++t.diagnosed;  // a random base that cannot be placed
    return;
  }
  for (const std::string& model : coupling::continuum_model_names()) {
    try {
      continuum::ModelResult r;
      if (model == "column") {
        continuum::ColumnOptions o = coupling::column_options(c);
        o.time_limit_s = 1.0;  // a hostile scene may be slow: the budget is part of the contract
        r = continuum::solve_column(scene, o);
      } else {
        r = coupling::solve_scene(c, scene, model);
      }
      EXPECT_TRUE(no_nan(r)) << what << ": model " << model << " wrote NaN or inf";
      ++t.solved;
    } catch (const continuum::NoSteadyFlow&) {
      ++t.diagnosed;
    } catch (const continuum::ColumnSolveError&) {
      ++t.diagnosed;
    } catch (const std::invalid_argument&) {
      ++t.diagnosed;
    } catch (const std::domain_error&) {
      ++t.diagnosed;
    }
  }
  try {
    dem::Simulation sim(coupling::dem_material(c), coupling::dem_base(c), coupling::dem_flow(c),
                        coupling::dem_run(c, ""));
    ++t.scenes;
  } catch (const std::invalid_argument&) {
    ++t.diagnosed;
  } catch (const std::runtime_error&) {
    ++t.diagnosed;  // e.g. a random base that cannot be placed
  }
}

void one(const std::string& text, const std::string& source, const std::vector<CaseOverride>& ov,
         Tally& t, const std::string& what) {
  ++t.variants;
  Case c;
  try {
    c = coupling::parse_case(text, source, ov);
  } catch (const CaseError& e) {
    ++t.refused;
    EXPECT_FALSE(e.problem().empty()) << what;
    EXPECT_FALSE(e.file().empty()) << what;
    return;
  }
  exercise(c, t, what);
}

int scale() {
  const char* s = std::getenv("BASALT_FUZZ_SCALE");
  return s ? std::max(1, std::atoi(s)) : 1;
}

}  // namespace

TEST(CaseFuzz, HostileValuesOfEveryKeyAreRefusedOrRun) {
  const auto t0 = std::chrono::steady_clock::now();
  Tally t;
  for (const std::string& rel : kShipped) {
    const std::string text = read(rel);
    ASSERT_FALSE(text.empty()) << rel;
    std::vector<std::string> keys;
    collect_keys(toml::parse(text), "", keys);
    for (const std::string& key : keys)
      for (const std::string& v : kHostile) one(text, rel, {{key, v}}, t, rel + ": " + key + " = " + v);
  }
  std::printf("single keys: %ld variants, %ld refused, %ld accepted (%ld solves, %ld diagnosed, "
              "%ld DEM scenes built) in %.1f s\n",
              t.variants, t.refused, t.accepted, t.solved, t.diagnosed, t.scenes,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  EXPECT_GE(t.variants, 2000);
  EXPECT_GT(t.refused, 0);
  EXPECT_GT(t.accepted, 0);
}

TEST(CaseFuzz, PairsOfKeysAndCorruptedFilesAreRefusedOrRun) {
  Tally t;
  std::mt19937_64 rng(12345);
  const int n = 600 * scale();
  for (const std::string& rel : kShipped) {
    const std::string text = read(rel);
    std::vector<std::string> keys;
    collect_keys(toml::parse(text), "", keys);
    std::uniform_int_distribution<std::size_t> pick_key(0, keys.size() - 1), pick_v(0, kHostile.size() - 1);
    for (int i = 0; i < n / static_cast<int>(kShipped.size()); ++i) {
      const CaseOverride a{keys[pick_key(rng)], kHostile[pick_v(rng)]};
      const CaseOverride b{keys[pick_key(rng)], kHostile[pick_v(rng)]};
      one(text, rel, {a, b}, t, rel + ": " + a.key + " = " + a.value + ", " + b.key + " = " + b.value);
    }
    // truncated at every 7th byte, and with bytes replaced by random ones
    for (std::size_t cut = 0; cut < text.size(); cut += 7)
      one(text.substr(0, cut), rel, {}, t, rel + " truncated at " + std::to_string(cut));
    std::uniform_int_distribution<std::size_t> pos(0, text.size() - 1);
    std::uniform_int_distribution<int> byte(0, 255);
    for (int i = 0; i < n / static_cast<int>(kShipped.size()); ++i) {
      std::string bad = text;
      for (int k = 0; k < 3; ++k) bad[pos(rng)] = static_cast<char>(byte(rng));
      one(bad, rel, {}, t, rel + " with 3 corrupted bytes (variant " + std::to_string(i) + ")");
    }
  }
  std::printf("pairs and corrupted files: %ld variants, %ld refused, %ld accepted (%ld solves, "
              "%ld diagnosed, %ld DEM scenes)\n",
              t.variants, t.refused, t.accepted, t.solved, t.diagnosed, t.scenes);
  EXPECT_GT(t.refused, 0);
}
