#include "basalt/coupling/coarse_grain.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "basalt/dem/binary_io.hpp"

namespace basalt::coupling {

namespace {
constexpr double pi = std::numbers::pi;
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

double gauss(double x, double w) {
  return std::exp(-0.5 * (x / w) * (x / w)) / (std::sqrt(2.0 * pi) * w);
}
// P(a < X < b) for X ~ N(0, w^2), written with erfc on the side of the tail so that the
// difference of two numbers close to 1 is never taken.
double gauss_mass(double a, double b, double w) {
  const double s = 1.0 / (w * std::numbers::sqrt2);
  if (a >= 0) return 0.5 * (std::erfc(a * s) - std::erfc(b * s));
  if (b <= 0) return 0.5 * (std::erfc(-b * s) - std::erfc(-a * s));
  return 1.0 - 0.5 * (std::erfc(-a * s) + std::erfc(b * s));
}
}  // namespace

double sphere_slab_volume(double zc, double R, double a, double b) {
  if (b <= a || R <= 0) return 0.0;
  auto F = [R](double s) {
    s = std::clamp(s, -R, R);
    return pi * (R * R * s - s * s * s / 3.0);  // int_0^s pi (R^2 - t^2) dt
  };
  return F(b - zc) - F(a - zc);
}

double sphere_kernel_density(double t, double R, double w) {
  // A sphere much smaller than the kernel: the closed form below cancels catastrophically
  // (terms ~ t^2 R psi for a result ~ R^3 psi), so use its expansion psi + (R^2/10) psi''.
  if (R < 0.01 * w) {
    const double psi = gauss(t, w);
    return psi + R * R / 10.0 * psi * (t * t / (w * w * w * w) - 1.0 / (w * w));
  }
  // int_{-R}^{R} (R^2 - s^2) psi(t - s) ds with x = t - s in [t - R, t + R]:
  // (R^2 - t^2) M0 + 2 t M1 - M2, Gaussian moments M_k = int x^k psi(x) dx on [a, b].
  const double a = t - R, b = t + R;
  const double M0 = gauss_mass(a, b, w);
  const double pa = gauss(a, w), pb = gauss(b, w);
  const double M1 = w * w * (pa - pb);
  const double M2 = w * w * M0 + w * w * (a * pa - b * pb);
  const double I = (R * R - t * t) * M0 + 2.0 * t * M1 - M2;
  return std::max(0.0, 3.0 * I / (4.0 * R * R * R));  // pi I / (4/3 pi R^3)
}

double segment_fraction_in_slab(double z0, double z1, double a, double b) {
  const double lo = std::min(z0, z1), hi = std::max(z0, z1);
  if (hi == lo) return (lo >= a && lo < b) ? 1.0 : 0.0;
  return std::max(0.0, std::min(hi, b) - std::max(lo, a)) / (hi - lo);
}

double segment_kernel_density(double z, double z0, double z1, double w) {
  const double dz = z1 - z0;
  if (std::abs(dz) < 1e-9 * w) return gauss(z - 0.5 * (z0 + z1), w);
  // (1/dz) int_{z - z1}^{z - z0} psi(y) dy
  const double lo = std::min(z - z1, z - z0), hi = std::max(z - z1, z - z0);
  return gauss_mass(lo, hi, w) / std::abs(dz);
}

// ---- the accumulator -------------------------------------------------------------------------
namespace {
// Channels per depth point (per-sample sums).
enum : std::size_t {
  c_vol = 0,   // sum V_i omega                         -> phi
  c_mass,      // sum W_i, W_i = m_i omega               -> rho, weights
  c_dof,       // D = sum W - sum W^2 / sum W             -> unbiased variance normaliser
  c_mv,        // 3: sum W v_a                            -> u_a
  c_K = c_mv + 3,  // 6: sum W (v - ubar)_a (v - ubar)_b about the sample's mean (xx yy zz xy xz yz)
  c_Szz = c_K + 6,  // sum W (z_i - zbar)^2
  c_sc,        // 9: contact stress density sum f_a r_b lambda / A, row-major
  per_point = c_sc + 9
};
// Global channels after the points: base traction sum f / A over base contacts.
constexpr std::size_t n_global = 3;
constexpr std::size_t sym_index[3][3] = {{0, 3, 4}, {3, 1, 5}, {4, 5, 2}};

// Outputs per row, then the globals.
enum : std::size_t {
  o_phi = 0, o_u, o_gd, o_T, o_P, o_tau, o_mu, o_I, o_Txx, o_Tyy, o_Tzz, o_Pc, o_tauc,
  o_uy, o_uz, o_sxx, o_syy, o_tauzx,
  per_row
};
}  // namespace

struct ProfileAccumulator::Impl {
  Box box;
  Scales sc;
  CoarseGrainSettings set;
  double dz = 0, w = 0;  // SI
  std::size_t n = 0;     // points
  std::unique_ptr<BlockAverager> avg;
  std::vector<double> sample;  // channels of the current sample
  // Per-sample scratch per point: sum W v v (6), sum W z', sum W z'^2, sum W^2, with the
  // velocity shifted by u_ref and z' = z - z_p so that the second moments lose no digits.
  std::vector<double> svv, sz, szz, sw2, u_ref;
  std::vector<std::pair<std::size_t, double>> weights;  // (point, omega) of one particle
  std::size_t clipped = 0;

