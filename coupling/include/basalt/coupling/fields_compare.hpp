#pragma once
// Depth-averaged fields side by side (issue: the DEM's scenes along the slope against
// `basalt shallow`): two fields.csv files of the schema t, x_over_d, h_over_d, u_mean, flux
// (docs/shallow.md, docs/dem-protocols.md "Scenes along the slope"), the model interpolated onto the
// reference's bins and output times, relative L2 errors of h and u, and the front and rear.
#include <filesystem>
#include <string>
#include <vector>

namespace basalt::coupling {

// A dense layer's packing fraction: the hold-up of a wet DEM bin against the model's depth.
inline constexpr double kDensePacking = 0.6;

// One fields.csv: the output times and, per time, the rows of its bins in x order.
struct FieldsSeries {
  std::vector<double> t;
  std::vector<std::vector<double>> x, h, u;
  std::vector<std::vector<double>> hold_up;  // -1 where the file has no hold_up_over_d column
};
// Reads fields.csv (or fields_mean.csv: a single time, t = 0); errors name the file and line.
FieldsSeries read_fields_csv(const std::filesystem::path& path);

struct FieldsErrors {
  double t = 0;
  double h_l2 = 0;  // ||h_m - h_r|| / ||h_r|| over the reference's bins
  double u_l2 = 0;  // the same for u over the bins where the reference is wet (h_r > threshold)
  double front_ref = -1, front_model = -1, rear_ref = -1, rear_model = -1;  // -1: no material
};
// The model at the reference's time t: linear in time between its outputs, linear in x.
FieldsErrors compare_at(const FieldsSeries& ref, std::size_t k, const FieldsSeries& model, double wet_h);
// The basal friction a steady periodic layer implies by its momentum balance,
//   mu_b = tan(theta) - [alpha (m u^2)_x + K cos(theta) (m h)_x / 2] / (m cos(theta)),
// m the mass per base area (the DEM's hold-up, in d; the model's h), h the depth (the DEM's
// 2 z_com, whose m h/2 = int phi z dz makes K cos(theta) m h/2 the depth-integrated hydrostatic
// pressure; the model's h, where it reads h h_x), on bins of width dx (periodic centred
// differences: second order), with the depth-averaged model's alpha and K. Applied to a DEM's
// steady fields it measures the friction of each stretch as the model's equations would need it.
std::vector<double> implied_basal_friction(const std::vector<double>& m, const std::vector<double>& h,
                                           const std::vector<double>& u, double dx, double theta_deg, double alpha,
                                           double K);
// The DEM's measured x-momentum balance over a stretch [a, b) of a steady layer, per width and
// in rho_p g d^2 (docs/dem-protocols.md, "Stresses along the slope"), from the per-bin means of
// fields_stress_mean.csv and the hold-up (in d) of fields_mean.csv, bins of width dx whose
// upstream faces carry S_face: gravity (sum of M sin(theta) dx), the base (sum of tau_b dx,
// < 0), the contact stress the layer upstream pushes in with at a minus the one it pushes out
// with at b (S_face at the faces a and b), the same for the momentum flux (at a face, the mean
// of its two bins), and what is left (a steady layer's: 0 within noise). mu_b is the friction
// the base exerts, the stretch's friction force over its normal load, sum(-tau_b)/sum(sigma_b),
// with the error of the tau_b sum (bins taken as independent); K_a and K_b are S_face over the
// hydrostatic S at the two faces.
struct StretchBalance {
  double gravity = 0, base = 0, contact_in = 0, momentum_in = 0, residual = 0;
  double mu_b = 0, mu_b_err = 0, K_a = 0, K_b = 0;
  int bins = 0;
};
struct StressMeans {
  std::vector<double> x, tau_b, tau_b_err, sigma_b, S_face, momentum_flux, S_hydrostatic;
};
StressMeans read_fields_stress_mean(const std::filesystem::path& file);
StretchBalance stretch_balance(const StressMeans& s, const std::vector<double>& hold_up, double dx, double theta_deg,
                               double a, double b);
// Front and rear: the outer faces of the bins whose `wet` exceeds threshold (bins of equal
// width); -1 when none does.
void front_and_rear(const std::vector<double>& x, const std::vector<double>& wet, double threshold, double& front,
                    double& rear);

}  // namespace basalt::coupling
