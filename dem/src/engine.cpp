// The DEM engine: set-up (pair types, time-step check, overlap bounds), scene editing, health
// checks and diagnostics. The neighbour lists are in neighbour_list.cpp, the force loop in
// force_loop.cpp, velocity Verlet in integration.cpp.
#include "basalt/dem/engine.hpp"

#include <numbers>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <limits>
#include <sstream>

#include "basalt/dem/simd.hpp"
#include "engine_internal.hpp"

namespace basalt::dem {

using detail::reversed;

namespace {

volatile std::sig_atomic_t g_stop_flag = 0;
extern "C" void basalt_dem_on_signal(int) { g_stop_flag = 1; }

inline std::uint64_t base_key(std::uint32_t flow_id, std::uint32_t base_index) {
  return (std::uint64_t{flow_id} << 32) | base_index;
}
inline std::uint64_t ordered_key(std::uint32_t a, std::uint32_t b) {
  return (std::uint64_t{a} << 32) | b;
}
inline bool nonzero(const TangentialHistory& h) {
  return h.xi[0] != 0.0 || h.xi[1] != 0.0 || h.xi[2] != 0.0 || h.k_t != 0.0;
}

using HistoryMap = std::vector<std::pair<std::uint64_t, TangentialHistory>>;

TangentialHistory find_history(const HistoryMap& map, std::uint64_t key) {
  auto it = std::lower_bound(map.begin(), map.end(), key,
                             [](const auto& e, std::uint64_t k) { return e.first < k; });
  return (it != map.end() && it->first == key) ? it->second : TangentialHistory{};
}

/// Flow-flow history keyed by the ordered pair (listing id, partner id): found as listed, or
/// reversed when it was listed under the partner.
TangentialHistory find_history_oriented(const HistoryMap& map, std::uint32_t a, std::uint32_t b) {
  auto find = [&](std::uint64_t key, TangentialHistory& out) {
    auto it = std::lower_bound(map.begin(), map.end(), key,
                               [](const auto& e, std::uint64_t k) { return e.first < k; });
    if (it == map.end() || it->first != key) return false;
    out = it->second;
    return true;
  };
  TangentialHistory h;
  if (find(ordered_key(a, b), h)) return h;
  if (find(ordered_key(b, a), h)) return reversed(h);
  return TangentialHistory{};
}

}  // namespace

std::string material_problem(const Material& m, const std::string& where) {
  using L = MaterialLimits;
  std::ostringstream why;
  auto outside = [&](const char* name, double v, double lo, double hi, const char* unit,
                     const char* reason) {
    if (v >= lo && v <= hi) return false;
    why << where << name << " = " << v << " " << unit << " is outside [" << lo << ", " << hi
        << "] " << unit << " (" << reason << ")";
    return true;
  };
  if (outside("d", m.d, L::d_min, L::d_max, "m", L::d_reason) ||
      outside("density", m.density, L::density_min, L::density_max, "kg/m^3", L::density_reason) ||
      outside("youngs_modulus", m.youngs_modulus, L::E_min, L::E_max, "Pa", L::E_reason) ||
      outside("friction", m.friction, 0.0, L::friction_max, "", L::friction_reason))
    return why.str();
  return {};
}

void install_signal_handlers() {
  std::signal(SIGINT, basalt_dem_on_signal);
  std::signal(SIGTERM, basalt_dem_on_signal);
}
bool stop_requested() { return g_stop_flag != 0; }
void request_stop() { g_stop_flag = 1; }
void clear_stop_request() { g_stop_flag = 0; }

// ------------------------------------------------------------------------------------------
Engine::Engine(const Material& material, const BaseSpec& base, const RunSpec& run, double L,
               double W, BaseLayer base_layer, bool flat_wall, double wall_z)
    : material_(material), base_spec_(base), run_(run), L_(L), W_(W),
      base_(std::move(base_layer)), flat_wall_(flat_wall), wall_z_(flat_wall ? wall_z : 0.0) {
  std::ostringstream why;
  if (const std::string bad = material_problem(material); !bad.empty())
    throw std::invalid_argument(bad);
  if (!(material.poisson_ratio > -1.0 && material.poisson_ratio < 0.5))
    throw std::invalid_argument("poisson_ratio must lie in (-1, 0.5)");
  if (!(material.size_spread >= 0 && material.size_spread < 1))
    throw std::invalid_argument("size_spread must lie in [0, 1)");
  if (!(run.dt > 0) || !std::isfinite(run.dt)) throw std::invalid_argument("dt must be finite and > 0");
  if (!(std::isfinite(L) && std::isfinite(W) && L > 0 && W > 0))
    throw std::invalid_argument("box L and W must be finite and > 0");
  if (run.threads < 1 || run.threads > 64) throw std::invalid_argument("threads must lie in [1, 64]");
  if (run.sample_every < 1 || run.check_every < 1)
    throw std::invalid_argument("sample_every and check_every must be >= 1");
  setup_pair_types();
  simd_ = resolve_simd_level(run.simd);
  select_simd_ = simd_;
  r_max_ = 0.5 * material.d * (1.0 + material.size_spread);
  skin_ = run.skin_over_d * material.d;
  const double cutoff = 2.0 * r_max_ + skin_;
  if (L < 3.0 * cutoff || W < 3.0 * cutoff) {
    why << "box " << L << " x " << W << " m is smaller than 3 neighbour cells of "
        << cutoff << " m (3 x (largest diameter + skin)); periodic images would be ambiguous";
    throw std::invalid_argument(why.str());
  }
  // Bin the base once: it never moves (the base never moves).
  if (!base_.x.empty()) {
    const double cs = r_max_ + base_.radius + skin_;
    base_nx_ = static_cast<int>(L / cs);
    base_ny_ = static_cast<int>(W / cs);
    if (base_nx_ < 3) base_nx_ = 1;  // a 3x3 stencil needs >= 3 cells to visit each once
    if (base_ny_ < 3) base_ny_ = 1;
    const std::size_t nc = static_cast<std::size_t>(base_nx_ * base_ny_);
    base_cell_start_.assign(nc + 1, 0);
    std::vector<std::uint32_t> cell(base_.size());
    for (std::size_t b = 0; b < base_.size(); ++b) {
      double bx = base_.x[b] - L * std::floor(base_.x[b] / L);
      double by = base_.y[b] - W * std::floor(base_.y[b] / W);
      base_.x[b] = bx;
      base_.y[b] = by;
      const int cx = std::min(base_nx_ - 1, static_cast<int>(bx / L * base_nx_));
      const int cy = std::min(base_ny_ - 1, static_cast<int>(by / W * base_ny_));
      cell[b] = static_cast<std::uint32_t>(cy * base_nx_ + cx);
      ++base_cell_start_[cell[b] + 1];
    }
    for (std::size_t c = 0; c < nc; ++c) base_cell_start_[c + 1] += base_cell_start_[c];
    base_cell_items_.resize(base_.size());
    std::vector<std::uint32_t> fill(base_cell_start_.begin(), base_cell_start_.end() - 1);
    for (std::size_t b = 0; b < base_.size(); ++b)
      base_cell_items_[fill[cell[b]]++] = static_cast<std::uint32_t>(b);
  }
  z_base_reach_ = -std::numeric_limits<double>::infinity();
  // (with a margin of one skin: "low" only selects the particles whose displacement is tested)
  for (double zb : base_.z) z_base_reach_ = std::max(z_base_reach_, zb + base_.radius + r_max_ + skin_);
  check_time_step();
  setup_overlap_bounds();
  g_[0] = 0;
  g_[1] = 0;
  g_[2] = -run.gravity;
  thread_contacts_.resize(static_cast<std::size_t>(run.threads));
}

void Engine::setup_pair_types() {
  const double mu_base = base_spec_.particle_friction >= 0 ? base_spec_.particle_friction
                                                           : material_.friction;
  pair_[0] = mix_pair(material_, material_.restitution, material_.friction, run_.damping);
  pair_[1] = mix_pair(material_, base_spec_.restitution, mu_base, run_.damping);
  // A plane under base spheres is the plate they stand on, of their material; alone it is the
  // flat base, whose friction is its own (mu_pw).
  pair_[2] = !(flat_wall_ && !base_.x.empty())
                 ? mix_pair(material_, base_spec_.restitution, base_spec_.wall_friction, run_.damping)
                 : pair_[1];
  any_friction_ = pair_[0].frictional() || (!base_.x.empty() && pair_[1].frictional()) ||
                  (flat_wall_ && pair_[2].frictional());
}

bool Engine::kind_present(int k) const {
  return k == 0 || (k == 1 && !base_.x.empty()) || (k == 2 && flat_wall_);
}

Engine::ImpactPair Engine::impact_pair(int k, double r) const {
  const double m = material_.density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  if (k == 0) return {0.5 * m, 0.5 * r, r};  // two equal flow particles
  if (k == 1) return {m, r * base_.radius / (r + base_.radius), std::min(r, base_.radius)};  // fixed sphere
  return {m, r, r};  // flat wall
}

double Engine::min_contact_time() const {
  // t_c grows with particle size, so the smallest flow particle gives the shortest contacts.
  const double r = 0.5 * material_.d * (1.0 - material_.size_spread);
  double tc = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (!kind_present(k)) continue;
    const ImpactPair q = impact_pair(k, r);
    tc = std::min(tc, hertz_contact_time(q.m_star, q.R_star, pair_[k].E_star, run_.max_impact_speed));
  }
  return tc;
}

