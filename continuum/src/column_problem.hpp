// The column being solved: its scene and physics, the discretisation on the current mesh, the
// Newton driver over it and the log of the solve. The strategies, the refiner and the result
// assembly all work on one of these; it lives as long as its ColumnSolver, so the workspace,
// the mesh and the phi warm starts carry over from one solve to the next.
#pragma once

#include <string>
#include <vector>

#include "column_domain.hpp"
#include "column_internal.hpp"
#include "column_newton.hpp"

namespace basalt::continuum::column {

// A mesh with the state carried over to it: ln T, Q and the phi warm start per node.
struct MeshState {
  std::vector<double> m, lnT, Q, zeta;
};

struct ColumnProblem {
  explicit ColumnProblem(const ColumnOptions& opt);
  ColumnProblem(const ColumnProblem&) = delete;
  ColumnProblem& operator=(const ColumnProblem&) = delete;

  // Throws NoSteadyFlow when the scene has no steady state, std::invalid_argument for
  // impossible input; the scene is recorded first, so that a report names it.
  void set_scene(const ContinuumScene& s);
  void set_mesh(std::vector<double> mesh);
  void install(MeshState next);
  ColumnSolution snapshot() const;
  std::string describe() const;

  double* state() { return newton.state(); }
  const double* state() const { return newton.state(); }
  std::size_t nodes() const { return domain.nodes(); }

  const ColumnOptions& opt;
  ContinuumScene scene;
  Physics ph;
  SolveLog log;
  ColumnDomain domain;  // reads ph
  NewtonDriver newton;  // drives domain, writes log
};

// Starting states. Dense-core (Bagnold) profile without flux, or the manufactured guess.
void seed_bagnold(ColumnProblem& col);
// From a converged solution: its own mesh when hold-up and cutoff agree (pruned of nodes the
// new scene does not need), else mapped onto a fresh graded mesh.
void seed_from(ColumnProblem& col, const ColumnSolution& s);

std::string describe(const ContinuumScene& s);
// Equal in every parameter the physics reads.
bool same_scene(const ContinuumScene& a, const ContinuumScene& b);
// Linear interpolation of f(x) on an increasing grid, clamped at the ends.
double interp(const std::vector<double>& x, const std::vector<double>& f, double at);

}  // namespace basalt::continuum::column
