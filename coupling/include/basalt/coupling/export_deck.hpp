// `basalt export`: an input deck for LIGGGHTS 3.8 or LAMMPS (GRANULAR package) that builds the
// same chute scene as a case file, so that a scene too large for one machine can be run with an
// MPI engine and its dumps read back with `basalt import`.
//
// API
// ---
//   DeckParameters deck_parameters(const Case&);
//       Everything the deck needs, taken from the DEM basalt itself would build for the case:
//       the fitted box, the exact base particle centres (dem::Simulation's base layer), the
//       per-pair contact parameters (dem::Engine::pair_params) and the fill protocol's numbers.
//   std::string deck_script(const DeckParameters&, PeerEngine);
//   std::string base_data_file(const DeckParameters&);      // read_data file, base atoms only
//   std::string deck_readme(const DeckParameters&, PeerEngine);
//   ExportResult export_deck(const Case&, PeerEngine, const std::filesystem::path& out_dir);
//       Writes out_dir/in.basalt, out_dir/base.data (lattice and random bases), out_dir/README.md.
//   int export_command(const Case&, PeerEngine, const std::filesystem::path& out_dir);
//       export_deck + a one-paragraph summary on stdout; returns 0.
// Mapping of every parameter and the things that differ: docs in the written README.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "basalt/coupling/case.hpp"
#include "basalt/dem/params.hpp"

namespace basalt::coupling {

enum class PeerEngine { liggghts, lammps };
std::string_view to_string(PeerEngine);
// "liggghts" or "lammps"; throws std::invalid_argument for anything else.
PeerEngine parse_peer_engine(std::string_view);

// Contact parameters of one pair type (1-1 flow-flow, 1-2 flow-base: base particles or the flat
// wall), as basalt's engine uses them and as the peer is told.
struct DeckPair {
  double restitution = 0;    // target e_n of the case
  double c_n = 0;            // basalt's normal damping prefactor: gamma_n = c_n sqrt(2 E* a m*)
  double c_t = 0;            // basalt's tangential damping prefactor: gamma_t = c_t sqrt(8 G* a m*)
  double mu = 0;             // Coulomb friction
  // LIGGGHTS hertz: gamma_n = 2 sqrt(5/6) |beta(e)| sqrt(S_n m*); the e that gives basalt's c_n.
  double liggghts_restitution = 0;
  // LAMMPS 2021 damping tsuji: eta_n = alpha(e) sqrt((4/3) E* a m*), alpha the Tsuji polynomial;
  // the e that gives alpha = c_n sqrt(3/2), and the tangential multiplier x_gamma,t.
  double lammps_tsuji_restitution = 0;
  double lammps_tangential_damping = 0;  // eta_t / eta_n = (c_t/c_n) sqrt(4 G*/E*)
};

struct DeckParameters {
  std::string case_name, case_source;
  BaseKind base_kind = BaseKind::flat;
  // material
  double d = 0, size_spread = 0, density = 0, youngs_modulus = 0, poisson_ratio = 0;
  double r_min = 0, r_max = 0;  // radius range d(1 -+ s)/2
  // scene
  double L = 0, W = 0;          // box after the lattice fit [m]
  double H = 0;                 // fill thickness [m]
  double theta_deg = 0, g = 9.81;
  double gravity[3] = {0, 0, 0};  // (g sin theta, 0, -g cos theta)
  // base
  std::vector<double> base_x, base_y, base_z;
  double base_radius = 0;
  double base_density = 0;      // huge: base particles act as infinite masses (as in basalt)
  bool flat_wall = false;
  bool floor = false;           // a plane under the base spheres (random bases), at floor_z
  double floor_z = 0;
  double R_a = 0;               // measured (Delaunay) for particle bases, 0 for flat
  std::string base_report;
  // contacts
  DeckPair flow_flow, flow_base;
  double E_star = 0, G_star = 0;
  // numerics and protocol
  double dt = 0;
  double skin = 0;              // Verlet skin [m]
  std::size_t n_insert = 0;     // particles inserted by the fill (basalt's estimate)
  double insert_z_lo = 0, insert_z_hi = 0;
  double box_z_lo = 0, box_z_hi = 0;
  long settle_chunk_steps = 0;  // steps between settle tests (basalt: sample_every)
  long settle_min_steps = 0;    // free-fall time of the insertion column
  long settle_max_chunks = 0;   // 20 s of settling at most
  double settle_ke_per_particle = 0;  // J
  long run_steps = 0;           // flowing phase: t_max / dt
  long dump_every = 0;          // sample_interval / dt
  std::uint64_t seed = 1;
  double tilt_time = 0;
};

// The DEM specs `basalt run` builds from a case (threads = 1; set RunSpec::threads after).
struct DemSpecs {
  dem::Material material;
  dem::BaseSpec base;
  dem::FlowSpec flow;
  dem::RunSpec run;
};
DemSpecs dem_specs(const Case& c);

DeckParameters deck_parameters(const Case& c);

// What the script does. Default: the full protocol (fill, settle, cut, tilt, run with dumps).
// state_data non-empty: a benchmark/continuation deck that reads every atom (flow type 1 with
// velocities, base type 2) from that data file instead, tilts gravity at once, runs
// `warmup_steps` then ${run_steps} (dumps only when `dumps`).
struct DeckVariant {
  std::string state_data;
  bool dumps = true;
  long warmup_steps = 50;
};
std::string deck_script(const DeckParameters& p, PeerEngine engine, const DeckVariant& v = {});
// A read_data file with the flow particles of a running basalt state (type 1, with velocities
// and angular velocities) and the base (type 2), for a DeckVariant::state_data deck.
std::string state_data_file(const DeckParameters& p, const std::vector<double>& x,
                            const std::vector<double>& y, const std::vector<double>& z,
                            const std::vector<double>& radius, const std::vector<double>& v,
                            const std::vector<double>& omega);
std::string base_data_file(const DeckParameters& p);
std::string deck_readme(const DeckParameters& p, PeerEngine engine);

struct ExportResult {
  std::filesystem::path script, data, readme;  // data empty for a flat base
  std::string run_command;                     // e.g. "liggghts -in in.basalt"
  std::string import_command;                  // the `basalt import` line for its dumps
  DeckParameters parameters;
};
ExportResult export_deck(const Case& c, PeerEngine engine, const std::filesystem::path& out_dir);
int export_command(const Case& c, PeerEngine engine, const std::filesystem::path& out_dir);

// Inverses used for the mapping (exposed for tests).
double liggghts_equivalent_restitution(double c_n);  // closed form c = -2 sqrt(5/6) beta(e)
double tsuji_alpha(double e);                        // LAMMPS damping tsuji polynomial
double tsuji_restitution_for_alpha(double alpha);    // its inverse on (0, 1]

}  // namespace basalt::coupling
