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
//       Resume the state, run 50 untimed warm-up steps, time N steps; print one JSON line.
// particle-steps/s counts flow particles only (base particles are fixed and never integrated),
// for basalt and for the peers alike.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <time.h>

#include "basalt/coupling/case.hpp"
#include "basalt/coupling/export_deck.hpp"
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
               "[--energy 0|1]\n";
  return 2;
}

void write_text(const fs::path& f, const std::string& text) {
  std::ofstream out(f);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + f.string());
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
  for (int i = 3; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--out") out = v;
    else if (k == "--develop") develop = std::atof(v.c_str());
    else if (k == "--state") state = v;
    else if (k == "--steps") steps = std::atol(v.c_str());
    else if (k == "--threads") threads = std::atoi(v.c_str());
    else if (k == "--energy") energy = std::atoi(v.c_str()) != 0;
    else return usage();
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
      std::printf("{\"engine\": \"basalt\", \"threads\": %d, \"energy\": %d, \"n_flow\": %zu, "
                  "\"n_base\": %zu, \"steps\": %ld, \"wall_s\": %.6f, \"cpu_s\": %.6f, "
                  "\"particle_steps_per_s\": %.6g, \"particle_steps_per_cpu_s\": %.6g, "
                  "\"rebuilds\": %llu, \"contacts\": %zu, \"t_end\": %.6f, \"ke_translational_end\": %.6g, "
                  "\"gravity_work\": %.17g, \"dissipation\": %.17g}\n",
                  threads, energy ? 1 : 0, sim.n_flow(), sim.n_base(), steps, wall, cpu, ps / wall, ps / cpu,
                  static_cast<unsigned long long>(p1.rebuilds - p0.rebuilds),
                  e.contact_count(), e.time(), ke_t, e.energy().gravity_work, e.energy().dissipation());
      return 0;
    }
    return usage();
  } catch (const std::exception& ex) {
    std::cerr << "basalt_dem_steps: " << ex.what() << "\n";
    return 1;
  }
}
