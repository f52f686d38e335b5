#include "basalt/dem/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

#include "basalt/dem/binary_io.hpp"
#include "simulation_internal.hpp"

namespace basalt::dem {

using detail::decode_protocol;
using detail::encode_protocol;
using detail::check_protocol;
using detail::steps_until;
using detail::time_left_or_sample_owed;
using detail::wall_now;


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

std::size_t estimate_particle_count(const Material& m, double L, double W, double H, double phi) {
  const double v_mean = geometry::mean_particle_volume(m.d, m.size_spread);
  return static_cast<std::size_t>(std::lround(phi * L * W * H / v_mean));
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

void Simulation::open_fields_stress(const std::string& path, const std::string& comment, bool continue_existing) {
  if (fields_bins_ == 0) throw std::invalid_argument("open_fields_stress: open_fields first");
  if (engine_->L() / static_cast<double>(fields_bins_) < (1.0 + material_.size_spread) * material_.d)
    throw std::invalid_argument("open_fields_stress: bins narrower than the largest particle (a contact would "
                                "cross two faces)");
  const double tau = std::sqrt(material_.d / run_.gravity);
  const double t_now = (engine_->time() - proto_.t_flow_start) / tau;
  fields_stress_ = continue_existing ? SeriesWriter::continue_after(path, comment, t_now - 0.5 * engine_->dt() / tau,
                                                                    kFieldsStressColumns)
                                     : SeriesWriter(path, comment, kFieldsStressColumns);
  // as for fields.csv: the rows of the checkpoint's step are written again, from the contact
  // records the checkpoint carries (that step recorded them: its rows were due)
  if (continue_existing && fields_due()) write_fields_stress_rows();
}

void Simulation::write_fields_stress_rows() {
  const Engine& e = *engine_;
  slope_stress_sums(e.contacts(), e.x(), e.z(), e.vx(), e.mass(), e.L(), fields_bins_, fields_stress_scratch_);
  const double d = material_.d, tau = std::sqrt(d / run_.gravity);
  const double dx = e.L() / static_cast<double>(fields_bins_);
  const double t = (e.time() - proto_.t_flow_start) / tau;
  const double cos_theta = std::cos(theta_deg_ * std::numbers::pi / 180.0);
  std::string rows;
  char line[256];
  for (std::size_t k = 0; k < fields_bins_; ++k) {
    const SlopeStress f = slope_stress(&fields_stress_scratch_[kSlopeStressSums * k], dx * e.W(), e.W(),
                                       material_.density, d, run_.gravity, cos_theta);
    std::snprintf(line, sizeof line, "%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n", t,
                  (static_cast<double>(k) + 0.5) * dx / d, f.tau_b, f.sigma_b, f.S_face, f.momentum_flux,
                  f.S_hydrostatic);
    rows += line;
  }
  fields_stress_.write_rows(rows);
}

bool Simulation::fields_due(std::uint64_t steps_ahead) const {
  const ProtocolPhase ph = proto_.phase;
  return fields_every_ > 0 && (engine_->step_count() + steps_ahead) % fields_every_ == 0 &&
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
    if ((sample && obs && with_contacts) || (fields_stress_.is_open() && fields_due(1)))
      engine_->request_contacts();
    engine_->step();
    take_snapshot_if_due();
    if (!sample) continue;
    if (series_.is_open()) series_.write(*engine_);
    if (fields_.is_open() && fields_due()) write_fields_rows();
    if (fields_stress_.is_open() && fields_due()) write_fields_stress_rows();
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
Simulation::Placement Simulation::place_flow_of(const Simulation& source) {
  if (proto_.phase != ProtocolPhase::none)
    throw std::logic_error("place_flow_of: the box is already filled");
  if (source.proto_.phase == ProtocolPhase::none || source.proto_.phase == ProtocolPhase::settling)
    throw std::invalid_argument("place_flow_of: the source has no flowing layer (it is still settling)");
  const Material& a = material_;
  const Material& b = source.material_;
  if (a.d != b.d || a.size_spread != b.size_spread || a.density != b.density)
    throw std::invalid_argument("place_flow_of: the source's particles differ (d, size spread or density)");
  Engine& e = *engine_;
  const Engine& s = *source.engine_;
  Placement p;
  p.scale_x = e.L() / s.L();
  p.scale_y = e.W() / s.W();
  // stretched, a packing opens gaps the layer closes under gravity; squeezed, its contacts would
  // overlap by the squeeze, far beyond their elastic overlap
  auto fits = [](double scale) { return scale >= 1 - 1e-9 && scale <= 1.05; };
  if (!fits(p.scale_x) || !fits(p.scale_y))
    throw std::invalid_argument("place_flow_of: this box (" + std::to_string(e.L()) + " x " + std::to_string(e.W()) +
                                " m) must be the source's (" + std::to_string(s.L()) + " x " + std::to_string(s.W()) +
                                " m) or up to 5 % larger along x and y");
  // The shift that makes the layer's lowest contact with this base just touch: over every flow
  // particle above a base sphere (horizontal distance below the sum of radii, nearest periodic
  // image), the least gap z - (z_b + sqrt((r + R)^2 - dxy^2)), on a flat base z - r; the layer
  // moves by minus it.
  const BaseLayer& base = e.base_layer();
  const double L = e.L(), W = e.W();
  double least_gap = std::numeric_limits<double>::infinity();
  std::vector<double> x(s.size()), y(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    x[i] = std::fmod(s.x()[i] * p.scale_x + L, L);
    y[i] = std::fmod(s.y()[i] * p.scale_y + W, W);
    const double reach = s.radius()[i] + base.radius;
    for (std::size_t k = 0; k < base.size(); ++k) {
      double dx = x[i] - base.x[k], dy = y[i] - base.y[k];
      dx -= L * std::round(dx / L);
      dy -= W * std::round(dy / W);
      const double h2 = dx * dx + dy * dy;
      if (h2 >= reach * reach) continue;
      least_gap = std::min(least_gap, s.z()[i] - (base.z[k] + std::sqrt(reach * reach - h2)));
    }
    if (base.size() == 0) least_gap = std::min(least_gap, s.z()[i] - s.radius()[i]);  // the flat base, z = 0
  }
  if (!std::isfinite(least_gap)) throw std::invalid_argument("place_flow_of: no flow particle lies over this base");
  p.shift_z = -least_gap;
  for (std::size_t i = 0; i < s.size(); ++i) {
    e.add_particle(x[i], y[i], s.z()[i] + p.shift_z, s.radius()[i]);
    e.set_velocity(e.size() - 1, s.vx()[i], s.vy()[i], s.vz()[i]);
    e.set_angular_velocity(e.size() - 1, s.wx()[i], s.wy()[i], s.wz()[i]);
  }
  set_theta_deg(flow_.theta_deg);
  begin_flowing();
  return p;
}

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

}  // namespace basalt::dem