void Engine::setup_overlap_bounds() {
  // delta/r is size independent for flow-flow and flow-wall pairs; against a fixed sphere it
  // grows with the flow particle's size: take the larger of the two ends of the size range.
  const double r_lo = 0.5 * material_.d * (1.0 - material_.size_spread), r_hi = r_max_;
  for (int k = 0; k < 3; ++k) {
    double frac = 0;
    if (kind_present(k))
      for (double r : {r_lo, r_hi}) {
        const ImpactPair q = impact_pair(k, r);
        frac = std::max(frac, hertz_peak_overlap(q.m_star, q.R_star, pair_[k].E_star, run_.max_impact_speed) / q.r_min);
      }
    overlap_bound_[k] = std::max(run_.max_overlap_fraction, kOverlapLoadMargin * frac);
  }
}

void Engine::check_time_step() const {
  const double tc = min_contact_time();
  const double steps = tc / run_.dt;
  if (steps < run_.min_steps_per_contact) {
    std::ostringstream why;
    why << "time step dt = " << run_.dt << " s resolves the shortest Hertz contact (t_c = " << tc
        << " s for the smallest particles at impact speed " << run_.max_impact_speed
        << " m/s) with only " << steps << " steps; at least " << run_.min_steps_per_contact
        << " are required: use dt <= " << tc / run_.min_steps_per_contact
        << " s, or lower max_impact_speed / min_steps_per_contact if such impacts cannot occur";
    throw std::invalid_argument(why.str());
  }
}

