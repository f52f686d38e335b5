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
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "basalt/continuum/shallow.hpp"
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
  };
  std::string friction_law;  // "coulomb" or "pouliquen"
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

}  // namespace basalt::coupling
