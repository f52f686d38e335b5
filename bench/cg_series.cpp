// Per-sample coarse-grained series, for measuring integrated autocorrelation times
// (docs/coarse-graining-errors.md, "Standard errors"; bench/autocorr.py analyses the output).
//
//   basalt_cg_series state CASE.toml --state FILE --time SECONDS --out SERIES.csv [--rows N]
//       Resume basalt's checkpoint FILE (e.g. basalt_dem_steps prepare's state.bin) and run for
//       SECONDS of simulated time, one sample every sample_interval of the case.
//   basalt_cg_series dump ATOMS.dump --out SERIES.csv [--first-step N] [--rows N]
//       The frames of a LAMMPS/LIGGGHTS dump (flow type 1, base type 2; z = 0 at the mean base
//       centre plus the mean base radius, as `basalt import`).
// Each sample is coarse-grained on its own (slabs of 1 d, the profile's definitions):
// columns t, the layer's mass flux (rho_p d sqrt(g d)) and mass-weighted mean velocity u_layer
// (sqrt(g d)), then u, T, phi of the lowest N rows (default 8).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "basalt/coupling/case.hpp"
#include "basalt/coupling/coarse_grain.hpp"
#include "basalt/coupling/export_deck.hpp"
#include "basalt/coupling/lammps_dump.hpp"
#include "basalt/dem/simulation.hpp"

using namespace basalt;

namespace {

struct SeriesWriter {
  std::ofstream out;
  std::size_t rows;
  SeriesWriter(const std::string& path, std::size_t n) : out(path), rows(n) {
    if (!out) throw std::runtime_error("cannot write " + path);
    out << "t,mass_flux,u_layer";
    for (std::size_t k = 0; k < rows; ++k) out << ",u" << k << ",T" << k << ",phi" << k;
    out << "\n";
  }
  void add(double t, const coupling::Box& box, const coupling::Scales& sc,
           const coupling::ParticleSample& p) {
    coupling::CoarseGrainSettings set;
    set.n_points = rows + 12;
    set.max_blocks = 16;
    coupling::ProfileAccumulator acc(box, sc, set);
    acc.add_sample(p);
    const auto cg = acc.result();
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6f,%.8g,%.8g", t, cg.mass_flux, cg.u_layer);
    out << buf;
    for (std::size_t k = 0; k < rows; ++k) {
      const bool have = k < cg.profile.size();
      std::snprintf(buf, sizeof buf, ",%.8g,%.8g,%.8g", have ? cg.profile.u[k] : NAN,
                    have ? cg.profile.T[k] : NAN, have ? cg.profile.phi[k] : NAN);
      out << buf;
    }
    out << "\n";
  }
};

int usage() {
  std::cerr << "usage: basalt_cg_series state CASE.toml --state FILE --time SECONDS --out CSV [--rows N]\n"
               "       basalt_cg_series dump ATOMS.dump --out CSV [--first-step N] [--rows N]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return usage();
  const std::string mode = argv[1], input = argv[2];
  std::string out, state;
  double time = 0;
  long long first = std::numeric_limits<long long>::min();
  std::size_t rows = 8;
  for (int i = 3; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--out") out = v;
    else if (k == "--state") state = v;
    else if (k == "--time") time = std::atof(v.c_str());
    else if (k == "--first-step") first = std::atoll(v.c_str());
    else if (k == "--rows") rows = static_cast<std::size_t>(std::atoi(v.c_str()));
    else return usage();
  }
  if (out.empty()) return usage();
  try {
    SeriesWriter w(out, rows);
    if (mode == "state") {
      if (state.empty() || !(time > 0)) return usage();
      const coupling::Case c = coupling::load_case(input);
      coupling::DemSpecs s = coupling::dem_specs(c);
      s.run.threads = 1;
      dem::Simulation sim(s.material, s.base, s.flow, s.run);
      sim.resume(state);
      const coupling::Box box{sim.L(), sim.W()};
      const coupling::Scales sc{c.particles.d, c.particles.density, 9.81};
      sim.average(time, [&](const dem::SampleView& v) {
        w.add(v.t, box, sc, {v.x, v.y, v.z, v.vx, v.vy, v.vz, v.radius, v.mass});
      });
      return 0;
    }
    if (mode == "dump") {
      coupling::AtomDumpReader reader(input);
      coupling::AtomFrame f;
      std::vector<double> x, y, z, vx, vy, vz, r, m;
      while (reader.next(f)) {
        if (f.timestep < first) continue;
        double zb = 0, rb = 0;
        std::size_t nb = 0;
        for (std::size_t i = 0; i < f.size(); ++i)
          if (f.type[i] == 2) zb += f.z[i], rb += f.radius[i], ++nb;
        const double z0 = nb ? (zb + rb) / static_cast<double>(nb) : f.box.lo[2];
        x.clear(), y.clear(), z.clear(), vx.clear(), vy.clear(), vz.clear(), r.clear(), m.clear();
        double rsum = 0, rho = 0;
        for (std::size_t i = 0; i < f.size(); ++i) {
          if (f.type[i] != 1) continue;
          x.push_back(f.x[i]), y.push_back(f.y[i]), z.push_back(f.z[i] - z0);
          vx.push_back(f.vx[i]), vy.push_back(f.vy[i]), vz.push_back(f.vz[i]);
          r.push_back(f.radius[i]);
          const double vol = 4.0 / 3.0 * M_PI * std::pow(f.radius[i], 3);
          m.push_back(f.mass.empty() ? 2650.0 * vol : f.mass[i]);
          rsum += f.radius[i], rho += m.back() / vol;
        }
        const double n = static_cast<double>(r.size());
        const coupling::Box box{f.box.length(0), f.box.length(1)};
        const coupling::Scales sc{2.0 * rsum / n, rho / n, 9.81};
        w.add(static_cast<double>(f.timestep), box, sc, {x, y, z, vx, vy, vz, r, m});
      }
      return 0;
    }
    return usage();
  } catch (const std::exception& ex) {
    std::cerr << "basalt_cg_series: " << ex.what() << "\n";
    return 1;
  }
}
