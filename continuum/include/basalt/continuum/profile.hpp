// Depth profiles in the dimensionless schema shared by every model (docs/user-guide.md, "Outputs"):
// z/d, phi, u/sqrt(gd), gammadot sqrt(d/g), T/(gd), P/(rho_p g d), tau/(rho_p g d), mu, I.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace basalt::continuum {

struct Profile {
  std::vector<double> z, phi, u, gammadot, T, P, tau, mu, I;
  std::size_t size() const { return z.size(); }
  void resize(std::size_t n);
};

// Summary quantities of summary.json (docs/user-guide.md, "Outputs"), computed the same way for every continuum model.
struct ProfileSummary {
  double h = 0;                   // flow thickness h/d
  double u_b = 0;                 // u at the basal point z_b (0.5 d, the paper's lowest bin)
  double u_s = 0;                 // u at the uppermost point
  double gammadot_b = 0, T_b = 0, phi_b = 0;
  double u_b_over_u_s = 0;
  double l_s = 0;                 // u_b / (gammadot_b d)
  double u_b_over_sqrt_T_b = 0;
  double u_mean = 0;              // mass-weighted mean velocity: int phi u dz / int phi dz
};

// Linear interpolation of a profile column at height z (clamped to the profile's range).
double interpolate(const std::vector<double>& z, const std::vector<double>& f, double at);
ProfileSummary summarize(const Profile& p, double h, double z_b = 0.5);

// A model's full answer: the profile, the common summary, and what the model adds
// (named scalars written into summary.json; NaN means "not defined for this model").
struct ModelResult {
  std::string model;
  Profile profile;
  ProfileSummary summary;
  double h_b = 0;  // basal-layer thickness h_b/d (NaN where the model has none)
  std::map<std::string, double> extras;
};

}  // namespace basalt::continuum
