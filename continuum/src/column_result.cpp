#include "column_result.hpp"

#include <cmath>
#include <limits>

namespace basalt::continuum::column {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// (H) Basal-layer thickness. Delta gamma(z) = gamma - gamma_core(m) is the excess shear rate
// over the dense (Bagnold) core at the same depth, gamma_core = sin(theta) m /
// (f2(phi*) sqrt(cos(theta) m / f1(phi*))). z_c is its e-folding height: the first z where
// |Delta gamma| falls to |Delta gamma(0)|/e (ln|Delta gamma| interpolated linearly between
// nodes, so h_b converges with the mesh), and h_b = 3 z_c as in the paper (where an
// exponential excess has dropped to 5%). `fraction` = 0.05 gives the 5% height directly.
// No basal excess (|Delta gamma(0)| < 1e-3 of the core rate) gives 0.
double excess_decay_height(const Physics& ph, const Profile& p, double depth, double fraction) {
  const TransportCoefficients tc = transport_coefficients(ph.phi_star, ph.k);
  auto excess = [&](std::size_t i) {
    const double mm = p.P[i] / ph.c;
    const double gc = ph.s * mm / (tc.f2 * std::sqrt(ph.c * mm / tc.f1));
    return p.gammadot[i] - gc;
  };
  const double d0 = excess(0);
  if (std::abs(d0) < 1e-3 * (p.gammadot[0] - d0)) return 0.0;
  const double target = std::log(std::abs(d0) * fraction);
  double prev = std::log(std::abs(d0));
  for (std::size_t i = 1; i < p.size() && p.z[i] < 0.5 * depth; ++i) {
    const double d = excess(i);
    const double cur = d * d0 > 0.0 ? std::log(std::abs(d)) : -1e300;  // sign change: crossed
    if (cur <= target) {
      const double w = cur > -1e300 ? (prev - target) / (prev - cur) : 0.5;
      return p.z[i - 1] + w * (p.z[i] - p.z[i - 1]);
    }
    prev = cur;
  }
  return kNaN;  // the excess does not decay within the lower half of the flow
}
}  // namespace

