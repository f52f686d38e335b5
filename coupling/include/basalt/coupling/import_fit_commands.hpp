// `basalt import` (LAMMPS/LIGGGHTS dumps -> a DEM profile) and `basalt fit` (the paper's laws
// fitted to a set of profiles, with one figure per law).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "basalt/coupling/lammps_dump.hpp"

namespace basalt::coupling {

struct ImportRequest {
  std::vector<std::filesystem::path> atom_dumps, contact_dumps;
  ImportSettings settings;
  std::string name = "imported";
  std::optional<double> theta_deg;  // slope: enables the u_Bag1/u_Bag2 analysis and h_b
  std::optional<double> R_a;
  bool plot = true;
};
int import_command(const ImportRequest& r, const std::filesystem::path& out);

// Each profile.csv may have a summary.json beside it; theta_deg, R_a, mu_pw and e_n are read
// from it when present (needed for the slip law and beta). Writes fits.json, one CSV and one
// PNG per law.
int fit_command(const std::vector<std::filesystem::path>& profiles, const std::filesystem::path& out,
                bool plot);

}  // namespace basalt::coupling
