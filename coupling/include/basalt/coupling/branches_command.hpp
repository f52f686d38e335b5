// `basalt branches CASE.toml --parameter theta|R_a|hold_up --from A --to B --out DIR`: every
// steady branch of the case's column over a parameter range, with the linear stability of each
// point, the levitation flag and the branch the cold solve (what `basalt solve` does) reaches
// (docs/column-branches.md, "Branches and their stability"; outputs in docs/user-guide.md).
//
// Writes DIR/branches.csv (one row per point of every branch) and DIR/summary.json (folds,
// branches, what the cold start reaches at each seed, notes), both atomically.
#pragma once

#include <filesystem>
#include <string>

#include "basalt/continuum/column_branches.hpp"

namespace basalt::coupling {

struct BranchesRequest {
  std::string case_path;
  std::string parameter;  // "theta", "R_a" or "hold_up"
  double from = 0.0, to = 0.0;  // theta in degrees, the hold-up in d
  int seeds = 5;
  std::filesystem::path out;
  std::string command;  // the command line, recorded in the outputs
};

// The parameter a name of --parameter stands for; throws std::invalid_argument naming the
// allowed names.
continuum::BranchParameter branch_parameter(const std::string& name);

// Returns 0, or 3 when no seed has a steady flow (no branch). Throws CaseError for a bad case
// file and std::invalid_argument for a range outside the parameter's domain.
int branches_command(const BranchesRequest& r);

// The outputs themselves (exposed for tests).
std::string branches_csv(const continuum::BranchReport& r, const std::string& case_name,
                         const std::string& command);
std::string branches_summary_json(const continuum::BranchReport& r, const std::string& case_name,
                                  const std::string& command);

}  // namespace basalt::coupling
