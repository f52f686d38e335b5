#include "basalt/coupling/sweep_command.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <map>
#include <thread>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "basalt/continuum/column.hpp"
#include "basalt/continuum/local_model.hpp"
#include "basalt/coupling/output.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/coupling/solve_command.hpp"

namespace basalt::coupling {
namespace fs = std::filesystem;
namespace {

const std::map<std::string, SweepAxisParameter> kAxisNames = {
    {"R_a", SweepAxisParameter::R_a},           {"theta_deg", SweepAxisParameter::theta_deg},
    {"hold_up_over_d", SweepAxisParameter::hold_up_over_d},
    {"H_over_d", SweepAxisParameter::H_over_d}, {"e_n", SweepAxisParameter::e_n},
    {"mu_p", SweepAxisParameter::mu_p},         {"e_n_base", SweepAxisParameter::e_n_base}};

[[noreturn]] void refuse(const std::string& file, const toml::node* n, const std::string& key,
                         const std::string& value, const std::string& problem) {
  const int line = n ? static_cast<int>(n->source().begin.line) : 0;
  throw CaseError(file, line, 0, key, value, problem);
}

std::string shown(const toml::node& n) {
  std::ostringstream s;
  if (auto v = n.as_string()) s << '"' << v->get() << '"';
  else if (auto i = n.as_integer()) s << i->get();
  else if (auto f = n.as_floating_point()) s << f->get();
  else if (n.is_boolean()) s << (n.as_boolean()->get() ? "true" : "false");
  else s << "(" << n.type() << ")";
  return s.str();
}

double number(const std::string& file, const toml::node& n, const std::string& key) {
  if (auto i = n.as_integer()) return static_cast<double>(i->get());
  if (auto f = n.as_floating_point()) return f->get();
  refuse(file, &n, key, shown(n), "must be a number");
}

// The range each axis may take (the case check refuses the same values in a case file).
void check_axis_value(const std::string& file, const toml::node* n, const std::string& key,
                      SweepAxisParameter p, double v) {
  auto bad = [&](const char* allowed) { refuse(file, n, key, fmt::format("{}", v), allowed); };
  switch (p) {
    case SweepAxisParameter::R_a: if (!(v >= 0 && v <= 1)) bad("R_a must be in [0, 1] (0 = flat base)"); break;
    case SweepAxisParameter::theta_deg: if (!(v > 0 && v < 90)) bad("theta_deg must be in (0, 90)"); break;
    case SweepAxisParameter::hold_up_over_d:
    case SweepAxisParameter::H_over_d: if (!(v > 0)) bad("must be > 0"); break;
    case SweepAxisParameter::e_n:
    case SweepAxisParameter::e_n_base: if (!(v > 0 && v <= 1)) bad("restitution must be in (0, 1]"); break;
    case SweepAxisParameter::mu_p: if (!(v >= 0)) bad("friction must be >= 0"); break;
  }
}

continuum::ContinuumScene apply(continuum::ContinuumScene s, const SweepAxis& a, double v) {
  switch (a.parameter) {
    case SweepAxisParameter::R_a: s.R_a = v; break;
    case SweepAxisParameter::theta_deg: s.theta_deg = v; break;
    case SweepAxisParameter::hold_up_over_d: s.hold_up = v; break;
    case SweepAxisParameter::H_over_d: s.hold_up = kFillPacking * v; break;
    case SweepAxisParameter::e_n: s.kinetic.e_n = v; break;
    case SweepAxisParameter::mu_p: s.kinetic.mu_p = v; break;
    case SweepAxisParameter::e_n_base: s.e_n_base = v; break;
  }
  return s;
}


std::string csv_escape(std::string s) {
  for (auto& ch : s)
    if (ch == '"' || ch == '\n') ch = '\'';
  return "\"" + s + "\"";
}

bool is_thickness(SweepAxisParameter p) {
  return p == SweepAxisParameter::hold_up_over_d || p == SweepAxisParameter::H_over_d;
}

// The h_stop curve a model implies: along the thickness axis, with every other parameter
// fixed, the thinnest steady layer whose next thinner neighbour has no steady flow.
void write_hstop_tables(const SweepSpec& s, const SweepRows& rows, const fs::path& out) {
  std::size_t t = s.axes.size();
  for (std::size_t k = 0; k < s.axes.size(); ++k)
    if (is_thickness(s.axes[k].parameter)) t = k;
  if (t == s.axes.size()) return;
  for (const auto& model : s.models) {
    std::map<std::vector<double>, std::vector<const SweepRow*>> groups;
    for (const auto& r : rows) {
      if (r.model != model) continue;
      std::vector<double> key = r.params;
      key.erase(key.begin() + static_cast<std::ptrdiff_t>(t));
      groups[key].push_back(&r);
    }
    std::string csv = fmt::format(
        "# h_stop implied by model {}: thinnest steady layer h_stop_upper (h/d) and the bracket "
        "of the {} axis between no steady flow and steady flow\n", model, s.axes[t].name);
    for (std::size_t k = 0; k < s.axes.size(); ++k)
      if (k != t) csv += s.axes[k].name + ",";
    csv += fmt::format("{}_lower,{}_upper,h_stop_upper\n", s.axes[t].name, s.axes[t].name);
    for (auto& [key, g] : groups) {
      std::sort(g.begin(), g.end(), [&](const SweepRow* a, const SweepRow* b) { return a->params[t] < b->params[t]; });
      for (std::size_t i = 0; i + 1 < g.size(); ++i) {
        const auto& lo = g[i]->point;
        const auto& hi = g[i + 1]->point;
        if (lo.status != continuum::SweepPoint::Status::no_steady_flow ||
            hi.status != continuum::SweepPoint::Status::converged)
          continue;
        for (double v : key) csv += fmt::format("{:.10g},", v);
        csv += fmt::format("{:.10g},{:.10g},{:.8g}\n", g[i]->params[t], g[i + 1]->params[t], hi.result.summary.h);
      }
    }
    write_file_atomically(out / (model + "_hstop.csv"), csv);
  }
}

}  // namespace

std::string slip_regime(double r) {
  if (!std::isfinite(r)) return "";
  if (r < 0.02) return "no-slip";
  if (r >= 0.15) return "slip";
  return "transition";
}

SweepSpec load_sweep(const std::string& path) {
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw CaseError(path, static_cast<int>(e.source().begin.line),
                    static_cast<int>(e.source().begin.column), "", "",
                    std::string("TOML syntax error: ") + std::string(e.description()));
  }
  SweepSpec s;
  s.source = path;
  for (auto&& [k, v] : root) {
    const std::string key(k.str());
    if (key != "case" && key != "models" && key != "threads" && key != "axis")
      refuse(path, &v, key, shown(v), "unknown key (allowed: case, models, threads, [[axis]])");
  }
  const toml::node* case_node = root.get("case");
  if (!case_node || !case_node->is_string())
    refuse(path, case_node, "case", case_node ? shown(*case_node) : "(missing)",
           "required: the path of the base case file, relative to the sweep file");
  const fs::path case_path = fs::path(path).parent_path() / case_node->as_string()->get();
  s.base = load_case(case_path.string());
  if (const toml::node* m = root.get("models")) {
    const auto* arr = m->as_array();
    if (!arr || arr->empty()) refuse(path, m, "models", shown(*m), "must be a non-empty array of model names");
    s.models.clear();
    for (const auto& e : *arr) {
      const auto* name = e.as_string();
      bool known = false;
      if (name)
        for (const auto& n : continuum_model_names()) known |= (n == name->get());
      if (!known)
        refuse(path, &e, "models", shown(e), "allowed: " + continuum_model_list());
      s.models.push_back(name->get());
    }
  }
  if (const toml::node* t = root.get("threads")) {
    const auto* i = t->as_integer();
    if (!i || i->get() < 0) refuse(path, t, "threads", shown(*t), "must be an integer >= 0");
    s.threads = static_cast<unsigned>(i->get());
  }
  const toml::node* axes = root.get("axis");
  const auto* arr = axes ? axes->as_array() : nullptr;
  if (!arr || arr->empty())
    refuse(path, axes, "axis", axes ? shown(*axes) : "(missing)",
           "at least one [[axis]] table with parameter and values (or start, stop, count)");
  for (std::size_t ia = 0; ia < arr->size(); ++ia) {
    const auto* t = (*arr)[ia].as_table();
    const std::string prefix = fmt::format("axis[{}]", ia);
    if (!t) refuse(path, &(*arr)[ia], prefix, shown((*arr)[ia]), "must be a table ([[axis]])");
    for (auto&& [k, v] : *t) {
      const std::string key(k.str());
      if (key != "parameter" && key != "values" && key != "start" && key != "stop" && key != "count")
        refuse(path, &v, prefix + "." + key, shown(v),
               "unknown key (allowed: parameter, values, start, stop, count)");
    }
    const toml::node* p = t->get("parameter");
    if (!p || !p->is_string() || !kAxisNames.count(p->as_string()->get())) {
      std::string allowed;
      for (const auto& [n, _] : kAxisNames) allowed += (allowed.empty() ? std::string() : std::string(", ")) + n;
      refuse(path, p ? p : &(*arr)[ia], prefix + ".parameter", p ? shown(*p) : "(missing)",
             "allowed: " + allowed);
    }
    SweepAxis axis{kAxisNames.at(p->as_string()->get()), p->as_string()->get(), {}};
    const toml::node* values = t->get("values");
    const bool range = t->get("start") || t->get("stop") || t->get("count");
    if (values && range)
      refuse(path, values, prefix + ".values", shown(*values), "give values or start/stop/count, not both");
    if (values) {
      const auto* va = values->as_array();
      if (!va || va->empty()) refuse(path, values, prefix + ".values", shown(*values), "must be a non-empty array of numbers");
      for (const auto& e : *va) axis.values.push_back(number(path, e, prefix + ".values"));
    } else {
      for (const char* k : {"start", "stop", "count"})
        if (!t->get(k)) refuse(path, &(*arr)[ia], prefix + "." + k, "(missing)", "needed with start/stop/count (or give values)");
      const double a = number(path, *t->get("start"), prefix + ".start");
      const double b = number(path, *t->get("stop"), prefix + ".stop");
      const auto* c = t->get("count")->as_integer();
      if (!c || c->get() < 1 || c->get() > 100000)
        refuse(path, t->get("count"), prefix + ".count", shown(*t->get("count")), "must be an integer in [1, 100000]");
      const auto n = static_cast<std::size_t>(c->get());
      for (std::size_t i = 0; i < n; ++i)
        axis.values.push_back(n == 1 ? a : a + (b - a) * static_cast<double>(i) / static_cast<double>(n - 1));
    }
    for (double v : axis.values) check_axis_value(path, values ? values : t->get("start"), prefix + ".values", axis.parameter, v);
    s.axes.push_back(std::move(axis));
  }
  return s;
}

