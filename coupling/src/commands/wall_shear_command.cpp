// `basalt wall-shear`: the rheometer with walls, its case file, its profiles from each wall and
// its outputs (wall_shear_command.hpp; docs/dem-wall-shear.md).
#include "basalt/coupling/wall_shear_command.hpp"

#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "../io/case_sections.hpp"
#include "../io/toml_section.hpp"
#include "basalt/continuum/profile.hpp"
#include "basalt/coupling/output.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/dem/binary_io.hpp"
#include "basalt/dem/engine.hpp"

namespace basalt::coupling {

namespace fs = std::filesystem;
using toml_input::Section;

namespace {

WallShearCase read_wall_shear(const toml::table& root, const std::string& file, std::string_view text) {
  const toml_input::Doc doc{file, toml_input::split_lines(text)};
  const Section top(doc, &root, "", 1);
  top.only({"name", "particles", "base", "wall_shear"});
  WallShearCase c;
  c.source = file;
  const auto name = top.string("name");
  if (!name || name->empty()) top.fail_missing("name", "the case name, a non-empty string");
  c.name = *name;
  const Section particles = top.table("particles", true, "table [particles] (d, density, ...)");
  c.particles = case_sections::read_particles_section(particles);
  const Section base = top.table("base", true, "table [base]: the base both walls are made of");
  c.base = case_sections::read_base_section(base);
  if (base.has("stretch")) base.fail("stretch", "not allowed: the walls are one base each");
  const Section s = top.table("wall_shear", true, "table [wall_shear] with pressure and mu");
  s.only({"pressure", "mu", "gravity_deg", "particles", "L_over_d", "W_over_d", "insert_fraction", "initial_wall_speed", "t_hold",
          "lid_mass_over_grains", "servo_speed", "t_develop", "t_average", "sample_interval", "dt", "max_impact_speed",
          "skin_over_d", "seed", "checkpoint_interval"});
  dem::WallShearSpec& p = c.spec;
  auto in = [&](const char* key, double& v, double lo, double hi, const char* what) {
    if (auto x = s.number(key)) {
      if (!(*x > lo && *x <= hi)) s.fail(key, fmt::format("must be in ({}, {}] {}", lo, hi, what));
      v = *x;
    }
  };
  p.pressure = s.required_number("pressure", "the normal stress on the lid in Pa, > 0");
  if (!(p.pressure > 0 && p.pressure <= 1e7)) s.fail("pressure", "must be in (0, 1e7] Pa");
  p.friction_ratio = s.required_number("mu", "the shear stress over the normal stress pulling the lid, tan(theta) of a chute");
  if (!(p.friction_ratio > 0 && p.friction_ratio < 2)) s.fail("mu", "must be in (0, 2)");
  if (auto i = s.integer("particles")) {
    if (*i < 50 || *i > 200000) s.fail("particles", "must be an integer in [50, 200000]");
    p.particles = static_cast<int>(*i);
  }
  if (auto x = s.number("gravity_deg")) {
    if (!(*x >= 0 && *x <= 60)) s.fail("gravity_deg", "must be in [0, 60] (the slope gravity is tilted by; leave it out for none)");
    p.gravity_deg = *x;
  }
  in("L_over_d", p.L_over_d, 0, 1000, "(mean diameters)");
  in("W_over_d", p.W_over_d, 0, 1000, "(mean diameters)");
  in("insert_fraction", p.insert_fraction, 0, 0.35, "(random insertion without overlap)");
  if (auto x = s.number("initial_wall_speed")) {
    if (!(*x >= 0 && *x <= 100)) s.fail("initial_wall_speed", "must be in [0, 100] m/s");
    p.initial_wall_speed = *x;
  }
  in("lid_mass_over_grains", p.lid_mass_over_grains, 0, 100, "(the lid's mass over the grains')");
  in("servo_speed", p.servo_speed, 0, 10, "m/s");
  if (auto x = s.number("t_hold")) {
    if (!(*x >= 0 && *x <= 1e4)) s.fail("t_hold", "must be in [0, 1e4] s");
    p.t_hold = *x;
  }
  if (auto x = s.number("t_develop")) {
    if (!(*x >= 0 && *x <= 1e4)) s.fail("t_develop", "must be in [0, 1e4] s");
    p.t_develop = *x;
  }
  if (!(p.t_develop >= p.t_hold))
    s.fail(s.has("t_hold") ? "t_hold" : "t_develop",
           fmt::format("t_hold = {} s must not exceed t_develop = {} s (the lid is released before samples are kept)",
                       p.t_hold, p.t_develop));
  in("t_average", p.t_average, 0, 1e4, "s");
  in("sample_interval", p.sample_interval, 0, 1e4, "s");
  if (!(p.sample_interval * 20 <= p.t_average))
    s.fail(s.has("sample_interval") ? "sample_interval" : "t_average",
           fmt::format("t_average = {} s must hold at least 20 samples of sample_interval = {} s (the block errors "
                       "need them)", p.t_average, p.sample_interval));
  in("dt", p.dt, 0, 1e-3, "s");
  if (auto x = s.number("checkpoint_interval")) {
    if (!(*x >= 0 && *x <= 1e4)) s.fail("checkpoint_interval", "must be in [0, 1e4] s (0: a checkpoint at the end only)");
    c.checkpoint_interval = *x;
  }
  in("skin_over_d", p.skin_over_d, 0, 1, "(mean diameters)");
  if (auto i = s.integer("seed")) {
    if (*i < 0) s.fail("seed", "must be an integer >= 0");
    p.seed = static_cast<std::uint64_t>(*i);
  }
  // The chute cases' rule: the shortest collision, two of the smallest grains meeting at the
  // largest expected impact speed (the grains strike the bumps of a slipping wall), lasts
  // kMinStepsPerContact steps at least.
  double& impact = p.max_impact_speed;
  in("max_impact_speed", impact, 0.1, 30, "m/s (the largest relative impact speed the time step must resolve)");
  const auto& m = c.particles;
  const double t_c = hertz_contact_time((1.0 - m.size_spread) * m.d, m.density, m.youngs_modulus, m.poisson_ratio, impact);
  if (t_c / p.dt < kMinStepsPerContact)
    s.fail(s.has("dt") ? "dt" : "max_impact_speed",
           fmt::format("dt = {} s resolves a collision of the smallest grains at {} m/s (t_c = {:.4g} s) in {:.3g} "
                       "steps; it needs at least {}, so dt <= {:.4g} s",
                       p.dt, impact, t_c, t_c / p.dt, kMinStepsPerContact, t_c / kMinStepsPerContact));
  return c;
}

// Channels of the lid's series: U, Z, the grains' force on the lid (x, z) and on the bottom (x, z).
constexpr std::size_t kLidChannels = 6;

// One wall's basal state as the chute's summary takes it: the lowest slab (z = 0.5 d) of the
// profile from that wall.
struct WallState {
  double u_b, u_b_err, gammadot_b, gammadot_b_err, T_b, T_b_err, phi_b, phi_b_err, l_s, l_s_err, s, s_err;
};
WallState wall_state(const CoarseGrainedProfile& cg) {
  const auto& p = cg.profile;
  const auto& e = cg.errors;
  WallState w{};
  w.u_b = p.u[0], w.u_b_err = e.u[0];
  w.gammadot_b = p.gammadot[0], w.gammadot_b_err = e.gammadot[0];
  w.T_b = p.T[0], w.T_b_err = e.T[0];
  w.phi_b = p.phi[0], w.phi_b_err = e.phi[0];
  w.l_s = w.u_b / w.gammadot_b;
  w.l_s_err = std::abs(w.l_s) * std::hypot(w.u_b_err / w.u_b, w.gammadot_b_err / w.gammadot_b);
  w.s = w.u_b / std::sqrt(w.T_b);
  w.s_err = std::abs(w.s) * std::hypot(w.u_b_err / w.u_b, 0.5 * w.T_b_err / w.T_b);
  return w;
}

void set_wall(JsonObject& j, const std::string& prefix, const WallState& w) {
  j.set(prefix + "u_b", w.u_b).set(prefix + "u_b_err", w.u_b_err)
      .set(prefix + "gammadot_b", w.gammadot_b).set(prefix + "gammadot_b_err", w.gammadot_b_err)
      .set(prefix + "T_b", w.T_b).set(prefix + "T_b_err", w.T_b_err)
      .set(prefix + "phi_b", w.phi_b).set(prefix + "phi_b_err", w.phi_b_err)
      .set(prefix + "l_s", w.l_s).set(prefix + "l_s_err", w.l_s_err)
      .set(prefix + "u_b_over_sqrt_T_b", w.s).set(prefix + "u_b_over_sqrt_T_b_err", w.s_err);
}

// Mean of a profile column over the rows in the middle third of the gap (the bulk, away from
// both walls), with the mean of their errors (neighbouring rows are correlated: not reduced).
std::pair<double, double> middle_mean(const CoarseGrainedProfile& cg, const std::vector<double>& col,
                                      const std::vector<double>& err, double gap) {
  double sum = 0, esum = 0;
  int n = 0;
  for (std::size_t k = 0; k < cg.profile.size(); ++k)
    if (cg.profile.z[k] >= gap / 3.0 && cg.profile.z[k] <= 2.0 * gap / 3.0) {
      sum += col[k];
      esum += err[k];
      ++n;
    }
  return n > 0 ? std::pair{sum / n, esum / n} : std::pair{std::nan(""), std::nan("")};
}

}  // namespace

WallShearCase parse_wall_shear_case(std::string_view text, const std::string& source_name) {
  return read_wall_shear(toml_input::parse_document(text, source_name), source_name, text);
}

WallShearCase load_wall_shear_case(const std::string& path) {
  return parse_wall_shear_case(toml_input::read_input_file(path), path);
}

namespace {
CoarseGrainSettings wall_profile_settings(std::size_t n_points) {
  CoarseGrainSettings s;  // the chute's: slabs of 1 d from the wall's apparent surface
  s.n_points = n_points;
  return s;
}
}  // namespace

WallShearProfiles::WallShearProfiles(double L, double W, const Scales& scales, std::size_t n_points)
    : L_(L), W_(W), n_points_(n_points), bottom_(Box{L, W}, scales, wall_profile_settings(n_points)), top_(Box{L, W}, scales, wall_profile_settings(n_points)) {}

void WallShearProfiles::add(const dem::WallShearFrame& f) {
  const std::size_t N = f.z.size();
  // the bottom's frame is the cell's
  contacts_.clear();
  for (const auto& c : f.contacts) {
    ContactSample s;
    s.i = c.i;
    s.force = {c.force[0], c.force[1], c.force[2]};
    s.branch = {c.branch[0], c.branch[1], c.branch[2]};
    s.base = c.partner == dem::WallShearPartner::bottom;
    contacts_.push_back(s);
  }
  bottom_.add_sample(ParticleSample{f.x, f.y, f.z, f.vx, f.vy, f.vz, f.radius, f.mass}, contacts_);
  // the lid's: turned over about y and moving with the lid
  x_.resize(N), z_.resize(N), vx_.resize(N), vz_.resize(N);
  for (std::size_t i = 0; i < N; ++i) {
    x_[i] = L_ - f.x[i];
    if (x_[i] >= L_) x_[i] -= L_;
    z_[i] = f.lid_z - f.z[i];
    vx_[i] = f.lid_speed - f.vx[i];
    vz_[i] = f.lid_z_speed - f.vz[i];
  }
  for (std::size_t k = 0; k < contacts_.size(); ++k) {
    ContactSample& s = contacts_[k];
    s.force = {-s.force[0], s.force[1], -s.force[2]};
    s.branch = {-s.branch[0], s.branch[1], -s.branch[2]};
    s.base = f.contacts[k].partner == dem::WallShearPartner::lid;
  }
  top_.add_sample(ParticleSample{x_, f.y, z_, vx_, f.vy, vz_, f.radius, f.mass}, contacts_);
}

std::string WallShearProfiles::state() const {
  dem::detail::Writer w;
  w.pod(L_), w.pod(W_), w.pod(static_cast<std::uint64_t>(n_points_));
  w.str(bottom_.state());
  w.str(top_.state());
  return std::move(w.buf);
}

std::unique_ptr<WallShearProfiles> WallShearProfiles::from_state(const std::string& bytes, const Scales& scales,
                                                                 const std::string& what) {
  dem::detail::Reader r;
  r.buf = bytes;
  r.path = what;
  const auto L = r.pod<double>(), W = r.pod<double>();
  const auto n_points = r.pod<std::uint64_t>();
  if (!(L > 0 && W > 0 && L < 1e6 && W < 1e6) || n_points == 0 || n_points > 100000)
    throw std::runtime_error(what + " is malformed (the cell's box or rows)");
  auto p = std::make_unique<WallShearProfiles>(L, W, scales, static_cast<std::size_t>(n_points));
  p->bottom_.restore_state(r.str(), what);
  p->top_.restore_state(r.str(), what);
  if (!r.at_end()) throw std::runtime_error(what + " is malformed");
  return p;
}

int wall_shear_command(const WallShearCase& c, const fs::path& out, bool quiet, bool resume) {
  fs::create_directories(out);
  OutputDirLock lock(out);
  dem::install_signal_handlers();
  const dem::Material material = dem_material(c.particles);
  const dem::BaseSpec base = dem_base(c.base);
  const Scales scales{c.particles.d, c.particles.density, 9.81};
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_ptr<WallShearProfiles> profiles;
  const double total = c.spec.t_develop + c.spec.t_average;
  double next_report = 0;
  // the checkpoint carries the profiles' accumulators (absent before the first kept sample)
  const fs::path checkpoint = out / "checkpoint.bin";
  dem::WallShearCheckpoints ckpt;
  ckpt.path = checkpoint.string();
  ckpt.interval = c.checkpoint_interval;
  ckpt.resume = resume;
  ckpt.save = [&] { return profiles ? profiles->state() : std::string(); };
  ckpt.restore = [&](const std::string& bytes) {
    if (!bytes.empty())
      profiles = WallShearProfiles::from_state(bytes, scales, "checkpoint " + checkpoint.string() + " (wall profiles)");
    if (!quiet) std::cerr << fmt::format("wall-shear {}: resumed from {}\n", c.name, checkpoint.string());
  };
  const auto result = dem::run_wall_shear(
      material, base, c.spec,
      [&](const dem::WallShearFrame& f) {
        // rows up to the lid's apparent surface at the first kept sample, and two beyond it (the
        // gap breathes with the servo); the slabs past the gap come out empty and are dropped
        if (!profiles) {
          profiles = std::make_unique<WallShearProfiles>(f.L, f.W, scales,
                                                         static_cast<std::size_t>(std::ceil(f.lid_z / c.particles.d)) + 2);
        }
        profiles->add(f);
      },
      [&](double t) {
        if (quiet || t < next_report) return;
        next_report = t + 0.1 * total;
        std::cerr << fmt::format("wall-shear {}: t = {:.2f} of {:.2f} s\n", c.name, t, total);
      },
      ckpt);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!profiles) throw std::runtime_error("wall shear: no sample was kept");
  const auto bottom = profiles->bottom(), top = profiles->top();

