// The [continuum] tables of a case file: the models, the hold-up, the local models' constants,
// the kinetic closures' phi_c, the column's base condition and numerics, the nonlocal closure
// (docs/case-format.md). Read through toml_section.hpp's Section like every other table.
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "case_sections.hpp"

namespace basalt::coupling::case_sections {

using namespace toml_input;

namespace {

Case::ColumnNumerics read_column(const Section& s, double hold_up) {
  s.only({"mesh_density", "max_nodes", "tolerance", "m_eps", "base_condition", "base_energy",
          "frictional_base_restitution", "correlation_length_floor"});
  Case::ColumnNumerics c;
  if (auto b = s.string("base_condition")) {
    if (*b == "energy_flux")
      c.base_condition = continuum::BaseCondition::energy_flux;
    else if (*b == "calibrated_wall")
      c.base_condition = continuum::BaseCondition::calibrated_wall;
    else
      s.fail("base_condition", "must be \"calibrated_wall\" (default: the wall state measured on the DEM) or "
                               "\"energy_flux\" (slip law and base energy flux)");
  }
  if (auto e = s.string("base_energy")) {
    if (*e == "reconstructed_richman")
      c.base_energy = continuum::BaseEnergyModel::reconstructed_richman;
    else if (*e == "maxwellian_bumpy")
      c.base_energy = continuum::BaseEnergyModel::maxwellian_bumpy;
    else
      s.fail("base_energy", "must be \"reconstructed_richman\" (default) or \"maxwellian_bumpy\" "
                            "(the bumpy-base energy condition; the flat base always uses Jenkins-Louge)");
  }
  if (auto b = s.boolean("frictional_base_restitution")) c.frictional_base_restitution = *b;
  if (auto b = s.boolean("correlation_length_floor")) c.correlation_length_floor = *b;
  if (c.base_condition != continuum::BaseCondition::energy_flux)
    for (const char* key : {"base_energy", "frictional_base_restitution"})
      if (s.has(key))
        s.fail(key, "applies to base_condition = \"energy_flux\" only (the calibrated wall imposes the "
                    "wall state; set base_condition = \"energy_flux\" to use it)");
  if (auto x = s.number("mesh_density")) {
    if (!(*x > 0 && *x <= 100)) s.fail("mesh_density", "must be in (0, 100]");
    c.mesh_density = *x;
  }
  if (auto i = s.integer("max_nodes")) {
    if (*i < 10 || *i > 1000000) s.fail("max_nodes", "must be an integer in [10, 1000000]");
    c.max_nodes = static_cast<int>(*i);
  }
  if (auto x = s.number("tolerance")) {
    if (!(*x > 0 && *x <= 1e-2)) s.fail("tolerance", "must be in (0, 0.01] (scaled residual norm)");
    c.tolerance = *x;
  }
  if (auto x = s.number("m_eps")) {
    if (!(*x > 0 && *x < 0.01 * hold_up))
      s.fail("m_eps", fmt::format("must be in (0, hold_up/100) = (0, {:.6g}) (free-surface cutoff "
                                  "in the mass coordinate)", 0.01 * hold_up));
    c.m_eps = *x;
  }
  return c;
}

// [continuum.nonlocal]: the closure constants of the nonlocal model (nonlocal_model.hpp).
continuum::NonlocalClosure read_nonlocal(const Section& s) {
  s.only({"A", "wall_slip_factor", "critical_roughness", "wall_fluidity_rough", "wall_fluidity_slip"});
  continuum::NonlocalClosure c;
  if (auto x = s.number("A")) c.A = positive(s, "A", *x, "nonlocal amplitude: xi = A d / sqrt(mu - mu_s)");
  if (auto x = s.number("wall_slip_factor"))
    c.wall_slip_factor = non_negative(s, "wall_slip_factor", *x,
                                      " (wall slip length over the paper's flat-base slip length l_s0)");
  if (auto x = s.number("critical_roughness"))
    c.critical_roughness = positive(s, "critical_roughness", *x, "R_a from which the base does not slip");
  if (auto x = s.number("wall_fluidity_rough"))
    c.wall_fluidity_rough = positive(s, "wall_fluidity_rough", *x, "g(0)/g_loc(0) of a base that does not slip");
  if (auto x = s.number("wall_fluidity_slip")) c.wall_fluidity_slip = *x;
  if (!(c.wall_fluidity_rough + c.wall_fluidity_slip > 0))
    s.fail(s.has("wall_fluidity_slip") ? "wall_fluidity_slip" : "wall_fluidity_rough",
           fmt::format("wall_fluidity_rough + wall_fluidity_slip must be > 0 (the flat base's wall "
                       "fluidity ratio), got {} + {}", c.wall_fluidity_rough, c.wall_fluidity_slip));
  return c;
}

}  // namespace

Case::Continuum read_continuum(const Section& s, const Case::Flow& flow) {
  s.only({"models", "hold_up_over_d", "alpha", "beta", "berzi_lambda", "kinetic_phi_c", "local_wall", "nonlocal_wall", "column",
          "nonlocal"});
  Case::Continuum c;
  const std::initializer_list<std::string_view> names = {"local", "local_basal", "column", "nonlocal"};
  std::string allowed;  // "local", "local_basal", ... as to_string() spells them
  for (auto n : names) allowed += fmt::format("{}\"{}\"", allowed.empty() ? "" : ", ", n);
  if (const toml::array* a = s.array("models", "model names")) {
    if (a->empty()) s.fail("models", "must name at least one of " + allowed);
    c.models.clear();
    for (const auto& e : *a) {
      const auto* str = e.as_string();
      if (!str) s.fail("models", fmt::format("must be an array of strings, found {}", type_name(e)));
      const std::string& m = str->get();
      std::optional<ContinuumModel> model;
      for (auto k : {ContinuumModel::local, ContinuumModel::local_basal, ContinuumModel::column,
                     ContinuumModel::nonlocal})
        if (to_string(k) == m) model = k;
      if (!model) {
        std::string problem = fmt::format("unknown model \"{}\": allowed {}", m, allowed);
        if (auto g = closest(m, names)) problem += fmt::format("; did you mean \"{}\"?", *g);
        s.fail("models", problem);
      }
      if (std::find(c.models.begin(), c.models.end(), *model) != c.models.end())
        s.fail("models", fmt::format("lists \"{}\" twice", m));
      c.models.push_back(*model);
    }
  }
  if (auto x = s.number("hold_up_over_d")) {
    c.hold_up_given = true;
    c.hold_up_over_d = positive(s, "hold_up_over_d", *x, "particle volume per base area / d");
  } else {
    c.hold_up_over_d = kFillPacking * flow.H_over_d;
  }
  if (auto x = s.number("alpha")) c.alpha = positive(s, "alpha", *x, "");
  if (auto x = s.number("beta")) c.beta = positive(s, "beta", *x, "");
  if (auto b = s.boolean("berzi_lambda")) c.berzi_lambda = *b;
  if (auto w = s.string("local_wall")) {
    if (*w == "measured") c.local_wall = continuum::LocalWall::measured;
    else if (*w == "paper") c.local_wall = continuum::LocalWall::paper;
    else s.fail("local_wall", "must be \"measured\" (the rheometer with walls' effective slip, docs/local_model.md) or "
                              "\"paper\" (the paper's slip law, eqs. 3.4-3.5)");
  }
  if (auto w = s.string("nonlocal_wall")) {
    if (*w == "measured") c.nonlocal_wall = continuum::NonlocalWallSource::measured;
    else if (*w == "calibrated") c.nonlocal_wall = continuum::NonlocalWallSource::calibrated;
    else s.fail("nonlocal_wall", "must be \"measured\" (the rheometer with walls, docs/nonlocal_model.md) or "
                                 "\"calibrated\" (the closure fitted to the 25 deg chute runs)");
  }
  if (auto x = s.number("kinetic_phi_c")) {
    if (!(*x > 0.5 && *x < 0.64))
      s.fail("kinetic_phi_c", "must be in (0.5, 0.64): the jamming volume fraction of the kinetic-theory "
                              "closures lies between the dense flows' phi and random close packing (0.64)");
    c.kinetic_phi_c = *x;
  }
  c.column = read_column(s.table("column", false, ""), c.hold_up_over_d);
  c.nonlocal = read_nonlocal(s.table("nonlocal", false, ""));
  return c;
}

}  // namespace basalt::coupling::case_sections
