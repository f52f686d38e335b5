#include "column_domain.hpp"

#include <sunmatrix/sunmatrix_band.h>

#include <cmath>
#include <exception>
#include <limits>

namespace basalt::continuum::column {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kJacobianStep = 1e-5;  // central-difference step in ln T
}  // namespace

ColumnDomain::ColumnDomain(const ColumnOptions& opt, const Physics& ph) : opt_(opt), ph_(ph) {}

void ColumnDomain::set_mesh(std::vector<double> mesh) {
  m_ = std::move(mesh);
  N_ = m_.size();
  lnm_.resize(N_);
  for (std::size_t j = 0; j < N_; ++j) lnm_[j] = std::log(m_[j]);
  for (auto* v : {&zeta_, &a_, &FQ_, &T_, &da_, &dFQ_, &sy_, &sQ_, &T_old}) v->assign(N_, 0.0);
  for (auto& z : zeta_) z = -1e301;  // solve_phi's "no guess"
  if (opt_.manufactured) {
    for (std::size_t j = 0; j < N_; ++j) {
      sy_[j] = opt_.manufactured->s_lnT(m_[j]);
      sQ_[j] = opt_.manufactured->s_Q(m_[j]);
    }
  }
}

void ColumnDomain::scales(double* us, double* fs) const {
  const double q = 1.0 / ph_.Q_ref;
  for (std::size_t j = 0; j < N_; ++j) {
    us[2 * j] = 1.0;
    us[2 * j + 1] = q;
    fs[2 * j] = q;      // rows 0 (top flux) and 2j (energy balance of interval j-1)
    fs[2 * j + 1] = 1;  // rows 2j+1: conduction law of interval j; last row: base flux
  }
  fs[2 * N_ - 1] = ph_.wall_dirichlet ? 1.0 : q;  // (W1) is a condition on ln T
}

bool ColumnDomain::node(const double* u, std::size_t j, NodeFields& out) const {
  double z = zeta_[j];
  return evaluate_node(ph_, m_[j], u[2 * j], z, out);
}

bool ColumnDomain::base_node(double y_b, NodeFields& out) const {
  double z = zeta_[N_ - 1];
  return evaluate_node(ph_, ph_.M, y_b, z, out);
}

// Row 0:      Q_0 - Q_top                                   (free surface, Q = 0)
// Row 2j+1:   y_{j+1} - y_j - h_j/2 (a_j Q_j + a_{j+1} Q_{j+1})        (E1, trapezoid)
// Row 2j+2:   Q_{j+1} - Q_j - h_j/2 (G_j + G_{j+1}),  G = FQ [+ 3/2 (T - T_old)/dt]  (E2)
// Row 2N-1:   Q_{N-1} - lambda Q_b(T_b, phi_b)                                       (B3)
//   calibrated wall: y_{N-1} - [(1 - lambda) ln T_core + lambda ln T_w]                 (W1)
bool ColumnDomain::evaluate_nodes(const double* u) {
  NodeFields nf{};
  for (std::size_t j = 0; j < N_; ++j) {
    if (!evaluate_node(ph_, m_[j], u[2 * j], zeta_[j], nf)) return false;
    a_[j] = nf.a;
    FQ_[j] = nf.FQ + sQ_[j];
    T_[j] = nf.T;
    if (!std::isfinite(nf.a) || !std::isfinite(nf.FQ)) return false;
  }
  return true;
}

double ColumnDomain::base_flux(double y_b, double& zeta_b) const {
  if (opt_.manufactured) return opt_.manufactured->Q_base;
  NodeFields nf{};
  if (!evaluate_node(ph_, ph_.M, y_b, zeta_b, nf)) return kNaN;
  return evaluate_base(ph_, nf.T, nf.phi).Q_b;
}

// The homotopy moves the imposed wall temperature from the core's (the Bagnold start) to T_w.
double ColumnDomain::wall_target() const {
  return (1.0 - lambda) * std::log(ph_.T_core_base) + lambda * ph_.lnT_wall;
}

