// The physics of the column model: node-local constitutive evaluation, base conditions, the
// dense-core target and the initial mesh. Equations are numbered as in docs/column-equations.md.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "column_internal.hpp"

namespace basalt::continuum {

namespace {
// Gauss-Legendre nodes and weights on [-1, 1] (Newton on P_n), computed once.
template <int n>
struct GaussLegendre {
  double x[n], w[n];
  GaussLegendre() {
    for (int i = 0; i < n; ++i) {
      double z = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5)), dp = 1.0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1.0, p1 = z;
        for (int k = 2; k <= n; ++k) {
          const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = n * (z * p1 - p0) / (z * z - 1.0);
        const double dz = p1 / dp;
        z -= dz;
        if (std::abs(dz) < 1e-16) break;
      }
      x[i] = z;
      w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
  }
};
}  // namespace

BumpyWallIntegrals bumpy_wall_integrals(double s, double psi) {
  // Maxwellian bumpy wall (column.hpp; derivation in docs/column-base-energy.md): integrals over the
  // cap a in [0, psi], azimuth b in [0, 2 pi) of the struck faces' half-range moments j2, j3
  // at t = -s sin(a) cos(b), weight w = 1/(pi sin^2 psi). The integrand is even in b, so
  // b runs over [0, pi] and counts twice. 16 x 32 Gauss-Legendre nodes: relative error
  // < 1e-14 for s <= 3, < 1e-8 for s <= 10, < 3e-6 up to s = 25 at any psi, and smooth in s
  // (fixed nodes), which the Jacobian's central difference needs.
  constexpr int na = 16, nb = 32;
  static const GaussLegendre<na> ga;
  static const GaussLegendre<nb> gb;
  if (!(psi > 1e-6)) {  // flat frictionless wall: every face normal is n, k_x = 0
    return {0.5, 0.0, std::sqrt(2.0 / std::numbers::pi)};
  }
  const double inv_sqrt2 = 1.0 / std::numbers::sqrt2;
  const double inv_sqrt2pi = 1.0 / std::sqrt(2.0 * std::numbers::pi);
  const double sin_psi = std::sin(psi);
  // w dOmega = sin(a) da db / (pi sin^2 psi); the two half-intervals' Jacobians psi/2, pi/2
  // and the factor 2 of the even b-integrand combine into psi / (2 sin^2 psi).
  const double scale = psi / (2.0 * sin_psi * sin_psi);
  double normal = 0.0, shear = 0.0, impact = 0.0;
  for (int i = 0; i < na; ++i) {
    const double a = 0.5 * psi * (ga.x[i] + 1.0);
    const double sa = std::sin(a), ca = std::cos(a);
    double n_b = 0.0, s_b = 0.0, i_b = 0.0;
    for (int j = 0; j < nb; ++j) {
      const double b = 0.5 * std::numbers::pi * (gb.x[j] + 1.0);
      const double kx = sa * std::cos(b);
      const double t = -s * kx;
      const double Phi = 0.5 * std::erfc(-t * inv_sqrt2);
      const double ph = inv_sqrt2pi * std::exp(-0.5 * t * t);
      const double j2 = (1.0 + t * t) * Phi + t * ph;
      const double j3 = (t * t * t + 3.0 * t) * Phi + (t * t + 2.0) * ph;
      n_b += gb.w[j] * j2;
      s_b -= gb.w[j] * j2 * kx;
      i_b += gb.w[j] * j3;
    }
    const double wa = ga.w[i] * sa * scale;
    normal += wa * ca * n_b;
    shear += wa * s_b;
    impact += wa * i_b;
  }
  return {normal, shear, impact};
}

