// One contact in basalt's DEM engine, for bench/contact_compare.py (basalt against LIGGGHTS and
// LAMMPS on single-contact scenarios; docs/dem-peers.md, "Contact law against LIGGGHTS and LAMMPS").
//
//   basalt_contact_driver KEY=VALUE ...
//
// kind=ff|fb|wall     two flow spheres | one flow sphere on one fixed base sphere | flat wall z=0
// E nu rho e mu       material (flow and base contacts get the same e_n and mu)
// damping=calibrated|closed_form
// dt steps every      time step, number of steps, output every `every` steps
// gx gy gz            gravity
// r1 x1 y1 z1 vx1 vy1 vz1 wx1 wy1 wz1        flow sphere 1
// r2 x2 y2 z2 vx2 vy2 vz2 wx2 wy2 wz2        flow sphere 2 (kind=ff)
// rb xb yb zb                                fixed base sphere (kind=fb)
// box                 periodic box edge (default 0.05 m); particles should sit near its centre
//
// Writes to stdout one comment line with the pair parameters of the contact kind
// (# E_star=.. G_star=.. c_n=.. c_t=.. mu=.. e=..), then CSV: step,t, then per flow particle (by id) x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz
// (f = total force including gravity, at the end of the step).
#include <cstdio>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>

#include "basalt/dem/engine.hpp"

using namespace basalt::dem;

int main(int argc, char** argv) {
  std::map<std::string, std::string> a;
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    const auto eq = s.find('=');
    if (eq == std::string::npos) {
      std::fprintf(stderr, "bad argument '%s' (KEY=VALUE expected)\n", argv[i]);
      return 2;
    }
    a[s.substr(0, eq)] = s.substr(eq + 1);
  }
  auto num = [&](const char* k, double def) {
    auto it = a.find(k);
    return it == a.end() ? def : std::strtod(it->second.c_str(), nullptr);
  };
  auto str = [&](const char* k, const char* def) {
    auto it = a.find(k);
    return it == a.end() ? std::string(def) : it->second;
  };
  try {
    const std::string kind = str("kind", "ff");
    Material m;
    m.youngs_modulus = num("E", 5e7);
    m.poisson_ratio = num("nu", 0.4);
    m.density = num("rho", 2650);
    m.restitution = num("e", 0.8);
    m.friction = num("mu", 0.5);
    m.size_spread = 0.0;
    m.d = 2.0 * num("r1", 0.0025);
    BaseSpec b;
    b.restitution = m.restitution;
    b.particle_friction = m.friction;
    b.wall_friction = m.friction;
    b.kind = kind == "wall" ? BaseKind::flat : BaseKind::lattice;
    RunSpec r;
    r.dt = num("dt", 1e-6);
    r.threads = 1;
    r.min_steps_per_contact = 1.0;
    r.max_impact_speed = 1.0;
    r.track_energy = false;
    r.checkpoint_path.clear();
    r.damping = str("damping", "calibrated") == "closed_form" ? DampingModel::closed_form
                                                               : DampingModel::calibrated;
    BaseLayer layer;
    if (kind == "fb") {
      layer.radius = num("rb", 0.00125);
      layer.x = {num("xb", 0.025)};
      layer.y = {num("yb", 0.025)};
      layer.z = {num("zb", 0.0)};
    }
    const double box = num("box", 0.05);
    Engine eng(m, b, r, box, box, layer, kind == "wall");
    eng.set_gravity_vector(num("gx", 0), num("gy", 0), num("gz", 0));
    const int np = kind == "ff" ? 2 : 1;
    for (int p = 1; p <= np; ++p) {
      auto k = [&](const char* base) { return std::string(base) + std::to_string(p); };
      auto v = [&](const char* base, double def) { return num(k(base).c_str(), def); };
      const std::size_t i = eng.add_particle(v("x", 0.025), v("y", 0.025), v("z", 0.025),
                                             v("r", 0.0025), v("vx", 0), v("vy", 0), v("vz", 0));
      eng.set_angular_velocity(i, v("wx", 0), v("wy", 0), v("wz", 0));
    }
    const long steps = static_cast<long>(num("steps", 1000));
    const long every = std::max(1L, static_cast<long>(num("every", 1)));
    const PairParams& pp = eng.pair_params(kind == "ff"   ? ContactKind::flow_flow
                                           : kind == "fb" ? ContactKind::flow_base
                                                          : ContactKind::flow_wall);
    std::printf("# E_star=%.17g G_star=%.17g c_n=%.17g c_t=%.17g mu=%.17g e=%.17g\n", pp.E_star,
                pp.G_star, pp.c_n, pp.c_t, pp.mu, pp.restitution);
    std::printf("step,t");
    for (int p = 1; p <= np; ++p)
      for (const char* c : {"x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "fx", "fy", "fz"})
        std::printf(",%s%d", c, p);
    std::printf("\n");
    auto row = [&](long s) {
      std::printf("%ld,%.10g", s, eng.time());
      for (std::uint32_t want = 0; want < static_cast<std::uint32_t>(np); ++want) {
        std::size_t i = 0;
        while (eng.id()[i] != want) ++i;
        std::printf(",%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g",
                    eng.x()[i], eng.y()[i], eng.z()[i], eng.vx()[i], eng.vy()[i], eng.vz()[i],
                    eng.wx()[i], eng.wy()[i], eng.wz()[i], eng.fx()[i], eng.fy()[i], eng.fz()[i]);
      }
      std::printf("\n");
    };
    row(0);
    for (long s = 1; s <= steps; ++s) {
      eng.step();
      if (s % every == 0 || s == steps) row(s);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "basalt_contact_driver: %s\n", e.what());
    return 1;
  }
  return 0;
}