// ---- scene editing -------------------------------------------------------------------------
std::size_t Engine::add_particle(double x, double y, double z, double radius, double vx,
                                 double vy, double vz) {
  if (!(radius > 0)) throw std::invalid_argument("particle radius must be > 0");
  if (radius > r_max_ * (1 + 1e-12))
    throw std::invalid_argument("particle radius exceeds d (1 + size_spread) / 2");
  const double m = material_.density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
  x_.push_back(x); y_.push_back(y); z_.push_back(z);
  vx_.push_back(vx); vy_.push_back(vy); vz_.push_back(vz);
  wx_.push_back(0); wy_.push_back(0); wz_.push_back(0);
  fx_.push_back(0); fy_.push_back(0); fz_.push_back(0);
  tx_.push_back(0); ty_.push_back(0); tz_.push_back(0);
  radius_.push_back(radius);
  mass_.push_back(m);
  inv_mass_.push_back(1.0 / m);
  inv_inertia_.push_back(1.0 / (0.4 * m * radius * radius));  // solid sphere: I = 2/5 m R^2
  id_.push_back(next_id_++);
  wall_hist_.push_back({});
  invalidate();
  return x_.size() - 1;
}

void Engine::compact_after_removal(const std::vector<char>& keep) {
  // Histories are keyed by particle id, so we carry them through a rebuild.
  if (!lists_valid_) rebuild_lists();
  HistoryMap ff, fb;
  for (std::size_t i = 0; any_friction_ && i < size(); ++i) {
    for (std::uint32_t k = ff_start_[i]; k < ff_start_[i + 1]; ++k)
      if (nonzero(ff_hist_[k])) ff.emplace_back(ordered_key(id_[i], id_[ff_j_[k]]), ff_hist_[k]);
    for (std::uint32_t k = fb_start_[i]; k < fb_start_[i + 1]; ++k)
      if (nonzero(fb_hist_[k])) fb.emplace_back(base_key(id_[i], fb_j_[k]), fb_hist_[k]);
  }
  auto squeeze = [&](auto& v) {
    std::size_t o = 0;
    for (std::size_t i = 0; i < v.size(); ++i)
      if (keep[i]) v[o++] = v[i];
    v.resize(o);
  };
  for (auto* v : {&x_, &y_, &z_, &vx_, &vy_, &vz_, &wx_, &wy_, &wz_, &fx_, &fy_, &fz_, &tx_,
                  &ty_, &tz_, &radius_, &mass_, &inv_mass_, &inv_inertia_})
    squeeze(*v);
  squeeze(id_);
  squeeze(wall_hist_);
  ff_start_.clear();
  fb_start_.clear();
  invalidate();
  rebuild_lists();
  // restore the surviving contacts' history
  std::sort(ff.begin(), ff.end(), [](auto& a, auto& b) { return a.first < b.first; });
  std::sort(fb.begin(), fb.end(), [](auto& a, auto& b) { return a.first < b.first; });
  for (std::size_t i = 0; any_friction_ && i < size(); ++i) {
    for (std::uint32_t k = ff_start_[i]; k < ff_start_[i + 1]; ++k)
      ff_hist_[k] = find_history_oriented(ff, id_[i], id_[ff_j_[k]]);
    for (std::uint32_t k = fb_start_[i]; k < fb_start_[i + 1]; ++k)
      fb_hist_[k] = find_history(fb, base_key(id_[i], fb_j_[k]));
  }
}

