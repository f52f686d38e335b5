// Fuzzing the resume: truncated and corrupted checkpoints (every length of the header, random
// lengths, byte flips, 8-byte fields overwritten with NaN, infinities, huge, zero and
// all-ones values). As damaged files (the checksum no longer matches) every one that differs
// from the good file must be refused with a std::runtime_error naming it. Resealed (the
// checksum recomputed, as a faulty writer would leave them) they test what the loader checks
// behind the checksum: each must be refused naming the file, or load and then step or stop
// with a diagnosis (SimulationError) — never a signal, a hang or an allocation failure. Two levels: the engine and protocol (Simulation::resume
// and 20 steps), and `basalt run --resume` of a finished run (run_dem_case: the averaging
// window's accumulators are in the checkpoint too), whose outputs must hold no NaN or
// infinity. A signal kills this test, which is the failure it looks for. BASALT_FUZZ_SCALE > 1
// runs more variants.
#include <unistd.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "basalt/coupling/case.hpp"
#include "basalt/dem/binary_io.hpp"
#include "basalt/coupling/run_command.hpp"
#include "basalt/dem/simulation.hpp"
#include "test_scene.hpp"

using namespace basalt;
namespace fs = std::filesystem;

namespace {

double fuzz_scale() {
  const char* s = std::getenv("BASALT_FUZZ_SCALE");
  const double v = s ? std::atof(s) : 1.0;
  return v > 0 ? v : 1.0;
}

std::string tmp(const std::string& n) { return dem::test::temp_path("basalt_ckpt_fuzz_", n); }
using dem::test::read_bytes;
using dem::test::write_bytes;

// The corrupted versions of a good file: every truncation inside the first 64 bytes (magic,
// version, scene identity), n_trunc random truncations, n_flip random bytes replaced, and
// n_field random 8-byte fields overwritten with hostile doubles and integers.
std::vector<std::string> corruptions(const std::string& good, std::size_t n_trunc, std::size_t n_flip,
                                     std::size_t n_field, std::uint64_t seed) {
  std::vector<std::string> out;
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> pos(0, good.size() - 1);
  for (std::size_t n = 0; n < std::min<std::size_t>(64, good.size()); ++n) out.push_back(good.substr(0, n));
  for (std::size_t k = 0; k < n_trunc; ++k) out.push_back(good.substr(0, pos(rng)));
  for (std::size_t k = 0; k < n_flip; ++k) {
    std::string b = good;
    const std::size_t p = pos(rng);
    b[p] = static_cast<char>(b[p] ^ static_cast<char>(1 + rng() % 255));
    out.push_back(std::move(b));
  }
  const double inf = std::numeric_limits<double>::infinity();
  const double doubles[] = {std::nan(""), inf, -inf, 1e300, -1e300, 0.0, -1.0, 1e-300};
  const std::uint64_t ints[] = {~0ULL, 0ULL, 1ULL << 31, 1ULL << 40, 3ULL, (1ULL << 32) - 1};
  for (std::size_t k = 0; k < n_field; ++k) {
    std::string b = good;
    const std::size_t p = pos(rng) % (good.size() - 8);
    char v[8];
    if (k % 2) std::memcpy(v, &doubles[rng() % std::size(doubles)], 8);
    else std::memcpy(v, &ints[rng() % std::size(ints)], 8);
    b.replace(p, 8, v, 8);
    out.push_back(std::move(b));
  }
  return out;
}

// The damaged files, marked "differs" where a byte changed, and the same corruptions of the
// body with the checksum recomputed.
struct Variant {
  std::string bytes;
  bool differs = true;
  bool resealed = false;
};
std::vector<Variant> damaged_and_resealed(const std::string& good, double scale, std::size_t n, std::uint64_t seed) {
  std::vector<Variant> out;
  const auto k = [&](double f) { return static_cast<std::size_t>(f * scale * static_cast<double>(n)); };
  for (auto& b : corruptions(good, k(1), k(3), k(3), seed)) {
    const bool differs = b != good;
    out.push_back({std::move(b), differs, false});
  }
  const std::string body = good.substr(0, good.size() - 8);
  for (auto& b : corruptions(body, k(1), k(3), k(3), seed + 1)) {
    const std::uint64_t h = dem::detail::checksum(b.data(), b.size());
    b.append(reinterpret_cast<const char*>(&h), sizeof h);
    out.push_back({std::move(b), true, true});
  }
  return out;
}

bool has_nan_or_inf(const std::string& text) {
  for (const char* bad : {"nan", "NaN", "inf", "Inf"})
    if (text.find(bad) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(CheckpointFuzz, CorruptedCheckpointsAreRefusedOrStep) {
  using namespace basalt::dem;
  test::Scene s = test::small_flowing_scene(24, 5);
  // a checkpoint from the middle of a flow: lists built, histories and contact records present
  const std::string good_path = tmp("good.bin"), path = tmp("variant.bin");
  {
    Simulation a(s.m, s.b, s.f, s.r);
    a.fill();
    a.engine().run_steps(499);
    a.engine().request_contacts();
    a.engine().run_steps(1);
    ASSERT_GT(a.engine().contacts().size(), 0u);
    a.save_checkpoint(good_path);
  }
  const std::string good = read_bytes(good_path);
  const auto variants = damaged_and_resealed(good, fuzz_scale(), 300, 20261222);
  std::size_t refused = 0, loaded = 0, stepped = 0, diagnosed = 0, resealed_refused = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t v = 0; v < variants.size(); ++v) {
    write_bytes(path, variants[v].bytes);
    Simulation b(s.m, s.b, s.f, s.r);
    try {
      b.resume(path);
    } catch (const std::runtime_error& e) {
      ++refused;
      resealed_refused += variants[v].resealed;
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << "variant " << v << ": " << e.what();
      continue;
    } catch (const std::bad_alloc&) {
      ADD_FAILURE() << "variant " << v << ": allocation failure while loading";
      continue;
    }
    EXPECT_TRUE(variants[v].resealed || !variants[v].differs) << "variant " << v << ": a damaged file was resumed";
    ++loaded;
    try {
      b.engine().run_steps(20);
      ++stepped;
    } catch (const SimulationError&) {
      ++diagnosed;  // a state the physics checks stop (overlap beyond bound, particle blown up)
    } catch (const std::bad_alloc&) {
      ADD_FAILURE() << "variant " << v << ": allocation failure while stepping";
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%zu checkpoint variants of %zu bytes in %.1f s: %zu refused (%zu of them resealed), %zu "
              "loaded (%zu stepped 20 steps, %zu stopped with a diagnosis)\n",
              variants.size(), good.size(), wall, refused, resealed_refused, loaded, stepped, diagnosed);
  fs::remove(good_path);
  fs::remove(path);
}

// `basalt run --resume` of a finished run from corrupted copies of its final checkpoint: the
// protocol state and the averaging window's accumulators are fuzzed too. t_max is the
// checkpoint's time, so that a variant whose protocol now says "not yet steady" ends at once.
TEST(CheckpointFuzz, ResumeOfAFinishedRunRefusesOrWritesFiniteOutputs) {
  using namespace basalt::coupling;
  const std::string dir = tmp("run"), work = tmp("run_variant");
  fs::remove_all(dir);
  fs::remove_all(work);
  const std::string tiny = std::string(BASALT_SOURCE_DIR) + "/tests/data/cli/tiny_run.toml";
  RunOptions o;
  o.progress = false;
  {
    const Case c = load_case(tiny, {{"output.snapshot_interval", "0.0"}});
    ASSERT_EQ(run_dem_case(c, dir, o), 0);
  }
  const std::string good = read_bytes(dir + "/checkpoint.bin");
  const Case c = load_case(tiny, {{"output.snapshot_interval", "0.0"}, {"dem.t_max", "0.9"}});
  o.resume = true;
  const auto variants = damaged_and_resealed(good, fuzz_scale(), 40, 7);
  std::size_t refused = 0, resumed = 0, no_steady = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t v = 0; v < variants.size(); ++v) {
    fs::remove_all(work);
    fs::create_directories(work);
    const std::string ckpt = work + "/checkpoint.bin";
    write_bytes(ckpt, variants[v].bytes);
    int rc = -1;
    try {
      rc = run_dem_case(c, work, o);
    } catch (const dem::SimulationError&) {
      ++refused;  // a loaded state the physics checks stopped
      continue;
    } catch (const std::runtime_error& e) {
      ++refused;
      EXPECT_NE(std::string(e.what()).find(ckpt), std::string::npos) << "variant " << v << ": " << e.what();
      continue;
    } catch (const std::bad_alloc&) {
      ADD_FAILURE() << "variant " << v << ": allocation failure";
      continue;
    }
    EXPECT_TRUE(variants[v].resealed || !variants[v].differs) << "variant " << v << ": a damaged file was resumed";
    if (rc != 0) {
      ++no_steady;
      continue;
    }
    ++resumed;
    for (const char* f : {"profile.csv", "summary.json"}) {
      const std::string text = read_bytes(work + "/" + f);
      EXPECT_FALSE(text.empty()) << "variant " << v << ": " << f << " missing";
      EXPECT_FALSE(has_nan_or_inf(text)) << "variant " << v << ": " << f << " holds NaN or infinity";
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%zu variants of a finished run's checkpoint (%zu bytes) in %.1f s: %zu refused, %zu resumed "
              "to finite outputs, %zu ended without steady state\n",
              variants.size(), good.size(), wall, refused, resumed, no_steady);
  fs::remove_all(dir);
  fs::remove_all(work);
}
