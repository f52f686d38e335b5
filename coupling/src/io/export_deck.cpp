#include "basalt/coupling/export_deck.hpp"
#include "basalt/coupling/scene_mapping.hpp"

#include <cmath>
#include <fstream>
#include <iostream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

#include "basalt/coupling/output.hpp"
#include "basalt/dem/simulation.hpp"
#include "deck_format.hpp"

namespace basalt::coupling {
using deck_format::g;
using deck_format::g17;
using deck_format::prime_seed;
namespace fs = std::filesystem;

std::string_view to_string(PeerEngine e) {
  return e == PeerEngine::liggghts ? "liggghts" : "lammps";
}

PeerEngine parse_peer_engine(std::string_view s) {
  if (s == "liggghts") return PeerEngine::liggghts;
  if (s == "lammps") return PeerEngine::lammps;
  throw std::invalid_argument("unknown engine '" + std::string(s) +
                              "': allowed are \"liggghts\" and \"lammps\"");
}

// ---- damping inverses ----------------------------------------------------------------------

double liggghts_equivalent_restitution(double c_n) {
  // c = -2 sqrt(5/6) beta, beta = ln e / sqrt(ln^2 e + pi^2)  =>  ln e = pi beta / sqrt(1 - beta^2)
  if (!(c_n >= 0)) throw std::invalid_argument("damping prefactor must be >= 0");
  const double beta = -c_n / (2.0 * std::sqrt(5.0 / 6.0));
  if (!(beta > -1.0)) throw std::invalid_argument("damping prefactor too large for a restitution");
  return std::exp(std::numbers::pi * beta / std::sqrt(1.0 - beta * beta));
}

double tsuji_alpha(double e) {
  return 1.2728 - 4.2783 * e + 11.087 * e * e - 22.348 * std::pow(e, 3) + 27.467 * std::pow(e, 4) -
         18.022 * std::pow(e, 5) + 4.8218 * std::pow(e, 6);
}

double tsuji_restitution_for_alpha(double alpha) {
  // The polynomial falls monotonically from 1.2728 at e = 0 to ~0 at e = 1.
  if (!(alpha >= tsuji_alpha(1.0) && alpha <= tsuji_alpha(0.0)))
    throw std::invalid_argument(fmt::format(
        "damping alpha = {} is outside the range of LAMMPS's Tsuji polynomial [{}, {}]", alpha,
        tsuji_alpha(1.0), tsuji_alpha(0.0)));
  double lo = 0.0, hi = 1.0;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    if (tsuji_alpha(mid) > alpha) lo = mid; else hi = mid;
  }
  return 0.5 * (lo + hi);
}

// ---- the case as basalt's DEM builds it ---------------------------------------------------

namespace {

DeckPair pair_of(const dem::PairParams& p, double E_star, double G_star) {
  DeckPair q;
  q.restitution = p.restitution;
  q.c_n = p.c_n;
  q.c_t = p.c_t;
  q.mu = p.mu;
  q.liggghts_restitution = liggghts_equivalent_restitution(p.c_n);
  q.lammps_tsuji_restitution =
      p.c_n > 0 ? tsuji_restitution_for_alpha(p.c_n * std::sqrt(1.5)) : 1.0;
  q.lammps_tangential_damping = p.c_n > 0 ? p.c_t / p.c_n * std::sqrt(4.0 * G_star / E_star) : 0.0;
  return q;
}

}  // namespace

// The scene exactly as `basalt run` builds it (scene_mapping.hpp), on one thread.
DemSpecs dem_specs(const Case& c) {
  dem::RunSpec r = dem_run(c, {});
  r.threads = 1;
  r.checkpoint_path.clear();
  return {dem_material(c), dem_base(c), dem_flow(c), r};
}

