// Basal closures of the depth-averaged (Savage-Hutter type) solver: the basal friction
// coefficient mu_b of a layer of depth h moving at the depth-averaged speed u.
//
// Units as in the rest of basalt: h in d, u in sqrt(g d). Each closure is a small value type
// with one function `mu(h, froude)`; BasalFriction holds one of them, so a cell's closure is
// chosen by data (the base stretch it sits on), not by a virtual call. A closure tabulated from
// the column or nonlocal models (mu_b(h, u, theta, R_a) with slip) becomes one more alternative
// of the variant. Equations and sources: docs/shallow-closures.md, "Closures".
#pragma once

#include <cstddef>
#include <memory>
#include <variant>

#include "basalt/continuum/closures.hpp"

namespace basalt::continuum::shallow {

// A constant Coulomb coefficient: mu_b = mu, moving or at rest (the verification closure).
struct CoulombFriction {
  double mu = 0.5;
  double mu_b(double /*h*/, double /*froude*/) const { return mu; }
};

// Pouliquen & Forterre (2002), JFM 453, 133-151: the depth-averaged friction law built on the
// h_stop(theta) curve, with Fr = |u|/sqrt(h cos theta) and L = A d:
//   dynamic (Fr >= beta)   mu_dyn(h, Fr) = tan th1 + (tan th2 - tan th1) / (beta h/(L Fr) + 1)
//   static  (Fr = 0)       mu_start(h)   = tan th3 + (tan th2 - tan th1) / (h/L + 1)
//   between (0 < Fr < beta) mu = mu_start + (Fr/beta)^gamma (mu_stop - mu_start),
// with mu_stop(h) = mu_dyn(h, beta) = tan theta_stop(h), the inverse of h_stop. The dynamic
// branch is the flow rule Fr = beta h/h_stop(theta) read as mu_b(h, Fr): a steady uniform
// layer on a slope theta has mu_b = tan theta, hence Fr = beta h/h_stop(theta).
struct PouliquenForterreFriction {
  HstopParameters hstop{};  // A, theta1, theta2 of h_stop (paper eq. 2.2; library defaults)
  double theta3_deg = HstopParameters{}.theta1_deg;  // start angle; = theta1: no hysteresis
  double beta = 0.136;      // Pouliquen (1999), glass beads; not fitted to basalt's DEM
  double gamma = 1e-3;      // Pouliquen & Forterre's exponent of the intermediate branch

  double mu_b(double h, double froude) const;
  double mu_stop(double h) const;   // tan theta_stop(h): the friction of a layer about to stop
  double mu_start(double h) const;  // the static friction a layer at rest must overcome
  double mu_dynamic(double h, double froude) const;
};

class ClosureInterpolant;  // shallow_closure.hpp

// The basal friction tabulated from a steady column model (shallow_closure.hpp, docs/shallow-closures.md
// "Closures from the column"): mu_b(h, u) = tan(theta) of the model's steady uniform flow of
// depth h and speed u on the stretch's base R_a, with the table's fall-backs below the slowest
// and above the fastest steady flow; between two tabulated roughnesses, linear in R_a. The
// table is shared by every cell that uses it (a copy of the closure copies a pointer).
struct TabulatedFriction {
  std::shared_ptr<const ClosureInterpolant> table;
  double R_a = 0;
  std::size_t lo = 0, hi = 0;  // the table's blocks bracketing R_a, and its weight on `hi`
  double w = 0;
  double cos_theta = 1;  // the scene's slope: the solver's Fr = |u|/sqrt(h cos theta) gives u back
  double mu_b(double h, double froude) const;
};
// Throws std::invalid_argument where R_a is outside the table's roughnesses.
TabulatedFriction tabulated_friction(std::shared_ptr<const ClosureInterpolant> table, double R_a,
                                     double theta_deg);

using BasalFriction = std::variant<CoulombFriction, PouliquenForterreFriction, TabulatedFriction>;

// mu_b of whichever closure `f` holds.
inline double basal_friction(const BasalFriction& f, double h, double froude) {
  return std::visit([&](const auto& law) { return law.mu_b(h, froude); }, f);
}

}  // namespace basalt::continuum::shallow
