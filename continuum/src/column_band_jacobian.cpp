// The band Jacobian of the branches' linear algebra and the solver's scales
// (column_band_jacobian.hpp).
#include "column_band_jacobian.hpp"

#include <stdexcept>

#include "column_domain.hpp"

#if SUNDIALS_VERSION_MAJOR >= 7
#define BASALT_BRANCH_SUN_COMM SUN_COMM_NULL
#else
#define BASALT_BRANCH_SUN_COMM nullptr
#endif

namespace basalt::continuum::column {

BandJacobian::BandJacobian() {
  SUNContext c = nullptr;
  if (SUNContext_Create(BASALT_BRANCH_SUN_COMM, &c) != 0)
    throw std::runtime_error("column branches: SUNContext_Create failed");
  ctx_ = c;
}

BandJacobian::~BandJacobian() {
  if (J_) SUNMatDestroy(J_);
  SUNContext_Free(&ctx_);
}

SUNMatrix BandJacobian::fit(std::size_t n) {
  if (n != n_) {
    if (J_) SUNMatDestroy(J_);
    J_ = SUNBandMatrix(static_cast<sunindextype>(n), column::ColumnDomain::kBandwidth,
                       column::ColumnDomain::kBandwidth, ctx_);
    if (!J_) throw std::runtime_error("column branches: SUNBandMatrix failed");
    n_ = n;
  }
  return J_;
}

void scales_for(std::size_t N, double q_ref, bool wall_dirichlet, std::vector<double>& du,
                std::vector<double>& df) {
  du.assign(2 * N, 1.0);
  df.assign(2 * N, 1.0);
  for (std::size_t j = 0; j < N; ++j) {
    du[2 * j + 1] = 1.0 / q_ref;
    df[2 * j] = 1.0 / q_ref;
  }
  df[2 * N - 1] = wall_dirichlet ? 1.0 : 1.0 / q_ref;
}

}  // namespace basalt::continuum::column
