// What every continuum model needs to know about a scene, in the continuum's own terms
// (the coupling layer maps a case file onto it; continuum/ never reads files).
#pragma once

#include "basalt/continuum/closures.hpp"

namespace basalt::continuum {

struct ContinuumScene {
  double theta_deg = 25.0;
  // Hold-up M: particle volume per unit base area, in units of d. It fixes the amount of
  // material (the DEM knows it exactly from its particle count); h follows from the model.
  double hold_up = 24.0;
  double R_a = 0.25;            // base roughness; 0 is the flat frictional plane
  double mu_pw = 0.5;           // particle-wall friction of a flat base
  double e_n_base = 0.8;        // restitution of flow-base contacts
  KineticParameters kinetic{};  // flow-flow e_n, mu_p, phi_c, the Lambda switch
};

}  // namespace basalt::continuum
