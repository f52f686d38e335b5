#pragma once
// The time-stepping core: particle state (structure of arrays), neighbour lists, contact force
// loop, velocity Verlet, energy ledger and checkpoints. Protocols (fill, steady state, h_stop)
// live in simulation.hpp on top of this.
#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "basalt/dem/base.hpp"
#include "basalt/dem/contact_law.hpp"
#include "basalt/dem/force_buffers.hpp"
#include "basalt/dem/params.hpp"
#include "basalt/dem/simd.hpp"

namespace basalt::dem {

/// A run that went wrong (NaN, overlap beyond the bound, lost particles). The message is the
/// diagnosis; checkpoint() names the file written just before throwing (empty if none).
class SimulationError : public std::runtime_error {
 public:
  SimulationError(const std::string& what, std::string checkpoint)
      : std::runtime_error(what), checkpoint_(std::move(checkpoint)) {}
  const std::string& checkpoint() const { return checkpoint_; }

 private:
  std::string checkpoint_;
};

/// Thrown by Engine::step when SIGINT/SIGTERM was received (after writing the checkpoint).
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ContactKind : std::uint8_t { flow_flow = 0, flow_base = 1, flow_wall = 2 };

/// One contact as handed to observers on sampling steps. f is the force on flow particle i;
/// branch_i is the vector from i's centre to the contact point, branch_j from j's centre
/// (flow or base particle; zero for the flat wall). The centre-to-centre vector is
/// branch_i - branch_j.
struct ContactRecord {
  std::uint32_t i = 0, j = 0;  ///< particle index of i; j: flow index, base index or 0 (wall)
  ContactKind kind = ContactKind::flow_flow;
  double f[3] = {0, 0, 0};
  double branch_i[3] = {0, 0, 0};
  double branch_j[3] = {0, 0, 0};
};

/// Work and dissipation accumulated since the start (J). "base" channels include the flat wall.
struct EnergyLedger {
  double gravity_work = 0;
  double normal_damping_ff = 0, tangential_damping_ff = 0, sliding_ff = 0;
  double normal_damping_fb = 0, tangential_damping_fb = 0, sliding_fb = 0;
  double base_work_on_flow = 0;  ///< work of base (and wall) contact forces on flow particles
  /// Energy put into tangential springs by the change of k_t with overlap (see
  /// TangentialEnergy::stiffness); balance: W_g + this = dKE + dU + dissipation.
  double tangential_stiffness_work = 0;
  double dissipation_ff() const { return normal_damping_ff + tangential_damping_ff + sliding_ff; }
  double dissipation_fb() const { return normal_damping_fb + tangential_damping_fb + sliding_fb; }
  double dissipation() const { return dissipation_ff() + dissipation_fb(); }
};

struct ElasticEnergy {
  double normal = 0, tangential = 0;
  double total() const { return normal + tangential; }
};

/// Wall-clock bookkeeping of the force/integration loop.
struct PerformanceCounters {
  std::uint64_t steps = 0, particle_steps = 0, rebuilds = 0, sorts = 0;
  double wall_time_s = 0;
  /// Largest normal approach speed seen in any contact [m/s]: compare with
  /// RunSpec::max_impact_speed, the assumption of the time-step check.
  double max_approach_speed = 0;
  std::size_t cells = 0;  ///< cells of the last neighbour grid (bounded by ~2N, open top)
  /// Where a step's wall time goes (docs/performance.md, "Against the targets"), summed over
  /// the steps: the first half kick and drift, the list rebuilds, and the force loop with the
  /// reduction and second half kick (on a step after the scene was edited the drift's share also
  /// holds the lists' rebuild and the re-evaluation of the forces).
  double drift_s = 0, rebuild_s = 0, forces_s = 0;
  /// Per thread (the first kTimedThreads): seconds in the contact passes, waiting at the
  /// barrier after them, and in the reduction with the second half kick.
  static constexpr int kTimedThreads = 8;
  double contacts_s[kTimedThreads] = {}, wait_s[kTimedThreads] = {}, reduce_s[kTimedThreads] = {};
};

class Engine {
 public:
  /// L, W: periodic box [m]. base: fixed base spheres (may be empty). flat_wall: a frictional
  /// plane z = wall_z. Alone (no base spheres) it is the flat base, z = 0, with mu =
  /// base.wall_friction; under base spheres it is the floor they stand on (z = wall_z, the
  /// spheres' bottom), of the base spheres' material (their restitution and friction), which
  /// holds the flow particles that pass the gaps of a random base. Throws std::invalid_argument
  /// for bad parameters, including a time step that cannot resolve a collision (docs/dem-contact-laws.md,
  /// "Time-step check").
  Engine(const Material& material, const BaseSpec& base, const RunSpec& run, double L, double W,
         BaseLayer base_layer, bool flat_wall, double wall_z = 0.0);

