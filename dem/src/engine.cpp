// The DEM core: neighbour lists, contact force loop, velocity Verlet, health checks.
#include "basalt/dem/engine.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <limits>
#include <sstream>

namespace basalt::dem {

namespace {

volatile std::sig_atomic_t g_stop_flag = 0;
extern "C" void basalt_dem_on_signal(int) { g_stop_flag = 1; }

inline std::uint64_t pair_key(std::uint32_t a, std::uint32_t b) {
  return a < b ? (std::uint64_t{a} << 32) | b : (std::uint64_t{b} << 32) | a;
}
inline std::uint64_t base_key(std::uint32_t flow_id, std::uint32_t base_index) {
  return (std::uint64_t{flow_id} << 32) | base_index;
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

/// Result of one contact evaluation, in the frame of flow particle i.
struct ContactOut {
  double f[3];        ///< total contact force on i
  double n_x_ft[3];   ///< n x F_t (torque on a body = -lever * n x F_t)
  double power;       ///< F . v_rel at the contact (work rate on the relative motion)
};

/// Normal + tangential law at one contact (docs/dem.md eqs. N1-N3, T1-T4).
/// vn: normal relative velocity from the predicted v_{n+1} (second-order damping, hence
/// accurate restitution); vrel_mid: relative contact velocity from the mid-step velocities,
/// whose tangential part times dt is exactly the tangential displacement of this step (so the
/// spring and its energy stay consistent with the positions). dt_hist: time over which the
/// spring is advanced (0 for a re-evaluation without a step). e[0..3]: normal damping,
/// tangential damping, sliding, stiffness work of this step (only when Energy).
template <bool Friction, bool Energy>
inline void evaluate_contact(const PairParams& p, const double n[3], double delta, double vn,
                             const double vrel_mid[3], double R_star, double m_star,
                             double dt_hist, TangentialHistory* h, ContactOut& o, double e[4]) {
  const NormalForce fn = hertz_normal(p, delta, vn, R_star, m_star);
  o.f[0] = fn.total * n[0];
  o.f[1] = fn.total * n[1];
  o.f[2] = fn.total * n[2];
  if constexpr (Energy) {
    // Dissipation rate = elastic power - actual power = v_n (F_el - F_n) >= 0 (also when clipped).
    e[0] += vn * (fn.elastic - fn.total) * dt_hist;
    o.power = fn.total * vn;
  }
  if constexpr (Friction) {
    if (p.mu > 0.0) {
      const double vnm = vrel_mid[0] * n[0] + vrel_mid[1] * n[1] + vrel_mid[2] * n[2];
      const double vt[3] = {vrel_mid[0] - vnm * n[0], vrel_mid[1] - vnm * n[1], vrel_mid[2] - vnm * n[2]};
      double ft[3];
      TangentialEnergy te;
      mindlin_tangential(p, n, vt, fn.sqrt_Rd, fn.sqrt_Sm, fn.total, dt_hist, *h, ft,
                         Energy ? &te : nullptr);
      o.f[0] += ft[0];
      o.f[1] += ft[1];
      o.f[2] += ft[2];
      o.n_x_ft[0] = n[1] * ft[2] - n[2] * ft[1];
      o.n_x_ft[1] = n[2] * ft[0] - n[0] * ft[2];
      o.n_x_ft[2] = n[0] * ft[1] - n[1] * ft[0];
      if constexpr (Energy) {
        e[1] += te.damping;
        e[2] += te.sliding;
        e[3] += te.stiffness;
        o.power += ft[0] * vt[0] + ft[1] * vt[1] + ft[2] * vt[2];
      }
      return;
    }
  }
  o.n_x_ft[0] = o.n_x_ft[1] = o.n_x_ft[2] = 0.0;
}

// Thread partition helper: [begin, end) of thread t among T for n items.
inline std::size_t chunk(std::size_t n, int t, int T) {
  return n * static_cast<std::size_t>(t) / static_cast<std::size_t>(T);
}

}  // namespace

void install_signal_handlers() {
  std::signal(SIGINT, basalt_dem_on_signal);
  std::signal(SIGTERM, basalt_dem_on_signal);
}
bool stop_requested() { return g_stop_flag != 0; }
void request_stop() { g_stop_flag = 1; }
void clear_stop_request() { g_stop_flag = 0; }

// ------------------------------------------------------------------------------------------
Engine::Engine(const Material& material, const BaseSpec& base, const RunSpec& run, double L,
               double W, BaseLayer base_layer, bool flat_wall)
    : material_(material), base_spec_(base), run_(run), L_(L), W_(W),
      base_(std::move(base_layer)), flat_wall_(flat_wall) {
  std::ostringstream why;
  if (!(material.d > 0) || !(material.density > 0) || !(material.youngs_modulus > 0))
    throw std::invalid_argument("particle d, density and youngs_modulus must be > 0");
  if (!(material.poisson_ratio > -1.0 && material.poisson_ratio < 0.5))
    throw std::invalid_argument("poisson_ratio must lie in (-1, 0.5)");
  if (!(material.size_spread >= 0 && material.size_spread < 1))
    throw std::invalid_argument("size_spread must lie in [0, 1)");
  if (!(run.dt > 0)) throw std::invalid_argument("dt must be > 0");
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
  // Bin the base once: it never moves (DESIGN.md: "their cells built once").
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
  check_time_step();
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
  pair_[2] = mix_pair(material_, base_spec_.restitution, base_spec_.wall_friction, run_.damping);
  any_friction_ = pair_[0].frictional() || (!base_.x.empty() && pair_[1].frictional()) ||
                  (flat_wall_ && pair_[2].frictional());
}

double Engine::min_contact_time() const {
  // t_c grows with particle size, so the smallest flow particle gives the shortest contacts.
  const double r = 0.5 * material_.d * (1.0 - material_.size_spread);
  const double m = material_.density * 4.0 / 3.0 * M_PI * r * r * r;
  const double v = run_.max_impact_speed;
  double tc = hertz_contact_time(0.5 * m, 0.5 * r, pair_[0].E_star, v);
  if (!base_.x.empty())
    tc = std::min(tc, hertz_contact_time(m, r * base_.radius / (r + base_.radius),
                                         pair_[1].E_star, v));
  if (flat_wall_) tc = std::min(tc, hertz_contact_time(m, r, pair_[2].E_star, v));
  return tc;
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
  const double m = material_.density * 4.0 / 3.0 * M_PI * radius * radius * radius;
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
      if (nonzero(ff_hist_[k])) ff.emplace_back(pair_key(id_[i], id_[ff_j_[k]]), ff_hist_[k]);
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
      ff_hist_[k] = find_history(ff, pair_key(id_[i], id_[ff_j_[k]]));
    for (std::uint32_t k = fb_start_[i]; k < fb_start_[i + 1]; ++k)
      fb_hist_[k] = find_history(fb, base_key(id_[i], fb_j_[k]));
  }
}

void Engine::set_theta_deg(double theta_deg) {
  if (!(theta_deg > -90 && theta_deg < 90)) throw std::invalid_argument("theta must lie in (-90, 90) deg");
  const double th = theta_deg * M_PI / 180.0;
  set_gravity_vector(run_.gravity * std::sin(th), 0.0, -run_.gravity * std::cos(th));
}

void Engine::set_gravity_vector(double gx, double gy, double gz) {
  g_[0] = gx;
  g_[1] = gy;
  g_[2] = gz;
  forces_valid_ = false;  // gravity is part of the stored force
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
  ++perf_.sorts;
}

void Engine::rebuild_lists() {
  const std::size_t N = size();
  // 1. keep the history of touching pairs, keyed by particle ids (indices change below)
  HistoryMap ff_old, fb_old;
  // Old lists are usable when they index a prefix of the current particles (particles were
  // only appended since); compact_after_removal clears them after renumbering.
  const bool had_lists = any_friction_ && !ff_start_.empty() && ff_start_.size() - 1 <= N &&
                         fb_start_.size() == ff_start_.size();
  if (had_lists) {
    for (std::size_t i = 0; i + 1 < ff_start_.size(); ++i) {
      for (std::uint32_t k = ff_start_[i]; k < ff_start_[i + 1]; ++k)
        if (nonzero(ff_hist_[k])) ff_old.emplace_back(pair_key(id_[i], id_[ff_j_[k]]), ff_hist_[k]);
      for (std::uint32_t k = fb_start_[i]; k < fb_start_[i + 1]; ++k)
        if (nonzero(fb_hist_[k])) fb_old.emplace_back(base_key(id_[i], fb_j_[k]), fb_hist_[k]);
    }
    std::sort(ff_old.begin(), ff_old.end(), [](auto& a, auto& b) { return a.first < b.first; });
    std::sort(fb_old.begin(), fb_old.end(), [](auto& a, auto& b) { return a.first < b.first; });
  }
  // 2. wrap into the periodic box
  for (std::size_t i = 0; i < N; ++i) {
    x_[i] -= L_ * std::floor(x_[i] / L_);
    y_[i] -= W_ * std::floor(y_[i] / W_);
    if (x_[i] >= L_) x_[i] = 0.0;  // floor rounding at the upper edge
    if (y_[i] >= W_) y_[i] = 0.0;
  }
  // 3. spatial sort every few rebuilds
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
  for (std::size_t i = 0; i < N; ++i) {
    const int cx = std::min(nx - 1, static_cast<int>(x_[i] * icx));
    const int cy = std::min(ny - 1, static_cast<int>(y_[i] * icy));
    const double fz = std::min((z_[i] - zmin) * icz, 1e15);
    const int cz = static_cast<int>(std::fmod(std::floor(fz), static_cast<double>(nz)));
    cell_of_[i] = static_cast<std::uint32_t>((cz * ny + cy) * nx + cx);
    ++cell_start_[cell_of_[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  {
    std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < N; ++i) cell_items_[fill[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
  }
  // 5. half list: pairs (i, j > i) within 2 r_max + skin of each other (minimum image).
  //    Each thread lists a contiguous range of i; the ranges are concatenated in order, so the
  //    lists are identical for any thread count.
  threads_eff_ = std::max(1, std::min(run_.threads, run_.min_particles_per_thread > 0
                                                        ? static_cast<int>(N / static_cast<std::size_t>(run_.min_particles_per_thread))
                                                        : run_.threads));
  const int T = threads_eff_;
  if (thread_lists_.size() < static_cast<std::size_t>(T)) thread_lists_.resize(static_cast<std::size_t>(T));
  ff_start_.assign(N + 1, 0);
  fb_start_.assign(N + 1, 0);
  const double hL = 0.5 * L_, hW = 0.5 * W_;
#pragma omp parallel num_threads(T) if (T > 1)
  {
    const int t = omp_get_thread_num();
    auto& tl = thread_lists_[static_cast<std::size_t>(t)];
    tl.ff.clear();
    tl.fb.clear();
    for (std::size_t i = chunk(N, t, T); i < chunk(N, t + 1, T); ++i) {
      const std::uint32_t c = cell_of_[i];
      const int cx = static_cast<int>(c % static_cast<std::uint32_t>(nx));
      const int cy = static_cast<int>((c / static_cast<std::uint32_t>(nx)) % static_cast<std::uint32_t>(ny));
      const int cz = static_cast<int>(c / static_cast<std::uint32_t>(nx * ny));
      for (int dz = -1; dz <= 1; ++dz) {
        const int qz = (cz + dz + nz) % nz;
        for (int dy = -1; dy <= 1; ++dy) {
          const int qy = (cy + dy + ny) % ny;
          for (int dx = -1; dx <= 1; ++dx) {
            const int qx = (cx + dx + nx) % nx;
            const std::size_t q = static_cast<std::size_t>((qz * ny + qy) * nx + qx);
            for (std::uint32_t s = cell_start_[q]; s < cell_start_[q + 1]; ++s) {
              const std::uint32_t j = cell_items_[s];
              if (j <= i) continue;
              double ex = x_[i] - x_[j], ey = y_[i] - y_[j];
              const double ez = z_[i] - z_[j];
              if (ex > hL) ex -= L_; else if (ex < -hL) ex += L_;
              if (ey > hW) ey -= W_; else if (ey < -hW) ey += W_;
              const double rc = radius_[i] + radius_[j] + skin_;
              if (ex * ex + ey * ey + ez * ez < rc * rc) tl.ff.push_back(j);
            }
          }
        }
      }
      ff_start_[i + 1] = static_cast<std::uint32_t>(tl.ff.size());  // local count, fixed below
      // flow-base candidates
      if (!base_.x.empty() && z_[i] < base_.z[0] + base_.radius + radius_[i] + skin_) {
        const int bx = std::min(base_nx_ - 1, static_cast<int>(x_[i] / L_ * base_nx_));
        const int by = std::min(base_ny_ - 1, static_cast<int>(y_[i] / W_ * base_ny_));
        const int sx = base_nx_ >= 3 ? 1 : 0, sy = base_ny_ >= 3 ? 1 : 0;
        for (int dy = -sy; dy <= sy; ++dy)
          for (int dx = -sx; dx <= sx; ++dx) {
            const std::size_t q = static_cast<std::size_t>(((by + dy + base_ny_) % base_ny_) * base_nx_ +
                                                           (bx + dx + base_nx_) % base_nx_);
            for (std::uint32_t s = base_cell_start_[q]; s < base_cell_start_[q + 1]; ++s) {
              const std::uint32_t b = base_cell_items_[s];
              double ex = x_[i] - base_.x[b], ey = y_[i] - base_.y[b];
              const double ez = z_[i] - base_.z[b];
              if (ex > hL) ex -= L_; else if (ex < -hL) ex += L_;
              if (ey > hW) ey -= W_; else if (ey < -hW) ey += W_;
              const double rc = radius_[i] + base_.radius + skin_;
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
  // 6. history: restore by key
  ff_hist_.assign(any_friction_ ? ff_j_.size() : 0, TangentialHistory{});
  fb_hist_.assign(any_friction_ ? fb_j_.size() : 0, TangentialHistory{});
  if (had_lists) {
#pragma omp parallel for num_threads(T) schedule(static) if (T > 1)
    for (std::size_t i = 0; i < N; ++i) {
      if (!ff_old.empty())
        for (std::uint32_t k = ff_start_[i]; k < ff_start_[i + 1]; ++k)
          ff_hist_[k] = find_history(ff_old, pair_key(id_[i], id_[ff_j_[k]]));
      if (!fb_old.empty())
        for (std::uint32_t k = fb_start_[i]; k < fb_start_[i + 1]; ++k)
          fb_hist_[k] = find_history(fb_old, base_key(id_[i], fb_j_[k]));
    }
  }
  // 7. reference positions for the skin criterion, thread partition balanced by list length
  x_ref_ = x_;
  y_ref_ = y_;
  z_ref_ = z_;
  refresh_jdata();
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

// ---- forces --------------------------------------------------------------------------------
namespace {
struct alignas(64) ThreadAccum {
  // [0..3] ff: normal damping, tangential damping, sliding, stiffness work; [4..7] the same
  // for flow-base and wall contacts; [8] work of base forces on the flow
  double e[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  double max_overlap = 0;
  double max_approach = 0;  // largest normal approach speed -v_n over the contacts
};
}  // namespace

template <bool Friction, bool Energy, bool Record>
void Engine::force_loop(bool kick) {
  const std::size_t N = size();
  const int T = threads_eff_;
  const double dt_hist = forces_valid_ ? run_.dt : 0.0;
  // One force/torque accumulator line per particle and thread (AoS: a contact updates j with
  // one cache line instead of six arrays).
  if (facc_.size() != static_cast<std::size_t>(T) * N) facc_.resize(static_cast<std::size_t>(T) * N);
  ThreadAccum acc[64];
  // Locals, not members: stores through the double* accumulators could alias members, which
  // would force reloads in the inner loop.
  const double Lb = L_, Wb = W_, hL = 0.5 * L_, hW = 0.5 * W_;
  const PairParams pff = pair_[0], pfb = pair_[1], pw = pair_[2];
  const bool base_present = !base_.x.empty();
  const double ov_bound = run_.max_overlap_fraction;

#pragma omp parallel num_threads(T) if (T > 1)
  {
    const int t = omp_get_thread_num();
    ForceAcc* F = facc_.data() + static_cast<std::size_t>(t) * N;
    // Gravity goes into thread 0's accumulators, the others start at zero; a barrier follows
    // because the j-contributions of any thread may land anywhere.
    if (t == 0) {
      for (std::size_t i = 0; i < N; ++i)
        F[i] = ForceAcc{{mass_[i] * g_[0], mass_[i] * g_[1], mass_[i] * g_[2]}, {0, 0, 0}, {0, 0}};
    } else {
      std::fill(F, F + N, ForceAcc{});
    }
    if (T > 1) {
#pragma omp barrier
    }
    ThreadAccum a;  // thread-local (register-friendly); copied to acc[t] after the loop
    std::vector<ContactRecord>& rec = thread_contacts_[static_cast<std::size_t>(t)];
    if constexpr (Record) rec.clear();
    // Geometry, predicted velocity (normal damping), mass, mid-step velocity and spin
    // (tangential displacement) of every particle, packed (see step()).
    const JData* P = jdata_.data();
    for (std::uint32_t i = thread_begin_[static_cast<std::size_t>(t)];
         i < thread_begin_[static_cast<std::size_t>(t) + 1]; ++i) {
      const JData& pi = P[i];
      const double xi = pi.x, yi = pi.y, zi = pi.z, Ri = pi.r, mi = pi.m;
      const double pvxi = pi.pvx, pvyi = pi.pvy, pvzi = pi.pvz;
      const double vxi = pi.vx, vyi = pi.vy, vzi = pi.vz;
      const double wxi = pi.wx, wyi = pi.wy, wzi = pi.wz;
      double fxi = 0, fyi = 0, fzi = 0, txi = 0, tyi = 0, tzi = 0;
      // -- flow-flow
      for (std::uint32_t k = ff_start_[i]; k < ff_start_[i + 1]; ++k) {
        const std::uint32_t j = ff_j_[k];
        const JData& pj = P[j];
        double dx = xi - pj.x, dy = yi - pj.y;
        const double dz = zi - pj.z;
        if (dx > hL) dx -= Lb; else if (dx < -hL) dx += Lb;
        if (dy > hW) dy -= Wb; else if (dy < -hW) dy += Wb;
        const double Rj = pj.r, rs = Ri + Rj, r2 = dx * dx + dy * dy + dz * dz;
        if (r2 >= rs * rs) {
          if constexpr (Friction) { if (ff_hist_[k].k_t != 0.0) ff_hist_[k] = TangentialHistory{}; }
          continue;
        }
        const double r = std::sqrt(r2), inv_r = 1.0 / r;
        const double n[3] = {dx * inv_r, dy * inv_r, dz * inv_r};  // from j to i
        const double delta = rs - r;
        const double ai = Ri - 0.5 * delta, aj = Rj - 0.5 * delta;  // centre-to-contact levers
        const double mj = pj.m;
        // R* = Ri Rj / (Ri + Rj) and m* = mi mj / (mi + mj) with one division
        const double inv_den = 1.0 / (rs * (mi + mj));
        const double R_star = Ri * Rj * (mi + mj) * inv_den, m_star = mi * mj * rs * inv_den;
        const double vn = (pvxi - pj.pvx) * n[0] + (pvyi - pj.pvy) * n[1] + (pvzi - pj.pvz) * n[2];
        if (-vn > a.max_approach) a.max_approach = -vn;
        double vrel[3] = {0, 0, 0};
        if constexpr (Friction) {
          // v_contact,i - v_contact,j = v_i - v_j - (a_i w_i + a_j w_j) x n   (mid-step)
          const double sx = ai * wxi + aj * pj.wx, sy = ai * wyi + aj * pj.wy, sz = ai * wzi + aj * pj.wz;
          vrel[0] = vxi - pj.vx - (sy * n[2] - sz * n[1]);
          vrel[1] = vyi - pj.vy - (sz * n[0] - sx * n[2]);
          vrel[2] = vzi - pj.vz - (sx * n[1] - sy * n[0]);
        }
        ContactOut o;
        evaluate_contact<Friction, Energy>(pff, n, delta, vn, vrel, R_star, m_star,
                                           dt_hist, Friction ? &ff_hist_[k] : nullptr, o, a.e);
        fxi += o.f[0]; fyi += o.f[1]; fzi += o.f[2];
        ForceAcc& fj = F[j];
        fj.f[0] -= o.f[0]; fj.f[1] -= o.f[1]; fj.f[2] -= o.f[2];
        if constexpr (Friction) {
          txi -= ai * o.n_x_ft[0]; tyi -= ai * o.n_x_ft[1]; tzi -= ai * o.n_x_ft[2];
          fj.t[0] -= aj * o.n_x_ft[0]; fj.t[1] -= aj * o.n_x_ft[1]; fj.t[2] -= aj * o.n_x_ft[2];
        }
        // overlap relative to the smaller radius; divide only when a new maximum appears
        const double rmin = std::min(Ri, Rj);
        if (delta > a.max_overlap * rmin) a.max_overlap = delta / rmin;
        if constexpr (Record) {
          ContactRecord c;
          c.i = i; c.j = j; c.kind = ContactKind::flow_flow;
          for (int q = 0; q < 3; ++q) { c.f[q] = o.f[q]; c.branch_i[q] = -ai * n[q]; c.branch_j[q] = aj * n[q]; }
          rec.push_back(c);
        }
      }
      // -- flow-base (fixed spheres: infinite mass, no velocity)
      if (base_present) {
        const double Rb = base_.radius, R_star = Ri * Rb / (Ri + Rb), rs = Ri + Rb;
        for (std::uint32_t k = fb_start_[i]; k < fb_start_[i + 1]; ++k) {
          const std::uint32_t b = fb_j_[k];
          double dx = xi - base_.x[b], dy = yi - base_.y[b];
          const double dz = zi - base_.z[b];
          if (dx > hL) dx -= Lb; else if (dx < -hL) dx += Lb;
          if (dy > hW) dy -= Wb; else if (dy < -hW) dy += Wb;
          const double r2 = dx * dx + dy * dy + dz * dz;
          if (r2 >= rs * rs) {
            if constexpr (Friction) { if (fb_hist_[k].k_t != 0.0) fb_hist_[k] = TangentialHistory{}; }
            continue;
          }
          const double r = std::sqrt(r2), inv_r = 1.0 / r;
          const double n[3] = {dx * inv_r, dy * inv_r, dz * inv_r};
          const double delta = rs - r, ai = Ri - 0.5 * delta, ab = Rb - 0.5 * delta;
          const double vn = pvxi * n[0] + pvyi * n[1] + pvzi * n[2];
          if (-vn > a.max_approach) a.max_approach = -vn;
          double vrel[3] = {0, 0, 0};
          if constexpr (Friction) {
            vrel[0] = vxi - ai * (wyi * n[2] - wzi * n[1]);
            vrel[1] = vyi - ai * (wzi * n[0] - wxi * n[2]);
            vrel[2] = vzi - ai * (wxi * n[1] - wyi * n[0]);
          }
          ContactOut o;
          evaluate_contact<Friction, Energy>(pfb, n, delta, vn, vrel, R_star, mi, dt_hist,
                                             Friction ? &fb_hist_[k] : nullptr, o, a.e + 4);
          if constexpr (Energy) a.e[8] += o.power * dt_hist;
          fxi += o.f[0]; fyi += o.f[1]; fzi += o.f[2];
          if constexpr (Friction) { txi -= ai * o.n_x_ft[0]; tyi -= ai * o.n_x_ft[1]; tzi -= ai * o.n_x_ft[2]; }
          const double rmin = std::min(Ri, Rb);
          if (delta > a.max_overlap * rmin) a.max_overlap = delta / rmin;
          if constexpr (Record) {
            ContactRecord c;
            c.i = i; c.j = b; c.kind = ContactKind::flow_base;
            for (int q = 0; q < 3; ++q) { c.f[q] = o.f[q]; c.branch_i[q] = -ai * n[q]; c.branch_j[q] = ab * n[q]; }
            rec.push_back(c);
          }
        }
      }
      // -- flat wall z = 0 (one analytic contact per particle)
      if (flat_wall_) {
        const double delta = Ri - zi;
        if (delta > 0.0) {
          const double n[3] = {0.0, 0.0, 1.0};
          const double ai = zi;  // lever from the centre to the contact point on the plane
          // v_contact = v - a (w x n), w x e_z = (wy, -wx, 0)
          const double vrel[3] = {vxi - ai * wyi, vyi + ai * wxi, vzi};
          if (-pvzi > a.max_approach) a.max_approach = -pvzi;
          ContactOut o;
          evaluate_contact<Friction, Energy>(pw, n, delta, pvzi, vrel, Ri, mi, dt_hist,
                                             Friction ? &wall_hist_[i] : nullptr, o, a.e + 4);
          if constexpr (Energy) a.e[8] += o.power * dt_hist;
          fxi += o.f[0]; fyi += o.f[1]; fzi += o.f[2];
          if constexpr (Friction) { txi -= ai * o.n_x_ft[0]; tyi -= ai * o.n_x_ft[1]; tzi -= ai * o.n_x_ft[2]; }
          if (delta > a.max_overlap * Ri) a.max_overlap = delta / Ri;
          if constexpr (Record) {
            ContactRecord c;
            c.i = i; c.j = 0; c.kind = ContactKind::flow_wall;
            for (int q = 0; q < 3; ++q) { c.f[q] = o.f[q]; c.branch_i[q] = -ai * n[q]; }
            rec.push_back(c);
          }
        } else if constexpr (Friction) {
          if (wall_hist_[i].k_t != 0.0) wall_hist_[i] = TangentialHistory{};
        }
      }
      ForceAcc& fi = F[i];
      fi.f[0] += fxi; fi.f[1] += fyi; fi.f[2] += fzi;
      fi.t[0] += txi; fi.t[1] += tyi; fi.t[2] += tzi;
    }
    acc[t] = a;
    // Deterministic reduction of the per-thread accumulators (fixed order) into the SoA force
    // arrays, then, when asked, the second half kick of velocity Verlet on the same chunk: one
    // fork/join per force evaluation.
    if (T > 1) {
#pragma omp barrier
    }
    const double hdt = 0.5 * run_.dt;
    for (std::size_t i = chunk(N, t, T); i < chunk(N, t + 1, T); ++i) {
      ForceAcc s = facc_[i];
      for (int q = 1; q < T; ++q) {
        const ForceAcc& b = facc_[static_cast<std::size_t>(q) * N + i];
        for (int c = 0; c < 3; ++c) { s.f[c] += b.f[c]; s.t[c] += b.t[c]; }
      }
      fx_[i] = s.f[0]; fy_[i] = s.f[1]; fz_[i] = s.f[2];
      tx_[i] = s.t[0]; ty_[i] = s.t[1]; tz_[i] = s.t[2];
      if (kick) {
        const double im = inv_mass_[i];
        vx_[i] += hdt * fx_[i] * im;
        vy_[i] += hdt * fy_[i] * im;
        vz_[i] += hdt * fz_[i] * im;
        if constexpr (Friction) {
          const double ii = inv_inertia_[i];
          wx_[i] += hdt * tx_[i] * ii;
          wy_[i] += hdt * ty_[i] * ii;
          wz_[i] += hdt * tz_[i] * ii;
        }
      }
    }
  }
  double max_overlap = 0;
  for (int t = 0; t < T; ++t) {
    max_overlap = std::max(max_overlap, acc[t].max_overlap);
    perf_.max_approach_speed = std::max(perf_.max_approach_speed, acc[t].max_approach);
    if constexpr (Energy) {
      ledger_.normal_damping_ff += acc[t].e[0];
      ledger_.tangential_damping_ff += acc[t].e[1];
      ledger_.sliding_ff += acc[t].e[2];
      ledger_.tangential_stiffness_work += acc[t].e[3] + acc[t].e[7];
      ledger_.normal_damping_fb += acc[t].e[4];
      ledger_.tangential_damping_fb += acc[t].e[5];
      ledger_.sliding_fb += acc[t].e[6];
      ledger_.base_work_on_flow += acc[t].e[8];
    }
  }
  if constexpr (Record) {
    contacts_.clear();
    for (auto& r : thread_contacts_) contacts_.insert(contacts_.end(), r.begin(), r.end());
  }
  if (max_overlap > ov_bound) {
    std::ostringstream why;
    why << "overlap of " << max_overlap << " x radius exceeds the bound "
        << run_.max_overlap_fraction << " at t = " << time_ << " s (step " << step_
        << "): the contacts are too soft for the impact speeds or dt is too large";
    fail(why.str());
  }
}

void Engine::compute_forces(bool kick) {
  const bool fr = any_friction_, en = run_.track_energy && forces_valid_, rc = record_contacts_;
  if (fr) {
    if (en) { rc ? force_loop<true, true, true>(kick) : force_loop<true, true, false>(kick); }
    else { rc ? force_loop<true, false, true>(kick) : force_loop<true, false, false>(kick); }
  } else {
    if (en) { rc ? force_loop<false, true, true>(kick) : force_loop<false, true, false>(kick); }
    else { rc ? force_loop<false, false, true>(kick) : force_loop<false, false, false>(kick); }
  }
  if (!rc) contacts_.clear();
  record_contacts_ = false;
}

void Engine::refresh_jdata() {
  const std::size_t N = size();
  const bool pred = pvx_.size() == N;
  jdata_.resize(N);
  for (std::size_t i = 0; i < N; ++i)
    jdata_[i] = JData{x_[i], y_[i], z_[i], radius_[i], pred ? pvx_[i] : vx_[i],
                      pred ? pvy_[i] : vy_[i], pred ? pvz_[i] : vz_[i], mass_[i],
                      vx_[i], vy_[i], vz_[i], 0.0, wx_[i], wy_[i], wz_[i], 0.0};
}

// ---- time stepping -------------------------------------------------------------------------
void Engine::step() {
  const auto wall0 = std::chrono::steady_clock::now();
  if (!lists_valid_) rebuild_lists();
  if (!forces_valid_) {
    pvx_ = vx_; pvy_ = vy_; pvz_ = vz_;
    refresh_jdata();
    const bool rec = record_contacts_;
    record_contacts_ = false;
    compute_forces(false);  // a re-evaluation: advances no spring, accumulates no energy
    record_contacts_ = rec;
    forces_valid_ = true;
  }
  const std::size_t N = size();
  const double dt = run_.dt, hdt = 0.5 * dt;
  const int T = threads_eff_;
  const bool rot = any_friction_;
  if (pvx_.size() != N) { pvx_ = vx_; pvy_ = vy_; pvz_ = vz_; }
  if (jdata_.size() != N) jdata_.resize(N);
  double gw[64] = {0}, md[64] = {0};
  // first half kick + drift (velocity Verlet), gravity work with the mid-step velocity
#pragma omp parallel num_threads(T) if (T > 1)
  {
    const int t = omp_get_thread_num();
    double work = 0, maxd = 0;
    for (std::size_t i = chunk(N, t, T); i < chunk(N, t + 1, T); ++i) {
      const double im = inv_mass_[i];
      vx_[i] += hdt * fx_[i] * im;
      vy_[i] += hdt * fy_[i] * im;
      vz_[i] += hdt * fz_[i] * im;
      x_[i] += dt * vx_[i];
      y_[i] += dt * vy_[i];
      z_[i] += dt * vz_[i];
      // v_{n+1} predicted as v_{n+1/2} + dt/2 a_n: the damping and friction laws then see a
      // second-order velocity (with v_{n+1/2} the restitution error is first order in dt).
      pvx_[i] = vx_[i] + hdt * fx_[i] * im;
      pvy_[i] = vy_[i] + hdt * fy_[i] * im;
      pvz_[i] = vz_[i] + hdt * fz_[i] * im;
      if (rot) {
        const double ii = inv_inertia_[i];
        wx_[i] += hdt * tx_[i] * ii;
        wy_[i] += hdt * ty_[i] * ii;
        wz_[i] += hdt * tz_[i] * ii;
      }
      jdata_[i] = JData{x_[i], y_[i], z_[i], radius_[i], pvx_[i], pvy_[i], pvz_[i], mass_[i],
                        vx_[i], vy_[i], vz_[i], 0.0, wx_[i], wy_[i], wz_[i], 0.0};
      work += mass_[i] * (g_[0] * vx_[i] + g_[1] * vy_[i] + g_[2] * vz_[i]);
      const double ex = x_[i] - x_ref_[i], ey = y_[i] - y_ref_[i], ez = z_[i] - z_ref_[i];
      maxd = std::max(maxd, ex * ex + ey * ey + ez * ez);
    }
    gw[t] = work * dt;
    md[t] = maxd;
  }
  double max_disp2 = 0;
  for (int t = 0; t < T; ++t) {
    ledger_.gravity_work += gw[t];
    max_disp2 = std::max(max_disp2, md[t]);
  }
  time_ += dt;
  ++step_;
  // Verlet skin: the lists stay valid while nobody moved more than half the skin.
  if (max_disp2 > 0.25 * skin_ * skin_ || !(max_disp2 == max_disp2)) {
    if (!(max_disp2 == max_disp2)) fail("non-finite position at t = " + std::to_string(time_));
    rebuild_lists();
  }
  compute_forces(true);  // forces at t_{n+1}, then the second half kick
  ++perf_.steps;
  perf_.particle_steps += N;
  perf_.wall_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (step_ % static_cast<std::uint64_t>(run_.check_every) == 0) check_health();
  if (run_.checkpoint_interval > 0 && !run_.checkpoint_path.empty()) {
    const auto every = static_cast<std::uint64_t>(std::max(1.0, std::round(run_.checkpoint_interval / dt)));
    if (step_ % every == 0) save_checkpoint(run_.checkpoint_path);
  }
  if (g_stop_flag) {
    std::string msg = "stopped by signal at t = " + std::to_string(time_) + " s";
    if (!run_.checkpoint_path.empty()) {
      save_checkpoint(run_.checkpoint_path);
      msg += "; checkpoint written to " + run_.checkpoint_path;
    }
    throw Interrupted(msg);
  }
}

void Engine::run_steps(std::uint64_t n) {
  for (std::uint64_t s = 0; s < n; ++s) step();
}

void Engine::check_health() {
  const std::size_t N = size();
  const double z_floor = flat_wall_ ? 0.0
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
    if (flat_wall_ && z_[i] < radius_[i]) ++n;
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
    if (flat_wall_ && z_[i] < Ri) {
      const double delta = Ri - z_[i];
      e.normal += hertz_elastic_energy(pair_[2], delta, Ri);
      if (any_friction_) e.tangential += tangential_elastic_energy(pair_[2], std::sqrt(Ri * delta), wall_hist_[i]);
    }
  }
  return e;
}

}  // namespace basalt::dem
