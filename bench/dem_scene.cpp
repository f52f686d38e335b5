// Whole-scene timing of the DEM engine on the paper's main scene:
// H = 20d (or --H), theta = 25 deg, lattice base r = 2, eps = 0.299 (R_a = 0.25), L = 20d,
// W = 10d, dt = 1e-5 s. Fills once (or loads --state), lets the flow develop for --develop
// seconds, then times --steps steps for each thread count from the same saved state.
//   basalt_dem_scene_bench [--H 20] [--steps 2000] [--develop 0.5] [--threads 1,2]
//                          [--state FILE] [--lammps-data FILE] [--skin 0.2 (in d)]
// --lammps-data writes the developed state as a LAMMPS/LIGGGHTS data file and exits (used by
// bench/dem_compare.sh to time LIGGGHTS on exactly the same particles).
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "basalt/dem/simulation.hpp"

using namespace basalt::dem;

int main(int argc, char** argv) {
  double H = 20, develop = 0.5, skin = 0.2;
  long steps = 2000;
  std::vector<int> threads = {1, 2};
  std::string state, lammps_data;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--H") H = std::atof(v.c_str());
    else if (k == "--lammps-data") lammps_data = v;
    else if (k == "--skin") skin = std::atof(v.c_str());
    else if (k == "--steps") steps = std::atol(v.c_str());
    else if (k == "--develop") develop = std::atof(v.c_str());
    else if (k == "--state") state = v;
    else if (k == "--threads") {
      threads.clear();
      std::stringstream ss(v);
      for (std::string t; std::getline(ss, t, ',');) threads.push_back(std::atoi(t.c_str()));
    } else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  Material m;
  BaseSpec b;
  b.kind = BaseKind::lattice;
  b.size_ratio = 2;
  b.spacing = 0.299;
  FlowSpec f;
  f.theta_deg = 25;
  f.H_over_d = H;
  RunSpec r;
  r.dt = 1e-5;
  r.max_impact_speed = 2.0;  // dt = 1e-5 s gives 19 steps for 0.9d particles at 3 m/s
  if (state.empty()) state = "dem_scene_H" + std::to_string(static_cast<int>(H)) + ".state";
  if (!std::filesystem::exists(state)) {
    Simulation sim(m, b, f, r);
    std::printf("%s\n", sim.base_report().c_str());
    const auto t0 = std::chrono::steady_clock::now();
    sim.fill();
    std::printf("fill: %zu flow particles, t = %.3f s, %.1f s wall\n", sim.n_flow(), sim.engine().time(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    sim.engine().run_steps(static_cast<std::uint64_t>(develop / r.dt));
    sim.save_checkpoint(state);
    std::printf("developed flow for %.2f s: KE = %.4g J, saved %s\n", develop, sim.engine().kinetic_energy(), state.c_str());
  }
  if (!lammps_data.empty()) {
    // The same developed state as a LAMMPS/LIGGGHTS data file (atom_style granular:
    // id type diameter density x y z; Velocities: id vx vy vz wx wy wz), base = type 2.
    Simulation sim(m, b, f, r);
    sim.resume(state);
    const Engine& e = sim.engine();
    const auto& base = e.base_layer();
    double zhi = 0;
    for (std::size_t i = 0; i < e.size(); ++i) zhi = std::max(zhi, e.z()[i] + e.radius()[i]);
    std::FILE* out = std::fopen(lammps_data.c_str(), "w");
    std::fprintf(out, "basalt DEM state t = %.6f s (bench/dem_scene.cpp)\n\n%zu atoms\n2 atom types\n\n",
                 e.time(), e.size() + base.size());
    std::fprintf(out, "0 %.12g xlo xhi\n0 %.12g ylo yhi\n%.12g %.12g zlo zhi\n\nAtoms\n\n", e.L(),
                 e.W(), -2.0 * base.radius - 1e-4, zhi + 0.01);
    auto wrap = [](double v, double L) { return v - L * std::floor(v / L); };
    for (std::size_t i = 0; i < e.size(); ++i)
      std::fprintf(out, "%zu 1 %.12g %.12g %.12g %.12g %.12g\n", i + 1, 2 * e.radius()[i], m.density,
                   wrap(e.x()[i], e.L()), wrap(e.y()[i], e.W()), e.z()[i]);
    for (std::size_t k = 0; k < base.size(); ++k)
      std::fprintf(out, "%zu 2 %.12g %.12g %.12g %.12g %.12g\n", e.size() + k + 1, 2 * base.radius,
                   m.density, base.x[k], base.y[k], base.z[k]);
    std::fprintf(out, "\nVelocities\n\n");
    for (std::size_t i = 0; i < e.size(); ++i)
      std::fprintf(out, "%zu %.12g %.12g %.12g %.12g %.12g %.12g\n", i + 1, e.vx()[i], e.vy()[i], e.vz()[i],
                   e.wx()[i], e.wy()[i], e.wz()[i]);
    for (std::size_t k = 0; k < base.size(); ++k) std::fprintf(out, "%zu 0 0 0 0 0 0\n", e.size() + k + 1);
    std::fclose(out);
    std::printf("wrote %s: %zu flow + %zu base atoms\n", lammps_data.c_str(), e.size(), base.size());
    return 0;
  }
  for (int t : threads) for (bool energy : {true, false}) {
    RunSpec rt = r;
    rt.skin_over_d = skin;
    rt.threads = t;
    rt.track_energy = energy;
    Simulation sim(m, b, f, rt);
    sim.resume(state);
    sim.engine().run_steps(50);  // warm-up: lists for this thread count
    const auto p0 = sim.engine().performance();
    const auto w0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    sim.engine().run_steps(static_cast<std::uint64_t>(steps));
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    const auto p1 = sim.engine().performance();
    const double ps = static_cast<double>(p1.particle_steps - p0.particle_steps);
    std::printf("threads %d energy %d: n_flow %zu n_base %zu, %ld steps in %.3f s: %.3e particle-steps/s "
                "(%.3e counting base), rebuilds %llu, contacts %zu\n", t, energy ? 1 : 0, sim.n_flow(),
                sim.n_base(), steps, wall, ps / wall, (ps + static_cast<double>(steps) * static_cast<double>(sim.n_base())) / wall,
                static_cast<unsigned long long>(p1.rebuilds - p0.rebuilds), sim.engine().contact_count());
    std::printf("  cpu time %.3f s (all threads): %.3e particle-steps per cpu-second; max normal "
                "impact speed seen %.3f m/s\n", cpu, ps / cpu, sim.stats().max_approach_speed);
  }
  return 0;
}