  // ---- scene editing (invalidates neighbour lists; history is kept by particle id)
  std::size_t add_particle(double x, double y, double z, double radius, double vx = 0,
                           double vy = 0, double vz = 0);
  /// Remove every flow particle for which remove(index) is true.
  template <class Pred>
  void remove_particles_if(Pred remove);
  void set_theta_deg(double theta_deg);
  void set_velocity(std::size_t i, double vx, double vy, double vz);
  void set_angular_velocity(std::size_t i, double wx, double wy, double wz);
  void set_gravity_vector(double gx, double gy, double gz);

  // ---- stepping
  void step();
  void run_steps(std::uint64_t n);
  /// Record contacts (with forces and branch vectors) during the next force evaluation.
  void request_contacts() { record_contacts_ = true; }
  std::span<const ContactRecord> contacts() const { return contacts_; }

  // ---- state views (flow particles; index order changes at spatial sorts, id() does not)
  std::size_t size() const { return x_.size(); }
  std::span<const double> x() const { return x_; }
  std::span<const double> y() const { return y_; }
  std::span<const double> z() const { return z_; }
  std::span<const double> vx() const { return vx_; }
  std::span<const double> vy() const { return vy_; }
  std::span<const double> vz() const { return vz_; }
  std::span<const double> wx() const { return wx_; }
  std::span<const double> wy() const { return wy_; }
  std::span<const double> wz() const { return wz_; }
  std::span<const double> fx() const { return fx_; }
  std::span<const double> fy() const { return fy_; }
  std::span<const double> fz() const { return fz_; }
  std::span<const double> radius() const { return radius_; }
  std::span<const double> mass() const { return mass_; }
  std::span<const std::uint32_t> id() const { return id_; }
  const BaseLayer& base_layer() const { return base_; }
  bool has_flat_wall() const { return flat_wall_; }
  double wall_z() const { return wall_z_; }  ///< height of the plane [m] (when has_flat_wall)

  double time() const { return time_; }
  std::uint64_t step_count() const { return step_; }
  double dt() const { return run_.dt; }
  double L() const { return L_; }
  double W() const { return W_; }
  const Material& material() const { return material_; }
  const RunSpec& run_spec() const { return run_; }
  const PairParams& pair_params(ContactKind k) const { return pair_[static_cast<int>(k)]; }
  /// The instruction set the contact laws run on (RunSpec::simd resolved at construction;
  /// simd_level_name in simd.hpp names it).
  SimdLevel simd_level() const { return simd_; }
  /// The instruction set of the exact passes, which every level computes bitwise as the scalar
  /// code does: the force loop's distance test and flow-flow gather (passes 1 and 2) and the first
  /// half of a step (kick and drift). The laws' (simd_level()), unless set_exact_level changed it.
  SimdLevel exact_level() const { return select_simd_; }
  /// For tests and benchmarks: the exact passes alone at another level (resolved as RunSpec::simd
  /// is; std::invalid_argument for one this process cannot run). Every level selects the same
  /// contacts in the same order, gathers the same geometry and moves the particles alike
  /// (docs/dem-force-loop.md, "Vector contact laws"), so the trajectory is the same bitwise; only
  /// the gravity work's sum over particles may differ in its last bits. Not stored in checkpoints.
  void set_exact_level(SimdLevel level) { select_simd_ = resolve_simd_level(level); }
  /// For tests and benchmarks: views of the particles and lists the next force evaluation's
  /// distance test reads (valid until the engine is stepped or edited; DistanceTest in simd.hpp
  /// runs the test on them). Throws std::logic_error before the first step.
  DistanceTestInput distance_test_input() const;
  /// Overlap, as a fraction of the smaller radius, at which a contact of this kind stops the
  /// run: max(RunSpec::max_overlap_fraction, kOverlapLoadMargin x the elastic Hertz overlap
  /// of a head-on impact at RunSpec::max_impact_speed, for the flow particle size that
  /// overlaps most). An overlap the declared impact speed can produce is not a failure;
  /// the margin covers the weight and neighbours pressing on an impacting particle (a
  /// flow-base contact measured at 0.208 R_b for a 1.51 m/s approach, where a binary
  /// impact gives 0.144).
  double overlap_bound(ContactKind k) const { return overlap_bound_[static_cast<int>(k)]; }
  static constexpr double kOverlapLoadMargin = 1.5;
  const double* gravity() const { return g_; }

