#include "flow_start.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <random>
#include <vector>

#include <fmt/format.h>

#include "basalt/continuum/profile.hpp"
#include "basalt/coupling/profile_reader.hpp"
#include "basalt/coupling/solve_command.hpp"

namespace basalt::coupling {
namespace {

// Mass coordinate of a profile from its top, M(z) = int_z^h phi dz' (trapezoids between its
// points), and the hold-up it describes: M at its lowest point plus phi there times the height
// of that point (a DEM profile's lowest bin is centred half a bin above the base).
struct MassCoordinate {
  std::vector<double> m;  // per profile point
  double hold_up = 0;
};
MassCoordinate mass_coordinate(const continuum::Profile& p) {
  MassCoordinate mc;
  mc.m.assign(p.size(), 0.0);
  for (std::size_t i = p.size() - 1; i-- > 0;)
    mc.m[i] = mc.m[i + 1] + 0.5 * (p.z[i + 1] - p.z[i]) * (p.phi[i + 1] + p.phi[i]);
  mc.hold_up = mc.m[0] + p.phi[0] * std::max(p.z[0], 0.0);
  return mc;
}

// A stored profile of hold-up M_s put onto hold-up M: points keep their fraction of the mass
// above them. Velocities follow Bagnold's scaling at a fixed slope, the shear part as M^{3/2}
// and the slip (the lowest point's velocity) as a Navier slip of fixed length, M^{1/2}; T and the
// shear rate as M and M^{1/2}. Exact for two Bagnold layers of the same slope and slip length;
// otherwise a start nearer the steady state than rest, which the run then relaxes.
continuum::Profile scaled_to_hold_up(const continuum::Profile& p, double M_s, double M) {
  continuum::Profile q = p;
  const double r = M / M_s, slip = p.u[0];
  const double shear_scale = std::pow(r, 1.5), slip_scale = std::sqrt(r);
  for (std::size_t i = 0; i < p.size(); ++i) {
    q.z[i] = p.z[i] * r;  // at fixed phi(fraction of mass), heights scale with the hold-up
    q.u[i] = slip * slip_scale + (p.u[i] - slip) * shear_scale;
    q.T[i] = p.T[i] * r;
    q.gammadot[i] = p.gammadot[i] * std::sqrt(r);
  }
  return q;
}

// Seats the profile on the particles; false, with a warning, when its impacts are too fast.
bool seat_profile(const Case& c, dem::Simulation& sim, const continuum::Profile& p, const std::string& what) {
  // The time step was checked for impacts up to max_impact_speed. Neighbours in the start state
  // approach at about gammadot d plus the difference of two fluctuations, sqrt(2 T) per
  // component; three standard deviations of that must stay within the checked range, or the
  // first steps after the start overlap particles beyond the engine's bound (the column
  // model's levitated base state, T = 53 g d on the default case, did exactly that).
  const double ug = std::sqrt(9.81 * c.particles.d);
  double v_impact = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    v_impact = std::max(v_impact, (std::abs(p.gammadot[i]) + 3.0 * std::sqrt(2.0 * std::max(p.T[i], 0.0))) * ug);
  const double v_max = sim.engine().run_spec().max_impact_speed;
  if (!(v_impact <= v_max)) {
    std::cerr << fmt::format(
        "basalt run: start from {} predicts neighbour impacts of about {:.3g} m/s (gammadot d + "
        "3 sqrt(2 T), largest over z), beyond the {:.3g} m/s the time step was checked for; "
        "starting from rest\n", what, v_impact, v_max);
    return false;
  }
  const MassCoordinate mc = mass_coordinate(p);
  std::vector<double> m_rev(mc.m.rbegin(), mc.m.rend()), u_rev(p.u.rbegin(), p.u.rend()),
      T_rev(p.T.rbegin(), p.T.rend());
  // The settled pile is denser than the flow it becomes, so each particle gets the velocity at its
  // own mass coordinate (volume of particles above it per base area, in d), not at its height.
  const auto v = sim.view();
  const std::size_t n = v.z.size();
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return v.z[a] > v.z[b]; });
  const double area_d = sim.L() * sim.W() * c.particles.d;
  std::mt19937_64 rng(c.dem.seed * 7919 + 17);
  std::normal_distribution<double> normal(0.0, 1.0);
  double above = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = order[k];
    const double vol = 4.0 / 3.0 * std::numbers::pi * std::pow(v.radius[i], 3) / area_d;
    const double m = above + 0.5 * vol;
    above += vol;
    const double u = continuum::interpolate(m_rev, u_rev, m) * ug;
    const double s = std::sqrt(std::max(continuum::interpolate(m_rev, T_rev, m), 0.0)) * ug;
    sim.engine().set_velocity(i, u + s * normal(rng), s * normal(rng), s * normal(rng));
  }
  return true;
}

}  // namespace

double hold_up_of(std::span<const double> radius, double area, double d) {
  double v = 0;
  for (double r : radius) v += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  return v / (area * d);
}

std::string start_flow(const Case& c, dem::Simulation& sim) {
  const auto v = sim.view();
  const double M = hold_up_of(v.radius, sim.L() * sim.W(), c.particles.d);
  if (c.dem.start == DemStart::profile) {
    const continuum::Profile stored = read_profile_csv(c.dem.start_profile_path).profile;
    const double M_s = mass_coordinate(stored).hold_up;
    const continuum::Profile p = scaled_to_hold_up(stored, M_s, M);
    const std::string what = fmt::format("the profile {} (hold-up {:.4g} d, scaled to {:.4g} d)",
                                         c.dem.start_profile, M_s, M);
    return seat_profile(c, sim, p, what) ? "profile" : "";
  }
  const std::string model(to_string(c.dem.start));
  Case cc = c;
  cc.continuum.hold_up_given = true;
  cc.continuum.hold_up_over_d = M;
  SolvedModel m;
  try {
    m = solve_model(cc, model);
  } catch (const continuum::NoSteadyFlow& e) {
    std::cerr << "basalt run: continuum start: model " << model << " has no steady flow (" << e.what()
              << "); starting from rest\n";
    return "";
  }
  return seat_profile(c, sim, m.result.profile, "model " + model) ? model : "";
}

}  // namespace basalt::coupling
