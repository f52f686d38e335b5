#include "basalt/coupling/sweep_command.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <map>
#include <thread>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "basalt/continuum/column.hpp"
#include "basalt/continuum/local_model.hpp"
#include "basalt/continuum/shallow_friction.hpp"
#include "basalt/dem/params.hpp"
#include "basalt/coupling/output.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/dem/base.hpp"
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
  // A key that is missing is reported at the first line (CaseError: line 0 only without text).
  const int line = n ? std::max(1, static_cast<int>(n->source().begin.line)) : 1;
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
  double v;
  if (auto i = n.as_integer()) v = static_cast<double>(i->get());
  else if (auto f = n.as_floating_point()) v = f->get();
  else refuse(file, &n, key, shown(n), "must be a number");
  if (!std::isfinite(v)) refuse(file, &n, key, shown(n), "must be a finite number");
  return v;
}

// The range each axis may take: the case check's range of the same quantity (flow.theta_deg,
// base.roughness, particles.restitution and friction, flow.H_over_d, continuum.hold_up_over_d).
struct AxisRange {
  double lo, hi;
  bool lo_open, hi_open;
  const char* meaning;
  bool contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string text() const {
    return fmt::format("{}{:g}, {:g}{} ({})", lo_open ? '(' : '[', lo, hi, hi_open ? ')' : ']', meaning);
  }
};

AxisRange axis_range(SweepAxisParameter p) {
  switch (p) {
    case SweepAxisParameter::R_a: return {0, 1, false, false, "base roughness; 0 = flat base"};
    case SweepAxisParameter::theta_deg: return {0, 90, true, true, "slope in degrees"};
    case SweepAxisParameter::hold_up_over_d:
      return {0, kMaxSweepThickness, true, false, "particle volume per base area / d; deeper than any chute flow, "
              "and a column solve takes seconds at the limit"};
    case SweepAxisParameter::H_over_d:
      return {0, kMaxSweepThickness, true, false, "fill thickness / d; deeper than any chute flow, and a column "
              "solve takes seconds at the limit"};
    case SweepAxisParameter::e_n:
    case SweepAxisParameter::e_n_base: return {0, 1, true, false, "normal coefficient of restitution"};
    case SweepAxisParameter::mu_p:
      return {0, dem::MaterialLimits::friction_max, false, false, dem::MaterialLimits::friction_reason};
  }
  return {0, 0, false, false, ""};
}

// The hold-up an axis value gives (NaN when the axis is not a thickness).
double hold_up_of(SweepAxisParameter p, double v) {
  if (p == SweepAxisParameter::hold_up_over_d) return v;
  if (p == SweepAxisParameter::H_over_d) return kFillPacking * v;
  return std::nan("");
}

// One value of an axis: inside the quantity's range and, for a thickness solved by the column,
// thicker than the column's free-surface cutoff (the case check's m_eps < hold_up / 100).
void check_axis_value(const SweepSpec& s, const toml::node* n, const std::string& key,
                      SweepAxisParameter p, double v) {
  const AxisRange r = axis_range(p);
  if (!r.contains(v)) refuse(s.source, n, key, fmt::format("{}", v), "must be in " + r.text());
  if (p == SweepAxisParameter::R_a && s.base.base.kind == BaseKind::random) {
    const double ra_min = min_random_roughness(s.base.base.size_ratio);
    if (!(v >= ra_min * (1 - 1e-12)))
      refuse(s.source, n, key, fmt::format("{}", v),
             fmt::format("must be >= {:.6g} on this case's random base (size_ratio r = {}): a lower mean "
                         "R_a needs a coverage above {}, the densest random base basalt generates",
                         ra_min, s.base.base.size_ratio, dem::kRandomBaseMaxCoverage));
  }
  const double M = hold_up_of(p, v);
  const bool column = std::find(s.models.begin(), s.models.end(), "column") != s.models.end();
  const double m_eps = s.base.continuum.column.m_eps;
  if (column && std::isfinite(M) && !(m_eps < 0.01 * M))
    refuse(s.source, n, key, fmt::format("{}", v),
           fmt::format("gives a hold-up of {:g} d, below 100 m_eps = {:g} d (the column model's "
                       "free-surface cutoff, [continuum.column] m_eps of the case)", M, 100 * m_eps));
}