  double z_point(std::size_t p) const { return (static_cast<double>(p) + 0.5) * dz; }

  void init(std::size_t points) {
    n = points;
    avg = std::make_unique<BlockAverager>(n * per_point + n_global, set.max_blocks);
    sample.assign(n * per_point + n_global, 0.0);
    svv.assign(6 * n, 0.0);
    sz.assign(n, 0.0);
    szz.assign(n, 0.0);
    sw2.assign(n, 0.0);
    u_ref.assign(3 * n, 0.0);
  }

  // omega_ip of particle (z, R) for every point it touches.
  void particle_weights(double z, double R) {
    weights.clear();
    const double top = static_cast<double>(n) * dz;
    if (set.method == Averaging::slab) {
      const double lo = std::max(0.0, z - R), hi = std::min(top, z + R);
      if (hi <= lo) return;
      const auto p0 = static_cast<std::size_t>(lo / dz);
      const auto p1 = std::min(n - 1, static_cast<std::size_t>(hi / dz));
      const double V = 4.0 / 3.0 * pi * R * R * R;
      for (std::size_t p = p0; p <= p1; ++p) {
        const double v = sphere_slab_volume(z, R, static_cast<double>(p) * dz,
                                            static_cast<double>(p + 1) * dz);
        if (v > 0) weights.emplace_back(p, v / V / dz);
      }
    } else {
      // Gaussian of the sphere, mirrored at z = 0 (image at -z): cut at 6 w beyond the sphere,
      // where the neglected share is below 1e-9.
      const double reach = R + 6.0 * w;
      // The image at -z only reaches points below reach - z, inside [0, z + reach] anyway.
      const double lo = std::max(0.0, z - reach), hi = std::min(top, z + reach);
      if (hi <= lo) return;
      const auto p0 = static_cast<std::size_t>(lo / dz);
      const auto p1 = std::min(n - 1, static_cast<std::size_t>(hi / dz));
      for (std::size_t p = p0; p <= p1; ++p) {
        const double zp = z_point(p);
        double om = sphere_kernel_density(zp - z, R, w);
        if (zp + z < reach) om += sphere_kernel_density(zp + z, R, w);  // the image, near the base only
        if (om > 0) weights.emplace_back(p, om);
      }
    }
  }

  void add_contact(const ContactSample& c, double zi) {
    const double z1 = zi, z0 = zi - c.branch[2];
    const double A = box.area();
    // The base traction counts every base contact, before the profile's z range is applied:
    // a small sphere sitting in a lattice hole has its centre and the whole branch below z = 0
    // and still carries part of the weight into the base.
    if (c.base) {
      double* g = &sample[n * per_point];
      for (int a = 0; a < 3; ++a) g[a] += c.force[a] / A;
    }
    auto deposit = [&](std::size_t p, double lambda) {
      double* s = &sample[p * per_point + c_sc];
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) s[a * 3 + b] += c.force[a] * c.branch[b] * lambda / A;
    };
    const double lo = std::min(z0, z1), hi = std::max(z0, z1);
    const double top = static_cast<double>(n) * dz;
    if (set.method == Averaging::slab) {
      // The share of the branch in each slab; the part below z = 0 lies in the base.
      if (hi < 0 || lo >= top) return;
      const auto p0 = static_cast<std::size_t>(std::max(0.0, lo) / dz);
      const auto p1 = std::min(n - 1, static_cast<std::size_t>(std::max(0.0, hi) / dz));
      for (std::size_t p = p0; p <= p1; ++p) {
        const double f = segment_fraction_in_slab(z0, z1, static_cast<double>(p) * dz,
                                                  static_cast<double>(p + 1) * dz);
        if (f > 0) deposit(p, f / dz);
      }
    } else {
      const double reach = 6.0 * w;
      if (hi + reach < 0 || lo - reach >= top) return;
      const auto p0 = static_cast<std::size_t>(std::max(0.0, lo - reach) / dz);
      const auto p1 = std::min(n - 1, static_cast<std::size_t>(std::max(0.0, hi + reach) / dz));
      for (std::size_t p = p0; p <= p1; ++p) deposit(p, segment_kernel_density(z_point(p), z0, z1, w));
    }
  }
};

