#pragma once
// basalt::dem::Simulation — the driver the CLI calls. Usage:
//
//   using namespace basalt::dem;
//   Simulation sim(material, base, flow, run);        // validates; builds and measures the base
//   sim.set_progress([](const Progress& p) {...}, 2.0); // optional, at most every 2 s wall time
//   sim.open_series("out/series.csv", "case default"); // optional: one row per sampling step
//   install_signal_handlers();                         // SIGINT/SIGTERM -> checkpoint + stop
//   sim.fill();                                        // insert, settle, cut at H, tilt
//   SteadyReport s = sim.run_to_steady();              // KE criterion (docs/dem.md)
//   sim.average(2.0, [](const SampleView& v) {...}, /*with_contacts=*/true);
//   sim.write_snapshot("out/dump.lammpstrj");
//   RunStats st = sim.stats();                         // steps, n_flow, n_base, particle-steps/s
//   // or: HstopResult h = sim.run_hstop(HstopSpec{});
//   // resume: Simulation sim(...same specs...); sim.resume("out/checkpoint.bin");
//
// Errors: std::invalid_argument for impossible parameters (before any work), SimulationError
// for a run that went wrong (with a checkpoint), Interrupted after a signal (with a checkpoint).
#include <functional>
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
};
using ProgressCallback = std::function<void(const Progress&)>;

struct SteadyReport {
  bool reached = false;
  double t_steady = 0;         ///< simulated time at which the criterion was met [s]
  double relative_change = 0;  ///< |slope| * window / mean KE at that time
  double ke_mean = 0;          ///< mean KE over the window [J]
};

enum class FlowState { accelerating, steady, decelerating, stopped };
const char* to_string(FlowState s);

struct HstopSpec {
  double hold_time = 1.0;        ///< seconds at each angle
  double step_deg = 0.1;         ///< decrement of theta
  double ke_negligible = 1e-6;   ///< KE / (N m_mean g d) below which the flow has stopped
  double trend_tolerance = 0.05; ///< |relative KE change over a hold| below this: steady
};
struct HstopStage {
  double theta_deg = 0;
  FlowState state = FlowState::steady;
  double ke_start = 0, ke_end = 0, relative_change = 0;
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

  // ---- the scene
  double L() const { return engine_->L(); }  ///< box length after lattice fitting [m]
  double W() const { return engine_->W(); }
  std::size_t n_flow() const { return engine_->size(); }
  std::size_t n_base() const { return engine_->base_layer().size(); }
  const RoughnessStats& roughness() const { return roughness_; }  ///< R_a = 0 for flat
  /// How the base was made and fitted (e.g. the lattice's adjusted box), one line.
  const std::string& base_report() const { return base_report_; }
  Engine& engine() { return *engine_; }
  const Engine& engine() const { return *engine_; }

  // ---- protocols
  /// Insert the estimated number of particles without overlap, settle with gravity normal to
  /// the base, delete particles with centres above H, then tilt to theta.
  void fill();
  /// Run until the steady-state criterion holds (or t_max): docs/dem.md, "Steady state".
  SteadyReport run_to_steady();
  /// Run for `window` simulated seconds, calling obs once per sampling step.
  void average(double window, const Observer& obs, bool with_contacts = false);
  /// h_stop protocol of paper section 2.3, starting at the current theta.
  HstopResult run_hstop(const HstopSpec& spec);
  double theta_deg() const { return theta_deg_; }
  void set_theta_deg(double theta);

  // ---- outputs
  void set_progress(ProgressCallback cb, double every_wall_s = 2.0);
  void open_series(const std::string& path, const std::string& comment);
  void write_snapshot(const std::string& path, bool include_base = true) const;
  SampleView view() const;
  void save_checkpoint(const std::string& path) const;
  void resume(const std::string& path);
  RunStats stats() const;

 private:
  void advance(std::uint64_t steps, const std::string& phase, double t_end,
               const Observer* obs, bool with_contacts);
  void report_progress(const std::string& phase, double t_end, bool force);

  Material material_;
  BaseSpec base_spec_;
  FlowSpec flow_;
  RunSpec run_;
  double theta_deg_;
  std::unique_ptr<Engine> engine_;
  RoughnessStats roughness_;
  std::string base_report_;
  SeriesWriter series_;
  ProgressCallback progress_;
  double progress_every_ = 2.0;
  double last_progress_wall_ = -1e300;
  double phase_wall0_ = 0, phase_t0_ = 0;
  std::string phase_;
  bool steady_ = false;
  double steady_measure_ = 0;
  mutable std::vector<std::uint8_t> type_scratch_;  // all 1: flow particles
};

/// Estimated number of particles filling L x W x H at packing fraction phi (mean volume of the
/// uniform diameter distribution: (pi/6) d^3 (1 + s^2)).
std::size_t estimate_particle_count(const Material& m, double L, double W, double H, double phi);

/// Relative change of y over its time span from a least-squares line: |b| (t_n - t_0) / mean(y).
double relative_trend(std::span<const double> t, std::span<const double> y);

}  // namespace basalt::dem