double base_dissipation(BaseEnergyModel model, const BaseConditions& b) {
  switch (model) {
    case BaseEnergyModel::reconstructed_richman: {
      // (B3) D_b = sqrt(2/pi) (1 - e_w) N_b sqrt(T_b) * 2(1 - cos psi)/sin^2 psi, with
      // 2(1-cos psi)/sin^2 psi = 2/(1 + cos psi) (-> 1 on the flat wall, no cancellation).
      const double psi_factor = 2.0 / (1.0 + std::cos(b.psi));
      return std::sqrt(2.0 / std::numbers::pi) * (1.0 - b.e_w) * b.N_b * std::sqrt(b.T_b) *
             psi_factor;
    }
    case BaseEnergyModel::jenkins_louge_flat: {
      // (B3') Jenkins & Louge (1997) small-friction flat wall: the flux into the flow is
      // [(21/16) mu_w^2 (1+e_w) - (3/8)(1-e_w)] sqrt(3 T) N; written as D_b = S_b u_b - Q_b so
      // the solver's structure Q_b = S_b u_b - D_b is unchanged.
      const double q = (21.0 / 16.0 * b.mu_pw * b.mu_pw * (1.0 + b.e_w) - 0.375 * (1.0 - b.e_w)) *
                       std::sqrt(3.0 * b.T_b) * b.N_b;
      return b.S_b * b.u_b - q;
    }
    case BaseEnergyModel::maxwellian_bumpy: {
      // D_b/N_b = (1 - e_w^2)/2 T^1.5 impact / ((1 + e_w) T normal): the normal stress and the
      // dissipation are carried by the same base collisions, so the unknown number density at
      // contact cancels. s = u_b/sqrt(T_b) with u_b from the slip condition (B1).
      const double sqT = std::sqrt(b.T_b);
      const BumpyWallIntegrals I = bumpy_wall_integrals(b.u_b / sqT, b.psi);
      return 0.5 * (1.0 - b.e_w) * b.N_b * sqT * I.impact / I.normal;
    }
  }
  return 0.0;
}

ColumnSolveError::ColumnSolveError(const std::string& what, double residual,
                                   std::vector<IterationRecord> history,
                                   std::string last_converged)
    : std::runtime_error(what),
      residual_(residual),
      history_(std::move(history)),
      last_converged_(std::move(last_converged)) {}

const CalibratedWallTable& calibrated_wall_table() {
  // basalt calibrate --model column_wall on the theta = 25 deg roughness series, with --softness
  // and the correlation length floored at d (cases/calibration/column_wall.toml,
  // docs/column-calibrated-wall.md "The calibrated wall").
  static const CalibratedWallTable table{
      {0, 0.149931, 0.249985, 0.349981, 0.450081, 0.550123, 0.650226, 0.75},
      {0.178791, 0.169272, 0.118645, 0.0885746, 0.0563974, 0.0854821, 0.0831403, 0.0506331},
      {1.45288, 0.832021, 0.445074, 0.207905, 0.069531, 0.010977, 0.00270062, 0},
      0.622575,  // wall_layer_viscosity (W3), measured on the slipping runs' two lowest bins
      0.774726,  // wall_layer_mass (d)
      // the softness slope d(dilation)/d(kappa), from runs of four nodes' cases at E = 5e8 and 5e6 Pa
      {0.249985, 0.349981, 0.450081, 0.550123},
      {40.5909, 25.7442, 13.2617, -1.27733},
      0.00130457,  // reference_softness: the node runs' mean kappa (E = 5e7 Pa, H = 20 d)
      // (R1) the lowest layer's slip coefficient C = tan(theta) sqrt(T_b)/u_b on each node's lowest bin
      {0.0375011, 0.0610896, 0.0844335, 0.115584, 0.181013, 0.295723, 0.292151, 0.306003},
      // (W4) the layer's extra shear work dissipated in place: on the nodes whose base does not slip
      {0, 0, 0, 0, 0, 1, 1, 1},
      // (R2) the lowest layer's temperature over the column's at 2.5 d, on each node's lowest bin
      {5.25648, 5.11308, 4.30408, 2.50425, 1.41813, 0.914448, 0.865238, 0.642175}};
  return table;
}