ProfileAccumulator::ProfileAccumulator(const Box& box, const Scales& scales,
                                       const CoarseGrainSettings& settings)
    : impl_(std::make_unique<Impl>()) {
  if (!(box.Lx > 0 && box.Ly > 0)) throw std::invalid_argument("coarse-graining: box area must be > 0");
  if (!(scales.d > 0 && scales.rho_p > 0 && scales.g > 0))
    throw std::invalid_argument("coarse-graining: d, rho_p and g must be > 0");
  if (!(settings.bin_width > 0)) throw std::invalid_argument("coarse-graining: bin_width must be > 0");
  if (settings.method == Averaging::gaussian_kernel && !(settings.kernel_width > 0))
    throw std::invalid_argument("coarse-graining: kernel_width must be > 0");
  impl_->box = box;
  impl_->sc = scales;
  impl_->set = settings;
  impl_->dz = settings.bin_width * scales.d;
  impl_->w = settings.kernel_width * scales.d;
  if (settings.n_points > 0) impl_->init(settings.n_points);
}

ProfileAccumulator::~ProfileAccumulator() = default;
ProfileAccumulator::ProfileAccumulator(ProfileAccumulator&&) noexcept = default;
ProfileAccumulator& ProfileAccumulator::operator=(ProfileAccumulator&&) noexcept = default;

std::string ProfileAccumulator::state() const {
  const Impl& m = *impl_;
  dem::detail::Writer w;
  w.pod(static_cast<std::uint64_t>(m.avg ? m.n : 0));  // 0: no sample yet (points not laid out)
  w.pod(static_cast<std::uint64_t>(m.clipped));
  w.vec(m.u_ref);
  w.str(m.avg ? m.avg->state() : std::string());
  return std::move(w.buf);
}

void ProfileAccumulator::restore_state(const std::string& bytes, const std::string& what) {
  Impl& m = *impl_;
  dem::detail::Reader r;
  r.buf = bytes;
  r.path = what;
  const auto n = r.pod<std::uint64_t>(), clipped = r.pod<std::uint64_t>();
  std::vector<double> u_ref;
  r.vec(u_ref);
  const std::string avg = r.str();
  if (!r.at_end() || (n == 0) != avg.empty() || u_ref.size() != 3 * n ||
      (m.set.n_points > 0 && n != 0 && n != m.set.n_points) || n > (std::uint64_t{1} << 24))
    throw std::runtime_error(what + ": the stored profile accumulator does not fit these settings");
  if (n == 0) return;  // nothing sampled yet
  m.init(n);
  m.avg->restore_state(avg, what);
  m.u_ref = std::move(u_ref);
  m.clipped = clipped;
}

std::size_t ProfileAccumulator::samples() const { return impl_->avg ? impl_->avg->samples() : 0; }
std::size_t ProfileAccumulator::n_points() const { return impl_->n; }

