// `basalt solve`: run continuum models on a case and write their outputs.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "basalt/continuum/column.hpp"
#include "basalt/continuum/profile.hpp"
#include "basalt/coupling/case.hpp"

namespace basalt::coupling {

struct SolvedModel {
  continuum::ModelResult result;
  continuum::ContinuumScene scene;  // what it was solved on
  double wall_time_s = 0;
  std::filesystem::path dir;  // where profile.csv and summary.json were written
};

// Names accepted by --model (and continuum.models in a case).
const std::vector<std::string>& continuum_model_names();
std::string continuum_model_list();  // "local, local_basal, column, nonlocal"

continuum::ColumnOptions column_options(const Case& c);

// Solves one model on a scene, with the case's parameters for that model (the scene may differ
// from the case's own, as on a sweep path). Same errors as solve_model.
continuum::ModelResult solve_scene(const Case& c, const continuum::ContinuumScene& scene,
                                   const std::string& model);

// Solves one model; throws continuum::NoSteadyFlow when the scene has no steady flow in it,
// continuum::ColumnSolveError when the column solver fails (with its residual and history),
// std::invalid_argument for an unknown model name. The scene is continuum_scene(c), which for
// a random base builds and measures the base: a caller solving several models maps it once.
SolvedModel solve_model(const Case& c, const continuum::ContinuumScene& scene, const std::string& model);
SolvedModel solve_model(const Case& c, const std::string& model);

// Writes profile.csv, summary.json (and, with plot, profile.png) of one solved model into dir.
void write_model_outputs(const Case& c, SolvedModel& m, const std::filesystem::path& dir, bool plot);

}  // namespace basalt::coupling