ModelResult assemble_result(ColumnProblem& col) {
  const ColumnOptions& opt = col.opt;
  const Physics& ph = col.ph;
  const std::size_t N = col.nodes();
  const std::vector<double>& m = col.domain.m();
  const std::vector<double>& lnm = col.domain.lnm();
  const double* u = col.state();
  std::vector<double> phi(N), Tn(N), gam(N), Gam(N), sink(N), vel(N), z(N), floored(N);
  NodeFields nf{};
  for (std::size_t j = 0; j < N; ++j) {
    if (!col.domain.node(u, j, nf)) throw SolveFailure{"invalid converged state"};
    phi[j] = nf.phi;
    Tn[j] = nf.T;
    gam[j] = nf.gamma;
    Gam[j] = nf.Gamma;
    sink[j] = nf.layer_sink;
    floored[j] = nf.L_floored ? 1.0 : 0.0;
  }
  BaseState base{};
  if (!opt.manufactured) base = evaluate_base(ph, Tn[N - 1], phi[N - 1]);
  else base.u_b = 0.0;
  // (Q1) u and z by quadrature from the base, trapezoid in ln m of du/dlnm = -m gamma/phi
  // and dz/dlnm = -m/phi (smooth up to the cutoff, where m/phi -> T_top/cos(theta)).
  vel[N - 1] = base.u_b;
  z[N - 1] = 0.0;
  for (std::size_t jj = N - 1; jj-- > 0;) {
    const double hl = lnm[jj + 1] - lnm[jj];
    vel[jj] = vel[jj + 1] + 0.5 * hl * (m[jj] * gam[jj] / phi[jj] + m[jj + 1] * gam[jj + 1] / phi[jj + 1]);
    z[jj] = z[jj + 1] + 0.5 * hl * (m[jj] / phi[jj] + m[jj + 1] / phi[jj + 1]);
  }
  // (Q2) centre of mass z_cm = (1/M) int_0^M (m/phi) dm (by parts; the tail below m_eps is
  // the isothermal atmosphere, m/phi ~ const), flow depth h = 2 z_cm (the seed's definition).
  double zm = m[0] * m[0] / phi[0];
  double work = ph.s * m[0] * vel[0], diss = 0.0, prod = 0.0, layer = 0.0, floored_mass = m[0] * floored[0];
  for (std::size_t j = 0; j + 1 < N; ++j) {
    const double h = m[j + 1] - m[j];
    floored_mass += 0.5 * h * (floored[j] + floored[j + 1]);
    zm += 0.5 * h * (m[j] / phi[j] + m[j + 1] / phi[j + 1]);
    work += 0.5 * h * ph.s * (vel[j] + vel[j + 1]);         // gravity work s int u dm
    diss += 0.5 * h * (Gam[j] / phi[j] + Gam[j + 1] / phi[j + 1]);  // int Gamma dz
    layer += 0.5 * h * (sink[j] / phi[j] + sink[j + 1] / phi[j + 1]);  // (W4) int sink dz
    prod += 0.5 * h * ph.s * (m[j] * gam[j] / phi[j] + m[j + 1] * gam[j + 1] / phi[j + 1]);
  }
  const double z_cm = zm / ph.M;
  const double depth = 2.0 * z_cm;

  ModelResult r;
  r.model = "column";
  Profile& p = r.profile;
  p.resize(N);
  for (std::size_t j = 0; j < N; ++j) {
    const std::size_t i = N - 1 - j;  // z increasing from the base
    p.z[i] = z[j];
    p.phi[i] = phi[j];
    p.u[i] = vel[j];
    p.gammadot[i] = gam[j];
    p.T[i] = Tn[j];
    p.P[i] = ph.c * m[j];
    p.tau[i] = ph.s * m[j];
    p.mu[i] = ph.tan_t;
    p.I[i] = gam[j] / std::sqrt(ph.c * m[j]);  // I = gammadot d / sqrt(P/rho_p)
  }
  r.summary = summarize(p, depth, kLowestLayerCentre);  // u_b, T_b of the lowest layer's centre
  r.h_b = opt.manufactured ? kNaN
                           : opt.h_b_factor * excess_decay_height(ph, p, depth, std::exp(-1.0));
  const double h_b_5pct = opt.manufactured ? kNaN : excess_decay_height(ph, p, depth, 0.05);
  const SolveLog& log = col.log;
  auto& e = r.extras;
  e["h_b_5pct"] = h_b_5pct;
  e["T_wall"] = Tn[N - 1];
  e["phi_wall"] = phi[N - 1];
  e["u_wall"] = base.u_b;
  if (ph.wall_dirichlet) {  // the calibrated wall (W1): its dilation and the softness that moved it
    e["wall_dilation"] = ph.wall_dilation;
    if (std::isfinite(ph.wall_softness)) e["wall_softness"] = ph.wall_softness;  // NaN: stiffness not known
    // The lowest layer's own temperature (the column's T there is the interior's extrapolation):
    // (R2) from the interior's T where it is the DEM's, the one judged; (R1) from the slip relation.
    if (depth > kInteriorReferenceHeight) {
      const double T_layer =
          lowest_layer_temperature_from_interior(opt.wall_table, ph.R_a, interpolate(p.z, p.T, kInteriorReferenceHeight));
      if (std::isfinite(T_layer)) e["T_lowest_layer"] = T_layer;
    }
    const double T_slip = lowest_layer_temperature_from_slip(opt.wall_table, ph.R_a, r.summary.u_b, ph.tan_t);
    if (std::isfinite(T_slip)) e["T_lowest_layer_from_slip"] = T_slip;
  }
  e["gammadot_wall"] = gam[N - 1];
  e["Q_base"] = u[2 * N - 1];
  e["slip_work"] = base.work;
  // On a calibrated wall Q_base is what the interior draws from the wall, the base and the DEM's
  // wall layer together: the base's own dissipation is not modelled (NaN), and the global
  // identity below closes with the wall's net input W - Q_base instead.
  const double base_sink = ph.wall_dirichlet ? base.work - u[2 * N - 1] : base.D_b;
  e["D_base"] = base.D_b;
  e["e_w"] = ph.e_w;  // the base restitution used (after frictional_base_restitution)
  e["gravity_work"] = work;
  e["dissipation_bulk"] = diss;
  // Global identity gravity work = bulk + wall-layer (W4) + base dissipation, each integral by its own
  // quadrature: closes to the discretisation error O(h^2).
  e["energy_residual"] = (work - diss - layer - base_sink) / work;
  // The scheme's own balance, Q_b + int S u' dz = int (Gamma + sink) dz with the trapezoid sums the
  // residual uses: closes to the solver tolerance (the box scheme is conservative).
  e["energy_residual_discrete"] = (u[2 * N - 1] + prod - diss - layer) / diss;
  e["layer_dissipation"] = layer;  // (W4) the wall layer's work dissipated in place
  e["shear_production"] = prod;
  e["z_cm"] = z_cm;
  e["T_top"] = Tn[0];
  e["phi_star"] = ph.phi_star;
  e["phi_mid"] = interp(m, phi, 0.5 * ph.M);
  e["newton_iterations"] = static_cast<double>(log.newton_total);
  e["residual_evaluations"] = static_cast<double>(log.fevals_total);
  e["homotopy_steps"] = log.homotopy_steps;
  e["time_steps"] = log.time_steps;
  e["continuation_steps"] = log.continuation_steps;
  e["refinements"] = log.refinements;
  e["mesh_nodes"] = static_cast<double>(N);
  e["residual_norm"] = col.newton.residual_norm();
  e["m_eps"] = opt.m_eps;
  // the share of the hold-up whose correlation length was floored at d (0 without the floor)
  e["correlation_length_floored_mass"] = floored_mass / ph.M;
  return r;
}

}  // namespace basalt::continuum::column
