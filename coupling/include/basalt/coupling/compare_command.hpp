// `basalt compare`: the DEM and every continuum model on one case, side by side, with an error
// table (CSV and Markdown) and one figure of all profiles.
#pragma once

#include <filesystem>
#include <limits>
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

// NaN (written "-") where a model has no solution: a failed model must not read as error 0.
struct ModelErrors {
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  std::string model;
  std::string status;          // "ok", "no steady flow: ...", "failed: ..."
  double u_bulk = kNone, phi_bulk = kNone, T_bulk = kNone;     // relative L2 errors over the bulk rows
  double u_basal = kNone, phi_basal = kNone, T_basal = kNone;  // and over the basal rows
  double u_b = kNone, u_s = kNone, u_mean = kNone, h_b = kNone;  // relative errors (model - DEM)/DEM
  double T_b = kNone;  // (model - DEM)/DEM of T at the DEM's lowest row (the model's lowest-layer T where it has one)
  double wall_time_s = kNone;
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
