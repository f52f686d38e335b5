// Slope-drop driver for the h_stop cross-check against LIGGGHTS
// (docs/dem-protocols.md, "h_stop against the paper's master curve"):
//
//   basalt_slope_hold CASE.toml --theta DEG --t1 S1 --t2 S2 --out DIR [--dump-every S]
//                    [--from CHECKPOINT]
//
// Fill as `basalt run` does (insert, settle, cut at H, tilt to the case's slope), or start from
// a `basalt run`/`compare` checkpoint of the same case (--from), flow S1 seconds at that slope,
// set the slope to DEG, flow S2 seconds more. Writes DIR/series.csv (t, theta,
// KE, mass flux, z_com/d every 0.1 s) and DIR/particles.dump (LAMMPS text frames every
// --dump-every s of the second phase, default 0.5 s, read by scripts/basal_order.py). The
// LIGGGHTS deck of bench/slope_hold_liggghts.sh runs the same schedule.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "basalt/coupling/case.hpp"
#include "basalt/coupling/export_deck.hpp"
#include "basalt/coupling/output.hpp"
#include "basalt/dem/output.hpp"
#include "basalt/dem/simulation.hpp"

namespace fs = std::filesystem;
using namespace basalt;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: basalt_slope_hold CASE.toml --theta DEG --t1 S --t2 S --out DIR "
                 "[--dump-every S] [--from CHECKPOINT]\n";
    return 2;
  }
  double theta = -1, t1 = -1, t2 = -1, dump_every = 0.5;
  std::string out, from;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--theta") theta = std::atof(v.c_str());
    else if (k == "--t1") t1 = std::atof(v.c_str());
    else if (k == "--t2") t2 = std::atof(v.c_str());
    else if (k == "--out") out = v;
    else if (k == "--dump-every") dump_every = std::atof(v.c_str());
    else if (k == "--from") from = v;
    else { std::cerr << "basalt_slope_hold: unknown option " << k << "\n"; return 2; }
  }
  if (!(theta > 0 && theta < 90) || !(t1 >= 0) || !(t2 > 0) || out.empty() || !(dump_every > 0)) {
    std::cerr << "basalt_slope_hold: need --theta in (0, 90), --t1 >= 0, --t2 > 0, --out, "
                 "--dump-every > 0\n";
    return 2;
  }
  try {
    const coupling::Case c = coupling::load_case(argv[1]);
    coupling::DemSpecs s = coupling::dem_specs(c);
    s.run.checkpoint_path.clear();
    s.run.checkpoint_interval = 0;
    s.run.track_energy = false;
    fs::create_directories(out);
    const fs::path dump = fs::path(out) / "particles.dump";
    fs::remove(dump);
    std::ofstream series(fs::path(out) / "series.csv");
    series << "# basalt_slope_hold " << argv[1] << ": " << t1 << " s at the case's slope, then "
           << t2 << " s at " << theta << " deg; code " << coupling::code_version() << "\n"
           << "t,theta_deg,kinetic_energy,mass_flux,z_com_over_d\n";
    dem::Simulation sim(s.material, s.base, s.flow, s.run);
    if (from.empty()) sim.fill();
    else sim.resume(from);
    auto& e = sim.engine();
    const double dt = s.run.dt, d = c.particles.d;
    const long chunk = std::lround(0.1 / dt);
    auto row = [&] {
      series << e.time() << ',' << sim.theta_deg() << ',' << e.kinetic_energy() << ','
             << e.mass_flux() << ',' << e.z_center_of_mass() / d << '\n';
    };
    for (long k = 0, n = std::lround(t1 / 0.1); k < n; ++k) { e.run_steps(chunk); row(); }
    sim.set_theta_deg(theta);
    const long per_dump = std::max(1L, std::lround(dump_every / 0.1));
    for (long k = 1, n = std::lround(t2 / 0.1); k <= n; ++k) {
      e.run_steps(chunk);
      row();
      if (k % per_dump == 0) dem::append_lammps_dump(dump.string(), e, true);
    }
    series.flush();
    if (!series) throw std::runtime_error("cannot write " + out + "/series.csv");
    std::printf("basalt_slope_hold: t = %.2f s, flux %.3f kg/(m s); %s\n", e.time(), e.mass_flux(),
                out.c_str());
  } catch (const std::exception& ex) {
    std::cerr << "basalt_slope_hold: " << ex.what() << "\n";
    return 1;
  }
}
