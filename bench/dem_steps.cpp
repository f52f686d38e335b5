// Timing driver for bench/peer_compare.py: basalt's DEM against LIGGGHTS and LAMMPS on the same
// flowing state.
//
//   basalt_dem_steps prepare CASE.toml --out DIR [--develop SECONDS]
//       Fill as `basalt run` does (insert, settle, cut at H, tilt), let the flow develop for
//       SECONDS of simulated time (default 1.0), then write DIR/state.bin (basalt checkpoint),
//       DIR/state.data (the same particles, velocities and angular velocities as a
//       LAMMPS/LIGGGHTS data file, base = type 2), DIR/in.liggghts and DIR/in.lammps (the
//       `basalt export` contact law reading state.data; `-var run_steps N`) and DIR/prepare.json.
//   basalt_dem_steps time CASE.toml --state DIR/state.bin --steps N [--threads T] [--energy 0|1]
//                    [--simd LEVEL] [--skin S]
//       Resume the state, run 50 untimed warm-up steps, time N steps; print one JSON line.
//       LEVEL: the contact laws' instruction set (scalar|sse2|avx2|avx512|auto, default auto);
//       S: the Verlet skin over d (default: the engine's, RunSpec::skin_over_d).
//   basalt_dem_steps levels CASE.toml --state DIR/state.bin --steps N [--repeats R]
//                    [--threads T] [--energy 0|1]
//       The levels (contact laws and exact passes) against scalar in one process
//       (docs/performance.md, "Vector contact laws"): R rounds, the levels in alternate order
//       (scalar first, then last), each timing at every level this CPU runs N steps from the
//       state (after 50 warm-up steps), N steps with the exact passes (distance test, flow-flow
//       gather, kick-drift; Engine::set_exact_level) alone at scalar, the
//       distance test alone (pass 1 with friction, on the lists of the state after 50 steps,
//       the force loop's blocks) and the laws alone (passes 3 and 4) on batches of 256
//       synthetic contacts; one JSON line per run, then the ratios of each level's CPU time to
//       scalar's in the same round (median, min-max).
// particle-steps/s counts flow particles only (base particles are fixed and never integrated),
// for basalt and for the peers alike.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <time.h>

#include "basalt/coupling/case.hpp"
#include "basalt/coupling/export_deck.hpp"
#include "basalt/dem/simd.hpp"
#include "basalt/dem/simulation.hpp"

namespace fs = std::filesystem;
using namespace basalt;

namespace {

// CPU time of the whole process (user + system, all threads) [s]: less distorted by other load
// on a shared machine than wall time.
double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

int usage() {
  std::cerr << "usage: basalt_dem_steps prepare CASE.toml --out DIR [--develop SECONDS]\n"
               "       basalt_dem_steps time CASE.toml --state FILE --steps N [--threads T] "
               "[--energy 0|1] [--simd LEVEL]\n"
               "       basalt_dem_steps levels CASE.toml --state FILE --steps N [--repeats R] "
               "[--threads T] [--energy 0|1]\n";
  return 2;
}

void write_text(const fs::path& f, const std::string& text) {
  std::ofstream out(f);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + f.string());
}

