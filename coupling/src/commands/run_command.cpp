#include "basalt/coupling/run_command.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <numbers>
#include <optional>
#include <algorithm>
#include <random>
#include <string>

#include <fmt/format.h>

#include "basalt/coupling/base_energy.hpp"
#include "basalt/coupling/block_average.hpp"
#include "basalt/coupling/coarse_grain.hpp"
#include "basalt/coupling/fields_compare.hpp"
#include "basalt/coupling/fits.hpp"
#include "basalt/coupling/output.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/coupling/solve_command.hpp"
#include "basalt/dem/binary_io.hpp"
#include "basalt/dem/simd.hpp"
#include "basalt/dem/simulation.hpp"
#include "flow_start.hpp"

namespace basalt::coupling {
namespace fs = std::filesystem;
namespace {

// The progress line. While the flow approaches steady state its end is not known: the line
// gives the estimate of when the averaging will end (the detector's expected steady time plus
// average_time, see dem::Progress::steady_expected_t) and the bound t_max separately.
void print_progress(const dem::Progress& p, double average_time) {
  static const bool tty = ::isatty(STDERR_FILENO) != 0;
  const double bound = std::max(0.0, p.eta_s);
  std::string eta = fmt::format("ETA {:.0f} s", bound);
  if (p.phase == "steady") {
    if (std::isfinite(p.steady_expected_t) && p.steps_per_s > 0 && p.t_end > p.t) {
      const double end = std::min(p.steady_expected_t + average_time, p.t_end);
      const double wall_per_sim_s = p.eta_s / (p.t_end - p.t);
      eta = fmt::format("ETA ~{:.0f} s (steady expected at t ~ {:.1f} s; at most {:.0f} s, to t_max)",
                        std::max(0.0, end - p.t) * wall_per_sim_s, p.steady_expected_t, bound);
    } else {
      eta = fmt::format("ETA at most {:.0f} s (to t_max; steady time not yet estimable)", bound);
    }
  }
  const std::string line = fmt::format(
      "[{}] t = {:.3f} / {:.3f} s  {:.0f} steps/s  {}  steady: {} ({:.3g})", p.phase,
      p.t, p.t_end, p.steps_per_s, eta, p.steady ? "yes" : "no", p.steady_measure);
  if (tty)
    std::cerr << "\r" << line << "\x1b[K" << std::flush;
  else
    std::cerr << line << "\n";
}

JsonObject run_json(const Case& c, const dem::Simulation& sim, const dem::SteadyReport& s,
                     const dem::RunStats& st, double wall) {
  JsonObject j;
  j.set("case", c.name)
      .set("code_version", code_version())
      .set("steady_reached", s.reached)
      .set("t_steady", s.t_steady)
      .set("steady_relative_change", s.relative_change)
      .set("steps", static_cast<long long>(st.steps))
      .set("n_flow", static_cast<long long>(st.n_flow))
      .set("n_base", static_cast<long long>(st.n_base))
      .set("particle_steps_per_s", st.particle_steps_per_s)
      .set("wall_time_s", wall)
      .set("threads", static_cast<long long>(st.threads))
      .set("simd", std::string(dem::simd_level_name(sim.engine().simd_level())))  // contact laws' level
      .set("neighbour_rebuilds", static_cast<long long>(st.rebuilds))
      .set("max_approach_speed", st.max_approach_speed)
      .set("impact_speed_exceeded", st.impact_speed_exceeded)
      .set("R_a_measured", sim.roughness().mean)
      .set("R_a_std", sim.roughness().stddev)
      .set("L", sim.L())
      .set("W", sim.W())
      .set("base", sim.base_report());
  if (sim.second_stretch_from() > 0)
    j.set("second_stretch_from_over_d", sim.second_stretch_from() / c.particles.d)
        .set("R_a_second_measured", sim.second_roughness().mean)
        .set("R_a_second_std", sim.second_roughness().stddev);
  return j;
}

// One line on what a resume continues: the steady state, once reached, is not detected again,
// and the averaging window goes on with what it had averaged.
void report_resume(const fs::path& checkpoint, const dem::ResumeInfo& r, const Case& c) {
  if (!r.protocol_restored) {
    std::cerr << fmt::format("basalt run: {} (format version {}) holds no protocol state: the "
                             "steady-state detection starts over at t = {:.6g} s\n",
                             checkpoint.string(), r.version, r.t);
    return;
  }
  std::string what = fmt::format("resumed at t = {:.6g} s in phase {}", r.t, dem::to_string(r.phase));
  if (r.phase == dem::ProtocolPhase::averaging)
    what += fmt::format("; steady state and the averaging window are kept ({:.6g} s of average_time = {} s "
                        "averaged)", r.averaged_s, c.dem.average_time);
  std::cerr << "basalt run: " << what << "\n";
}

double largest_error(const std::vector<double>& err, const std::vector<double>& phi) {
  double e = 0;
  for (std::size_t i = 0; i < err.size(); ++i)
    if (phi[i] >= 0.1 && std::isfinite(err[i])) e = std::max(e, err[i]);
  return e;
}

// The averaging window's accumulators, everything a resumed window needs to go on as an
// uninterrupted one would: the profile (coarse-graining sums and block averages), the base
// energy budget, the base force per slab (the slip work, docs/coarse-graining-base-energy.md, "Base energy
// balance": the power of the base forces against the mean flow, -sum F_x u(z_i); per sample
// the base contacts' F_x is summed per slab of the flow particle, the time-averaged profile
// supplies u(z) at the end), the ledger at the last sample, the hold-up, and the target-error
// loop's log and progress. state()/restore_state() carry it through the checkpoints.
struct AveragingWindow {
  static constexpr std::size_t kBaseForceSlabs = 8;
  AveragingWindow(const Case& the_case, const Box& box, const Scales& scales, const CoarseGrainSettings& cgs,
                  std::size_t n_field_bins)
      : c(the_case), area(box.area()), L(box.Lx), profiles(box, scales, cgs), base_energy(box.area(), scales),
        base_force_slabs(kBaseForceSlabs), slab_fx(kBaseForceSlabs), field_bins(n_field_bins),
        fields(dem::kSlopeSums * std::max<std::size_t>(1, n_field_bins)),
        stress_fields(dem::kSlopeStressSums * std::max<std::size_t>(1, n_field_bins)) {}