  const double A = result.L * result.W, d = c.particles.d, rho = c.particles.density;
  BlockAverager lid(kLidChannels);
  double t_sum = 0, tt_sum = 0, tu_sum = 0, u_sum = 0, max_overlap = 0;
  std::size_t kept = 0;
  for (const auto& r : result.series) {
    max_overlap = std::max(max_overlap, r.max_overlap);
    if (r.t < c.spec.t_develop - 0.5 * c.spec.dt) continue;
    const double row[kLidChannels] = {r.lid_speed, r.lid_z, r.lid_force[0], r.lid_force[2], r.bottom_force[0], r.bottom_force[2]};
    lid.add(row);
    t_sum += r.t, tt_sum += r.t * r.t, tu_sum += r.t * r.lid_speed, u_sum += r.lid_speed;
    ++kept;
  }
  // the wall speed's drift over the averaging window, relative to its mean (least-squares slope)
  const double n = static_cast<double>(kept);
  const double slope = (n * tu_sum - t_sum * u_sum) / (n * tt_sum - t_sum * t_sum);
  const double U_trend = slope * c.spec.t_average / (u_sum / n);
  const BlockedEstimate e = lid.estimate([&](std::span<const double> m) {
    return std::vector<double>{m[0], m[1] / d, m[3] / A, -m[5] / A, -m[2] / m[3], m[4] / -m[5]};
  });
  const double gap = e.value[1];