std::string allowed_list(const std::map<std::string, SweepAxisParameter>& m) {
  std::string allowed;
  for (const auto& [n, _] : m) allowed += (allowed.empty() ? std::string() : std::string(", ")) + n;
  return allowed;
}

// Two axes may not set the same scene quantity (H_over_d and hold_up_over_d both set the hold-up).
int quantity_of(SweepAxisParameter p) {
  return p == SweepAxisParameter::H_over_d ? static_cast<int>(SweepAxisParameter::hold_up_over_d)
                                           : static_cast<int>(p);
}

// roughness maps the axis value R_a (a lattice's R_a, a random base's target mean) to the
// scene's effective roughness.
continuum::ContinuumScene apply(continuum::ContinuumScene s, const SweepAxis& a, double v,
                                const std::map<double, continuum::ContinuumScene>& roughness) {
  switch (a.parameter) {
    case SweepAxisParameter::R_a: {
      const auto& r = roughness.at(v);
      s.R_a = r.R_a, s.R_a_mean = r.R_a_mean, s.R_a_spread = r.R_a_spread;
      break;
    }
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
  if (r < kNoSlipBelow) return "no-slip";
  if (r >= kSlipFrom) return "slip";
  return "transition";
}

namespace {

void read_models(SweepSpec& s, const toml::node& m) {
  const auto* arr = m.as_array();
  if (!arr || arr->empty())
    refuse(s.source, &m, "models", shown(m), "must be a non-empty array of model names (allowed: " +
                                                 continuum_model_list() + ")");
  s.models.clear();
  for (const auto& e : *arr) {
    const auto* name = e.as_string();
    const auto& names = continuum_model_names();
    if (!name || std::find(names.begin(), names.end(), name->get()) == names.end())
      refuse(s.source, &e, "models", shown(e), "allowed: " + continuum_model_list());
    if (std::find(s.models.begin(), s.models.end(), name->get()) != s.models.end())
      refuse(s.source, &e, "models", shown(e), "names the model twice");
    s.models.push_back(name->get());
  }
}

// An axis of values or of start/stop/count; every value is checked (a range by its ends, which
// bound every point between them since each allowed range is an interval).
SweepAxis read_axis(const SweepSpec& s, const toml::node& node, const std::string& prefix) {
  const std::string& path = s.source;
  const auto* t = node.as_table();
  if (!t) refuse(path, &node, prefix, shown(node), "must be a table ([[axis]])");
  for (auto&& [k, v] : *t) {
    const std::string key(k.str());
    if (key != "parameter" && key != "values" && key != "start" && key != "stop" && key != "count")
      refuse(path, &v, prefix + "." + key, shown(v), "unknown key (allowed: parameter, values, start, stop, count)");
  }
  const toml::node* p = t->get("parameter");
  if (!p || !p->is_string() || !kAxisNames.count(p->as_string()->get()))
    refuse(path, p ? p : &node, prefix + ".parameter", p ? shown(*p) : "(missing)",
           "allowed: " + allowed_list(kAxisNames));
  SweepAxis axis{kAxisNames.at(p->as_string()->get()), p->as_string()->get(), {}};
  const toml::node* values = t->get("values");
  const bool range = t->get("start") || t->get("stop") || t->get("count");
  if (values && range)
    refuse(path, values, prefix + ".values", shown(*values), "give values or start/stop/count, not both");
  if (values) {
    const auto* va = values->as_array();
    if (!va || va->empty())
      refuse(path, values, prefix + ".values", shown(*values), "must be a non-empty array of numbers");
    if (va->size() > kMaxAxisPoints)
      refuse(path, values, prefix + ".values", fmt::format("({} values)", va->size()),
             fmt::format("at most {} values per axis", kMaxAxisPoints));
    for (const auto& e : *va) {  // each element refused at its own line
      axis.values.push_back(number(path, e, prefix + ".values"));
      check_axis_value(s, &e, prefix + ".values", axis.parameter, axis.values.back());
    }
    return axis;
  }
  if (!range)
    refuse(path, &node, prefix + ".values", "(missing)", "give values = [...] or start, stop and count");
  for (const char* k : {"start", "stop", "count"})
    if (!t->get(k)) refuse(path, &node, prefix + "." + k, "(missing)", "needed with start/stop/count (or give values)");
  const toml::node* c = t->get("count");
  if (!c->as_integer() || c->as_integer()->get() < 1 ||
      c->as_integer()->get() > static_cast<long long>(kMaxAxisPoints))
    refuse(path, c, prefix + ".count", shown(*c), fmt::format("must be an integer in [1, {}]", kMaxAxisPoints));
  double ends[2];
  for (int e = 0; e < 2; ++e) {
    const char* k = e == 0 ? "start" : "stop";
    ends[e] = number(path, *t->get(k), prefix + "." + k);
    check_axis_value(s, t->get(k), prefix + "." + k, axis.parameter, ends[e]);
  }
  // (1 - w) start + w stop: exact at both ends, and no overflow of stop - start.
  const auto n = static_cast<std::size_t>(c->as_integer()->get());
  for (std::size_t i = 0; i < n; ++i) {
    const double w = n == 1 ? 0.0 : static_cast<double>(i) / static_cast<double>(n - 1);
    axis.values.push_back((1 - w) * ends[0] + w * ends[1]);
  }
  return axis;
}

}  // namespace

SweepSpec parse_sweep(std::string_view text, const std::string& path) {
  toml::table root;
  try {
    root = toml::parse(text, path);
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
  if (!case_node || !case_node->is_string() || case_node->as_string()->get().empty())
    refuse(path, case_node, "case", case_node ? shown(*case_node) : "(missing)",
           "required: the path of the base case file, relative to the sweep file");
  const fs::path case_path = fs::path(path).parent_path() / case_node->as_string()->get();
  std::error_code ec;
  if (!fs::is_regular_file(case_path, ec))
    refuse(path, case_node, "case", shown(*case_node),
           fmt::format("{} is not a case file (no such file, or not a regular file)", case_path.string()));
  s.base = load_case(case_path.string());
  if (const toml::node* m = root.get("models")) read_models(s, *m);
  if (const toml::node* t = root.get("threads")) {
    const auto* i = t->as_integer();
    if (!i || i->get() < 0 || i->get() > static_cast<long long>(kMaxSweepThreads))
      refuse(path, t, "threads", shown(*t), fmt::format("must be an integer in [0, {}] (0: all cores)", kMaxSweepThreads));
    s.threads = static_cast<unsigned>(i->get());
  }
  const toml::node* axes = root.get("axis");
  const auto* arr = axes ? axes->as_array() : nullptr;
  if (!arr || arr->empty())
    refuse(path, axes, "axis", axes ? shown(*axes) : "(missing)",
           "at least one [[axis]] table with parameter and values (or start, stop, count)");
  double solves = static_cast<double>(s.models.size());
  for (std::size_t ia = 0; ia < arr->size(); ++ia) {
    const std::string prefix = fmt::format("axis[{}]", ia);
    SweepAxis axis = read_axis(s, (*arr)[ia], prefix);
    for (std::size_t k = 0; k < s.axes.size(); ++k)
      if (quantity_of(s.axes[k].parameter) == quantity_of(axis.parameter))
        refuse(path, (*arr)[ia].as_table()->get("parameter"), prefix + ".parameter", axis.name,
               fmt::format("axis[{}] ({}) sweeps the same quantity already", k, s.axes[k].name));
    solves *= static_cast<double>(axis.values.size());
    if (solves > static_cast<double>(kMaxSweepSolves))
      refuse(path, &(*arr)[ia], prefix, fmt::format("({} points)", axis.values.size()),
             fmt::format("the sweep would solve {:.4g} points (points of every axis times {} model(s)); "
                         "at most {} are allowed: split the sweep or use fewer points",
                         solves, s.models.size(), kMaxSweepSolves));
    s.axes.push_back(std::move(axis));
  }
  return s;
}

SweepSpec load_sweep(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CaseError(path, 0, 0, "", "", "cannot open the sweep file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw CaseError(path, 0, 0, "", "", "cannot read the sweep file");
  return parse_sweep(text.str(), path);
}

SweepRows run_sweep(const SweepSpec& s) {
  const continuum::ContinuumScene base = continuum_scene(s.base);
  // The R_a axis on a random base: each value is a base of that target mean, built and measured
  // as the DEM would (its sigma changes with the coverage); a lattice's R_a is its own.
  std::map<double, continuum::ContinuumScene> roughness;
  for (const auto& axis : s.axes) {
    if (axis.parameter != SweepAxisParameter::R_a) continue;
    for (double v : axis.values) {
      continuum::ContinuumScene r;
      r.R_a = r.R_a_mean = v, r.R_a_spread = 0;
      if (s.base.base.kind == BaseKind::random && v > 0) {
        Case c = s.base;
        c.base.roughness = v;
        r = continuum_scene(c);
      }
      roughness[v] = r;
    }
  }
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
    for (std::size_t a = 1; a < s.axes.size(); ++a) scene = apply(scene, s.axes[a], o[a - 1], roughness);
    std::vector<continuum::ContinuumScene> path;
    for (double v : s.axes[0].values) path.push_back(apply(scene, s.axes[0], v, roughness));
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
          } catch (const std::invalid_argument& e) {  // the model refuses the point's scene
            pt.status = continuum::SweepPoint::Status::failed;
            pt.message = e.what();
          } catch (const std::domain_error& e) {  // outside the domain of the model
            pt.status = continuum::SweepPoint::Status::failed;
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
         "hold_up_over_d,R_a_effective,regime,newton_iterations,wall_time_s,message\n";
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
      csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},\n", r.model, status, f(sm.h),
                         f(sm.u_b), f(sm.u_s), f(sm.u_b_over_u_s), f(sm.l_s), f(sm.u_b_over_sqrt_T_b),
                         f(p.result.h_b), f(sm.u_mean), f(p.scene.hold_up), f(p.scene.R_a),
                         slip_regime(sm.u_b_over_u_s),
                         f(get("newton_iterations")), f(get("wall_time_s")));
    } else {
      csv += fmt::format("{},{},,,,,,,,,{:.8g},{:.8g},,,,{}\n", r.model, status, p.scene.hold_up, p.scene.R_a,
                         csv_escape(p.message));
    }
  }
  if (tally) *tally = t;
  return csv;
}