void ProfileAccumulator::add_sample(const ParticleSample& ps, std::span<const ContactSample> contacts) {
  Impl& m = *impl_;
  const std::size_t np = ps.size();
  if (ps.x.size() != np || ps.y.size() != np || ps.vx.size() != np || ps.vy.size() != np ||
      ps.vz.size() != np || ps.radius.size() != np || ps.mass.size() != np)
    throw std::invalid_argument("coarse-graining: particle arrays of different lengths");
  if (!m.avg) {
    // Points up to 1.25 times the highest particle top of the first sample, plus a margin of
    // 4 points for saltating particles; rows above the flow are trimmed in result().
    double top = 0;
    for (std::size_t i = 0; i < np; ++i) top = std::max(top, ps.z[i] + ps.radius[i]);
    if (!(top > 0)) throw std::invalid_argument("coarse-graining: no particle above z = 0");
    m.init(static_cast<std::size_t>(std::ceil(1.25 * top / m.dz)) + 4);
  }
  const std::size_t n = m.n;
  std::fill(m.sample.begin(), m.sample.end(), 0.0);
  std::fill(m.svv.begin(), m.svv.end(), 0.0);
  std::fill(m.sz.begin(), m.sz.end(), 0.0);
  std::fill(m.szz.begin(), m.szz.end(), 0.0);
  std::fill(m.sw2.begin(), m.sw2.end(), 0.0);
  const double top = static_cast<double>(n) * m.dz;

  for (std::size_t i = 0; i < np; ++i) {
    const double R = ps.radius[i], z = ps.z[i];
    if (!(R > 0) || !(ps.mass[i] > 0) || !std::isfinite(z))
      throw std::invalid_argument("coarse-graining: particle " + std::to_string(i) +
                                  " has a non-positive radius or mass or a non-finite position");
    if (z + R > top) ++m.clipped;
    m.particle_weights(z, R);
    const double V = 4.0 / 3.0 * pi * R * R * R;
    const double v[3] = {ps.vx[i], ps.vy[i], ps.vz[i]};
    for (const auto& [p, om] : m.weights) {
      const double W = ps.mass[i] * om;
      double* s = &m.sample[p * per_point];
      s[c_vol] += V * om;
      s[c_mass] += W;
      for (int a = 0; a < 3; ++a) s[c_mv + a] += W * v[a];
      double dv[3];
      for (int a = 0; a < 3; ++a) dv[a] = v[a] - m.u_ref[3 * p + a];
      double* vv = &m.svv[6 * p];
      vv[0] += W * dv[0] * dv[0];
      vv[1] += W * dv[1] * dv[1];
      vv[2] += W * dv[2] * dv[2];
      vv[3] += W * dv[0] * dv[1];
      vv[4] += W * dv[0] * dv[2];
      vv[5] += W * dv[1] * dv[2];
      const double zr = z - m.z_point(p);
      m.sz[p] += W * zr;
      m.szz[p] += W * zr * zr;
      m.sw2[p] += W * W;
    }
  }
  // Per-point second moments about the sample's own mean.
  for (std::size_t p = 0; p < n; ++p) {
    double* s = &m.sample[p * per_point];
    const double M = s[c_mass];
    if (!(M > 0)) continue;
    double du[3];
    for (int a = 0; a < 3; ++a) du[a] = s[c_mv + a] / M - m.u_ref[3 * p + a];
    const int ia[6] = {0, 1, 2, 0, 0, 1}, ib[6] = {0, 1, 2, 1, 2, 2};
    for (int k = 0; k < 6; ++k) s[c_K + k] = m.svv[6 * p + k] - M * du[ia[k]] * du[ib[k]];
    s[c_Szz] = m.szz[p] - m.sz[p] * m.sz[p] / M;
    s[c_dof] = M - m.sw2[p] / M;
  }
  for (const ContactSample& c : contacts) {
    if (c.i >= np)
      throw std::invalid_argument("coarse-graining: contact refers to particle " +
                                  std::to_string(c.i) + " of " + std::to_string(np));
    m.add_contact(c, ps.z[c.i]);
  }
  m.avg->add(m.sample);
  // Reference velocities for the next sample's moments: the running mean so far.
  const std::vector<double> mean = m.avg->mean();
  for (std::size_t p = 0; p < n; ++p) {
    const double M = mean[p * per_point + c_mass];
    if (M > 0)
      for (int a = 0; a < 3; ++a) m.u_ref[3 * p + a] = mean[p * per_point + c_mv + a] / M;
  }
}

namespace {
// Derivative of f on the points z by central differences, one-sided at the two ends.
std::vector<double> derivative(const std::vector<double>& z, const std::vector<double>& f) {
  const std::size_t n = f.size();
  std::vector<double> d(n, nan);
  if (n < 2) return d;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t lo = k == 0 ? 0 : k - 1, hi = k + 1 == n ? n - 1 : k + 1;
    d[k] = (f[hi] - f[lo]) / (z[hi] - z[lo]);
  }
  return d;
}
}  // namespace

