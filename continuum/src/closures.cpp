#include "basalt/continuum/closures.hpp"

#include "basalt/geometry/base_geometry.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace basalt::continuum {
namespace {
constexpr double pi = std::numbers::pi;
const double sqrt_pi = std::sqrt(pi);
constexpr double blend_start = 0.4;     // g0 blends into the jamming form above this phi
constexpr double correlation_onset = 0.49;  // velocity correlations above this phi (Berzi)

[[noreturn]] void domain(const std::string& what) { throw std::domain_error(what); }
double heaviside_ramp(double x) { return x > 0.0 ? x : 0.0; }
}  // namespace

KineticConstants KineticConstants::from(const KineticParameters& p) {
  if (!(p.e_n > 0.0 && p.e_n <= 1.0)) domain("e_n must lie in (0, 1], got " + std::to_string(p.e_n));
  if (!(p.mu_p >= 0.0)) domain("mu_p must be >= 0, got " + std::to_string(p.mu_p));
  if (!(p.phi_c > blend_start && p.phi_c < p.phi_rcp + 1e-12))
    domain("phi_c must lie in (0.4, phi_rcp], got " + std::to_string(p.phi_c));
  KineticConstants k{};
  k.e_n = p.e_n;
  k.e_eff = effective_restitution(p.e_n, p.mu_p);
  k.phi_c = p.phi_c;
  k.phi_rcp = p.phi_rcp;
  // 5 - 3(2 - e) = 3e - 1 (paper appendix C, factor of J)
  k.lambda = p.berzi_lambda ? 1.0 + (pi / 12.0) * (3.0 * p.e_n - 1.0) / (3.0 - p.e_n) : 1.0;
  return k;
}

double effective_restitution(double e_n, double mu_p) {
  const double e = e_n - 1.5 * mu_p * std::exp(-3.0 * mu_p);
  return e > 0.0 ? e : 0.0;
}

double effective_restitution_printed(double e_n, double mu_p) {
  return e_n - 0.5 * pi * mu_p + 4.5 * mu_p * mu_p;
}

double radial_distribution(double phi, double phi_c) {
  if (!(phi >= 0.0 && phi < phi_c))
    domain("g0: phi must lie in [0, phi_c), got " + std::to_string(phi));
  const double carnahan_starling = (2.0 - phi) / (2.0 * std::pow(1.0 - phi, 3));
  if (phi <= blend_start) return carnahan_starling;
  const double s = (phi - blend_start) / (phi_c - blend_start);
  const double w = s * s;
  return (1.0 - w) * carnahan_starling + w * 2.0 / (phi_c - phi);
}

double radial_distribution_derivative(double phi, double phi_c) {
  if (!(phi >= 0.0 && phi < phi_c))
    domain("g0': phi must lie in [0, phi_c), got " + std::to_string(phi));
  const double cs = (2.0 - phi) / (2.0 * std::pow(1.0 - phi, 3));
  const double dcs = (5.0 - 2.0 * phi) / (2.0 * std::pow(1.0 - phi, 4));
  if (phi <= blend_start) return dcs;
  const double s = (phi - blend_start) / (phi_c - blend_start);
  const double w = s * s, dw = 2.0 * s / (phi_c - blend_start);
  const double jam = 2.0 / (phi_c - phi), djam = 2.0 / ((phi_c - phi) * (phi_c - phi));
  return (1.0 - w) * dcs + w * djam + dw * (jam - cs);
}

double viscosity_J(double phi, double g0, double e_n, double lambda) {
  const double G = phi * g0;
  const double e = e_n;
  const double num = (5.0 + 2.0 * (1.0 + e) * (3.0 * e - 1.0) * G) * (5.0 + 4.0 * (1.0 + e) * G);
  // G^2 multiplies the whole bracket (the paper prints it on the last term only).
  const double den = (24.0 - 6.0 * (1.0 - e) * (1.0 - e) - 5.0 * (1.0 - e * e)) * G * G;
  return (0.5 * (1.0 + e) + (pi / 32.0) * num / den) * lambda;
}

double conductivity_M(double phi, double g0, double e_n) {
  const double G = phi * g0;
  const double e = e_n;
  const double num =
      (5.0 + 3.0 * (2.0 * e - 1.0) * (1.0 + e) * (1.0 + e) * G) * (5.0 + 6.0 * (1.0 + e) * G);
  const double den = (16.0 - 7.0 * (1.0 - e)) * (1.0 + e) * G * G;
  return 0.5 * (1.0 + e) + (9.0 * pi / 144.0) * num / den;
}

