// Case files: reading and validating them (the quantities derived from a case and the resolved
// scene that `basalt check` prints are in case_describe.cpp). The whole file is checked before a Case is returned, so no
// DEM or continuum work ever starts on a bad scene; every problem becomes one CaseError naming
// file, line, dotted key, the value as written, and what is allowed (docs/case-format.md).
// Schema, rules and formulas: docs/case-format.md. Sections of this file:
//   CaseError and names; "did you mean"; Doc/Section (typed reads, messages); one reader per
//   table (the [continuum] tables' in case_continuum.cpp); parse_case/load_case.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "basalt/coupling/case.hpp"
#include "case_sections.hpp"
#include "toml_section.hpp"

#include "basalt/continuum/closures.hpp"
#include "basalt/dem/base.hpp"

namespace basalt::coupling {

using namespace toml_input;

namespace {
constexpr double kPi = std::numbers::pi;
}  // namespace

// ---- CaseError -----------------------------------------------------------------------------

namespace {
std::string compose(const std::string& file, int line, int column, const std::string& key,
                    const std::string& value, const std::string& problem) {
  std::string where = file;
  if (line > 0) where += fmt::format(":{}", line);
  if (line > 0 && column > 0) where += fmt::format(":{}", column);
  if (key.empty()) return fmt::format("{}: {}", where, problem);
  return fmt::format("{}: {} = {}: {}", where, key, value, problem);
}
}  // namespace

CaseError::CaseError(std::string file, int line, int column, std::string key, std::string value,
                     std::string problem)
    : std::runtime_error(compose(file, line, column, key, value, problem)),
      file_(std::move(file)),
      line_(line),
      column_(column),
      key_(std::move(key)),
      value_(std::move(value)),
      problem_(std::move(problem)) {}

std::string_view to_string(BaseKind k) {
  switch (k) {
    case BaseKind::flat: return "flat";
    case BaseKind::lattice: return "lattice";
    case BaseKind::random: return "random";
  }
  return "?";
}
std::string_view to_string(RoughnessInput g) {
  switch (g) {
    case RoughnessInput::none: return "none";
    case RoughnessInput::spacing: return "spacing";
    case RoughnessInput::roughness: return "roughness";
    case RoughnessInput::areal_density: return "areal_density";
  }
  return "?";
}
std::string_view to_string(ContinuumModel m) {
  switch (m) {
    case ContinuumModel::local: return "local";
    case ContinuumModel::local_basal: return "local_basal";
    case ContinuumModel::column: return "column";
    case ContinuumModel::nonlocal: return "nonlocal";
  }
  return "?";
}
std::string_view to_string(DemStart s) {
  switch (s) {
    case DemStart::rest: return "rest";
    case DemStart::column: return "column";
    case DemStart::local: return "local";
    case DemStart::nonlocal: return "nonlocal";
    case DemStart::profile: return "profile";
    case DemStart::state: return "state";
  }
  return "?";
}

std::string_view to_string(SnapshotFormat f) {
  switch (f) {
    case SnapshotFormat::vtu: return "vtu";
    case SnapshotFormat::lammps: return "lammps";
  }
  return "?";
}

namespace {

// A value outside the physical range of a dry granular material (dem::MaterialLimits, shared
// with the engine) is refused with the range and its reason.
double in_range(const Section& s, std::string_view key, double x, double lo, double hi,
                std::string_view unit, std::string_view reason) {
  if (!(x >= lo && x <= hi))
    s.fail(key, fmt::format("must be in [{:g}, {:g}]{} ({})", lo, hi,
                            unit.empty() ? "" : fmt::format(" {}", unit), reason));
  return x;
}
double restitution(const Section& s, std::string_view key, double x) {
  if (!(x > 0 && x <= 1))
    s.fail(key, "must be in (0, 1] (a normal coefficient of restitution; 0 would be perfectly "
                "plastic, > 1 creates energy)");
  return x;
}

// Smallest periodic box side, in d: a particle is at most 1.5 d across (s < 0.5), so below 3 d
// it could touch the same neighbour through two periodic images.
constexpr double kMinBoxOverD = 3.0;

// ---- sections ------------------------------------------------------------------------------

Case::Particles read_particles(const Section& s) {
  s.only({"d", "size_spread", "density", "youngs_modulus", "poisson_ratio", "restitution",
          "friction"});
  Case::Particles p;
  using Limits = dem::MaterialLimits;
  p.d = positive(s, "d", s.required_number("d", "mean particle diameter d in m, > 0"), "m");
  in_range(s, "d", p.d, Limits::d_min, Limits::d_max, "m", Limits::d_reason);
  if (auto x = s.number("size_spread")) {
    if (!(*x >= 0 && *x < 0.5))
      s.fail("size_spread", "must be in [0, 0.5) (diameters are uniform in [(1-s)d, (1+s)d])");
    p.size_spread = *x;
  }
  p.density = positive(s, "density", s.required_number("density", "particle density in kg/m^3"),
                       "kg/m^3");
  in_range(s, "density", p.density, Limits::density_min, Limits::density_max, "kg/m^3",
           Limits::density_reason);
  p.youngs_modulus = positive(
      s, "youngs_modulus", s.required_number("youngs_modulus", "Young's modulus E in Pa"), "Pa");
  in_range(s, "youngs_modulus", p.youngs_modulus, Limits::E_min, Limits::E_max, "Pa",
           Limits::E_reason);
  p.poisson_ratio = s.required_number("poisson_ratio", "Poisson's ratio nu in (-1, 0.5)");
  if (!(p.poisson_ratio > -1 && p.poisson_ratio < 0.5))
    s.fail("poisson_ratio", "must be in (-1, 0.5) (the range of a stable isotropic solid)");
  p.restitution = restitution(
      s, "restitution", s.required_number("restitution", "flow-flow normal restitution e_n in (0, 1]"));
  p.friction = non_negative(s, "friction",
                            s.required_number("friction", "interparticle friction mu_p >= 0"),
                            " (a Coulomb friction coefficient)");
  in_range(s, "friction", p.friction, 0.0, Limits::friction_max, "", Limits::friction_reason);
  return p;
}

// The base: which geometry key was given decides the others (docs/case-format.md, [base]).
Case::Base read_base(const Section& s) {
  s.only({"kind", "size_ratio", "spacing", "roughness", "areal_density", "wall_friction",
          "restitution", "stretch"});
  if (s.has("stretch") && s.string("kind").value_or("") != "lattice")
    s.fail("stretch", "only for a lattice base (a second lattice stretch along x)");
  Case::Base b;
  const auto kind = s.string("kind");
  if (!kind) s.fail_missing("kind", "base kind, one of \"flat\", \"lattice\", \"random\"");
  if (*kind == "flat") {
    b.kind = BaseKind::flat;
  } else if (*kind == "lattice") {
    b.kind = BaseKind::lattice;
  } else if (*kind == "random") {
    b.kind = BaseKind::random;
  } else {
    std::string problem = "must be one of \"flat\", \"lattice\", \"random\"";
    if (auto c = closest(*kind, {"flat", "lattice", "random"}))
      problem += fmt::format("; did you mean \"{}\"?", *c);
    s.fail("kind", problem);
  }
  if (auto x = s.number("wall_friction")) {
    b.wall_friction = non_negative(s, "wall_friction", *x, " (a Coulomb friction coefficient)");
    in_range(s, "wall_friction", b.wall_friction, 0.0, dem::MaterialLimits::friction_max, "",
             dem::MaterialLimits::friction_reason);
  }
  if (auto x = s.number("restitution")) b.restitution = restitution(s, "restitution", *x);

  if (b.kind == BaseKind::flat) {
    for (auto key : {"size_ratio", "spacing", "roughness", "areal_density"})
      if (s.has(key))
        s.fail(key, "not allowed for a flat base (a flat base is a frictional plane without base "
                    "particles; its R_a is 0)");
    return b;
  }

  // Lattice and random bases are made of particles of diameter d_b = d / r.
  const double r = positive(s, "size_ratio",
                            s.required_number("size_ratio", fmt::format("size ratio r = d/d_b > 0 "
                                                                        "for a {} base", *kind)),
                            "");
  b.size_ratio = r;
  const double ra_min = lattice_roughness(0.0, r);  // touching base particles, densest packing

  // Exactly one of two geometry keys; both given is refused at the later one.
  auto exactly_one = [&](std::string_view k1, std::string_view k2) -> std::string_view {
    const bool h1 = s.has(k1), h2 = s.has(k2);
    if (h1 && h2) {
      const bool second_is_k2 = s.line_of_key(k2) >= s.line_of_key(k1);
      const std::string_view later = second_is_k2 ? k2 : k1, earlier = second_is_k2 ? k1 : k2;
      s.fail(later, fmt::format("give exactly one of {} and {} for a {} base ({} is on line {})",
                                s.dotted(k1), s.dotted(k2), *kind, s.dotted(earlier),
                                s.line_of_key(earlier)));
    }
    if (!h1 && !h2)
      s.fail_missing(k1, fmt::format("exactly one of {} and {} for a {} base", s.dotted(k1),
                                     s.dotted(k2), *kind));
    return h1 ? k1 : k2;
  };

  if (b.kind == BaseKind::lattice) {
    if (s.has("areal_density"))
      s.fail("areal_density", "only for a random base; a lattice is set by spacing or roughness");
    const double eps_max = max_lattice_spacing(r);
    if (eps_max < 0)
      s.fail("size_ratio", fmt::format("must be >= {:.6g} for a lattice base (with smaller r even "
                                       "touching base particles give R_a = {:.4g} > 1: flowing "
                                       "particles fill the base voids)",
                                       2.0 / std::numbers::sqrt3 - 1.0, ra_min));
    if (exactly_one("spacing", "roughness") == "spacing") {
      const double eps = *s.number("spacing");
      if (eps < 0)
        s.fail("spacing", "must be >= 0 (a negative spacing overlaps the base particles)");
      if (eps > eps_max)
        s.fail("spacing", fmt::format("must be in [0, {:.6g}] for size_ratio r = {} (eps <= "
                                      "(sqrt3/2)(1+r) - 1; this spacing gives R_a = {:.6g} > 1: "
                                      "flowing particles fill the base voids)",
                                      eps_max, r, lattice_roughness(eps, r)));
      b.given = RoughnessInput::spacing;
      b.spacing = eps;
      b.roughness = lattice_roughness(eps, r);
    } else {
      const double ra = *s.number("roughness");
      if (!(ra > 0 && ra <= 1))
        s.fail("roughness", "must be in (0, 1] (R_a > 1 means flowing particles fill the base "
                            "voids; R_a = 0 is kind = \"flat\")");
      if (ra < ra_min * (1 - 1e-12))
        s.fail("roughness", fmt::format("must be in [{:.6g}, 1] for a lattice with size_ratio r = "
                                        "{} (lower R_a needs eps < 0: overlapping base particles)",
                                        ra_min, r));
      b.given = RoughnessInput::roughness;
      b.roughness = ra;
      b.spacing = std::max(0.0, lattice_spacing(ra, r));
    }
    b.areal_density = lattice_areal_density(b.spacing);
    if (s.has("stretch")) {
      const Section st = s.table("stretch", true, "");
      st.only({"from_x_over_d", "roughness"});
      b.second_from_over_d = positive(
          st, "from_x_over_d",
          st.required_number("from_x_over_d", "where the second stretch begins, in d along x (< flow.L_over_d)"),
          "d");
      const double ra2 = st.required_number("roughness", "R_a of the second stretch, in (0, 1]");
      if (!(ra2 >= ra_min * (1 - 1e-12) && ra2 <= 1))
        st.fail("roughness", fmt::format("must be in [{:.6g}, 1] for a lattice with size_ratio r = {}", ra_min, r));
      b.second_roughness = ra2;
    }
    return b;
  }

  // Random base: mean R_a = 1 / (2 n A_m) over the periodic Delaunay triangulation.
  if (s.has("spacing"))
    s.fail("spacing", "only for a lattice base; a random base is set by areal_density or roughness");
  // The densest random base the generator makes (dem/src/base.cpp): coverage 0.7.
  const double n_max = dem::kRandomBaseMaxCoverage / (kPi / 4.0);
  const double ra_min_random = min_random_roughness(r);
  const double n_min = random_areal_density(1.0, r);
  if (exactly_one("areal_density", "roughness") == "areal_density") {
    const double n = *s.number("areal_density");
    if (!(n > 0 && n <= n_max * (1 + 1e-12)))
      s.fail("areal_density", fmt::format("must be in (0, {:.6g}] base particles per d_b^2 (coverage "
                                          "{}: the densest random base basalt generates; denser "
                                          "bases are lattices)",
                                          n_max, dem::kRandomBaseMaxCoverage));
    if (n < n_min * (1 - 1e-12))
      s.fail("areal_density",
             fmt::format("must be >= {:.6g} per d_b^2 for size_ratio r = {} (sparser bases have "
                         "mean R_a = {:.6g} > 1: flowing particles fill the base voids)",
                         n_min, r, random_roughness(n, r)));
    b.given = RoughnessInput::areal_density;
    b.areal_density = n;
    b.roughness = random_roughness(n, r);
  } else {
    const double ra = *s.number("roughness");
    if (!(ra > 0 && ra <= 1))
      s.fail("roughness", "must be in (0, 1] (R_a > 1 means flowing particles fill the base "
                          "voids; R_a = 0 is kind = \"flat\")");
    if (ra < ra_min_random * (1 - 1e-12))
      s.fail("roughness", fmt::format("must be in [{:.6g}, 1] for a random base with size_ratio r = "
                                      "{} (a lower mean R_a needs a coverage above {}, the densest "
                                      "random base basalt generates; use a lattice)",
                                      ra_min_random, r, dem::kRandomBaseMaxCoverage));
    b.given = RoughnessInput::roughness;
    b.roughness = ra;
    b.areal_density = random_areal_density(ra, r);
  }
  // The lattice of the same number density: its eps gives the random base's mean psi.
  b.spacing = std::max(0.0, lattice_spacing(b.roughness, r));
  return b;
}

Case::Flow read_flow(const Section& s) {
  s.only({"theta_deg", "H_over_d", "L_over_d", "W_over_d", "release"});
  Case::Flow f;
  f.theta_deg = s.required_number("theta_deg", "slope angle in degrees, 0 < theta_deg < 90");
  if (!(f.theta_deg > 0 && f.theta_deg < 90))
    s.fail("theta_deg", "must be in (0, 90) degrees (0 is a horizontal plane, 90 a vertical wall)");
  f.H_over_d = positive(s, "H_over_d",
                        s.required_number("H_over_d", "fill thickness H/d > 0"), "flow thickness");
  for (auto [key, target] : {std::pair{"L_over_d", &f.L_over_d}, std::pair{"W_over_d", &f.W_over_d}}) {
    if (auto x = s.number(key)) {
      if (!(*x >= kMinBoxOverD))
        s.fail(key, fmt::format("must be >= {} (a narrower periodic box lets a particle touch the "
                                "same neighbour through two images)",
                                kMinBoxOverD));
      *target = *x;
    }
  }
  if (s.has("release")) {
    const Section r = s.table("release", true, "");
    r.only({"from_x_over_d", "to_x_over_d", "outflow_from_over_d", "t_end", "stop_ke"});
    auto& rel = f.release;
    rel.from_x_over_d = r.required_number("from_x_over_d", "start of the block along x, in d (>= 2)");
    rel.to_x_over_d = r.required_number("to_x_over_d", "end of the block along x, in d");
    rel.outflow_from_over_d = r.required_number("outflow_from_over_d", "where particles leave the box, in d");
    rel.t_end = positive(r, "t_end", r.required_number("t_end", "duration after the release in s"), "s");
    if (!(rel.from_x_over_d >= 2))
      r.fail("from_x_over_d", "must be >= 2 (an empty stretch upstream keeps the block off the periodic seam)");
    if (!(rel.to_x_over_d >= rel.from_x_over_d + 3))
      r.fail("to_x_over_d", fmt::format("must be >= from_x_over_d + 3 = {} (a block at least 3 d long)",
                                        rel.from_x_over_d + 3));
    if (!(rel.outflow_from_over_d > rel.to_x_over_d && rel.outflow_from_over_d <= f.L_over_d - 5))
      r.fail("outflow_from_over_d", fmt::format("must lie after the block and at least 5 d before the end of "
                                                "the box: in ({}, {}]", rel.to_x_over_d, f.L_over_d - 5));
    if (auto x = r.number("stop_ke")) rel.stop_ke = positive(r, "stop_ke", *x, "KE / (N m g d)");
  }
  return f;
}

// A size spread lets the smallest flow spheres through a lattice that holds the mean one
// (R_a <= 1 is the condition for the mean sphere). The DEM refuses the same scene; this says so
// at `basalt check` time, naming the key.
void check_lattice_holds_smallest_sphere(const Section& particles_section, const Case::Particles& p,
                                         const Case::Base& b) {
  if (b.kind != BaseKind::lattice) return;
  const double d_pass = dem::lattice_hole_passage_diameter(p.d / b.size_ratio, b.spacing);
  const double d_min = (1.0 - p.size_spread) * p.d;
  if (d_min > d_pass) return;
  const std::string problem = fmt::format(
      "the smallest flow spheres (diameter (1 - size_spread) d = {:.4g} m) fall through the holes "
      "of the [base] lattice (r = {}, epsilon = {:.6g}, R_a = {:.4g}: a sphere of diameter up to "
      "{:.4g} m passes); size_spread must be < {:.4g} for this base",
      d_min, b.size_ratio, b.spacing, b.roughness, d_pass, 1.0 - d_pass / p.d);
  if (particles_section.has("size_spread")) particles_section.fail("size_spread", problem);
  particles_section.fail_default("size_spread", fmt::format("{}", p.size_spread),
                                 particles_section.line(), problem);
}

Case::Output read_output(const Section& s, const Case::Flow& flow, const Case::Dem& dem) {
  s.only({"bin_over_d", "kernel_width_over_d", "snapshot_interval", "snapshot_format",
          "snapshot_base", "plot", "fields_bin_over_d", "fields_interval", "fields_stress"});
  Case::Output o;
  if (auto x = s.number("bin_over_d")) {
    if (!(*x > 0 && *x <= flow.H_over_d))
      s.fail("bin_over_d", fmt::format("must be in (0, flow.H_over_d] = (0, {}]", flow.H_over_d));
    o.bin_over_d = *x;
  }
  if (auto x = s.number("kernel_width_over_d"))
    o.kernel_width_over_d = non_negative(s, "kernel_width_over_d", *x, " (0 = slab binning only)");
  if (auto x = s.number("snapshot_interval")) {
    o.snapshot_interval = non_negative(s, "snapshot_interval", *x, " s (0 = no snapshots)");
    if (*x > 0 && *x < dem.dt) s.fail("snapshot_interval", fmt::format("must be 0 or >= dem.dt = {} s", dem.dt));
  }
  if (auto f = s.string("snapshot_format")) {
    if (*f == "vtu") {
      o.snapshot_format = SnapshotFormat::vtu;
    } else if (*f == "lammps") {
      o.snapshot_format = SnapshotFormat::lammps;
    } else {
      s.fail("snapshot_format", "must be \"vtu\" (ParaView) or \"lammps\" (LAMMPS dump, OVITO)");
    }
  }
  if (auto b = s.boolean("snapshot_base")) o.snapshot_base = *b;
  if (auto b = s.boolean("plot")) o.plot = *b;
  if (flow.release.present()) o.fields_bin_over_d = 2.0;  // a release's results are its fields
  if (auto x = s.number("fields_bin_over_d")) {
    o.fields_bin_over_d = non_negative(s, "fields_bin_over_d", *x, " (0 = no fields.csv)");
    if (*x > 0 && !(*x >= 1 && *x <= flow.L_over_d))
      s.fail("fields_bin_over_d", fmt::format("must be 0 or in [1, flow.L_over_d] = [1, {}] (bins of x "
                                              "at least a grain wide)", flow.L_over_d));
  }
  if (auto x = s.number("fields_interval")) {
    if (!(*x >= dem.sample_interval && *x <= 1e4))
      s.fail("fields_interval", fmt::format("must be in [dem.sample_interval, 1e4] = [{}, 1e4] s", dem.sample_interval));
    o.fields_interval = *x;
  }
  if (auto b = s.boolean("fields_stress")) {
    if (*b && !(o.fields_bin_over_d > 0))
      s.fail("fields_stress", "needs output.fields_bin_over_d > 0 (its bins are those of fields.csv)");
    // a contact's branch (at most the largest diameter, (1 + size_spread) d < 1.5 d) must not
    // cross two bin faces
    if (*b && o.fields_bin_over_d < 1.5)
      s.fail("fields_stress", fmt::format("needs output.fields_bin_over_d >= 1.5 (it is {}): a contact's branch "
                                          "must not cross two bin faces", o.fields_bin_over_d));
    o.fields_stress = *b;
  }
  return o;
}

std::vector<double> number_array(const Section& s, std::string_view key, double lo, double hi,
                                 std::string_view range) {
  std::vector<double> out;
  if (const toml::array* a = s.array(key, "numbers")) {
    for (const auto& e : *a) {
      double x;
      if (auto i = e.as_integer()) {
        x = static_cast<double>(i->get());
      } else if (auto f = e.as_floating_point()) {
        x = f->get();
      } else {
        s.fail(key, fmt::format("must be an array of numbers, found {}", type_name(e)));
      }
      if (!(x > lo && x < hi)) s.fail(key, fmt::format("every entry must be in {}", range));
      out.push_back(x);
    }
  }
  return out;
}

Case::Hstop read_hstop(const Section& s, const Case::Flow& flow, const Case::Dem& dem) {
  s.only({"hold_time", "step_deg", "ke_negligible", "trend_tolerance"});
  Case::Hstop h;
  if (auto x = s.number("hold_time")) {
    // the hold's trend is fitted over its second half: at least 3 samples there
    if (!(*x >= 6 * dem.sample_interval))
      s.fail("hold_time", fmt::format("must be >= 6 dem.sample_interval = {:.6g} s (the trend is "
                                      "fitted over the hold's second half)", 6 * dem.sample_interval));
    h.hold_time = *x;
  }
  if (auto x = s.number("step_deg")) {
    if (!(*x > 0 && *x < flow.theta_deg))
      s.fail("step_deg", fmt::format("must be in (0, flow.theta_deg = {:.6g})", flow.theta_deg));
    h.step_deg = *x;
  }
  if (auto x = s.number("ke_negligible")) {
    if (!(*x > 0 && *x < 1)) s.fail("ke_negligible", "must be in (0, 1) (kinetic energy per particle in m g d)");
    h.ke_negligible = *x;
  }
  if (auto x = s.number("trend_tolerance")) {
    if (!(*x > 0 && *x < 1)) s.fail("trend_tolerance", "must be in (0, 1)");
    h.trend_tolerance = *x;
  }
  return h;
}

Case::Series read_series(const Section& s) {
  s.only({"name", "row", "table_R_a", "H_over_d", "theta_deg", "note"});
  Case::Series r;
  if (auto x = s.string("name")) r.name = *x;
  if (auto x = s.string("row")) r.row = *x;
  if (auto x = s.number("table_R_a")) {
    if (!(*x >= 0 && *x <= 1)) s.fail("table_R_a", "must be in [0, 1]");
    r.table_R_a = *x;
  }
  r.H_over_d = number_array(s, "H_over_d", 0, std::numeric_limits<double>::infinity(), "(0, inf)");
  r.theta_deg = number_array(s, "theta_deg", 0, 90, "(0, 90)");
  if (auto x = s.string("note")) r.note = *x;
  return r;
}


}  // namespace

Case::Particles case_sections::read_particles_section(const Section& s) { return read_particles(s); }
Case::Base case_sections::read_base_section(const Section& s) { return read_base(s); }

namespace {

// Puts an override (dotted key, TOML value text) into the parsed file, creating its tables.
void apply_override(toml::table& root, const std::string& source, const CaseOverride& o) {
  auto refuse = [&](const std::string& why) {
    throw CaseError(source + " (override)", 0, 0, o.key, o.value, why);
  };
  if (o.key.empty() || o.key.front() == '.' || o.key.back() == '.' ||
      o.key.find("..") != std::string::npos)
    refuse("an override key is a dotted path such as flow.theta_deg");
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + o.value);
  } catch (const toml::parse_error& e) {
    refuse(fmt::format("not a TOML value ({})", e.description()));
  }
  toml::table* t = &root;
  std::size_t start = 0;
  for (std::size_t dot = o.key.find('.'); dot != std::string::npos; dot = o.key.find('.', start)) {
    const std::string part = o.key.substr(start, dot - start);
    toml::node* n = t->get(part);
    if (!n) n = &t->insert_or_assign(part, toml::table{}).first->second;
    if (!n->is_table()) refuse(fmt::format("'{}' is a value in the file, not a table", part));
    t = n->as_table();
    start = dot + 1;
  }
  t->insert_or_assign(o.key.substr(start), std::move(*parsed.get("v")));
}

