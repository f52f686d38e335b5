// Depth-averaged scene files (shallow_case.hpp; schema in docs/shallow.md, "Case file").
#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "basalt/coupling/shallow_case.hpp"
#include "toml_section.hpp"

namespace basalt::coupling {

namespace shallow = continuum::shallow;

namespace {

// Every table is read through the chute cases' Section: the same messages, the same checks.
using Table = toml_input::Section;
using toml_input::non_negative;
using toml_input::positive;

// ---- sections ------------------------------------------------------------------------------

shallow::Boundary read_end(const Table& domain, std::string_view key, const Table& inflow) {
  const auto word = domain.string(key);
  if (!word) domain.fail(key, "required: \"periodic\", \"wall\", \"outflow\" or \"inflow\"");
  shallow::Boundary b;
  if (*word == "periodic") {
    b.kind = shallow::BoundaryKind::periodic;
  } else if (*word == "wall") {
    b.kind = shallow::BoundaryKind::wall;
  } else if (*word == "outflow") {
    b.kind = shallow::BoundaryKind::outflow;
  } else if (*word == "inflow") {
    b.kind = shallow::BoundaryKind::inflow;
    if (!inflow.present())
      domain.fail(key, "an inflow end needs [domain.inflow] with h_over_d and u");
    b.h = positive(inflow, "h_over_d", inflow.required_number("h_over_d", "inflow depth h/d > 0"));
    b.q = b.h * inflow.required_number("u", "inflow velocity u/sqrt(g d)");
  } else {
    domain.fail(key, "must be one of \"periodic\", \"wall\", \"outflow\", \"inflow\"");
  }
  return b;
}

// The friction parameters of [friction], overridden key by key by those of a base stretch.
shallow::BasalFriction read_friction(const std::string& law, const Table& defaults, const Table& stretch) {
  auto value = [&](std::string_view key, double fallback) {
    if (auto x = stretch.number(key)) return *x;
    return defaults.number_or(key, fallback);
  };
  auto table_of = [&](std::string_view key) -> const Table& {
    return stretch.find(key) ? stretch : defaults;
  };
  if (law == "coulomb") {
    shallow::CoulombFriction f;
    f.mu = value("mu", -1);
    if (f.mu < 0) defaults.fail("mu", "required for law = \"coulomb\": the friction coefficient, >= 0");
    return f;
  }
  shallow::PouliquenForterreFriction f;
  f.hstop.A = positive(table_of("A"), "A", value("A", f.hstop.A));
  f.hstop.theta1_deg = value("theta1_deg", f.hstop.theta1_deg);
  f.hstop.theta2_deg = value("theta2_deg", f.hstop.theta2_deg);
  f.theta3_deg = value("theta3_deg", f.hstop.theta1_deg);
  f.beta = positive(table_of("beta"), "beta", value("beta", f.beta));
  f.gamma = positive(table_of("gamma"), "gamma", value("gamma", f.gamma));
  if (!(f.hstop.theta1_deg > 0 && f.hstop.theta1_deg < f.hstop.theta2_deg && f.hstop.theta2_deg < 90))
    table_of("theta2_deg").fail("theta2_deg", fmt::format("must satisfy 0 < theta1_deg ({:g}) < theta2_deg < 90",
                                                          f.hstop.theta1_deg));
  if (!(f.theta3_deg >= f.hstop.theta1_deg && f.theta3_deg < 90))
    table_of("theta3_deg").fail("theta3_deg", fmt::format("must lie in [theta1_deg = {:g}, 90) (the start "
                                                          "angle is not below the stop angle)",
                                                          f.hstop.theta1_deg));
  return f;
}

// law = "table": the closure table file, read once per case (docs/shallow-closures.md, "Closures from
// the column"); its path is relative to the case file.
void read_closure_table(ShallowCase& c, const Table& friction) {
  for (auto key : {"mu", "A", "theta1_deg", "theta2_deg", "theta3_deg", "beta", "gamma"})
    if (friction.find(key)) friction.fail(key, "not a parameter of law = \"table\" (allowed: file)");
  const auto file = friction.string("file");
  if (!file) friction.fail("file", "required for law = \"table\": the closure table (CSV) written by "
                                   "`basalt shallow-closures`, relative to the case file");
  const std::filesystem::path path = std::filesystem::path(c.source).parent_path() / *file;
  std::ifstream in(path);
  if (!in) friction.fail("file", "cannot read " + path.string());
  std::stringstream text;
  text << in.rdbuf();
  try {
    c.closure_table = std::make_shared<const shallow::ClosureInterpolant>(
        shallow::parse_closure_table(text.str(), path.string()));
  } catch (const std::exception& e) {  // ClosureTableError names the table's line and column
    friction.fail("file", std::string("not a closure table: ") + e.what());
  }
  c.friction_table = path.string();
}

shallow::BasalFriction table_friction(const ShallowCase& c, const Table& stretch, double R_a) {
  for (auto key : {"mu", "A", "theta1_deg", "theta2_deg", "theta3_deg", "beta", "gamma"})
    if (stretch.find(key)) stretch.fail(key, "not a parameter of law = \"table\" (the table gives mu_b)");
  try {
    return shallow::tabulated_friction(c.closure_table, R_a, c.theta_deg);
  } catch (const std::invalid_argument& e) {
    stretch.fail("R_a", fmt::format("{} of {}", e.what(), c.friction_table));
  }
}

// alpha = "table" or normal_stress_factor = "table": the value of the steady uniform flow at the
// scene's slope and the initial depth (the layer's, else the block's), on the one R_a of the
// base (the solver takes one shape factor per case).
void factors_from_table(ShallowCase& c, const Table& scene) {
  for (auto [key, wanted] : {std::pair{"alpha", c.alpha_from_table},
                             std::pair{"normal_stress_factor", c.normal_stress_factor_from_table}}) {
    if (!wanted) continue;
    if (c.friction_law != "table") scene.fail(key, "\"table\" needs [friction] law = \"table\"");
    for (const auto& st : c.stretches)
      if (st.R_a != c.stretches.front().R_a)
        scene.fail(key, "\"table\" needs one R_a for the whole base (the solver's factor is one number per "
                        "case); give a number");
    const double R_a = c.stretches.front().R_a;
    const double h = c.initial.h_over_d > 0 ? c.initial.h_over_d : c.initial.block_h;
    const auto br = c.closure_table->bracket(R_a);
    double value = 0;
    for (auto [block, weight] : {std::pair{br.lo, 1.0 - br.w}, std::pair{br.hi, br.w}}) {
      if (weight == 0.0) continue;
      const auto flow = c.closure_table->steady_flow(block, h, c.theta_deg);
      if (!flow)
        scene.fail(key, fmt::format("the table has no steady flow at theta = {:g} deg, h = {:g} d on R_a = {:g} "
                                    "(its branch at that depth: {:.3f} to {:.3f} deg); give a number",
                                    c.theta_deg, h, c.closure_table->R_a(block),
                                    c.closure_table->theta_stop_deg(block, h),
                                    c.closure_table->theta_top_deg(block, h)));
      value += weight * (std::string_view(key) == "alpha" ? flow->alpha : flow->K);
    }
    (std::string_view(key) == "alpha" ? c.alpha : c.normal_stress_factor) = value;
  }
}

void read_base(ShallowCase& c, const Table& top, const Table& friction) {
  const Table base = top.table("base", true, "[[base.stretches]] with from_x_over_d and R_a");
  base.only({"stretches"});
  for (const Table& s : base.tables("stretches", "[[base.stretches]]")) {
    s.only({"from_x_over_d", "R_a", "mu_pw", "mu", "A", "theta1_deg", "theta2_deg", "theta3_deg", "beta",
            "gamma", "development_time", "level_over_d", "entry_friction_excess", "exit_friction_excess",
            "edge_length_over_d"});
    ShallowCase::Stretch st;
    st.from_x_over_d = non_negative(s, "from_x_over_d",
                                    s.required_number("from_x_over_d", "where the stretch starts, x/d >= 0"));
    if (c.stretches.empty() && st.from_x_over_d != 0)
      s.fail("from_x_over_d", "the first stretch must start at 0");
    if (!c.stretches.empty() && !(st.from_x_over_d > c.stretches.back().from_x_over_d))
      s.fail("from_x_over_d", "stretches must start in increasing order of x");
    if (!(st.from_x_over_d < c.length_over_d))
      s.fail("from_x_over_d", fmt::format("must lie inside the domain, below length_over_d = {:g}", c.length_over_d));
    st.R_a = s.required_number("R_a", "the base roughness of the stretch, in [0, 1]");
    if (!(st.R_a >= 0 && st.R_a <= 1)) s.fail("R_a", "must lie in [0, 1]");
    if (auto m = s.number("mu_pw")) st.mu_pw = non_negative(s, "mu_pw", *m);
    if (auto level = s.number("level_over_d")) {
      if (!std::isfinite(*level) || std::abs(*level) > 10)
        s.fail("level_over_d", "must be a finite number of d in [-10, 10]: the height of this stretch's base "
                               "surface, normal to the slope, above the first stretch's");
      st.level_over_d = *level;
    }
    for (auto [key, into] : {std::pair{"entry_friction_excess", &st.entry_friction_excess},
                             std::pair{"exit_friction_excess", &st.exit_friction_excess}})
      if (auto e = s.number(key)) {
        if (!std::isfinite(*e) || std::abs(*e) > 1)
          s.fail(key, "must be a finite friction coefficient in [-1, 1]: added to the closure over the stretch's "
                      "edge (edge_length_over_d)");
        *into = *e;
      }
    if (auto l = s.number("edge_length_over_d")) {
      if (!(*l > 0) || !std::isfinite(*l))
        s.fail("edge_length_over_d", "must be > 0 d: the length of the stretch's edges that the friction excesses "
                                     "apply to");
      st.edge_length_over_d = *l;
    }
    if (auto tau = s.number("development_time")) {
      if (!(*tau >= 0) || !std::isfinite(*tau))
        s.fail("development_time", "must be finite and >= 0: the time, in sqrt(d/g), a layer takes to adapt to "
                                   "this stretch's base (0: at once)");
      st.development_time = *tau;
    }
    if (c.friction_law == "coulomb")
      for (auto key : {"A", "theta1_deg", "theta2_deg", "theta3_deg", "beta", "gamma"})
        if (s.find(key)) s.fail(key, "not a parameter of law = \"coulomb\" (allowed: mu)");
    if (c.friction_law == "pouliquen" && s.find("mu"))
      s.fail("mu", "not a parameter of law = \"pouliquen\" (allowed: A, theta1_deg, theta2_deg, theta3_deg, beta, gamma)");
    if (auto m = s.number("mu")) non_negative(s, "mu", *m);
    if (c.friction_law == "table") {
      st.friction = table_friction(c, s, st.R_a);
      c.stretches.push_back(st);
      continue;
    }
    st.friction = read_friction(c.friction_law, friction, s);
    c.stretches.push_back(st);
  }
}

ShallowCase read(const toml::table& root, const std::string& file, std::string_view text) {
  const toml_input::Doc doc{file, toml_input::split_lines(text)};
  const Table top(doc, &root, "", 1);
  top.only({"name", "scene", "domain", "friction", "base", "initial", "time", "output"});
  ShallowCase c;
  c.source = file;
  c.name = top.string("name").value_or(std::filesystem::path(file).stem().string());

  const Table scene = top.table("scene", true, "[scene] with theta_deg");
  scene.only({"theta_deg", "alpha", "normal_stress_factor", "plug_depth_over_d"});
  c.theta_deg = scene.required_number("theta_deg", "slope angle in degrees, in [0, 60]");
  if (!(c.theta_deg >= 0 && c.theta_deg <= 60)) scene.fail("theta_deg", "must lie in [0, 60] degrees");
  // "table": from the closure table of law = "table", once the base and the initial state are read
  auto from_table = [&](std::string_view key) {
    const toml::node* n = scene.find(key);
    if (!n || !n->is_string()) return false;
    if (*scene.string(key) != "table") scene.fail(key, "must be a number or \"table\"");
    return true;
  };
  c.alpha_from_table = from_table("alpha");
  c.normal_stress_factor_from_table = from_table("normal_stress_factor");
  if (!c.alpha_from_table) {
    c.alpha = scene.number_or("alpha", c.alpha);
    if (!(c.alpha >= 1 && c.alpha <= 2))
      scene.fail("alpha", "must lie in [1, 2] (<u^2>/u^2: 1 for a plug, 1.25 for Bagnold's profile)");
  }
  if (!c.normal_stress_factor_from_table)
    c.normal_stress_factor = positive(scene, "normal_stress_factor", scene.number_or("normal_stress_factor", 1.0));
  c.plug_depth_over_d = positive(scene, "plug_depth_over_d", scene.number_or("plug_depth_over_d", 1.0));

  const Table domain = top.table("domain", true, "[domain] with length_over_d, cells, upstream, downstream");
  domain.only({"length_over_d", "cells", "upstream", "downstream", "inflow"});
  c.length_over_d = positive(domain, "length_over_d", domain.required_number("length_over_d", "domain length L/d"));
  const double cells = domain.required_number("cells", "number of cells, an integer >= 4");
  if (!(cells >= 4 && cells <= 1e6 && cells == std::floor(cells)))
    domain.fail("cells", "must be an integer in [4, 1000000]");
  c.cells = static_cast<int>(cells);
  const Table inflow = domain.table("inflow", false, "");
  inflow.only({"h_over_d", "u"});
  c.upstream = read_end(domain, "upstream", inflow);
  c.downstream = read_end(domain, "downstream", inflow);
  if ((c.upstream.kind == shallow::BoundaryKind::periodic) != (c.downstream.kind == shallow::BoundaryKind::periodic))
    domain.fail("downstream", "periodic must be given at both ends (upstream and downstream)");

  const Table friction = top.table("friction", true, "[friction] with law = \"coulomb\" or \"pouliquen\"");
  friction.only({"law", "mu", "A", "theta1_deg", "theta2_deg", "theta3_deg", "beta", "gamma", "file"});
  const auto law = friction.string("law");
  if (!law || (*law != "coulomb" && *law != "pouliquen" && *law != "table"))
    friction.fail("law", "must be \"coulomb\" (constant mu), \"pouliquen\" (Pouliquen & Forterre 2002) or "
                         "\"table\" (tabulated from a column model)");
  c.friction_law = *law;
  if (c.friction_law == "coulomb" && friction.find("A")) friction.fail("A", "not a parameter of law = \"coulomb\"");
  if (c.friction_law != "table" && friction.find("file"))
    friction.fail("file", "only for law = \"table\" (the closure table)");
  if (c.friction_law == "table") read_closure_table(c, friction);
  read_base(c, top, friction);

  const Table initial = top.table("initial", false, "");
  initial.only({"h_over_d", "u", "block"});
  c.initial.h_over_d = non_negative(initial, "h_over_d", initial.number_or("h_over_d", 0.0));
  c.initial.u = initial.number_or("u", 0.0);
  const Table block = initial.table("block", false, "");
  block.only({"from_x_over_d", "to_x_over_d", "h_over_d", "u"});
  if (block.present()) {
    c.initial.has_block = true;
    c.initial.block_from = block.required_number("from_x_over_d", "start of the block, x/d");
    c.initial.block_to = block.required_number("to_x_over_d", "end of the block, x/d");
    if (!(c.initial.block_from >= 0 && c.initial.block_to > c.initial.block_from &&
          c.initial.block_to <= c.length_over_d))
      block.fail("to_x_over_d", fmt::format("the block must satisfy 0 <= from_x_over_d < to_x_over_d <= "
                                            "length_over_d = {:g}", c.length_over_d));
    if ((c.initial.block_to - c.initial.block_from) < c.length_over_d / c.cells)
      block.fail("to_x_over_d", "the block is shorter than one cell");
    c.initial.block_h = positive(block, "h_over_d", block.required_number("h_over_d", "block depth h/d > 0"));
    c.initial.block_u = block.number_or("u", 0.0);
  }
  if (!c.initial.has_block && !(c.initial.h_over_d > 0))
    initial.fail("h_over_d", "an empty domain: give a layer h_over_d > 0 or an [initial.block]");

  const Table time = top.table("time", true, "[time] with t_end and output_every");
  time.only({"t_end", "output_every", "cfl"});
  c.t_end = positive(time, "t_end", time.required_number("t_end", "end time in sqrt(d/g)"));
  c.output_every = positive(time, "output_every", time.required_number("output_every", "output interval in sqrt(d/g)"));
  if (c.t_end / c.output_every > 10000) time.fail("output_every", "more than 10000 outputs: make it larger");
  c.cfl = time.number_or("cfl", c.cfl);
  if (!(c.cfl > 0 && c.cfl <= 0.5))
    time.fail("cfl", "must lie in (0, 0.5] (the scheme keeps h >= 0 up to 0.5)");

  factors_from_table(c, scene);

  const Table output = top.table("output", false, "");
  output.only({"plot", "front_threshold_over_d"});
  c.plot = output.boolean("plot").value_or(true);
  c.front_threshold_over_d =
      positive(output, "front_threshold_over_d", output.number_or("front_threshold_over_d", 0.1));
  return c;
}

}  // namespace

ShallowCase parse_shallow_case(std::string_view text, const std::string& source_name) {
  return read(toml_input::parse_document(text, source_name), source_name, text);
}

ShallowCase load_shallow_case(const std::string& path) {
  return parse_shallow_case(toml_input::read_input_file(path), path);
}

shallow::Scene shallow_scene(const ShallowCase& c) {
  shallow::Scene s;
  s.theta_deg = c.theta_deg;
  s.length = c.length_over_d;
  s.cells = c.cells;
  s.upstream = c.upstream;
  s.downstream = c.downstream;
  s.alpha = c.alpha;
  s.K = c.normal_stress_factor;
  s.plug_depth = c.plug_depth_over_d;
  const double dx = c.length_over_d / c.cells;
  const bool develops = std::any_of(c.stretches.begin(), c.stretches.end(),
                                    [](const ShallowCase::Stretch& st) { return st.development_time > 0; });
  const bool stepped = std::any_of(c.stretches.begin(), c.stretches.end(),
                                   [](const ShallowCase::Stretch& st) { return st.level_over_d != 0; });
  const bool edged = std::any_of(c.stretches.begin(), c.stretches.end(), [](const ShallowCase::Stretch& st) {
    return st.entry_friction_excess != 0 || st.exit_friction_excess != 0;
  });
  std::size_t k = 0;
  for (int i = 0; i < c.cells; ++i) {
    const double x = (i + 0.5) * dx;
    while (k + 1 < c.stretches.size() && x >= c.stretches[k + 1].from_x_over_d) ++k;
    s.friction.push_back(c.stretches[k].friction);
    if (edged) {
      const auto& st = c.stretches[k];
      const double to = k + 1 < c.stretches.size() ? c.stretches[k + 1].from_x_over_d : c.length_over_d;
      double e = 0;
      if (x - st.from_x_over_d < st.edge_length_over_d) e += st.entry_friction_excess;
      if (to - x < st.edge_length_over_d) e += st.exit_friction_excess;
      s.friction_excess.push_back(e);
    }
    if (develops) s.development.base_of_cell.push_back(static_cast<int>(k));
    if (stepped) s.bed.push_back(c.stretches[k].level_over_d);
  }
  if (develops)  // each stretch is a base the layer can be adapted to
    for (const auto& st : c.stretches) {
      s.development.bases.push_back(st.friction);
      s.development.development_time.push_back(st.development_time);
    }
  return s;
}

shallow::State shallow_initial_state(const ShallowCase& c) {
  shallow::State st;
  const double dx = c.length_over_d / c.cells;
  for (int i = 0; i < c.cells; ++i) {
    const double x = (i + 0.5) * dx;
    const bool in_block = c.initial.has_block && x >= c.initial.block_from && x < c.initial.block_to;
    const double h = in_block ? c.initial.block_h : c.initial.h_over_d;
    st.h.push_back(h);
    st.q.push_back(h * (in_block ? c.initial.block_u : c.initial.u));
  }
  return st;
}

}  // namespace basalt::coupling