  void add_sample(const dem::SampleView& v, const dem::EnergyLedger& e) {
    if (hold_up == 0) hold_up = hold_up_of(v.radius, area, c.particles.d);
    contacts.clear();
    std::fill(slab_fx.begin(), slab_fx.end(), 0.0);
    for (const auto& r : v.contacts) {
      contacts.push_back(to_contact_sample(r));
      if (r.kind == dem::ContactKind::flow_flow) continue;
      const double zd = v.z[r.i] / (c.output.bin_over_d * c.particles.d);
      const auto k = static_cast<std::size_t>(std::clamp(zd, 0.0, static_cast<double>(kBaseForceSlabs) - 0.5));
      slab_fx[k] += r.f[0];
    }
    base_force_slabs.add(slab_fx);
    if (field_bins > 0) {
      dem::slope_bin_sums(v.x, v.z, v.vx, v.radius, v.mass, L, field_bins, field_sums);
      fields.add(field_sums);
      if (c.output.fields_stress) {
        dem::slope_stress_sums(v.contacts, v.x, v.z, v.vx, v.mass, L, field_bins, field_sums);
        stress_fields.add(field_sums);
      }
    }
    profiles.add_sample({v.x, v.y, v.z, v.vx, v.vy, v.vz, v.radius, v.mass}, contacts);
    if (last_t >= 0 && v.t > last_t)
      base_energy.add_sample(e.base_work_on_flow - last_work, e.dissipation_fb() - last_diss, v.t - last_t);
    last_t = v.t;
    last_work = e.base_work_on_flow;
    last_diss = e.dissipation_fb();
  }

  std::string state() const {
    dem::detail::Writer w;
    w.str(profiles.state());
    w.str(base_energy.state());
    w.str(base_force_slabs.state());
    w.str(fields.state());
    if (c.output.fields_stress) w.str(stress_fields.state());  // absent from older checkpoints
    w.pod(last_t); w.pod(last_work); w.pod(last_diss); w.pod(hold_up);
    w.pod(chunks_checked); w.pod(target_met);
    w.str(error_log);
    return std::move(w.buf);
  }
  void restore_state(const std::string& bytes, const std::string& checkpoint) {
    const std::string what = "checkpoint " + checkpoint + " (averaging window)";
    dem::detail::Reader r;
    r.buf = bytes;
    r.path = checkpoint;
    profiles.restore_state(r.str(), what);
    base_energy.restore_state(r.str(), what);
    base_force_slabs.restore_state(r.str(), what);
    fields.restore_state(r.str(), what);
    if (c.output.fields_stress) stress_fields.restore_state(r.str(), what);
    last_t = r.pod<double>(); last_work = r.pod<double>(); last_diss = r.pod<double>();
    hold_up = r.pod<double>();
    chunks_checked = r.pod<std::uint64_t>(); target_met = r.pod<bool>();
    error_log = r.str();
    if (!r.at_end()) throw std::runtime_error(what + " is malformed");
  }

