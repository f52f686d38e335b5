#include "basalt/coupling/closures_report.hpp"

#include <cmath>
#include <numbers>

#include "basalt/continuum/closures.hpp"
#include "basalt/coupling/output.hpp"

namespace basalt::coupling {

std::string closures_json(const ClosureQuery& q) {
  using namespace continuum;
  KineticParameters kp;
  kp.e_n = q.e_n;
  kp.mu_p = q.mu_p;
  kp.berzi_lambda = q.berzi_lambda;
  const auto k = KineticConstants::from(kp);
  const auto c = transport_coefficients(q.phi, k);
  const double mu = std::tan(q.theta_deg * std::numbers::pi / 180.0);
  JsonObject j;
  j.set("code_version", code_version())
      .set("phi", q.phi)
      .set("e_n", q.e_n)
      .set("mu_p", q.mu_p)
      .set("berzi_lambda", q.berzi_lambda)
      .set("e_eff", k.e_eff)
      .set("e_eff_printed_formula", effective_restitution_printed(q.e_n, q.mu_p))
      .set("g0", c.g0)
      .set("J", c.J)
      .set("M", conductivity_M(q.phi, c.g0, q.e_n))
      .set("X", c.X)
      .set("f1_pressure", c.f1)
      .set("f2_shear", c.f2)
      .set("f3_dissipation", c.f3)
      .set("f4_conductivity", c.f4)
      .set("T_over_d2_gammadot2", kt_temperature_ratio(q.phi, k))
      .set("correlation_length_homogeneous_over_d", c.X)
      .set("bagnold_p_over_rho_d2_gammadot2", bagnold_pressure_coefficient(q.phi, k))
      .set("bagnold_tau_over_rho_d2_gammadot2", bagnold_shear_coefficient(q.phi, k))
      .set("mu_kinetic_theory", kt_friction(q.phi, k))
      .set("I_kinetic_theory", kt_inertial_number(q.phi, k))
      .set("theta_deg", q.theta_deg)
      .set("R_a", q.R_a)
      .set("mu_pw", q.mu_pw)
      .set("slip_F", slip_F(q.phi, c.g0, q.e_n))
      .set("slip_B", slip_B(q.phi, c.g0))
      .set("u_b_over_sqrt_T_b_kinetic_theory",
           q.R_a > 0.0 ? kt_slip_ratio(q.phi, q.R_a, mu, k) : std::nan(""))
      .set("roughness_angle_deg", roughness_angle(q.R_a) * 180.0 / std::numbers::pi)
      .set("l_s_navier", mu / q.mu_pw < SlipLawParameters{}.c
                             ? slip_length(q.R_a, mu, q.mu_pw, SlipLawParameters{})
                             : std::nan(""))
      .set("h_stop_over_d", hstop_over_d(q.theta_deg, HstopParameters{}))
      .set("h_b_over_d", basal_layer_thickness(q.e_n))
      .set("mu_of_I_at_I_of_theta",
           mu > MuIParameters{}.mu_s && mu < MuIParameters{}.mu_inf ? mu : std::nan(""))
      .set("I_of_theta", mu > MuIParameters{}.mu_s && mu < MuIParameters{}.mu_inf
                             ? I_of_mu(mu, MuIParameters{})
                             : std::nan(""));
  return j.str();
}

}  // namespace basalt::coupling
