// The flow a DEM run starts from after its fill (docs/dem-protocols.md, "Starting from a flow"): a continuum
// model's steady profile, or a stored profile (a steady DEM run of a neighbouring case) scaled to
// this run's hold-up. Internal to coupling/src/commands.
#pragma once

#include <span>
#include <string>

#include "basalt/coupling/case.hpp"
#include "basalt/dem/simulation.hpp"

namespace basalt::coupling {

// Exact hold-up of the flow particles: particle volume per base area, in units of d.
double hold_up_of(std::span<const double> radius, double area, double d);

// Gives every flow particle the velocity of c.dem.start's profile at its own mass coordinate,
// with Gaussian fluctuations of the profile's T. Returns what was used ("column", ...,
// "profile"), or "" (the flow stays at rest, with a warning on stderr giving the reason) when the
// model has no steady flow here or the profile implies impacts faster than the time step allows.
std::string start_flow(const Case& c, dem::Simulation& sim);

}  // namespace basalt::coupling
