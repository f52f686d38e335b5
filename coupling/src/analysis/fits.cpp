#include "basalt/coupling/fits.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/format.h>

namespace basalt::coupling {

namespace {
constexpr double nan = std::numeric_limits<double>::quiet_NaN();
constexpr double deg = std::numbers::pi / 180.0;
}  // namespace

// ---- velocity profiles -----------------------------------------------------------------------
double bagnold_velocity(double z, const BagnoldBulk& b) {
  const double depth = std::max(b.h - z, 0.0);
  return 2.0 / 3.0 * b.I_bar * std::sqrt(b.phi_bar * std::cos(b.theta_deg * deg)) *
         (std::pow(b.h, 1.5) - std::pow(depth, 1.5));
}

namespace {
std::span<const double> weights_or_none(std::span<const double> sigma) {
  return all_positive_finite(sigma) ? sigma : std::span<const double>{};
}
void check_sizes(std::size_t a, std::size_t b, std::span<const double> s, const char* law) {
  if (a != b || (!s.empty() && s.size() != a))
    throw std::invalid_argument(fmt::format("fit of {}: data columns differ in length", law));
}
}  // namespace

FitResult fit_u_bag1(std::span<const double> z, std::span<const double> u, std::span<const double> sigma,
                     const BagnoldBulk& b, const FitOptions& o) {
  check_sizes(z.size(), u.size(), sigma, "u_Bag1");
  double guess = 0;
  for (std::size_t i = 0; i < z.size(); ++i) guess += u[i] - bagnold_velocity(z[i], b);
  guess /= static_cast<double>(std::max<std::size_t>(z.size(), 1));
  if (b.free_I_bar)
    return least_squares(
        "u_Bag1", {"u_b1", "I_bar"}, {guess, b.I_bar},
        [&](std::span<const double> p, std::size_t i) {
          BagnoldBulk bi = b;
          bi.I_bar = p[1];
          return p[0] + bagnold_velocity(z[i], bi);
        },
        u, weights_or_none(sigma), {}, o);
  return least_squares(
      "u_Bag1", {"u_b1"}, {guess},
      [&](std::span<const double> p, std::size_t i) { return p[0] + bagnold_velocity(z[i], b); }, u,
      weights_or_none(sigma), {}, o);
}

FitResult fit_u_bag2(std::span<const double> z, std::span<const double> u, std::span<const double> sigma,
                     const BagnoldBulk& b, const FitOptions& o) {
  check_sizes(z.size(), u.size(), sigma, "u_Bag2");
  const auto s = weights_or_none(sigma);
  auto model = [&](std::span<const double> p, std::size_t i) {
    BagnoldBulk bi = b;
    if (b.free_I_bar) bi.I_bar = p[3];
    return p[0] + p[1] * (1.0 - std::exp(-z[i] / p[2])) + bagnold_velocity(z[i], bi);
  };
  FitResult best;
  bool have = false;
  for (double zc0 : {0.3, 1.0, 3.0}) {
    // u_b2 and du by linear least squares of r_i = u_i - Bagnold = u_b2 + du e_i at fixed z_c.
    double S = 0, Se = 0, See = 0, Sr = 0, Sre = 0;
    for (std::size_t i = 0; i < z.size(); ++i) {
      const double wgt = s.empty() ? 1.0 : 1.0 / (s[i] * s[i]);
      const double e = 1.0 - std::exp(-z[i] / zc0), r = u[i] - bagnold_velocity(z[i], b);
      S += wgt, Se += wgt * e, See += wgt * e * e, Sr += wgt * r, Sre += wgt * r * e;
    }
    const double det = S * See - Se * Se;
    const double du0 = det != 0 ? (S * Sre - Se * Sr) / det : 0.0;
    const double ub0 = S > 0 ? (Sr - du0 * Se) / S : 0.0;
    std::vector<std::string> names{"u_b2", "du", "z_c"};
    std::vector<double> start{ub0, du0, zc0};
    std::vector<ParameterBound> bounds{{}, {}, {ParameterBound::above, 0.0}};
    if (b.free_I_bar) names.push_back("I_bar"), start.push_back(b.I_bar), bounds.push_back({});
    FitResult r = least_squares("u_Bag2", names, start, model, u, s, bounds, o);
    if (!have || (r.converged && (!best.converged || r.chi2 < best.chi2))) {
      best = std::move(r);
      have = true;
    }
  }
  return best;
}

VelocityProfileAnalysis analyse_velocity_profile(const continuum::Profile& p, const ProfileErrors* errors,
                                                 double theta_deg, const LayerSelection& sel,
                                                 const FitOptions& o) {
  VelocityProfileAnalysis a;
  const std::size_t n = p.size();
  if (n < 4) throw FitError("velocity profile analysis: fewer than 4 rows");
  a.theta_deg = theta_deg;
  a.h = p.z.back();
  a.z_bulk_hi = a.h - sel.top_exclusion;
  std::vector<double> sig;
  // Weights when every row used by a fit has a finite, positive error (decided per fit).
  if (errors && errors->u.size() == n) sig = errors->u;

  auto bulk_rows = [&](double lo) {
    std::vector<bool> in(n, false);
    for (std::size_t i = 0; i < n; ++i)
      in[i] = p.z[i] >= lo && p.z[i] <= a.z_bulk_hi && std::isfinite(p.I[i]) && std::isfinite(p.phi[i]);
    return in;
  };
  auto count = [](const std::vector<bool>& v) { return std::count(v.begin(), v.end(), true); };
  // Start from twice the minimum (the paper's basal layers are ~3 d thick), unless that leaves
  // fewer than 3 rows.
  double z_lo = 2.0 * sel.bulk_min;
  if (count(bulk_rows(z_lo)) < 3) z_lo = sel.bulk_min;
  std::vector<bool> bulk = bulk_rows(z_lo);
  if (count(bulk) < 3)
    throw FitError(fmt::format("velocity profile analysis: fewer than 3 bulk rows between z = {} and h - {} = {}",
                               z_lo, sel.top_exclusion, a.z_bulk_hi));
  // All rows below the saltating top take part in u_Bag2.
  std::vector<double> z2, u2, s2;
  for (std::size_t i = 0; i < n; ++i)
    if (p.z[i] <= a.z_bulk_hi && std::isfinite(p.u[i])) {
      z2.push_back(p.z[i]);
      u2.push_back(p.u[i]);
      if (!sig.empty()) s2.push_back(sig[i]);
    }
  BagnoldBulk bb{0, 0, theta_deg, a.h, sel.free_I_bar};
  bool settled = false;
  for (a.iterations = 1; a.iterations <= sel.max_iterations; ++a.iterations) {
    double Is = 0, phis = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (bulk[i]) Is += p.I[i], phis += p.phi[i];
    bb.I_bar = Is / static_cast<double>(count(bulk));
    bb.phi_bar = phis / static_cast<double>(count(bulk));
    a.bag2 = fit_u_bag2(z2, u2, s2, bb, o);
    if (!a.bag2.converged) break;
    const double lo = std::max(sel.bulk_min, sel.basal_factor * a.bag2.value("z_c"));
    std::vector<bool> next = bulk_rows(lo);
    if (count(next) < 3) break;  // keep the previous bulk
    z_lo = lo;
    if (next == bulk) {
      settled = true;
      break;
    }
    bulk = std::move(next);
  }
  a.I_bar = bb.I_bar;
  a.phi_bar = bb.phi_bar;
  a.z_bulk_lo = z_lo;
  a.bulk = bulk;
  a.basal.assign(n, false);
  for (std::size_t i = 0; i < n; ++i) a.basal[i] = p.z[i] < z_lo;
  std::vector<double> z1, u1, s1;
  for (std::size_t i = 0; i < n; ++i)
    if (bulk[i]) {
      z1.push_back(p.z[i]);
      u1.push_back(p.u[i]);
      if (!sig.empty()) s1.push_back(sig[i]);
    }
  a.bag1 = fit_u_bag1(z1, u1, s1, bb, o);
  a.u_b1 = a.bag1.values[0];
  a.u_b1_err = a.bag1.errors[0];
  a.u_b2 = a.bag2.values[0];
  a.u_b2_err = a.bag2.errors[0];
  a.h_b = sel.basal_factor * a.bag2.values[2];
  a.h_b_err = sel.basal_factor * a.bag2.errors[2];
  a.converged = settled && a.bag1.converged && a.bag2.converged;
  BagnoldBulk bf = bb;
  bf.free_I_bar = true;
  const FitResult check = fit_u_bag1(z1, u1, s1, bf, o);
  a.I_bar_fit = check.values[1];
  a.I_bar_fit_err = check.errors[1];
  a.I_bar_consistent = check.converged && std::abs(a.I_bar_fit - a.I_bar) <=
                                              std::max(3.0 * a.I_bar_fit_err, 0.01 * std::abs(a.I_bar));
  return a;
}

// ---- pointwise laws --------------------------------------------------------------------------
FitResult fit_alpha(std::span<const double> gammadot, std::span<const double> T,
                    std::span<const double> sigma_T, const FitOptions& o) {
  check_sizes(gammadot.size(), T.size(), sigma_T, "alpha");
  std::vector<double> y(T.size()), s;
  for (std::size_t i = 0; i < T.size(); ++i) y[i] = std::sqrt(T[i]);
  if (all_positive_finite(sigma_T)) {
    s.resize(T.size());
    for (std::size_t i = 0; i < T.size(); ++i) s[i] = sigma_T[i] / (2.0 * std::sqrt(T[i]));  // d sqrt(T)
  }
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < y.size(); ++i) sxy += gammadot[i] * y[i], sxx += gammadot[i] * gammadot[i];
  return least_squares(
      "alpha", {"alpha"}, {sxx > 0 ? sxy / sxx : 0.7},
      [&](std::span<const double> p, std::size_t i) { return p[0] * gammadot[i]; }, y, s, {}, o);
}

