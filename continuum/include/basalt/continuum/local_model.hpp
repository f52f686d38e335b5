// Local models: Bagnold's profile with the Navier slip law (paper eq. 3.1 with eqs. 3.4-3.5) and
// its variant with the exponential basal layer (paper eq. 3.3, "local_basal"). See
// docs/local_model.md for the derivation of the slip split used by local_basal.
#pragma once

#include <stdexcept>
#include <string>

#include "basalt/continuum/closures.hpp"
#include "basalt/continuum/measured_wall.hpp"
#include "basalt/continuum/profile.hpp"
#include "basalt/continuum/scene.hpp"

namespace basalt::continuum {

// Where the local models take their base from: the rheometer with walls (measured_wall.hpp; the
// effective slip for `local`, the effective slip and the walls' own slip for `local_basal`; the
// paper's slip laws where the cells do not cover the base or the slope), or the paper's slip laws
// everywhere (the Navier law 3.4-3.5, and for local_basal the kinetic-theory slip ratio 3.6-3.7).
enum class LocalWall { measured, paper };

struct LocalModelParameters {
  MuIParameters mu_I{};
  PhiIParameters phi_I{};
  SlipLawParameters slip{};
  HstopParameters hstop{};
  double alpha = 0.72;        // sqrt(T) = alpha gammadot d (paper eq. 3.2)
  double beta = 1.42;         // h_b = beta d / sqrt(1 - e_n) (section 3.5)
  double slip_height = 0.5;   // z_b/d where the slip law is applied (the paper's lowest bin)
  int nodes = 201;            // mesh nodes from z = 0 to z = h
  LocalWall wall = LocalWall::measured;
  // the wall cells and their material; nullptr: stored_wall_cells(), stored_wall_cell_material()
  const std::vector<WallCellRun>* cells = nullptr;
  const WallCellMaterial* cell_material = nullptr;
};

// Thrown when the scene has no steady flow in the model (below onset, or accelerating).
class NoSteadyFlow : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The onset rules every bulk-mu(I) model shares; throws NoSteadyFlow with the reason: tan(theta)
// at or below mu_s or at or above mu_inf, h at or below the paper's h_stop(theta) (eq. 2.2, a
// necessary condition), a flat base whose Coulomb friction mu_pw cannot hold the layer.
void require_onset(const ContinuumScene& scene, const MuIParameters& mu_I,
                   const HstopParameters& hstop, double h);

enum class LocalVariant { bagnold, bagnold_basal };

ModelResult solve_local(const ContinuumScene& scene, const LocalModelParameters& p,
                        LocalVariant variant);

}  // namespace basalt::continuum