namespace {
// Piecewise linear in x through the nodes (xs increasing), held constant outside them.
double piecewise_linear_held(const std::vector<double>& xs, const std::vector<double>& ys, double x) {
  if (x <= xs.front()) return ys.front();
  if (x >= xs.back()) return ys.back();
  const std::size_t i = static_cast<std::size_t>(std::upper_bound(xs.begin(), xs.end(), x) - xs.begin());
  const double w = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
  return (1.0 - w) * ys[i - 1] + w * ys[i];
}

// A per-node column of the table (empty: not given) has one value per R_a node.
void require_one_per_node(const CalibratedWallTable& t, const std::vector<double>& column, const char* name) {
  if (!column.empty() && column.size() != t.R_a.size())
    throw std::invalid_argument(std::string("calibrated wall table: ") + name + " needs one value per R_a node");
}

// The softness term of (W1): dilation_per_softness(R_a) (kappa - reference); 0 without nodes or kappa.
double softness_dilation(const CalibratedWallTable& t, double R_a, double softness) {
  const std::size_t n = t.softness_R_a.size();
  if (t.dilation_per_softness.size() != n)
    throw std::invalid_argument("calibrated wall table: softness_R_a and dilation_per_softness need the same "
                                "number of nodes");
  if (n == 0) return 0.0;
  for (std::size_t i = 1; i < n; ++i)
    if (!(t.softness_R_a[i] > t.softness_R_a[i - 1]))
      throw std::invalid_argument("calibrated wall table: softness_R_a must increase strictly");
  if (!(t.reference_softness > 0.0 && std::isfinite(t.reference_softness)))
    throw std::invalid_argument("calibrated wall table: softness nodes need a finite reference_softness > 0");
  if (std::isnan(softness)) return 0.0;  // not known: the softness of the calibration runs
  if (!(softness >= 0.0 && std::isfinite(softness)))
    throw std::invalid_argument("calibrated wall: the softness (P_w/E*)^(2/3) must be finite and >= 0");
  return piecewise_linear_held(t.softness_R_a, t.dilation_per_softness, R_a) * (softness - t.reference_softness);
}
}  // namespace

CalibratedWallState calibrated_wall_state(const CalibratedWallTable& t, double R_a, double softness) {
  const std::size_t n = t.R_a.size();
  if (n == 0 || t.dilation.size() != n || t.slip_factor.size() != n)
    throw std::invalid_argument("calibrated wall table: R_a, dilation and slip_factor need the same "
                                "number of nodes, at least one");
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0 && !(t.R_a[i] > t.R_a[i - 1]))
      throw std::invalid_argument("calibrated wall table: R_a must increase strictly");
    if (!(t.dilation[i] >= 0.0 && t.dilation[i] < 0.6) || !(t.slip_factor[i] >= 0.0))
      throw std::invalid_argument("calibrated wall table: node " + std::to_string(i) +
                                  " needs dilation in [0, 0.6) and slip_factor >= 0");
  }
  if (!(t.wall_layer_viscosity > 0.0 && t.wall_layer_viscosity <= 1.0) || !(t.wall_layer_mass > 0.0))
    throw std::invalid_argument("calibrated wall table: wall_layer_viscosity must be in (0, 1] and "
                                "wall_layer_mass > 0");
  if (!(R_a >= 0.0)) throw std::invalid_argument("calibrated wall: R_a must be >= 0");
  const double dilation =
      std::max(0.0, piecewise_linear_held(t.R_a, t.dilation, R_a) + softness_dilation(t, R_a, softness));
  require_one_per_node(t, t.base_slip_coefficient, "base_slip_coefficient");
  require_one_per_node(t, t.lowest_layer_temperature_ratio, "lowest_layer_temperature_ratio");
  if (!t.layer_work_dissipated.empty()) {
    require_one_per_node(t, t.layer_work_dissipated, "layer_work_dissipated");
    for (const double x : t.layer_work_dissipated)
      if (!(x >= 0.0 && x <= 1.0))
        throw std::invalid_argument("calibrated wall table: layer_work_dissipated values must be in [0, 1]");
  }
  const double chi =
      t.layer_work_dissipated.empty() ? 0.0 : piecewise_linear_held(t.R_a, t.layer_work_dissipated, R_a);
  if (R_a <= t.R_a.front()) return {dilation, t.slip_factor.front(), chi};
  if (R_a >= t.R_a.back()) return {dilation, t.slip_factor.back(), chi};
  const auto it = std::upper_bound(t.R_a.begin(), t.R_a.end(), R_a);
  const std::size_t i = static_cast<std::size_t>(it - t.R_a.begin());
  const double w = (R_a - t.R_a[i - 1]) / (t.R_a[i] - t.R_a[i - 1]);
  const double a = t.slip_factor[i - 1], b = t.slip_factor[i];
  // The slip factor spans 1.5 decades over the series: interpolate its logarithm, except towards
  // a node that does not slip.
  if (a == 0.0 || b == 0.0) return {dilation, (1.0 - w) * a + w * b, chi};
  return {dilation, std::exp((1.0 - w) * std::log(a) + w * std::log(b)), chi};
}