namespace {

// The flow-rule figure scales h by h_stop(theta): where the sweep cannot give the model's own
// (no thickness axis, or no layer that stops), it uses the paper's eq. 2.2, evaluated here so
// that the law and its constants stay in continuum/closures.cpp; beta draws Pouliquen's rule,
// and the regime bounds are slip_regime's.
std::vector<std::string> plot_arguments(const SweepSpec& s, const fs::path& out) {
  std::vector<double> thetas{s.base.flow.theta_deg};
  for (const auto& a : s.axes)
    if (a.parameter == SweepAxisParameter::theta_deg) thetas = a.values;
  std::string hstop;
  for (double th : thetas) {
    const double h = continuum::hstop_over_d(th, continuum::HstopParameters{});
    if (std::isfinite(h) && h > 0)  // theta as table.csv writes it, so that the script finds it
      hstop += fmt::format("{}{:.10g}={:.8g}", hstop.empty() ? "" : ",", th, h);
  }
  std::vector<std::string> args{"--out", out.string()};
  if (!hstop.empty()) args.insert(args.end(), {"--paper-hstop", hstop});
  const double beta = continuum::shallow::PouliquenForterreFriction{}.beta;
  args.insert(args.end(), {"--pouliquen-beta", fmt::format("{:g}", beta), "--regime-bounds",
                           fmt::format("{:g},{:g}", kNoSlipBelow, kSlipFrom), (out / "table.csv").string()});
  return args;
}

}  // namespace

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
    if (!run_plot_script("plot_sweep.py", plot_arguments(s, out), &why))
      std::cerr << "basalt sweep: plots not written: " << why << "\n";
  }
  return t.failed > 0 ? 1 : 0;
}

}  // namespace basalt::coupling
