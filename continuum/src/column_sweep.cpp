// Parameter sweeps of the column model: natural-parameter continuation along a path of scenes,
// each solve starting from the previous converged point (mesh, solution, solver workspace).
#include <algorithm>
#include <atomic>
#include <stdexcept>
#include <thread>

#include "basalt/continuum/column.hpp"

namespace basalt::continuum {

std::vector<ContinuumScene> sweep_path(const ContinuumScene& base, SweepParameter which,
                                       const std::vector<double>& values) {
  std::vector<ContinuumScene> path;
  path.reserve(values.size());
  for (double v : values) {
    ContinuumScene s = base;
    switch (which) {
      case SweepParameter::R_a: s.R_a = v; break;
      case SweepParameter::theta_deg: s.theta_deg = v; break;
      case SweepParameter::hold_up: s.hold_up = v; break;
      case SweepParameter::e_n: s.kinetic.e_n = v; break;
      case SweepParameter::mu_p: s.kinetic.mu_p = v; break;
      case SweepParameter::e_n_base: s.e_n_base = v; break;
    }
    path.push_back(s);
  }
  return path;
}

std::vector<SweepPoint> sweep(const std::vector<ContinuumScene>& path,
                              const ColumnOptions& options) {
  std::vector<SweepPoint> out;
  out.reserve(path.size());
  ColumnSolver solver(options);
  for (const ContinuumScene& s : path) {
    SweepPoint pt;
    pt.scene = s;
    try {
      pt.result = solver.solve(s);
      pt.status = SweepPoint::Status::converged;
    } catch (const NoSteadyFlow& e) {
      pt.status = SweepPoint::Status::no_steady_flow;
      pt.message = e.what();
    } catch (const ColumnSolveError& e) {
      pt.status = SweepPoint::Status::failed;
      pt.message = e.what();
    } catch (const std::invalid_argument& e) {
      pt.status = SweepPoint::Status::failed;
      pt.message = std::string("invalid scene: ") + e.what();
    } catch (const std::domain_error& e) {
      pt.status = SweepPoint::Status::failed;
      pt.message = std::string("invalid scene: ") + e.what();
    } catch (const std::exception& e) {
      pt.status = SweepPoint::Status::failed;
      pt.message = std::string("unexpected error: ") + e.what();
    }
    out.push_back(std::move(pt));
  }
  return out;
}

std::vector<std::vector<SweepPoint>> sweep_parallel(
    const std::vector<std::vector<ContinuumScene>>& paths, const ColumnOptions& options,
    unsigned threads) {
  std::vector<std::vector<SweepPoint>> out(paths.size());
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads = std::min<unsigned>(threads, static_cast<unsigned>(std::max<std::size_t>(1, paths.size())));
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < paths.size(); i = next++) out[i] = sweep(paths[i], options);
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  return out;
}

}  // namespace basalt::continuum