double slip_F(double phi, double g0, double e_n) { return 0.5 * (1.0 + e_n) + 0.25 / (phi * g0); }

double slip_B(double phi, double g0) {
  return pi * (1.0 + 5.0 / (8.0 * phi * g0)) / (12.0 * std::numbers::sqrt2);
}

double correlation_factor_X(double phi, double e_eff, double phi_rcp) {
  return 1.0 + (26.0 * (1.0 - e_eff) / 15.0) * heaviside_ramp(phi - correlation_onset) /
                   (phi_rcp - phi);
}

TransportCoefficients transport_coefficients(double phi, const KineticConstants& k) {
  if (!(phi > 0.0 && phi < k.phi_c))
    domain("transport coefficients: phi must lie in (0, phi_c), got " + std::to_string(phi));
  TransportCoefficients c{};
  c.g0 = radial_distribution(phi, k.phi_c);
  const double G = phi * c.g0;
  c.J = viscosity_J(phi, c.g0, k.e_n, k.lambda);
  c.X = correlation_factor_X(phi, k.e_eff, k.phi_rcp);
  c.f1 = phi * (1.0 + 2.0 * (1.0 + k.e_n) * G);
  c.f2 = 8.0 * phi * G * c.J / (5.0 * sqrt_pi);
  c.f3 = 12.0 * (1.0 - k.e_eff * k.e_eff) * phi * G / sqrt_pi;
  c.f4 = 4.0 * phi * G * conductivity_M(phi, c.g0, k.e_n) / sqrt_pi;
  return c;
}

double correlation_length(double phi, double gammadot, double T, const KineticConstants& k) {
  const auto c = transport_coefficients(phi, k);
  return std::sqrt(c.f2 / c.f3) * std::pow(c.X, 1.5) * gammadot / std::sqrt(T);
}

double kt_pressure(double phi, double T, const KineticConstants& k) {
  return transport_coefficients(phi, k).f1 * T;
}

double kt_shear_stress(double phi, double T, double gammadot, const KineticConstants& k) {
  return transport_coefficients(phi, k).f2 * std::sqrt(T) * gammadot;
}

double kt_dissipation(double phi, double T, double gammadot, const KineticConstants& k) {
  const auto c = transport_coefficients(phi, k);
  const double L = std::sqrt(c.f2 / c.f3) * std::pow(c.X, 1.5) * gammadot / std::sqrt(T);
  return c.f3 * std::pow(T, 1.5) / L;
}

double kt_temperature_ratio(double phi, const KineticConstants& k) {
  const auto c = transport_coefficients(phi, k);
  return c.f2 / c.f3 * c.X;
}

double bagnold_pressure_coefficient(double phi, const KineticConstants& k) {
  const auto c = transport_coefficients(phi, k);
  return c.f1 * c.f2 / c.f3 * c.X;
}

double bagnold_shear_coefficient(double phi, const KineticConstants& k) {
  const auto c = transport_coefficients(phi, k);
  return c.f2 * std::sqrt(c.f2 / c.f3 * c.X);
}

double kt_friction(double phi, const KineticConstants& k) {
  return bagnold_shear_coefficient(phi, k) / bagnold_pressure_coefficient(phi, k);
}

double kt_inertial_number(double phi, const KineticConstants& k) {
  return 1.0 / std::sqrt(bagnold_pressure_coefficient(phi, k));
}

double mu_of_I(double I, const MuIParameters& p) {
  if (!(I >= 0.0)) domain("mu(I): I must be >= 0, got " + std::to_string(I));
  if (I == 0.0) return p.mu_s;
  return p.mu_s + (p.mu_inf - p.mu_s) / (p.I0 / I + 1.0);
}

double I_of_mu(double mu, const MuIParameters& p) {
  if (!(mu > p.mu_s && mu < p.mu_inf))
    domain("I(mu): mu = " + std::to_string(mu) + " outside (mu_s, mu_inf) = (" +
           std::to_string(p.mu_s) + ", " + std::to_string(p.mu_inf) + ")");
  return p.I0 * (mu - p.mu_s) / (p.mu_inf - mu);
}

double phi_of_I_linear(double I, const PhiIParameters& p) { return p.phi_c - p.kappa * I; }

