#pragma once
// basalt::dem::Simulation — the driver the CLI calls. Usage:
//
//   using namespace basalt::dem;
//   Simulation sim(material, base, flow, run);        // validates; builds and measures the base
//   sim.set_progress([](const Progress& p) {...}, 2.0); // optional, at most every 2 s wall time
//   sim.open_series("out/series.csv", "case default"); // optional: one row per sampling step
//   install_signal_handlers();                         // SIGINT/SIGTERM -> checkpoint + stop
//   sim.fill();                                        // insert, settle, cut at H, tilt
//   SteadyReport s = sim.run_to_steady();              // KE criterion (docs/dem-protocols.md)
//   sim.average(2.0, [](const SampleView& v) {...}, /*with_contacts=*/true);
//   sim.write_snapshot("out/dump.lammpstrj");
//   RunStats st = sim.stats();                         // steps, n_flow, n_base, particle-steps/s
//   // or: HstopResult h = sim.run_hstop(HstopSpec{});
//   // snapshots every 2 s of simulated time: sim.set_snapshots({"out/snapshots", 2.0});
//   // resume: Simulation sim(...same specs...); sim.resume("out/checkpoint.bin"); then call
//   // the protocols again: fill() continues an interrupted settling (and is skipped after it),
//   // run_to_steady() continues the detection, or returns the stored report once steady.
//
// Errors: std::invalid_argument for impossible parameters (before any work), SimulationError
// for a run that went wrong (with a checkpoint), Interrupted after a signal (with a checkpoint).
#include <functional>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "basalt/dem/base.hpp"
#include "basalt/dem/engine.hpp"
#include "basalt/dem/output.hpp"
#include "basalt/dem/params.hpp"