Case read_case(const toml::table& root, const Doc& doc, const std::string& source_name) {
  const Section top(doc, &root, "", 1);
  if (root.empty())
    throw CaseError(source_name, 1, 0, "name", "(missing)",
                    "the case file is empty; a case needs at least name, [particles], [base] and "
                    "[flow] (see docs/case-format.md)");
  if (top.has("shear") && !top.has("flow"))
    top.fail("shear", "this is a rheometer case (docs/dem-simple-shear.md): `basalt shear` reads it; a chute case "
                      "has [base] and [flow] instead");
  if (top.has("wall_shear") && !top.has("flow"))
    top.fail("wall_shear", "this is a case of the rheometer with walls (docs/dem-wall-shear.md): `basalt wall-shear` "
                           "reads it; a chute case has [flow] instead");
  top.only({"name", "particles", "base", "flow", "dem", "continuum", "output", "hstop", "series"});

  Case c;
  c.source = source_name;
  const auto name = top.string("name");
  if (!name) top.fail_missing("name", "the case name, a non-empty string");
  if (name->empty()) top.fail("name", "must be a non-empty string");
  c.name = *name;

  const Section particles = top.table("particles", true, "table [particles] (d, density, ...)");
  c.particles = read_particles(particles);
  c.base = read_base(top.table("base", true, "table [base] with kind = \"flat\" | \"lattice\" | "
                                             "\"random\""));
  check_lattice_holds_smallest_sphere(particles, c.particles, c.base);
  c.flow = read_flow(top.table("flow", true, "table [flow] with theta_deg and H_over_d"));
  if (c.base.second_from_over_d > 0 && !(c.base.second_from_over_d <= c.flow.L_over_d - 3))
    top.table("base", true, "").table("stretch", true, "")
        .fail("from_x_over_d", fmt::format("must leave at least 3 d of the box to the second stretch "
                                           "(flow.L_over_d = {})", c.flow.L_over_d));
  c.dem = case_sections::read_dem(top.table("dem", false, ""), particles, c.particles);
  c.continuum = case_sections::read_continuum(top.table("continuum", false, ""), c.flow);
  c.output = read_output(top.table("output", false, ""), c.flow, c.dem);
  c.hstop = read_hstop(top.table("hstop", false, ""), c.flow, c.dem);
  c.series = read_series(top.table("series", false, ""));
  case_sections::check_run_cost(top.table("dem", false, ""), top.table("flow", true, ""), c);
  return c;
}

}  // namespace

Case parse_case(std::string_view toml_text, const std::string& source_name,
                const std::vector<CaseOverride>& overrides) {
  Doc doc{source_name, split_lines(toml_text)};
  toml::table root = parse_document(toml_text, source_name);
  for (const auto& o : overrides) apply_override(root, source_name, o);
  try {
    return read_case(root, doc, source_name);
  } catch (const CaseError& e) {
    // A refused override is named as such: its value is not on any line of the file.
    for (const auto& o : overrides)
      if (e.key() == o.key)
        throw CaseError(source_name + " (override)", 0, 0, e.key(), o.value, e.problem());
    throw;
  }
}

Case load_case(const std::string& path, const std::vector<CaseOverride>& overrides) {
  return parse_case(toml_input::read_input_file(path), path, overrides);
}


}  // namespace basalt::coupling
