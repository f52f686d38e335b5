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

namespace basalt::coupling {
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

// %.17g: the base centres must be bit-identical to basalt's after parsing.
std::string g17(double v) { return fmt::format("{:.17g}", v); }
std::string g(double v) { return fmt::format("{:.10g}", v); }

// LIGGGHTS wants prime seeds > 10000 for its templates and insertions.
constexpr int kSizeClasses = 11;
constexpr long kPrimes[] = {15485863,  15485867,  32452843,  32452867,  49979687,  49979693,
                            67867967,  67867979,  86028121,  86028157,  104395301, 104395303};
long prime_seed(std::uint64_t seed) {
  auto is_prime = [](long n) {
    if (n < 2) return false;
    for (long k = 2; k * k <= n; ++k)
      if (n % k == 0) return false;
    return true;
  };
  long n = 100000 + 1000 * static_cast<long>(seed % 100000);
  while (!is_prime(n)) ++n;
  return n;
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

// ---- the input scripts ---------------------------------------------------------------------

namespace {

// Variables that a user (or a test) can override with -var NAME VALUE.
void common_variables(std::ostringstream& o, const DeckParameters& p) {
  o << "# ---- run control (override on the command line: -var NAME VALUE)\n";
  o << "variable run_steps index " << p.run_steps << "          # flowing phase (dem.t_max / dt)\n";
  o << "variable dump_every index " << p.dump_every << "         # dem.sample_interval / dt\n";
  o << "variable settle_chunk index " << p.settle_chunk_steps << "       # steps between settle tests\n";
  o << "variable settle_min index " << p.settle_min_steps << "        # free fall of the insertion column\n";
  o << "variable settle_max_chunks index " << p.settle_max_chunks << "  # 20 s of settling at most\n";
  o << "variable settle_ke index " << g(p.settle_ke_per_particle) << "      # J per particle: settled\n";
  o << "variable seed index " << prime_seed(p.seed) << "            # a prime > 10000 (LIGGGHTS)\n\n";
}

void settle_loop(std::ostringstream& o, const DeckParameters& p, bool define_gravity) {
  o << "# ---- settle with gravity normal to the base (basalt: KE/N < settle_ke after free fall)\n";
  if (define_gravity) o << "fix grav flow gravity " << g(p.g) << " vector 0.0 0.0 -1.0\n";
  o << "compute ket flow ke\n";
  o << "compute ker flow erotate/sphere\n";
  o << "variable ke_pp equal (c_ket+c_ker)/(count(flow)+1e-30)\n";
  o << "thermo_style custom step atoms c_ket c_ker v_ke_pp\n";
  o << "thermo 1000\n";
  o << "thermo_modify lost ignore norm no\n";
  o << "run ${settle_min}\n";
  o << "variable k loop ${settle_max_chunks}\n";
  o << "label settle\n";
  o << "run ${settle_chunk}\n";
  o << "if \"${ke_pp} < ${settle_ke}\" then \"jump SELF settled\"\n";
  o << "next k\n";
  o << "jump SELF settle\n";
  o << "label settled\n";
  o << "print \"basalt-deck: settled, KE per particle ${ke_pp} J\"\n";
  if (!define_gravity) o << "unfix ins\n";
  o << "\n";
  o << "# ---- cut at H (centres above H), tilt gravity to theta\n";
  o << "region above block INF INF INF INF " << g17(p.H) << " INF units box\n";
  o << "delete_atoms region above\n";
  o << "unfix grav\n";
  o << "fix grav flow gravity " << g(p.g) << " vector " << g17(p.gravity[0] / p.g) << " 0.0 "
    << g17(p.gravity[2] / p.g) << "\n";
  o << "reset_timestep 0\n\n";
}

void dumps_header(std::ostringstream& o) {
  o << "# ---- dumps read by `basalt import` (particles: id type x y z vx vy vz radius mass)\n";
  o << "dump atoms all custom ${dump_every} atoms.dump id type x y z vx vy vz radius mass\n";
  o << "dump_modify atoms sort id\n";
}

std::string header(const DeckParameters& p, PeerEngine e) {
  std::ostringstream o;
  o << "# " << (e == PeerEngine::liggghts ? "LIGGGHTS 3.8" : "LAMMPS (GRANULAR, 29Sep2021+)")
    << " deck written by `basalt export` (" << code_version() << ")\n";
  o << "# case '" << p.case_name << "' from " << p.case_source << "; SI units. See README.md for\n";
  o << "# the mapping of every parameter onto basalt's DEM and what differs.\n";
  o << "# base: " << p.base_report << "\n";
  o << "# box L x W = " << g(p.L) << " x " << g(p.W) << " m; H = " << g(p.H)
    << " m; theta = " << g(p.theta_deg) << " deg; dt = " << g(p.dt) << " s\n";
  o << "# fill: " << p.n_insert << " particles, diameters uniform in [" << g(2 * p.r_min) << ", "
    << g(2 * p.r_max) << "] m, inserted in z in [" << g(p.insert_z_lo) << ", " << g(p.insert_z_hi)
    << "] m\n\n";
  return o.str();
}

// The scene: box and base (from base.data, or the state file of a benchmark deck).
void scene_block(std::ostringstream& o, const DeckParameters& p, const DeckVariant& v) {
  if (!v.state_data.empty()) {
    o << "read_data " << v.state_data << "   # basalt state: flow type 1 (with velocities), base type 2\n";
  } else if (p.flat_wall) {
    o << "region box block 0 " << g17(p.L) << " 0 " << g17(p.W) << " " << g17(p.box_z_lo) << " "
      << g17(p.box_z_hi) << " units box\n";
    o << "create_box 2 box\n";
  } else {
    o << "read_data base.data   # the base layer basalt builds, type 2, never integrated\n";
  }
  o << "neighbor " << g(p.skin) << " bin\n";
  o << "neigh_modify delay 0" << (p.flat_wall ? "" : " exclude type 2 2") << "\n\n";
}

// Benchmark / continuation: gravity tilted at once, warm-up, timed run.
void state_run_block(std::ostringstream& o, const DeckParameters& p, const DeckVariant& v) {
  o << "fix grav flow gravity " << g(p.g) << " vector " << g17(p.gravity[0] / p.g) << " 0.0 "
    << g17(p.gravity[2] / p.g) << "\n";
  o << "fix integr flow nve/sphere\n";
  o << "compute ket flow ke\n";
  o << "thermo_style custom step atoms c_ket cpu\nthermo 1000\nthermo_modify lost ignore norm no\n";
  if (v.dumps) dumps_header(o);
  o << "run " << v.warmup_steps << "   # warm-up (neighbour lists, caches), not timed\n";
  o << "run ${run_steps}\n";
  o << "print \"basalt-deck: done\"\n";
}

std::string liggghts_script(const DeckParameters& p, const DeckVariant& v) {
  std::ostringstream o;
  o << header(p, PeerEngine::liggghts);
  common_variables(o, p);
  o << "atom_style granular\natom_modify map array\nboundary p p fm\nnewton off\n";
  o << "communicate single vel yes\nunits si\nprocessors * * 1\n\n";
  scene_block(o, p, v);
  o << "# ---- contact law: Hertz + Mindlin history + Coulomb; type 1 flow, type 2 base/wall\n";
  o << "# coefficientRestitution holds the e whose closed-form damping equals basalt's c_n\n";
  o << "# (target e_n: flow-flow " << g(p.flow_flow.restitution) << ", flow-base "
    << g(p.flow_base.restitution) << "); limitForce on = no attractive normal force, as basalt.\n";
  o << "fix m1 all property/global youngsModulus peratomtype " << g(p.youngs_modulus) << " "
    << g(p.youngs_modulus) << "\n";
  o << "fix m2 all property/global poissonsRatio peratomtype " << g(p.poisson_ratio) << " "
    << g(p.poisson_ratio) << "\n";
  const double e11 = p.flow_flow.liggghts_restitution, e12 = p.flow_base.liggghts_restitution;
  // The 2-2 entries never act (base pairs are excluded; the wall is not an atom): keep e12.
  o << "fix m3 all property/global coefficientRestitution peratomtypepair 2 " << g17(e11) << " "
    << g17(e12) << " " << g17(e12) << " " << g17(e12) << "\n";
  o << "fix m4 all property/global coefficientFriction peratomtypepair 2 " << g(p.flow_flow.mu)
    << " " << g(p.flow_base.mu) << " " << g(p.flow_base.mu) << " " << g(p.flow_base.mu) << "\n";
  o << "pair_style gran model hertz tangential history limitForce on\n";
  o << "pair_coeff * *\n";
  o << "timestep " << g(p.dt) << "\n\n";
  o << "group flow type 1\n";
  if (!p.flat_wall) o << "group base type 2\n";
  if (p.flat_wall)
    // LIGGGHTS 3.8 reads a wall's model settings after the primitive ("limitForce on" before
    // "primitive" is refused: "Unknown argument or wrong keyword order").
    o << "fix wall flow wall/gran model hertz tangential history primitive type 2 zplane 0.0 "
         "limitForce on\n";
  if (p.floor)  // the plate under a random base: the base spheres' material (type 2)
    o << "fix floor flow wall/gran model hertz tangential history primitive type 2 zplane "
      << g17(p.floor_z) << " limitForce on\n";
  if (!v.state_data.empty()) {
    o << "\n";
    state_run_block(o, p, v);
    return o.str();
  }
  o << "\n# ---- fill: insert the estimated number at phi ~ 0.3 without overlap. LIGGGHTS 3.8 has\n";
  o << "# no uniform radius distribution: " << kSizeClasses << " equal-number size classes at the bin\n";
  o << "# centres of [r_min, r_max] (weights are mass fractions, hence proportional to r^3).\n";
  {
    double wsum = 0;
    std::vector<double> rk(kSizeClasses), wk(kSizeClasses);
    for (int k = 0; k < kSizeClasses; ++k) {
      rk[k] = p.r_min + (p.r_max - p.r_min) * (k + 0.5) / kSizeClasses;
      wk[k] = rk[k] * rk[k] * rk[k];
      wsum += wk[k];
    }
    for (int k = 0; k < kSizeClasses; ++k)
      o << "fix pts" << k << " flow particletemplate/sphere " << kPrimes[k]
        << " atom_type 1 density constant " << g(p.density) << " radius constant " << g17(rk[k])
        << "\n";
    o << "fix pdd flow particledistribution/discrete " << kPrimes[kSizeClasses] << " "
      << kSizeClasses;
    for (int k = 0; k < kSizeClasses; ++k) o << " pts" << k << " " << g17(wk[k] / wsum);
    o << "\n";
  }
  o << "region ins block 0 " << g17(p.L) << " 0 " << g17(p.W) << " " << g17(p.insert_z_lo - p.r_max)
    << " " << g17(p.insert_z_hi + p.r_max) << " units box\n";
  o << "fix ins flow insert/pack seed ${seed} distributiontemplate pdd maxattempt 500 "
       "insert_every once overlapcheck yes all_in yes particles_in_region "
    << p.n_insert << " region ins ntry_mc 10000\n";
  o << "fix integr flow nve/sphere\n";
  o << "run 1\n";
  o << "unfix ins\n\n";
  settle_loop(o, p, true);
  if (v.dumps) {
    dumps_header(o);
    o << "# contacts (dump local; columns by position: 1 id1, 2 id2, 3 periodic flag, 4-6 force\n";
    o << "# on id1 from id2; see README.md for the `basalt import` column mapping)\n";
    o << "compute pc all pair/gran/local id force\n";
    o << "dump contacts all local ${dump_every} contacts.dump c_pc[1] c_pc[2] c_pc[3] c_pc[4] "
         "c_pc[5] c_pc[6]\n";
  }
  o << "thermo_style custom step atoms c_ket c_ker cpu\n";
  o << "run ${run_steps}\n";
  o << "print \"basalt-deck: done\"\n";
  return o.str();
}

std::string lammps_pair_coeff(const DeckParameters& p, const DeckPair& q) {
  return fmt::format(
      "hertz/material {} {} {} tangential mindlin NULL {} {} damping tsuji limit_damping",
      g(p.youngs_modulus), g17(q.lammps_tsuji_restitution), g(p.poisson_ratio),
      g17(q.lammps_tangential_damping), g(q.mu));
}

std::string lammps_script(const DeckParameters& p, const DeckVariant& v) {
  std::ostringstream o;
  o << header(p, PeerEngine::lammps);
  common_variables(o, p);
  // (no `atom_modify map array`: with fix pour it crashes LAMMPS 29Sep2021 in Comm::exchange)
  o << "atom_style sphere\nboundary p p fm\nnewton off\n";
  o << "comm_modify vel yes\nunits si\nprocessors * * 1\n\n";
  scene_block(o, p, v);
  o << "# ---- contact law: Hertz (E, nu) + Mindlin history + Coulomb; type 1 flow, 2 base.\n";
  o << "# 'damping tsuji' with the e whose polynomial alpha gives basalt's c_n (target e_n:\n";
  o << "# flow-flow " << g(p.flow_flow.restitution) << ", flow-base " << g(p.flow_base.restitution)
    << "); tangential damping multiplier from basalt's c_t; limit_damping = no attraction.\n";
  o << "pair_style granular\n";
  o << "pair_coeff 1 1 " << lammps_pair_coeff(p, p.flow_flow) << "\n";
  o << "pair_coeff 1 2 " << lammps_pair_coeff(p, p.flow_base) << "\n";
  o << "pair_coeff 2 2 " << lammps_pair_coeff(p, p.flow_base) << "\n";
  o << "timestep " << g(p.dt) << "\n\n";
  o << "group flow type 1\n";
  if (p.flat_wall)
    o << "fix wall flow wall/gran granular " << lammps_pair_coeff(p, p.flow_base)
      << " zplane 0.0 NULL\n";
  if (p.floor)
    o << "fix floor flow wall/gran granular " << lammps_pair_coeff(p, p.flow_base) << " zplane "
      << g17(p.floor_z) << " NULL\n";
  if (!v.state_data.empty()) {
    o << "\n";
    state_run_block(o, p, v);
    return o.str();
  }
  o << "\n# ---- fill: fix pour inserts the estimated number without overlap, d uniform in\n";
  o << "# [d_min, d_max], at volume fraction 0.3 in the insertion column (batches until all are in)\n";
  o << "fix grav flow gravity " << g(p.g) << " vector 0.0 0.0 -1.0\n";
  o << "region ins block 0 " << g17(p.L) << " 0 " << g17(p.W) << " " << g17(p.insert_z_lo) << " "
    << g17(p.insert_z_hi) << " units box\n";
  o << "fix ins flow pour " << p.n_insert << " 1 ${seed} region ins diam range " << g17(2.0 * p.r_min)
    << " " << g17(2.0 * p.r_max) << " dens " << g(p.density) << " " << g(p.density)
    << " vol 0.3 200\n";
  o << "fix integr flow nve/sphere\n\n";
  settle_loop(o, p, false);
  if (v.dumps) {
    dumps_header(o);
    o << "# contacts (dump local): ids, normal force magnitude, tangential force on id1 and the\n";
    o << "# branch x1 - x2; the force on id1 is Fn (x1-x2)/|x1-x2| + Ft (README.md).\n";
    o << "compute pid all property/local patom1 patom2\n";
    o << "compute pf all pair/local dist force p1 p2 p3 p10 p11 p12\n";
    o << "dump contacts all local ${dump_every} contacts.dump index c_pid[1] c_pid[2] c_pf[1] "
         "c_pf[2] c_pf[3] c_pf[4] c_pf[5] c_pf[6] c_pf[7] c_pf[8]\n";
  }
  o << "thermo_style custom step atoms c_ket c_ker cpu\n";
  o << "run ${run_steps}\n";
  o << "print \"basalt-deck: done\"\n";
  return o.str();
}

// LAMMPS 2021 cannot combine per-contact vectors in a dump: this converts its contacts.dump
// (index id1 id2 dist Fn Ft_x Ft_y Ft_z dx dy dz) into the columns `basalt import` reads.
const char* kLammpsContactConverter = R"PY(#!/usr/bin/python3
"""contacts_to_basalt.py IN OUT: LAMMPS contacts.dump of this deck -> `basalt import --contacts`.

In: ENTRIES index c_pid[1] c_pid[2] c_pf[1..8] = index, id1, id2, |x1-x2|, Fn (normal force
magnitude, > 0 repulsive), Ft on id1 (3), x1 - x2 (3). Out: ENTRIES id1 id2 fx fy fz with the
force on id1 from id2, F = Fn (x1-x2)/|x1-x2| + Ft; neighbour pairs without contact (F = 0)
are dropped.
"""
import math
import sys


def main(src, dst):
    with open(src) as f, open(dst, "w") as out:
        lines = f.read().splitlines()
        i = 0
        while i < len(lines):
            if lines[i].startswith("ITEM: TIMESTEP"):
                step = lines[i + 1]
                n = int(lines[i + 3])
                box = lines[i + 4:i + 8]
                rows = []
                for line in lines[i + 9:i + 9 + n]:
                    v = line.split()
                    fn, ft = float(v[4]), [float(x) for x in v[5:8]]
                    d = [float(x) for x in v[8:11]]
                    r = math.sqrt(sum(x * x for x in d))
                    if r == 0 or (fn == 0 and not any(ft)):
                        continue
                    f_ = [fn * d[k] / r + ft[k] for k in range(3)]
                    rows.append(f"{v[1]} {v[2]} {f_[0]:.9g} {f_[1]:.9g} {f_[2]:.9g}")
                out.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{len(rows)}\n")
                out.write("\n".join(box) + "\nITEM: ENTRIES id1 id2 fx fy fz\n")
                if rows:
                    out.write("\n".join(rows) + "\n")
                i += 9 + n
            else:
                i += 1


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
)PY";

}  // namespace

std::string deck_script(const DeckParameters& p, PeerEngine engine, const DeckVariant& v) {
  return engine == PeerEngine::liggghts ? liggghts_script(p, v) : lammps_script(p, v);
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
  o << "- basalt's normal damping prefactor is calibrated for the clipped model (docs/dem.md); the "
       "deck reproduces that prefactor exactly, and clipping.";
  if (lig)
    o << " LIGGGHTS uses the same beta for the tangential damping, so its tangential damping "
         "prefactor is c_n instead of basalt's c_t (" << g(p.flow_flow.c_n) << " vs "
      << g(p.flow_flow.c_t) << " flow-flow).\n";
  else
    o << " Tangential damping is matched through x_gamma,t.\n";
  o << "- The Coulomb limit is applied differently (docs/dem.md, \"Contact law against LIGGGHTS "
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
    write(out_dir / "contacts_to_basalt.py", kLammpsContactConverter);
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