double lowest_layer_temperature_from_interior(const CalibratedWallTable& t, double R_a, double T_interior) {
  if (t.lowest_layer_temperature_ratio.empty()) return std::numeric_limits<double>::quiet_NaN();
  require_one_per_node(t, t.lowest_layer_temperature_ratio, "lowest_layer_temperature_ratio");
  for (const double r : t.lowest_layer_temperature_ratio)
    if (!(r > 0.0 && std::isfinite(r)))
      throw std::invalid_argument("calibrated wall table: lowest_layer_temperature_ratio values must be finite and > 0");
  if (!(T_interior > 0.0 && std::isfinite(T_interior)))
    throw std::invalid_argument("lowest_layer_temperature_from_interior: the interior's T must be finite and > 0");
  // (R2) the layer below is agitated by the interior above it: its temperature in units of the
  // interior's, a property of the base, spans a decade over the series (hot over slipping bases,
  // colder than the interior over the bases that hold their lowest grains), so its logarithm is
  // interpolated.
  std::vector<double> log_r;
  for (const double r : t.lowest_layer_temperature_ratio) log_r.push_back(std::log(r));
  return T_interior * std::exp(piecewise_linear_held(t.R_a, log_r, R_a));
}

double lowest_layer_temperature_from_slip(const CalibratedWallTable& t, double R_a, double u_b, double tan_theta) {
  if (t.base_slip_coefficient.empty()) return std::numeric_limits<double>::quiet_NaN();
  require_one_per_node(t, t.base_slip_coefficient, "base_slip_coefficient");
  for (const double C : t.base_slip_coefficient)
    if (!(C > 0.0 && std::isfinite(C)))
      throw std::invalid_argument("calibrated wall table: base_slip_coefficient values must be finite and > 0");
  if (!(tan_theta > 0.0)) throw std::invalid_argument("lowest_layer_temperature: tan(theta) must be > 0");
  // (R1) mu = C u_b / sqrt(T_b): the stress ratio the base's collisions transmit grows with the
  // lowest grains' velocity over their fluctuation speed (a bumpy wall's slip relation).
  const double C = piecewise_linear_held(t.R_a, t.base_slip_coefficient, R_a);
  const double v = C * u_b / tan_theta;
  return v * v;
}