CoarseGrainedProfile ProfileAccumulator::result() const {
  const Impl& m = *impl_;
  if (!m.avg || m.avg->samples() == 0) throw std::runtime_error("coarse-graining: no samples");
  const double A = m.box.area(), d = m.sc.d, g = m.sc.g, rho_p = m.sc.rho_p;
  const double vel = std::sqrt(g * d), stress = rho_p * g * d;

  // Rows: every point up to the highest one with phi >= min_phi (decided on the full average).
  const std::vector<double> mean = m.avg->mean();
  std::size_t rows = 0;
  for (std::size_t p = 0; p < m.n; ++p)
    if (mean[p * per_point + c_vol] / A >= m.set.min_phi) rows = p + 1;
  if (rows == 0) throw std::runtime_error("coarse-graining: no depth point reaches min_phi");
  std::vector<double> zr(rows);
  for (std::size_t p = 0; p < rows; ++p) zr[p] = m.z_point(p);

  const bool correct = m.set.subtract_mean_shear;
  const std::size_t npts = m.n;
  auto fields = [&, rows, npts](std::span<const double> c) {
    std::vector<double> out(rows * per_row + 3 + 3, nan);
    std::vector<std::vector<double>> u(3, std::vector<double>(rows, nan));
    for (std::size_t p = 0; p < rows; ++p) {
      const double M = c[p * per_point + c_mass];
      for (int a = 0; a < 3; ++a) u[a][p] = M > 0 ? c[p * per_point + c_mv + a] / M : nan;
    }
    std::vector<std::vector<double>> grad(3);
    for (int a = 0; a < 3; ++a) grad[a] = derivative(zr, u[a]);
    for (std::size_t p = 0; p < rows; ++p) {
      const double* s = &c[p * per_point];
      double* o = &out[p * per_row];
      const double M = s[c_mass], D = s[c_dof], rho = M / A;
      o[o_phi] = s[c_vol] / A;
      o[o_u] = u[0][p] / vel;
      o[o_gd] = grad[0][p] * std::sqrt(d / g);
      double Tab[3][3];
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          double K = s[c_K + sym_index[a][b]];
          if (correct) {
            const double ga = std::isfinite(grad[a][p]) ? grad[a][p] : 0.0;
            const double gb = std::isfinite(grad[b][p]) ? grad[b][p] : 0.0;
            K -= ga * gb * s[c_Szz];
          }
          Tab[a][b] = D > 0 ? K / D : nan;
        }
      o[o_Txx] = Tab[0][0] / (g * d);
      o[o_Tyy] = Tab[1][1] / (g * d);
      o[o_Tzz] = Tab[2][2] / (g * d);
      o[o_T] = (Tab[0][0] + Tab[1][1] + Tab[2][2]) / (3.0 * g * d);
      const double Pc = s[c_sc + 8], tauc = -s[c_sc + 2];  // sigma_zz, -sigma_xz of contacts
      // Kinetic part rho T: zero where no mass ever was (or no fluctuation can be measured,
      // D = 0: one particle at a time); the contact part may still cross such a slab.
      const bool kin = M > 0 && D > 0;
      const double P = (kin ? rho * Tab[2][2] : 0.0) + Pc, tau = (kin ? -rho * Tab[0][2] : 0.0) + tauc;
      o[o_uy] = u[1][p] / vel;
      o[o_uz] = u[2][p] / vel;
      o[o_sxx] = ((kin ? rho * Tab[0][0] : 0.0) + s[c_sc + 0]) / stress;
      o[o_syy] = ((kin ? rho * Tab[1][1] : 0.0) + s[c_sc + 4]) / stress;
      o[o_tauzx] = ((kin ? -rho * Tab[2][0] : 0.0) - s[c_sc + 6]) / stress;
      o[o_P] = P / stress;
      o[o_tau] = tau / stress;
      o[o_Pc] = Pc / stress;
      o[o_tauc] = tauc / stress;
      o[o_mu] = tau / P;
      o[o_I] = P > 0 ? o[o_gd] / std::sqrt(P / stress) : nan;
    }
    const double* gl = &c[npts * per_point];
    out[rows * per_row + 0] = -gl[0] / stress;  // tau_base: the base pulls the flow up-slope
    out[rows * per_row + 1] = gl[2] / stress;   // P_base
    out[rows * per_row + 2] = -gl[0] / gl[2];   // mu_w
    // Whole layer: slab sums over every point (rows above the trimmed profile included).
    double mv = 0, mass = 0, vol = 0;
    for (std::size_t p = 0; p < npts; ++p) {
      mv += c[p * per_point + c_mv];
      mass += c[p * per_point + c_mass];
      vol += c[p * per_point + c_vol];
    }
    out[rows * per_row + 3] = mv * m.dz / A / (rho_p * d * vel);  // mass flux
    out[rows * per_row + 4] = vol * m.dz / A / d;                 // hold-up
    out[rows * per_row + 5] = mass > 0 ? mv / mass / vel : nan;   // u_layer
    return out;
  };
  const BlockedEstimate e = m.avg->estimate(fields);

  CoarseGrainedProfile r;
  continuum::Profile& pr = r.profile;
  pr.resize(rows);
  ProfileErrors& er = r.errors;
  for (auto* v : {&er.phi, &er.u, &er.gammadot, &er.T, &er.P, &er.tau, &er.mu, &er.I, &r.Txx,
                  &r.Tyy, &r.Tzz, &r.Txx_err, &r.Tyy_err, &r.Tzz_err, &r.P_contact, &r.tau_contact,
                  &r.uy, &r.uz, &r.uy_err, &r.uz_err, &r.sigma_xx, &r.sigma_yy, &r.tau_zx,
                  &r.sigma_xx_err, &r.sigma_yy_err, &r.tau_zx_err})
    v->resize(rows);
  for (std::size_t p = 0; p < rows; ++p) {
    auto val = [&](std::size_t o) { return e.value[p * per_row + o]; };
    auto err = [&](std::size_t o) { return e.error[p * per_row + o]; };
    pr.z[p] = zr[p] / d;
    pr.phi[p] = val(o_phi), er.phi[p] = err(o_phi);
    pr.u[p] = val(o_u), er.u[p] = err(o_u);
    pr.gammadot[p] = val(o_gd), er.gammadot[p] = err(o_gd);
    pr.T[p] = val(o_T), er.T[p] = err(o_T);
    pr.P[p] = val(o_P), er.P[p] = err(o_P);
    pr.tau[p] = val(o_tau), er.tau[p] = err(o_tau);
    pr.mu[p] = val(o_mu), er.mu[p] = err(o_mu);
    pr.I[p] = val(o_I), er.I[p] = err(o_I);
    r.Txx[p] = val(o_Txx), r.Txx_err[p] = err(o_Txx);
    r.Tyy[p] = val(o_Tyy), r.Tyy_err[p] = err(o_Tyy);
    r.Tzz[p] = val(o_Tzz), r.Tzz_err[p] = err(o_Tzz);
    r.uy[p] = val(o_uy), r.uy_err[p] = err(o_uy);
    r.uz[p] = val(o_uz), r.uz_err[p] = err(o_uz);
    r.sigma_xx[p] = val(o_sxx), r.sigma_xx_err[p] = err(o_sxx);
    r.sigma_yy[p] = val(o_syy), r.sigma_yy_err[p] = err(o_syy);
    r.tau_zx[p] = val(o_tauzx), r.tau_zx_err[p] = err(o_tauzx);
    r.P_contact[p] = val(o_Pc);
    r.tau_contact[p] = val(o_tauc);
  }
  const std::size_t gb = rows * per_row;
  r.tau_base = e.value[gb], r.tau_base_err = e.error[gb];
  r.P_base = e.value[gb + 1], r.P_base_err = e.error[gb + 1];
  r.mu_w = e.value[gb + 2], r.mu_w_err = e.error[gb + 2];
  r.mass_flux = e.value[gb + 3], r.mass_flux_err = e.error[gb + 3];
  r.hold_up = e.value[gb + 4], r.hold_up_err = e.error[gb + 4];
  r.u_layer = e.value[gb + 5], r.u_layer_err = e.error[gb + 5];
  r.tau_mass_flux = e.tau_int[gb + 3];
  r.block_mass_flux = e.block_samples[gb + 3];
  r.mass_flux_converged = e.plateau[gb + 3];
  r.tau_u.resize(rows), r.tau_T.resize(rows), r.tau_phi.resize(rows);
  for (std::size_t p = 0; p < rows; ++p) {
    r.tau_u[p] = e.tau_int[p * per_row + o_u];
    r.tau_T[p] = e.tau_int[p * per_row + o_T];
    r.tau_phi[p] = e.tau_int[p * per_row + o_phi];
  }
  r.h = pr.z.back();
  r.n_samples = m.avg->samples();
  r.clipped_particles = m.clipped;
  for (std::size_t o = 0; o < e.value.size(); ++o) {
    if (!std::isfinite(e.value[o])) continue;
    r.longest_block = std::max(r.longest_block, e.block_samples[o]);
    if (e.n_blocks[o] > 0)
      r.fewest_blocks = r.fewest_blocks == 0 ? e.n_blocks[o] : std::min(r.fewest_blocks, e.n_blocks[o]);
    if (!e.plateau[o] && e.error[o] > 0) r.errors_converged = false;
  }
  return r;
}