  // ---- diagnostics
  double kinetic_energy() const;  ///< translational + rotational
  double z_center_of_mass() const;
  double total_mass() const;
  double mass_flux() const;  ///< sum m v_x / (L W): depth-integrated flux per width [kg/(m s)]
  ElasticEnergy elastic_energy() const;
  const EnergyLedger& energy() const { return ledger_; }
  /// Turns the energy ledger on or off from the next step (RunSpec::track_energy). Off, no
  /// channel accumulates, gravity work included, and the force loop skips the energy sums
  /// (about 6 % of a step): a protocol switches it on only for the window whose differences
  /// it uses, e.g. `basalt run` while averaging. Differences of the ledger over a window
  /// tracked throughout balance as they would in a run tracked from the start.
  void set_energy_tracking(bool on) { run_.track_energy = on; }
  /// The base's share per unit base area (J/m^2): work of base contact forces on the flow and
  /// the energy dissipated in base contacts, since the start (for the continuum base energy
  /// condition: divide differences by the elapsed time for a power per area).
  struct BaseShare {
    double work_on_flow_per_area = 0, dissipation_per_area = 0;
  };
  BaseShare base_share() const {
    return {ledger_.base_work_on_flow / (L_ * W_), ledger_.dissipation_fb() / (L_ * W_)};
  }
  const PerformanceCounters& performance() const { return perf_; }
  /// Smallest Hertz contact time at run.max_impact_speed over the pair types present.
  double min_contact_time() const;
  std::size_t contact_count() const;

  // ---- checkpoints (binary, atomic: temp file, fsync, rename)
  void save_checkpoint(const std::string& path) const;
  /// Restore a state written by save_checkpoint. The parameters of this engine must be the
  /// ones the checkpoint was written with (checked). Reads format versions 2 to 4; any other
  /// is refused with a message naming the file and its version. The loaded state is checked
  /// for what the next steps rely on (array lengths, list structure, indices, finite values):
  /// a truncated or corrupted file is refused with std::runtime_error naming it and what is
  /// wrong, and the engine must then not be stepped.
  void load_checkpoint(const std::string& path);

 private:
  // The per-particle double arrays of a checkpoint, in file order: one list for writer and reader.
  void check_loaded_state(const std::string& path) const;
  template <class Self>
  static auto checkpoint_arrays(Self& e) {
    return std::array{&e.x_, &e.y_, &e.z_, &e.vx_, &e.vy_, &e.vz_, &e.wx_, &e.wy_, &e.wz_, &e.fx_,
                      &e.fy_, &e.fz_, &e.tx_, &e.ty_, &e.tz_, &e.radius_, &e.mass_, &e.inv_mass_,
                      &e.inv_inertia_, &e.x_ref_, &e.y_ref_, &e.z_ref_};
  }

 public:
  /// Bytes the layer above (Simulation: its protocol state) stores in every checkpoint this
  /// engine writes, including the interval, signal and failure checkpoints written inside
  /// step(); the provider is called at each save, and the engine does not interpret the bytes.
  void set_checkpoint_extension(std::function<std::string()> provider) {
    checkpoint_extension_provider_ = std::move(provider);
  }
  /// The extension bytes of the last loaded checkpoint (empty for a version-2 file).
  const std::string& loaded_checkpoint_extension() const { return loaded_checkpoint_extension_; }
  /// Format version of the last loaded checkpoint (0 before any load).
  std::uint32_t loaded_checkpoint_version() const { return checkpoint_version_; }

