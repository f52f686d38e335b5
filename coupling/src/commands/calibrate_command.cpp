#include "basalt/coupling/calibrate_command.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <span>
#include <stdexcept>

#include "basalt/continuum/column.hpp"
#include "basalt/coupling/output.hpp"
#include "basalt/coupling/profile_reader.hpp"
#include "basalt/coupling/scene_mapping.hpp"

namespace basalt::coupling {
namespace {

const std::vector<std::string> kNames = {"A", "wall_slip_factor", "critical_roughness",
                                         "wall_fluidity_rough", "wall_fluidity_slip"};

std::vector<double> to_vector(const continuum::NonlocalClosure& c) {
  return {c.A, c.wall_slip_factor, c.critical_roughness, c.wall_fluidity_rough, c.wall_fluidity_slip};
}
continuum::NonlocalClosure to_closure(std::span<const double> p) {
  return {p[0], p[1], p[2], p[3], p[4]};
}

continuum::ModelResult solve(const TrainingRun& run, const continuum::NonlocalClosure& c) {
  auto params = nonlocal_parameters(run.scene);
  params.closure = c;
  params.wall = continuum::NonlocalWallSource::calibrated;  // the closure (N6) is what is fitted
  return continuum::solve_nonlocal(continuum_scene(run.scene), params);
}

double rel(double model, double dem) { return (model - dem) / dem; }

// The model's velocity averaged over each of the run's DEM bins, over the run's u_s: what the
// fit compares with u/u_s of the DEM.
std::vector<double> scaled_bin_velocities(const TrainingRun& run, const continuum::NonlocalClosure& c) {
  const auto m = solve(run, c);
  std::vector<double> v;
  for (std::size_t b = 0; b < run.u.size(); ++b)
    v.push_back(bin_average(m.profile, run.z_lo[b], run.z_hi[b]) / run.u_s);
  return v;
}

std::string training_list(const std::vector<TrainingRun>& runs) {
  std::string names;
  for (const auto& r : runs) names += fmt::format("{}\"{}\"", names.empty() ? "" : ", ", r.name);
  return names;
}

void write_parameter_file(const std::filesystem::path& path, const std::string& text) {
  if (!path.parent_path().empty()) std::filesystem::create_directories(path.parent_path());
  write_file_atomically(path, text);
}

double rms(const FitResult& f) { return std::sqrt(f.chi2 / static_cast<double>(f.n_points)); }

// The first lines of every parameter file: what made it, where it is documented, the command.
std::string file_header(const std::string& what, const std::string& model, const std::string& doc,
                        const std::string& command) {
  return fmt::format("# {}, calibrated by `basalt calibrate --model {}`\n# ({}).\n# command: {}\n", what, model, doc,
                     command);
}

// One run's errors as the validation tables give them.
std::string error_line(const TrainingRun& run, const continuum::ModelResult& m) {
  const auto layer = m.extras.find("T_lowest_layer");
  const std::string T_b = layer == m.extras.end() || !std::isfinite(run.lowest_T)
                              ? std::string()
                              : fmt::format(", T_b = {:+.4f}", rel(layer->second, run.lowest_T));
  return fmt::format("{{ u_s = {:+.4f}, u_mean = {:+.4f}, u_b = {:+.4f}, u_b_over_u_s = {:+.4f}{} }}",
                     rel(m.summary.u_s, run.u_s), rel(m.summary.u_mean, run.u_mean),
                     rel(m.summary.u_b, run.u_b), (m.summary.u_b - run.u_b) / run.u_s, T_b);
}

}  // namespace

TrainingRun load_training_run(const std::filesystem::path& dir) {
  TrainingRun r;
  r.name = dir.filename().string();
  if (r.name.empty()) r.name = dir.parent_path().filename().string();
  const auto case_file = dir / "case.toml";
  const auto dem = dir / "dem";
  for (const auto& f : {case_file, dem / "profile.csv", dem / "summary.json"})
    if (!std::filesystem::is_regular_file(f))
      throw std::runtime_error(fmt::format("training run {}: {} is missing (a run directory holds "
                                           "case.toml and dem/profile.csv, dem/summary.json)",
                                           dir.string(), f.string()));
  r.scene = load_case(case_file.string());
  const auto numbers = read_summary_numbers(dem / "summary.json");
  const double hold_up = get_or_nan(numbers, "hold_up");
  r.u_s = get_or_nan(numbers, "u_s");
  r.u_mean = get_or_nan(numbers, "u_mean");
  r.u_b = get_or_nan(numbers, "u_b");
  for (auto [key, v] : {std::pair{"hold_up", hold_up}, {"u_s", r.u_s}, {"u_mean", r.u_mean}, {"u_b", r.u_b}})
    if (!(std::isfinite(v) && v > 0))
      throw std::runtime_error(fmt::format("training run {}: {} needs a positive '{}', found {}",
                                           dir.string(), (dem / "summary.json").string(), key, v));
  r.scene.continuum.hold_up_given = true;
  r.scene.continuum.hold_up_over_d = hold_up;
  const auto table = read_profile_csv(dem / "profile.csv");
  const double w = r.scene.output.bin_over_d;
  const auto& p = table.profile;
  // Every bin but the top one, which the free surface cuts (its mean velocity is not that of a
  // full bin of the continuum's profile).
  for (std::size_t i = 0; i + 1 < p.size(); ++i) {
    if (!std::isfinite(p.u[i])) continue;
    r.z_lo.push_back(std::max(0.0, p.z[i] - 0.5 * w));
    r.z_hi.push_back(p.z[i] + 0.5 * w);
    r.u.push_back(p.u[i]);
  }
  if (r.u.size() < 3)
    throw std::runtime_error(fmt::format("training run {}: fewer than 3 velocity bins below the top one",
                                         dir.string()));
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.T[i] > 0.0) {  // false for NaN
      r.T_z.push_back(p.z[i]);
      r.T.push_back(p.T[i]);
    }
  if (!p.z.empty() && std::isfinite(p.u[0]) && std::isfinite(p.gammadot[0]))
    r.surface_velocity = p.u[0] - p.gammadot[0] * p.z[0];
  if (std::abs(p.z[0] - continuum::kLowestLayerCentre) < 1e-6 && p.u[0] > 0.0 && p.T[0] > 0.0) {
    r.lowest_u = p.u[0];
    r.lowest_T = p.T[0];
    if (table.has_errors) {
      if (std::isfinite(table.errors.u[0])) r.lowest_u_err = table.errors.u[0];
      if (std::isfinite(table.errors.T[0])) r.lowest_T_err = table.errors.T[0];
    }
  }
  if (p.size() >= 2) {
    const auto k = continuum::KineticConstants::from(kinetic_parameters(r.scene));  // no base built
    double allowed = 0.0, measured = 0.0, mass = 0.0;
    bool ok = true;
    for (std::size_t i = 0; i < 2; ++i) {
      const double P = p.P[i], T = p.T[i], tau = p.tau[i], g = p.gammadot[i];
      if (!(P > 0 && T > 0 && tau > 0 && g > 0 && p.phi[i] > 0)) { ok = false; break; }
      const double zeta = continuum::column::solve_phi(P / T, k);  // f1(phi) = P/T, phi in logit
      const double phi = k.phi_c / (1.0 + std::exp(-zeta));
      allowed += tau / (continuum::transport_coefficients(phi, k).f2 * std::sqrt(T));
      measured += g;
      mass += p.phi[i] * w;
    }
    if (ok) {
      r.wall_layer_shear_ratio = allowed / measured;
      r.wall_layer_mass = mass;
    }
  }
  double mass = 0.0, moment = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.phi[i] > 0.0) {  // false for NaN
      mass += p.phi[i] * w;
      moment += p.phi[i] * w * p.z[i];
    }
  if (mass > 0.0) r.h_mass = 2.0 * moment / mass;
  const double h = get_or_nan(numbers, "h_over_d");
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!(p.z[i] >= 4.0 && p.z[i] <= h - 4.0)) continue;  // false for a NaN h: no bulk rows
    const double phi = p.phi[i], P = p.P[i], T = p.T[i], tau = p.tau[i], g = p.gammadot[i];
    if (!(phi > 0 && P > 0 && T > 0 && tau > 0 && g > 0)) continue;
    r.bulk_phi.push_back(phi);
    r.bulk_P_over_T.push_back(P / T);
    r.bulk_viscosity.push_back(tau / (std::sqrt(T) * g));
  }
  return r;
}

