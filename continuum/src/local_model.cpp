// Local models (paper eq. 3.1 and eq. 3.3): the bulk follows mu(I) with mu = tan(theta), so I and
// phi are constant and the velocity is Bagnold's; the base enters through the slip laws only.
// The decisions (where the Navier law is applied, how local_basal splits the slip) are derived in
// docs/local_model.md.
#include "basalt/continuum/local_model.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>

namespace basalt::continuum {
namespace {

constexpr double deg = std::numbers::pi / 180.0;
const double nan = std::numeric_limits<double>::quiet_NaN();

std::string fmt(double x) {
  std::ostringstream s;
  s.precision(4);
  s << x;
  return s.str();
}

// Bagnold's profile of appendix B: gammadot = k sqrt(h - z), u - u(0) = (2/3) k [h^1.5 - (h-z)^1.5]
// with k = I sqrt(phi cos theta) in units of sqrt(g/d) and d.
struct BagnoldCore {
  double k, h;
  double shear(double z) const { return k * std::sqrt(std::max(h - z, 0.0)); }
  double rise(double z) const {
    return (2.0 / 3.0) * k * (std::pow(h, 1.5) - std::pow(std::max(h - z, 0.0), 1.5));
  }
};

// The exponential basal layer of eq. 3.3: u = u_b2 + du (1 - exp(-z/z_c)) + Bagnold rise.
struct BasalLayer {
  double u_b2 = 0, delta_u = 0, z_c = 1;
  double velocity(double z) const { return u_b2 + delta_u * (1.0 - std::exp(-z / z_c)); }
  double shear(double z) const { return delta_u / z_c * std::exp(-z / z_c); }
};

// Slip of the basal layer at z = 0, u_b2 = s sqrt(T_b), from the kinetic-theory condition
// (eq. 3.7) on a bumpy base, or from Breard's flat-wall law with argument sqrt(T_b)/u_b
// (see docs/closures.md) on a flat one.
double basal_slip_ratio(const ContinuumScene& scene, double phi_b, double mu,
                        const KineticConstants& k) {
  if (scene.R_a > 0.0) return kt_slip_ratio(phi_b, scene.R_a, mu, k);
  const double x = breard_argument_for_friction(mu, scene.mu_pw, BreardParameters::monodisperse());
  return 1.0 / x;
}

// u_b2 and du (docs/local_model.md): the bulk keeps the effective slip u_b1 of eq. 3.1 (as in
// the paper's fits, du = u_b1 - u_b2), and the wall obeys the basal slip law with the wall
// temperature from sqrt(T_b) = alpha gammadot(0), gammadot(0) = du/z_c + gammadot_Bagnold(0):
//   u_b2 = s alpha (du/z_c + gammadot_B(0)),  u_b2 + du = u_b1
// => du = z_c (u_b1 - s alpha gammadot_B(0)) / (z_c + s alpha), never singular.
BasalLayer split_slip(const BagnoldCore& core, double u_b1, double s, double alpha, double z_c) {
  const double sa = s * alpha;
  BasalLayer layer;
  layer.z_c = z_c;
  layer.delta_u = z_c * (u_b1 - sa * core.shear(0.0)) / (z_c + sa);
  layer.u_b2 = u_b1 - layer.delta_u;
  return layer;
}

// u_b2 and du from the measured wall (docs/local_model.md, "On the measured wall"): the
// layer has the cell's decay length z_c, the bulk leaves the base at the cell's effective slip,
// u_b2 + du = u_eff, and the layer passes through the walls' own slip where the cell measured it,
// u(z_b) = u_b at the lowest slab's centre z_b:
//   u_b2 + du (1 - exp(-z_b/z_c)) + rise(z_b) = u_b.
// A wall that would have to move backwards (u_b2 < 0) is held at rest; it then passes above u_b.
BasalLayer measured_split(const BagnoldCore& core, const MeasuredSlip& wall) {
  const double z_b = kLowestSlabCentre, a = 1.0 - std::exp(-z_b / wall.z_c);
  BasalLayer layer;
  layer.z_c = wall.z_c;
  layer.u_b2 = std::max((wall.u_b - core.rise(z_b) - a * wall.u_eff) / (1.0 - a), 0.0);
  layer.delta_u = wall.u_eff - layer.u_b2;
  return layer;
}

// The paper's slip law (eqs. 3.4-3.5) adds its own limit to the onset rules of every model.
void require_steady_flow(const ContinuumScene& scene, const LocalModelParameters& p, double mu,
                         double h, bool paper_slip = true) {
  require_onset(scene, p.mu_I, p.hstop, h);
  if (paper_slip && scene.R_a < p.slip.R_a_cr && mu / scene.mu_pw >= p.slip.c)
    throw NoSteadyFlow("no steady flow: tan(theta)/mu_pw = " + fmt(mu / scene.mu_pw) +
                       " >= c = " + fmt(p.slip.c) +
                       ": the slip length of eq. 3.5 diverges, the flow accelerates on this base");
}

}  // namespace

void require_onset(const ContinuumScene& scene, const MuIParameters& mu_I,
                   const HstopParameters& hstop, double h) {
  const double mu = std::tan(scene.theta_deg * deg);
  if (mu <= mu_I.mu_s)
    throw NoSteadyFlow("no steady flow: tan(theta) = " + fmt(mu) + " at theta = " +
                       fmt(scene.theta_deg) + " deg is at or below mu_s = " + fmt(mu_I.mu_s) +
                       ": the layer does not flow (mu(I) has no solution)");
  if (mu >= mu_I.mu_inf)
    throw NoSteadyFlow("no steady flow: tan(theta) = " + fmt(mu) + " >= mu_inf = " +
                       fmt(mu_I.mu_inf) + ": the flow accelerates");
  const double h_stop = hstop_over_d(scene.theta_deg, hstop);
  if (h <= h_stop)
    throw NoSteadyFlow("no steady flow: h = " + fmt(h) + " d is below h_stop(" +
                       fmt(scene.theta_deg) + " deg) = " + fmt(h_stop) +
                       " d (paper eq. 2.2); onset of flow for this thickness at theta_stop = " +
                       fmt(theta_stop_deg(h, hstop)) + " deg");
  if (scene.R_a == 0.0 && mu >= scene.mu_pw)
    throw NoSteadyFlow("no steady flow: tan(theta) = " + fmt(mu) + " >= mu_pw = " +
                       fmt(scene.mu_pw) +
                       ": Coulomb friction of the flat base cannot hold the layer back");
}

ModelResult solve_local(const ContinuumScene& scene, const LocalModelParameters& p,
                        LocalVariant variant) {
  if (!(scene.hold_up > 0.0)) throw std::invalid_argument("local model: hold_up must be > 0");
  if (p.nodes < 3) throw std::invalid_argument("local model: at least 3 nodes");
  const bool basal = variant == LocalVariant::bagnold_basal;
  const KineticConstants kin = KineticConstants::from(scene.kinetic);
  const double theta = scene.theta_deg * deg;
  const double mu = std::tan(theta);
  if (mu <= p.mu_I.mu_s || mu >= p.mu_I.mu_inf) require_steady_flow(scene, p, mu, 0.0);

  const double I_bulk = I_of_mu(mu, p.mu_I);
  // local uses the linear phi(I) of the bulk (eq. 4.2); local_basal the cubic law (eq. 4.3),
  // which the paper fits to bulk and basal data together, so phi stays consistent with I(z).
  const double phi_bulk = basal ? phi_of_I_cubic(I_bulk, p.phi_I) : phi_of_I_linear(I_bulk, p.phi_I);
  if (!(phi_bulk > 0.0)) throw NoSteadyFlow("no steady flow: phi(I) <= 0 at I = " + fmt(I_bulk));
  const double z_b = p.slip_height;
  const double h_b = basal_layer_thickness(scene.kinetic.e_n, p.beta);
  const double z_c = h_b / 3.0;

  const std::size_t n = static_cast<std::size_t>(p.nodes);
  ModelResult r;
  r.model = basal ? "local_basal" : "local";
  Profile& prof = r.profile;
  prof.resize(n);

  // h follows from the hold-up: int_0^h phi dz = M. For local phi is constant (h = M/phi); for
  // local_basal the dilated basal layer needs a few sweeps of h <- h + (M - mass)/phi_bulk.
  double h = scene.hold_up / phi_bulk;
  // The base: the effective slip (and, for local_basal, the walls' own slip) the rheometer with
  // walls measured for this base and slope under the layer's weight P_b = cos(theta) M
  // (docs/local_model.md, "The measured wall")
  MeasuredSlip wall;
  if (p.wall == LocalWall::measured) {
    const std::string other = cells_material_mismatch(scene, p.cell_material ? *p.cell_material : stored_wall_cell_material());
    if (other.empty())
      wall = measured_effective_slip(scene.base == BaseGeometry::random ? scene.R_a_mean : scene.R_a, mu,
                                     std::cos(theta) * scene.hold_up, scene.stiffness, p.mu_I,
                                     p.cells ? *p.cells : stored_wall_cells(), scene.base);
    else
      wall.why = other;
  }
  require_steady_flow(scene, p, mu, h, !wall.measured);
  const double l_s = slip_length(scene.R_a, mu, scene.mu_pw, p.slip);  // eqs. 3.4-3.5
  BasalLayer layer;
  double s_ratio = nan, u_b1 = 0.0, phi_b = phi_bulk;
  bool has_layer = false, split_consistent = true;
  for (int sweep = 0; sweep < 100; ++sweep) {
    const BagnoldCore core{I_bulk * std::sqrt(phi_bulk * std::cos(theta)), h};
    // eq. 3.1 through u(z_b), or the measured wall's velocity at z = 0
    u_b1 = wall.measured ? wall.u_eff : l_s * core.shear(z_b) - core.rise(z_b);
    layer = BasalLayer{u_b1, 0.0, z_c};
    has_layer = false;
    if (basal && wall.measured) {
      const BasalLayer split = measured_split(core, wall);
      // no layer where a cell has none, or where the wall would slip faster than the bulk leaves it
      split_consistent = std::isfinite(wall.z_c) && split.delta_u >= 0.0;
      if (split_consistent) {
        layer = split;
        has_layer = true;
      }
    } else if (basal && l_s > 0.0) {
      s_ratio = basal_slip_ratio(scene, phi_b, mu, kin);
      const BasalLayer split = split_slip(core, u_b1, s_ratio, p.alpha, z_c);
      // A basal layer slower than the bulk's extrapolation (du > 0, the paper's fig. 4a) is
      // the shape eq. 3.3 describes; du < 0 means the Navier and the kinetic-theory slip laws
      // contradict each other for this scene (u_b1 < s alpha gammadot_B(0)). The model then
      // keeps eq. 3.1 and says so in basal_split_consistent = 0 (docs/local_model.md).
      split_consistent = split.delta_u >= 0.0 && split.u_b2 >= 0.0;
      if (split_consistent) {
        layer = split;
        has_layer = true;
      }
    }
    // Mesh: z = 0, then uniform from the lowest layer z_b to h, so the slip law's point is a node.
    for (std::size_t i = 0; i < n; ++i) {
      const double z = i == 0 ? 0.0
                              : z_b + (h - z_b) * static_cast<double>(i - 1) /
                                          static_cast<double>(n - 2);
      prof.z[i] = z;
      // Below the lowest layer the laws say nothing; a base at rest is not overtaken backwards.
      prof.u[i] = std::max(layer.velocity(z) + core.rise(z), 0.0);
      prof.gammadot[i] = layer.shear(z) + core.shear(z);
      // eq. 3.2; on the measured wall eq. 3.2 of the bulk's shear, carried to the cells' T_b over
      // the layer (near_wall_temperature)
      prof.T[i] = has_layer && wall.measured
                      ? near_wall_temperature(std::pow(p.alpha * core.shear(z), 2),
                                              wall.T_b / std::pow(p.alpha * core.shear(kLowestSlabCentre), 2), z,
                                              layer.z_c)
                      : std::pow(p.alpha * prof.gammadot[i], 2);
      // Hydrostatic pressure with the bulk phi (appendix B); local_basal then reads phi off
      // the cubic law (eq. 4.3) at the local I = gammadot/sqrt(P).
      prof.P[i] = std::cos(theta) * phi_bulk * (h - z);
      prof.phi[i] = basal && prof.P[i] > 0.0
                        ? phi_of_I_cubic(prof.gammadot[i] / std::sqrt(prof.P[i]), p.phi_I)
                        : phi_bulk;
    }
    prof.phi[n - 1] = phi_bulk;
    double mass = 0.0;
    for (std::size_t i = 1; i < n; ++i)
      mass += 0.5 * (prof.z[i] - prof.z[i - 1]) * (prof.phi[i] + prof.phi[i - 1]);
    const double phi_b_new = prof.phi.front();
    const double h_new = h + (scene.hold_up - mass) / phi_bulk;
    const bool done = std::abs(h_new - h) < 1e-12 * h && std::abs(phi_b_new - phi_b) < 1e-12;
    phi_b = phi_b_new;
    if (!basal || done) break;
    h = h_new;
  }
  for (std::size_t i = 0; i < n; ++i) {
    prof.tau[i] = mu * prof.P[i];
    prof.mu[i] = prof.P[i] > 0.0 ? mu : nan;
    // I = gammadot d / sqrt(P/rho_p): in the dimensionless units, gammadot / sqrt(P).
    prof.I[i] = prof.P[i] > 0.0 ? prof.gammadot[i] / std::sqrt(prof.P[i]) : nan;
  }
  const double top = prof.z.back();
  r.summary = summarize(prof, top, z_b);
  r.h_b = has_layer ? 3.0 * layer.z_c : nan;  // h_b = 3 z_c (section 3.5)
  r.extras = {{"I_bulk", I_bulk},
              {"phi_bulk", phi_bulk},
              {"l_s_law", l_s},
              {"u_b1", has_layer ? layer.u_b2 + layer.delta_u : u_b1},
              {"u_b2", has_layer ? layer.u_b2 : nan},
              {"delta_u", has_layer ? layer.delta_u : nan},
              {"z_c", has_layer ? layer.z_c : nan},
              {"slip_ratio_base", s_ratio},
              {"basal_split_consistent", basal ? (split_consistent ? 1.0 : 0.0) : nan},
              {"wall_measured", wall.measured ? 1.0 : 0.0},
              {"alpha", p.alpha},
              {"h_stop", hstop_over_d(scene.theta_deg, p.hstop)},
              {"hold_up", scene.hold_up}};
  return r;
}

}  // namespace basalt::continuum