FitResult fit_mu_of_I(std::span<const double> I, std::span<const double> mu, std::span<const double> sigma,
                      const FitOptions& o) {
  check_sizes(I.size(), mu.size(), sigma, "mu(I)");
  const double mu_min = mu.empty() ? 0.36 : *std::min_element(mu.begin(), mu.end());
  const double mu_max = mu.empty() ? 0.98 : *std::max_element(mu.begin(), mu.end());
  return least_squares(
      "mu(I)", {"mu_s", "mu_inf", "I0"}, {std::min(0.36, mu_min), std::max(0.98, mu_max + 0.1), 0.9},
      [&](std::span<const double> p, std::size_t i) {
        return continuum::mu_of_I(I[i], {p[0], p[1], p[2]});
      },
      mu, weights_or_none(sigma), {{}, {}, {ParameterBound::above, 0.0}}, o);
}

FitResult fit_phi_of_I_linear(std::span<const double> I, std::span<const double> phi,
                              std::span<const double> sigma, const FitOptions& o) {
  check_sizes(I.size(), phi.size(), sigma, "phi(I) linear");
  return least_squares(
      "phi(I) linear", {"phi_c", "kappa"}, {0.58, 0.14},
      [&](std::span<const double> p, std::size_t i) {
        continuum::PhiIParameters q;
        q.phi_c = p[0];
        q.kappa = p[1];
        return continuum::phi_of_I_linear(I[i], q);
      },
      phi, weights_or_none(sigma), {}, o);
}

