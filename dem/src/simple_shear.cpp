// The rheometer of simple_shear.hpp: grains in a Lees-Edwards box at constant volume
// (docs/dem-simple-shear.md). One contact at a time through the chute engine's laws.
#include "basalt/dem/simple_shear.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

#include "basalt/dem/contact_law.hpp"
#include "periodic_image.hpp"
#include "sphere_contact.hpp"

namespace basalt::dem {

int lees_edwards_separation(const double a[3], const double b[3], double B, double delta, double sep[3]) {
  double dz = a[2] - b[2];
  int iz = 0;
  if (dz > 0.5 * B) { iz = 1; dz -= B; } else if (dz < -0.5 * B) { iz = -1; dz += B; }
  // the image of the box above sits delta further along x
  double dx = a[0] - b[0] - iz * delta;
  sep[0] = nearest_image(dx, B);
  sep[1] = nearest_image(a[1] - b[1], B);
  sep[2] = dz;
  return iz;
}

std::vector<std::pair<std::uint32_t, std::uint32_t>> lees_edwards_pairs(
    const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
    const std::vector<double>& r, double B, double delta, double skin, double r_max) {
  // Cells of side >= the largest pair cutoff 2 r_max + skin: a partner lies in the neighbouring
  // cells, across z in those the shifted image's reach covers along x.
  const int nc = std::max(3, static_cast<int>(std::floor(B / (2.0 * r_max + skin))));
  const double h = B / nc;
  const std::size_t N = x.size(), ncell = static_cast<std::size_t>(nc) * nc * nc;
  auto index = [&](double v) { return std::min(nc - 1, std::max(0, static_cast<int>(std::floor(v / h)))); };
  auto wrap = [nc](int c) { return ((c % nc) + nc) % nc; };
  std::vector<std::uint32_t> start(ncell + 1, 0), items(N), cell(N);
  for (std::size_t i = 0; i < N; ++i) {
    cell[i] = static_cast<std::uint32_t>((index(z[i]) * nc + index(y[i])) * nc + index(x[i]));
    ++start[cell[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) start[c + 1] += start[c];
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < N; ++i) items[fill[cell[i]]++] = static_cast<std::uint32_t>(i);
  }
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
  std::vector<std::uint32_t> near;
  for (std::uint32_t i = 0; i < N; ++i) {
    near.clear();
    const int cz = static_cast<int>(cell[i] / (static_cast<std::uint32_t>(nc) * nc)), cy = static_cast<int>(cell[i] / nc) % nc;
    for (int dz = -1; dz <= 1; ++dz) {
      // the box above sits delta further along x, the box below delta less: the x cells of j
      // whose image (x_j + shift) lies within h of x_i
      const double shift = cz + dz >= nc ? delta : (cz + dz < 0 ? -delta : 0.0);
      const int x_lo = static_cast<int>(std::floor((x[i] - h - shift) / h)), x_hi = static_cast<int>(std::floor((x[i] + h - shift) / h));
      for (int dy = -1; dy <= 1; ++dy)
        for (int qx = x_lo; qx <= x_hi; ++qx) {
          const std::size_t q = static_cast<std::size_t>((wrap(cz + dz) * nc + wrap(cy + dy)) * nc + wrap(qx));
          for (std::uint32_t k = start[q]; k < start[q + 1]; ++k)
            if (items[k] > i) near.push_back(items[k]);
        }
    }
    std::sort(near.begin(), near.end());
    const double a[3] = {x[i], y[i], z[i]};
    for (const std::uint32_t j : near) {
      const double b[3] = {x[j], y[j], z[j]};
      double sep[3];
      lees_edwards_separation(a, b, B, delta, sep);
      const double rc = r[i] + r[j] + skin;
      if (sep[0] * sep[0] + sep[1] * sep[1] + sep[2] * sep[2] < rc * rc) pairs.emplace_back(i, j);
    }
  }
  return pairs;
}

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("simple shear: " + what);
}

// The grains, structure of arrays; r is the current radius (scaled during the growth), R the
// grain's own and V its volume.
struct Grains {
  std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz, r, R, V, m, inertia;
  std::size_t size() const { return x.size(); }
  void resize(std::size_t n) {
    for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &r, &R, &V, &m, &inertia})
      v->assign(n, 0.0);
  }
};

