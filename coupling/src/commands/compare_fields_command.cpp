#include "basalt/coupling/compare_fields_command.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "basalt/continuum/profile.hpp"
#include "basalt/coupling/fields_compare.hpp"
#include "basalt/coupling/output.hpp"
#include "basalt/coupling/profile_reader.hpp"

namespace basalt::coupling {
namespace fs = std::filesystem;
using continuum::interpolate;  // linear, constant beyond the ends

namespace {

// The basal friction each steady periodic layer implies by the model's momentum balance
// (implied_basal_friction, with the model's theta, alpha and K from its summary.json), per base
// stretch: over the stretch and over its first and last 10 d, each the h-weighted mean (the
// friction force over the normal load). Writes basal_friction.csv; returns the errors.md section.
std::string steady_friction(const FieldsSeries& ref, const FieldsSeries& mod, const fs::path& model, const fs::path& out) {
  const auto summary = read_summary_numbers(model / "summary.json");
  const double theta = get_or_nan(summary, "theta_deg"), alpha = get_or_nan(summary, "alpha");
  const double K = std::isnan(get_or_nan(summary, "normal_stress_factor")) ? 1.0 : get_or_nan(summary, "normal_stress_factor");
  const double stretches = get_or_nan(summary, "stretches");
  if (!(std::isfinite(theta) && std::isfinite(alpha) && stretches >= 1)) return "";  // not a basalt shallow output
  const auto& xr = ref.x[0];
  const auto& xm = mod.x[0];
  if (xr.size() < 3 || xm.size() < 3) return "";
  // the mass per base area: the DEM's hold-up where the file has it, else (the model) h
  auto mass_of = [](const FieldsSeries& f) {
    const bool has = !f.hold_up.empty() && !f.hold_up[0].empty() && f.hold_up[0][0] >= 0;
    return has ? f.hold_up[0] : f.h[0];
  };
  const auto m_ref = mass_of(ref), m_mod = mass_of(mod);
  const auto mu_ref = implied_basal_friction(m_ref, ref.h[0], ref.u[0], xr[1] - xr[0], theta, alpha, K);
  const auto mu_mod = implied_basal_friction(m_mod, mod.h[0], mod.u[0], xm[1] - xm[0], theta, alpha, K);
  std::string csv = fmt::format(
      "# the basal friction each steady layer implies, mu_b = tan(theta) - [alpha (m u^2)_x + K cos(theta) (m h)_x / 2] / "
      "(m cos(theta)), m the hold-up (the model's h), theta = {:g} deg, alpha = {:g}, K = {:g} (the model's); the model's interpolated onto the "
      "reference's bins\nx_over_d,mu_ref,mu_model\n",
      theta, alpha, K);
  std::vector<double> mu_mod_on_ref(xr.size());
  for (std::size_t i = 0; i < xr.size(); ++i) {
    mu_mod_on_ref[i] = interpolate(xm, mu_mod, xr[i]);
    csv += fmt::format("{:.8g},{:.6g},{:.6g}\n", xr[i], mu_ref[i], mu_mod_on_ref[i]);
  }
  write_file_atomically(out / "basal_friction.csv", csv);
  const double length = xr.back() + 0.5 * (xr[1] - xr[0]);
  auto mean_over = [&](const std::vector<double>& mu, const std::vector<double>& x, const std::vector<double>& h,
                       double a, double b) {
    double f = 0, w = 0;
    for (std::size_t i = 0; i < x.size(); ++i)
      if (x[i] >= a && x[i] < b) f += mu[i] * h[i], w += h[i];
    return w > 0 ? f / w : std::nan("");
  };
  // a steady layer carries one flux everywhere: its spread says how far from steady each layer is
  auto flux_spread = [](const std::vector<double>& m, const std::vector<double>& u) {
    double lo = 1e300, hi = -1e300, sum = 0;
    for (std::size_t i = 0; i < m.size(); ++i)
      lo = std::min(lo, m[i] * u[i]), hi = std::max(hi, m[i] * u[i]), sum += m[i] * u[i];
    return (hi - lo) / (sum / static_cast<double>(m.size()));
  };
  std::string md = fmt::format(
      "\n## Basal friction implied by the steady state\n\nThe friction each layer needs to be steady under the "
      "model's equations (tan theta = {:.4f}; alpha = {:g}, K = {:g}), per base stretch, h-weighted; bin by bin in "
      "basal_friction.csv. Where the bases change, the reference's first bin carries any step in the base level. "
      "Only a steady layer carries one mass flux everywhere: (max - min)/mean of m u is {:.3f} in the reference "
      "and {:.3f} in the model.\n\n"
      "| stretch | from x/d | reference: whole, first 10 d, last 10 d | model: whole, first 10 d, last 10 d |\n"
      "|---|---|---|---|\n",
      std::tan(theta * std::numbers::pi / 180), alpha, K, flux_spread(m_ref, ref.u[0]), flux_spread(m_mod, mod.u[0]));
  const auto n = static_cast<int>(stretches);
  for (int k = 0; k < n; ++k) {
    const double a = get_or_nan(summary, fmt::format("stretch{}_from_x_over_d", k));
    const double b = k + 1 < n ? get_or_nan(summary, fmt::format("stretch{}_from_x_over_d", k + 1)) : length;
    auto three = [&](const std::vector<double>& mu, const std::vector<double>& x, const std::vector<double>& h) {
      return fmt::format("{:.3f}, {:.3f}, {:.3f}", mean_over(mu, x, h, a, b), mean_over(mu, x, h, a, std::min(b, a + 10)),
                         mean_over(mu, x, h, std::max(a, b - 10), b));
    };
    md += fmt::format("| {} (R_a {:g}) | {:g} | {} | {} |\n", k, get_or_nan(summary, fmt::format("stretch{}_R_a", k)), a,
                      three(mu_ref, xr, ref.h[0]), three(mu_mod, xm, mod.h[0]));
  }
  return md;
}

// The DEM's own momentum balance per stretch, where the run measured it (fields_stress_mean.csv):
// the basal friction the base exerts, against the one the model's equations imply
// (steady_friction), and the forces the neighbouring stretches pass on through the layer.
std::string measured_balance(const fs::path& reference, const FieldsSeries& mean, const fs::path& model) {
  // d: the span next to a change of base over which the measured chutes' friction departs from
  // the stretch's interior value (docs/validation-shallow.md)
  constexpr double kJunction = 6.0;
  const fs::path file = reference / "fields_stress_mean.csv";
  if (!fs::exists(file)) return "";
  const auto summary = read_summary_numbers(model / "summary.json");
  const double theta = get_or_nan(summary, "theta_deg"), stretches = get_or_nan(summary, "stretches");
  if (!(std::isfinite(theta) && stretches >= 1)) return "";
  const StressMeans s = read_fields_stress_mean(file);
  const auto& x = mean.x[0];
  if (x.size() != s.x.size() || x.size() < 3)
    throw std::runtime_error(file.string() + ": its bins are not those of fields_mean.csv beside it");
  const double dx = x[1] - x[0], length = x.back() + 0.5 * dx;
  std::string md = fmt::format(
      "\n## Momentum balance measured in the reference\n\nFrom {} (docs/dem-protocols.md, \"Stresses along the "
      "slope\"): per base stretch, per width in rho_p g d^2, gravity on the layer, the base's traction, the contact "
      "stress and the momentum flux carried in at the upstream face less those carried out at the downstream one, "
      "and what is left (0 for a steady layer, within noise); mu_b the friction the base exerts (its friction force "
      "over its normal load, error of the shear sum with bins taken as independent; also over its interior, "
      "{:g} d from either end, and over its first and last {:g} d, where the bases meet), against the friction "
      "the section above implies; K = S_face / S_hydrostatic at the stretch's two faces.\n\n"
      "| stretch | gravity | base | contact stress in − out | momentum flux in − out | residual | mu_b measured | "
      "mu_b: interior, first, last {:g} d | K at upstream face, downstream face |\n|---|---|---|---|---|---|---|---|---|\n",
      file.filename().string(), kJunction, kJunction, kJunction);
  const auto n = static_cast<int>(stretches);
  for (int k = 0; k < n; ++k) {
    const double a = get_or_nan(summary, fmt::format("stretch{}_from_x_over_d", k));
    const double b = k + 1 < n ? get_or_nan(summary, fmt::format("stretch{}_from_x_over_d", k + 1)) : length;
    const StretchBalance r = stretch_balance(s, mean.hold_up[0], dx, theta, a, b);
    std::string parts = "–";
    if (b - a > 3 * kJunction) {
      const auto mu = [&](double from, double to) { return stretch_balance(s, mean.hold_up[0], dx, theta, from, to).mu_b; };
      parts = fmt::format("{:.3f}, {:.3f}, {:.3f}", mu(a + kJunction, b - kJunction), mu(a, a + kJunction),
                          mu(b - kJunction, b));
    }
    md += fmt::format("| {} (from x/d = {:g}) | {:.2f} | {:.2f} | {:+.2f} | {:+.2f} | {:+.2f} | {:.4f} ± {:.4f} | {} | "
                      "{:.3f}, {:.3f} |\n",
                      k, a, r.gravity, r.base, r.contact_in, r.momentum_in, r.residual, r.mu_b, r.mu_b_err, parts, r.K_a,
                      r.K_b);
  }
  return md;
}

// A steady (periodic) chute: the model's last output against the DEM's mean over its steady
// window (fields_mean.csv, with standard errors). Writes steady.csv bin by bin; returns the
// errors.md section.
std::string steady_comparison(const fs::path& reference, const fs::path& model, const fs::path& out,
                              const FieldsSeries& mod, double wet_h) {
  const FieldsSeries mean = read_fields_csv(reference / "fields_mean.csv");
  FieldsSeries last;
  const std::size_t n = mod.t.size() - 1;
  last.t = {0.0};
  last.x = {mod.x[n]}, last.h = {mod.h[n]}, last.u = {mod.u[n]}, last.hold_up = {mod.hold_up[n]};
  const FieldsErrors e = compare_at(mean, 0, last, wet_h);
  std::string csv = fmt::format(
      "# reference: {} (mean over its steady window)\n# model: {} at its last output, t = {:.6g} sqrt(d/g)\n"
      "# h, u: the reference's bin values, the model interpolated linearly in x onto the bins\n"
      "x_over_d,h_ref,h_model,u_ref,u_model\n",
      (reference / "fields_mean.csv").string(), (model / "fields.csv").string(), mod.t[n]);
  const auto& x = mean.x[0];
  double h_lo = 1e300, h_hi = -1e300, u_lo = 1e300, u_hi = -1e300;
  double hm_lo = 1e300, hm_hi = -1e300, um_lo = 1e300, um_hi = -1e300;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double hm = interpolate(last.x[0], last.h[0], x[i]), um = interpolate(last.x[0], last.u[0], x[i]);
    csv += fmt::format("{:.8g},{:.8g},{:.8g},{:.8g},{:.8g}\n", x[i], mean.h[0][i], hm, mean.u[0][i], um);
    h_lo = std::min(h_lo, mean.h[0][i]), h_hi = std::max(h_hi, mean.h[0][i]);
    u_lo = std::min(u_lo, mean.u[0][i]), u_hi = std::max(u_hi, mean.u[0][i]);
    hm_lo = std::min(hm_lo, hm), hm_hi = std::max(hm_hi, hm);
    um_lo = std::min(um_lo, um), um_hi = std::max(um_hi, um);
  }
  write_file_atomically(out / "steady.csv", csv);
  const std::string friction = steady_friction(mean, last, model, out) + measured_balance(reference, mean, model);
  return friction + fmt::format(
      "\n## Steady state\n\nThe model's last output (t = {:.4g} sqrt(d/g)) against the reference's mean over its "
      "steady window (fields_mean.csv); bin by bin in steady.csv.\n\n"
      "| quantity | relative L2 | reference range | model range |\n|---|---|---|---|\n"
      "| h (d) | {:.3f} | {:.3f} … {:.3f} | {:.3f} … {:.3f} |\n| u (sqrt(g d)) | {:.3f} | {:.3f} … {:.3f} | {:.3f} … "
      "{:.3f} |\n",
      mod.t[n], e.h_l2, h_lo, h_hi, hm_lo, hm_hi, e.u_l2, u_lo, u_hi, um_lo, um_hi);
}

}  // namespace