void Engine::set_theta_deg(double theta_deg) {
  if (!(theta_deg > -90 && theta_deg < 90)) throw std::invalid_argument("theta must lie in (-90, 90) deg");
  const double th = theta_deg * std::numbers::pi / 180.0;
  set_gravity_vector(run_.gravity * std::sin(th), 0.0, -run_.gravity * std::cos(th));
}

void Engine::set_gravity_vector(double gx, double gy, double gz) {
  g_[0] = gx;
  g_[1] = gy;
  g_[2] = gz;
  forces_valid_ = false;  // gravity is part of the stored force
  facc_primed_ = false;
}

void Engine::set_velocity(std::size_t i, double vx, double vy, double vz) {
  vx_[i] = vx; vy_[i] = vy; vz_[i] = vz;
}
void Engine::set_angular_velocity(std::size_t i, double wx, double wy, double wz) {
  wx_[i] = wx; wy_[i] = wy; wz_[i] = wz;
}

void Engine::check_health() {
  const std::size_t N = size();
  const double z_floor = flat_wall_ ? wall_z_
                         : base_.x.empty() ? -std::numeric_limits<double>::max()
                                           : base_.z[0] - base_.radius - 2.0 * r_max_;
  std::size_t lost = 0, bad = 0, first = N;
  for (std::size_t i = 0; i < N; ++i) {
    const double s = x_[i] + y_[i] + z_[i] + vx_[i] + vy_[i] + vz_[i] + wx_[i] + wy_[i] + wz_[i];
    if (!std::isfinite(s)) { ++bad; if (first == N) first = i; continue; }
    if (z_[i] < z_floor) { ++lost; if (first == N) first = i; }
  }
  if (bad || lost) {
    std::ostringstream why;
    why << "run stopped at t = " << time_ << " s (step " << step_ << "): ";
    if (bad) why << bad << " particle(s) with non-finite position or velocity; ";
    if (lost) why << lost << " particle(s) lost below the base (z < " << z_floor << " m); ";
    why << "first: id " << id_[first] << " at (" << x_[first] << ", " << y_[first] << ", "
        << z_[first] << ") v = (" << vx_[first] << ", " << vy_[first] << ", " << vz_[first] << ")";
    fail(why.str());
  }
}

