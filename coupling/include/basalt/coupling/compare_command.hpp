// `basalt compare`: the DEM and every continuum model on one case, side by side, with an error
// table (CSV and Markdown) and one figure of all profiles.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "basalt/continuum/profile.hpp"
#include "basalt/coupling/case.hpp"
#include "basalt/coupling/run_command.hpp"

namespace basalt::coupling {

// Where the errors are measured (docs/validation.md): basal layer = DEM rows with
// z < z_split, bulk = z_split <= z <= h - top_exclusion, with z_split = max(h_b of the DEM,
// min_basal) (h_b from the u_Bag2 fit; min_basal when the fit gave none).
struct CompareRegions {
  double min_basal = 3.0;      // d
  double top_exclusion = 3.0;  // d: the saltating top is neither bulk nor basal
};

struct ModelErrors {
  std::string model;
  std::string status;          // "ok", "no steady flow: ...", "failed: ..."
  double u_bulk = 0, phi_bulk = 0, T_bulk = 0;     // relative L2 errors over the bulk rows
  double u_basal = 0, phi_basal = 0, T_basal = 0;  // and over the basal rows
  double u_b = 0, u_s = 0, u_mean = 0, h_b = 0;    // relative errors (model - DEM)/DEM
  double wall_time_s = 0;
};

// Relative L2 distance sqrt(sum (m - d)^2 / sum d^2) of a model profile, interpolated at the
// DEM rows, over the rows with lo <= z <= hi. NaN when no row falls in the range.
double relative_l2(const continuum::Profile& dem, const std::vector<double>& dem_column,
                   const continuum::Profile& model, const std::vector<double>& model_column,
                   double lo, double hi);

struct CompareRequest {
  std::optional<std::filesystem::path> reuse;  // a finished DEM run (or import) to compare with
  RunOptions run;
};
int compare_command(const Case& c, const std::filesystem::path& out, const CompareRequest& r);

}  // namespace basalt::coupling
