// The DEM engine: set-up (pair types, time-step check, overlap bounds), scene editing, neighbour
// lists, health checks and diagnostics. The force loop is in force_loop.cpp, velocity Verlet in
// integration.cpp.
#include "basalt/dem/engine.hpp"

#include <numbers>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <limits>
#include <sstream>

#include "engine_internal.hpp"

namespace basalt::dem {

using detail::chunk;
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

// ---- neighbour lists ----------------------------------------------------------------------
void Engine::spatial_sort() {
  // Order particles by (z, y, x) cell so that neighbours are close in memory.
  const std::size_t N = size();
  const double cs = 2.0 * r_max_ + skin_;
  const int nx = std::max(1, static_cast<int>(L_ / cs)), ny = std::max(1, static_cast<int>(W_ / cs));
  double zmin = std::numeric_limits<double>::max();
  for (double z : z_) zmin = std::min(zmin, z);
  std::vector<std::pair<std::uint64_t, std::uint32_t>> key(N);
  for (std::size_t i = 0; i < N; ++i) {
    const auto cx = static_cast<std::uint64_t>(std::min(nx - 1, static_cast<int>(x_[i] / L_ * nx)));
    const auto cy = static_cast<std::uint64_t>(std::min(ny - 1, static_cast<int>(y_[i] / W_ * ny)));
    const auto cz = static_cast<std::uint64_t>(std::min(1e9, (z_[i] - zmin) / cs));
    key[i] = {(cz * static_cast<std::uint64_t>(ny) + cy) * static_cast<std::uint64_t>(nx) + cx,
              static_cast<std::uint32_t>(i)};
  }
  std::stable_sort(key.begin(), key.end(), [](auto& a, auto& b) { return a.first < b.first; });
  auto permute = [&](auto& v) {
    auto tmp = v;
    for (std::size_t i = 0; i < N; ++i) v[i] = tmp[key[i].second];
  };
  for (auto* v : {&x_, &y_, &z_, &vx_, &vy_, &vz_, &wx_, &wy_, &wz_, &fx_, &fy_, &fz_, &tx_,
                  &ty_, &tz_, &radius_, &mass_, &inv_mass_, &inv_inertia_})
    permute(*v);
  permute(id_);
  permute(wall_hist_);
  sort_perm_.resize(N);
  for (std::size_t i = 0; i < N; ++i) sort_perm_[i] = key[i].second;
  ++perf_.sorts;
}

void Engine::rebuild_lists() {
  const std::size_t N = size();
  // 1. keep the previous lists (with their history records) for the carry-over in step 6.
  //    They are usable when they index a prefix of the current particles (particles were only
  //    appended since); compact_after_removal clears them after renumbering.
  const bool had_lists = any_friction_ && !ff_start_.empty() && ff_start_.size() - 1 <= N &&
                         fb_start_.size() == ff_start_.size();
  std::size_t N_old = 0;
  if (had_lists) {
    N_old = ff_start_.size() - 1;
    old_ff_start_.swap(ff_start_);
    old_ff_j_.swap(ff_j_);
    old_ff_hist_.swap(ff_hist_);
    old_fb_start_.swap(fb_start_);
    old_fb_j_.swap(fb_j_);
    old_fb_hist_.swap(fb_hist_);
  }
  // 2. wrap into the periodic box. Far from the box (a blown-up particle, |x| >> L) the
  //    subtraction loses every digit and lands anywhere: the binning below would index
  //    outside its cells, so such a state stops here with a diagnosis.
  for (std::size_t i = 0; i < N; ++i) {
    const double x = x_[i], y = y_[i];
    x_[i] -= L_ * std::floor(x_[i] / L_);
    y_[i] -= W_ * std::floor(y_[i] / W_);
    if (x_[i] >= L_) x_[i] = 0.0;  // floor rounding at the upper edge
    if (y_[i] >= W_) y_[i] = 0.0;
    if (!(x_[i] >= 0 && x_[i] < L_ && y_[i] >= 0 && y_[i] < W_)) {
      x_[i] = x;
      y_[i] = y;
      std::ostringstream why;
      why << "run stopped at t = " << time_ << " s (step " << step_ << "): particle id " << id_[i]
          << " is too far outside the periodic box to be folded back into it (position (" << x << ", " << y
          << ", " << z_[i] << ") m, velocity (" << vx_[i] << ", " << vy_[i] << ", " << vz_[i]
          << ") m/s): the integration has blown up";
      fail(why.str());
    }
  }
  // 3. spatial sort every few rebuilds (sort_perm_: new index -> old index)
  sort_perm_.clear();
  if (run_.sort_every_rebuilds > 0 &&
      rebuild_count_ % static_cast<std::uint64_t>(run_.sort_every_rebuilds) == 0 && N > 0)
    spatial_sort();
  ++rebuild_count_;
  ++perf_.rebuilds;
  // 4. bin: periodic cells in x, y; in z a cell range over the occupied heights, folded
  //    modulo nz so that a particle far above the pack costs no memory (it only shares a
  //    cell with far-away particles, which the distance test rejects).
  const double cs = 2.0 * r_max_ + skin_;
  const int nx = static_cast<int>(L_ / cs), ny = static_cast<int>(W_ / cs);
  double zmin = 0, zmax = 0;
  if (N > 0) {
    zmin = zmax = z_[0];
    for (double z : z_) { zmin = std::min(zmin, z); zmax = std::max(zmax, z); }
  }
  const double z_span = std::min(zmax - zmin, 1e9 * cs);
  const int nz_cap = std::max(3, static_cast<int>(2 * N / static_cast<std::size_t>(nx * ny)) + 4);
  const int nz = std::clamp(static_cast<int>(z_span / cs) + 1, 3, nz_cap);
  const double icx = nx / L_, icy = ny / W_, icz = 1.0 / cs;
  const std::size_t ncell = static_cast<std::size_t>(nx) * ny * nz;
  perf_.cells = ncell;
  cell_start_.assign(ncell + 1, 0);
  cell_of_.resize(N);
  cell_items_.resize(N);
  cell_x_.resize(N);
  cell_y_.resize(N);
  cell_z_.resize(N);
  for (std::size_t i = 0; i < N; ++i) {
    const int cx = std::min(nx - 1, static_cast<int>(x_[i] * icx));
    const int cy = std::min(ny - 1, static_cast<int>(y_[i] * icy));
    const double fz = std::min((z_[i] - zmin) * icz, 1e15);
    const int cz = static_cast<int>(static_cast<std::int64_t>(fz) % nz);
    cell_x_[i] = static_cast<std::uint32_t>(cx);
    cell_y_[i] = static_cast<std::uint32_t>(cy);
    cell_z_[i] = static_cast<std::uint32_t>(cz);
    cell_of_[i] = static_cast<std::uint32_t>((cz * ny + cy) * nx + cx);
    ++cell_start_[cell_of_[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  {
    std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < N; ++i) cell_items_[fill[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
  }
  // periodic neighbour cell coordinates, so that the stencil needs no modulo
  std::vector<int> wrap_x(static_cast<std::size_t>(nx) + 2), wrap_y(static_cast<std::size_t>(ny) + 2),
      wrap_z(static_cast<std::size_t>(nz) + 2);
  for (int c = -1; c <= nx; ++c) wrap_x[static_cast<std::size_t>(c + 1)] = (c + nx) % nx;
  for (int c = -1; c <= ny; ++c) wrap_y[static_cast<std::size_t>(c + 1)] = (c + ny) % ny;
  for (int c = -1; c <= nz; ++c) wrap_z[static_cast<std::size_t>(c + 1)] = (c + nz) % nz;
  // 5. half list: every pair within r_i + r_j + skin (minimum image) once. Half stencil: the
  //    pairs of i's own cell with j > i, and all pairs with the 13 "forward" neighbour cells
  //    (offsets after (0,0,0) in (dz, dy, dx) order); with >= 3 cells per direction the 27
  //    cells are distinct, so each pair is found exactly once, stored under the particle whose
  //    cell lies behind (j may be smaller than i). Each thread lists a contiguous range of i;
  //    the ranges are concatenated in order, so the lists are identical for any thread count.
  threads_eff_ = std::max(1, std::min(run_.threads, run_.min_particles_per_thread > 0
                                                        ? static_cast<int>(N / static_cast<std::size_t>(run_.min_particles_per_thread))
                                                        : run_.threads));
  const int T = threads_eff_;
  if (thread_lists_.size() < static_cast<std::size_t>(T)) thread_lists_.resize(static_cast<std::size_t>(T));
  ff_start_.assign(N + 1, 0);
  fb_start_.assign(N + 1, 0);
  const double hL = 0.5 * L_, hW = 0.5 * W_;
  const double* X = x_.data();
  const double* Y = y_.data();
  const double* Z = z_.data();
  const double* RAD = radius_.data();
  const double skin = skin_;
  const double zb_list = base_.x.empty() ? 0.0 : base_.z[0] + base_.radius + skin_;
#pragma omp parallel num_threads(T) if (T > 1)
  {
    const int t = omp_get_thread_num();
    auto& tl = thread_lists_[static_cast<std::size_t>(t)];
    tl.ff.clear();
    tl.fb.clear();
    for (std::size_t i = chunk(N, t, T); i < chunk(N, t + 1, T); ++i) {
      const int cx = static_cast<int>(cell_x_[i]), cy = static_cast<int>(cell_y_[i]),
                cz = static_cast<int>(cell_z_[i]);
      const double xi = X[i], yi = Y[i], zi = Z[i], ri = RAD[i] + skin;
      auto scan = [&](std::size_t q, bool same) {
        for (std::uint32_t s = cell_start_[q]; s < cell_start_[q + 1]; ++s) {
          const std::uint32_t j = cell_items_[s];
          if (same && j <= i) continue;
          double ex = xi - X[j], ey = yi - Y[j];
          const double ez = zi - Z[j];
          if (ex > hL) ex -= L_; else if (ex < -hL) ex += L_;
          if (ey > hW) ey -= W_; else if (ey < -hW) ey += W_;
          const double rc = ri + RAD[j];
          if (ex * ex + ey * ey + ez * ez < rc * rc) tl.ff.push_back(j);
        }
      };
      scan(cell_of_[i], true);
      for (int o = 14; o < 27; ++o) {  // the 13 forward offsets
        const int dz = o / 9 - 1, dy = (o / 3) % 3 - 1, dx = o % 3 - 1;
        const int qx = wrap_x[static_cast<std::size_t>(cx + dx + 1)];
        const int qy = wrap_y[static_cast<std::size_t>(cy + dy + 1)];
        const int qz = wrap_z[static_cast<std::size_t>(cz + dz + 1)];
        scan(static_cast<std::size_t>((qz * ny + qy) * nx + qx), false);
      }
      ff_start_[i + 1] = static_cast<std::uint32_t>(tl.ff.size());  // local count, fixed below
      // flow-base candidates
      if (!base_.x.empty() && zi < zb_list + RAD[i]) {
        const int bx = std::min(base_nx_ - 1, static_cast<int>(xi / L_ * base_nx_));
        const int by = std::min(base_ny_ - 1, static_cast<int>(yi / W_ * base_ny_));
        const int sx = base_nx_ >= 3 ? 1 : 0, sy = base_ny_ >= 3 ? 1 : 0;
        for (int dy = -sy; dy <= sy; ++dy)
          for (int dx = -sx; dx <= sx; ++dx) {
            const std::size_t q = static_cast<std::size_t>(((by + dy + base_ny_) % base_ny_) * base_nx_ +
                                                           (bx + dx + base_nx_) % base_nx_);
            for (std::uint32_t s = base_cell_start_[q]; s < base_cell_start_[q + 1]; ++s) {
              const std::uint32_t b = base_cell_items_[s];
              double ex = xi - base_.x[b], ey = yi - base_.y[b];
              const double ez = zi - base_.z[b];
              if (ex > hL) ex -= L_; else if (ex < -hL) ex += L_;
              if (ey > hW) ey -= W_; else if (ey < -hW) ey += W_;
              const double rc = ri + base_.radius;
              if (ex * ex + ey * ey + ez * ez < rc * rc) tl.fb.push_back(b);
            }
          }
      }
      fb_start_[i + 1] = static_cast<std::uint32_t>(tl.fb.size());
    }
  }
  // concatenate: offsets of each thread's block
  {
    std::size_t ff_total = 0, fb_total = 0;
    for (int t = 0; t < T; ++t) {
      const auto& tl = thread_lists_[static_cast<std::size_t>(t)];
      for (std::size_t i = chunk(N, t, T); i < chunk(N, t + 1, T); ++i) {
        ff_start_[i + 1] += static_cast<std::uint32_t>(ff_total);
        fb_start_[i + 1] += static_cast<std::uint32_t>(fb_total);
      }
      ff_total += tl.ff.size();
      fb_total += tl.fb.size();
    }
    ff_j_.resize(ff_total);
    fb_j_.resize(fb_total);
    for (int t = 0; t < T; ++t) {
      const auto& tl = thread_lists_[static_cast<std::size_t>(t)];
      const std::size_t i0 = chunk(N, t, T);
      std::copy(tl.ff.begin(), tl.ff.end(), ff_j_.begin() + ff_start_[i0]);
      std::copy(tl.fb.begin(), tl.fb.end(), fb_j_.begin() + fb_start_[i0]);
    }
  }
  // 6. history: a pair listed now was, if it touched at the last step, in the previous lists
  //    (the skin criterion guarantees it), under either of its two particles (old indices:
  //    through the sort permutation). Looked up by scanning those two short lists.
  ff_hist_.assign(any_friction_ ? ff_j_.size() : 0, TangentialHistory{});
  fb_hist_.assign(any_friction_ ? fb_j_.size() : 0, TangentialHistory{});
  if (had_lists) {
    const bool perm = !sort_perm_.empty();
    const std::uint32_t* P = sort_perm_.data();
    const std::uint32_t* os = old_ff_start_.data();
    const std::uint32_t* oj = old_ff_j_.data();
    const std::uint32_t* bs = old_fb_start_.data();
    const std::uint32_t* bj = old_fb_j_.data();
#pragma omp parallel for num_threads(T) schedule(static) if (T > 1)
    for (std::size_t i = 0; i < N; ++i) {
      const std::uint32_t a = perm ? P[i] : static_cast<std::uint32_t>(i);
      if (a >= N_old) continue;  // appended since the last rebuild: no history
      for (std::uint32_t k = ff_start_[i]; k < ff_start_[i + 1]; ++k) {
        const std::uint32_t b = perm ? P[ff_j_[k]] : ff_j_[k];
        if (b >= N_old) continue;
        bool done = false;
        for (std::uint32_t m = os[a]; m < os[a + 1]; ++m)
          if (oj[m] == b) { ff_hist_[k] = old_ff_hist_[m]; done = true; break; }
        if (!done)  // listed under the partner before: the spring is seen from the other side
          for (std::uint32_t m = os[b]; m < os[b + 1]; ++m)
            if (oj[m] == a) { ff_hist_[k] = reversed(old_ff_hist_[m]); break; }
      }
      for (std::uint32_t k = fb_start_[i]; k < fb_start_[i + 1]; ++k) {
        const std::uint32_t b = fb_j_[k];
        for (std::uint32_t m = bs[a]; m < bs[a + 1]; ++m)
          if (bj[m] == b) { fb_hist_[k] = old_fb_hist_[m]; break; }
      }
    }
  }
  // 7. reference positions for the skin criterion, thread partition balanced by list length
  x_ref_ = x_;
  y_ref_ = y_;
  z_ref_ = z_;
  if (jdata_.size() == N) {
    // Called between the drift and the force evaluation of a step: the packed copies hold
    // this step's predicted velocities, which the SoA arrays do not; keep them, reordered
    // like the particles, with the wrapped positions. (Outside a step they are rewritten
    // before any use.)
    if (!sort_perm_.empty()) {
      std::vector<PackedParticle> tmp(jdata_);
      for (std::size_t i = 0; i < N; ++i) jdata_[i] = tmp[sort_perm_[i]];
    }
    for (std::size_t i = 0; i < N; ++i) { jdata_[i].x = x_[i]; jdata_[i].y = y_[i]; jdata_[i].z = z_[i]; }
    size_touch_buffers();
    facc_primed_ = false;
  } else {
    refresh_jdata();
  }
  assign_layers();
  assign_images();
  thread_begin_.assign(static_cast<std::size_t>(T) + 1, static_cast<std::uint32_t>(N));
  thread_begin_[0] = 0;
  const double total = static_cast<double>(ff_j_.size() + fb_j_.size() + 2 * N);
  int t = 1;
  for (std::size_t i = 0; i < N && t < T; ++i) {
    const double done = static_cast<double>(ff_start_[i] + fb_start_[i] + 2 * i);
    if (done >= total * t / T) thread_begin_[static_cast<std::size_t>(t++)] = static_cast<std::uint32_t>(i);
  }
  lists_valid_ = true;
}

void Engine::assign_images() {
  const std::size_t N = x_ref_.size();
  ff_img_.resize(ff_j_.size());
  fb_img_.resize(fb_j_.size());
  ff_touch_.assign(ff_j_.size(), 0);
  fb_touch_.assign(fb_j_.size(), 0);
  wall_touch_.assign(size(), 0);
  for (std::size_t k = 0; k < ff_hist_.size() && k < ff_touch_.size(); ++k) ff_touch_[k] = ff_hist_[k].k_t != 0.0;
  for (std::size_t k = 0; k < fb_hist_.size() && k < fb_touch_.size(); ++k) fb_touch_[k] = fb_hist_[k].k_t != 0.0;
  for (std::size_t i = 0; i < wall_hist_.size() && i < wall_touch_.size(); ++i) wall_touch_[i] = wall_hist_[i].k_t != 0.0;
  images_valid_ = true;
  if (ff_start_.size() != N + 1 || fb_start_.size() != N + 1) return;
  const double hL = 0.5 * L_, hW = 0.5 * W_;
  auto code = [&](double ex, double ey) {
    const int sx = ex > hL ? -1 : (ex < -hL ? 1 : 0), sy = ey > hW ? -1 : (ey < -hW ? 1 : 0);
    return static_cast<std::uint8_t>((sx + 1) + 3 * (sy + 1));
  };
  for (std::size_t i = 0; i < N; ++i) {
    for (std::uint32_t k = ff_start_[i]; k < ff_start_[i + 1]; ++k) {
      const std::uint32_t j = ff_j_[k];
      ff_img_[k] = code(x_ref_[i] - x_ref_[j], y_ref_[i] - y_ref_[j]);
    }
    for (std::uint32_t k = fb_start_[i]; k < fb_start_[i + 1]; ++k) {
      const std::uint32_t b = fb_j_[k];
      fb_img_[k] = code(x_ref_[i] - base_.x[b], y_ref_[i] - base_.y[b]);
    }
  }
}

void Engine::assign_layers() {
  // Layers of height 2 r_max + skin by the height at the last rebuild (z_ref_); at most
  // kMaxLayers, the top one taking everything above (a union of layers only tightens the test).
  constexpr int kMaxLayers = 1024;
  const std::size_t N = z_ref_.size();
  layer_of_.resize(N);
  n_layers_ = 0;
  layers_valid_ = true;
  if (N == 0) return;
  double zmin = z_ref_[0], zmax = z_ref_[0];
  for (double z : z_ref_) { zmin = std::min(zmin, z); zmax = std::max(zmax, z); }
  // (slightly thicker than 2 r_max + skin: a layer two apart must be out of reach despite
  // rounding in the layer index and radii up to r_max (1 + 1e-12))
  const double ih = 1.0 / ((2.0 * r_max_ + skin_) * (1.0 + 1e-9));
  n_layers_ = static_cast<int>(std::min<double>(kMaxLayers, std::floor((zmax - zmin) * ih) + 1.0));
  for (std::size_t i = 0; i < N; ++i)
    layer_of_[i] = static_cast<std::uint16_t>(
        std::min<double>(n_layers_ - 1, std::floor((z_ref_[i] - zmin) * ih)));
}

bool Engine::lists_need_rebuild(double max_low_disp2) const {
  // Displacements d since the last rebuild; the lists hold every pair within r_i + r_j + skin
  // then, so they stay complete while no unlisted pair can have closed its gap:
  //  - flow-flow, same or adjacent layers: |d_i - d_j| <= skin, guaranteed when the bounding
  //    box of the displacements of the two layers has a diagonal <= skin;
  //  - layers two or more apart were > (2 r_max + skin) apart in z: they cannot touch while
  //    max dz (lower layer) - min dz (upper layer) <= skin;
  //  - flow-base (the base does not move): |d_i| <= skin for every particle low enough to
  //    touch a base sphere (max_low_disp2);
  //  - and no particle may drift more than 4 skins (keeps positions near the box).
  // In a sheared flow the common drift of a layer costs nothing, unlike max |d_i| <= skin/2.
  const double s2 = skin_ * skin_;
  if (max_low_disp2 > s2) return true;
  const int nl = n_layers_;
  const double* B = layer_box_.data();  // merged: layer l at B + 6 l
  double drift2 = 0;  // bound on max |d_i|^2 from the boxes' corners
  double suffix_min_dz = std::numeric_limits<double>::infinity();  // min dz over layers >= l+2
  for (int l = nl - 1; l >= 0; --l) {
    if (l + 2 < nl) suffix_min_dz = std::min(suffix_min_dz, B[6 * (l + 2) + 2]);
    const double* b = B + 6 * l;
    if (!(b[0] <= -b[3])) continue;  // empty layer
    // union with the layer above
    double lo[3] = {b[0], b[1], b[2]}, hi[3] = {-b[3], -b[4], -b[5]};
    double corner2 = 0;
    for (int c = 0; c < 3; ++c) corner2 += std::max(lo[c] * lo[c], hi[c] * hi[c]);
    drift2 = std::max(drift2, corner2);
    if (l + 1 < nl) {
      const double* u = B + 6 * (l + 1);
      for (int c = 0; c < 3; ++c) { lo[c] = std::min(lo[c], u[c]); hi[c] = std::max(hi[c], -u[3 + c]); }
    }
    const double ex = hi[0] - lo[0], ey = hi[1] - lo[1], ez = hi[2] - lo[2];
    if (!(ex * ex + ey * ey + ez * ez <= s2)) return true;
    if (-b[5] - suffix_min_dz > skin_) return true;
  }
  return drift2 > 16.0 * s2;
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

std::size_t Engine::contact_count() const {
  if (!lists_valid_) return 0;
  std::size_t n = 0;
  const double hL = 0.5 * L_, hW = 0.5 * W_;
  for (std::size_t i = 0; i < size(); ++i) {
    for (std::uint32_t k = ff_start_[i]; k < ff_start_[i + 1]; ++k) {
      const std::uint32_t j = ff_j_[k];
      double dx = x_[i] - x_[j], dy = y_[i] - y_[j];
      const double dz = z_[i] - z_[j];
      if (dx > hL) dx -= L_; else if (dx < -hL) dx += L_;
      if (dy > hW) dy -= W_; else if (dy < -hW) dy += W_;
      const double rs = radius_[i] + radius_[j];
      if (dx * dx + dy * dy + dz * dz < rs * rs) ++n;
    }
    for (std::uint32_t k = fb_start_[i]; k < fb_start_[i + 1]; ++k) {
      const std::uint32_t b = fb_j_[k];
      double dx = x_[i] - base_.x[b], dy = y_[i] - base_.y[b];
      const double dz = z_[i] - base_.z[b];
      if (dx > hL) dx -= L_; else if (dx < -hL) dx += L_;
      if (dy > hW) dy -= W_; else if (dy < -hW) dy += W_;
      const double rs = radius_[i] + base_.radius;
      if (dx * dx + dy * dy + dz * dz < rs * rs) ++n;
    }
    if (flat_wall_ && z_[i] - wall_z_ < radius_[i]) ++n;
  }
  return n;
}

ElasticEnergy Engine::elastic_energy() const {
  ElasticEnergy e;
  if (!lists_valid_) return e;
  const double hL = 0.5 * L_, hW = 0.5 * W_;
  for (std::size_t i = 0; i < size(); ++i) {
    const double Ri = radius_[i];
    for (std::uint32_t k = ff_start_[i]; k < ff_start_[i + 1]; ++k) {
      const std::uint32_t j = ff_j_[k];
      double dx = x_[i] - x_[j], dy = y_[i] - y_[j];
      const double dz = z_[i] - z_[j];
      if (dx > hL) dx -= L_; else if (dx < -hL) dx += L_;
      if (dy > hW) dy -= W_; else if (dy < -hW) dy += W_;
      const double rs = Ri + radius_[j], r = std::sqrt(dx * dx + dy * dy + dz * dz);
      if (r >= rs) continue;
      const double Rs = Ri * radius_[j] / rs, delta = rs - r;
      e.normal += hertz_elastic_energy(pair_[0], delta, Rs);
      if (any_friction_) e.tangential += tangential_elastic_energy(pair_[0], std::sqrt(Rs * delta), ff_hist_[k]);
    }
    for (std::uint32_t k = fb_start_[i]; k < fb_start_[i + 1]; ++k) {
      const std::uint32_t b = fb_j_[k];
      double dx = x_[i] - base_.x[b], dy = y_[i] - base_.y[b];
      const double dz = z_[i] - base_.z[b];
      if (dx > hL) dx -= L_; else if (dx < -hL) dx += L_;
      if (dy > hW) dy -= W_; else if (dy < -hW) dy += W_;
      const double rs = Ri + base_.radius, r = std::sqrt(dx * dx + dy * dy + dz * dz);
      if (r >= rs) continue;
      const double Rs = Ri * base_.radius / rs, delta = rs - r;
      e.normal += hertz_elastic_energy(pair_[1], delta, Rs);
      if (any_friction_) e.tangential += tangential_elastic_energy(pair_[1], std::sqrt(Rs * delta), fb_hist_[k]);
    }
    if (flat_wall_ && z_[i] - wall_z_ < Ri) {
      const double delta = Ri - (z_[i] - wall_z_);
      e.normal += hertz_elastic_energy(pair_[2], delta, Ri);
      if (any_friction_) e.tangential += tangential_elastic_energy(pair_[2], std::sqrt(Ri * delta), wall_hist_[i]);
    }
  }
  return e;
}

}  // namespace basalt::dem
