// KINSOL with a band linear solver, its SUNDIALS objects owned here (RAII): the context for
// the wrapper's life, the vectors, matrix, linear solver and KINSOL memory per system size.
#pragma once

#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>
#include <sundials/sundials_nvector.h>

#include <cstddef>
#include <memory>
#include <type_traits>

namespace basalt::continuum::column {

// What KINSOL calls back: F(u) and its band Jacobian. Return 0 on success, > 0 for a
// recoverable failure (KINSOL shortens the step), < 0 to stop the solve.
class NonlinearSystem {
 public:
  virtual int residual(const double* u, double* F) = 0;
  virtual int jacobian(const double* u, SUNMatrix J) = 0;

 protected:
  ~NonlinearSystem() = default;
};

struct KinsolSettings {
  double tolerance;         // scaled max-norm of F at convergence
  int max_iterations;       // default cap, replaced per solve
  long upper_bandwidth, lower_bandwidth;
};

class KinsolNewton {
 public:
  // system is called back during solve() and must outlive the wrapper.
  KinsolNewton(NonlinearSystem& system, KinsolSettings settings);
  ~KinsolNewton();
  KinsolNewton(const KinsolNewton&) = delete;
  KinsolNewton& operator=(const KinsolNewton&) = delete;

  // Sizes the workspace for n unknowns. It is rebuilt only when n changes (a new mesh
  // size), so a Newton loop never allocates; the state is zero after a rebuild.
  void resize(std::size_t n);

  double* state();             // the iterate u, solved in place
  const double* state() const;
  double* state_scale();       // D_u: KINSOL's scaled norms use D_u u and D_F F
  double* residual_scale();    // D_F
  double* scratch();           // room for one F, untouched by KINSOL

  struct Outcome {
    int flag;  // KINSOL's return flag (>= 0 success)
    long iterations, evaluations;
  };
  // Exact Newton (a fresh Jacobian every iteration) with the line search, from state().
  Outcome solve(int max_iterations);

 private:
  struct ContextFree {
    void operator()(SUNContext c) const;
  };
  struct Workspace;

  NonlinearSystem& system_;
  KinsolSettings settings_;
  std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextFree> ctx_;
  std::unique_ptr<Workspace> ws_;  // destroyed before ctx_
  std::size_t n_ = 0;
};

}  // namespace basalt::continuum::column
