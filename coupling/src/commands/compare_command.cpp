#include "basalt/coupling/compare_command.hpp"

#include <cmath>
#include <iostream>
#include <limits>

#include <fmt/format.h>

#include "basalt/continuum/column.hpp"
#include "basalt/coupling/output.hpp"
#include "basalt/coupling/profile_reader.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/coupling/solve_command.hpp"

namespace basalt::coupling {
namespace fs = std::filesystem;
namespace {
const double nan = std::numeric_limits<double>::quiet_NaN();

double relative(double model, double dem) { return (model - dem) / dem; }

std::string number(double x, const char* f = "{:.3g}") {
  return std::isfinite(x) ? fmt::format(fmt::runtime(f), x) : std::string("-");
}
}  // namespace

double relative_l2(const continuum::Profile& dem, const std::vector<double>& dem_column,
                   const continuum::Profile& model, const std::vector<double>& model_column,
                   double lo, double hi) {
  double num = 0, den = 0;
  int rows = 0;
  for (std::size_t i = 0; i < dem.size(); ++i) {
    const double z = dem.z[i];
    if (z < lo || z > hi || !std::isfinite(dem_column[i])) continue;
    const double m = continuum::interpolate(model.z, model_column, z);
    num += (m - dem_column[i]) * (m - dem_column[i]);
    den += dem_column[i] * dem_column[i];
    ++rows;
  }
  return rows > 0 && den > 0 ? std::sqrt(num / den) : nan;
}

int compare_command(const Case& c, const fs::path& out, const CompareRequest& r) {
  // 1. The DEM reference: a fresh run, or a finished one.
  fs::path dem_dir = out / "dem";
  if (r.reuse) {
    dem_dir = *r.reuse;
    if (!fs::exists(dem_dir / "profile.csv"))
      throw std::runtime_error("--reuse " + dem_dir.string() + ": no profile.csv there");
  } else if (int rc = run_dem_case(c, dem_dir, r.run); rc != 0) {
    std::cerr << "basalt compare: the DEM run did not reach steady state; nothing to compare\n";
    return rc;
  }
  const ProfileTable dem = read_profile_csv(dem_dir / "profile.csv");
  const auto dem_summary_numbers = read_summary_numbers(dem_dir / "summary.json");
  const double dem_wall = get_or_nan(dem_summary_numbers, "wall_time_s");
  const auto dem_summary = continuum::summarize(dem.profile, dem.profile.z.back(), dem.profile.z.front());
  const double dem_h_b = get_or_nan(dem_summary_numbers, "h_b_over_d");
  const double hold_up = get_or_nan(dem_summary_numbers, "hold_up");

  // 2. The continuum models on the same amount of material as the DEM.
  Case cc = c;
  if (std::isfinite(hold_up) && hold_up > 0) {
    cc.continuum.hold_up_given = true;
    cc.continuum.hold_up_over_d = hold_up;
  }
  const CompareRegions regions;
  const double h = dem_summary.h;
  const double z_split = std::isfinite(dem_h_b) ? std::max(dem_h_b, regions.min_basal) : regions.min_basal;
  const double z_top = h - regions.top_exclusion;

  std::vector<ModelErrors> table;
  std::vector<fs::path> csvs{dem_dir / "profile.csv"};
  const continuum::ContinuumScene scene = continuum_scene(cc);
  for (auto model_kind : cc.continuum.models) {
    const std::string model(to_string(model_kind));
    ModelErrors e;
    e.model = model;
    try {
      auto m = solve_model(cc, scene, model);
      write_model_outputs(cc, m, out / model, false);
      csvs.push_back(out / model / "profile.csv");
      const auto& mp = m.result.profile;
      const auto& dp = dem.profile;
      e.status = "ok";
      e.u_bulk = relative_l2(dp, dp.u, mp, mp.u, z_split, z_top);
      e.phi_bulk = relative_l2(dp, dp.phi, mp, mp.phi, z_split, z_top);
      e.T_bulk = relative_l2(dp, dp.T, mp, mp.T, z_split, z_top);
      e.u_basal = relative_l2(dp, dp.u, mp, mp.u, 0.0, z_split - 1e-9);
      e.phi_basal = relative_l2(dp, dp.phi, mp, mp.phi, 0.0, z_split - 1e-9);
      e.T_basal = relative_l2(dp, dp.T, mp, mp.T, 0.0, z_split - 1e-9);
      // u_b at the same point as the DEM's lowest row, u_s at the DEM's uppermost row.
      e.u_b = relative(continuum::interpolate(mp.z, mp.u, dp.z.front()), dem_summary.u_b);
      // T_b: a model that closes its lowest layer on its own (the calibrated column's (R1)) is
      // judged by that layer's temperature, where the DEM's lowest row is that layer.
      const auto layer = m.result.extras.find("T_lowest_layer");
      const bool own_layer = layer != m.result.extras.end() &&
                             std::abs(dp.z.front() - continuum::kLowestLayerCentre) < 1e-6;
      e.T_b = relative(own_layer ? layer->second : continuum::interpolate(mp.z, mp.T, dp.z.front()), dp.T.front());
      e.u_s = relative(continuum::interpolate(mp.z, mp.u, dp.z.back()), dem_summary.u_s);
      e.u_mean = relative(m.result.summary.u_mean, dem_summary.u_mean);
      e.h_b = std::isfinite(dem_h_b) ? relative(m.result.h_b, dem_h_b) : nan;
      e.wall_time_s = m.wall_time_s;
    } catch (const continuum::NoSteadyFlow& ex) {
      e.status = std::string("no steady flow: ") + ex.what();
    } catch (const continuum::ColumnSolveError& ex) {
      e.status = fmt::format("failed: {} (residual {:.3g})", ex.what(), ex.residual_norm());
    }
    table.push_back(e);
  }

  // 3. The error table, CSV and Markdown.
  std::string csv = fmt::format(
      "# case: {}\n# code: basalt {}\n# DEM: {}\n# regions: basal z < {:.3g} d, bulk {:.3g} d "
      "<= z <= {:.3g} d; errors relative to the DEM\n",
      c.name, code_version(), dem_dir.string(), z_split, z_split, z_top);
  csv += "model,status,u_bulk_L2,phi_bulk_L2,T_bulk_L2,u_basal_L2,phi_basal_L2,T_basal_L2,"
         "u_b_rel,T_b_rel,u_s_rel,u_mean_rel,h_b_rel,wall_time_s\n";
  std::string md = fmt::format(
      "# {}: continuum models against the DEM\n\nDEM: `{}` (h = {:.2f} d, u_b = {:.3f}, "
      "u_s = {:.3f}, u_mean = {:.3f}, h_b = {} d, wall time {} s). Basal layer: z < {:.3g} d; "
      "bulk: {:.3g} d to {:.3g} d. L2 columns are relative L2 errors over the DEM rows of the "
      "region; the others are (model - DEM)/DEM.\n\n"
      "| model | u bulk | phi bulk | T bulk | u basal | phi basal | T basal | u_b | T_b | u_s | u_mean "
      "| h_b | wall time (s) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
      c.name, dem_dir.string(), h, dem_summary.u_b, dem_summary.u_s, dem_summary.u_mean,
      number(dem_h_b), number(dem_wall), z_split, z_split, z_top);
  for (const auto& e : table) {
    csv += fmt::format("{},\"{}\",{},{},{},{},{},{},{},{},{},{},{},{}\n", e.model, e.status,
                       number(e.u_bulk, "{:.6g}"), number(e.phi_bulk, "{:.6g}"),
                       number(e.T_bulk, "{:.6g}"), number(e.u_basal, "{:.6g}"),
                       number(e.phi_basal, "{:.6g}"), number(e.T_basal, "{:.6g}"),
                       number(e.u_b, "{:.6g}"), number(e.T_b, "{:.6g}"), number(e.u_s, "{:.6g}"),
                       number(e.u_mean, "{:.6g}"),
                       number(e.h_b, "{:.6g}"), number(e.wall_time_s, "{:.6g}"));
    if (e.status == "ok")
      md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", e.model,
                        number(e.u_bulk), number(e.phi_bulk), number(e.T_bulk), number(e.u_basal),
                        number(e.phi_basal), number(e.T_basal), number(e.u_b, "{:+.3g}"),
                        number(e.T_b, "{:+.3g}"),
                        number(e.u_s, "{:+.3g}"), number(e.u_mean, "{:+.3g}"),
                        number(e.h_b, "{:+.3g}"), number(e.wall_time_s, "{:.2g}"));
    else
      md += fmt::format("| {} | {} ||||||||||||\n", e.model, e.status);
  }
  write_file_atomically(out / "errors.csv", csv);
  write_file_atomically(out / "errors.md", md);
  std::cout << md;
  if (c.output.plot) {
    std::string why;
    if (!plot_profiles(csvs, out / "compare.png", c.name + ": DEM and continuum models", &why))
      std::cerr << "basalt compare: " << why << "\n";
  }
  return 0;
}

}  // namespace basalt::coupling