 private:
  // The diagnostics' loop over the touching contacts of the current lists (engine.cpp), written
  // once: f(pair type, overlap, R*, tangential history) per touching flow-flow, flow-base and
  // flat-wall contact, separations by the minimum image of the periodic box.
  template <class F>
  void for_each_touching_contact(F&& f) const;
  void setup_pair_types();
  void check_time_step() const;
  void rebuild_lists();
  // the steps of a rebuild (neighbour_list.cpp)
  std::size_t keep_previous_lists();
  void wrap_into_box();
  struct CellGrid {
    int nx = 0, ny = 0, nz = 0;
    std::vector<int> wrap_x, wrap_y, wrap_z;  // periodic cell coordinate of c - 1 .. n, at c + 1
  };
  CellGrid bin_particles();
  void list_pairs(const CellGrid& grid);
  void concatenate_thread_lists();
  void carry_history(std::size_t N_old);
  void finish_rebuild();
  void spatial_sort();
  void assign_layers();
  bool lists_need_rebuild(double max_low_disp2) const;
  void compute_forces(bool kick);
  template <bool Friction, bool Energy, bool Record>
  void force_loop(bool kick);
  template <bool Friction>
  void reduce_and_kick(int thread, bool kick);
  void check_health();
  [[noreturn]] void fail(const std::string& why);
  /// A contact of kind k overlapped by max_overlap x its bound (> 1): fail with the diagnosis.
  [[noreturn]] void fail_overlap(int k, double max_overlap);
  void invalidate() { lists_valid_ = false; forces_valid_ = false; }
  void compact_after_removal(const std::vector<char>& keep);

  Material material_;
  BaseSpec base_spec_;
  RunSpec run_;
  double L_, W_;
  BaseLayer base_;
  bool flat_wall_;
  double wall_z_;
  PairParams pair_[3];
  SimdLevel simd_ = SimdLevel::scalar;  // resolved RunSpec::simd
  SimdLevel select_simd_ = SimdLevel::scalar;  // the distance test's: simd_ unless set apart
  double overlap_bound_[3] = {0, 0, 0};  // see overlap_bound()
  void setup_overlap_bounds();
  // The worst-case impact of a flow particle of radius r in contact kind k (0 flow-flow with
  // an equal particle, 1 a fixed base sphere, 2 the flat wall): reduced mass, effective radius
  // and the smaller radius. Shared by the time-step check and the overlap bounds.
  struct ImpactPair {
    double m_star, R_star, r_min;
  };
  bool kind_present(int k) const;
  ImpactPair impact_pair(int k, double r) const;
  bool any_friction_ = false;
  double g_[3] = {0, 0, -9.81};
  double time_ = 0;
  std::uint64_t step_ = 0;
  std::uint32_t next_id_ = 0;

  // particle state: structure of arrays
  std::vector<double> x_, y_, z_, vx_, vy_, vz_, wx_, wy_, wz_, fx_, fy_, fz_, tx_, ty_, tz_;
  std::vector<double> radius_, mass_, inv_mass_, inv_inertia_;
  // (The predicted v_{n+1} of the normal damping live in jdata_ only, written by the drift.)
  std::vector<PackedParticle> jdata_;
  // Force/torque accumulators: the particles' own (N, each written by the thread that owns the
  // particle, thread_begin_), then with T > 1 each thread's ghosts (N each, written only at the
  // partners outside its share, ghosts_[t]), added to their owners' in the reduction.
  std::vector<ForceAccumulator> facc_;
  bool facc_primed_ = false;    // the own accumulators hold gravity, the ghosts zeros
  std::vector<std::vector<std::uint32_t>> ghosts_;  // per thread: its lists' partners outside its share, sorted
  bool ghosts_valid_ = false;
  void assign_ghosts();
  void refresh_jdata();
  std::vector<std::uint32_t> id_;
  std::vector<TangentialHistory> wall_hist_;  // per particle: the flat wall is one contact