double bin_average(const continuum::Profile& p, double z_lo, double z_hi) {
  const double top = p.z.back();
  const double b = std::min(z_hi, top), a = std::max(z_lo, p.z.front());
  if (!(b > a)) return continuum::interpolate(p.z, p.u, top);
  // Exact integral of the piecewise-linear profile: the end points plus the mesh nodes inside.
  double sum = 0.0, z_prev = a, u_prev = continuum::interpolate(p.z, p.u, a);
  auto it = std::upper_bound(p.z.begin(), p.z.end(), a);
  for (; it != p.z.end() && *it < b; ++it) {
    const double u = p.u[static_cast<std::size_t>(it - p.z.begin())];
    sum += 0.5 * (*it - z_prev) * (u + u_prev);
    z_prev = *it;
    u_prev = u;
  }
  sum += 0.5 * (b - z_prev) * (continuum::interpolate(p.z, p.u, b) + u_prev);
  return sum / (b - a);
}

NonlocalCalibration calibrate_nonlocal(const std::vector<TrainingRun>& runs,
                                       const continuum::NonlocalClosure& start) {
  if (runs.empty()) throw std::invalid_argument("calibrate: no training runs");
  std::vector<double> y;
  std::vector<std::pair<std::size_t, std::size_t>> where;  // (run, bin) of each data point
  for (std::size_t r = 0; r < runs.size(); ++r)
    for (std::size_t b = 0; b < runs[r].u.size(); ++b) {
      y.push_back(runs[r].u[b] / runs[r].u_s);
      where.emplace_back(r, b);
    }
  // The model of all runs is solved once per parameter vector and reused for its data points.
  std::vector<double> cached_p;
  std::vector<std::vector<double>> cached(runs.size());
  auto model = [&](std::span<const double> p, std::size_t i) {
    if (cached_p.size() != p.size() || !std::equal(p.begin(), p.end(), cached_p.begin())) {
      cached_p.assign(p.begin(), p.end());
      const auto closure = to_closure(p);
      for (auto& v : cached) v.clear();
      for (std::size_t r = 0; r < runs.size(); ++r)
        cached[r] = scaled_bin_velocities(runs[r], closure);  // may throw: least_squares rejects the step
    }
    const auto [r, b] = where[i];
    if (cached[r].size() != runs[r].u.size()) throw std::domain_error("no model profile");
    return cached[r][b];
  };
  using B = ParameterBound;
  const std::vector<B> bounds = {{B::above, 0.0}, {B::above, 0.0}, {B::above, 0.0}, {B::above, 0.0}, {}};
  NonlocalCalibration c;
  c.fit = least_squares("nonlocal closure", kNames, to_vector(start), model, y, {}, bounds);
  c.fit.require_converged();
  c.closure = to_closure(c.fit.values);
  for (const auto& run : runs) {
    const auto v = scaled_bin_velocities(run, c.closure);
    double s2 = 0.0;
    for (std::size_t b = 0; b < run.u.size(); ++b) s2 += std::pow(v[b] - run.u[b] / run.u_s, 2);
    c.case_rms.push_back(std::sqrt(s2 / static_cast<double>(run.u.size())));
  }
  return c;
}