// The laws alone: `calls` evaluations of a batch of 256 synthetic contacts of a chute (d = 5 mm,
// speeds ~0.3 m/s, about half of them sliding) with friction and energy, at a level [CPU s].
double time_laws(dem::SimdLevel level, const dem::PairParams& p, long calls) {
  constexpr std::uint32_t n = 256;
  dem::ContactBatch b;
  b.reserve(n);
  std::vector<dem::TangentialHistory> H(n);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  using B = dem::ContactBatch;
  for (std::uint32_t q = 0; q < n; ++q) {
    const double nz = u(rng), nr = std::sqrt(1 - nz * nz), ph = 3.14159 * u(rng);
    const double n3[3] = {nr * std::cos(ph), nr * std::sin(ph), nz};
    const double t3[3] = {-std::sin(ph), std::cos(ph), 0.0};  // a tangent
    b.column(B::nx)[q] = n3[0]; b.column(B::ny)[q] = n3[1]; b.column(B::nz)[q] = n3[2];
    b.column(B::delta)[q] = 1e-5 * u01(rng);
    b.column(B::R_star)[q] = 1.25e-3;
    b.column(B::m_star)[q] = 8.7e-5;
    b.column(B::vn)[q] = 0.2 * u(rng);
    const double vt = 0.3 * u(rng);
    b.column(B::vtx)[q] = vt * t3[0]; b.column(B::vty)[q] = vt * t3[1]; b.column(B::vtz)[q] = 0.0;
    b.k[q] = (q * 37) % n;
  }
  const double c0 = process_cpu_s();
  double sink = 0;
  for (long c = 0; c < calls; ++c)
    sink += dem::evaluate_contact_laws(level, p, b, n, H.data(), 1e-5, true, true, false).normal_damping;
  const double cpu = process_cpu_s() - c0;
  if (!std::isfinite(sink)) std::fprintf(stderr, "non-finite sums\n");
  return cpu;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// The distance test alone: `calls` runs of pass 1 with friction over the lists `in` (the force
// loop's blocks, touching contacts counted, not kept) at a level [CPU s]. The flags start as one
// untimed run leaves them, as the engine's are from step to step; `touching`: the contacts found.
double time_distance_test(dem::SimdLevel level, const dem::DistanceTestInput& in, long calls,
                          std::size_t& touching) {
  dem::DistanceTestState st;
  const std::size_t n[3] = {in.ff_partner.size(), in.fb_partner.size(), in.particles.size()};
  for (int c = 0; c < 3; ++c) {
    st.touched[c].assign(n[c], 0);
    st.history[c].assign(n[c], dem::TangentialHistory{});
  }
  dem::DistanceTestOutput out;
  const dem::DistanceTest test(in, dem::distance_test_capacities(in));
  test.run(level, &st, false, out);
  const double c0 = process_cpu_s();
  for (long c = 0; c < calls; ++c) test.run(level, &st, false, out);
  const double cpu = process_cpu_s() - c0;
  touching = out.touching[0] + out.touching[1] + out.touching[2];
  return cpu;
}

struct Ratios {
  std::vector<double> step, step_scalar_test, test, laws;
};
void print_ratio(const std::vector<double>& v) {
  if (v.empty()) {
    std::printf("   %-21s", "-");
    return;
  }
  char b[64];
  std::snprintf(b, sizeof b, "%.3f (%.3f-%.3f)", median(v), *std::min_element(v.begin(), v.end()),
                *std::max_element(v.begin(), v.end()));
  std::printf("   %-21s", b);
}

// `basalt_dem_steps levels`: every level this CPU runs against scalar, alternated in rounds.
int time_levels(const coupling::DemSpecs& spec, const std::string& state, long steps, int repeats) {
  const std::vector<dem::SimdLevel> levels = dem::supported_simd_levels();
  std::map<std::string, Ratios> ratio;
  const long law_calls = 20000, test_calls = 3000;
  // whole steps from the state at a level, the distance test at `test` [CPU s]; ke: at the end
  auto time_steps = [&](dem::SimdLevel level, dem::SimdLevel test, double& ke) {
    coupling::DemSpecs s = spec;
    s.run.simd = level;
    dem::Simulation sim(s.material, s.base, s.flow, s.run);
    sim.engine().set_exact_level(test);
    sim.resume(state);
    sim.engine().run_steps(50);
    const double c0 = process_cpu_s();
    sim.engine().run_steps(static_cast<std::uint64_t>(steps));
    const double cpu = process_cpu_s() - c0;
    ke = sim.engine().kinetic_energy();
    return cpu;
  };
  for (int r = 0; r < repeats; ++r) {
    // the distance test's lists: the state after 50 steps (the same for every level)
    coupling::DemSpecs s = spec;
    s.run.simd = dem::SimdLevel::scalar;
    dem::Simulation lists(s.material, s.base, s.flow, s.run);
    lists.resume(state);
    lists.engine().run_steps(50);
    const dem::DistanceTestInput in = lists.engine().distance_test_input();
    std::vector<dem::SimdLevel> order = levels;
    if (r % 2) std::reverse(order.begin(), order.end());
    std::map<std::string, std::array<double, 4>> cpu;  // step, step with the scalar test, test, laws
    for (const dem::SimdLevel level : order) {
      const char* name = dem::simd_level_name(level);
      double ke = 0, ke_scalar_test = 0;
      std::size_t touching = 0;
      std::array<double, 4>& c = cpu[name];
      c[0] = time_steps(level, level, ke);
      c[1] = level == dem::SimdLevel::scalar ? c[0] : time_steps(level, dem::SimdLevel::scalar, ke_scalar_test);
      c[2] = time_distance_test(level, in, test_calls, touching);
      c[3] = time_laws(level, lists.engine().pair_params(dem::ContactKind::flow_flow), law_calls);
      std::printf("{\"round\": %d, \"simd\": \"%s\", \"n_flow\": %zu, \"steps\": %ld, "
                  "\"cpu_s\": %.6f, \"particle_steps_per_cpu_s\": %.6g, "
                  "\"cpu_s_scalar_exact_passes\": %.6f, \"distance_test_cpu_s\": %.6f, "
                  "\"distance_test_entries_per_cpu_s\": %.6g, \"touching\": %zu, "
                  "\"laws_cpu_s\": %.6f, \"laws_contacts_per_cpu_s\": %.6g, \"ke_end\": %.9g, "
                  "\"ke_end_scalar_exact_passes\": %.9g}\n",
                  r, name, lists.n_flow(), steps, c[0],
                  static_cast<double>(lists.n_flow()) * static_cast<double>(steps) / c[0], c[1], c[2],
                  static_cast<double>(in.ff_partner.size() + in.fb_partner.size()) *
                      static_cast<double>(test_calls) / c[2],
                  touching, c[3], 256.0 * static_cast<double>(law_calls) / c[3], ke,
                  level == dem::SimdLevel::scalar ? ke : ke_scalar_test);
      std::fflush(stdout);
    }
    const std::array<double, 4>& sc = cpu[dem::simd_level_name(dem::SimdLevel::scalar)];
    for (const dem::SimdLevel level : levels) {
      const std::array<double, 4>& c = cpu[dem::simd_level_name(level)];
      Ratios& q = ratio[dem::simd_level_name(level)];
      q.step.push_back(c[0] / sc[0]);
      if (level != dem::SimdLevel::scalar) q.step_scalar_test.push_back(c[1] / sc[0]);
      q.test.push_back(c[2] / sc[2]);
      q.laws.push_back(c[3] / sc[3]);
    }
  }
  std::printf("# CPU time / scalar's in the same round, median (min-max) over %d rounds\n", repeats);
  std::printf("# level   %-21s   %-21s   %-21s   %-21s\n", "whole step",
              "step, scalar exact", "distance test alone", "laws alone (3-4)");
  for (const dem::SimdLevel level : levels) {
    const Ratios& q = ratio[dem::simd_level_name(level)];
    std::printf("# %-7s", dem::simd_level_name(level));
    print_ratio(q.step);
    print_ratio(q.step_scalar_test);
    print_ratio(q.test);
    print_ratio(q.laws);
    std::printf("\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return usage();
  const std::string mode = argv[1], case_path = argv[2];
  std::string out, state;
  double develop = 1.0;
  long steps = 2000;
  int threads = 1;
  bool energy = true;
  int repeats = 5;
  double skin = -1;  // Verlet skin over d; < 0: the engine's default
  dem::SimdLevel simd = dem::SimdLevel::automatic;
  for (int i = 3; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--out") out = v;
    else if (k == "--develop") develop = std::atof(v.c_str());
    else if (k == "--state") state = v;
    else if (k == "--steps") steps = std::atol(v.c_str());
    else if (k == "--threads") threads = std::atoi(v.c_str());
    else if (k == "--energy") energy = std::atoi(v.c_str()) != 0;
    else if (k == "--repeats") repeats = std::atoi(v.c_str());
    else if (k == "--skin") skin = std::atof(v.c_str());
    else if (k == "--simd") {
      const auto l = dem::parse_simd_level(v);
      if (!l) return usage();
      simd = *l;
    } else return usage();
  }
  try {
    const coupling::Case c = coupling::load_case(case_path);
    coupling::DemSpecs s = coupling::dem_specs(c);
    if (mode == "prepare") {
      if (out.empty()) return usage();
      fs::create_directories(out);
      s.run.threads = threads;
      dem::Simulation sim(s.material, s.base, s.flow, s.run);
      const auto w0 = std::chrono::steady_clock::now();
      sim.fill();
      const double t_fill = sim.engine().time();
      sim.engine().run_steps(static_cast<std::uint64_t>(std::llround(develop / s.run.dt)));
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      sim.save_checkpoint((fs::path(out) / "state.bin").string());
      const dem::Engine& e = sim.engine();
      std::vector<double> x(e.x().begin(), e.x().end()), y(e.y().begin(), e.y().end()),
          z(e.z().begin(), e.z().end()), r(e.radius().begin(), e.radius().end());
      std::vector<double> v(3 * e.size()), w(3 * e.size());
      for (std::size_t i = 0; i < e.size(); ++i) {
        v[3 * i] = e.vx()[i]; v[3 * i + 1] = e.vy()[i]; v[3 * i + 2] = e.vz()[i];
        w[3 * i] = e.wx()[i]; w[3 * i + 1] = e.wy()[i]; w[3 * i + 2] = e.wz()[i];
      }
      const coupling::DeckParameters p = coupling::deck_parameters(c);
      write_text(fs::path(out) / "state.data", coupling::state_data_file(p, x, y, z, r, v, w));
      coupling::DeckVariant dv;
      dv.state_data = "state.data";
      dv.dumps = false;
      write_text(fs::path(out) / "in.liggghts",
                 coupling::deck_script(p, coupling::PeerEngine::liggghts, dv));
      write_text(fs::path(out) / "in.lammps",
                 coupling::deck_script(p, coupling::PeerEngine::lammps, dv));
      std::ofstream j(fs::path(out) / "prepare.json");
      j << "{\"case\": \"" << c.name << "\", \"n_flow\": " << e.size()
        << ", \"n_base\": " << e.base_layer().size() << ", \"t_fill_end\": " << t_fill
        << ", \"t_state\": " << e.time() << ", \"kinetic_energy\": " << e.kinetic_energy()
        << ", \"mass_flux\": " << e.mass_flux() << ", \"wall_s\": " << wall << "}\n";
      std::printf("prepared %s: %zu flow + %zu base particles, state at t = %.3f s (flow "
                  "developed %.3f s after the fill), KE = %.4g J, %.1f s wall\n",
                  out.c_str(), e.size(), e.base_layer().size(), e.time(), e.time() - t_fill,
                  e.kinetic_energy(), wall);
      return 0;
    }
    if (mode == "time") {
      if (state.empty()) return usage();
      s.run.threads = threads;
      s.run.track_energy = energy;
      s.run.simd = simd;
      if (skin >= 0) s.run.skin_over_d = skin;
      dem::Simulation sim(s.material, s.base, s.flow, s.run);
      sim.resume(state);
      sim.engine().run_steps(50);  // warm-up: lists and caches for this thread count
      const auto p0 = sim.engine().performance();
      const auto w0 = std::chrono::steady_clock::now();
      const double c0 = process_cpu_s();
      sim.engine().run_steps(static_cast<std::uint64_t>(steps));
      const double cpu = process_cpu_s() - c0;
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      const auto p1 = sim.engine().performance();
      const double ps = static_cast<double>(p1.particle_steps - p0.particle_steps);
      const dem::Engine& e = sim.engine();
      double ke_t = 0;  // translational, as the peers' `compute ke`
      for (std::size_t i = 0; i < e.size(); ++i)
        ke_t += 0.5 * e.mass()[i] * (e.vx()[i] * e.vx()[i] + e.vy()[i] * e.vy()[i] + e.vz()[i] * e.vz()[i]);
      // where the steps' time went: phases on the calling thread, passes per thread
      auto per_thread = [&](const double* now, const double* before) {
        std::string v = "[";
        for (int t = 0; t < std::min(threads, dem::PerformanceCounters::kTimedThreads); ++t) {
          char b[32];
          std::snprintf(b, sizeof b, "%s%.4f", t ? ", " : "", now[t] - before[t]);
          v += b;
        }
        return v + "]";
      };
      char phases[512];
      std::snprintf(phases, sizeof phases,
                    "\"phases_s\": {\"drift\": %.4f, \"rebuild\": %.4f, \"forces\": %.4f}, "
                    "\"per_thread_s\": {\"contacts\": %s, \"wait\": %s, \"reduce\": %s}",
                    p1.drift_s - p0.drift_s, p1.rebuild_s - p0.rebuild_s, p1.forces_s - p0.forces_s,
                    per_thread(p1.contacts_s, p0.contacts_s).c_str(), per_thread(p1.wait_s, p0.wait_s).c_str(),
                    per_thread(p1.reduce_s, p0.reduce_s).c_str());
      std::printf("{\"engine\": \"basalt\", \"simd\": \"%s\", \"threads\": %d, \"energy\": %d, \"n_flow\": %zu, "
                  "\"n_base\": %zu, \"steps\": %ld, \"wall_s\": %.6f, \"cpu_s\": %.6f, "
                  "\"particle_steps_per_s\": %.6g, \"particle_steps_per_cpu_s\": %.6g, "
                  "\"rebuilds\": %llu, \"contacts\": %zu, \"t_end\": %.6f, \"ke_translational_end\": %.6g, "
                  "\"gravity_work\": %.17g, \"dissipation\": %.17g, %s}\n",
                  dem::simd_level_name(e.simd_level()), threads, energy ? 1 : 0, sim.n_flow(), sim.n_base(), steps, wall, cpu, ps / wall, ps / cpu,
                  static_cast<unsigned long long>(p1.rebuilds - p0.rebuilds),
                  e.contact_count(), e.time(), ke_t, e.energy().gravity_work, e.energy().dissipation(), phases);
      return 0;
    }
    if (mode == "levels") {
      if (state.empty()) return usage();
      s.run.threads = threads;
      s.run.track_energy = energy;
      return time_levels(s, state, steps, repeats);
    }
    return usage();
  } catch (const std::exception& ex) {
    std::cerr << "basalt_dem_steps: " << ex.what() << "\n";
    return 1;
  }
}
