// The Pouliquen-Forterre (2002) basal friction law (docs/shallow-closures.md, "Closures").
#include "basalt/continuum/shallow_friction.hpp"

#include <cmath>
#include <numbers>

namespace basalt::continuum::shallow {

namespace {
double tan_deg(double deg) { return std::tan(deg * std::numbers::pi / 180.0); }
}  // namespace

// The same rational form as h_stop (closures.cpp): tan theta_stop = t1 + (t2 - t1)/(1 + h/L).
double PouliquenForterreFriction::mu_stop(double h) const {
  const double t1 = tan_deg(hstop.theta1_deg), t2 = tan_deg(hstop.theta2_deg);
  return t1 + (t2 - t1) / (h / hstop.A + 1.0);
}

double PouliquenForterreFriction::mu_start(double h) const {
  const double t1 = tan_deg(hstop.theta1_deg), t2 = tan_deg(hstop.theta2_deg);
  return tan_deg(theta3_deg) + (t2 - t1) / (h / hstop.A + 1.0);
}

double PouliquenForterreFriction::mu_dynamic(double h, double froude) const {
  const double t1 = tan_deg(hstop.theta1_deg), t2 = tan_deg(hstop.theta2_deg);
  return t1 + (t2 - t1) / (beta * h / (hstop.A * froude) + 1.0);
}

double PouliquenForterreFriction::mu_b(double h, double froude) const {
  if (froude >= beta) return mu_dynamic(h, froude);
  const double start = mu_start(h);
  if (!(froude > 0.0)) return start;
  return start + std::pow(froude / beta, gamma) * (mu_stop(h) - start);
}

}  // namespace basalt::continuum::shallow
