// The column's band Jacobian in a matrix of its own, for the branches' linear algebra: the
// stability eigenproblem (column_stability.cpp) and the bordered Newton of the continuation
// (column_arclength.cpp) read it into Eigen's sparse LU, on the solver's row and state scales.
#pragma once

#include <sundials/sundials_context.h>
#include <sunmatrix/sunmatrix_band.h>

#include <Eigen/Sparse>
#include <Eigen/SparseLU>

#include <cstddef>
#include <vector>

namespace basalt::continuum::column {

using SparseLU = Eigen::SparseLU<Eigen::SparseMatrix<double>, Eigen::COLAMDOrdering<int>>;

// A band matrix in its own SUNDIALS context, for ColumnDomain::jacobian.
class BandJacobian {
 public:
  BandJacobian();
  ~BandJacobian();
  BandJacobian(const BandJacobian&) = delete;
  BandJacobian& operator=(const BandJacobian&) = delete;

  SUNMatrix fit(std::size_t n);
  double at(std::size_t i, std::size_t j) const {
    return SM_ELEMENT_B(J_, static_cast<sunindextype>(i), static_cast<sunindextype>(j));
  }

 private:
  SUNContext ctx_ = nullptr;
  SUNMatrix J_ = nullptr;
  std::size_t n_ = 0;
};

// Row and state scales of the solver (ColumnDomain::scales) for a fixed flux scale q_ref.
void scales_for(std::size_t N, double q_ref, bool wall_dirichlet, std::vector<double>& du,
                std::vector<double>& df);

}  // namespace basalt::continuum::column