DeckParameters deck_parameters(const Case& c) {
  const DemSpecs specs = dem_specs(c);
  const dem::Material& m = specs.material;
  const dem::BaseSpec& b = specs.base;
  const dem::RunSpec& r = specs.run;
  const dem::FlowSpec& f = specs.flow;
  const dem::Simulation sim(m, b, f, r);
  const dem::Engine& e = sim.engine();

  DeckParameters p;
  p.case_name = c.name;
  p.case_source = c.source;
  p.base_kind = c.base.kind;
  p.d = m.d;
  p.size_spread = m.size_spread;
  p.density = m.density;
  p.youngs_modulus = m.youngs_modulus;
  p.poisson_ratio = m.poisson_ratio;
  p.r_min = 0.5 * m.d * (1.0 - m.size_spread);
  p.r_max = 0.5 * m.d * (1.0 + m.size_spread);
  p.L = sim.L();
  p.W = sim.W();
  p.H = c.flow.H_over_d * m.d;
  p.theta_deg = c.flow.theta_deg;
  p.g = r.gravity;
  const double th = c.flow.theta_deg * std::numbers::pi / 180.0;
  p.gravity[0] = r.gravity * std::sin(th);
  p.gravity[1] = 0.0;
  p.gravity[2] = -r.gravity * std::cos(th);

  const dem::BaseLayer& base = e.base_layer();
  p.base_x = base.x;
  p.base_y = base.y;
  p.base_z = base.z;
  p.base_radius = base.radius;
  p.base_density = m.density * 1e9;
  p.flat_wall = e.has_flat_wall() && base.x.empty();
  p.floor = e.has_flat_wall() && !base.x.empty();
  p.floor_z = e.wall_z();
  p.R_a = p.flat_wall ? 0.0 : sim.roughness().mean;
  p.base_report = sim.base_report();

  const dem::PairParams& ff = e.pair_params(dem::ContactKind::flow_flow);
  const dem::PairParams& fb =
      e.pair_params(p.flat_wall ? dem::ContactKind::flow_wall : dem::ContactKind::flow_base);
  p.E_star = ff.E_star;
  p.G_star = ff.G_star;
  p.flow_flow = pair_of(ff, ff.E_star, ff.G_star);
  p.flow_base = pair_of(fb, fb.E_star, fb.G_star);

  p.dt = r.dt;
  p.skin = r.skin_over_d * m.d;
  // Simulation::fill: n = estimate at phi = 0.6 x 1.05, inserted at phi ~ 0.3 above the base.
  p.n_insert = dem::estimate_particle_count(m, p.L, p.W, p.H, 0.6 * 1.05);
  const double v_mean = std::numbers::pi / 6.0 * m.d * m.d * m.d * (1.0 + m.size_spread * m.size_spread);
  p.insert_z_lo = p.r_max * 1.01;
  p.insert_z_hi = p.insert_z_lo + static_cast<double>(p.n_insert) * v_mean / (0.3 * p.L * p.W);
  p.box_z_lo = p.flat_wall ? 0.0 : -2.0 * p.base_radius - 0.5 * m.d;
  p.box_z_hi = p.insert_z_hi + 2.0 * p.r_max;
  p.settle_chunk_steps = r.sample_every;
  p.settle_min_steps = static_cast<long>(
      std::ceil(std::sqrt(2.0 * (p.insert_z_hi - p.insert_z_lo) / r.gravity) / r.dt));
  p.settle_max_chunks = static_cast<long>(std::ceil(20.0 / (r.dt * r.sample_every)));
  p.settle_ke_per_particle = r.settle_ke_per_particle;
  p.run_steps = std::lround(c.dem.t_max / r.dt);
  p.dump_every = r.sample_every;
  p.seed = c.dem.seed;
  return p;
}

// ---- the data file -------------------------------------------------------------------------

std::string base_data_file(const DeckParameters& p) {
  std::ostringstream o;
  o << "basalt base layer for case '" << p.case_name << "' (" << p.base_x.size()
    << " fixed spheres; atom_style granular/sphere: id type diameter density x y z)\n\n";
  o << p.base_x.size() << " atoms\n2 atom types\n\n";
  o << "0 " << g17(p.L) << " xlo xhi\n0 " << g17(p.W) << " ylo yhi\n" << g17(p.box_z_lo) << " "
    << g17(p.box_z_hi) << " zlo zhi\n\nAtoms\n\n";
  for (std::size_t k = 0; k < p.base_x.size(); ++k)
    o << k + 1 << " 2 " << g17(2.0 * p.base_radius) << " " << g(p.base_density) << " "
      << g17(p.base_x[k]) << " " << g17(p.base_y[k]) << " " << g17(p.base_z[k]) << "\n";
  return o.str();
}