namespace column {
namespace {
constexpr double pi = std::numbers::pi;

// f1(phi) = phi [1 + 2(1+e) phi g0] and its derivative (g0' from the closures).
inline void f1_and_derivative(double phi, const KineticConstants& k, double& f1, double& df1) {
  const double g0 = radial_distribution(phi, k.phi_c);
  const double dg0 = radial_distribution_derivative(phi, k.phi_c);
  const double b = 2.0 * (1.0 + k.e_n);
  f1 = phi * (1.0 + b * phi * g0);
  df1 = 1.0 + b * (2.0 * phi * g0 + phi * phi * dg0);
}

inline double phi_from_logit(double zeta, double phi_c) {
  // phi = phi_c / (1 + exp(-zeta)), evaluated so that neither end loses precision.
  if (zeta >= 0.0) return phi_c / (1.0 + std::exp(-zeta));
  const double e = std::exp(zeta);
  return phi_c * e / (1.0 + e);
}
}  // namespace

double phi_logit(double phi, double phi_c) { return std::log(phi / (phi_c - phi)); }

double solve_phi(double p, const KineticConstants& k, double guess_logit) {
  // Solve g(zeta) = ln f1(phi(zeta)) - ln p = 0 with phi = phi_c/(1+e^-zeta). In zeta the
  // function is close to linear with slope 1 at both ends (f1 ~ phi for phi -> 0 and
  // f1 ~ 1/(phi_c - phi) at jamming), so Newton converges from anywhere; a bracket guards it.
  if (!(p > 0.0) || !std::isfinite(p)) throw std::domain_error("solve_phi: p must be > 0");
  const double lnp = std::log(p);
  double lo = -745.0, hi = 745.0;  // bracket in zeta
  double zeta = guess_logit > -1e300 ? guess_logit : lnp - std::log(2.0);
  zeta = std::clamp(zeta, -700.0, 36.0);
  for (int it = 0; it < 80; ++it) {
    const double phi = phi_from_logit(zeta, k.phi_c);
    if (!(phi > 0.0 && phi < k.phi_c)) {  // zeta so large that phi rounds to phi_c
      hi = std::min(hi, zeta);
      zeta = 0.5 * (lo + hi);
      continue;
    }
    double f1, df1;
    f1_and_derivative(phi, k, f1, df1);
    const double g = std::log(f1) - lnp;
    if (g > 0.0) hi = std::min(hi, zeta); else lo = std::max(lo, zeta);
    const double dphi_dzeta = phi * (k.phi_c - phi) / k.phi_c;
    const double dg = df1 / f1 * dphi_dzeta;
    if (g == 0.0) return zeta;
    double next = zeta - g / dg;
    if (!(next > lo && next < hi)) next = 0.5 * (std::max(lo, -700.0) + std::min(hi, 36.0));
    // Converged when the step no longer moves phi by more than a few ulps (in zeta the
    // iterates can oscillate at round-off near jamming, where phi_c - phi is tiny).
    if (std::abs(phi_from_logit(next, k.phi_c) - phi) <= 4e-16 * phi) return next;
    zeta = next;
  }
  return zeta;  // bracket width at round-off; the result is as accurate as doubles allow
}

double dense_core_phi(double theta_deg, const KineticConstants& k) {
  // Local balance without conduction (appendix C): mu_EKT(phi) = kt_friction(phi) = tan(theta).
  const double target = std::tan(theta_deg * pi / 180.0);
  const double top = k.phi_c * (1.0 - 1e-12);
  // The dense branch starts at the local maximum of mu_EKT (near phi = 0.5): golden search.
  double a = 0.3, b = top;
  const double gr = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = b - gr * (b - a), x2 = a + gr * (b - a);
  double f1 = kt_friction(x1, k), f2 = kt_friction(x2, k);
  for (int it = 0; it < 80; ++it) {
    if (f1 > f2) { b = x2; x2 = x1; f2 = f1; x1 = b - gr * (b - a); f1 = kt_friction(x1, k); }
    else { a = x1; x1 = x2; f1 = f2; x2 = a + gr * (b - a); f2 = kt_friction(x2, k); }
  }
  const double phi_max = 0.5 * (a + b);
  const double mu_max = kt_friction(phi_max, k);
  const double mu_jam = kt_friction(top, k);
  if (!(target < mu_max && target > mu_jam)) {
    std::ostringstream os;
    os << "no steady column flow: tan(theta) = " << target << " (theta = " << theta_deg
       << " deg) is outside the dense branch of the kinetic-theory friction, (" << mu_jam
       << ", " << mu_max << ") = (mu at jamming, mu at phi = " << phi_max << ")"
       << (target <= mu_jam ? ": below the onset of flow" : ": too steep, the flow accelerates");
    throw NoSteadyFlow(os.str());
  }
  double lo = phi_max, hi = top;  // mu decreasing on [lo, hi]
  for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (kt_friction(mid, k) > target) lo = mid; else hi = mid;
  }
  return 0.5 * (lo + hi);
}