KineticCalibration calibrate_kinetic(const std::vector<TrainingRun>& runs) {
  std::vector<double> y;
  struct Row { std::size_t run; double phi; bool viscosity; };
  std::vector<Row> rows;
  double phi_max = 0.0;
  for (std::size_t r = 0; r < runs.size(); ++r)
    for (std::size_t i = 0; i < runs[r].bulk_phi.size(); ++i) {
      const double phi = runs[r].bulk_phi[i];
      phi_max = std::max(phi_max, phi);
      y.push_back(std::log(runs[r].bulk_P_over_T[i]));
      rows.push_back({r, phi, false});
      y.push_back(std::log(runs[r].bulk_viscosity[i]));
      rows.push_back({r, phi, true});
    }
  if (rows.size() < 4) throw FitError("calibrate --model kinetic: fewer than 2 bulk rows in the training runs");
  std::vector<continuum::KineticParameters> kinetic;
  for (const auto& run : runs) kinetic.push_back(continuum_scene(run.scene).kinetic);
  auto model = [&](std::span<const double> p, std::size_t i) {
    auto k = kinetic[rows[i].run];
    k.phi_c = p[0];
    const auto tc = continuum::transport_coefficients(rows[i].phi, continuum::KineticConstants::from(k));
    return std::log(rows[i].viscosity ? tc.f2 : tc.f1);
  };
  KineticCalibration c;
  // phi_c above every bulk row's phi (f1 diverges at phi_c); start 0.01 above the densest.
  c.fit = least_squares("kinetic phi_c", {"phi_c"}, {phi_max + 0.01}, model, y, {},
                        {{ParameterBound::above, phi_max}});
  c.fit.require_converged();
  c.case_f1_bias.assign(runs.size(), 0.0);
  c.case_f2_bias.assign(runs.size(), 0.0);
  std::vector<double> n(runs.size(), 0.0);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    auto& bias = rows[i].viscosity ? c.case_f2_bias : c.case_f1_bias;
    bias[rows[i].run] += y[i] - model(c.fit.values, i);
    if (!rows[i].viscosity) n[rows[i].run] += 1.0;
  }
  for (std::size_t r = 0; r < runs.size(); ++r) {
    c.case_f1_bias[r] /= std::max(n[r], 1.0);
    c.case_f2_bias[r] /= std::max(n[r], 1.0);
  }
  return c;
}

