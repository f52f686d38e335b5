#include "column_kinsol.hpp"

#include <kinsol/kinsol.h>
#include <kinsol/kinsol_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_types.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunmatrix/sunmatrix_band.h>

#include <cmath>
#include <stdexcept>

#if SUNDIALS_VERSION_MAJOR >= 7
#define BASALT_SUN_COMM SUN_COMM_NULL
#else
#define BASALT_SUN_COMM nullptr
#endif

namespace basalt::continuum::column {
namespace {
void silent_error_handler(int, const char*, const char*, char*, void*) {}

int residual_cb(N_Vector u, N_Vector f, void* data) {
  return static_cast<NonlinearSystem*>(data)->residual(N_VGetArrayPointer(u),
                                                       N_VGetArrayPointer(f));
}
int jacobian_cb(N_Vector u, N_Vector, SUNMatrix J, void* data, N_Vector, N_Vector) {
  return static_cast<NonlinearSystem*>(data)->jacobian(N_VGetArrayPointer(u), J);
}

struct VectorFree {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct MatrixFree {
  void operator()(SUNMatrix J) const { SUNMatDestroy(J); }
};
struct SolverFree {
  void operator()(SUNLinearSolver LS) const { SUNLinSolFree(LS); }
};
struct KinsolFree {
  void operator()(void* mem) const { KINFree(&mem); }
};
using Vector = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorFree>;
}  // namespace

void KinsolNewton::ContextFree::operator()(SUNContext c) const { SUNContext_Free(&c); }

// Members are destroyed in reverse order: KINSOL memory first, the vectors it uses last.
struct KinsolNewton::Workspace {
  Vector x, u_scale, f_scale, f_tmp;
  std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixFree> J;
  std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, SolverFree> LS;
  std::unique_ptr<void, KinsolFree> mem;

  Workspace(std::size_t n, SUNContext ctx, NonlinearSystem& system, const KinsolSettings& s) {
    const auto len = static_cast<sunindextype>(n);
    x.reset(N_VNew_Serial(len, ctx));
    u_scale.reset(N_VNew_Serial(len, ctx));
    f_scale.reset(N_VNew_Serial(len, ctx));
    f_tmp.reset(N_VNew_Serial(len, ctx));
    J.reset(SUNBandMatrix(len, s.upper_bandwidth, s.lower_bandwidth, ctx));
    LS.reset(J && x ? SUNLinSol_Band(x.get(), J.get(), ctx) : nullptr);
    mem.reset(KINCreate(ctx));
    if (!x || !u_scale || !f_scale || !f_tmp || !J || !LS || !mem)
      throw std::runtime_error("column: SUNDIALS allocation failed");
    N_VConst(0.0, x.get());
    void* k = mem.get();
    int f = KINInit(k, residual_cb, x.get());
    f |= KINSetUserData(k, &system);
    f |= KINSetLinearSolver(k, LS.get(), J.get());
    f |= KINSetJacFn(k, jacobian_cb);
    f |= KINSetMaxSetupCalls(k, 1);  // exact Newton: a fresh Jacobian every iteration
    f |= KINSetFuncNormTol(k, s.tolerance);
    f |= KINSetScaledStepTol(k, 1e-15);
    f |= KINSetNumMaxIters(k, s.max_iterations);
    f |= KINSetMaxNewtonStep(k, 2.0 * std::sqrt(static_cast<double>(n)));
    f |= KINSetPrintLevel(k, 0);
    f |= KINSetErrHandlerFn(k, silent_error_handler, nullptr);
    if (f != 0) throw std::runtime_error("column: KINSOL setup failed");
  }
};

KinsolNewton::KinsolNewton(NonlinearSystem& system, KinsolSettings settings)
    : system_(system), settings_(settings) {
  SUNContext ctx = nullptr;
  if (SUNContext_Create(BASALT_SUN_COMM, &ctx) != 0)
    throw std::runtime_error("column: SUNContext_Create failed");
  ctx_.reset(ctx);
}

KinsolNewton::~KinsolNewton() = default;

void KinsolNewton::resize(std::size_t n) {
  if (n == n_) return;
  ws_.reset();
  n_ = 0;
  ws_ = std::make_unique<Workspace>(n, ctx_.get(), system_, settings_);
  n_ = n;
}

double* KinsolNewton::state() { return N_VGetArrayPointer(ws_->x.get()); }
const double* KinsolNewton::state() const { return N_VGetArrayPointer(ws_->x.get()); }
double* KinsolNewton::state_scale() { return N_VGetArrayPointer(ws_->u_scale.get()); }
double* KinsolNewton::residual_scale() { return N_VGetArrayPointer(ws_->f_scale.get()); }
double* KinsolNewton::scratch() { return N_VGetArrayPointer(ws_->f_tmp.get()); }

KinsolNewton::Outcome KinsolNewton::solve(int max_iterations) {
  void* k = ws_->mem.get();
  KINSetNumMaxIters(k, max_iterations);
  Outcome out{};
  out.flag = KINSol(k, ws_->x.get(), KIN_LINESEARCH, ws_->u_scale.get(), ws_->f_scale.get());
  KINGetNumNonlinSolvIters(k, &out.iterations);
  KINGetNumFuncEvals(k, &out.evaluations);
  return out;
}

}  // namespace basalt::continuum::column