Physics make_physics(const ContinuumScene& scene, const ColumnOptions& opt) {
  if (!(scene.theta_deg > 0.0 && scene.theta_deg < 90.0))
    throw std::invalid_argument("column: theta must lie in (0, 90) deg");
  if (!(scene.hold_up > 0.0)) throw std::invalid_argument("column: hold-up M must be > 0");
  if (!(scene.R_a >= 0.0 && scene.R_a <= 1.0))
    throw std::invalid_argument("column: R_a must lie in [0, 1]");
  if (!(opt.m_eps > 0.0 && opt.m_eps < 0.01 * scene.hold_up))
    throw std::invalid_argument("column: m_eps must lie in (0, M/100)");
  Physics p;
  p.k = KineticConstants::from(scene.kinetic);
  const double th = scene.theta_deg * pi / 180.0;
  p.c = std::cos(th);
  p.s = std::sin(th);
  p.tan_t = std::tan(th);
  p.M = scene.hold_up;
  p.m_eps = opt.m_eps;
  p.cond_scale = opt.conductivity_scale;
  p.L_floor = opt.correlation_length_floor;
  p.R_a = scene.R_a;
  p.flat = scene.R_a == 0.0;
  p.psi = roughness_angle(scene.R_a);
  p.e_w = std::isnan(opt.e_w) ? scene.e_n_base : opt.e_w;
  if (!(p.e_w >= 0.0 && p.e_w <= 1.0)) throw std::invalid_argument("column: e_w must be in [0,1]");
  p.mu_pw = scene.mu_pw;
  if (opt.frictional_base_restitution && !p.flat) {
    if (!(p.mu_pw >= 0.0)) throw std::invalid_argument("column: mu_pw must be >= 0");
    p.e_w = effective_restitution(p.e_w, p.mu_pw);  // Chialvo-Sundaresan, as the bulk's e_eff
  }
  p.energy = p.flat ? opt.flat_base_energy : opt.base_energy;
  p.custom = opt.custom_base_dissipation ? &opt.custom_base_dissipation : nullptr;
  if (!p.flat && p.energy == BaseEnergyModel::jenkins_louge_flat && !p.custom)
    throw std::invalid_argument("column: the Jenkins-Louge energy condition is for R_a = 0 only");
  if (opt.manufactured) {
    p.phi_star = 0.55;
  } else {
    p.phi_star = dense_core_phi(scene.theta_deg, p.k);
    if (p.flat) {
      try {
        p.flat_slip_length = flat_base_slip_length(p.tan_t, p.mu_pw, opt.flat_slip);
      } catch (const std::domain_error& e) {
        throw NoSteadyFlow(std::string("no steady flat-base flow: ") + e.what());
      }
    }
  }
  if (opt.base_condition == BaseCondition::calibrated_wall && !opt.manufactured) {
    if (p.custom)
      throw std::invalid_argument("column: custom_base_dissipation needs base_condition = energy_flux");
    p.wall_softness = base_softness(scene);
    const CalibratedWallState w = calibrated_wall_state(opt.wall_table, scene.R_a, p.wall_softness);
    p.wall_dilation = w.dilation;
    p.wall_dirichlet = true;
    p.wall_omega = opt.wall_table.wall_layer_viscosity;  // (W3)
    p.wall_chi = w.layer_work_dissipated;                 // (W4)
    p.wall_mass = opt.wall_table.wall_layer_mass;  // a flow thinner than the layer is all layer
    const double phi_wall = p.phi_star - w.dilation;  // (W1)
    if (!(phi_wall > 0.0))
      throw std::invalid_argument("column: calibrated wall dilation " + std::to_string(w.dilation) +
                                  " is not below phi* = " + std::to_string(p.phi_star));
    p.lnT_wall = std::log(p.c * p.M / transport_coefficients(phi_wall, p.k).f1);
    try {  // (W2) the paper's eq. 3.5 carries the slope and wall-friction dependence of the slip
      p.wall_slip_length = w.slip_factor * flat_base_slip_length(p.tan_t, p.mu_pw, opt.flat_slip);
    } catch (const std::domain_error&) {
      throw NoSteadyFlow("no steady flow on the calibrated wall: its slip length l_s0(tan(theta)/mu_pw) "
                         "(the paper's eq. 3.5) exists for tan(theta)/mu_pw < " +
                         std::to_string(opt.flat_slip.c) + " only, here " +
                         std::to_string(p.tan_t / p.mu_pw) + " (too steep for the wall's friction)");
    }
  }
  p.T_core_base = p.c * p.M / transport_coefficients(p.phi_star, p.k).f1;
  p.Q_ref = p.s * p.M * std::sqrt(p.T_core_base);
  return p;
}

