// Closures of extended kinetic theory (EKT) and the empirical laws of the seed paper
// (Wang, Jing, Kwok, Sobral, Weinhart & Thornton, JFM; "the paper" below).
//
// Every function is pure and dimensionless unless stated: lengths in d, velocities in sqrt(g d),
// T in g d (T is the variance per component, <|C|^2>/3), stresses in rho_p g d (or rho_p d^2
// gammadot^2 for the Bagnold forms). Where the printed paper and a stated number or a derivation
// disagree, the decision is recorded in docs/closures.md and repeated next to the code.
#pragma once

namespace basalt::continuum {

// Material constants of the kinetic theory, mixed once at setup.
struct KineticParameters {
  double e_n = 0.8;          // normal restitution of flow-flow contacts
  double mu_p = 0.5;         // interparticle friction
  double phi_c = 0.58;       // jamming volume fraction (paper: 0.58 for mu_p = 0.5)
  double phi_rcp = 0.64;     // random close packing in the correlation length (appendix C)
  bool berzi_lambda = true;  // multiply J by the paper's factor [1 + (pi/12)(3e-1)/(3-e)]
};

// phi_c fitted to the bulk equation of state and viscosity of basalt's DEM, P/T = f1(phi) and
// tau/(sqrt(T) gammadot) = f2(phi), on the theta = 25 deg roughness series by `basalt calibrate
// --model kinetic` (cases/calibration/kinetic.toml, docs/column-equations.md "Calibrated bulk"). The
// case files use it by default (continuum.kinetic_phi_c); KineticParameters keeps the paper's
// 0.58, so that the closures' tests and `basalt closures` reproduce the paper's curves.
inline constexpr double kCalibratedKineticPhiC = 0.591649;

// Values derived from KineticParameters once, so hot loops do not recompute them.
struct KineticConstants {
  double e_n;
  double e_eff;         // Chialvo & Sundaresan (2013): e_n - (3/2) mu_p exp(-3 mu_p)
  double phi_c;
  double phi_rcp;
  double lambda;        // the J multiplier, 1 when switched off
  static KineticConstants from(const KineticParameters& p);
};

// ---- restitution -----------------------------------------------------------------------------
// Chialvo & Sundaresan (2013) effective restitution of frictional spheres; gives 0.6327 at
// e_n = 0.8, mu_p = 0.5, the paper's stated 0.63. Clamped at 0 (negative for e_n < 0.167 at
// mu_p = 0.5), where the collisional dissipation is then that of e_eff = 0.
double effective_restitution(double e_n, double mu_p);
// The paper's printed small-friction expansion e_n - (pi/2) mu_p + (9/2) mu_p^2: 1.14 at the
// paper's parameters, i.e. impossible; kept only so tests and docs can show the disagreement.
double effective_restitution_printed(double e_n, double mu_p);

// ---- radial distribution and kinetic-theory functions (appendix C) ---------------------------
// g0: Carnahan-Starling blended into 2/(phi_c - phi) above phi = 0.4 (C^1 at 0.4).
double radial_distribution(double phi, double phi_c);
double radial_distribution_derivative(double phi, double phi_c);

// J of the shear viscosity, with the misprint of the paper corrected: G^2 = (phi g0)^2
// multiplies the whole denominator bracket (Garzo & Dufty 1999 with c* = 0). lambda is the
// paper's extra factor (KineticConstants::lambda).
double viscosity_J(double phi, double g0, double e_n, double lambda);
// M of the conductivity (Garzo & Dufty 1999 with c* = 0, as used by Jenkins & Berzi).
double conductivity_M(double phi, double g0, double e_n);

// F = (1+e)/2 + 1/(4 phi g0) and B = pi [1 + 5/(8 phi g0)]/(12 sqrt 2) of the slip condition.
double slip_F(double phi, double g0, double e_n);
double slip_B(double phi, double g0);

// Correlation factor X = 1 + (26(1-e_eff)/15) H(phi-0.49)(phi-0.49)/(phi_rcp - phi).
double correlation_factor_X(double phi, double e_eff, double phi_rcp);

// The four EKT coefficients, p = rho f1 T, tau = rho f2 d sqrt(T) u', Gamma = rho f3 T^1.5/L,
// Q = -rho f4 d sqrt(T) dT/dz, evaluated together because they share g0 and G = phi g0.
struct TransportCoefficients {
  double g0, J, X;
  double f1;  // phi [1 + 2 (1+e) phi g0]
  double f2;  // 8 phi^2 g0 J / (5 sqrt pi)
  double f3;  // 12 (1 - e_eff^2) phi^2 g0 / sqrt pi
  double f4;  // 4 phi^2 g0 M / sqrt pi
};
TransportCoefficients transport_coefficients(double phi, const KineticConstants& k);

// Correlation length L/d = [2J/(15(1-e_eff^2))]^(1/2) X^(3/2) (d gammadot / sqrt T).
double correlation_length(double phi, double gammadot, double T, const KineticConstants& k);

// Kinetic-theory stresses in units of rho_p g d given T (g d) and gammadot (sqrt(g/d)).
double kt_pressure(double phi, double T, const KineticConstants& k);
double kt_shear_stress(double phi, double T, double gammadot, const KineticConstants& k);
// Collisional dissipation rate Gamma in units of rho_p (g d)^(3/2) / d.
double kt_dissipation(double phi, double T, double gammadot, const KineticConstants& k);

// Homogeneous steady shear (production = dissipation, appendix C): T/(d gammadot)^2 = (f2/f3) X.
double kt_temperature_ratio(double phi, const KineticConstants& k);
// Bagnold forms (paper eqs. 4.4-4.5): p/(rho d^2 gammadot^2) = f1 (f2/f3) X and
// tau/(rho d^2 gammadot^2) = f2 [(f2/f3) X]^(1/2). The paper prints X^1 in the tau form; the
// derivation from its own eqs. (C2), (C7)-(C9) gives X^(1/2), implemented here.
double bagnold_pressure_coefficient(double phi, const KineticConstants& k);
double bagnold_shear_coefficient(double phi, const KineticConstants& k);
// Friction mu = tau/p of homogeneous shear and the inertial number I = (p/(rho d^2 g'^2))^(-1/2).
double kt_friction(double phi, const KineticConstants& k);
double kt_inertial_number(double phi, const KineticConstants& k);

// ---- local rheology (paper eqs. 4.1-4.3) -----------------------------------------------------
struct MuIParameters {
  double mu_s = 0.36, mu_inf = 0.98, I0 = 0.90;
};
double mu_of_I(double I, const MuIParameters& p);
// Inverse of mu(I); throws std::domain_error when mu is outside (mu_s, mu_inf).
double I_of_mu(double mu, const MuIParameters& p);

struct PhiIParameters {
  double phi_c = 0.58, kappa = 0.14, kappa_cubic = 0.13;
};
double phi_of_I_linear(double I, const PhiIParameters& p);  // phi_c - kappa I
double phi_of_I_cubic(double I, const PhiIParameters& p);   // phi_c / (kappa' I + 1)^3

// ---- base roughness and slip laws ------------------------------------------------------------
// The roughness angle of R_a = (4/3) sin^2 psi (basalt/geometry/base_geometry.hpp, with eq. 2.1),
// in radians; throws std::domain_error outside R_a in [0, 1].
double roughness_angle(double R_a);

// Richman (1988) / Gollin et al. (2017) slip condition, paper eq. (3.7): u_b / sqrt(T_b) as a
// function of the basal volume fraction, R_a and mu_b (= tan theta in steady flow). Diverges
// as R_a -> 0; throws std::domain_error for R_a <= 0 or R_a > 1.
double kt_slip_ratio(double phi_b, double R_a, double mu_b, const KineticConstants& k);

// Navier slip law (paper eqs. 3.4-3.5): l_s = u_b/(gammadot_b d).
struct SlipLawParameters {
  double a = 2.09, b = 0.42, c = 1.05, R_a_cr = 0.6;
};
// Flat-base slip length l_s^0 = a [(mu/mu_pw)/(c - mu/mu_pw)]^b; throws std::domain_error when
// mu/mu_pw >= c (no steady flat-base flow: the slip length diverges).
double flat_base_slip_length(double mu, double mu_pw, const SlipLawParameters& p);
// l_s(R_a) = l_s^0 (1 - R_a/R_a_cr) for R_a < R_a_cr, else 0.
double slip_length(double R_a, double mu, double mu_pw, const SlipLawParameters& p);

// Breard et al. (2020) wall friction, paper eq. (3.8): mu_w = a + (mu_pw - a)/(1 + b x^c).
// The paper writes x = u_b/sqrt(T_b); with its coefficients that makes mu_w fall towards a as
// the slip grows, against the sliding limit mu_w -> mu_pw. See docs/closures.md: the law is
// physical with x = sqrt(T_b)/u_b. The argument is passed explicitly so the caller decides.
struct BreardParameters {
  double a, b, c;
  static BreardParameters monodisperse() { return {0.283, 27178.0, 5.22}; }
  static BreardParameters polydisperse() { return {0.296, 55783.0, 5.71}; }
};
double breard_wall_friction(double x, double mu_pw, const BreardParameters& p);
// Inverse: the x that gives mu_w; throws std::domain_error when mu_w is not between a and mu_pw.
double breard_argument_for_friction(double mu_w, double mu_pw, const BreardParameters& p);

// ---- flow onset and basal layer --------------------------------------------------------------
struct HstopParameters {
  double A = 1.45, theta1_deg = 19.56, theta2_deg = 37.24;
};
// h_stop/d (paper eq. 2.2); +infinity at or below theta1, 0 at or above theta2.
double hstop_over_d(double theta_deg, const HstopParameters& p);
// Inverse: theta_stop (deg) for a thickness h/d > 0.
double theta_stop_deg(double h_over_d, const HstopParameters& p);
// Basal layer thickness h_b/d = beta / sqrt(1 - e_n) (Kumaran 2008 scaling, beta = 1.42).
double basal_layer_thickness(double e_n, double beta = 1.42);

}  // namespace basalt::continuum