double phi_of_I_cubic(double I, const PhiIParameters& p) {
  return p.phi_c / std::pow(p.kappa_cubic * I + 1.0, 3);
}

double roughness_angle(double R_a) {
  if (!(R_a >= 0.0 && R_a <= 1.0)) domain("R_a must lie in [0, 1], got " + std::to_string(R_a));
  return geometry::roughness_angle(R_a);
}

double kt_slip_ratio(double phi_b, double R_a, double mu_b, const KineticConstants& k) {
  if (!(R_a > 0.0 && R_a <= 1.0))
    domain("kinetic-theory slip needs R_a in (0, 1], got " + std::to_string(R_a));
  const double sin2 = 0.75 * R_a;
  const double cos_psi = std::sqrt(1.0 - sin2);
  // 2(1 - cos psi)/sin^2 psi = 2/(1 + cos psi): no cancellation as psi -> 0.
  const double K = 2.0 / (1.0 + cos_psi) - cos_psi;
  const double g0 = radial_distribution(phi_b, k.phi_c);
  const double J = viscosity_J(phi_b, g0, k.e_n, k.lambda);
  const double F = slip_F(phi_b, g0, k.e_n);
  const double B = slip_B(phi_b, g0);
  const double sqrt2 = std::numbers::sqrt2;
  const double bracket = (2.0 * sqrt2 * J - 5.0 * F * (1.0 + B) * sin2) / (3.0 * sqrt2 * J * K) +
                         5.0 * F / (sqrt2 * J);
  return std::sqrt(pi / 2.0) * mu_b * bracket;
}

double flat_base_slip_length(double mu, double mu_pw, const SlipLawParameters& p) {
  const double x = mu / mu_pw;
  if (!(x > 0.0 && x < p.c))
    domain("flat-base slip length: mu/mu_pw = " + std::to_string(x) + " must lie in (0, c = " +
           std::to_string(p.c) + "); at and above c no steady flat-base flow exists");
  return p.a * std::pow(x / (p.c - x), p.b);
}

double slip_length(double R_a, double mu, double mu_pw, const SlipLawParameters& p) {
  if (R_a >= p.R_a_cr) return 0.0;
  return flat_base_slip_length(mu, mu_pw, p) * (1.0 - R_a / p.R_a_cr);
}

double breard_wall_friction(double x, double mu_pw, const BreardParameters& p) {
  if (!(x >= 0.0)) domain("Breard law: argument must be >= 0, got " + std::to_string(x));
  return p.a + (mu_pw - p.a) / (1.0 + p.b * std::pow(x, p.c));
}

double breard_argument_for_friction(double mu_w, double mu_pw, const BreardParameters& p) {
  const double lo = std::min(p.a, mu_pw), hi = std::max(p.a, mu_pw);
  if (!(mu_w > lo && mu_w < hi))
    domain("Breard law: mu_w = " + std::to_string(mu_w) + " must lie strictly between a = " +
           std::to_string(p.a) + " and mu_pw = " + std::to_string(mu_pw));
  return std::pow(((mu_pw - p.a) / (mu_w - p.a) - 1.0) / p.b, 1.0 / p.c);
}

double hstop_over_d(double theta_deg, const HstopParameters& p) {
  const double t = std::tan(theta_deg * pi / 180.0);
  const double t1 = std::tan(p.theta1_deg * pi / 180.0), t2 = std::tan(p.theta2_deg * pi / 180.0);
  if (t <= t1) return std::numeric_limits<double>::infinity();
  if (t >= t2) return 0.0;
  return p.A * (t2 - t) / (t - t1);
}

double theta_stop_deg(double h_over_d, const HstopParameters& p) {
  if (!(h_over_d > 0.0)) domain("theta_stop: h/d must be > 0, got " + std::to_string(h_over_d));
  const double t1 = std::tan(p.theta1_deg * pi / 180.0), t2 = std::tan(p.theta2_deg * pi / 180.0);
  return std::atan((p.A * t2 + h_over_d * t1) / (h_over_d + p.A)) * 180.0 / pi;
}

double basal_layer_thickness(double e_n, double beta) {
  if (!(e_n >= 0.0 && e_n < 1.0))
    domain("h_b: e_n must lie in [0, 1), got " + std::to_string(e_n));
  return beta / std::sqrt(1.0 - e_n);
}

}  // namespace basalt::continuum