// Node fields at given (phi, T): the constitutive relations (A2)-(A4), (E1), (E2).
static void fields_at(const Physics& p, double m, double phi, double T, NodeFields& out,
                      double* dlnGamma_dlnT = nullptr) {
  const TransportCoefficients tc = transport_coefficients(phi, p.k);
  const double sqT = std::sqrt(T);
  const double f4 = tc.f4 * p.cond_scale;
  // (A2) shear rate from S = sin(theta) m = omega f2 sqrt(T) gamma (omega: the wall layer's
  // factor, 1 above it). The correlation length keeps the closure's f2: it measures the
  // collisional structure at the actual shear rate, not the stress.
  const double omega = wall_layer_factor(p, m);
  const double f2_eff = tc.f2 * omega;
  const double gamma = p.s * m / (f2_eff * sqT);
  // (A3) correlation length L/d = sqrt(f2/f3) X^{3/2} gamma / sqrt(T); (A4) Gamma = f3 T^1.5/L.
  double L = std::sqrt(tc.f2 / tc.f3) * tc.X * std::sqrt(tc.X) * gamma / sqT;
  double dlnG = 2.5;  // Gamma ~ T^{5/2} at fixed phi (L ~ gamma/sqrt T ~ 1/T)
  // L >= d: correlated motion can only lengthen the distance over which collisions dissipate;
  // below d the formula would dissipate more than uncorrelated (standard kinetic theory) collisions.
  const bool floored = p.L_floor && L < 1.0;
  if (floored) { L = 1.0; dlnG = 1.5; }
  const double Gamma = tc.f3 * T * sqT / L;
  // S u', less (W4) the layer's extra work (1 - omega) S u' that its contacts with the bumps
  // dissipate in place (chi = 0: all of it feeds the fluctuation energy)
  const double layer_sink = p.wall_chi * (1.0 - omega) * p.s * m * gamma;
  const double production = p.s * m * gamma - layer_sink;
  out.phi = phi;
  out.T = T;
  out.a = 1.0 / (f4 * phi * T * sqT);        // (E1) d lnT/dm = Q / (f4 phi T^{3/2})
  out.FQ = -(production - Gamma) / phi;      // (E2) dQ/dm = -(S u' - Gamma)/phi
  out.gamma = gamma;
  out.Gamma = Gamma;
  out.layer_sink = layer_sink;
  out.f2 = f2_eff;
  out.L_floored = floored;
  if (dlnGamma_dlnT) *dlnGamma_dlnT = dlnG;
}

bool evaluate_node(const Physics& p, double m, double lnT, double& zeta, NodeFields& out) {
  if (!(lnT > -40.0 && lnT < 40.0)) return false;
  const double T = std::exp(lnT);
  // (A1) algebraic pressure relation f1(phi) T = cos(theta) m.
  zeta = solve_phi(p.c * m / T, p.k, zeta);
  const double phi = phi_from_logit(zeta, p.k.phi_c);
  if (!(phi > 0.0 && phi < p.k.phi_c)) return false;
  fields_at(p, m, phi, T, out);
  return std::isfinite(out.a) && std::isfinite(out.FQ);
}