namespace basalt::dem {

/// Read-only views handed to an observer once per sampling step (never per contact).
struct SampleView {
  double t = 0;
  std::uint64_t step = 0;
  double L = 0, W = 0;
  std::span<const double> x, y, z, vx, vy, vz, wx, wy, wz, radius, mass;
  std::span<const std::uint32_t> id;
  std::span<const std::uint8_t> type;  ///< 1 for every flow particle (base: separate views)
  std::span<const double> base_x, base_y, base_z;
  double base_radius = 0;
  bool flat_wall = false;
  std::span<const ContactRecord> contacts;  ///< empty unless requested
};
using Observer = std::function<void(const SampleView&)>;

struct Progress {
  std::string phase;          ///< "settle", "steady", "average", "hstop"
  double t = 0;               ///< simulated time [s]
  double t_end = 0;           ///< end of this phase if it runs to its limit [s]
  double steps_per_s = 0;     ///< wall-clock rate since the phase started
  double eta_s = 0;           ///< wall seconds to t_end at that rate
  bool steady = false;
  double steady_measure = 0;  ///< current |relative KE change over the window|
  /// Phase "steady": when the steady-state rule is expected to be met [s of simulated time],
  /// NaN when there is no estimate yet. Once the measure is below the tolerance: the start of
  /// that stretch plus the hold window; before: the time at which the measure's recent
  /// exponential decay (least squares on ln measure over the last steady window) reaches the
  /// tolerance, plus the hold window. An estimate, not a bound: t_end stays t_max.
  double steady_expected_t = std::numeric_limits<double>::quiet_NaN();
};
using ProgressCallback = std::function<void(const Progress&)>;

struct SteadyReport {
  bool reached = false;
  double t_steady = 0;         ///< simulated time at which the criterion was met [s]
  double relative_change = 0;  ///< |slope| * window / mean KE at that time
  double ke_mean = 0;          ///< mean KE over the window [J]
};

enum class FlowState : std::uint8_t { accelerating, steady, decelerating, stopped };
const char* to_string(FlowState s);
/// One angle of the h_stop protocol: the slope held, what the flow did over the hold.
struct HstopStage {
  double theta_deg = 0;
  FlowState state = FlowState::steady;
  double ke_start = 0, ke_end = 0, relative_change = 0;
};

/// Where the protocol stands. none: no protocol has run (or the state came from a version-2
/// checkpoint, which had none); settling: fill() is settling the pile; flowing: filled and
/// tilted, the steady-state detector is collecting; steady: the criterion was met
/// (SteadyReport known); hstop: run_hstop() is lowering the slope (stages so far known);
/// averaging: steady, and the averaging window of begin_averaging() is open (or complete).
enum class ProtocolPhase : std::uint8_t { none, settling, flowing, steady, hstop, averaging };
const char* to_string(ProtocolPhase p);

/// The protocol's state, stored in every checkpoint (docs/dem-robustness.md, "Checkpoints") so that a
/// resumed run continues the protocol where the checkpoint left it. Sample and check times
/// are step numbers, so that a checkpoint written inside a step on which a sample was due
/// (interval and signal checkpoints are) still takes that sample after the resume.
struct ProtocolState {
  ProtocolPhase phase = ProtocolPhase::none;
  // fill: the settle loop's bounds
  double settle_t_end = 0, settle_t_min = 0, settle_ke_stop = 0;
  std::uint64_t settle_next_check = 0;  ///< step of the next "settled?" test
  double settle_theta_deg = 0;  ///< slope to tilt to after settling (gravity is normal meanwhile)
  // steady-state detector
  double t_flow_start = 0;             ///< simulated time the flowing phase began [s]
  std::uint64_t next_sample_step = 0;  ///< step of the detector's next KE sample
  std::vector<double> sample_t, sample_ke;  ///< the last span (steady_blocks windows) of samples
  double steady_measure = 0;           ///< last relative KE change over the window
  /// Time from which every test has passed (-1: the last one failed). Steady state is declared
  /// only when the criterion has held for a further steady_window (docs/dem-protocols.md).
  double below_since = -1;
  SteadyReport steady;                 ///< reached once phase == steady
  // snapshots written so far (for the .pvd collection)
  std::vector<SnapshotEntry> snapshots;
  // h_stop (phase hstop; protocol state version 2): the finished stages and the stage being
  // held, whose KE samples are sample_t / sample_ke and whose next one is at next_sample_step
  std::vector<HstopStage> hstop_stages;
  double hstop_ke_start = 0;  ///< KE at the start of the stage being held [J]
  /// Slope of the stage being held: the next is this minus the step (the angle recovered from
  /// the gravity vector may differ in the last bit, which would change the next gravity).
  double hstop_theta_deg = 0;
  bool hstop_done = false;    ///< the last stage found the flow stopped
  /// The caller's description of the scene the run belongs to (protocol state version 3; empty
  /// in older checkpoints): resume() refuses a checkpoint whose tag differs from the current one.
  std::string scene_tag;
  // averaging (phase averaging; protocol state version 4): the window began at step
  // average_start_step (its first sample is the next sampling step); its last sample so far was
  // taken at average_last_sample_step (= the start before the first); observer_state is what
  // the observer's owner stored for its accumulators as of that sample.
  std::uint64_t average_start_step = 0;
  std::uint64_t average_last_sample_step = 0;
  std::string observer_state;
  /// The finite release: the largest kinetic energy per particle since the release [J]; the
  /// flow counts as stopped only once it has moved (a settled block starts at rest).
  double release_ke_max = 0;
};

/// What resume() found.
struct ResumeInfo {
  double t = 0;                    ///< simulated time of the checkpoint [s]
  std::uint32_t version = 0;       ///< checkpoint format version
  bool protocol_restored = false;  ///< false for a version-2 checkpoint: the protocol restarts
  ProtocolPhase phase = ProtocolPhase::none;  ///< phase at the checkpoint
  double averaged_s = 0;           ///< phase averaging: simulated time of the window so far [s]
};

/// Particle snapshots taken during every protocol (fill's settling included) at the steps
/// that are multiples of round(interval / dt), i.e. at t = 0, interval, 2 interval, ...; each
/// file written atomically as dir/snap_<step, 9 digits>.vtu (or .lammpstrj), and for VTU the
/// collection dir/snapshots.pvd rewritten atomically after each one.
struct SnapshotSpec {
  std::string dir;
  double interval = 0;  ///< simulated seconds between snapshots; 0 = none
  SnapshotFormat format = SnapshotFormat::vtu;
  bool include_base = true;  ///< also write the fixed base spheres (type 2)
};


struct ReleaseReport {
  bool stopped = false;        ///< the kinetic-energy criterion was met before t_end
  double t_end = 0;            ///< simulated time after the release at the end [s]
  std::size_t n_left = 0;      ///< flow particles in the box at the end
};

struct HstopSpec {
  double hold_time = 1.0;        ///< seconds at each angle
  double step_deg = 0.1;         ///< decrement of theta
  double ke_negligible = 1e-6;   ///< KE / (N m_mean g d) below which the flow has stopped
  double trend_tolerance = 0.05; ///< |relative KE change over a hold| below this: steady
};
struct HstopResult {
  bool found = false;
  double theta_stop_deg = 0;
  double h_stop = 0;  ///< 2 x centre-of-mass height [m]
  double h_stop_over_d = 0;
  std::vector<HstopStage> stages;
};

struct RunStats {
  std::uint64_t steps = 0;
  std::size_t n_flow = 0, n_base = 0;
  double particle_steps_per_s = 0;
  double wall_time_s = 0;
  int threads = 1;
  std::uint64_t rebuilds = 0;
  double max_approach_speed = 0;        ///< largest normal impact speed seen [m/s]
  bool impact_speed_exceeded = false;   ///< max_approach_speed > RunSpec::max_impact_speed
};

class Simulation {
 public:
  Simulation(const Material& material, const BaseSpec& base, const FlowSpec& flow,
             const RunSpec& run);
  // The engine's checkpoints call back into this object for the protocol state: not movable.
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // ---- the scene
  double L() const { return engine_->L(); }  ///< box length after lattice fitting [m]
  double W() const { return engine_->W(); }
  std::size_t n_flow() const { return engine_->size(); }
  std::size_t n_base() const { return engine_->base_layer().size(); }
  const RoughnessStats& roughness() const { return roughness_; }  ///< R_a = 0 for flat
  /// A base of two lattice stretches (BaseSpec::second_from_over_d): where the second begins
  /// [m] (0: one base), and its R_a; roughness() is then the first stretch's.
  double second_stretch_from() const { return second_from_; }
  const RoughnessStats& second_roughness() const { return second_roughness_; }
  /// How the base was made and fitted (e.g. the lattice's adjusted box), one line.
  const std::string& base_report() const { return base_report_; }
  Engine& engine() { return *engine_; }
  const Engine& engine() const { return *engine_; }