  const Case& c;
  double area, L;
  ProfileAccumulator profiles;
  BaseEnergyAccumulator base_energy;
  BlockAverager base_force_slabs;
  std::vector<double> slab_fx;          // per-sample scratch
  std::vector<ContactSample> contacts;  // per-sample scratch
  std::size_t field_bins;               // bins of x of the depth-averaged fields; 0: none
  BlockAverager fields;                 // their sums per bin (dem::slope_bin_sums)
  BlockAverager stress_fields;          // output.fields_stress: dem::slope_stress_sums per bin
  std::vector<double> field_sums;       // per-sample scratch
  double last_t = -1, last_work = 0, last_diss = 0;
  double hold_up = 0;  // particle volume per base area / d: the continuum's M, known exactly
  std::uint64_t chunks_checked = 0;
  bool target_met = false;
  std::string error_log =
      "# t_average (s), wall (s), largest standard error of u (sqrt(g d)) and T (g d) over bins with phi >= 0.1,\n"
      "# errors_converged: 1 once every column met the block length rule (before, the errors are lower bounds)\n"
      "t_average,wall_s,u_err_max,T_err_max,errors_converged\n";
};

// fields_mean.csv: the depth-averaged fields along x of the averaging window (steady state),
// with block-averaging standard errors, in the units of fields.csv.
std::string fields_mean_csv(const Case& c, const BlockAverager& sums, std::size_t bins, double L, double W,
                            double t_start_s, double window_s) {
  const double d = c.particles.d, g = 9.81, dx = L / static_cast<double>(bins), tau = std::sqrt(d / g);
  const BlockedEstimate e = sums.estimate([&](std::span<const double> m) {
    std::vector<double> out(4 * bins);
    for (std::size_t k = 0; k < bins; ++k) {
      const dem::SlopeField f = dem::slope_field(&m[dem::kSlopeSums * k], dx * W, d, g);
      out[4 * k] = f.h;
      out[4 * k + 1] = f.u_mean;
      out[4 * k + 2] = f.flux;
      out[4 * k + 3] = f.hold_up;
    }
    return out;
  });
  // a bin no particle visited has no error (0, and written so rather than NaN)
  const auto err = [&](std::size_t i) { return std::isfinite(e.error[i]) ? e.error[i] : 0.0; };
  std::string s = fmt::format(
      "# case: {}\n# model: dem\n# source: {}\n# code: basalt {}\n# averaged over t = {:.6g} to {:.6g} sqrt(d/g) "
      "after the start of the flow ({} samples); errors: block-averaging standard errors\n"
      "# units: x and h in d, u in sqrt(g d); h = 2 z_com of the bin, hold_up = particle volume per base area / d\n"
      "x_over_d,h_over_d,h_err,u_mean,u_err,flux,flux_err,hold_up_over_d,hold_up_err\n",
      c.name, c.source, code_version(), t_start_s / tau, (t_start_s + window_s) / tau, sums.samples());
  for (std::size_t k = 0; k < bins; ++k)
    s += fmt::format("{:.10g},{:.10g},{:.6g},{:.10g},{:.6g},{:.10g},{:.6g},{:.10g},{:.6g}\n",
                     (static_cast<double>(k) + 0.5) * dx / d, e.value[4 * k], err(4 * k), e.value[4 * k + 1],
                     err(4 * k + 1), e.value[4 * k + 2], err(4 * k + 2), e.value[4 * k + 3], err(4 * k + 3));
  return s;
}

// fields_stress_mean.csv: the terms of the depth-averaged x-momentum balance over the averaging
// window, per bin, with block-averaging standard errors, and the basal friction the base
// exerts, mu_b = -<tau_b>/<sigma_b> (units of fields_stress.csv).
std::string fields_stress_mean_csv(const Case& c, const BlockAverager& sums, std::size_t bins, double L, double W,
                                   double t_start_s, double window_s) {
  const double d = c.particles.d, g = 9.81, dx = L / static_cast<double>(bins), tau = std::sqrt(d / g);
  const double cos_theta = std::cos(c.flow.theta_deg * std::numbers::pi / 180.0);
  constexpr std::size_t kTerms = 6;
  const BlockedEstimate e = sums.estimate([&](std::span<const double> m) {
    std::vector<double> out(kTerms * bins);
    for (std::size_t k = 0; k < bins; ++k) {
      const dem::SlopeStress f =
          dem::slope_stress(&m[dem::kSlopeStressSums * k], dx * W, W, c.particles.density, d, g, cos_theta);
      const double t[kTerms] = {f.tau_b, f.sigma_b, f.sigma_b > 0 ? -f.tau_b / f.sigma_b : 0.0,
                                f.S_face, f.momentum_flux, f.S_hydrostatic};
      std::copy(t, t + kTerms, &out[kTerms * k]);
    }
    return out;
  });
  const auto err = [&](std::size_t i) { return std::isfinite(e.error[i]) ? e.error[i] : 0.0; };
  std::string s = fmt::format(
      "# case: {}\n# model: dem\n# source: {}\n# code: basalt {}\n# averaged over t = {:.6g} to {:.6g} sqrt(d/g) "
      "after the start of the flow ({} samples); errors: block-averaging standard errors\n"
      "# units: x in d (bin centre; S_face at the bin's upstream face, x - {:.6g} d), tau_b and sigma_b in "
      "rho_p g d, S_face, momentum_flux and S_hydrostatic in rho_p g d^2; mu_b = -tau_b/sigma_b "
      "(docs/dem-protocols.md, \"Stresses along the slope\")\n"
      "x_over_d,tau_b,tau_b_err,sigma_b,sigma_b_err,mu_b,mu_b_err,S_face,S_face_err,momentum_flux,"
      "momentum_flux_err,S_hydrostatic,S_hydrostatic_err\n",
      c.name, c.source, code_version(), t_start_s / tau, (t_start_s + window_s) / tau, sums.samples(), 0.5 * dx / d);
  for (std::size_t k = 0; k < bins; ++k) {
    s += fmt::format("{:.10g}", (static_cast<double>(k) + 0.5) * dx / d);
    for (std::size_t q = 0; q < kTerms; ++q)
      s += fmt::format(",{:.10g},{:.6g}", e.value[kTerms * k + q], err(kTerms * k + q));
    s += "\n";
  }
  return s;
}

// front.csv of a finite release from its fields.csv: per output time the downstream face of the
// last bin and the upstream face of the first whose hold-up exceeds threshold_over_d (a bin
// with a few saltating grains is not material); the schema of `basalt shallow`.
std::string front_csv(const Case& c, const fs::path& fields, double threshold_over_d) {
  const FieldsSeries f = read_fields_csv(fields);
  std::string out = fmt::format("# case: {}\n# model: dem\n# front and rear: faces of the outermost bins with a hold-up "
                                "above {} d\nt,x_front_over_d,x_rear_over_d\n",
                                c.name, threshold_over_d);
  for (std::size_t k = 0; k < f.t.size(); ++k) {
    double front = -1, rear = -1;
    front_and_rear(f.x[k], f.hold_up[k], threshold_over_d, front, rear);
    if (front >= 0) out += fmt::format("{:.10g},{:.10g},{:.10g}\n", f.t[k], front, rear);
  }
  return out;
}

// The finite release after its fill: run it to t_end or until it stops, then the files. The
// profiles of a uniform flow do not apply; fields.csv and front.csv are the results.
int finish_release(const Case& c, dem::Simulation& sim, const fs::path& out, const RunOptions& o,
                   std::chrono::steady_clock::time_point t0, bool resumed, const dem::ResumeInfo& resume_info) {
  const auto& rel = c.flow.release;
  const double m_mean = c.particles.density * derive(c).mean_particle_volume;
  const std::size_t n_start = sim.n_flow();
  const dem::ReleaseReport r = sim.run_release(rel.t_end, rel.stop_ke * m_mean * 9.81 * c.particles.d);
  if (o.progress && !o.on_progress) std::cerr << "\n";
  sim.save_checkpoint((out / "checkpoint.bin").string());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto st = sim.stats();
  const double tau = std::sqrt(c.particles.d / 9.81);
  JsonObject j = run_json(c, sim, dem::SteadyReport{}, st, wall);
  j.set("protocol", std::string("release"))
      .set("stopped", r.stopped)
      .set("t_release_end", r.t_end)
      .set("t_release_end_over_tau", r.t_end / tau)
      .set("n_left", static_cast<long long>(r.n_left))
      .set("n_at_start_of_this_run", static_cast<long long>(n_start))
      .set("resumed", resumed)
      .set("resumed_at", resumed ? resume_info.t : std::nan(""))
      .set("resumed_phase", resumed ? std::string(dem::to_string(resume_info.phase)) : std::string());
  write_file_atomically(out / "run.json", j.str());
  if (c.output.fields_bin_over_d > 0) write_file_atomically(out / "front.csv", front_csv(c, out / "fields.csv", 0.1));
  std::cout << fmt::format("dem  release {} at t = {:.2f} s ({:.1f} sqrt(d/g)) after the release, {} particles left -> {}\n",
                           r.stopped ? "stopped" : "ran to t_end", r.t_end, r.t_end / tau, r.n_left, out.string());
  return 0;
}

// What `basalt run` and `basalt hstop` set on their Simulation before resuming or filling: the
// scene tag of its checkpoints, the progress reports, the snapshots, the signal handlers.
void prepare_simulation(dem::Simulation& sim, const Case& c, const fs::path& out, const RunOptions& o) {
  sim.set_scene_tag(dem_scene_tag(c));
  if (o.progress)
    sim.set_progress(o.on_progress ? o.on_progress
                                   : dem::ProgressCallback([avg = c.dem.average_time](const dem::Progress& p) {
                                       print_progress(p, avg);
                                     }),
                     o.progress_every_s);
  sim.set_snapshots(dem_snapshots(c, out));
  dem::install_signal_handlers();
}

}  // namespace

int run_dem_case(const Case& c, const fs::path& out, const RunOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  fs::create_directories(out);
  const OutputDirLock lock(out);
  dem::Simulation sim(dem_material(c), dem_base(c), dem_flow(c), dem_run(c, out));
  prepare_simulation(sim, c, out, o);
  const fs::path checkpoint = out / "checkpoint.bin";
  const bool resumed = o.resume && fs::exists(checkpoint);
  dem::ResumeInfo resume_info;
  if (resumed) resume_info = sim.resume(checkpoint.string());
  if (resumed && resume_info.phase == dem::ProtocolPhase::hstop)
    throw std::runtime_error(checkpoint.string() + ": checkpoint of basalt hstop (phase hstop); basalt run "
                             "resumes only its own checkpoints: use another --out, or remove the file");
  if (resumed) report_resume(checkpoint, resume_info, c);
  sim.open_series((out / "series.csv").string(),
                  fmt::format("case: {}\nmodel: dem\ncode: basalt {}\nunits: SI (s, J, m, kg/s)",
                              c.name, code_version()),
                  /*continue_existing=*/resumed);
  const std::size_t field_bins =
      c.output.fields_bin_over_d > 0
          ? static_cast<std::size_t>(std::max(1L, std::lround(sim.L() / (c.output.fields_bin_over_d * c.particles.d))))
          : 0;
  if (field_bins > 0) {
    const auto sample_steps = static_cast<std::uint64_t>(sim.engine().run_spec().sample_every);
    const auto every = std::max<std::uint64_t>(
        1, static_cast<std::uint64_t>(std::llround(c.output.fields_interval / (c.dem.dt * static_cast<double>(sample_steps)))));
    sim.open_fields((out / "fields.csv").string(),
                    fmt::format("case: {}\nmodel: dem\nsource: {}\ncode: basalt {}\nunits: t in sqrt(d/g) from the "
                                "start of the flow, x and h in d, u in sqrt(g d); h = 2 z_com of the bin, "
                                "hold_up = particle volume per base area / d (docs/dem-protocols.md)",
                                c.name, c.source, code_version()),
                    field_bins, every * sample_steps, /*continue_existing=*/resumed);
    if (c.output.fields_stress)
      sim.open_fields_stress((out / "fields_stress.csv").string(),
                             fmt::format("case: {}\nmodel: dem\nsource: {}\ncode: basalt {}\nunits: t in sqrt(d/g) "
                                         "from the start of the flow, x in d (bin centre; S_face at its upstream "
                                         "face, x - {} d), tau_b and sigma_b in rho_p g d, S_face, momentum_flux "
                                         "and S_hydrostatic in rho_p g d^2 (docs/dem-protocols.md, \"Stresses "
                                         "along the slope\")",
                                         c.name, c.source, code_version(),
                                         0.5 * sim.L() / static_cast<double>(field_bins) / c.particles.d),
                             /*continue_existing=*/resumed);
  }
  // The energy ledger is read only while averaging (the base energy budget): not summed in the
  // fill and the approach to steady state.
  sim.engine().set_energy_tracking(false);
  std::string started_from = resumed ? "checkpoint" : "rest";
  std::optional<dem::Simulation::Placement> placed;
  if (c.dem.start == DemStart::state && c.flow.release.present())
    throw std::runtime_error("dem.start = \"state\" places a uniform layer; a finite release starts from its own block");
  if (c.dem.start == DemStart::state && !resumed) {
    // another run's particles, re-seated on this base (docs/dem-protocols.md)
    const Case sc = load_case((fs::path(c.dem.start_state_path) / "case.toml").string());
    dem::RunSpec sr = dem_run(sc, out);
    sr.checkpoint_path.clear();
    sr.checkpoint_interval = 0;
    dem::Simulation source(dem_material(sc), dem_base(sc), dem_flow(sc), sr);
    source.set_scene_tag(dem_scene_tag(sc));  // the state must be that case's
    source.resume((fs::path(c.dem.start_state_path) / "dem" / "state.bin").string());
    placed = sim.place_flow_of(source);
    started_from = "state";
  } else if (!resumed || resume_info.phase == dem::ProtocolPhase::settling) {
    // A checkpoint written while settling resumes the fill; the flow then starts as a fresh
    // run's would. Any later checkpoint continues the protocol where it stood.
    sim.fill();
    started_from = "rest";
    if (c.dem.start != DemStart::rest && !c.flow.release.present()) {
      const std::string used = start_flow(c, sim);
      if (!used.empty()) started_from = used;
    }
  }
  if (c.flow.release.present()) return finish_release(c, sim, out, o, t0, resumed, resume_info);
  const dem::SteadyReport steady = sim.run_to_steady();
  sim.engine().set_energy_tracking(true);
  const double t_flow_start = sim.protocol().t_flow_start;
  if (o.progress && !o.on_progress) std::cerr << "\n";

  const Box box{sim.L(), sim.W()};
  const Scales scales{c.particles.d, c.particles.density, 9.81};
  CoarseGrainSettings cgs;
  cgs.bin_width = c.output.bin_over_d;
  if (c.output.kernel_width_over_d > 0) {
    cgs.method = Averaging::gaussian_kernel;
    cgs.kernel_width = c.output.kernel_width_over_d;
  }
  AveragingWindow win(c, box, scales, cgs, field_bins);
  const auto observer = [&](const dem::SampleView& v) { win.add_sample(v, sim.engine().energy()); };
  // Averaging: the whole average_time, or, with a target error, in chunks until every bin's
  // standard errors of u and T are below it (average_time is then the bound). The window is
  // part of the checkpointed protocol: a run resumed inside it restores the accumulators and
  // goes on with the same samples and the same chunk checks as an uninterrupted run.
  const double dt = sim.engine().dt();
  const auto total_steps = static_cast<std::uint64_t>(std::llround(c.dem.average_time / dt));
  const auto chunk_steps = static_cast<std::uint64_t>(std::llround(std::max(0.5, 20 * c.dem.sample_interval) / dt));
  double averaged_before_resume = 0;
  if (steady.reached) {
    sim.begin_averaging();
    sim.set_observer_state([&win] { return win.state(); });
    if (resumed && resume_info.phase == dem::ProtocolPhase::averaging) {
      win.restore_state(sim.resumed_observer_state(), checkpoint.string());
      averaged_before_resume = static_cast<double>(sim.averaged_steps()) * dt;
    }
    // (without a target, one call: it also takes a sample owed by a checkpoint written inside
    // the window's last step, and goes on when average_time was raised for the resume)
    if (c.dem.target_error <= 0) sim.average_until(total_steps, observer, /*with_contacts=*/true);
    while (c.dem.target_error > 0 && !win.target_met && win.chunks_checked * chunk_steps < total_steps) {
      sim.average_until(std::min(total_steps, (win.chunks_checked + 1) * chunk_steps), observer,
                        /*with_contacts=*/true);
      ++win.chunks_checked;
      if (win.profiles.samples() < 16) continue;
      const auto cg_now = win.profiles.result();
      const double eu = largest_error(cg_now.errors.u, cg_now.profile.phi);
      const double eT = largest_error(cg_now.errors.T, cg_now.profile.phi);
      win.error_log += fmt::format("{:.6g},{:.6g},{:.6g},{:.6g},{}\n",
                                   static_cast<double>(sim.averaged_steps()) * dt,
                                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), eu,
                                   eT, cg_now.errors_converged ? 1 : 0);
      win.target_met = eu < c.dem.target_error && eT < c.dem.target_error;
    }
  }
  const double averaged = static_cast<double>(sim.averaged_steps()) * dt;
  const bool target_met = win.target_met;
  auto& profiles = win.profiles;
  auto& base_energy = win.base_energy;
  auto& base_force_slabs = win.base_force_slabs;
  const double hold_up = win.hold_up;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto st = sim.stats();
  sim.save_checkpoint(checkpoint.string());
  JsonObject rj = run_json(c, sim, steady, st, wall);
  rj.set("start", started_from);
  if (started_from == "profile") rj.set("start_profile", c.dem.start_profile);  // as the case wrote it
  if (placed)
    rj.set("start_state", c.dem.start_state)
        .set("start_state_scale_x", placed->scale_x)
        .set("start_state_scale_y", placed->scale_y)
        .set("start_state_shift_z_over_d", placed->shift_z / c.particles.d);
  rj.set("t_flow_start", t_flow_start)
      .set("time_to_steady", steady.t_steady - t_flow_start)
      .set("t_average", averaged)
      .set("target_error", c.dem.target_error)
      .set("target_error_met", target_met)
      .set("resumed", resumed)
      .set("resumed_at", resumed ? resume_info.t : std::nan(""))
      .set("resumed_phase", resumed ? std::string(dem::to_string(resume_info.phase)) : std::string())
      .set("protocol_restored", resumed && resume_info.protocol_restored)
      .set("averaged_before_resume", averaged_before_resume)
      .set("snapshots", static_cast<long long>(sim.snapshots().size()));
  write_file_atomically(out / "run.json", rj.str());
  if (c.dem.target_error > 0) write_file_atomically(out / "error_vs_time.csv", win.error_log);
  if (!steady.reached) {
    // The criterion is a trend below the tolerance held for a further steady_window: a last
    // trend below it means the hold had not ended yet.
    const bool below = steady.relative_change < c.dem.steady_tolerance;
    std::cerr << fmt::format(
        "basalt run: steady state not reached within t_max = {} s (last relative KE trend {:.3g}, {} the "
        "tolerance {}{}); no profile written. Raise dem.t_max and resume with --resume.\n",
        c.dem.t_max, steady.relative_change, below ? "below" : "above", c.dem.steady_tolerance,
        below ? fmt::format(", but not yet held for {} s", c.dem.steady_window) : std::string());
    return 1;
  }
  const auto cg = profiles.result();
  double h_b = std::nan("");
  std::string fit_note;
  VelocityProfileAnalysis va;
  try {
    va = analyse_velocity_profile(cg.profile, &cg.errors, c.flow.theta_deg);
    if (va.converged) h_b = va.h_b;
  } catch (const std::exception& e) {
    fit_note = e.what();
  }
  auto result = dem_model_result(cg, h_b);
  const OutputHeader header{c.name, "dem", c.source};
  write_file_atomically(out / "profile.csv", profile_csv(header, cg.profile, &cg.errors));
  JsonObject summary = summary_json(header, result, c.flow.theta_deg, sim.roughness().mean,
                                    c.flow.H_over_d, wall);
  const auto be = base_energy.result();
  // W_slip = -sum_k <F_x>_k u(z_k) / A in rho_p (g d)^1.5 (the profile's own error is not
  // propagated); Q_base = W_slip - D_base, the fluctuation-energy flux into the flow.
  const double u_unit = std::sqrt(scales.g * scales.d);
  const double power_unit = scales.rho_p * std::pow(scales.g * scales.d, 1.5);
  constexpr std::size_t kBaseForceSlabs = AveragingWindow::kBaseForceSlabs;
  std::vector<double> u_slab(kBaseForceSlabs);
  for (std::size_t k = 0; k < kBaseForceSlabs; ++k)
    u_slab[k] = continuum::interpolate(cg.profile.z, cg.profile.u, (static_cast<double>(k) + 0.5) * c.output.bin_over_d) * u_unit;
  const auto slip = base_force_slabs.estimate([&](std::span<const double> fx) {
    double w = 0;
    for (std::size_t k = 0; k < fx.size(); ++k) w -= fx[k] * u_slab[k];
    return std::vector<double>{w / box.area() / power_unit};
  });
  const double W_slip = slip.value[0], W_slip_err = slip.error[0];
  const double Q_base = W_slip - be.D_base;
  const double Q_base_err = std::hypot(W_slip_err, be.D_base_err);
  // The base carries the layer: its normal traction balances the weight per area, M cos theta,
  // always; its shear the drive M sin theta once the flow is steady (docs/coarse-graining-fields.md).
  const double th = c.flow.theta_deg * std::numbers::pi / 180.0;
  summary.set("P_base_over_weight", cg.P_base / (hold_up * std::cos(th)))
      .set("P_base_over_weight_err", cg.P_base_err / (hold_up * std::cos(th)))
      .set("tau_base_over_drive", cg.tau_base / (hold_up * std::sin(th)))
      .set("tau_base_over_drive_err", cg.tau_base_err / (hold_up * std::sin(th)));
  summary.set("hold_up", hold_up)
      .set("e_n", c.particles.restitution)
      .set("mu_pw", c.base.wall_friction)
      .set("Q_base", Q_base)
      .set("Q_base_err", Q_base_err)
      .set("D_base", be.D_base)
      .set("D_base_err", be.D_base_err)
      .set("W_slip", W_slip)
      .set("W_slip_err", W_slip_err)
      .set("W_base_total", be.W_base)
      .set("W_base_total_err", be.W_base_err)
      .set("mu_w", cg.mu_w)
      .set("samples", static_cast<long long>(cg.n_samples))
      .set("errors_converged", cg.errors_converged)
      .set("u_b1", va.u_b1)
      .set("u_b2", va.u_b2)
      .set("h_b_err", va.h_b_err)
      .set("fit_note", fit_note);
  write_file_atomically(out / "summary.json", summary.str());
  if (field_bins > 0)
    write_file_atomically(out / "fields_mean.csv",
                          fields_mean_csv(c, win.fields, field_bins, sim.L(), sim.W(),
                                          (steady.t_steady - t_flow_start), averaged));
  if (field_bins > 0 && c.output.fields_stress)
    write_file_atomically(out / "fields_stress_mean.csv",
                          fields_stress_mean_csv(c, win.stress_fields, field_bins, sim.L(), sim.W(),
                                                 (steady.t_steady - t_flow_start), averaged));
  if (c.output.plot) {
    std::string why;
    if (!plot_profiles({out / "profile.csv"}, out / "profile.png", c.name + ": DEM", &why))
      std::cerr << "basalt run: " << why << "\n";
  }
  std::cout << fmt::format(
      "dem  steady at t = {:.2f} s  h = {:.2f} d  u_b = {:.3f}  u_s = {:.3f}  {:.3g} particle-steps/s "
      "({} threads)  -> {}\n",
      steady.t_steady, cg.h, result.summary.u_b, result.summary.u_s, st.particle_steps_per_s,
      st.threads, out.string());
  return 0;
}