bool evaluate_node_derivatives(const Physics& p, double m, double lnT, double& zeta,
                               NodeFields& out, double& da_dy, double& dFQ_dy) {
  if (!evaluate_node(p, m, lnT, zeta, out)) return false;
  const double phi = out.phi, T = out.T;
  // phi follows T along f1(phi) T = c m:  dphi/dlnT = -f1/f1'.
  double f1, df1;
  f1_and_derivative(phi, p.k, f1, df1);
  const double dphi_dy = -f1 / df1;
  // Explicit T dependence at fixed phi: a ~ T^{-3/2}, production ~ T^{-1/2}, Gamma ~ T^{5/2}.
  double dlnG = 2.5;
  fields_at(p, m, phi, T, out, &dlnG);
  const double production = -out.FQ * phi + out.Gamma;
  const double dFQ_dy_phi = -(-0.5 * production - dlnG * out.Gamma) / phi;
  const double da_dy_phi = -1.5 * out.a;
  // Dependence through phi: central differences of the closures (no phi solve needed).
  const double h = 1e-6 * std::min(phi, p.k.phi_c - phi);
  NodeFields up{}, dn{};
  fields_at(p, m, phi + h, T, up);
  fields_at(p, m, phi - h, T, dn);
  da_dy = da_dy_phi + (up.a - dn.a) / (2.0 * h) * dphi_dy;
  dFQ_dy = dFQ_dy_phi + (up.FQ - dn.FQ) / (2.0 * h) * dphi_dy;
  return std::isfinite(da_dy) && std::isfinite(dFQ_dy);
}

BaseState evaluate_base(const Physics& p, double T_b, double phi_b) {
  BaseState b{};
  const double sqT = std::sqrt(T_b);
  const double f2 = transport_coefficients(phi_b, p.k).f2 * wall_layer_factor(p, p.M);
  b.gamma_b = p.s * p.M / (f2 * sqT);
  if (p.wall_dirichlet) {
    b.u_b = p.wall_slip_length * b.gamma_b;  // (W2)
    b.work = p.s * p.M * b.u_b;
    b.D_b = b.Q_b = std::numeric_limits<double>::quiet_NaN();
    return b;
  }
  if (p.flat) {
    // (B2) flat base: Navier slip u_b = l_s^0(tan(theta)/mu_pw) gamma_b (paper eq. 3.5),
    // applied at the wall.
    b.u_b = p.flat_slip_length * b.gamma_b;
  } else {
    // (B1) Richman / Gollin slip, paper eq. (3.7) with mu_b = tan(theta).
    b.u_b = kt_slip_ratio(phi_b, p.R_a, p.tan_t, p.k) * sqT;
  }
  const BaseConditions bc{T_b, phi_b, b.u_b, p.c * p.M, p.s * p.M, p.R_a, p.psi, p.e_w, p.mu_pw};
  b.work = bc.S_b * b.u_b;
  b.D_b = p.custom ? (*p.custom)(bc) : base_dissipation(p.energy, bc);
  b.Q_b = b.work - b.D_b;  // (B3) flux of fluctuation energy into the flow
  return b;
}

std::vector<double> graded_mesh(double M, double m_eps, double density) {
  // Node density rho(m) = D [k_top/m + 1/dm_bulk + (1/dm_base - 1/dm_bulk) e^{-(M-m)/l_b}]:
  // k_top nodes per unit ln m near the free surface (the isothermal atmosphere is smooth in
  // ln m), a uniform bulk, and a refined band of width l_b at the base (the basal layer is a
  // few d thick, i.e. about 1-2 in m).
  const double k_top = 1.25, dm_bulk = 1.2, dm_base = 0.16, l_b = 0.8;
  auto W = [&](double m) {
    return density * (k_top * std::log(m / m_eps) + (m - m_eps) / dm_bulk +
                      (1.0 / dm_base - 1.0 / dm_bulk) * l_b *
                          (std::exp(-(M - m) / l_b) - std::exp(-(M - m_eps) / l_b)));
  };
  const double total = W(M);
  const int n = std::max(16, static_cast<int>(std::ceil(total)));
  std::vector<double> m(static_cast<std::size_t>(n) + 1);
  m.front() = m_eps;
  m.back() = M;
  double lo_prev = std::log(m_eps);
  for (int i = 1; i < n; ++i) {
    const double target = total * i / n;
    double lo = lo_prev, hi = std::log(M);  // bisection in ln m
    for (int it = 0; it < 100; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (W(std::exp(mid)) < target) lo = mid; else hi = mid;
    }
    m[static_cast<std::size_t>(i)] = std::exp(0.5 * (lo + hi));
    lo_prev = lo;
  }
  return m;
}

}  // namespace column
}  // namespace basalt::continuum