  // ---- protocols
  /// Insert the estimated number of particles without overlap, settle with gravity normal to
  /// the base, delete particles with centres above H, then tilt to theta. After resuming a
  /// checkpoint written while settling, continues the settling instead; refused (logic_error)
  /// once the box is filled.
  void fill();
  /// Instead of fill(): the flow particles of `source`, a run of the same particles on another
  /// base resumed from its checkpoint, re-seated on this base (docs/dem-protocols.md, "Starting
  /// from another base's particles"): x and y scaled to this box (the source's, or up to 5 %
  /// larger: the lattices fit slightly different boxes), the layer shifted along z so that its lowest contact
  /// with this base just touches (no overlap, no gap), velocities and spins kept, then the flow
  /// starts at this case's slope. The arrangement of the grains is the source's. Refused
  /// (invalid_argument) for other particles, a source still settling, or once this box is filled.
  struct Placement {
    double scale_x = 1, scale_y = 1;  ///< this box over the source's
    double shift_z = 0;               ///< m; > 0: the layer was lifted off this base's bumps
  };
  Placement place_flow_of(const Simulation& source);
  /// Run until the steady-state criterion holds (or t_max): docs/dem-protocols.md, "Steady state".
  /// Continues a detection in progress (after resume); once steady, returns the stored report
  /// without stepping (a resumed run does not detect steady state again).
  SteadyReport run_to_steady();
  const ProtocolState& protocol() const { return proto_; }
  /// Run for `window` simulated seconds, calling obs once per sampling step. Not part of the
  /// checkpointed protocol (a resumed run does not know it was averaging): see begin_averaging.
  void average(double window, const Observer& obs, bool with_contacts = false);
  /// The averaging window as a phase of the protocol, so that a run interrupted while averaging
  /// resumes its window instead of starting a new one. begin_averaging() opens the window at the
  /// current step (phase averaging; refused before steady state); after resuming a checkpoint
  /// written while averaging it changes nothing. The observer's owner keeps its accumulators
  /// resumable with set_observer_state: `save` is called whenever a checkpoint is written
  /// while averaging, its bytes are stored in it, and resumed_observer_state() returns them
  /// after resume(), to be restored before averaging on.
  void begin_averaging();
  void set_observer_state(std::function<std::string()> save) { observer_state_ = std::move(save); }
  const std::string& resumed_observer_state() const { return proto_.observer_state; }
  /// Steps of the window so far (0 outside phase averaging).
  std::uint64_t averaged_steps() const;
  /// Average until the window holds `steps` steps, calling obs once per sampling step; first the
  /// sample that a checkpoint written inside a sampling step still owes (after a resume), so
  /// that the resumed window sees exactly the samples of an uninterrupted one.
  void average_until(std::uint64_t steps, const Observer& obs, bool with_contacts = false);
  /// The finite release (FlowSpec::is_release; after fill(), which settles the block): run
  /// until t_end [s after the release] or until the flow has stopped (kinetic energy per particle
  /// below ke_stop_per_particle [J] at a sample), removing at every sample the particles that
  /// reached the outflow. A resumed run continues it (the same trajectory, one thread).
  ReleaseReport run_release(double t_end, double ke_stop_per_particle);
  /// h_stop protocol of paper section 2.3, starting at the current theta. After resuming a
  /// checkpoint written during h_stop, continues the stage it was holding (bitwise with one
  /// thread); once done, returns the stored result without stepping.
  HstopResult run_hstop(const HstopSpec& spec);
  double theta_deg() const { return theta_deg_; }
  void set_theta_deg(double theta);

