// `basalt run`: a DEM chute run from a case file (fill, steady state, averaging), with the
// coarse-grained profile, its fits and the base energy balance. `basalt hstop`: the h_stop
// protocol. The DEM itself is in dem/; this file maps the case onto it and writes the outputs.
#pragma once

#include <filesystem>

#include "basalt/coupling/case.hpp"
#include "basalt/dem/simulation.hpp"

namespace basalt::coupling {

struct RunOptions {
  bool resume = false;        // continue from DIR/checkpoint.bin when it exists
  bool progress = true;       // progress line on stderr (or on_progress)
  dem::ProgressCallback on_progress;  // when set, replaces the progress line
  double progress_every_s = 2.0;      // wall seconds between progress reports
};

// Returns the process exit status (0, or 1 when steady state was not reached within t_max:
// the averaged profile is then not written, the series and the checkpoint are).
int run_dem_case(const Case& c, const std::filesystem::path& out, const RunOptions& o);
int run_hstop_case(const Case& c, const std::filesystem::path& out, const RunOptions& o);

}  // namespace basalt::coupling