  JsonObject j;
  j.set("case", c.name).set("model", std::string("dem_wall_shear")).set("source", c.source)
      .set("code_version", code_version())
      .set("units", std::string("pressures in Pa, wall_speed in m/s; lengths in d; the walls' states as the chute's "
                                "basal state: velocities in sqrt(g d), gammadot in sqrt(g/d), T in g d (g = 9.81 "
                                "m/s^2, a unit: the cell has no gravity)"));
  j.set("pressure", c.spec.pressure).set("mu", c.spec.friction_ratio)
      .set("gravity_deg", c.spec.gravity_deg >= 0 ? c.spec.gravity_deg : std::nan(""))
      .set("pressure_over_rho_g_d", c.spec.pressure / (rho * 9.81 * d))
      .set("particles", static_cast<long long>(c.spec.particles)).set("L_over_d", result.L / d)
      .set("W_over_d", result.W / d).set("base_kind", std::string(to_string(c.base.kind)))
      .set("R_a", result.roughness).set("R_a_stddev", result.roughness_stddev).set("size_ratio", c.base.size_ratio)
      .set("wall_friction", c.base.wall_friction).set("wall_restitution", c.base.restitution)
      .set("initial_wall_speed", c.spec.initial_wall_speed).set("t_hold", c.spec.t_hold)
      .set("t_develop", c.spec.t_develop).set("t_average", c.spec.t_average)
      .set("sample_interval", c.spec.sample_interval).set("dt", c.spec.dt)
      .set("lid_mass_over_grains", c.spec.lid_mass_over_grains).set("servo_speed", c.spec.servo_speed)
      .set("seed", static_cast<long long>(c.spec.seed)).set("samples", static_cast<long long>(profiles->samples()))
      .set("steps", static_cast<long long>(result.steps)).set("rebuilds", static_cast<long long>(result.rebuilds))
      .set("wall_time_s", wall);
  const char* lid_names[] = {"wall_speed", "gap_over_d", "P_lid", "P_bottom", "mu_lid", "mu_bottom"};
  bool converged = true;
  for (std::size_t k = 0; k < kLidChannels; ++k) {
    j.set(lid_names[k], e.value[k]).set(std::string(lid_names[k]) + "_err", e.error[k]);
    converged = converged && e.plateau[k];
  }
  j.set("wall_speed_over_sqrt_g_d", e.value[0] / std::sqrt(9.81 * d)).set("wall_speed_trend", U_trend);
  const auto [I, I_err] = middle_mean(bottom, bottom.profile.I, bottom.errors.I, gap);
  const auto [phi, phi_err] = middle_mean(bottom, bottom.profile.phi, bottom.errors.phi, gap);
  const auto [mu, mu_err] = middle_mean(bottom, bottom.profile.mu, bottom.errors.mu, gap);
  j.set("bulk_I", I).set("bulk_I_err", I_err).set("bulk_phi", phi).set("bulk_phi_err", phi_err)
      .set("bulk_mu", mu).set("bulk_mu_err", mu_err);
  const WallState wb = wall_state(bottom), wt = wall_state(top);
  set_wall(j, "bottom_", wb);
  set_wall(j, "top_", wt);
  // both walls are the same lattice: their mean is the measurement, their difference a check
  auto mean = [](double a, double ea, double b, double eb) { return std::pair{0.5 * (a + b), 0.5 * std::hypot(ea, eb)}; };
  WallState w{};
  std::tie(w.u_b, w.u_b_err) = mean(wb.u_b, wb.u_b_err, wt.u_b, wt.u_b_err);
  std::tie(w.gammadot_b, w.gammadot_b_err) = mean(wb.gammadot_b, wb.gammadot_b_err, wt.gammadot_b, wt.gammadot_b_err);
  std::tie(w.T_b, w.T_b_err) = mean(wb.T_b, wb.T_b_err, wt.T_b, wt.T_b_err);
  std::tie(w.phi_b, w.phi_b_err) = mean(wb.phi_b, wb.phi_b_err, wt.phi_b, wt.phi_b_err);
  std::tie(w.l_s, w.l_s_err) = mean(wb.l_s, wb.l_s_err, wt.l_s, wt.l_s_err);
  std::tie(w.s, w.s_err) = mean(wb.s, wb.s_err, wt.s, wt.s_err);
  set_wall(j, "wall_", w);
  j.set("walls_u_b_difference_sigma", std::abs(wb.u_b - wt.u_b) / std::hypot(wb.u_b_err, wt.u_b_err))
      .set("walls_T_b_difference_sigma", std::abs(wb.T_b - wt.T_b) / std::hypot(wb.T_b_err, wt.T_b_err));
  j.set("errors_converged", converged && bottom.errors_converged && top.errors_converged)
      .set("max_overlap_over_radius", max_overlap);
  write_file_atomically(out / "wall_shear.json", j.str());
  write_file_atomically(out / "profile_bottom.csv", profile_csv(OutputHeader{c.name, "dem_wall_shear_bottom", c.source},
                                                                bottom.profile, &bottom.errors));
  write_file_atomically(out / "profile_top.csv", profile_csv(OutputHeader{c.name, "dem_wall_shear_top", c.source},
                                                             top.profile, &top.errors));
  std::string csv = fmt::format("# case: {}\n# model: dem_wall_shear\n# source: {}\n# code: basalt {}\n", c.name,
                                c.source, code_version());
  csv += "# units: t in s, wall_speed in m/s, gap in d; forces of the grains on each wall over P A\n";
  csv += "t,wall_speed,gap_over_d,lid_fx,lid_fz,bottom_fx,bottom_fz,kinetic_energy,max_overlap\n";
  const double PA = c.spec.pressure * A;
  for (const auto& r : result.series)
    csv += fmt::format("{:.6g},{:.8g},{:.8g},{:.6g},{:.6g},{:.6g},{:.6g},{:.8g},{:.4g}\n", r.t, r.lid_speed, r.lid_z / d,
                       r.lid_force[0] / PA, r.lid_force[2] / PA, r.bottom_force[0] / PA, r.bottom_force[2] / PA,
                       r.kinetic_energy, r.max_overlap);
  write_file_atomically(out / "series.csv", csv);
  if (!quiet)
    std::cout << fmt::format("wall-shear {}: R_a = {:.3f}  mu = {:.4f}  P = {:.0f} Pa  U = {:.3f} +- {:.3f} m/s (trend "
                             "{:+.1f} %)  gap = {:.2f} d  bulk I = {:.3f}  wall u_b = {:.3f} +- {:.3f}  T_b = {:.3f}  "
                             "l_s = {:.3f}  ({:.0f} s) -> {}\n",
                             c.name, result.roughness, c.spec.friction_ratio, c.spec.pressure, e.value[0], e.error[0],
                             100.0 * U_trend, gap, I, w.u_b, w.u_b_err, w.T_b, w.l_s, wall, out.string());
  return 0;
}

}  // namespace basalt::coupling
