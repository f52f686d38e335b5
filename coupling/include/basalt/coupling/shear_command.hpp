// `basalt shear`: the DEM rheometer (homogeneous simple shear at constant volume, Lees-Edwards
// boundaries; dem/include/basalt/dem/simple_shear.hpp) run from a case file, its samples averaged
// with block errors into the bulk rheology (docs/dem-simple-shear.md).
//
// The case file: name, [particles] as in a chute case, and [shear] (docs/dem-simple-shear.md,
// "Case file"). Every problem is a CaseError naming the file, the line, the dotted key, the value
// as written and what is allowed.
//
// Outputs (each written atomically): OUT/shear.json (the inputs, the measured state and every
// bulk quantity with its standard error) and OUT/series.csv (one row per kept sample).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "basalt/coupling/block_average.hpp"
#include "basalt/coupling/case.hpp"
#include "basalt/dem/simple_shear.hpp"

namespace basalt::coupling {

struct ShearCase {
  std::string name, source;
  Case::Particles particles;
  dem::SimpleShearSpec spec;
};

ShearCase parse_shear_case(std::string_view toml_text, const std::string& source_name);
ShearCase load_shear_case(const std::string& path);

// The bulk quantities of a run, each from the block-averaged channels (value, error):
// names and order of shear_quantity_names().
struct ShearRheology {
  BlockedEstimate estimate;
  double solid_fraction = 0, box_over_d = 0, mean_diameter = 0;
};
// P = S_zz, the normal stress on the planes of constant z (the chute profiles' and the column's
// P), p_mean = trace(S)/3, tau, T [SI]; mu = tau/P; I = gammadot d/sqrt(P/rho); alpha = sqrt(T)/(gammadot d);
// P_over_rho_T = P/(rho T) (kinetic theory's f1); viscosity = tau/(rho d sqrt(T) gammadot) (f2);
// N1 = (S_xx - S_zz)/P, N2 = (S_zz - S_yy)/P (normal stress differences over P, S = -sigma, x the
// flow, z the gradient direction); asymmetry = (S_zx - S_xz)/(2 tau); contacts (per particle),
// sliding (share of contacts at the Coulomb limit), spin_over_T (rotational over translational
// fluctuation energy per mass, sum I w^2 / (3 sum m T)).
const std::vector<std::string>& shear_quantity_names();
ShearRheology shear_rheology(const dem::Material& material, const dem::SimpleShearSpec& spec,
                             const dem::SimpleShearResult& result);

int shear_command(const ShearCase& c, const std::filesystem::path& out, bool quiet);

}  // namespace basalt::coupling