std::string state_data_file(const DeckParameters& p, const std::vector<double>& x,
                            const std::vector<double>& y, const std::vector<double>& z,
                            const std::vector<double>& radius, const std::vector<double>& v,
                            const std::vector<double>& omega) {
  const std::size_t n = x.size(), nb = p.base_x.size();
  double z_top = p.box_z_hi;
  for (std::size_t i = 0; i < n; ++i) z_top = std::max(z_top, z[i] + 2.0 * radius[i]);
  std::ostringstream o;
  o << "basalt state for case '" << p.case_name << "': " << n << " flow (type 1, first) + " << nb
    << " base (type 2) atoms\n\n";
  o << n + nb << " atoms\n2 atom types\n\n";
  o << "0 " << g17(p.L) << " xlo xhi\n0 " << g17(p.W) << " ylo yhi\n" << g17(p.box_z_lo) << " "
    << g17(z_top) << " zlo zhi\n\nAtoms\n\n";
  auto wrap = [](double a, double len) { return a - len * std::floor(a / len); };
  for (std::size_t i = 0; i < n; ++i)
    o << i + 1 << " 1 " << g17(2.0 * radius[i]) << " " << g(p.density) << " " << g17(wrap(x[i], p.L))
      << " " << g17(wrap(y[i], p.W)) << " " << g17(z[i]) << "\n";
  for (std::size_t k = 0; k < nb; ++k)
    o << n + k + 1 << " 2 " << g17(2.0 * p.base_radius) << " " << g(p.base_density) << " "
      << g17(p.base_x[k]) << " " << g17(p.base_y[k]) << " " << g17(p.base_z[k]) << "\n";
  o << "\nVelocities\n\n";
  for (std::size_t i = 0; i < n; ++i)
    o << i + 1 << " " << g17(v[3 * i]) << " " << g17(v[3 * i + 1]) << " " << g17(v[3 * i + 2]) << " "
      << g17(omega[3 * i]) << " " << g17(omega[3 * i + 1]) << " " << g17(omega[3 * i + 2]) << "\n";
  for (std::size_t k = 0; k < nb; ++k) o << n + k + 1 << " 0 0 0 0 0 0\n";
  return o.str();
}