  // ---- outputs
  void set_progress(ProgressCallback cb, double every_wall_s = 2.0);
  /// continue_existing: a resumed run keeps the file's rows up to the current time and
  /// appends (nothing of the interrupted run's series is lost).
  void open_series(const std::string& path, const std::string& comment, bool continue_existing = false);
  /// fields.csv (kFieldsColumns; docs/dem-protocols.md, "Scenes along the slope"): the depth-averaged
  /// fields in n_bins bins of x, every `every_steps` steps (a multiple of the sampling interval)
  /// once the flow has started, t counted from its start in sqrt(d/g). continue_existing: as for
  /// the series.
  void open_fields(const std::string& path, const std::string& comment, std::size_t n_bins,
                   std::uint64_t every_steps, bool continue_existing = false);
  /// fields_stress.csv (kFieldsStressColumns; docs/dem-protocols.md, "Stresses along the slope"):
  /// the terms of the depth-averaged momentum balance in the bins of fields.csv, at its rows
  /// (contacts are recorded on those steps). Call after open_fields. continue_existing: as for
  /// the series (the checkpoint carries the contact records of its step).
  void open_fields_stress(const std::string& path, const std::string& comment, bool continue_existing = false);
  void write_snapshot(const std::string& path, bool include_base = true) const;
  /// Take snapshots during the protocols from now on (interval 0: none); creates spec.dir.
  void set_snapshots(const SnapshotSpec& spec);
  /// Names the scene (particles, base, slope, box, dt, seed: whatever makes two runs different);
  /// it is stored in every checkpoint, and resume() refuses one written under another tag.
  void set_scene_tag(std::string tag) { proto_.scene_tag = std::move(tag); }
  const std::vector<SnapshotEntry>& snapshots() const { return proto_.snapshots; }
  SampleView view() const;
  /// Engine state and protocol state (format version 4).
  void save_checkpoint(const std::string& path) const;
  /// Restore engine and protocol state; a version-2 checkpoint restores the engine only.
  ResumeInfo resume(const std::string& path);
  RunStats stats() const;

 private:
  void advance(std::uint64_t steps, const std::string& phase, double t_end,
               const Observer* obs, bool with_contacts);
  void report_progress(const std::string& phase, double t_end, bool force);
  void settle_cut_and_tilt();
  void fill_release_block();
  void remove_outflow();
  void begin_flowing();
  void reset_detector();
  bool take_steady_sample(std::size_t window);
  void take_snapshot_if_due();
  void write_snapshot_file();

  Material material_;
  BaseSpec base_spec_;
  FlowSpec flow_;
  RunSpec run_;
  double theta_deg_;
  std::unique_ptr<Engine> engine_;
  RoughnessStats roughness_;
  double second_from_ = 0;
  double lattice_spacing_ = 0;  // of the (first) lattice [m]; 0 for other bases
  RoughnessStats second_roughness_;
  std::string base_report_;
  SeriesWriter series_;
  ProgressCallback progress_;
  double progress_every_ = 2.0;
  double last_progress_wall_ = -1e300;
  double phase_wall0_ = 0, phase_t0_ = 0;
  // recent (t, ln measure) of the steady-state detector, for the progress line's estimate only
  std::vector<std::pair<double, double>> measure_history_;
  double expected_steady_time() const;
  std::string phase_;
  ProtocolState proto_;
  std::function<std::string()> observer_state_;
  SeriesWriter fields_;
  std::size_t fields_bins_ = 0;
  std::uint64_t fields_every_ = 0;
  std::vector<double> fields_scratch_;
  SeriesWriter fields_stress_;
  std::vector<double> fields_stress_scratch_;
  // fields.csv rows are due at the step steps_ahead steps from now (0: the current one)
  bool fields_due(std::uint64_t steps_ahead = 0) const;
  void write_fields_rows();
  void write_fields_stress_rows();
  SnapshotSpec snapshot_spec_;
  std::uint64_t snapshot_every_ = 0;  // steps between snapshots; 0: none
  mutable std::vector<std::uint8_t> type_scratch_;  // all 1: flow particles
};

/// Estimated number of particles filling L x W x H at packing fraction phi (mean volume of the
/// uniform diameter distribution: (pi/6) d^3 (1 + s^2)).
std::size_t estimate_particle_count(const Material& m, double L, double W, double H, double phi);

/// Relative change of y over its time span from a least-squares line: |b| (t_n - t_0) / mean(y).
double relative_trend(std::span<const double> t, std::span<const double> y);
/// The steady-state rule of run_to_steady, one KE sample at a time (docs/dem-protocols.md): keeps the
/// last `window` samples in p (the test's span: steady_blocks windows), tests relative_trend <
/// tolerance over them, and declares steady state (sets p.phase and p.steady, returns true) once
/// the test has passed at every sample for a further steady_window seconds.
bool steady_sample(ProtocolState& p, double t, double ke, std::size_t window, double steady_window,
                   double tolerance, double dt_sample);

}  // namespace basalt::dem
