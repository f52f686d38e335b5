// Neighbour lists (docs/dem-force-loop.md, "Integration and neighbour search"): the half Verlet list of
// flow-flow pairs and the flow-base candidates of every particle, with the tangential history
// of each entry carried over from the previous lists, their periodic image codes and touch
// flags, and the criterion that says when they must be rebuilt.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "basalt/dem/engine.hpp"
#include "engine_internal.hpp"

namespace basalt::dem {

using detail::chunk;
using detail::reversed;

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
  const std::size_t N_old = keep_previous_lists();
  wrap_into_box();
  // spatial sort every few rebuilds (sort_perm_: new index -> old index)
  sort_perm_.clear();
  if (run_.sort_every_rebuilds > 0 &&
      rebuild_count_ % static_cast<std::uint64_t>(run_.sort_every_rebuilds) == 0 && size() > 0)
    spatial_sort();
  ++rebuild_count_;
  ++perf_.rebuilds;
  const CellGrid grid = bin_particles();
  list_pairs(grid);
  carry_history(N_old);
  finish_rebuild();
}

std::size_t Engine::keep_previous_lists() {
  // The previous lists (with their history records) are kept for carry_history when they index
  // a prefix of the current particles (particles were only appended since);
  // compact_after_removal clears them after renumbering. Returns their particle count, 0 for
  // none.
  const bool had_lists = any_friction_ && !ff_start_.empty() && ff_start_.size() - 1 <= size() &&
                         fb_start_.size() == ff_start_.size();
  if (!had_lists) return 0;
  const std::size_t N_old = ff_start_.size() - 1;
  old_ff_start_.swap(ff_start_);
  old_ff_j_.swap(ff_j_);
  old_ff_hist_.swap(ff_hist_);
  old_fb_start_.swap(fb_start_);
  old_fb_j_.swap(fb_j_);
  old_fb_hist_.swap(fb_hist_);
  return N_old;
}

void Engine::wrap_into_box() {
  // Far from the box (a blown-up particle, |x| >> L) the subtraction loses every digit and
  // lands anywhere: the binning would index outside its cells, so such a state stops here with
  // a diagnosis.
  const std::size_t N = size();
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
}

Engine::CellGrid Engine::bin_particles() {
  // Periodic cells in x, y; in z a cell range over the occupied heights, folded modulo nz so
  // that a particle far above the pack costs no memory (it only shares a cell with far-away
  // particles, which the distance test rejects).
  const std::size_t N = size();
  const double cs = 2.0 * r_max_ + skin_;
  CellGrid g;
  g.nx = static_cast<int>(L_ / cs);
  g.ny = static_cast<int>(W_ / cs);
  const int nx = g.nx, ny = g.ny;
  double zmin = 0, zmax = 0;
  if (N > 0) {
    zmin = zmax = z_[0];
    for (double z : z_) { zmin = std::min(zmin, z); zmax = std::max(zmax, z); }
  }
  const double z_span = std::min(zmax - zmin, 1e9 * cs);
  const int nz_cap = std::max(3, static_cast<int>(2 * N / static_cast<std::size_t>(nx * ny)) + 4);
  const int nz = g.nz = std::clamp(static_cast<int>(z_span / cs) + 1, 3, nz_cap);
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
  g.wrap_x.resize(static_cast<std::size_t>(nx) + 2);
  g.wrap_y.resize(static_cast<std::size_t>(ny) + 2);
  g.wrap_z.resize(static_cast<std::size_t>(nz) + 2);
  for (int c = -1; c <= nx; ++c) g.wrap_x[static_cast<std::size_t>(c + 1)] = (c + nx) % nx;
  for (int c = -1; c <= ny; ++c) g.wrap_y[static_cast<std::size_t>(c + 1)] = (c + ny) % ny;
  for (int c = -1; c <= nz; ++c) g.wrap_z[static_cast<std::size_t>(c + 1)] = (c + nz) % nz;
  return g;
}