int run_hstop_case(const Case& c, const fs::path& out, const RunOptions& o) {
  fs::create_directories(out);
  const OutputDirLock lock(out);
  dem::Simulation sim(dem_material(c), dem_base(c), dem_flow(c), dem_run(c, out));
  prepare_simulation(sim, c, out, o);
  // A checkpoint of the fill or of h_stop itself resumes; one of `basalt run` (flowing or
  // steady) or without protocol state is refused: h_stop must start from its own fill.
  const fs::path checkpoint = out / "checkpoint.bin";
  const bool resumed = o.resume && fs::exists(checkpoint);
  if (resumed) {
    const dem::ResumeInfo r = sim.resume(checkpoint.string());
    if (r.phase != dem::ProtocolPhase::settling && r.phase != dem::ProtocolPhase::hstop)
      throw std::runtime_error(fmt::format(
          "{}: checkpoint in protocol phase {} (format version {}); basalt hstop resumes only its "
          "own checkpoints (phase settling or hstop): use another --out, or remove the file",
          checkpoint.string(), dem::to_string(r.phase), r.version));
    std::cerr << fmt::format("basalt hstop: resumed at t = {:.6g} s in phase {}{}\n", r.t,
                             dem::to_string(r.phase),
                             r.phase == dem::ProtocolPhase::hstop
                                 ? fmt::format(", theta = {:.4g} deg, {} stages done", sim.theta_deg(),
                                               sim.protocol().hstop_stages.size())
                                 : std::string());
  }
  sim.open_series((out / "series.csv").string(),
                  fmt::format("case: {}\nmodel: dem hstop\ncode: basalt {}", c.name, code_version()),
                  /*continue_existing=*/resumed);
  sim.engine().set_energy_tracking(false);  // h_stop reads only the kinetic energy
  if (!resumed || sim.protocol().phase == dem::ProtocolPhase::settling) sim.fill();
  const auto h = sim.run_hstop(dem::HstopSpec{c.hstop.hold_time, c.hstop.step_deg,
                                               c.hstop.ke_negligible, c.hstop.trend_tolerance});
  if (o.progress && !o.on_progress) std::cerr << "\n";
  std::string stages = "theta_deg,state,ke_start,ke_end,relative_change\n";
  for (const auto& s : h.stages)
    stages += fmt::format("{},{},{:.8g},{:.8g},{:.6g}\n", s.theta_deg, dem::to_string(s.state),
                          s.ke_start, s.ke_end, s.relative_change);
  write_file_atomically(out / "hstop_stages.csv", stages);
  JsonObject j;
  j.set("case", c.name)
      .set("code_version", code_version())
      .set("found", h.found)
      .set("theta_stop_deg", h.theta_stop_deg)
      .set("h_stop_over_d", h.h_stop_over_d)
      .set("stages", static_cast<long long>(h.stages.size()));
  write_file_atomically(out / "hstop.json", j.str());
  std::cout << fmt::format("hstop  found = {}  theta_stop = {:.2f} deg  h_stop = {:.2f} d\n",
                           h.found, h.theta_stop_deg, h.h_stop_over_d);
  return h.found ? 0 : 1;
}

}  // namespace basalt::coupling