namespace {
int write_kinetic(const CalibrateRequest& req, const std::vector<TrainingRun>& runs) {
  const auto cal = calibrate_kinetic(runs);
  const auto& f = cal.fit;
  std::string out;
  out += file_header("phi_c of the kinetic-theory closures", "kinetic",
                     "docs/column-equations.md, \"Calibrated bulk\"", req.command);
  out += "# Fitted: ln(P/T) = ln f1(phi) and ln(tau/(sqrt(T) gammadot)) = ln f2(phi) on the bulk rows\n";
  out += "# (4 d above the base to 4 d below h) of the training runs. Its value is the default of\n";
  out += "# continuum.kinetic_phi_c (continuum::kCalibratedKineticPhiC).\n\n[kinetic]\n";
  out += fmt::format("phi_c = {:.6g}\n\n", f.values[0]);
  out += "# standard error sqrt(C), C = (J^T J)^-1 chi^2/(n - p): the scatter of the rows, not their bias\n";
  out += fmt::format("[errors]\nphi_c = {:.2g}\n\n", f.errors[0]);
  out += fmt::format("[fit]\npoints = {}\nrms_log = {:.4g}\niterations = {}\ntraining = [{}]\n\n", f.n_points,
                     rms(f), f.iterations, training_list(runs));
  out += "# each run's mean log residual, ln(DEM) - ln(closure), of P/T (f1) and of the viscosity (f2)\n[training]\n";
  for (std::size_t r = 0; r < runs.size(); ++r)
    out += fmt::format("\"{}\" = {{ rows = {}, f1 = {:+.4f}, f2 = {:+.4f} }}\n", runs[r].name,
                       runs[r].bulk_phi.size(), cal.case_f1_bias[r], cal.case_f2_bias[r]);
  write_parameter_file(req.out, out);
  std::cout << fmt::format("calibrated on {} runs ({} points), rms {:.4f} in ln -> {}\n  phi_c {:.6g} +- {:.2g}\n",
                           runs.size(), f.n_points, rms(f), req.out.string(), f.values[0], f.errors[0]);
  return 0;
}

// "correlation -0.97, " of a two-parameter fit; empty for one parameter.
std::string correlation_of(const FitResult& f) {
  if (f.values.size() != 2) return "";
  return fmt::format("correlation {:+.3f}, ", f.covariance[1] / std::sqrt(f.covariance[0] * f.covariance[3]));
}

int write_pouliquen(const CalibrateRequest& req, const std::vector<TrainingRun>& runs) {
  std::vector<HstopPoint> hstop;
  for (const auto& d : req.hstop_runs) hstop.push_back(load_hstop_point(d));
  const auto cal = calibrate_pouliquen(runs, hstop);
  const continuum::HstopParameters paper{};
  std::string out;
  out += file_header("The basal friction of steady uniform DEM flows", "pouliquen",
                     "docs/shallow-closures.md, \"Closures measured from the DEM\"", req.command);
  out += "# Each run is one point of the basal friction: mu_b = tan(theta) at its depth h = 2 z_com and\n";
  out += "# Fr = u_mean/sqrt(h cos theta). Per roughness the Pouliquen-Forterre dynamic branch\n";
  out += "# mu = tan th1 + (tan th2 - tan th1)/(beta h/(A Fr) + 1) is fitted in mu, theta1 and beta free,\n";
  out += fmt::format("# A = {} and theta2 = {} deg the paper's h_stop fit. Each [[stretch]] can be pasted into a\n",
                     paper.A, paper.theta2_deg);
  out += "# `basalt shallow` case's [[base.stretches]] (with law = \"pouliquen\"; theta3 = theta1, no hysteresis).\n";
  if (!hstop.empty())
    out += "# On a roughness with h_stop runs (`basalt hstop`) the static branch tan theta_stop = tan th1 +\n"
           "# (tan th2 - tan th1)/(h_stop/A + 1) is fitted to them first, theta1 and A free, and beta alone to the runs.\n";
  out += "# Errors: standard errors sqrt(diag C), C = (J^T J)^-1 chi^2/(n - p).\n\n";
  for (const auto& b : cal.bases) {
    const auto& law = b.law;
    out += fmt::format("[[stretch]]\nR_a = {:.6g}\ntheta1_deg = {:.6g}\ntheta3_deg = {:.6g}\nbeta = {:.6g}\n", b.R_a,
                       law.hstop.theta1_deg, law.theta3_deg, law.beta);
    if (!b.hstop.empty()) {
      out += fmt::format("A = {:.6g}\ntheta2_deg = {:.6g}\n", law.hstop.A, law.hstop.theta2_deg);
      const auto& s = b.static_fit;
      out += fmt::format("# static branch from {} h_stop runs: theta1_deg +- {:.2g}, A +- {:.2g}, {}rms of mu {:.3g}\n",
                         b.hstop.size(), s.error("theta1_deg"), s.error("A"), correlation_of(s),
                         rms(s));
      out += "# h_stop run: theta_stop (deg), h_stop = 2 z_com (d), the fitted law's theta_stop at h_stop minus the DEM's (deg)\n";
      for (std::size_t k = 0; k < b.hstop.size(); ++k) {
        const auto& h = hstop[b.hstop[k]];
        out += fmt::format("#   {}: {:.4g}, {:.4g}, {:+.3f}\n", h.name, h.theta_stop_deg, h.h_stop,
                           b.hstop_residual_deg[k]);
      }
      out += fmt::format("# dynamic branch: beta +- {:.2g}, rms of mu {:.3g}\n", b.fit.error("beta"),
                         rms(b.fit));
    } else {
      out += fmt::format("# theta1_deg +- {:.2g}, beta +- {:.2g}, {}rms of mu {:.3g}\n", b.fit.error("theta1_deg"),
                         b.fit.error("beta"), correlation_of(b.fit),
                         rms(b.fit));
    }
    out += "# run: theta (deg), h = 2 z_com (d), u_mean, Fr, the fitted law's slope at (h, Fr) minus theta (deg)\n";
    for (std::size_t k = 0; k < b.runs.size(); ++k) {
      const auto& run = runs[b.runs[k]];
      out += fmt::format("#   {}: {:.4g}, {:.4g}, {:.4g}, {:.4g}, {:+.3f}\n", run.name, run.scene.flow.theta_deg,
                         run.h_mass, run.u_mean, b.froude[k], b.theta_residual_deg[k]);
    }
    out += "\n";
  }
  out += fmt::format("[fit]\nA = {}\ntheta2_deg = {}\ntraining = [{}]\n", paper.A, paper.theta2_deg,
                     training_list(runs));
  if (!hstop.empty()) {
    std::string names;
    for (const auto& h : hstop) names += fmt::format("{}\"{}\"", names.empty() ? "" : ", ", h.name);
    out += fmt::format("hstop = [{}]\n", names);
  }
  write_parameter_file(req.out, out);
  std::cout << fmt::format("measured the basal friction of {} runs{} on {} roughness(es) -> {}\n", runs.size(),
                           hstop.empty() ? "" : fmt::format(" and {} h_stop runs", hstop.size()), cal.bases.size(),
                           req.out.string());
  for (const auto& b : cal.bases)
    std::cout << fmt::format("  R_a {:.4f}: theta1 {:.3f} deg, A {:.4g}, beta {:.4f} +- {:.2g} ({} runs, {} h_stop)\n",
                             b.R_a, b.law.hstop.theta1_deg, b.law.hstop.A, b.law.beta, b.fit.error("beta"),
                             b.runs.size(), b.hstop.size());
  return 0;
}

int write_column_wall(const CalibrateRequest& req, const std::vector<TrainingRun>& runs) {
  auto cal = calibrate_column_wall(runs);
  std::vector<TrainingRun> softness_runs;
  for (const auto& d : req.softness_runs) softness_runs.push_back(load_training_run(d));
  const auto softness = calibrate_wall_softness(runs, softness_runs, cal);
  const auto& t = cal.table;
  std::string out;
  out += file_header("The column's wall state", "column_wall",
                     "docs/column-calibrated-wall.md, \"The calibrated wall\"", req.command);
  out += "# One node per training run: the wall dilation phi* - phi_w whose column matches the DEM's T\n";
  out += fmt::format("# (in ln) over the bins centred in [{}, {}] d, then the slip factor that puts the column's\n",
                     kWallWindowLow, kWallWindowHigh);
  out += "# velocity on the DEM's bins from there up. The [column_wall] values are the defaults of\n";
  out += "# base_condition = \"calibrated_wall\" (continuum::calibrated_wall_table()). The wall layer (W3) is\n";
  out += fmt::format("# measured first, on the runs whose base slips (DEM surface velocity u_b - 0.5 d gammadot_b >=\n"
                     "# {} u_s, the paper's regime test), from their two lowest bins.\n\n",
                     kNoSlipSurfaceVelocity);
  out += "[column_wall]\n";
  out += fmt::format("R_a = {}\ndilation = {}\nslip_factor = {}\nwall_layer_viscosity = {:.6g}\nwall_layer_mass = {:.6g}\n",
                     toml_number_array(t.R_a), toml_number_array(t.dilation), toml_number_array(t.slip_factor),
                     t.wall_layer_viscosity, t.wall_layer_mass);
  out += "# (R1) the lowest layer: tan(theta) = C u_b/sqrt(T_b) on each node's lowest bin (0.5 d)\n";
  out += fmt::format("base_slip_coefficient = {}\n", toml_number_array(t.base_slip_coefficient));
  out += fmt::format("# (R2) the lowest layer: T_b = r T(column, {} d) on each node's lowest bin (0.5 d)\n",
                     continuum::kInteriorReferenceHeight);
  out += fmt::format("lowest_layer_temperature_ratio = {}\n", toml_number_array(t.lowest_layer_temperature_ratio));
  out += fmt::format("# (W4) the share of the layer's extra shear work dissipated in place: 1 where the DEM's\n"
                     "# surface velocity is below {} u_s (the base holds its lowest grains)\n",
                     kNoSlipSurfaceVelocity);
  out += fmt::format("layer_work_dissipated = {}\n\n", toml_number_array(t.layer_work_dissipated));
  if (!softness.empty()) {
    out += "# the dilation's dependence on the grains' softness kappa = (P_w/E*)^(2/3) at the wall (P_w = cos(theta) M):\n";
    out += "# per softness run, the dilation at which the column (the node's slip factor, the wall layer) carries\n";
    out += "# its DEM u_mean, against the same for the node's run; reference_softness: the node runs' mean kappa\n";
    out += fmt::format("[softness]\nR_a = {}\ndilation_per_softness = {}\nreference_softness = {:.6g}\n",
                       toml_number_array(t.softness_R_a), toml_number_array(t.dilation_per_softness),
                       t.reference_softness);
    for (std::size_t k = 0; k < softness.size(); ++k) {
      const auto& m = softness[k];
      out += fmt::format("\"{}\" = {{ against = \"{}\", softness = {:.6g}, node_softness = {:.6g}, dilation = {:.6g}, "
                         "node_dilation = {:.6g} }}\n",
                         softness_runs[k].name, runs[cal.run_of_node[m.node]].name, m.softness, m.node_softness,
                         m.dilation, m.node_dilation);
    }
    out += "\n";
  }
  out += "# each run's two lowest bins: the shear kinetic theory allows at their P, T and tau over the DEM's,\n";
  out += "# and their mass (d); `measures` marks the runs that set the wall layer (their mean)\n[wall_layer]\n";
  out += fmt::format("viscosity_sd = {:.3g}\n", cal.wall_layer_viscosity_sd);
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const bool used = std::find(cal.layer_runs.begin(), cal.layer_runs.end(), r) != cal.layer_runs.end();
    out += fmt::format("\"{}\" = {{ shear_ratio = {:.4f}, mass = {:.4f}, measures = {} }}\n", runs[r].name,
                       runs[r].wall_layer_shear_ratio, runs[r].wall_layer_mass, used ? "true" : "false");
  }
  out += "\n";
  out += fmt::format("[fit]\nwindow = [{}, {}]\ncorrelation_length_floor = true\ntraining = [{}]\n", kWallWindowLow,
                     kWallWindowHigh, training_list(runs));
  out += softness_runs.empty() ? "\n" : fmt::format("softness = [{}]\n\n", training_list(softness_runs));
  out += "# each node's run, the rms of ln(T_column/T_DEM) over the window at its dilation, and the slip factor\n"
         "# it asked for (negative: the interior alone is faster than the DEM; the node then does not slip)\n[nodes]\n";
  for (std::size_t i = 0; i < t.R_a.size(); ++i)
    out += fmt::format("\"{}\" = {{ R_a = {:.6g}, T_rms_log = {:.4f}, slip_needed = {:.4g}, "
                       "base_slip_coefficient_err = {:.3g}, lowest_layer_temperature_ratio_err = {:.3g} }}\n",
                       runs[cal.run_of_node[i]].name, t.R_a[i], cal.T_rms[i], cal.slip_needed[i],
                       cal.base_slip_coefficient_err[i], cal.lowest_layer_temperature_ratio_err[i]);
  out += "\n# (model - DEM)/DEM of each training run with the table; u_b_over_u_s is (model - DEM)/u_s\n[training]\n";
  for (std::size_t i = 0; i < t.R_a.size(); ++i) {
    const auto& run = runs[cal.run_of_node[i]];
    out += fmt::format("\"{}\" = {}\n", run.name, error_line(run, solve_calibrated_wall(run, t)));
  }
  if (req.leave_one_out) {
    out += "\n# each run predicted by the table without its node (interpolated between its neighbours,\n";
    out += "# held constant beyond the ends)\n[leave_one_out]\n";
    for (std::size_t i = 0; i < t.R_a.size(); ++i) {
      continuum::CalibratedWallTable others = t;  // the same wall layer, the other nodes
      others.R_a.clear();
      others.dilation.clear();
      others.slip_factor.clear();
      others.base_slip_coefficient.clear();
      others.layer_work_dissipated.clear();
      others.lowest_layer_temperature_ratio.clear();
      for (std::size_t k = 0; k < t.R_a.size(); ++k)
        if (k != i) {
          others.R_a.push_back(t.R_a[k]);
          others.dilation.push_back(t.dilation[k]);
          others.slip_factor.push_back(t.slip_factor[k]);
          others.base_slip_coefficient.push_back(t.base_slip_coefficient[k]);
          others.layer_work_dissipated.push_back(t.layer_work_dissipated[k]);
          others.lowest_layer_temperature_ratio.push_back(t.lowest_layer_temperature_ratio[k]);
        }
      const auto& run = runs[cal.run_of_node[i]];
      std::string line;
      try {
        line = error_line(run, solve_calibrated_wall(run, others));
      } catch (const std::exception& e) {
        line = fmt::format("\"no solution: {}\"", e.what());
      }
      out += fmt::format("\"{}\" = {}\n", run.name, line);
    }
  }
  write_parameter_file(req.out, out);
  std::cout << fmt::format("measured the wall of {} runs -> {}\n  wall layer: viscosity factor {:.4f} +- {:.3f} "
                           "over {:.3f} d of mass ({} slipping runs)\n",
                           runs.size(), req.out.string(), t.wall_layer_viscosity, cal.wall_layer_viscosity_sd,
                           t.wall_layer_mass, cal.layer_runs.size());
  for (std::size_t i = 0; i < t.R_a.size(); ++i)
    std::cout << fmt::format("  {:16s} R_a {:.4f}  dilation {:.5f}  slip_factor {:.5f}  T rms {:.3f} in ln\n",
                             runs[cal.run_of_node[i]].name, t.R_a[i], t.dilation[i], t.slip_factor[i], cal.T_rms[i]);
  for (std::size_t k = 0; k < softness.size(); ++k)
    std::cout << fmt::format("  softness: {} (kappa {:.4g}) against {} ({:.4g}): dilation {:.5f} / {:.5f}, "
                             "d dilation / d kappa = {:.4g}\n",
                             softness_runs[k].name, softness[k].softness, runs[cal.run_of_node[softness[k].node]].name,
                             softness[k].node_softness, softness[k].dilation, softness[k].node_dilation,
                             (softness[k].dilation - softness[k].node_dilation) /
                                 (softness[k].softness - softness[k].node_softness));
  return 0;
}
}  // namespace

