// The input scripts of the exported peer decks (`basalt export`, docs/user-guide.md): the same
// scene, contact laws and protocol as basalt's DEM, written in LIGGGHTS' and in LAMMPS' commands.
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
using deck_format::kPrimes;
using deck_format::kSizeClasses;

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

}  // namespace

std::string deck_script(const DeckParameters& p, PeerEngine engine, const DeckVariant& v) {
  return engine == PeerEngine::liggghts ? liggghts_script(p, v) : lammps_script(p, v);
}

}  // namespace basalt::coupling
