#pragma once
// A rheometer: homogeneous simple shear of the flow material at constant volume, with
// Lees-Edwards boundaries (docs/dem-simple-shear.md). No gravity, no base, no free surface: every
// grain is in the bulk, so the stresses, the granular temperature and the solid fraction are those
// of a uniform state at the imposed solid fraction and shear rate. It measures the bulk
// rheology (mu(I), phi(I), T/(gammadot d)^2, the equation of state P/(rho T) and the viscosity
// tau/(rho d sqrt(T) gammadot)) independently of the chute flows the continuum models predict.
//
// The contact laws are the chute engine's (contact_law.hpp: Hertz with viscoelastic damping,
// Mindlin with history and Coulomb sliding), evaluated one contact at a time over a half list
// found through cells: enough for the few thousand grains a rheometer needs.
//
// The box is a cube of side B, periodic in x and y. Across z the image of the box above is
// displaced by delta(t) = gammadot B t (mod B) in x and moves at +gammadot B in x: a grain that
// leaves through the top re-enters at the bottom with x - delta and v_x - gammadot B. The
// streaming velocity is u_x(z) = gammadot (z - B/2); "peculiar" means relative to it.
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "basalt/dem/params.hpp"

namespace basalt::dem {

struct SimpleShearSpec {
  double solid_fraction = 0.56;  ///< phi, held by the box volume
  double shear_rate = 20.0;      ///< gammadot [1/s]
  int particles = 2000;          ///< N
  /// The grains are inserted at random without overlap with their radii scaled down to a solid
  /// fraction of insert_fraction, then grown back to their size over strain_grow of shear.
  double insert_fraction = 0.25;
  double strain_grow = 2.0;
  double strain_develop = 8.0;   ///< strain after the growth before samples are kept
  double strain_average = 20.0;  ///< strain over which samples are kept
  double sample_strain = 0.05;   ///< strain between samples
  double dt = 1e-5;              ///< [s]
  double skin_over_d = 0.3;      ///< Verlet skin in mean diameters
  std::uint64_t seed = 1;
  DampingModel damping = DampingModel::calibrated;
};

/// One sample of the whole box (SI units; stresses compressive-positive, S = -sigma).
struct ShearSample {
  double strain = 0;
  /// S = -sigma [Pa], row-major S[3 a + b] = (1/V) [sum m v'_a v'_b + sum over contacts r_a F_b]
  /// (r from j to i, F on i): kinetic + contact. In steady shear tau = -S_xz > 0.
  double S[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  double T = 0;                      ///< granular temperature sum m |v'|^2 / (3 sum m) [m^2/s^2]
  double spin = 0;                   ///< rotational energy per unit mass, sum I w^2 / (2 sum m) [m^2/s^2]
  double contacts_per_particle = 0;  ///< 2 (touching pairs) / N
  double sliding_fraction = 0;       ///< share of the touching pairs at the Coulomb limit
  double max_overlap = 0;            ///< largest overlap / smaller radius at the sample
  double mean_peculiar_momentum[3] = {0, 0, 0};  ///< sum m v' / sum m [m/s]: 0 up to round-off
};

struct SimpleShearResult {
  double box = 0;            ///< side B [m]
  double solid_fraction = 0; ///< sum of the grains' volumes / B^3
  double mean_diameter = 0;  ///< of the grains drawn [m]
  std::uint64_t steps = 0;
  std::uint64_t rebuilds = 0;
  std::vector<ShearSample> samples;  ///< the kept samples, strain measured from the start of the run
  /// Over the kept samples, in slabs of constant z (about one mean diameter thick, the box's
  /// height split evenly): the slab's centre [m], its solid fraction (grains counted at their
  /// centres), the mass-weighted mean peculiar velocity along x [m/s] (0 where the shear is
  /// homogeneous: a band would show as a profile) and the granular temperature [m^2/s^2].
  std::vector<double> slab_z, slab_phi, slab_u, slab_T;
};

/// Runs the rheometer. `progress` (may be empty) is called with the strain reached at every
/// sample. Throws std::invalid_argument for a spec outside its ranges (the message says which),
/// std::runtime_error when an overlap exceeds a fifth of a radius (the time step or the shear rate
/// is too large for the grains' stiffness) or a value stops being finite.
SimpleShearResult run_simple_shear(const Material& material, const SimpleShearSpec& spec,
                                   const std::function<void(double strain)>& progress = {});

/// The minimum image of b seen from a in the Lees-Edwards box of side B with image offset delta:
/// writes a - b(image) to sep and returns the image row iz of b (-1, 0, +1: the box below, the
/// box itself, the box above), for a and b in the box and delta in [0, B). Exposed for the tests.
int lees_edwards_separation(const double a[3], const double b[3], double B, double delta, double sep[3]);

/// Every pair i < j of grains (centres x, y, z, radii r, all smaller than r_max) closer than
/// r_i + r_j + skin in that box, in increasing (i, j), found through cells of side at least
/// 2 r_max + skin. Exposed for the tests.
std::vector<std::pair<std::uint32_t, std::uint32_t>> lees_edwards_pairs(
    const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
    const std::vector<double>& r, double B, double delta, double skin, double r_max);

}  // namespace basalt::dem