FitResult fit_phi_of_I_cubic(std::span<const double> I, std::span<const double> phi,
                             std::span<const double> sigma, std::optional<double> phi_c_fixed,
                             const FitOptions& o) {
  check_sizes(I.size(), phi.size(), sigma, "phi(I) cubic");
  auto eval = [&](double phi_c, double kp, std::size_t i) {
    continuum::PhiIParameters q;
    q.phi_c = phi_c;
    q.kappa_cubic = kp;
    return continuum::phi_of_I_cubic(I[i], q);
  };
  if (phi_c_fixed) {
    const double pc = *phi_c_fixed;
    return least_squares(
        "phi(I) cubic", {"kappa_prime"}, {0.13},
        [&, pc](std::span<const double> p, std::size_t i) { return eval(pc, p[0], i); }, phi,
        weights_or_none(sigma), {}, o);
  }
  return least_squares(
      "phi(I) cubic", {"phi_c", "kappa_prime"}, {0.58, 0.13},
      [&](std::span<const double> p, std::size_t i) { return eval(p[0], p[1], i); }, phi,
      weights_or_none(sigma), {}, o);
}

FitResult fit_beta(std::span<const double> e_n, std::span<const double> h_b, std::span<const double> sigma,
                   const FitOptions& o) {
  check_sizes(e_n.size(), h_b.size(), sigma, "beta");
  for (double e : e_n)
    if (!(e >= 0 && e < 1)) throw std::invalid_argument("fit of beta: e_n must be in [0, 1)");
  return least_squares(
      "beta", {"beta"}, {1.42},
      [&](std::span<const double> p, std::size_t i) { return continuum::basal_layer_thickness(e_n[i], p[0]); },
      h_b, weights_or_none(sigma), {}, o);
}