int write_development(const CalibrateRequest& req) {
  if (req.friction_files.empty())
    throw std::runtime_error("calibrate --model development: --friction names no file (the `--model pouliquen` files "
                             "with the laws of both bases)");
  std::vector<FrictionStretch> laws;
  for (const auto& f : req.friction_files) {
    const auto more = load_pouliquen_file(f);
    laws.insert(laws.end(), more.begin(), more.end());
  }
  std::string out;
  out += file_header("How long a layer takes to adapt to a new base", "development",
                     "docs/shallow-closures.md, \"Basal-layer development\"", req.command);
  out += "# Each run is a periodic DEM layer started from another base's steady layer. Its u(t) (mass flux)\n"
         "# is fitted by the uniform depth-averaged layer du/dt = sin th - cos th [w mu_from + (1 - w) mu_to],\n"
         "# w = e^(-(t - t0)/tau), with the DEM's own depth h(t) = 2 z_com and the two bases' laws of the\n"
         "# --friction files, in u(t0) and tau (sqrt(d/g)); t0 = t_flow_start + " +
         fmt::format("{:g} s, the window ends where the layer has made {:.0f} %\n", kDevelopmentSkip, 100 * kDevelopmentEnd) +
         "# of its change to the steady u_mean. `development_time` goes into the [[base.stretches]] of a\n"
         "# `basalt shallow` case with the run's R_a. The rms at other tau and the sensitivity lines give the\n"
         "# spread that tau and the choice of window make.\n";
  std::vector<std::string> names;
  for (const auto& dir : req.runs) {
    const DevelopmentRun run = load_development_run(dir);
    const auto& from = stretch_at(laws, run.from_R_a, "the base " + run.name + " started from");
    const auto& to = stretch_at(laws, run.R_a, "the base of " + run.name);
    const DevelopmentFit f = fit_development(run, from.law, to.law);
    const double tau = f.development_time;
    const double tau_late = fit_development(run, from.law, to.law, 2 * kDevelopmentSkip).development_time;
    const double tau_short = fit_development(run, from.law, to.law, kDevelopmentSkip, 0.9).development_time;
    names.push_back(run.name);
    out += fmt::format("\n[[development]]\nrun = \"{}\"\nR_a = {:.6g}\nfrom_R_a = {:.6g}\ndevelopment_time = {:.4g}\n"
                       "development_time_s = {:.4g}\n",
                       run.name, run.R_a, run.from_R_a, tau, tau * run.time_unit_s);
    out += fmt::format("# friction laws: the [[stretch]] of R_a {:.4g} (old base) and {:.4g} (new base)\n", from.R_a, to.R_a);
    out += fmt::format("# started from {} (R_a {:.3g}); theta {:g} deg; window t = {:.1f} .. {:.1f} sqrt(d/g) ({:d} samples), "
                       "u {:.3g} -> {:.3g} (steady {:.3g})\n",
                       run.from_run, run.from_R_a, run.theta_deg, run.t[f.first], run.t[f.last], f.last - f.first + 1,
                       run.u[f.first], run.u[f.last], run.u_final);
    std::string profile;
    for (const auto& [t, r] : f.profile) profile += fmt::format(", {:g}: {:.3g}", t, r);
    out += fmt::format("# rms of u (sqrt(g d)) against tau: 0: {:.3g}{} (least: {:.3g} at tau = {:.3g})\n", f.rms_instant,
                       profile, f.rms, tau);
    out += fmt::format("# sensitivity: skip {:g} s: tau {:.3g}; window to 90 % of the change: tau {:.3g}\n",
                       2 * kDevelopmentSkip, tau_late, tau_short);
    out += fmt::format("# friction over the first {:g} s (h {:.3g}, Fr {:.3g}): DEM {:.4f}; law of the base it left {:.4f}, "
                       "of its own base {:.4f}\n",
                       kDevelopmentStartSpan, f.h_start, f.froude_start, f.mu_dem_start, f.mu_from_start, f.mu_to_start);
    std::cout << fmt::format("{}: development_time {:.3g} sqrt(d/g) ({:.3g} s), rms {:.3g} (tau = 0: {:.3g}); "
                             "skip {:g} s: {:.3g}, to 90 %: {:.3g}; starting friction DEM {:.4f}, old law {:.4f}, new law {:.4f}\n",
                             run.name, tau, tau * run.time_unit_s, f.rms, f.rms_instant, 2 * kDevelopmentSkip, tau_late,
                             tau_short, f.mu_dem_start, f.mu_from_start, f.mu_to_start);
  }
  std::string list;
  for (const auto& n : names) list += fmt::format("{}\"{}\"", list.empty() ? "" : ", ", n);
  out += fmt::format("\n[fit]\ntraining = [{}]\n", list);
  write_parameter_file(req.out, out);
  std::cout << "-> " << req.out.string() << "\n";
  return 0;
}