SweepRows run_sweep(const SweepSpec& s) {
  const continuum::ContinuumScene base = continuum_scene(s.base);
  // Paths: the first axis varies along a path; the outer axes enumerate the paths.
  std::vector<std::vector<double>> outer{{}};
  for (std::size_t a = 1; a < s.axes.size(); ++a) {
    std::vector<std::vector<double>> next;
    for (const auto& o : outer)
      for (double v : s.axes[a].values) {
        auto x = o;
        x.push_back(v);
        next.push_back(x);
      }
    outer = next;
  }
  std::vector<std::vector<continuum::ContinuumScene>> paths;
  for (const auto& o : outer) {
    continuum::ContinuumScene scene = base;
    for (std::size_t a = 1; a < s.axes.size(); ++a) scene = apply(scene, s.axes[a], o[a - 1]);
    std::vector<continuum::ContinuumScene> path;
    for (double v : s.axes[0].values) path.push_back(apply(scene, s.axes[0], v));
    paths.push_back(path);
  }
  SweepRows rows;
  for (const auto& model : s.models) {
    std::vector<std::vector<continuum::SweepPoint>> results;
    if (model == "column") {
      results = continuum::sweep_parallel(paths, column_options(s.base), s.threads);
    } else {
      // The algebraic models have no state to continue from: each point is solved on its own.
      for (const auto& path : paths) {
        std::vector<continuum::SweepPoint> r;
        for (const auto& scene : path) {
          continuum::SweepPoint pt;
          pt.scene = scene;
          try {
            pt.result = solve_scene(s.base, scene, model);
            pt.status = continuum::SweepPoint::Status::converged;
          } catch (const continuum::NoSteadyFlow& e) {
            pt.status = continuum::SweepPoint::Status::no_steady_flow;
            pt.message = e.what();
          }
          r.push_back(std::move(pt));
        }
        results.push_back(std::move(r));
      }
    }
    for (std::size_t ip = 0; ip < results.size(); ++ip)
      for (std::size_t k = 0; k < results[ip].size(); ++k) {
        SweepRow row;
        row.params.push_back(s.axes[0].values[k]);
        for (double v : outer[ip]) row.params.push_back(v);
        row.model = model;
        row.point = std::move(results[ip][k]);
        rows.push_back(std::move(row));
      }
  }
  return rows;
}