void Engine::list_pairs(const CellGrid& g) {
  // Half list: every pair within r_i + r_j + skin (minimum image) once. Half stencil: the pairs
  // of i's own cell with j > i, and all pairs with the 13 "forward" neighbour cells (offsets
  // after (0,0,0) in (dz, dy, dx) order); with >= 3 cells per direction the 27 cells are
  // distinct, so each pair is found exactly once, stored under the particle whose cell lies
  // behind (j may be smaller than i). Each thread lists a contiguous range of i; the ranges are
  // concatenated in order, so the lists are identical for any thread count.
  const std::size_t N = size();
  threads_eff_ = std::max(1, std::min(run_.threads, run_.min_particles_per_thread > 0
                                                        ? static_cast<int>(N / static_cast<std::size_t>(run_.min_particles_per_thread))
                                                        : run_.threads));
  const int T = threads_eff_;
  if (thread_lists_.size() < static_cast<std::size_t>(T)) thread_lists_.resize(static_cast<std::size_t>(T));
  ff_start_.assign(N + 1, 0);
  fb_start_.assign(N + 1, 0);
  const int nx = g.nx, ny = g.ny;
  const int* const wrap_x = g.wrap_x.data();
  const int* const wrap_y = g.wrap_y.data();
  const int* const wrap_z = g.wrap_z.data();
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
  concatenate_thread_lists();
}

void Engine::concatenate_thread_lists() {
  // offsets of each thread's block
  const std::size_t N = size();
  const int T = threads_eff_;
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

void Engine::carry_history(std::size_t N_old) {
  // A pair listed now was, if it touched at the last step, in the previous lists (the skin
  // criterion guarantees it), under either of its two particles (old indices: through the sort
  // permutation). Looked up by scanning those two short lists.
  const std::size_t N = size();
  const int T = threads_eff_;
  ff_hist_.assign(any_friction_ ? ff_j_.size() : 0, TangentialHistory{});
  fb_hist_.assign(any_friction_ ? fb_j_.size() : 0, TangentialHistory{});
  if (N_old == 0) return;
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

void Engine::finish_rebuild() {
  // Reference positions for the rebuild criterion, the packed particle data, layers, images,
  // and the thread partition balanced by list length.
  const std::size_t N = size();
  const int T = threads_eff_;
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
  ghosts_valid_ = false;
  lists_valid_ = true;
}

void Engine::assign_ghosts() {
  // The flow-flow partners j of thread t's particles that another thread owns: where thread t's
  // reactions go to its ghost accumulators (force_loop.cpp, contact_scatter.hpp).
  const int T = threads_eff_;
  ghosts_.assign(static_cast<std::size_t>(T), {});
  for (int t = 0; T > 1 && t < T; ++t) {
    const std::uint32_t b = thread_begin_[static_cast<std::size_t>(t)], e = thread_begin_[static_cast<std::size_t>(t) + 1];
    std::vector<std::uint32_t>& g = ghosts_[static_cast<std::size_t>(t)];
    for (std::uint32_t k = ff_start_[b]; k < ff_start_[e]; ++k)
      if (ff_j_[k] < b || ff_j_[k] >= e) g.push_back(ff_j_[k]);
    std::sort(g.begin(), g.end());
    g.erase(std::unique(g.begin(), g.end()), g.end());
  }
  ghosts_valid_ = true;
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
  ff_owner_.resize(ff_j_.size());
  fb_owner_.resize(fb_j_.size());
  if (ff_start_.size() != N + 1 || fb_start_.size() != N + 1) return;
  for (std::uint32_t i = 0; i < N; ++i) {
    std::fill(ff_owner_.begin() + ff_start_[i], ff_owner_.begin() + ff_start_[i + 1], i);
    std::fill(fb_owner_.begin() + fb_start_[i], fb_owner_.begin() + fb_start_[i + 1], i);
  }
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

}  // namespace basalt::dem
