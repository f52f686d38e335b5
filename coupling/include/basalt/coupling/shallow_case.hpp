// Depth-averaged scenes (`basalt shallow`): the case file, read and validated completely before
// anything runs, and the outputs. The schema is in docs/shallow.md, "Case file"; every problem
// is a CaseError naming the file, the line, the dotted key, the value as written and what is
// allowed, as for the chute case files (case.hpp).
//
// API
// ---
//   ShallowCase parse_shallow_case(std::string_view toml_text, const std::string& source_name);
//   ShallowCase load_shallow_case(const std::string& path);
//   continuum::shallow::Scene shallow_scene(const ShallowCase&);
//   continuum::shallow::State shallow_initial_state(const ShallowCase&);
//   int shallow_command(const ShallowCase&, const std::filesystem::path& out, bool plot);
//       Runs the scene and writes OUT/fields.csv, OUT/front.csv (when the scene has a front),
//       OUT/summary.json and OUT/spacetime.png; returns the exit status.
//   int shallow_closures_command(const ShallowClosuresRequest&);
//       `basalt shallow-closures`: tabulates the closures of a column model over a grid of
//       (R_a, h, theta) and writes the table file (docs/shallow-closures.md, "Closures from the column").
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "basalt/continuum/shallow.hpp"
#include "basalt/continuum/shallow_closure.hpp"
#include "basalt/coupling/case.hpp"

namespace basalt::coupling {

struct ShallowCase {
  std::string name, source;  // source: the case file
  double theta_deg = 0;
  double alpha = 1.25;       // momentum shape factor
  double normal_stress_factor = 1.0;  // K
  double plug_depth_over_d = 1.0;
  double length_over_d = 0;
  int cells = 0;
  continuum::shallow::Boundary upstream, downstream;
  // One base stretch: from its start to the next one's (the last to the end of the domain).
  struct Stretch {
    double from_x_over_d = 0;
    double R_a = 0;                  // recorded with the outputs; see docs/shallow.md
    std::optional<double> mu_pw;     // wall friction of the stretch, recorded likewise
    continuum::shallow::BasalFriction friction;
    // The time, in sqrt(d/g), a layer arriving from another stretch takes to adapt to this one's
    // base (docs/shallow-closures.md, "Basal-layer development"); 0: at once.
    double development_time = 0;
    // The height of the stretch's base surface above the first stretch's, normal to the slope, in
    // d: the bed b(x) of the solver, a step where stretches meet (lattices hold a layer at
    // different levels); 0 everywhere: no bed.
    double level_over_d = 0;
    // Friction added over the first and the last edge_length_over_d of the stretch (where the
    // layer arrives from the stretch before and leaves for the next): what the bases' meeting
    // costs beyond either's uniform flows (docs/shallow-closures.md, "Where bases meet").
    double entry_friction_excess = 0, exit_friction_excess = 0, edge_length_over_d = 6;
  };
  std::string friction_law;  // "coulomb", "pouliquen" or "table"
  // law = "table": the closure table file (as resolved against the case file's directory), its
  // interpolant, and whether alpha and K were taken from it (`alpha = "table"`).
  std::string friction_table;
  std::shared_ptr<const continuum::shallow::ClosureInterpolant> closure_table;
  bool alpha_from_table = false, normal_stress_factor_from_table = false;
  std::vector<Stretch> stretches;
  struct Initial {
    double h_over_d = 0, u = 0;  // the layer everywhere
    bool has_block = false;      // and a block replacing it on [from, to)
    double block_from = 0, block_to = 0, block_h = 0, block_u = 0;
  } initial;
  double t_end = 0, output_every = 0, cfl = 0.45;
  bool plot = true;
  double front_threshold_over_d = 0.1;
};

ShallowCase parse_shallow_case(std::string_view toml_text, const std::string& source_name);
ShallowCase load_shallow_case(const std::string& path);

continuum::shallow::Scene shallow_scene(const ShallowCase& c);
continuum::shallow::State shallow_initial_state(const ShallowCase& c);

int shallow_command(const ShallowCase& c, const std::filesystem::path& out, bool plot);

struct ShallowClosuresRequest {
  std::string case_path;           // a chute case: material, model constants (docs/case-format.md)
  std::string model = "nonlocal";  // any of continuum_model_names()
  std::filesystem::path out;       // the table file to write
  continuum::shallow::TabulationGrid grid;
  unsigned threads = 0;            // threads sampling the grid at once (0: every core)
  std::string command;             // the command line, recorded in the table
};
int shallow_closures_command(const ShallowClosuresRequest& r);

}  // namespace basalt::coupling
