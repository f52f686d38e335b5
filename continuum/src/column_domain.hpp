// The box-scheme discretisation of the column equations on one mesh (docs/column-numerics.md,
// "Discretisation"): residual rows and analytic band Jacobian in the interleaved unknowns
// x = [ln T_0, Q_0, ln T_1, Q_1, ...], nodes from the top cutoff (j = 0) to the base.
// The constitutive physics is column_model.cpp's; this owns the mesh, the per-node work
// arrays and the three parameters the strategies move: the base-flux homotopy lambda and the
// implicit Euler term of the pseudo-transient.
#pragma once

#include <sundials/sundials_matrix.h>

#include <cstddef>
#include <vector>

#include "column_internal.hpp"

namespace basalt::continuum::column {

class ColumnDomain {
 public:
  // Band half-widths of the Jacobian: a box-scheme row couples the two nodes of its interval.
  static constexpr long kBandwidth = 2;

  // ph is read at every evaluation: it must outlive the domain (the problem owns both).
  ColumnDomain(const ColumnOptions& opt, const Physics& ph);

  // Replaces the mesh (m from m_eps to M); resets the phi warm starts and the work arrays,
  // sized here once so that no evaluation allocates.
  void set_mesh(std::vector<double> mesh);
  std::size_t nodes() const { return N_; }
  std::size_t unknowns() const { return 2 * N_; }
  const std::vector<double>& m() const { return m_; }
  const std::vector<double>& lnm() const { return lnm_; }
  // Logit of phi per node: the warm start of the pressure-relation Newton, updated by every
  // residual and Jacobian evaluation.
  std::vector<double>& zeta() { return zeta_; }
  const std::vector<double>& zeta() const { return zeta_; }
  // Manufactured sources of the two ODEs per node (zero for the physical problem).
  const std::vector<double>& source_lnT() const { return sy_; }
  const std::vector<double>& source_Q() const { return sQ_; }

  // 0: evaluated; 1: recoverable failure (ln T or a closure out of its domain), so that
  // KINSOL shortens its step.
  int residual(const double* u, double* F);
  int jacobian(const double* u, SUNMatrix J);
  // KINSOL's scalings: ln T by 1, Q and the energy rows by 1/Q_ref.
  void scales(double* u_scale, double* f_scale) const;

  // Fields of node j at the state u without disturbing its phi warm start.
  bool node(const double* u, std::size_t j, NodeFields& out) const;
  // Fields at the base (m = M) for ln T_b = y_b, likewise.
  bool base_node(double y_b, NodeFields& out) const;

  // Flux prescribed at the free surface (row 0): 0, or the manufactured solution's.
  double Q_top = 0.0;
  // Base flux Q_b = lambda (S_b u_b - D_b) of row 2N-1; 1 is the physical problem.
  double lambda = 1.0;
  // Pseudo-transient: the energy rows gain 3/2 (T - T_old)/dt.
  bool transient = false;
  double dt = 0.0;
  std::vector<double> T_old;

 private:
  bool evaluate_nodes(const double* u);
  double base_flux(double y_b, double& zeta_b) const;
  double wall_target() const;  // ln T imposed at the base by a calibrated wall (W1)

  const ColumnOptions& opt_;
  const Physics& ph_;
  std::vector<double> m_, lnm_, zeta_, a_, FQ_, T_, da_, dFQ_, sy_, sQ_;
  std::size_t N_ = 0;
};

}  // namespace basalt::continuum::column
