// The nonlocal granular fluidity model of a steady inclined layer (nonlocal_model.hpp; the
// theory and the calibration are in docs/nonlocal_model.md). Everything is dimensionless:
// lengths in d, velocities in sqrt(g d), stresses in rho_p g d, the fluidity in sqrt(g/d).
#include "basalt/continuum/nonlocal_model.hpp"

#include "basalt/continuum/column.hpp"  // column::dense_core_phi

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace basalt::continuum {
namespace {

constexpr double deg = std::numbers::pi / 180.0;
const double nan = std::numeric_limits<double>::quiet_NaN();

// Solves xi^2 g'' - g = -g_loc on a uniform mesh with g(0) = g_wall and g'(h) = 0 (mirror node
// at the surface), by the three-point second difference and the Thomas algorithm. The matrix
// is diagonally dominant (|diagonal| = 2k + 1 > 2k), so elimination without pivoting is stable.
std::vector<double> solve_fluidity(const std::vector<double>& g_loc, double dz, double xi,
                                   double g_wall) {
  const std::size_t n = g_loc.size();
  const double k = xi * xi / (dz * dz);
  std::vector<double> c_prime(n, 0.0), d_prime(n, 0.0), g(n, 0.0);
  c_prime[0] = 0.0;
  d_prime[0] = g_wall;  // row 0: g_0 = g_wall
  for (std::size_t i = 1; i < n; ++i) {
    const double lower = i + 1 == n ? 2.0 * k : k;  // the mirror node g_n = g_{n-2}
    const double upper = i + 1 == n ? 0.0 : k;
    const double diag = -2.0 * k - 1.0;
    const double den = diag - lower * c_prime[i - 1];
    c_prime[i] = upper / den;
    d_prime[i] = (-g_loc[i] - lower * d_prime[i - 1]) / den;
  }
  g[n - 1] = d_prime[n - 1];
  for (std::size_t i = n - 1; i-- > 0;) g[i] = d_prime[i] - c_prime[i] * g[i + 1];
  return g;
}

}  // namespace

CellFluidityWall fluidity_wall_of_cell(const WallCellRun& c, double A, const MuIParameters& mu_I) {
  const double gd_loc = I_of_mu(c.mu, mu_I) * std::sqrt(c.P);  // mu g_loc
  const double xi = A / std::sqrt(c.mu - mu_I.mu_s), half = 0.5 * c.gap, z_b = kLowestSlabCentre;
  const double u_eff = 0.5 * (c.U - gd_loc * c.gap);  // u_w + mu (G - 1) g_loc xi tanh(half/xi)
  const double t = std::tanh(half / xi);
  const double s = (std::sinh((z_b - half) / xi) + std::sinh(half / xi)) / std::cosh(half / xi);
  // u(z_b) = u_w + gammadot_loc z_b + mu (G - 1) g_loc xi s
  const double excess = (u_eff - c.u_b + gd_loc * z_b) / (gd_loc * xi * (t - s));  // G - 1
  const double u_w = u_eff - gd_loc * excess * xi * t;
  return {1.0 + excess, u_w / std::sqrt(c.P)};
}

NonlocalWall nonlocal_wall(const ContinuumScene& scene, const NonlocalClosure& c,
                           const SlipLawParameters& slip_law) {
  // The slip indicator (1 - R_a/R_c)_+ is 1 on the flat base and 0 from R_c on: a base whose
  // bumps trap the lowest layer neither slips nor agitates the flow beyond its roughness part.
  const double slip = std::max(0.0, 1.0 - scene.R_a / c.critical_roughness);
  const NonlocalWall no_slip{0.0, c.wall_fluidity_rough};
  if (slip == 0.0) return no_slip;
  double l_s0;
  try {  // the paper's eq. 3.5: the slope and wall-friction dependence of the slip
    l_s0 = flat_base_slip_length(std::tan(scene.theta_deg * deg), scene.mu_pw, slip_law);
  } catch (const std::domain_error& e) {
    throw NoSteadyFlow(std::string("no steady flow: the base slips (R_a < R_c) and ") + e.what());
  }
  return {c.wall_slip_factor * l_s0 * slip, c.wall_fluidity_rough + c.wall_fluidity_slip * slip};
}

ModelResult solve_nonlocal(const ContinuumScene& scene, const NonlocalModelParameters& p) {
  if (!(scene.hold_up > 0.0)) throw std::invalid_argument("nonlocal model: hold_up must be > 0");
  if (!(scene.R_a >= 0.0 && scene.R_a <= 1.0))
    throw std::invalid_argument("nonlocal model: R_a must lie in [0, 1]");
  if (p.nodes < 3) throw std::invalid_argument("nonlocal model: at least 3 nodes");
  const NonlocalClosure& c = p.closure;
  if (!(c.A > 0.0 && c.wall_slip_factor >= 0.0 && c.critical_roughness > 0.0 &&
        c.wall_fluidity_rough > 0.0 && c.wall_fluidity_rough + c.wall_fluidity_slip > 0.0))
    throw std::invalid_argument(
        "nonlocal model: need A > 0, wall_slip_factor >= 0, critical_roughness > 0, "
        "wall_fluidity_rough > 0 and wall_fluidity_rough + wall_fluidity_slip > 0");

  const double theta = scene.theta_deg * deg;
  const double mu = std::tan(theta);
  // mu(I) must have a solution before I(mu) is taken; the thickness is checked once it is known.
  require_onset(scene, p.mu_I, p.hstop, std::numeric_limits<double>::infinity());
  const double I_bulk = I_of_mu(mu, p.mu_I);
  const double phi = phi_of_I_linear(I_bulk, p.phi_I);
  if (!(phi > 0.0)) throw NoSteadyFlow("no steady flow: phi(I) <= 0 at I = " + std::to_string(I_bulk));
  const double h = scene.hold_up / phi;
  require_onset(scene, p.mu_I, p.hstop, h);

  // Cooperativity length (Henann & Kamrin 2013): xi = A d / sqrt(|mu - mu_s|), finite here
  // because the onset rules keep mu above mu_s.
  const double xi = c.A / std::sqrt(mu - p.mu_I.mu_s);
  // The base closures: measured by the cells (under the layer's weight P_b = cos(theta) M), or
  // the calibrated (N6), which also applies where the cells do not reach.
  double measured_G = nan, measured_slip = nan, measured_T = nan;
  if (p.wall == NonlocalWallSource::measured) {
    std::string why = cells_material_mismatch(scene, p.cell_material ? *p.cell_material : stored_wall_cell_material());
    if (why.empty()) {
      const std::vector<WallCellRun>& cells = p.cells ? *p.cells : stored_wall_cells();
      const double R_a = scene.base == BaseGeometry::random ? scene.R_a_mean : scene.R_a;
      const double P_b = std::cos(theta) * scene.hold_up;
      auto at = [&](auto field) {
        return interpolate_cells([&](const WallCellRun& cell) { return field(fluidity_wall_of_cell(cell, c.A, p.mu_I)); },
                                 R_a, mu, P_b, scene.stiffness, cells, scene.base, why);
      };
      const double G = at([](const CellFluidityWall& w) { return w.fluidity_ratio; });
      const double v = at([](const CellFluidityWall& w) { return w.slip_per_sqrt_pressure; });
      const double t = interpolate_cells([](const WallCellRun& cell) { return cell.T_b / cell.P; }, R_a, mu, P_b,
                                         scene.stiffness, cells, scene.base, why);
      if (std::isfinite(G) && G > 0.0 && std::isfinite(v) && std::isfinite(t) && t > 0.0) {
        measured_G = G;
        measured_slip = std::max(v, 0.0) * std::sqrt(P_b);  // a wall at rest is not overtaken backwards
        measured_T = t * P_b;
      }
    }
  }
  const bool wall_measured = std::isfinite(measured_G);
  const NonlocalWall wall = wall_measured ? NonlocalWall{nan, measured_G} : nonlocal_wall(scene, c, p.slip);

  const std::size_t n = static_cast<std::size_t>(p.nodes);
  const double dz = h / static_cast<double>(n - 1);
  std::vector<double> z(n), P(n), g_loc(n);
  for (std::size_t i = 0; i < n; ++i) {
    z[i] = dz * static_cast<double>(i);
    P[i] = std::cos(theta) * phi * std::max(h - z[i], 0.0);  // hydrostatic, constant phi
    g_loc[i] = I_bulk * std::sqrt(P[i]) / mu;                // gammadot_loc / mu
  }
  z[n - 1] = h;
  const double g_wall = wall.fluidity_ratio * g_loc[0];
  // T is not part of the fluidity mechanics: it is read off the shear rate with the kinetic
  // theory's homogeneous-shear ratio at the slope (or a given alpha), so that its bulk follows
  // the slope as the DEM's does (sqrt(T)/(gammadot d) = 0.76, 0.65, 0.57 at 23, 25, 27 deg).
  double alpha = p.alpha;
  bool alpha_kinetic = false;
  if (std::isnan(alpha)) {
    const KineticConstants kin = KineticConstants::from(scene.kinetic);
    try {
      alpha = std::sqrt(kt_temperature_ratio(column::dense_core_phi(scene.theta_deg, kin), kin));
      alpha_kinetic = true;
    } catch (const NoSteadyFlow&) {  // slope outside the kinetic theory's dense branch
      alpha = 0.72;                  // the paper's eq. 3.2
    }
  }
  if (!(alpha > 0.0)) throw std::invalid_argument("nonlocal model: alpha must be > 0");
  const std::vector<double> g = solve_fluidity(g_loc, dz, xi, g_wall);

  ModelResult r;
  r.model = "nonlocal";
  Profile& prof = r.profile;
  prof.resize(n);
  // Navier slip on the wall's shear rate, or the measured wall's slip
  const double u_wall = wall_measured ? measured_slip : wall.slip_length * mu * g[0];
  double u = u_wall;
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) u += 0.5 * dz * mu * (g[i] + g[i - 1]);
    prof.z[i] = z[i];
    prof.phi[i] = phi;
    prof.u[i] = u;
    prof.gammadot[i] = mu * g[i];
    prof.T[i] = std::pow(alpha * prof.gammadot[i], 2);  // corrected near a measured wall below
    prof.P[i] = P[i];
    prof.tau[i] = mu * P[i];
    prof.mu[i] = P[i] > 0.0 ? mu : nan;
    prof.I[i] = P[i] > 0.0 ? prof.gammadot[i] / std::sqrt(P[i]) : nan;
  }
  // On the measured wall the lowest slab has the cells' temperature (near_wall_temperature, the
  // wall's factor fading over the wall's own length xi).
  double wall_temperature_ratio = nan;
  if (wall_measured) {
    wall_temperature_ratio = measured_T / std::pow(alpha * interpolate(prof.z, prof.gammadot, kLowestSlabCentre), 2);
    for (std::size_t i = 0; i < n; ++i)
      prof.T[i] = near_wall_temperature(prof.T[i], wall_temperature_ratio, prof.z[i], xi);
  }
  r.summary = summarize(prof, h);
  r.h_b = 3.0 * xi;  // the excess fluidity decays as exp(-z/xi): the paper's h_b = 3 z_c
  r.extras = {{"I_bulk", I_bulk},
              {"phi_bulk", phi},
              {"xi", xi},
              {"A", c.A},
              {"u_wall", u_wall},
              {"wall_slip_length", wall_measured ? u_wall / (mu * g[0]) : wall.slip_length},
              {"wall_measured", wall_measured ? 1.0 : 0.0},
              {"wall_temperature_ratio", wall_temperature_ratio},
              {"wall_fluidity_ratio", wall.fluidity_ratio},
              {"g_wall", g[0]},
              {"g_loc_base", g_loc[0]},
              {"alpha", alpha},
              {"alpha_from_kinetic_theory", alpha_kinetic ? 1.0 : 0.0},
              {"h_stop", hstop_over_d(scene.theta_deg, p.hstop)},
              {"hold_up", scene.hold_up}};
  return r;
}

}  // namespace basalt::continuum