// The half list: pairs (i, j), i < j, within r_i + r_j + skin at the last rebuild, with their
// tangential histories.
struct PairList {
  std::vector<std::uint32_t> i, j;
  std::vector<TangentialHistory> hist;
};

class Rheometer {
 public:
  Rheometer(const Material& mat, const SimpleShearSpec& spec) : mat_(mat), spec_(spec) {
    pair_ = mix_pair(mat, mat.restitution, mat.friction, spec.damping);
    insert();
  }

  SimpleShearResult run(const std::function<void(double)>& progress) {
    SimpleShearResult res;
    res.box = B_;
    res.mean_diameter = mean_d_;
    res.solid_fraction = grain_volume_ / (B_ * B_ * B_);
    const double gd = spec_.shear_rate, dt = spec_.dt;
    const double strain_end = spec_.strain_grow + spec_.strain_develop + spec_.strain_average;
    const double keep_from = spec_.strain_grow + spec_.strain_develop;
    const auto steps = static_cast<std::uint64_t>(std::ceil(strain_end / (gd * dt)));
    const auto sample_every = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(spec_.sample_strain / (gd * dt))));
    set_radii(0.0);
    rebuild();
    forces(false);
    for (std::uint64_t n = 1; n <= steps; ++n) {
      const double strain = static_cast<double>(n) * gd * dt;
      kick_drift(dt);
      set_radii(strain);
      if (needs_rebuild()) rebuild();
      const bool sample = n % sample_every == 0;
      forces(sample);
      kick(dt);
      if (sample) {
        ShearSample s = measure(strain);
        if (!std::isfinite(s.S[0]) || !std::isfinite(s.T))
          throw std::runtime_error("simple shear: the stress or the temperature is not finite at strain " +
                                   std::to_string(strain));
        if (strain >= keep_from - 1e-12) {
          res.samples.push_back(s);
          add_to_slabs();
        }
        if (progress) progress(strain);
      }
    }
    res.steps = steps;
    res.rebuilds = rebuilds_;
    const std::size_t nb = slab_mass_.size();
    const double kept = static_cast<double>(res.samples.size()), slab_volume = B_ * B_ * B_ / static_cast<double>(nb);
    for (std::size_t b = 0; b < nb; ++b) {
      res.slab_z.push_back((static_cast<double>(b) + 0.5) * B_ / static_cast<double>(nb));
      res.slab_phi.push_back(kept > 0 ? slab_volume_of_grains_[b] / (kept * slab_volume) : 0.0);
      const double m = slab_mass_[b];
      const double u = m > 0 ? slab_momentum_[b] / m : 0.0;
      res.slab_u.push_back(u);
      res.slab_T.push_back(m > 0 ? std::max(0.0, slab_energy_[b] / (3.0 * m) - u * u / 3.0) : 0.0);
    }
    return res;
  }

 private:
  const Material mat_;
  const SimpleShearSpec spec_;
  PairParams pair_{};
  Grains g_;
  PairList list_;
  double B_ = 0, mean_d_ = 0, r_max_ = 0, skin_ = 0, s0_ = 1, s_now_ = 1;
  double grain_volume_ = 0;       // the grains' own volumes summed
  double offset_ = 0;              // delta(t), in [0, B)
  std::vector<double> px_, py_, pz_;  // peculiar displacements since the last rebuild
  // sums over the kept samples per slab of z: grain volume, mass, mass x peculiar v_x, mass |v'|^2
  std::vector<double> slab_volume_of_grains_, slab_mass_, slab_momentum_, slab_energy_;
  double time_since_rebuild_ = 0, s_at_rebuild_ = 0;
  std::uint64_t rebuilds_ = 0;
  double virial_[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  int touching_ = 0, sliding_ = 0;
  double max_overlap_ = 0;

  double streaming(double z) const { return spec_.shear_rate * (z - 0.5 * B_); }

  void insert() {
    const SimpleShearSpec& s = spec_;
    require(s.solid_fraction > 0.05 && s.solid_fraction < 0.66,
            "solid_fraction = " + std::to_string(s.solid_fraction) + " must be in (0.05, 0.66)");
    require(s.particles >= 50 && s.particles <= 200000,
            "particles = " + std::to_string(s.particles) + " must be in [50, 200000]");
    require(s.shear_rate > 0 && std::isfinite(s.shear_rate), "shear_rate must be > 0");
    require(s.insert_fraction > 0 && s.insert_fraction <= std::min(0.3, s.solid_fraction),
            "insert_fraction must be in (0, min(0.3, solid_fraction)]");
    require(s.strain_grow >= 0 && s.strain_develop >= 0 && s.strain_average > 0 && s.sample_strain > 0 &&
                s.sample_strain <= s.strain_average,
            "strains: strain_grow, strain_develop >= 0, strain_average > 0, 0 < sample_strain <= strain_average");
    require(s.dt > 0 && s.skin_over_d > 0 && s.skin_over_d <= 1, "dt > 0 and skin_over_d in (0, 1]");
    const std::size_t N = static_cast<std::size_t>(s.particles);
    g_.resize(N);
    px_.assign(N, 0.0);
    py_.assign(N, 0.0);
    pz_.assign(N, 0.0);
    std::mt19937_64 rng(s.seed);
    sphere_contact::DrawnGrains drawn = sphere_contact::draw_grains(mat_, N, rng);
    g_.R = std::move(drawn.R);
    g_.m = std::move(drawn.m);
    g_.inertia = std::move(drawn.inertia);
    g_.V = std::move(drawn.V);
    mean_d_ = drawn.mean_diameter;
    grain_volume_ = drawn.volume;
    r_max_ = 0.5 * mat_.d * (1.0 + mat_.size_spread);
    skin_ = s.skin_over_d * mat_.d;
    B_ = std::cbrt(grain_volume_ / s.solid_fraction);
    require(B_ > 3.0 * (2.0 * r_max_ + skin_),
            "the box (side " + std::to_string(B_ / mat_.d) + " d) must exceed 3 neighbour distances; use more particles");
    s0_ = std::cbrt(s.insert_fraction / s.solid_fraction);
    const std::size_t slabs = std::max<std::size_t>(4, static_cast<std::size_t>(std::lround(B_ / mean_d_)));
    for (auto* v : {&slab_volume_of_grains_, &slab_mass_, &slab_momentum_, &slab_energy_}) v->assign(slabs, 0.0);
    // random sequential insertion of the shrunk grains
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    for (std::size_t i = 0; i < N; ++i) {
      const double ri = s0_ * g_.R[i];
      for (int attempt = 0;; ++attempt) {
        if (attempt > 100000) throw std::runtime_error("simple shear: could not insert the grains");
        const double p[3] = {B_ * u01(rng), B_ * u01(rng), B_ * u01(rng)};
        bool free = true;
        for (std::size_t k = 0; k < i && free; ++k) {
          const double q[3] = {g_.x[k], g_.y[k], g_.z[k]}, rs = ri + s0_ * g_.R[k];
          double sep[3];
          lees_edwards_separation(p, q, B_, 0.0, sep);
          free = sep[0] * sep[0] + sep[1] * sep[1] + sep[2] * sep[2] >= rs * rs;
        }
        if (free) {
          g_.x[i] = p[0];
          g_.y[i] = p[1];
          g_.z[i] = p[2];
          break;
        }
      }
      g_.vx[i] = streaming(g_.z[i]);  // the shear profile, no peculiar motion
    }
  }

  // Radii grow linearly from s0 R to R over the first strain_grow of the run.
  void set_radii(double strain) {
    const double f = spec_.strain_grow > 0 ? std::min(1.0, strain / spec_.strain_grow) : 1.0;
    s_now_ = s0_ + (1.0 - s0_) * f;
    for (std::size_t i = 0; i < g_.size(); ++i) g_.r[i] = s_now_ * g_.R[i];
  }

  void add_to_slabs() {
    const std::size_t nb = slab_mass_.size();
    for (std::size_t i = 0; i < g_.size(); ++i) {
      const std::size_t b = std::min(nb - 1, static_cast<std::size_t>(g_.z[i] / B_ * static_cast<double>(nb)));
      const double m = g_.m[i], ux = g_.vx[i] - streaming(g_.z[i]);
      slab_volume_of_grains_[b] += g_.V[i];
      slab_mass_[b] += m;
      slab_momentum_[b] += m * ux;
      slab_energy_[b] += m * (ux * ux + g_.vy[i] * g_.vy[i] + g_.vz[i] * g_.vz[i]);
    }
  }

  void kick(double dt) {
    for (std::size_t i = 0; i < g_.size(); ++i) {
      const double a = 0.5 * dt / g_.m[i], b = 0.5 * dt / g_.inertia[i];
      g_.vx[i] += a * g_.fx[i]; g_.vy[i] += a * g_.fy[i]; g_.vz[i] += a * g_.fz[i];
      g_.wx[i] += b * g_.tx[i]; g_.wy[i] += b * g_.ty[i]; g_.wz[i] += b * g_.tz[i];
    }
  }

  // First half kick, drift, the Lees-Edwards wrap and the peculiar displacements.
  void kick_drift(double dt) {
    kick(dt);
    const double gd = spec_.shear_rate, jump = gd * B_;
    offset_ = std::fmod(offset_ + jump * dt, B_);
    time_since_rebuild_ += dt;
    for (std::size_t i = 0; i < g_.size(); ++i) {
      const double ux = streaming(g_.z[i]);
      px_[i] += (g_.vx[i] - ux) * dt;
      py_[i] += g_.vy[i] * dt;
      pz_[i] += g_.vz[i] * dt;
      g_.x[i] += g_.vx[i] * dt;
      g_.y[i] += g_.vy[i] * dt;
      g_.z[i] += g_.vz[i] * dt;
      if (g_.z[i] >= B_) { g_.z[i] -= B_; g_.x[i] -= offset_; g_.vx[i] -= jump; }
      else if (g_.z[i] < 0.0) { g_.z[i] += B_; g_.x[i] += offset_; g_.vx[i] += jump; }
      g_.x[i] -= B_ * std::floor(g_.x[i] / B_);
      g_.y[i] -= B_ * std::floor(g_.y[i] / B_);
    }
  }

  // A pair unlisted at the rebuild had a gap > skin; the gap closes at most by the two grains'
  // peculiar displacements, the affine shear across their height difference (< 2 r_max + skin
  // while the gap is below the skin) and the growth of their radii.
  bool needs_rebuild() const {
    double d2 = 0;
    for (std::size_t i = 0; i < g_.size(); ++i) d2 = std::max(d2, px_[i] * px_[i] + py_[i] * py_[i] + pz_[i] * pz_[i]);
    const double closing = 2.0 * std::sqrt(d2) + spec_.shear_rate * (2.0 * r_max_ + skin_) * time_since_rebuild_ +
                           2.0 * r_max_ * (s_now_ - s_at_rebuild_);
    return closing > skin_;
  }

  void rebuild() {
    PairList fresh;
    std::size_t old = 0;  // both lists are sorted by (i, j): carry each history over by a merge
    for (const auto& [i, j] : lees_edwards_pairs(g_.x, g_.y, g_.z, g_.r, B_, offset_, skin_, r_max_)) {
      fresh.i.push_back(i);
      fresh.j.push_back(j);
      while (old < list_.i.size() && (list_.i[old] < i || (list_.i[old] == i && list_.j[old] < j))) ++old;
      const bool kept = old < list_.i.size() && list_.i[old] == i && list_.j[old] == j;
      fresh.hist.push_back(kept ? list_.hist[old] : TangentialHistory{});
    }
    list_ = std::move(fresh);
    std::fill(px_.begin(), px_.end(), 0.0);
    std::fill(py_.begin(), py_.end(), 0.0);
    std::fill(pz_.begin(), pz_.end(), 0.0);
    time_since_rebuild_ = 0;
    s_at_rebuild_ = s_now_;
    ++rebuilds_;
  }

  void forces(bool sample) {
    std::fill(g_.fx.begin(), g_.fx.end(), 0.0); std::fill(g_.fy.begin(), g_.fy.end(), 0.0);
    std::fill(g_.fz.begin(), g_.fz.end(), 0.0); std::fill(g_.tx.begin(), g_.tx.end(), 0.0);
    std::fill(g_.ty.begin(), g_.ty.end(), 0.0); std::fill(g_.tz.begin(), g_.tz.end(), 0.0);
    std::fill(std::begin(virial_), std::end(virial_), 0.0);
    touching_ = sliding_ = 0;
    max_overlap_ = 0;
    const double jump = spec_.shear_rate * B_;
    for (std::size_t k = 0; k < list_.i.size(); ++k) {
      const std::uint32_t i = list_.i[k], j = list_.j[k];
      const double xi[3] = {g_.x[i], g_.y[i], g_.z[i]}, xj[3] = {g_.x[j], g_.y[j], g_.z[j]};
      double sep[3];
      const int iz = lees_edwards_separation(xi, xj, B_, offset_, sep);
      // relative velocity of i against j's image, which moves iz gammadot B faster along x
      const sphere_contact::Pair b{g_.r[i], g_.r[j], {g_.vx[i] - g_.vx[j] - iz * jump, g_.vy[i] - g_.vy[j], g_.vz[i] - g_.vz[j]},
                                   {g_.wx[i], g_.wy[i], g_.wz[i]}, {g_.wx[j], g_.wy[j], g_.wz[j]}};
      const double m_star = g_.m[i] * g_.m[j] / (g_.m[i] + g_.m[j]);
      sphere_contact::Forces c;
      if (!sphere_contact::evaluate(pair_, sep, b, m_star, spec_.dt, list_.hist[k], c)) continue;
      g_.fx[i] += c.F[0]; g_.fy[i] += c.F[1]; g_.fz[i] += c.F[2];
      g_.fx[j] -= c.F[0]; g_.fy[j] -= c.F[1]; g_.fz[j] -= c.F[2];
      g_.tx[i] += c.torque_i[0]; g_.ty[i] += c.torque_i[1]; g_.tz[i] += c.torque_i[2];
      g_.tx[j] += c.torque_j[0]; g_.ty[j] += c.torque_j[1]; g_.tz[j] += c.torque_j[2];
      if (c.overlap > 0.2)
        throw std::runtime_error("simple shear: an overlap reached " + std::to_string(c.overlap) +
                                 " of a radius; lower the shear rate or the time step");
      if (sample) {
        for (int row = 0; row < 3; ++row)
          for (int col = 0; col < 3; ++col) virial_[3 * row + col] += sep[row] * c.F[col];
        ++touching_;
        if (c.sliding) ++sliding_;
        max_overlap_ = std::max(max_overlap_, c.overlap);
      }
    }
  }

  ShearSample measure(double strain) const {
    ShearSample s;
    s.strain = strain;
    const double V = B_ * B_ * B_;
    double kin[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0}, msum = 0, v2 = 0, rot = 0, p[3] = {0, 0, 0};
    for (std::size_t i = 0; i < g_.size(); ++i) {
      const double m = g_.m[i], ux = g_.vx[i] - streaming(g_.z[i]), uy = g_.vy[i], uz = g_.vz[i];
      const double u[3] = {ux, uy, uz};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) kin[3 * a + b] += m * u[a] * u[b];
      msum += m;
      v2 += m * (ux * ux + uy * uy + uz * uz);
      rot += g_.inertia[i] * (g_.wx[i] * g_.wx[i] + g_.wy[i] * g_.wy[i] + g_.wz[i] * g_.wz[i]);
      p[0] += m * ux; p[1] += m * uy; p[2] += m * uz;
    }
    for (int c = 0; c < 9; ++c) s.S[c] = (kin[c] + virial_[c]) / V;
    s.T = v2 / (3.0 * msum);
    s.spin = 0.5 * rot / msum;
    for (int c = 0; c < 3; ++c) s.mean_peculiar_momentum[c] = p[c] / msum;
    s.contacts_per_particle = 2.0 * touching_ / static_cast<double>(g_.size());
    s.sliding_fraction = touching_ > 0 ? static_cast<double>(sliding_) / touching_ : 0.0;
    s.max_overlap = max_overlap_;
    return s;
  }
};

}  // namespace

SimpleShearResult run_simple_shear(const Material& material, const SimpleShearSpec& spec,
                                   const std::function<void(double)>& progress) {
  Rheometer r(material, spec);
  return r.run(progress);
}

}  // namespace basalt::dem