FitResult fit_hstop(std::span<const double> theta_deg, std::span<const double> h_stop,
                    std::span<const double> sigma, const FitOptions& o) {
  check_sizes(theta_deg.size(), h_stop.size(), sigma, "h_stop");
  if (theta_deg.empty()) return least_squares("h_stop", {"A", "theta1_deg", "theta2_deg"}, {1.45, 19.56, 37.24},
                                              [](std::span<const double>, std::size_t) { return 0.0; }, h_stop);
  const double tmin = *std::min_element(theta_deg.begin(), theta_deg.end());
  const double tmax = *std::max_element(theta_deg.begin(), theta_deg.end());
  return least_squares(
      "h_stop", {"A", "theta1_deg", "theta2_deg"},
      {1.45, std::min(19.56, tmin - 0.5), std::max(37.24, tmax + 0.5)},
      [&](std::span<const double> p, std::size_t i) {
        return continuum::hstop_over_d(theta_deg[i], {p[0], p[1], p[2]});
      },
      h_stop, weights_or_none(sigma),
      {{}, {ParameterBound::below, tmin}, {ParameterBound::above, tmax}}, o);
}

// ---- slip law --------------------------------------------------------------------------------
continuum::SlipLawParameters SlipLawFit::parameters() const {
  continuum::SlipLawParameters p;
  p.a = flat.value("a");
  p.b = flat.value("b");
  p.c = flat.value("c");
  p.R_a_cr = roughness.value("R_a_cr");
  return p;
}

SlipLawFit fit_slip_law(std::span<const SlipRun> runs, const FitOptions& o) {
  std::vector<double> xf, yf, sf, Ra, xr, yr, sr;
  bool wf = true, wr = true;
  for (const SlipRun& r : runs) {
    if (!(r.mu_pw > 0 && r.mu > 0)) throw std::invalid_argument("fit of the slip law: mu and mu_pw must be > 0");
    const bool weighted = std::isfinite(r.l_s_err) && r.l_s_err > 0;
    if (r.R_a <= 1e-9) {
      xf.push_back(r.mu / r.mu_pw), yf.push_back(r.l_s), sf.push_back(r.l_s_err);
      wf = wf && weighted;
    } else {
      Ra.push_back(r.R_a), xr.push_back(r.mu / r.mu_pw), yr.push_back(r.l_s), sr.push_back(r.l_s_err);
      wr = wr && weighted;
    }
  }
  if (!wf) sf.clear();
  if (!wr) sr.clear();
  SlipLawFit out;
  const double xmax = xf.empty() ? 0.0 : *std::max_element(xf.begin(), xf.end());
  // l_s0 = a (x/(c - x))^b with c > max x: continuum::flat_base_slip_length with mu_pw = 1.
  out.flat = least_squares(
      "slip law (flat base)", {"a", "b", "c"}, {2.09, 0.42, std::max(1.05, xmax + 0.05)},
      [&](std::span<const double> p, std::size_t i) {
        return continuum::flat_base_slip_length(xf[i], 1.0, {p[0], p[1], p[2], 0.6});
      },
      yf, sf, {{}, {}, {ParameterBound::above, xmax}}, o);
  if (!out.flat.converged) {
    out.roughness = least_squares("slip law (roughness)", {"R_a_cr"}, {0.6},
                                  [](std::span<const double>, std::size_t) { return nan; }, {});
    out.roughness.message = "not fitted: the flat-base fit failed (" + out.flat.message + ")";
    return out;
  }
  const continuum::SlipLawParameters flat{out.flat.values[0], out.flat.values[1], out.flat.values[2], 0.6};
  out.roughness = least_squares(
      "slip law (roughness)", {"R_a_cr"}, {0.6},
      [&](std::span<const double> p, std::size_t i) {
        continuum::SlipLawParameters q = flat;
        q.R_a_cr = p[0];
        return continuum::slip_length(Ra[i], xr[i], 1.0, q);
      },
      yr, sr, {{ParameterBound::above, 0.0}}, o);
  return out;
}