int calibrate_command(const CalibrateRequest& req) {
  if (req.model == CalibratedModel::development) return write_development(req);
  std::vector<TrainingRun> runs;
  for (const auto& d : req.runs) runs.push_back(load_training_run(d));
  if (req.model == CalibratedModel::kinetic) return write_kinetic(req, runs);
  if (req.model == CalibratedModel::column_wall) return write_column_wall(req, runs);
  if (req.model == CalibratedModel::pouliquen) return write_pouliquen(req, runs);
  const auto cal = calibrate_nonlocal(runs);
  const auto& f = cal.fit;

  std::string out;
  out += "# The nonlocal model's closure, calibrated by `basalt calibrate` (docs/nonlocal_model.md).\n";
  out += fmt::format("# command: {}\n", req.command);
  out += "# The [nonlocal] table can be pasted into a case as [continuum.nonlocal]; its values are\n";
  out += "# the model's defaults (continuum::NonlocalClosure).\n\n[nonlocal]\n";
  for (std::size_t j = 0; j < kNames.size(); ++j) out += fmt::format("{} = {:.6g}\n", kNames[j], f.values[j]);
  out += "\n# standard errors sqrt(diag C), C = (J^T J)^-1 chi^2/(n - p), residuals in units of each run's u_s\n";
  out += "[errors]\n";
  for (std::size_t j = 0; j < kNames.size(); ++j) out += fmt::format("{} = {:.3g}\n", kNames[j], f.errors[j]);
  out += "\n[correlation]\n";
  const std::size_t p = kNames.size();
  for (std::size_t a = 0; a < p; ++a) {
    std::string row;
    for (std::size_t b = 0; b < p; ++b)
      row += fmt::format("{}{:+.3f}", b ? ", " : "",
                         f.covariance[a * p + b] / std::sqrt(f.covariance[a * p + a] * f.covariance[b * p + b]));
    out += fmt::format("{} = [{}]\n", kNames[a], row);
  }
  out += fmt::format("\n[fit]\npoints = {}\nchi2 = {:.6g}\nrms = {:.4g}\niterations = {}\ntraining = [{}]\n",
                     f.n_points, f.chi2, rms(f), f.iterations, training_list(runs));
  out += "\n# (model - DEM)/DEM of each training run with the fitted closure; u_b_over_u_s is (model - DEM)/u_s\n[training]\n";
  for (std::size_t r = 0; r < runs.size(); ++r)
    out += fmt::format("\"{}\" = {}  # profile rms {:.4f} u_s\n", runs[r].name,
                       error_line(runs[r], solve(runs[r], cal.closure)), cal.case_rms[r]);
  if (req.leave_one_out) {
    out += "\n# each run predicted by the closure fitted to the others\n[leave_one_out]\n";
    for (std::size_t r = 0; r < runs.size(); ++r) {
      std::vector<TrainingRun> others;
      for (std::size_t k = 0; k < runs.size(); ++k)
        if (k != r) others.push_back(runs[k]);
      const auto loo = calibrate_nonlocal(others, cal.closure);
      std::string vals;
      for (std::size_t j = 0; j < p; ++j) vals += fmt::format("{}{} = {:.4g}", j ? ", " : "", kNames[j], loo.fit.values[j]);
      out += fmt::format("\"{}\" = {}  # closure without it: {}\n", runs[r].name,
                         error_line(runs[r], solve(runs[r], loo.closure)), vals);
    }
  }
  write_parameter_file(req.out, out);
  std::cout << fmt::format("calibrated on {} runs ({} points), rms {:.4f} u_s -> {}\n", runs.size(),
                           f.n_points, rms(f), req.out.string());
  for (std::size_t j = 0; j < p; ++j)
    std::cout << fmt::format("  {:20s} {:.6g} +- {:.2g}\n", kNames[j], f.values[j], f.errors[j]);
  return 0;
}

}  // namespace basalt::coupling