Vec3 minimum_image_branch(const Vec3& xi, const Vec3& xj, const Box& box) {
  Vec3 r{xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]};
  r[0] -= box.Lx * std::round(r[0] / box.Lx);
  r[1] -= box.Ly * std::round(r[1] / box.Ly);
  return r;
}

continuum::ModelResult dem_model_result(const CoarseGrainedProfile& cg, double h_b) {
  continuum::ModelResult r;
  r.model = "dem";
  r.profile = cg.profile;
  const double z_b = cg.profile.size() ? cg.profile.z.front() : 0.5;
  r.summary = continuum::summarize(cg.profile, cg.h, z_b);
  r.h_b = h_b;
  r.extras["n_samples"] = static_cast<double>(cg.n_samples);
  r.extras["tau_base"] = cg.tau_base;
  r.extras["tau_base_err"] = cg.tau_base_err;
  r.extras["P_base"] = cg.P_base;
  r.extras["P_base_err"] = cg.P_base_err;
  r.extras["mu_w"] = cg.mu_w;
  r.extras["mu_w_err"] = cg.mu_w_err;
  r.extras["error_block_samples"] = static_cast<double>(cg.longest_block);
  r.extras["error_blocks_min"] = static_cast<double>(cg.fewest_blocks);
  // Whole-layer means and the lowest row's errors, for comparisons between runs and codes.
  r.extras["mass_flux"] = cg.mass_flux;
  r.extras["mass_flux_err"] = cg.mass_flux_err;
  r.extras["hold_up_slabs"] = cg.hold_up;
  r.extras["hold_up_slabs_err"] = cg.hold_up_err;
  r.extras["u_layer"] = cg.u_layer;
  r.extras["u_layer_err"] = cg.u_layer_err;
  if (cg.profile.size()) {
    r.extras["u_b_err"] = cg.errors.u.front();
    r.extras["T_b_err"] = cg.errors.T.front();
    r.extras["phi_b_err"] = cg.errors.phi.front();
  }
  // Integrated autocorrelation times (samples) behind the errors: the flux, the basal row and
  // the longest of u, T, phi over the rows with phi >= 0.1 (docs/coarse-graining-errors.md).
  r.extras["tau_int_mass_flux"] = cg.tau_mass_flux;
  r.extras["error_block_samples_mass_flux"] = static_cast<double>(cg.block_mass_flux);
  r.extras["errors_converged_mass_flux"] = cg.mass_flux_converged ? 1.0 : 0.0;
  double tu = 0, tT = 0, tp = 0;
  for (std::size_t p = 0; p < cg.profile.size() && p < cg.tau_u.size(); ++p) {
    if (!(cg.profile.phi[p] >= 0.1)) continue;
    if (std::isfinite(cg.tau_u[p])) tu = std::max(tu, cg.tau_u[p]);
    if (std::isfinite(cg.tau_T[p])) tT = std::max(tT, cg.tau_T[p]);
    if (std::isfinite(cg.tau_phi[p])) tp = std::max(tp, cg.tau_phi[p]);
  }
  if (!cg.tau_u.empty()) {
    r.extras["tau_int_u_b"] = cg.tau_u.front();
    r.extras["tau_int_T_b"] = cg.tau_T.front();
    r.extras["tau_int_phi_b"] = cg.tau_phi.front();
  }
  r.extras["tau_int_u_max"] = tu;
  r.extras["tau_int_T_max"] = tT;
  r.extras["tau_int_phi_max"] = tp;
  return r;
}

}  // namespace basalt::coupling
