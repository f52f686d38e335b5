// Google Benchmark kernels of the column BVP: a cold default solve of the paper's main case,
// a warm re-solve (sweep step), and a paper-grid sweep.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

#include "basalt/continuum/column.hpp"

using namespace basalt::continuum;

namespace {
ContinuumScene main_case(double Ra = 0.45) {
  ContinuumScene s;
  s.theta_deg = 25.0;
  s.R_a = Ra;
  s.hold_up = 22.0;
  return s;
}

void BM_ColumnColdSolve(benchmark::State& st) {
  const ContinuumScene s = main_case(static_cast<double>(st.range(0)) / 100.0);
  for (auto _ : st) benchmark::DoNotOptimize(solve_column(s));
}
BENCHMARK(BM_ColumnColdSolve)->Arg(45)->Arg(25)->Arg(75)->Unit(benchmark::kMillisecond);

void BM_ColumnWarmStep(benchmark::State& st) {
  ColumnSolver solver;
  solver.solve(main_case(0.45));
  bool flip = false;
  for (auto _ : st) {
    flip = !flip;
    benchmark::DoNotOptimize(solver.solve(main_case(flip ? 0.46 : 0.45)));
  }
}
BENCHMARK(BM_ColumnWarmStep)->Unit(benchmark::kMillisecond);

void BM_ColumnMeshDensity(benchmark::State& st) {
  ColumnOptions o;
  o.max_refinements = 0;
  o.mesh_density = static_cast<double>(st.range(0));
  o.max_nodes = 100000;
  for (auto _ : st) benchmark::DoNotOptimize(solve_column(main_case(), o));
}
BENCHMARK(BM_ColumnMeshDensity)->Arg(1)->Arg(4)->Arg(16)->Arg(64)->Unit(benchmark::kMillisecond);

// The paper's main grid: R_a 0.75 -> 0.05 (steps 0.1) x theta 23..27 deg x M 11, 22, 33
// (H/d ~ 20, 40, 60), as continuation paths: for each M one serpentine path over theta and R_a.
std::vector<std::vector<ContinuumScene>> paper_grid_paths() {
  std::vector<std::vector<ContinuumScene>> paths;
  for (double M : {11.0, 22.0, 33.0}) {
    std::vector<ContinuumScene> path;
    bool down = true;
    for (double th : {23.0, 24.0, 25.0, 26.0, 27.0}) {
      std::vector<double> ra = {0.75, 0.65, 0.55, 0.45, 0.35, 0.25, 0.15, 0.05};
      if (!down) std::reverse(ra.begin(), ra.end());
      down = !down;
      for (double Ra : ra) {
        ContinuumScene s = main_case(Ra);
        s.theta_deg = th;
        s.hold_up = M;
        path.push_back(s);
      }
    }
    paths.push_back(path);
  }
  return paths;
}

void count(benchmark::State& st, const std::vector<std::vector<SweepPoint>>& res) {
  std::size_t ok = 0, nsf = 0, n = 0;
  for (const auto& path : res)
    for (const auto& p : path) {
      ++n;
      ok += p.status == SweepPoint::Status::converged;
      nsf += p.status == SweepPoint::Status::no_steady_flow;
    }
  st.counters["points"] = static_cast<double>(n);
  st.counters["converged"] = static_cast<double>(ok);
  st.counters["no_steady_flow"] = static_cast<double>(nsf);
}

void BM_ColumnPaperGridSweep(benchmark::State& st) {
  const auto paths = paper_grid_paths();
  for (auto _ : st) {
    std::vector<std::vector<SweepPoint>> res;
    for (const auto& p : paths) res.push_back(sweep(p));
    count(st, res);
  }
}
BENCHMARK(BM_ColumnPaperGridSweep)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

void BM_ColumnPaperGridSweepParallel(benchmark::State& st) {
  const auto paths = paper_grid_paths();
  for (auto _ : st) count(st, sweep_parallel(paths, {}, static_cast<unsigned>(st.range(0))));
}
BENCHMARK(BM_ColumnPaperGridSweepParallel)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();
}  // namespace

BENCHMARK_MAIN();