std::string sweep_table_csv(const SweepSpec& s, const SweepRows& rows, SweepTally* tally) {
  // table.csv
  std::string csv = fmt::format("# sweep: {}\n# case: {}\n# code: basalt {}\n# units: velocities in sqrt(g d), lengths in d\n",
                                s.source, s.base.name, code_version());
  for (const auto& a : s.axes) csv += a.name + ",";
  csv += "model,status,h_over_d,u_b,u_s,u_b_over_u_s,l_s,u_b_over_sqrt_T_b,h_b_over_d,u_mean,"
         "hold_up_over_d,regime,newton_iterations,wall_time_s,message\n";
  SweepTally t;
  for (const auto& r : rows) {
    for (double v : r.params) csv += fmt::format("{:.10g},", v);
    const auto& p = r.point;
    const char* status = p.status == continuum::SweepPoint::Status::converged ? "converged"
                         : p.status == continuum::SweepPoint::Status::no_steady_flow ? "no_steady_flow"
                                                                                     : "failed";
    t.converged += p.status == continuum::SweepPoint::Status::converged;
    t.no_steady_flow += p.status == continuum::SweepPoint::Status::no_steady_flow;
    t.failed += p.status == continuum::SweepPoint::Status::failed;
    if (p.status == continuum::SweepPoint::Status::converged) {
      const auto& sm = p.result.summary;
      const auto get = [&](const char* k) {
        const auto it = p.result.extras.find(k);
        return it == p.result.extras.end() ? std::nan("") : it->second;
      };
      t.slowest_s = std::max(t.slowest_s, get("wall_time_s"));
      auto f = [](double x) { return std::isfinite(x) ? fmt::format("{:.8g}", x) : std::string(); };
      csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},\n", r.model, status, f(sm.h),
                         f(sm.u_b), f(sm.u_s), f(sm.u_b_over_u_s), f(sm.l_s), f(sm.u_b_over_sqrt_T_b),
                         f(p.result.h_b), f(sm.u_mean), f(p.scene.hold_up), slip_regime(sm.u_b_over_u_s),
                         f(get("newton_iterations")), f(get("wall_time_s")));
    } else {
      csv += fmt::format("{},{},,,,,,,,,{:.8g},,,,{}\n", r.model, status, p.scene.hold_up, csv_escape(p.message));
    }
  }
  if (tally) *tally = t;
  return csv;
}

int sweep_command(const SweepSpec& s, const fs::path& out, bool plot) {
  const auto t0 = std::chrono::steady_clock::now();
  const SweepRows rows = run_sweep(s);
  SweepTally t;
  const std::string csv = sweep_table_csv(s, rows, &t);
  write_file_atomically(out / "table.csv", csv);
  write_hstop_tables(s, rows, out);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << fmt::format("sweep  {} points: {} converged, {} without steady flow, {} failed; "
                           "{:.3f} s wall, slowest column solve {:.3g} s -> {}\n",
                           rows.size(), t.converged, t.no_steady_flow, t.failed, wall, t.slowest_s,
                           (out / "table.csv").string());
  if (plot) {
    std::string why;
    if (!run_plot_script("plot_sweep.py", {"--out", out.string(), (out / "table.csv").string()}, &why))
      std::cerr << "basalt sweep: plots not written: " << why << "\n";
  }
  return t.failed > 0 ? 1 : 0;
}

}  // namespace basalt::coupling