  // neighbour lists (half list flow-flow; flow-base) with per-contact history records
  std::vector<std::uint32_t> ff_start_, ff_j_, fb_start_, fb_j_;
  std::vector<TangentialHistory> ff_hist_, fb_hist_;
  std::vector<double> x_ref_, y_ref_, z_ref_;
  /// Rebuild criterion (docs/dem-force-loop.md, "Neighbour search"): particles are grouped in horizontal
  /// layers of height 2 r_max + skin by their height at the last rebuild (derived from z_ref_,
  /// so a checkpoint needs nothing more); per layer, the bounding box of the displacements
  /// since the rebuild is kept each step (threads x layers x {min dx, dy, dz, -max dx, dy, dz}).
  std::vector<std::uint16_t> layer_of_;
  std::vector<double> layer_box_;
  int n_layers_ = 0;
  bool layers_valid_ = false;
  double z_base_reach_ = 0;  // a flow centre below this may touch a base sphere
  // previous lists, reused as buffers at each rebuild (history carried over by index)
  std::vector<std::uint32_t> old_ff_start_, old_ff_j_, old_fb_start_, old_fb_j_;
  std::vector<TangentialHistory> old_ff_hist_, old_fb_hist_;
  std::vector<std::uint32_t> sort_perm_;  // new index -> index before the last spatial sort
  /// Periodic image of each list entry, fixed between rebuilds (positions are wrapped only
  /// there): code (sx + 1) + 3 (sy + 1), separation = x_i - x_j + sx L (y: sy W). Derived from
  /// the reference positions, so a checkpoint needs nothing more.
  std::vector<std::uint8_t> ff_img_, fb_img_;
  /// The flow particle of each list entry (the distance test's vector levels run over entries),
  /// derived from the lists with the images.
  std::vector<std::uint32_t> ff_owner_, fb_owner_;
  /// Whether each list entry (and each particle's wall contact) touched at the last force
  /// evaluation, i.e. carries a history; derived from the history records like ff_img_.
  std::vector<std::uint8_t> ff_touch_, fb_touch_, wall_touch_;
  bool images_valid_ = false;
  void assign_images();
  std::vector<std::uint32_t> thread_begin_;
  bool lists_valid_ = false, forces_valid_ = false;
  int threads_eff_ = 1;  // threads actually used, set at each rebuild (RunSpec::min_particles_per_thread)
  std::uint64_t rebuild_count_ = 0;
  double skin_ = 0;
  double r_max_ = 0;

  // base binning (built once)
  int base_nx_ = 0, base_ny_ = 0;
  std::vector<std::uint32_t> base_cell_start_, base_cell_items_;

  // scratch (reused: no allocation in the step loop after warm-up)
  std::vector<std::uint32_t> cell_start_, cell_items_, cell_of_;
  std::vector<std::uint32_t> cell_x_, cell_y_, cell_z_;
  struct ThreadLists {
    std::vector<std::uint32_t> ff, fb;
  };
  std::vector<ThreadLists> thread_lists_;  // per-thread list blocks of a rebuild
  std::vector<ContactBatches> touch_;  // per thread; sized by size_touch_buffers()
  void size_touch_buffers();
  std::vector<ContactRecord> contacts_;
  std::vector<std::vector<ContactRecord>> thread_contacts_;
  bool record_contacts_ = false;

  EnergyLedger ledger_;
  PerformanceCounters perf_;

  std::function<std::string()> checkpoint_extension_provider_;
  std::string loaded_checkpoint_extension_;
  std::uint32_t checkpoint_version_ = 0;
};

template <class Pred>
void Engine::remove_particles_if(Pred remove) {
  std::vector<char> keep(size(), 1);
  bool any = false;
  for (std::size_t i = 0; i < size(); ++i)
    if (remove(i)) { keep[i] = 0; any = true; }
  if (any) compact_after_removal(keep);
}

/// Install SIGINT/SIGTERM handlers that set a flag; every Engine::step checks it, writes the
/// checkpoint (RunSpec::checkpoint_path) and throws Interrupted.
void install_signal_handlers();
/// The flag itself (for tests and for callers with their own handlers).
bool stop_requested();
void request_stop();
void clear_stop_request();

}  // namespace basalt::dem