std::string deck_readme(const DeckParameters& p, PeerEngine engine) {
  const bool lig = engine == PeerEngine::liggghts;
  const std::string run = lig ? "liggghts -in in.basalt" : "lmp -in in.basalt";
  std::ostringstream o;
  o << "# " << (lig ? "LIGGGHTS" : "LAMMPS") << " deck for basalt case '" << p.case_name << "'\n\n";
  o << "Written by `basalt export` (" << code_version() << ") from `" << p.case_source << "`.\n\n";
  o << "Run (serial or MPI, from this directory):\n\n```\n" << run << "\nmpirun -np 4 " << run
    << "\n```\n\nShort test run: `" << run << " -var run_steps 300 -var settle_max_chunks 1 "
    << "-var settle_min 100 -var dump_every 100`.\n\n";
  o << "Read the dumps back (drop the first part of the run, before steady flow):\n\n```\n"
    << "basalt import atoms.dump --flow-types 1 --base-types 2 --theta " << g(p.theta_deg)
    << " --R-a " << g(p.R_a) << " --name " << p.case_name << "-" << to_string(engine)
    << " --first-step STEP --out profiles\n```\n\n";
  o << "## What maps to what\n\n| basalt | deck |\n|---|---|\n";
  o << "| box L x W (after the lattice fit) = " << g(p.L) << " x " << g(p.W)
    << " m, periodic x y | `boundary p p fm`, box 0..L, 0..W |\n";
  if (p.flat_wall)
    o << "| flat frictional wall z = 0, mu_pw = " << g(p.flow_base.mu) << ", e_n = "
      << g(p.flow_base.restitution) << " | `fix wall ... zplane 0.0`, wall material type 2 |\n";
  else
    o << "| " << p.base_x.size() << " fixed base spheres, d_b = " << g(2 * p.base_radius)
      << " m, centres at z = " << g(-p.base_radius) << " m (exact coordinates) | `base.data`, "
      << "type 2, not integrated, 2-2 pairs excluded |\n";
  if (p.floor)
    o << "| floor under the base spheres, z = " << g(p.floor_z)
      << " m, of the base material | `fix floor ... zplane`, wall material type 2 |\n";
  o << "| base particles are infinite masses (m* = m_flow) | base density x 1e9 ("
    << g(p.base_density) << " kg/m^3) |\n";
  o << "| E = " << g(p.youngs_modulus) << " Pa, nu = " << g(p.poisson_ratio)
    << "; E* = " << g(p.E_star) << " Pa, G* = " << g(p.G_star) << " Pa | "
    << (lig ? "`youngsModulus`, `poissonsRatio`" : "`hertz/material E e nu`, `mindlin NULL`")
    << " |\n";
  auto pair_row = [&](const char* name, const DeckPair& q) {
    o << "| " << name << ": e_n = " << g(q.restitution) << ", c_n = " << g(q.c_n) << ", c_t = "
      << g(q.c_t) << ", mu = " << g(q.mu) << " | ";
    if (lig)
      o << "coefficientRestitution " << g(q.liggghts_restitution) << " (closed form gives c_n), "
        << "coefficientFriction " << g(q.mu) << " |\n";
    else
      o << "tsuji e " << g(q.lammps_tsuji_restitution) << " (alpha = c_n sqrt(3/2)), x_gamma,t "
        << g(q.lammps_tangential_damping) << ", mu " << g(q.mu) << " |\n";
  };
  pair_row("flow-flow (1-1)", p.flow_flow);
  pair_row(p.flat_wall ? "flow-wall (1-2)" : "flow-base (1-2)", p.flow_base);
  o << "| gravity (g sin theta, 0, -g cos theta) = (" << g(p.gravity[0]) << ", 0, "
    << g(p.gravity[2]) << ") m/s^2 | `fix gravity ... vector` after the settle |\n";
  o << "| dt = " << g(p.dt) << " s, Verlet skin " << g(p.skin) << " m | `timestep`, `neighbor` |\n";
  o << "| fill: " << p.n_insert << " particles, d uniform in [" << g(2 * p.r_min) << ", "
    << g(2 * p.r_max) << "] m, z in [" << g(p.insert_z_lo) << ", " << g(p.insert_z_hi) << "] m | "
    << (lig ? "`insert/pack` with `radius uniform number`"
            : "`fix pour` with `diam range d_min d_max` (batches at volume fraction 0.3)")
    << " |\n";
  o << "| settle (theta = 0) until KE/N < " << g(p.settle_ke_per_particle)
    << " J, then delete centres above H = " << g(p.H) << " m, tilt | loop `settle`, "
    << "`delete_atoms region above` |\n";
  o << "| sample_interval, t_max | `dump_every` = " << p.dump_every << ", `run_steps` = "
    << p.run_steps << " |\n\n";
  o << "## Differences that remain\n\n";
  o << "- The particles are inserted by the peer's own random generator: same count, size "
       "distribution and insertion column, not the same positions.\n";
  o << "- basalt's normal damping prefactor is calibrated for the clipped model (docs/dem-contact-laws.md); the "
       "deck reproduces that prefactor exactly, and clipping.";
  if (lig)
    o << " LIGGGHTS uses the same beta for the tangential damping, so its tangential damping "
         "prefactor is c_n instead of basalt's c_t (" << g(p.flow_flow.c_n) << " vs "
      << g(p.flow_flow.c_t) << " flow-flow).\n";
  else
    o << " Tangential damping is matched through x_gamma,t.\n";
  o << "- The Coulomb limit is applied differently (docs/dem-peers.md, \"Contact law against LIGGGHTS "
       "and LAMMPS\"). basalt caps spring + damping at mu F_n and, when sliding, sets the "
       "spring to carry that force alone.";
  if (lig)
    o << " LIGGGHTS tests the spring alone and adds the damping only while sticking, so |F_t| "
         "exceeds mu F_n early in oblique impacts (1.2-5 x in the stick-slip range, in the "
         "first steps of grazing impacts up to 22 x); when sliding the spring is rescaled along "
         "itself, without damping. No deck setting changes this.\n";
  else
    o << " LAMMPS caps spring + damping at mu F_n and sets the spring to the limit minus the "
         "damping force.\n";
  o << "- Steady state is not detected in the deck; choose `--first-step` for `basalt import` "
       "from the kinetic energy in the log.\n";
  if (lig)
    o << "- contacts.dump columns are `c_pc[k]` (1 id1, 2 id2, 3 periodic flag, 4-6 force on id1 "
         "from id2): name them by position:\n\n"
         "  ```\n  basalt import atoms.dump --contacts contacts.dump --contact-columns '#1,#2,#4,#5,#6' "
         "--flow-types 1 --base-types 2 --out profiles\n  ```\n\n  (`ContactColumns{\"#1\", "
         "\"#2\", \"#4\", \"#5\", \"#6\"}` from C++).\n";
  else
    o << "- contacts.dump holds id1 id2 (cols 2 3), |r| (4), the normal force magnitude Fn (5), the "
         "tangential force on id1 (6-8) and x1 - x2 (9-11): the force on id1 is "
         "Fn (x1-x2)/|r| + Ft. LAMMPS 2021 cannot write that sum itself; convert before "
         "`basalt import --contacts`:\n\n  ```\n  ./contacts_to_basalt.py contacts.dump "
         "contacts_basalt.dump\n  ```\n";
  return o.str();
}