void Engine::fail(const std::string& why) {
  std::string path;
  std::string msg = why;
  if (!run_.checkpoint_path.empty()) {
    path = run_.checkpoint_path + ".failed";
    try {
      save_checkpoint(path);
      msg += " (checkpoint of the failing state: " + path + ")";
    } catch (const std::exception& e) {
      msg += std::string(" (checkpoint could not be written: ") + e.what() + ")";
      path.clear();
    }
  }
  throw SimulationError(msg, path);
}

// ---- diagnostics ---------------------------------------------------------------------------
double Engine::kinetic_energy() const {
  double ke = 0;
  for (std::size_t i = 0; i < size(); ++i) {
    ke += 0.5 * mass_[i] * (vx_[i] * vx_[i] + vy_[i] * vy_[i] + vz_[i] * vz_[i]);
    ke += 0.5 / inv_inertia_[i] * (wx_[i] * wx_[i] + wy_[i] * wy_[i] + wz_[i] * wz_[i]);
  }
  return ke;
}

double Engine::total_mass() const {
  double m = 0;
  for (double v : mass_) m += v;
  return m;
}

double Engine::z_center_of_mass() const {
  double mz = 0, m = 0;
  for (std::size_t i = 0; i < size(); ++i) { mz += mass_[i] * z_[i]; m += mass_[i]; }
  return m > 0 ? mz / m : 0.0;
}

double Engine::mass_flux() const {
  double p = 0;
  for (std::size_t i = 0; i < size(); ++i) p += mass_[i] * vx_[i];
  return p / (L_ * W_);
}

template <class F>
void Engine::for_each_touching_contact(F&& f) const {
  if (!lists_valid_) return;
  const double hL = 0.5 * L_, hW = 0.5 * W_;
  // i - j through the nearest periodic image, and whether the spheres of radii Ri, Rj overlap
  const auto overlap = [&](std::size_t i, double xj, double yj, double zj, double Ri, double Rj,
                           double& delta, double& R_star) {
    double dx = x_[i] - xj, dy = y_[i] - yj;
    const double dz = z_[i] - zj;
    if (dx > hL) dx -= L_; else if (dx < -hL) dx += L_;
    if (dy > hW) dy -= W_; else if (dy < -hW) dy += W_;
    const double rs = Ri + Rj, r2 = dx * dx + dy * dy + dz * dz;
    if (!(r2 < rs * rs)) return false;
    delta = rs - std::sqrt(r2);
    R_star = Ri * Rj / rs;
    return true;
  };
  double delta = 0, R_star = 0;
  for (std::size_t i = 0; i < size(); ++i) {
    const double Ri = radius_[i];
    for (std::uint32_t k = ff_start_[i]; k < ff_start_[i + 1]; ++k) {
      const std::uint32_t j = ff_j_[k];
      if (overlap(i, x_[j], y_[j], z_[j], Ri, radius_[j], delta, R_star)) f(0, delta, R_star, ff_hist_[k]);
    }
    for (std::uint32_t k = fb_start_[i]; k < fb_start_[i + 1]; ++k) {
      const std::uint32_t b = fb_j_[k];
      if (overlap(i, base_.x[b], base_.y[b], base_.z[b], Ri, base_.radius, delta, R_star))
        f(1, delta, R_star, fb_hist_[k]);
    }
    if (flat_wall_ && z_[i] - wall_z_ < Ri) f(2, Ri - (z_[i] - wall_z_), Ri, wall_hist_[i]);
  }
}

std::size_t Engine::contact_count() const {
  std::size_t n = 0;
  for_each_touching_contact([&](int, double, double, const auto&) { ++n; });
  return n;
}

ElasticEnergy Engine::elastic_energy() const {
  ElasticEnergy e;
  for_each_touching_contact([&](int type, double delta, double R_star, const auto& hist) {
    e.normal += hertz_elastic_energy(pair_[type], delta, R_star);
    if (any_friction_) e.tangential += tangential_elastic_energy(pair_[type], std::sqrt(R_star * delta), hist);
  });
  return e;
}

}  // namespace basalt::dem
