#include "basalt/dem/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

#include "basalt/dem/binary_io.hpp"

namespace basalt::dem {

namespace {
double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

const char* to_string(FlowState s) {
  switch (s) {
    case FlowState::accelerating: return "accelerating";
    case FlowState::steady: return "steady";
    case FlowState::decelerating: return "decelerating";
    case FlowState::stopped: return "stopped";
  }
  return "?";
}

const char* to_string(ProtocolPhase p) {
  switch (p) {
    case ProtocolPhase::none: return "none";
    case ProtocolPhase::settling: return "settling";
    case ProtocolPhase::flowing: return "flowing";
    case ProtocolPhase::steady: return "steady";
    case ProtocolPhase::hstop: return "hstop";
    case ProtocolPhase::averaging: return "averaging";
  }
  return "?";
}

namespace {

// The protocol state as stored in the checkpoint's extension, tagged and versioned on its
// own so that it can change without touching the engine's format.
constexpr char kProtocolTag[4] = {'P', 'R', 'O', 'T'};
// Version 2 added the h_stop state, 3 the scene tag, 4 the averaging window and its
// observer's state; versions 1 to 3 are still read.
constexpr std::uint32_t kProtocolVersion = 4;

std::string encode_protocol(const ProtocolState& p) {
  detail::Writer w;
  w.buf.append(kProtocolTag, sizeof(kProtocolTag));
  w.pod(kProtocolVersion);
  w.pod(p.phase);
  w.pod(p.settle_t_end); w.pod(p.settle_t_min); w.pod(p.settle_ke_stop); w.pod(p.settle_next_check);
  w.pod(p.settle_theta_deg);
  w.pod(p.t_flow_start); w.pod(p.next_sample_step);
  w.vec(p.sample_t); w.vec(p.sample_ke);
  w.pod(p.steady_measure);
  w.pod(p.below_since);
  w.pod(p.steady.reached); w.pod(p.steady.t_steady); w.pod(p.steady.relative_change); w.pod(p.steady.ke_mean);
  w.pod(static_cast<std::uint64_t>(p.snapshots.size()));
  for (const auto& s : p.snapshots) {
    w.pod(s.step);
    w.pod(s.t);
    w.str(s.file);
  }
  w.pod(static_cast<std::uint64_t>(p.hstop_stages.size()));
  for (const auto& st : p.hstop_stages) {
    w.pod(st.theta_deg); w.pod(st.state); w.pod(st.ke_start); w.pod(st.ke_end); w.pod(st.relative_change);
  }
  w.pod(p.hstop_ke_start);
  w.pod(p.hstop_theta_deg);
  w.pod(p.hstop_done);
  w.str(p.scene_tag);
  w.pod(p.average_start_step);
  w.pod(p.average_last_sample_step);
  w.str(p.observer_state);
  w.pod(p.release_ke_max);
  return std::move(w.buf);
}

// What the protocols index with or loop over, checked against the loaded engine.
void check_protocol(const ProtocolState& p, const Engine& e, const std::string& path) {
  const auto refuse = [&](const std::string& what) {
    throw std::runtime_error("checkpoint " + path + " is corrupted: the protocol state's " + what);
  };
  const std::uint64_t step = e.step_count();
  const auto finite = [](std::initializer_list<double> v) {
    for (double x : v)
      if (!std::isfinite(x)) return false;
    return true;
  };
  if (!finite({p.settle_t_end, p.settle_t_min, p.settle_ke_stop, p.t_flow_start, p.steady_measure, p.below_since,
               p.steady.t_steady, p.steady.relative_change, p.steady.ke_mean, p.hstop_ke_start}))
    refuse("times or energies (not finite)");
  for (double th : {p.settle_theta_deg, p.hstop_theta_deg})
    if (!(th >= 0 && th < 90)) refuse("slope " + std::to_string(th) + " deg");
  for (std::size_t k = 0; k < p.sample_t.size(); ++k)
    if (!finite({p.sample_t[k], p.sample_ke[k]})) refuse("kinetic-energy samples (not finite)");
  // sample and check steps lie ahead of the state, at most one sampling interval (a sample
  // owed by a checkpoint written inside its step is due now)
  const auto ahead = [&](std::uint64_t s) { return s <= step + 1000000000ULL; };
  if (!ahead(p.next_sample_step) || !ahead(p.settle_next_check)) refuse("next sample step");
  if (p.phase == ProtocolPhase::averaging &&
      !(p.average_start_step <= p.average_last_sample_step && p.average_last_sample_step <= step))
    refuse("averaging window (start " + std::to_string(p.average_start_step) + ", last sample " +
           std::to_string(p.average_last_sample_step) + ", state at step " + std::to_string(step) + ")");
}

ProtocolState decode_protocol(const std::string& bytes, const std::string& path) {
  detail::Reader r;
  r.buf = bytes;
  r.path = path;
  r.need(sizeof(kProtocolTag));
  if (std::memcmp(bytes.data(), kProtocolTag, sizeof(kProtocolTag)) != 0)
    throw std::runtime_error("checkpoint " + path + ": the protocol state is not basalt's");
  r.pos = sizeof(kProtocolTag);
  const auto version = r.pod<std::uint32_t>();
  if (version < 1 || version > kProtocolVersion)
    throw std::runtime_error("checkpoint " + path + " has protocol state version " +
                             std::to_string(version) + "; this basalt reads versions 1 to " +
                             std::to_string(kProtocolVersion));
  ProtocolState p;
  p.phase = r.pod<ProtocolPhase>();
  const ProtocolPhase last = version >= 4 ? ProtocolPhase::averaging
                             : version >= 2 ? ProtocolPhase::hstop
                                            : ProtocolPhase::steady;
  if (p.phase > last)
    throw std::runtime_error("checkpoint " + path + ": unknown protocol phase");
  p.settle_t_end = r.pod<double>(); p.settle_t_min = r.pod<double>();
  p.settle_ke_stop = r.pod<double>(); p.settle_next_check = r.pod<std::uint64_t>();
  p.settle_theta_deg = r.pod<double>();
  p.t_flow_start = r.pod<double>(); p.next_sample_step = r.pod<std::uint64_t>();
  r.vec(p.sample_t); r.vec(p.sample_ke);
  p.steady_measure = r.pod<double>();
  p.below_since = r.pod<double>();
  p.steady.reached = r.pod<bool>(); p.steady.t_steady = r.pod<double>();
  p.steady.relative_change = r.pod<double>(); p.steady.ke_mean = r.pod<double>();
  const auto n = r.pod<std::uint64_t>();
  for (std::uint64_t k = 0; k < n; ++k) {
    SnapshotEntry e;
    e.step = r.pod<std::uint64_t>();
    e.t = r.pod<double>();
    e.file = r.str();
    p.snapshots.push_back(std::move(e));
  }
  if (version >= 2) {
    const auto ns = r.pod<std::uint64_t>();
    for (std::uint64_t k = 0; k < ns; ++k) {
      HstopStage st;
      st.theta_deg = r.pod<double>();
      st.state = r.pod<FlowState>();
      if (st.state > FlowState::stopped)
        throw std::runtime_error("checkpoint " + path + ": unknown h_stop stage state");
      st.ke_start = r.pod<double>(); st.ke_end = r.pod<double>(); st.relative_change = r.pod<double>();
      p.hstop_stages.push_back(st);
    }
    p.hstop_ke_start = r.pod<double>();
    p.hstop_theta_deg = r.pod<double>();
    p.hstop_done = r.pod<bool>();
  }
  if (version >= 3) p.scene_tag = r.str();
  if (version >= 4) {
    p.average_start_step = r.pod<std::uint64_t>();
    p.average_last_sample_step = r.pod<std::uint64_t>();
    p.observer_state = r.str();
    p.release_ke_max = r.pod<double>();
  }
  if (!r.at_end() || p.sample_t.size() != p.sample_ke.size())
    throw std::runtime_error("checkpoint " + path + ": the protocol state is malformed");
  return p;
}

// Steps from now to `target` (0 when it is now: a sample owed by a resumed checkpoint).
std::uint64_t steps_until(const Engine& e, std::uint64_t target) {
  return target > e.step_count() ? target - e.step_count() : 0;
}

// Whether a sampling loop goes on: time is left before t_end, or the sample due at step
// `next` lies inside the current chunk (a checkpoint written inside that chunk resumes it and
// takes its sample whatever the time, as the uninterrupted run did).
bool time_left_or_sample_owed(const Engine& e, double t_end, std::uint64_t next, std::uint64_t chunk) {
  return e.time() < t_end || e.step_count() + chunk > next;
}

}  // namespace

std::size_t estimate_particle_count(const Material& m, double L, double W, double H, double phi) {
  const double v_mean = geometry::mean_particle_volume(m.d, m.size_spread);
  return static_cast<std::size_t>(std::lround(phi * L * W * H / v_mean));
}

double relative_trend(std::span<const double> t, std::span<const double> y) {
  const std::size_t n = t.size();
  if (n < 3) return 1e300;
  double mt = 0, my = 0;
  for (std::size_t i = 0; i < n; ++i) { mt += t[i]; my += y[i]; }
  mt /= static_cast<double>(n);
  my /= static_cast<double>(n);
  double sty = 0, stt = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sty += (t[i] - mt) * (y[i] - my);
    stt += (t[i] - mt) * (t[i] - mt);
  }
  if (stt <= 0 || my == 0) return 1e300;
  return std::abs(sty / stt) * (t[n - 1] - t[0]) / std::abs(my);
}

Simulation::Simulation(const Material& material, const BaseSpec& base, const FlowSpec& flow,
                       const RunSpec& run)
    : material_(material), base_spec_(base), flow_(flow), run_(run), theta_deg_(flow.theta_deg) {
  if (!(flow.theta_deg >= 0 && flow.theta_deg < 90))
    throw std::invalid_argument("flow.theta_deg must lie in [0, 90), got " + std::to_string(flow.theta_deg));
  if (!(flow.H_over_d > 0 && flow.L_over_d > 0 && flow.W_over_d > 0))
    throw std::invalid_argument("flow.H_over_d, L_over_d and W_over_d must be > 0");
  if (run.steady_blocks < 1)
    throw std::invalid_argument("run.steady_blocks must be >= 1, got " + std::to_string(run.steady_blocks));
  ChuteBase built = build_chute_base(material, base, flow, run.seed);
  roughness_ = built.roughness;
  second_roughness_ = built.second_roughness;
  second_from_ = built.second_from;
  lattice_spacing_ = built.lattice_spacing;
  base_report_ = std::move(built.report);
  engine_ = std::make_unique<Engine>(material, base, run, built.L, built.W, std::move(built.layer), built.flat,
                                     built.wall_z);
  engine_->set_theta_deg(theta_deg_);
  engine_->set_checkpoint_extension([this] {
    // The series rows up to this step must be on disk before the checkpoint that makes the
    // resumed run skip them: a run killed now would lose rows still in the stream's buffer.
    series_.flush();
    fields_.flush();
    if (proto_.phase == ProtocolPhase::averaging && observer_state_) proto_.observer_state = observer_state_();
    return encode_protocol(proto_);
  });
}

void Simulation::set_theta_deg(double theta) {
  theta_deg_ = theta;
  engine_->set_theta_deg(theta);
}

void Simulation::set_progress(ProgressCallback cb, double every_wall_s) {
  progress_ = std::move(cb);
  progress_every_ = every_wall_s;
}

void Simulation::open_series(const std::string& path, const std::string& comment, bool continue_existing) {
  // A resumed series keeps the rows before the checkpoint's step and writes that step's row
  // again when it is a sampling step: the interrupted run wrote it after the checkpoint, or
  // never (a signal checkpoint); the numbers are the same, from the same state.
  const std::uint64_t step = engine_->step_count();
  series_ = continue_existing ? SeriesWriter::continue_after(path, comment, engine_->time() - 0.5 * engine_->dt())
                              : SeriesWriter(path, comment);
  if (continue_existing && step > 0 && step % static_cast<std::uint64_t>(run_.sample_every) == 0)
    series_.write(*engine_);
}

void Simulation::open_fields(const std::string& path, const std::string& comment, std::size_t n_bins,
                             std::uint64_t every_steps, bool continue_existing) {
  const auto sample = static_cast<std::uint64_t>(run_.sample_every);
  if (n_bins == 0 || every_steps == 0 || every_steps % sample != 0)
    throw std::invalid_argument("open_fields: need bins and an interval that is a multiple of the sampling interval");
  fields_bins_ = n_bins;
  fields_every_ = every_steps;
  const double tau = std::sqrt(material_.d / run_.gravity);
  const double t_now = (engine_->time() - proto_.t_flow_start) / tau;
  fields_ = continue_existing
                ? SeriesWriter::continue_after(path, comment, t_now - 0.5 * engine_->dt() / tau, kFieldsColumns)
                : SeriesWriter(path, comment, kFieldsColumns);
  // as for the series: the rows of the checkpoint's step are written again
  if (continue_existing && fields_due()) write_fields_rows();
}

bool Simulation::fields_due() const {
  const ProtocolPhase ph = proto_.phase;
  return fields_every_ > 0 && engine_->step_count() % fields_every_ == 0 &&
         (ph == ProtocolPhase::flowing || ph == ProtocolPhase::steady || ph == ProtocolPhase::averaging);
}

void Simulation::write_fields_rows() {
  const Engine& e = *engine_;
  slope_bin_sums(e.x(), e.z(), e.vx(), e.radius(), e.mass(), e.L(), fields_bins_, fields_scratch_);
  const double d = material_.d, tau = std::sqrt(d / run_.gravity);
  const double dx = e.L() / static_cast<double>(fields_bins_);
  const double t = (e.time() - proto_.t_flow_start) / tau;
  std::string rows;
  char line[192];
  for (std::size_t k = 0; k < fields_bins_; ++k) {
    const SlopeField f = slope_field(&fields_scratch_[kSlopeSums * k], dx * e.W(), d, run_.gravity);
    std::snprintf(line, sizeof line, "%.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n", t, (static_cast<double>(k) + 0.5) * dx / d,
                  f.h, f.u_mean, f.flux, f.hold_up);
    rows += line;
  }
  fields_.write_rows(rows);
}

void Simulation::write_snapshot(const std::string& path, bool include_base) const {
  append_lammps_dump(path, *engine_, include_base);
}

void Simulation::set_snapshots(const SnapshotSpec& spec) {
  snapshot_spec_ = spec;
  snapshot_every_ = spec.interval > 0
                        ? static_cast<std::uint64_t>(std::max(1.0, std::round(spec.interval / engine_->dt())))
                        : 0;
  if (snapshot_every_ && !spec.dir.empty()) std::filesystem::create_directories(spec.dir);
}

// Called after every step (and before the first step of each advance, for a snapshot owed by
// a checkpoint written inside its step): only here is particle data formatted.
void Simulation::take_snapshot_if_due() {
  if (!snapshot_every_) return;
  const std::uint64_t step = engine_->step_count();
  if (step % snapshot_every_ != 0) return;
  if (!proto_.snapshots.empty() && proto_.snapshots.back().step >= step) return;  // already written
  write_snapshot_file();
}

void Simulation::write_snapshot_file() {
  const Engine& e = *engine_;
  const bool vtu = snapshot_spec_.format == SnapshotFormat::vtu;
  char name[64];
  std::snprintf(name, sizeof name, "snap_%09llu.%s", static_cast<unsigned long long>(e.step_count()),
                vtu ? "vtu" : "lammpstrj");
  const std::string dir = snapshot_spec_.dir.empty() ? std::string(".") : snapshot_spec_.dir;
  const std::string path = dir + "/" + name;
  detail::write_atomically(path, vtu ? vtu_snapshot(e, snapshot_spec_.include_base)
                                     : lammps_dump_frame(e, snapshot_spec_.include_base),
                           "snapshot");
  proto_.snapshots.push_back({e.step_count(), e.time(), name});
  if (vtu) detail::write_atomically(dir + "/snapshots.pvd", pvd_collection(proto_.snapshots), "snapshot collection");
}

void Simulation::save_checkpoint(const std::string& path) const { engine_->save_checkpoint(path); }

ResumeInfo Simulation::resume(const std::string& path) {
  engine_->load_checkpoint(path);
  // the checkpoint carries gravity: recover the slope angle from it (h_stop may have lowered it)
  const double* g = engine_->gravity();
  theta_deg_ = std::atan2(g[0], -g[2]) * 180.0 / std::numbers::pi;
  const std::string& ext = engine_->loaded_checkpoint_extension();
  // version 2 had no protocol state: the protocol starts over from this state (phase none)
  const std::string tag = proto_.scene_tag;
  proto_ = ext.empty() ? ProtocolState{} : decode_protocol(ext, path);
  check_protocol(proto_, *engine_, path);
  if (!proto_.scene_tag.empty() && !tag.empty() && proto_.scene_tag != tag) {
    // name the entries ("key=value", separated by "; ") that differ
    auto split = [](const std::string& t) {
      std::vector<std::string> v;
      for (std::size_t a = 0, b; a <= t.size(); a = b + 2) {
        b = t.find("; ", a);
        if (b == std::string::npos) b = t.size();
        v.push_back(t.substr(a, b - a));
      }
      return v;
    };
    const auto was = split(proto_.scene_tag), now = split(tag);
    std::string diff;
    for (std::size_t i = 0; i < std::max(was.size(), now.size()); ++i) {
      const std::string a = i < was.size() ? was[i] : "", b = i < now.size() ? now[i] : "";
      if (a != b) diff += (diff.empty() ? "" : ", ") + ("checkpoint " + a + " against " + b);
    }
    throw std::runtime_error("checkpoint " + path + " belongs to another scene (" + diff +
                             "): a checkpoint resumes only its own case; use another output "
                             "directory, or remove the checkpoint to start afresh");
  }
  if (proto_.scene_tag.empty()) proto_.scene_tag = tag;  // older checkpoints carry none
  // while settling, gravity is normal to the base: the slope is the one to tilt to afterwards
  if (proto_.phase == ProtocolPhase::settling) theta_deg_ = proto_.settle_theta_deg;
  if (proto_.phase == ProtocolPhase::hstop) theta_deg_ = proto_.hstop_theta_deg;
  ResumeInfo info;
  info.t = engine_->time();
  info.version = engine_->loaded_checkpoint_version();
  info.protocol_restored = !ext.empty();
  info.phase = proto_.phase;
  info.averaged_s = static_cast<double>(averaged_steps()) * engine_->dt();
  return info;
}

SampleView Simulation::view() const {
  const Engine& e = *engine_;
  SampleView v;
  v.t = e.time();
  v.step = e.step_count();
  v.L = e.L();
  v.W = e.W();
  v.x = e.x(); v.y = e.y(); v.z = e.z();
  v.vx = e.vx(); v.vy = e.vy(); v.vz = e.vz();
  v.wx = e.wx(); v.wy = e.wy(); v.wz = e.wz();
  v.radius = e.radius();
  v.mass = e.mass();
  v.id = e.id();
  if (type_scratch_.size() != e.size()) type_scratch_.assign(e.size(), 1);
  v.type = type_scratch_;
  v.base_x = e.base_layer().x;
  v.base_y = e.base_layer().y;
  v.base_z = e.base_layer().z;
  v.base_radius = e.base_layer().radius;
  v.flat_wall = e.has_flat_wall();
  v.contacts = e.contacts();
  return v;
}

RunStats Simulation::stats() const {
  const auto& p = engine_->performance();
  RunStats s;
  s.steps = engine_->step_count();
  s.n_flow = n_flow();
  s.n_base = n_base();
  s.wall_time_s = p.wall_time_s;
  s.particle_steps_per_s = p.wall_time_s > 0 ? static_cast<double>(p.particle_steps) / p.wall_time_s : 0;
  s.threads = run_.threads;
  s.rebuilds = p.rebuilds;
  s.max_approach_speed = p.max_approach_speed;
  s.impact_speed_exceeded = p.max_approach_speed > run_.max_impact_speed;
  return s;
}

void Simulation::report_progress(const std::string& phase, double t_end, bool force) {
  if (!progress_) return;
  const double now = wall_now();
  if (!force && now - last_progress_wall_ < progress_every_) return;
  last_progress_wall_ = now;
  Progress p;
  p.phase = phase;
  p.t = engine_->time();
  p.t_end = t_end;
  const double wall = now - phase_wall0_;
  const double steps = (p.t - phase_t0_) / engine_->dt();
  p.steps_per_s = wall > 0 ? steps / wall : 0;
  p.eta_s = p.steps_per_s > 0 ? (t_end - p.t) / engine_->dt() / p.steps_per_s : 0;
  p.steady = proto_.phase == ProtocolPhase::steady || proto_.phase == ProtocolPhase::averaging;
  p.steady_measure = proto_.steady_measure;
  if (phase == "steady") p.steady_expected_t = expected_steady_time();
  progress_(p);
}

void Simulation::advance(std::uint64_t steps, const std::string& phase, double t_end,
                         const Observer* obs, bool with_contacts) {
  if (phase != phase_) {
    phase_ = phase;
    phase_wall0_ = wall_now();
    phase_t0_ = engine_->time();
  }
  const auto every = static_cast<std::uint64_t>(run_.sample_every);
  take_snapshot_if_due();
  for (std::uint64_t s = 0; s < steps; ++s) {
    const bool sample = (engine_->step_count() + 1) % every == 0;
    if (sample && obs && with_contacts) engine_->request_contacts();
    engine_->step();
    take_snapshot_if_due();
    if (!sample) continue;
    if (series_.is_open()) series_.write(*engine_);
    if (fields_.is_open() && fields_due()) write_fields_rows();
    if (obs && *obs) (*obs)(view());
    report_progress(phase, t_end, false);
  }
}

void Simulation::fill() {
  if (flow_.is_release() && proto_.phase == ProtocolPhase::none) {
    fill_release_block();
    return;
  }
  if (proto_.phase == ProtocolPhase::settling) {  // resumed while settling
    settle_cut_and_tilt();
    return;
  }
  if (proto_.phase != ProtocolPhase::none)
    throw std::logic_error(std::string("fill: the box is already filled (protocol phase ") +
                           to_string(proto_.phase) + ")");
  Engine& e = *engine_;
  const double d = material_.d, L = e.L(), W = e.W(), H = flow_.H_over_d * d;
  // Estimate: a settled random packing (phi ~ 0.6) to H, plus 5% that the cut at H removes.
  const std::size_t n = estimate_particle_count(material_, L, W, H, 0.6 * 1.05);
  const double r_max = 0.5 * d * (1 + material_.size_spread);
  // Insert in a taller box at packing fraction ~0.3, where random insertion is easy.
  const double v_mean = geometry::mean_particle_volume(d, material_.size_spread);
  const double z_lo = r_max * 1.01, z_hi = z_lo + static_cast<double>(n) * v_mean / (0.3 * L * W);
  std::mt19937_64 rng(run_.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  // grid of side >= 2 r_max for the overlap test
  const int gx = std::max(1, static_cast<int>(L / (2 * r_max))), gy = std::max(1, static_cast<int>(W / (2 * r_max)));
  const int gz = std::max(1, static_cast<int>((z_hi - z_lo + 2 * r_max) / (2 * r_max)));
  std::vector<std::vector<std::uint32_t>> grid(static_cast<std::size_t>(gx) * gy * gz);
  std::vector<double> px, py, pz, pr;
  std::size_t tries = 0;
  while (px.size() < n) {
    if (++tries > 200 * n + 10000)
      throw std::runtime_error("fill: could not insert " + std::to_string(n) + " particles without overlap");
    const double r = 0.5 * d * (1 + material_.size_spread * (2 * u01(rng) - 1));
    const double x = u01(rng) * L, y = u01(rng) * W, z = z_lo + u01(rng) * (z_hi - z_lo);
    const int cx = std::min(gx - 1, static_cast<int>(x / L * gx)), cy = std::min(gy - 1, static_cast<int>(y / W * gy));
    const int cz = std::min(gz - 1, static_cast<int>((z - z_lo) / (2 * r_max)));
    bool ok = true;
    for (int dz = -1; dz <= 1 && ok; ++dz) {
      const int qz = cz + dz;
      if (qz < 0 || qz >= gz) continue;
      for (int dy = -1; dy <= 1 && ok; ++dy)
        for (int dx = -1; dx <= 1 && ok; ++dx) {
          const int qx = (cx + dx + gx) % gx, qy = (cy + dy + gy) % gy;
          for (std::uint32_t k : grid[static_cast<std::size_t>((qz * gy + qy) * gx + qx)]) {
            double ex = x - px[k], ey = y - py[k];
            const double ez = z - pz[k];
            ex -= L * std::round(ex / L);
            ey -= W * std::round(ey / W);
            if (ex * ex + ey * ey + ez * ez < (r + pr[k]) * (r + pr[k])) { ok = false; break; }
          }
        }
    }
    if (!ok) continue;
    grid[static_cast<std::size_t>((cz * gy + cy) * gx + cx)].push_back(static_cast<std::uint32_t>(px.size()));
    px.push_back(x); py.push_back(y); pz.push_back(z); pr.push_back(r);
  }
  for (std::size_t i = 0; i < n; ++i) e.add_particle(px[i], py[i], pz[i], pr[i]);
  // Settle with gravity normal to the base (no down-slope drive) for at least the free-fall
  // time, at most 20 s.
  e.set_theta_deg(0.0);
  ProtocolState& p = proto_;
  p.phase = ProtocolPhase::settling;
  p.settle_t_end = std::min(run_.t_max, e.time() + 20.0);
  p.settle_t_min = e.time() + std::sqrt(2.0 * (z_hi - z_lo) / run_.gravity);
  p.settle_ke_stop = run_.settle_ke_per_particle * static_cast<double>(n);
  p.settle_next_check = e.step_count() + static_cast<std::uint64_t>(run_.sample_every);
  p.settle_theta_deg = theta_deg_;
  settle_cut_and_tilt();
}

// The rest of fill(): what a checkpoint written while settling resumes.
void Simulation::settle_cut_and_tilt() {
  Engine& e = *engine_;
  ProtocolState& p = proto_;
  const auto chunk = static_cast<std::uint64_t>(run_.sample_every);
  while (time_left_or_sample_owed(e, p.settle_t_end, p.settle_next_check, chunk)) {
    advance(steps_until(e, p.settle_next_check), "settle", p.settle_t_end, nullptr, false);
    if (e.time() > p.settle_t_min && e.kinetic_energy() < p.settle_ke_stop) break;
    p.settle_next_check += chunk;
  }
  const double H = flow_.H_over_d * material_.d;
  e.remove_particles_if([&](std::size_t i) { return e.z()[i] > H; });
  set_theta_deg(p.settle_theta_deg);
  begin_flowing();
  report_progress("settle", p.settle_t_end, true);
}

// The block of a finite release, settled on its own: the same base in a periodic box as long
// as the block (a whole number of lattice columns, so that the settled block sits on this base
// in registry), its particles then placed over [release_from, release_to) of this box. The
// block's end faces are those of a periodic packing, cut: a gate lifted at once. Not
// checkpointed while it settles (a resume settles it again, the same way).
void Simulation::fill_release_block() {
  if (base_spec_.kind == BaseKind::random)
    throw std::invalid_argument("a finite release needs a lattice or flat base (a random base offers no "
                                "registry for the block settled on its own)");
  const double d = material_.d;
  const double period = lattice_spacing_ > 0 ? lattice_spacing_ : d;
  const double x0 = std::round(flow_.release_from_over_d * d / period) * period;
  FlowSpec bf = flow_;
  bf.L_over_d = (flow_.release_to_over_d - flow_.release_from_over_d);
  bf.release_from_over_d = bf.release_to_over_d = bf.outflow_from_over_d = 0;
  BaseSpec bb = base_spec_;
  bb.second_from_over_d = -1;
  RunSpec br = run_;
  br.checkpoint_interval = 0;
  br.checkpoint_path.clear();
  Simulation block(material_, bb, bf, br);
  if (std::abs(block.W() - engine_->W()) > 1e-9 * engine_->W() ||
      (lattice_spacing_ > 0 && std::abs(block.lattice_spacing_ - lattice_spacing_) > 1e-12 * lattice_spacing_))
    throw std::logic_error("fill_release_block: the block's base is not this base's lattice");
  if (x0 + block.L() > flow_.outflow_from_over_d * d || (second_from_ > 0 && x0 + block.L() > second_from_))
    throw std::invalid_argument("the release block must end before the outflow (and on the first stretch)");
  block.fill();
  Engine& e = *engine_;
  const Engine& b = block.engine();
  for (std::size_t i = 0; i < b.size(); ++i) {
    e.add_particle(b.x()[i] + x0, b.y()[i], b.z()[i], b.radius()[i]);
    e.set_velocity(e.size() - 1, b.vx()[i], b.vy()[i], b.vz()[i]);
    e.set_angular_velocity(e.size() - 1, b.wx()[i], b.wy()[i], b.wz()[i]);
  }
  set_theta_deg(flow_.theta_deg);
  begin_flowing();
  if (fields_.is_open() && fields_due()) write_fields_rows();  // the block at the release, t = 0
}

// Particles that reached the outflow leave the box. A particle within 1 d of the box's upstream
// end came around the periodic seam (or the rear of the release reached the box's start):
// either way the scene is no longer a finite release on an open incline.
void Simulation::remove_outflow() {
  Engine& e = *engine_;
  const double x_out = flow_.outflow_from_over_d * material_.d, guard = material_.d;
  for (std::size_t i = 0; i < e.size(); ++i)
    if (e.x()[i] < guard)
      throw SimulationError("finite release: particle id " + std::to_string(e.id()[i]) + " at x = " +
                                  std::to_string(e.x()[i] / material_.d) + " d reached the upstream end of the box "
                                  "(x < 1 d): start the block further downstream (release_from_over_d)",
                              "");
  e.remove_particles_if([&](std::size_t i) { return e.x()[i] >= x_out; });
}

ReleaseReport Simulation::run_release(double t_end, double ke_stop_per_particle) {
  Engine& e = *engine_;
  ProtocolState& p = proto_;
  if (!flow_.is_release() || p.phase != ProtocolPhase::flowing)
    throw std::logic_error("run_release: a finite release after fill()");
  const auto chunk = static_cast<std::uint64_t>(run_.sample_every);
  const double t_stop = p.t_flow_start + t_end;
  ReleaseReport rep;
  // At each sampling step: the outflow, then the stop test; then the steps to the next one. A
  // checkpoint written inside a sampling step resumes before that step's pass, as it should;
  // one written at another step resumes with the steps to the next sampling step.
  for (;;) {
    if (e.step_count() % chunk == 0) {
      remove_outflow();
      const double ke = e.size() > 0 ? e.kinetic_energy() / static_cast<double>(e.size()) : 0.0;
      p.release_ke_max = std::max(p.release_ke_max, ke);
      if (e.size() == 0 || (p.release_ke_max > 100 * ke_stop_per_particle && ke < ke_stop_per_particle)) {
        rep.stopped = true;
        break;
      }
    }
    if (e.time() >= t_stop - 0.5 * e.dt()) break;
    const std::uint64_t to_next = chunk - e.step_count() % chunk;
    advance(to_next, "release", t_stop, nullptr, false);
  }
  rep.t_end = e.time() - p.t_flow_start;
  rep.n_left = e.size();
  report_progress("release", t_stop, true);
  return rep;
}

void Simulation::begin_flowing() {
  proto_.phase = ProtocolPhase::flowing;
  proto_.t_flow_start = engine_->time();
  reset_detector();
}

void Simulation::reset_detector() {
  ProtocolState& p = proto_;
  p.next_sample_step = engine_->step_count() + static_cast<std::uint64_t>(run_.sample_every);
  p.sample_t.clear();
  p.sample_ke.clear();
  p.steady_measure = 0;
  p.below_since = -1;
  p.steady = SteadyReport{};
}


// One KE sample of the detector: keep the last `window` samples (the test's span), and once the
// span is full test the criterion. True when steady.
bool steady_sample(ProtocolState& p, double t, double ke, std::size_t window, double steady_window,
                   double tolerance, double dt_sample) {
  p.sample_t.push_back(t);
  p.sample_ke.push_back(ke);
  if (p.sample_t.size() > window) {  // (a checkpoint of a longer span may hold more than one extra)
    const auto drop = static_cast<std::ptrdiff_t>(p.sample_t.size() - window);
    p.sample_t.erase(p.sample_t.begin(), p.sample_t.begin() + drop);
    p.sample_ke.erase(p.sample_ke.begin(), p.sample_ke.begin() + drop);
  }
  if (p.sample_t.size() < window) return false;
  p.steady_measure = relative_trend(p.sample_t, p.sample_ke);
  if (p.steady_measure >= tolerance) {
    p.below_since = -1;
    return false;
  }
  // One window that passes is not enough: the test is repeated at every sample, and a slowly
  // accelerating flow (time scale of seconds) passes it now and then by chance when its
  // fluctuations flatten the fitted line for a moment (the default case did so at t = 7.8 s and
  // then gained 7 % in mass flux). The criterion must hold at every sample for a further window.
  if (p.below_since < 0) p.below_since = t;
  if (t - p.below_since < steady_window - 0.5 * dt_sample) return false;
  p.phase = ProtocolPhase::steady;
  p.steady.reached = true;
  p.steady.t_steady = t;
  p.steady.relative_change = p.steady_measure;
  double m = 0;
  for (double k : p.sample_ke) m += k;
  p.steady.ke_mean = m / static_cast<double>(window);
  return true;
}

bool Simulation::take_steady_sample(std::size_t window) {
  const Engine& e = *engine_;
  proto_.next_sample_step += static_cast<std::uint64_t>(run_.sample_every);
  const bool steady = steady_sample(proto_, e.time(), e.kinetic_energy(), window, run_.steady_window,
                                    run_.steady_tolerance, static_cast<double>(run_.sample_every) * e.dt());
  if (proto_.steady_measure > 0 && std::isfinite(proto_.steady_measure)) {
    measure_history_.emplace_back(e.time(), std::log(proto_.steady_measure));
    const double oldest = e.time() - run_.steady_window;
    std::size_t drop = 0;
    while (drop < measure_history_.size() && measure_history_[drop].first < oldest) ++drop;
    measure_history_.erase(measure_history_.begin(), measure_history_.begin() + static_cast<std::ptrdiff_t>(drop));
  }
  return steady;
}

double Simulation::expected_steady_time() const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double hold = run_.steady_window;
  if (proto_.below_since >= 0) return proto_.below_since + hold;
  if (measure_history_.size() < 8) return nan;
  // least-squares slope of ln(measure) against t over the last window
  double st = 0, sy = 0, stt = 0, sty = 0;
  for (const auto& [t, y] : measure_history_) { st += t; sy += y; stt += t * t; sty += t * y; }
  const double n = static_cast<double>(measure_history_.size());
  const double den = n * stt - st * st;
  if (!(den > 0)) return nan;
  const double slope = (n * sty - st * sy) / den;
  if (!(slope < 0)) return nan;  // not decaying: no estimate
  const auto& [t_now, y_now] = measure_history_.back();
  return t_now + (std::log(run_.steady_tolerance) - y_now) / slope + hold;
}

SteadyReport Simulation::run_to_steady() {
  Engine& e = *engine_;
  ProtocolState& p = proto_;
  if (p.phase == ProtocolPhase::settling)
    throw std::logic_error("run_to_steady: the fill is still settling (call fill() to finish it)");
  // e.g. resumed after steady state
  if (p.phase == ProtocolPhase::steady || p.phase == ProtocolPhase::averaging) return p.steady;
  if (p.phase == ProtocolPhase::none) begin_flowing();
  // Another protocol advanced the flow since the detector's last sample (say average() or
  // run_hstop() in between): its window would span a gap, so it starts afresh from here.
  if (e.step_count() > p.next_sample_step) reset_detector();
  const auto chunk = static_cast<std::uint64_t>(run_.sample_every);
  const double dt_sample = static_cast<double>(chunk) * e.dt();
  // The fit spans steady_blocks windows; the hold (in steady_sample) stays one window.
  const double span = static_cast<double>(run_.steady_blocks) * run_.steady_window;
  const auto window = static_cast<std::size_t>(std::max(3.0, std::round(span / dt_sample)) + 1);
  bool steady = false;
  while (!steady && time_left_or_sample_owed(e, run_.t_max, p.next_sample_step, chunk)) {
    advance(steps_until(e, p.next_sample_step), "steady", run_.t_max, nullptr, false);
    steady = take_steady_sample(window);
  }
  SteadyReport rep = p.steady;
  if (!rep.reached) rep.relative_change = p.steady_measure;
  report_progress("steady", run_.t_max, true);
  return rep;
}

void Simulation::average(double window, const Observer& obs, bool with_contacts) {
  const auto steps = static_cast<std::uint64_t>(std::llround(window / engine_->dt()));
  advance(steps, "average", engine_->time() + window, &obs, with_contacts);
  report_progress("average", engine_->time(), true);
}

void Simulation::begin_averaging() {
  ProtocolState& p = proto_;
  if (p.phase == ProtocolPhase::averaging) return;  // resumed inside the window: it goes on
  if (p.phase != ProtocolPhase::steady)
    throw std::logic_error(std::string("begin_averaging: the flow is not steady (protocol phase ") +
                           to_string(p.phase) + ")");
  p.phase = ProtocolPhase::averaging;
  p.average_start_step = p.average_last_sample_step = engine_->step_count();
  p.observer_state.clear();
}

std::uint64_t Simulation::averaged_steps() const {
  return proto_.phase == ProtocolPhase::averaging ? engine_->step_count() - proto_.average_start_step : 0;
}

void Simulation::average_until(std::uint64_t steps, const Observer& obs, bool with_contacts) {
  ProtocolState& p = proto_;
  if (p.phase != ProtocolPhase::averaging) throw std::logic_error("average_until: call begin_averaging() first");
  const Engine& e = *engine_;
  const std::uint64_t end = p.average_start_step + steps;
  const Observer sample = [&](const SampleView& v) {
    obs(v);
    p.average_last_sample_step = v.step;
  };
  // Owed by a checkpoint written inside a sampling step (before the protocol took the sample):
  // the engine's checkpoint carries that step's contact records, so the sample is the same.
  const auto every = static_cast<std::uint64_t>(run_.sample_every);
  const std::uint64_t now = e.step_count();
  if (now > p.average_last_sample_step && now % every == 0 && now <= end) sample(view());
  if (end > now) advance(end - now, "average", e.time() + static_cast<double>(end - now) * e.dt(), &sample, with_contacts);
  report_progress("average", e.time(), true);
}

HstopResult Simulation::run_hstop(const HstopSpec& spec) {
  Engine& e = *engine_;
  ProtocolState& p = proto_;
  const auto chunk = static_cast<std::uint64_t>(run_.sample_every);
  const auto hold_chunks = static_cast<std::size_t>(std::max(3.0, std::round(spec.hold_time / (static_cast<double>(chunk) * e.dt()))));
  const double n = static_cast<double>(std::max<std::size_t>(1, e.size()));
  const double ke_unit = e.total_mass() / n * run_.gravity * material_.d * n;  // N m g d
  // A stage's state lives in proto_ (sample_t / sample_ke, next_sample_step), so that a
  // checkpoint written during a hold resumes it.
  const auto begin_stage = [&] {
    p.sample_t.clear();
    p.sample_ke.clear();
    p.hstop_ke_start = e.kinetic_energy();
    p.hstop_theta_deg = theta_deg_;
    p.next_sample_step = e.step_count() + chunk;
  };
  if (p.phase != ProtocolPhase::hstop) {
    p.phase = ProtocolPhase::hstop;
    p.hstop_stages.clear();
    p.hstop_done = false;
    begin_stage();
  }
  while (!p.hstop_done && time_left_or_sample_owed(e, run_.t_max, p.next_sample_step, chunk) &&
         theta_deg_ > 0) {
    while (p.sample_t.size() < hold_chunks &&
           time_left_or_sample_owed(e, run_.t_max, p.next_sample_step, chunk)) {
      advance(steps_until(e, p.next_sample_step), "hstop", run_.t_max, nullptr, false);
      p.sample_t.push_back(e.time());
      p.sample_ke.push_back(e.kinetic_energy());
      p.next_sample_step += chunk;
    }
    HstopStage st;
    st.theta_deg = theta_deg_;
    st.ke_start = p.hstop_ke_start;
    st.ke_end = e.kinetic_energy();
    // Trend over the second half of the hold (the first half relaxes from the previous angle).
    const auto& ts = p.sample_t;
    const auto& ke = p.sample_ke;
    const std::size_t h = ts.size() / 2;
    st.relative_change = relative_trend(std::span<const double>(ts.data() + h, ts.size() - h),
                                        std::span<const double>(ke.data() + h, ke.size() - h));
    const double slope_sign = (ke.back() - ke[h]);
    if (st.ke_end < spec.ke_negligible * ke_unit) st.state = FlowState::stopped;
    else if (st.relative_change < spec.trend_tolerance) st.state = FlowState::steady;
    else st.state = slope_sign > 0 ? FlowState::accelerating : FlowState::decelerating;
    p.hstop_stages.push_back(st);
    if (st.state == FlowState::stopped) {
      p.hstop_done = true;
      break;
    }
    set_theta_deg(theta_deg_ - spec.step_deg);
    begin_stage();
  }
  HstopResult res;
  res.stages = p.hstop_stages;
  if (p.hstop_done) {
    res.found = true;
    res.theta_stop_deg = p.hstop_stages.back().theta_deg;
    res.h_stop = 2.0 * e.z_center_of_mass();
    res.h_stop_over_d = res.h_stop / material_.d;
  }
  return res;
}

}  // namespace basalt::dem