ExportResult export_deck(const Case& c, PeerEngine engine, const fs::path& out_dir) {
  if (c.base.second_from_over_d > 0)
    throw std::invalid_argument(c.source + ": base.stretch: a base of two lattice stretches is not exported "
                                "(the decks build one lattice); export a case with one base");
  ExportResult r;
  r.parameters = deck_parameters(c);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw std::runtime_error("cannot create " + out_dir.string() + ": " + ec.message());
  auto write = [](const fs::path& f, const std::string& text) {
    std::ofstream out(f);
    out << text;
    out.close();
    if (!out) throw std::runtime_error("cannot write " + f.string());
  };
  r.script = out_dir / "in.basalt";
  write(r.script, deck_script(r.parameters, engine));
  if (!r.parameters.flat_wall) {
    r.data = out_dir / "base.data";
    write(r.data, base_data_file(r.parameters));
  }
  r.readme = out_dir / "README.md";
  write(r.readme, deck_readme(r.parameters, engine));
  if (engine == PeerEngine::lammps) {
    // LAMMPS 2021 cannot combine per-contact vectors in a dump: this converts the deck's
    // contacts.dump into the columns `basalt import --contacts` reads.
    std::string looked;
    const fs::path converter = find_script("contacts_to_basalt.py", &looked);
    if (converter.empty())
      throw std::runtime_error("basalt export: contacts_to_basalt.py not found (looked for " + looked +
                               "; BASALT_SCRIPT_DIR sets the folder)");
    fs::copy_file(converter, out_dir / "contacts_to_basalt.py", fs::copy_options::overwrite_existing);
    fs::permissions(out_dir / "contacts_to_basalt.py", fs::perms::owner_exec | fs::perms::group_exec |
                    fs::perms::others_exec, fs::perm_options::add, ec);
  }
  r.run_command = engine == PeerEngine::liggghts ? "liggghts -in in.basalt" : "lmp -in in.basalt";
  r.import_command = fmt::format(
      "basalt import atoms.dump --flow-types 1 --base-types 2 --theta {} --R-a {} --out profiles",
      g(r.parameters.theta_deg), g(r.parameters.R_a));
  return r;
}

int export_command(const Case& c, PeerEngine engine, const fs::path& out_dir) {
  const ExportResult r = export_deck(c, engine, out_dir);
  const DeckParameters& p = r.parameters;
  std::cout << "basalt export: " << to_string(engine) << " deck for case '" << p.case_name
            << "' in " << out_dir.string() << "\n"
            << "  box " << g(p.L) << " x " << g(p.W) << " m, " << p.base_x.size()
            << " base particles" << (p.flat_wall ? " (flat wall)" : "") << ", " << p.n_insert
            << " flow particles inserted, theta = " << g(p.theta_deg) << " deg\n"
            << "  run:    cd " << out_dir.string() << " && " << r.run_command << "\n"
            << "  import: " << r.import_command << "\n";
  return 0;
}

}  // namespace basalt::coupling