LawFits fit_laws(std::span<const RunProfile> runs, const LayerSelection& sel, const FitOptions& o) {
  LawFits out;
  struct Pool {
    std::vector<double> x, y, s;
    bool weighted = true;
    void add(double xi, double yi, double si) {
      if (!std::isfinite(xi) || !std::isfinite(yi)) return;
      x.push_back(xi), y.push_back(yi), s.push_back(si);
      weighted = weighted && std::isfinite(si) && si > 0;
    }
    std::span<const double> sigma() const { return weighted ? std::span<const double>(s) : std::span<const double>{}; }
  } mu, phil, phic, alpha, beta;
  std::vector<SlipRun> slip_runs;
  auto err = [](const std::vector<double>& e, std::size_t i) { return i < e.size() ? e[i] : nan; };
  for (const RunProfile& run : runs) {
    RunAnalysis ra;
    ra.name = run.name;
    const ProfileErrors* e = run.errors.u.size() == run.profile.size() ? &run.errors : nullptr;
    try {
      ra.analysis = analyse_velocity_profile(run.profile, e, run.theta_deg, sel, o);
      ra.ok = true;
    } catch (const std::exception& ex) {
      ra.message = ex.what();
      out.runs.push_back(std::move(ra));
      continue;
    }
    const auto& p = run.profile;
    const auto& a = ra.analysis;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.z[i] > a.z_bulk_hi) continue;
      if (a.bulk[i]) {
        mu.add(p.I[i], p.mu[i], err(run.errors.mu, i));
        phil.add(p.I[i], p.phi[i], err(run.errors.phi, i));
      }
      phic.add(p.I[i], p.phi[i], err(run.errors.phi, i));
      if (p.gammadot[i] > 0 && p.T[i] > 0) alpha.add(p.gammadot[i], p.T[i], err(run.errors.T, i));
    }
    // Slip length at the paper's basal point z_b = 0.5 d (the lowest row of 1 d bins; a
    // continuum profile, whose mesh starts at z = 0, is interpolated there, as summarize() does);
    // its error from those of u_b and gammadot_b at the nearest row (their covariance, through
    // u_0 in the one-sided difference, is neglected).
    const double z_b = std::max(p.z[0], 0.5);
    std::size_t ib = 0;
    while (ib + 1 < p.size() && std::abs(p.z[ib + 1] - z_b) < std::abs(p.z[ib] - z_b)) ++ib;
    const double ub = continuum::interpolate(p.z, p.u, z_b);
    const double gb = continuum::interpolate(p.z, p.gammadot, z_b);
    ra.l_s = gb > 0 ? ub / gb : nan;
    ra.l_s_err = std::abs(ra.l_s) * std::hypot(err(run.errors.u, ib) / ub, err(run.errors.gammadot, ib) / gb);
    if (std::isfinite(run.R_a) && std::isfinite(ra.l_s))
      slip_runs.push_back({run.R_a, std::tan(run.theta_deg * deg), run.mu_pw, ra.l_s, ra.l_s_err});
    if (std::isfinite(run.e_n) && a.bag2.converged) beta.add(run.e_n, a.h_b, a.h_b_err);
    out.runs.push_back(std::move(ra));
  }
  auto keep = [](const Pool& p, FitData& d, bool sqrt_y) {
    d.x = p.x;
    d.y = p.y;
    if (p.weighted) d.y_err = p.s;
    if (sqrt_y)
      for (std::size_t i = 0; i < d.y.size(); ++i) {
        if (!d.y_err.empty()) d.y_err[i] /= 2.0 * std::sqrt(d.y[i]);
        d.y[i] = std::sqrt(d.y[i]);
      }
  };
  keep(alpha, out.alpha_data, true);
  keep(mu, out.mu_data, false);
  keep(phil, out.phi_linear_data, false);
  keep(phic, out.phi_cubic_data, false);
  keep(beta, out.beta_data, false);
  for (const SlipRun& r : slip_runs) {
    FitData& d = r.R_a <= 1e-9 ? out.slip_flat_data : out.slip_rough_data;
    d.x.push_back(r.R_a <= 1e-9 ? r.mu / r.mu_pw : r.R_a);
    d.y.push_back(r.l_s);
    d.y_err.push_back(r.l_s_err);
    if (r.R_a > 1e-9)
      out.slip_rough_mu_ratio += r.mu / r.mu_pw;
  }
  if (!out.slip_rough_data.x.empty()) out.slip_rough_mu_ratio /= static_cast<double>(out.slip_rough_data.x.size());
  out.alpha = fit_alpha(alpha.x, alpha.y, alpha.sigma(), o);
  out.mu_of_I = fit_mu_of_I(mu.x, mu.y, mu.sigma(), o);
  out.phi_of_I_linear = fit_phi_of_I_linear(phil.x, phil.y, phil.sigma(), o);
  std::optional<double> phi_c;
  if (out.phi_of_I_linear.converged) phi_c = out.phi_of_I_linear.value("phi_c");
  out.phi_of_I_cubic = fit_phi_of_I_cubic(phic.x, phic.y, phic.sigma(), phi_c, o);
  out.slip = fit_slip_law(slip_runs, o);
  out.beta = fit_beta(beta.x, beta.y, beta.sigma(), o);
  return out;
}

