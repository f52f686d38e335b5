// `basalt sweep SWEEP.toml --out DIR`: a continuum parameter study. The sweep file names a base
// case and one or more axes; the first axis is the continuation direction (each solve starts
// from its neighbour's solution), the others span independent paths solved in parallel.
//
//   case = "../cases/default.toml"   # required; relative to the sweep file
//   models = ["column"]              # optional: column (default), local, local_basal, nonlocal
//   threads = 0                      # optional: paths solved concurrently (0: all cores)
//   [[axis]]
//   parameter = "R_a"                # R_a | theta_deg | hold_up_over_d | H_over_d | e_n | mu_p | e_n_base
//   values = [0.05, 0.15, 0.25]      # or: start = 0.05, stop = 0.75, count = 15
//
// Outputs: table.csv (one row per point and model: parameters, status, summary quantities,
// regime), <model>_hstop.csv (when a thickness axis is swept: the thinnest steady layer per group),
// and the plots of coupling/scripts/plot_sweep.py. See docs/user-guide.md.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "basalt/continuum/column.hpp"
#include "basalt/coupling/case.hpp"

namespace basalt::coupling {

enum class SweepAxisParameter { R_a, theta_deg, hold_up_over_d, H_over_d, e_n, mu_p, e_n_base };

struct SweepAxis {
  SweepAxisParameter parameter;
  std::string name;
  std::vector<double> values;
};

struct SweepSpec {
  std::string source;
  Case base;
  std::vector<std::string> models{"column"};
  std::vector<SweepAxis> axes;
  unsigned threads = 0;
};

// Limits of a sweep file: points per axis, solves (points of all axes times models) and threads.
// A sweep beyond them is refused before anything is solved.
inline constexpr std::size_t kMaxAxisPoints = 100000;
inline constexpr std::size_t kMaxSweepSolves = 1000000;
inline constexpr unsigned kMaxSweepThreads = 1024;
inline constexpr double kMaxSweepThickness = 1e4;  // hold_up_over_d and H_over_d, in d

// Validates like a case file: every problem is a CaseError naming file, line, key and value.
// parse_sweep reads the text of a sweep file named `path` (the base case is relative to it).
SweepSpec parse_sweep(std::string_view text, const std::string& path);
SweepSpec load_sweep(const std::string& path);

// Regime of a steady solution from u_b/u_s (docs/user-guide.md): no-slip below 0.02, slip at
// 0.15 and above (the paper's u_b/u_s at R_a = 0.45, the end of its slip regime), transition
// between.
inline constexpr double kNoSlipBelow = 0.02;
inline constexpr double kSlipFrom = 0.15;
std::string slip_regime(double u_b_over_u_s);

// One solved point: the axis values (first axis first), the model and its result.
struct SweepRow {
  std::vector<double> params;
  std::string model;
  continuum::SweepPoint point;
};
using SweepRows = std::vector<SweepRow>;
// Solves every point of the sweep (the column by continuation along the first axis, paths in
// parallel; the algebraic models point by point), models in the order given.
SweepRows run_sweep(const SweepSpec& s);

struct SweepTally {
  std::size_t converged = 0, no_steady_flow = 0, failed = 0;
  double slowest_s = 0;  // slowest single solve
};
// table.csv's text for the rows (what `basalt sweep` writes), and the tally of their statuses.
std::string sweep_table_csv(const SweepSpec& s, const SweepRows& rows, SweepTally* tally = nullptr);

int sweep_command(const SweepSpec& s, const std::filesystem::path& out, bool plot);

}  // namespace basalt::coupling