int compare_fields_command(const fs::path& reference, const fs::path& model, const fs::path& out, double wet_h) {
  if (!(wet_h > 0)) throw std::invalid_argument("--wet-h must be > 0");
  const FieldsSeries ref = read_fields_csv(reference / "fields.csv");
  const FieldsSeries mod = read_fields_csv(model / "fields.csv");
  fs::create_directories(out);
  std::string csv = fmt::format(
      "# reference: {}\n# model: {}\n# h_L2, u_L2: relative L2 errors of the model on the reference's bins (u where "
      "the reference is deeper than {} d); fronts and rears: outer faces of the wet bins (the DEM's: hold-up above "
      "{} x {} d; a dry DEM bin has depth 0)\n# front_err: (model - reference) / (reference front travel since t = "
      "0), once that travel spans 5 bins (empty before)\n"
      "t,h_L2,u_L2,x_front_ref,x_front_model,front_err,x_rear_ref,x_rear_model\n",
      (reference / "fields.csv").string(), (model / "fields.csv").string(), wet_h, kDensePacking, wet_h);
  // The front error is a fraction of the reference front's travel, counted once that travel
  // spans 5 bins (before, the binning alone makes it a large fraction).
  const double min_travel = ref.x[0].size() > 1 ? 5 * (ref.x[0][1] - ref.x[0][0]) : 5.0;
  double h_max = 0, u_max = 0, front_max = 0;
  bool front_counted = false;  // a layer without a front (periodic, wet from end to end) never counts one
  std::vector<FieldsErrors> all;
  double front0 = -1;
  for (std::size_t k = 0; k < ref.t.size(); ++k) {
    const FieldsErrors e = compare_at(ref, k, mod, wet_h);
    if (k == 0) front0 = e.front_ref;
    const double travel = e.front_ref - front0;
    const bool counted = travel >= min_travel && e.front_model >= 0;
    const double front_err = counted ? (e.front_model - e.front_ref) / travel : 0.0;
    csv += fmt::format("{:.8g},{:.6g},{:.6g},{:.8g},{:.8g},{},{:.8g},{:.8g}\n", e.t, e.h_l2, e.u_l2, e.front_ref,
                       e.front_model, counted ? fmt::format("{:.6g}", front_err) : std::string(), e.rear_ref,
                       e.rear_model);
    h_max = std::max(h_max, e.h_l2);
    u_max = std::max(u_max, e.u_l2);
    front_max = std::max(front_max, std::abs(front_err));
    front_counted = front_counted || counted;
    all.push_back(e);
  }
  write_file_atomically(out / "errors.csv", csv);
  const FieldsErrors& last = all.back();
  std::string md = fmt::format(
      "# Depth-averaged fields: {} against {}\n\n"
      "| quantity | largest over the {} reference times | at the last ({:.4g} sqrt(d/g)) |\n|---|---|---|\n"
      "| h, relative L2 | {:.3f} | {:.3f} |\n| u, relative L2 (wet bins) | {:.3f} | {:.3f} |\n"
      "| front, error / travel | {} | front {:.2f} d (reference {:.2f} d) |\n"
      "| deposit length | | model {:.2f} d, reference {:.2f} d |\n\nPer time: errors.csv.\n",
      model.string(), reference.string(), ref.t.size(), last.t, h_max, last.h_l2, u_max, last.u_l2,
      front_counted ? fmt::format("{:.3f}", front_max) : std::string("– (the reference front never travelled 5 bins)"),
      last.front_model, last.front_ref, last.front_model - last.rear_model, last.front_ref - last.rear_ref);
  if (fs::exists(reference / "fields_mean.csv")) md += steady_comparison(reference, model, out, mod, wet_h);
  write_file_atomically(out / "errors.md", md);
  std::cout << md;
  return 0;
}

}  // namespace basalt::coupling