std::vector<std::pair<std::string, std::string>> law_fits_plot_csv(const LawFits& f) {
  std::vector<std::pair<std::string, std::string>> out;
  auto table = [&](const std::string& name, const FitData& d, bool ok, const std::function<double(double)>& curve) {
    std::string t = "kind,x,y,y_err\n";
    for (std::size_t i = 0; i < d.x.size(); ++i)
      t += fmt::format("data,{:.10g},{:.10g},{:.10g}\n", d.x[i], d.y[i], i < d.y_err.size() ? d.y_err[i] : nan);
    if (ok && !d.x.empty()) {
      double lo = *std::min_element(d.x.begin(), d.x.end()), hi = *std::max_element(d.x.begin(), d.x.end());
      for (int k = 0; k < 200; ++k) {
        const double x = lo + (hi - lo) * k / 199.0, y = curve(x);
        if (std::isfinite(y)) t += fmt::format("fit,{:.10g},{:.10g},\n", x, y);
      }
    }
    out.emplace_back(name, std::move(t));
  };
  auto v = [](const FitResult& r, std::size_t k) { return r.values[k]; };
  table("alpha", f.alpha_data, f.alpha.converged, [&](double x) { return v(f.alpha, 0) * x; });
  table("mu_I", f.mu_data, f.mu_of_I.converged, [&](double x) {
    return continuum::mu_of_I(x, {v(f.mu_of_I, 0), v(f.mu_of_I, 1), v(f.mu_of_I, 2)});
  });
  table("phi_I_linear", f.phi_linear_data, f.phi_of_I_linear.converged,
        [&](double x) { return v(f.phi_of_I_linear, 0) - v(f.phi_of_I_linear, 1) * x; });
  table("phi_I_cubic", f.phi_cubic_data, f.phi_of_I_cubic.converged, [&](double x) {
    const bool free = f.phi_of_I_cubic.names.size() == 2;
    const double phi_c = free ? v(f.phi_of_I_cubic, 0) : v(f.phi_of_I_linear, 0);
    const double kp = v(f.phi_of_I_cubic, free ? 1 : 0);
    return phi_c / std::pow(kp * x + 1.0, 3);
  });
  table("slip_flat", f.slip_flat_data, f.slip.flat.converged, [&](double x) {
    try {
      return continuum::flat_base_slip_length(x, 1.0, {v(f.slip.flat, 0), v(f.slip.flat, 1), v(f.slip.flat, 2), 0.6});
    } catch (const std::domain_error&) {
      return nan;
    }
  });
  table("slip_roughness", f.slip_rough_data, f.slip.flat.converged && f.slip.roughness.converged, [&](double x) {
    try {
      return continuum::slip_length(x, f.slip_rough_mu_ratio, 1.0, f.slip.parameters());
    } catch (const std::domain_error&) {
      return nan;
    }
  });
  table("beta", f.beta_data, f.beta.converged,
        [&](double x) { return continuum::basal_layer_thickness(x, v(f.beta, 0)); });
  return out;
}

}  // namespace basalt::coupling