int ColumnDomain::residual(const double* u, double* F) {
  try {
    if (!evaluate_nodes(u)) return 1;
    const double time_coef = transient ? 1.5 / dt : 0.0;
    F[0] = u[1] - Q_top;
    for (std::size_t j = 0; j + 1 < N_; ++j) {
      const double h = m_[j + 1] - m_[j];
      const double y0 = u[2 * j], q0 = u[2 * j + 1], y1 = u[2 * j + 2], q1 = u[2 * j + 3];
      F[2 * j + 1] = y1 - y0 - 0.5 * h * (a_[j] * q0 + sy_[j] + a_[j + 1] * q1 + sy_[j + 1]);
      const double G0 = FQ_[j] + time_coef * (T_[j] - T_old[j]);
      const double G1 = FQ_[j + 1] + time_coef * (T_[j + 1] - T_old[j + 1]);
      F[2 * j + 2] = q1 - q0 - 0.5 * h * (G0 + G1);
    }
    if (ph_.wall_dirichlet && !opt_.manufactured) {
      F[2 * N_ - 1] = u[2 * N_ - 2] - wall_target();
      return 0;
    }
    double zb = zeta_[N_ - 1];
    const double Qb = base_flux(u[2 * N_ - 2], zb);
    if (!std::isfinite(Qb)) return 1;
    F[2 * N_ - 1] = u[2 * N_ - 1] - (opt_.manufactured ? Qb : lambda * Qb);
    return 0;
  } catch (const std::exception&) {
    return 1;
  }
}

// Every node-local coefficient depends on the node's own ln T only (a, FQ, and the base
// flux), so the band Jacobian is assembled from 2x2 node derivatives, each a central
// difference in ln T (phi re-solved from a warm start, accurate to round-off).
int ColumnDomain::jacobian(const double* u, SUNMatrix Jm) {
  try {
    SUNMatZero(Jm);
    NodeFields c{};
    for (std::size_t j = 0; j < N_; ++j) {
      if (!evaluate_node_derivatives(ph_, m_[j], u[2 * j], zeta_[j], c, da_[j], dFQ_[j]))
        return 1;
      a_[j] = c.a;
      T_[j] = c.T;
      if (transient) dFQ_[j] += 1.5 / dt * c.T;  // d/dy of 3/2 (T - T_old)/dt, dT/dy = T
    }
    auto set = [&](std::size_t i, std::size_t col, double v) {
      SM_ELEMENT_B(Jm, static_cast<sunindextype>(i), static_cast<sunindextype>(col)) = v;
    };
    set(0, 1, 1.0);
    for (std::size_t j = 0; j + 1 < N_; ++j) {
      const double h = m_[j + 1] - m_[j];
      const std::size_t r1 = 2 * j + 1, r2 = 2 * j + 2;
      set(r1, 2 * j, -1.0 - 0.5 * h * da_[j] * u[2 * j + 1]);
      set(r1, 2 * j + 1, -0.5 * h * a_[j]);
      set(r1, 2 * j + 2, 1.0 - 0.5 * h * da_[j + 1] * u[2 * j + 3]);
      set(r1, 2 * j + 3, -0.5 * h * a_[j + 1]);
      set(r2, 2 * j, -0.5 * h * dFQ_[j]);
      set(r2, 2 * j + 1, -1.0);
      set(r2, 2 * j + 2, -0.5 * h * dFQ_[j + 1]);
      set(r2, 2 * j + 3, 1.0);
    }
    const std::size_t rb = 2 * N_ - 1;
    if (ph_.wall_dirichlet && !opt_.manufactured) {
      set(rb, 2 * N_ - 2, 1.0);
      return 0;
    }
    double dQb = 0.0;
    if (!opt_.manufactured) {
      double zp = zeta_[N_ - 1], zm = zeta_[N_ - 1];
      const double qp = base_flux(u[2 * N_ - 2] + kJacobianStep, zp);
      const double qm = base_flux(u[2 * N_ - 2] - kJacobianStep, zm);
      if (!std::isfinite(qp) || !std::isfinite(qm)) return 1;
      dQb = lambda * (qp - qm) / (2.0 * kJacobianStep);
    }
    set(rb, 2 * N_ - 2, -dQb);
    set(rb, 2 * N_ - 1, 1.0);
    return 0;
  } catch (const std::exception&) {
    return 1;
  }
}

}  // namespace basalt::continuum::column
