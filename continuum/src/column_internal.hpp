// Internal pieces of the column model shared by its translation units (not installed API).
#pragma once

#include <cmath>
#include <functional>
#include <limits>

#include "basalt/continuum/column.hpp"

namespace basalt::continuum::column {

// Everything the residual needs about one scene, mixed once (no lookups in the Newton loop).
struct Physics {
  KineticConstants k{};
  double c = 0, s = 0, tan_t = 0;  // cos, sin, tan of theta
  double M = 0;                    // hold-up (base at m = M)
  double m_eps = 0;                // top cutoff
  double cond_scale = 1;
  bool L_floor = false;
  bool flat = false;               // R_a = 0: Navier slip + flat-wall energy condition
  double R_a = 0, psi = 0, e_w = 0, mu_pw = 0;
  double flat_slip_length = 0;     // l_s^0 of the flat base
  BaseEnergyModel energy = BaseEnergyModel::reconstructed_richman;
  const std::function<double(const BaseConditions&)>* custom = nullptr;
  double phi_star = 0;             // dense-core volume fraction phi*(theta)
  double Q_ref = 1;                // flux scale: sin(theta) M sqrt(T_core(M))
  double T_core_base = 1;          // c M / f1(phi*)
  // BaseCondition::calibrated_wall: the wall temperature is imposed (W1) and the slip is Navier
  // with wall_slip_length (W2); the flux Q_b is the interior's.
  bool wall_dirichlet = false;
  double lnT_wall = 0, wall_slip_length = 0;
  double wall_dilation = std::numeric_limits<double>::quiet_NaN();  // (W1), after the softness term
  double wall_softness = std::numeric_limits<double>::quiet_NaN();  // kappa at the base (NaN: not known)
  // (W3) the wall layer's factor on f2 (CalibratedWallTable::wall_layer_*); 1 = none.
  double wall_omega = 1, wall_mass = 0.8;
  double wall_chi = 0;  // (W4) the share of the layer's extra shear work dissipated in place
};

// (W3) omega(M - m): the wall layer's factor on the viscosity coefficient f2 at mass coordinate m.
inline double wall_layer_factor(const Physics& p, double m) {
  if (p.wall_omega == 1.0) return 1.0;
  return 1.0 - (1.0 - p.wall_omega) / (1.0 + std::exp((p.M - m - p.wall_mass) / kWallLayerWidth));
}

// Builds Physics; throws NoSteadyFlow when no steady state can exist (see dense_core_phi and
// the flat-base slip law), std::invalid_argument for impossible input.
Physics make_physics(const ContinuumScene& scene, const ColumnOptions& opt);

// Local fields of one node from (m, ln T); zeta is the logit of phi, used as warm start and
// updated. Returns false when ln T is outside the range the closures can represent.
struct NodeFields {
  double phi, T;
  double a;      // d(ln T)/dm = a Q,  a = 1/(f4 phi T^{3/2})     (Q = f4 phi sqrt(T) dT/dm)
  double FQ;     // dQ/dm = -(P - Gamma)/phi                        (steady energy balance)
  double gamma;  // shear rate d u'/sqrt(g d) = sin(theta) m / (f2 sqrt T)
  double Gamma;  // dissipation rate f3 T^{3/2} / L
  double layer_sink;  // (W4) the wall layer's work dissipated in place (0 outside it)
  double f2;
  bool L_floored;  // the correlation length was below d and floored (Physics::L_floor)
};
bool evaluate_node(const Physics& p, double m, double lnT, double& zeta, NodeFields& out);
// The same plus the total derivatives d a/d lnT and d FQ/d lnT (phi moving with T along the
// pressure relation), for the analytic band Jacobian.
bool evaluate_node_derivatives(const Physics& p, double m, double lnT, double& zeta,
                               NodeFields& out, double& da_dy, double& dFQ_dy);

struct BaseState {
  double u_b, work, D_b, Q_b, gamma_b;  // D_b, Q_b: NaN on a calibrated wall (Q_b is the interior's)
};
BaseState evaluate_base(const Physics& p, double T_b, double phi_b);

// Initial mesh in m from the top cutoff to the base: log spacing near the top, a uniform bulk,
// clustering toward the base (the basal layer). density scales the node count.
std::vector<double> graded_mesh(double M, double m_eps, double density);

}  // namespace basalt::continuum::column
