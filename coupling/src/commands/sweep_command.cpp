#include "basalt/coupling/sweep_command.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iostream>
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
#include "io/toml_section.hpp"

namespace basalt::coupling {
namespace fs = std::filesystem;
namespace {

using Table = toml_input::Section;

const std::map<std::string, SweepAxisParameter> kAxisNames = {
    {"R_a", SweepAxisParameter::R_a},           {"theta_deg", SweepAxisParameter::theta_deg},
    {"hold_up_over_d", SweepAxisParameter::hold_up_over_d},
    {"H_over_d", SweepAxisParameter::H_over_d}, {"e_n", SweepAxisParameter::e_n},
    {"mu_p", SweepAxisParameter::mu_p},         {"e_n_base", SweepAxisParameter::e_n_base}};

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

// Why one value of an axis is refused ("" when it is allowed): it must lie inside the quantity's
// range and, for a thickness solved by the column, above the column's free-surface cutoff (the
// case check's m_eps < hold_up / 100).
std::string axis_value_problem(const SweepSpec& s, SweepAxisParameter p, double v) {
  const AxisRange r = axis_range(p);
  if (!r.contains(v)) return "must be in " + r.text();
  if (p == SweepAxisParameter::R_a && s.base.base.kind == BaseKind::random) {
    const double ra_min = min_random_roughness(s.base.base.size_ratio);
    if (!(v >= ra_min * (1 - 1e-12)))
      return fmt::format("must be >= {:.6g} on this case's random base (size_ratio r = {}): a lower mean "
                         "R_a needs a coverage above {}, the densest random base basalt generates",
                         ra_min, s.base.base.size_ratio, dem::kRandomBaseMaxCoverage);
  }
  const double M = hold_up_of(p, v);
  const bool column = std::find(s.models.begin(), s.models.end(), "column") != s.models.end();
  const double m_eps = s.base.continuum.column.m_eps;
  if (column && std::isfinite(M) && !(m_eps < 0.01 * M))
    return fmt::format("gives a hold-up of {:g} d, below 100 m_eps = {:g} d (the column model's "
                       "free-surface cutoff, [continuum.column] m_eps of the case)", M, 100 * m_eps);
  return "";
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

void read_models(SweepSpec& s, const Table& top) {
  const std::string allowed = continuum_model_list();
  const toml::array* names = top.array("models", "model names (allowed: " + allowed + ")");
  if (!names) return;
  if (names->empty()) top.fail("models", "must be a non-empty array of model names (allowed: " + allowed + ")");
  const auto& known = continuum_model_names();
  s.models.clear();
  for (const auto& e : *names) {  // each element refused at its own line
    const auto* name = e.as_string();
    if (!name || std::find(known.begin(), known.end(), name->get()) == known.end())
      top.fail_element("models", e, "allowed: " + allowed);
    if (std::find(s.models.begin(), s.models.end(), name->get()) != s.models.end())
      top.fail_element("models", e, "names the model twice");
    s.models.push_back(name->get());
  }
}

// An axis of values or of start/stop/count; every value is checked (a range by its ends, which
// bound every point between them since each allowed range is an interval).
SweepAxis read_axis(const SweepSpec& s, const Table& a) {
  a.only({"parameter", "values", "start", "stop", "count"});
  const toml::node* p = a.find("parameter");
  const std::string name = p && p->is_string() ? p->as_string()->get() : "";
  if (!kAxisNames.count(name)) a.fail("parameter", "allowed: " + allowed_list(kAxisNames));
  SweepAxis axis{kAxisNames.at(name), name, {}};
  const bool range = a.has("start") || a.has("stop") || a.has("count");
  if (a.has("values") && range) a.fail("values", "give values or start/stop/count, not both");
  if (const toml::array* values = a.array("values", "numbers")) {
    if (values->empty()) a.fail("values", "must be a non-empty array of numbers");
    if (values->size() > kMaxAxisPoints)
      a.fail_described("values", fmt::format("({} values)", values->size()),
                       fmt::format("at most {} values per axis", kMaxAxisPoints));
    for (const auto& e : *values) {  // each element refused at its own line
      axis.values.push_back(a.number_element("values", e));
      if (const std::string why = axis_value_problem(s, axis.parameter, axis.values.back()); !why.empty())
        a.fail_element("values", e, why);
    }
    return axis;
  }
  if (!range) a.fail("values", "give values = [...] or start, stop and count");
  for (const char* k : {"start", "stop", "count"})
    if (!a.has(k)) a.fail(k, "needed with start/stop/count (or give values)");
  const std::int64_t count = toml_input::integer_in(a, "count", 1, static_cast<std::int64_t>(kMaxAxisPoints),
                                                    fmt::format("must be an integer in [1, {}]", kMaxAxisPoints));
  double ends[2];
  for (int e = 0; e < 2; ++e) {
    const char* k = e == 0 ? "start" : "stop";
    ends[e] = *a.number(k);
    if (const std::string why = axis_value_problem(s, axis.parameter, ends[e]); !why.empty()) a.fail(k, why);
  }
  // (1 - w) start + w stop: exact at both ends, and no overflow of stop - start.
  const auto n = static_cast<std::size_t>(count);
  for (std::size_t i = 0; i < n; ++i) {
    const double w = n == 1 ? 0.0 : static_cast<double>(i) / static_cast<double>(n - 1);
    axis.values.push_back((1 - w) * ends[0] + w * ends[1]);
  }
  return axis;
}

}  // namespace

SweepSpec parse_sweep(std::string_view text, const std::string& path) {
  const toml::table root = toml_input::parse_document(text, path);
  // Read like every basalt file (toml_section.hpp): the same messages, the same "did you mean".
  const toml_input::Doc doc{path, toml_input::split_lines(text)};
  const Table top(doc, &root, "", 1);
  top.only({"case", "models", "threads", "axis"});
  SweepSpec s;
  s.source = path;
  const toml::node* c = top.find("case");
  const std::string case_file = c && c->is_string() ? c->as_string()->get() : "";
  if (case_file.empty()) top.fail("case", "required: the path of the base case file, relative to the sweep file");
  const fs::path case_path = fs::path(path).parent_path() / case_file;
  std::error_code ec;
  if (!fs::is_regular_file(case_path, ec))
    top.fail("case", fmt::format("{} is not a case file (no such file, or not a regular file)", case_path.string()));
  s.base = load_case(case_path.string());
  read_models(s, top);
  if (top.has("threads"))
    s.threads = static_cast<unsigned>(toml_input::integer_in(
        top, "threads", 0, kMaxSweepThreads, fmt::format("must be an integer in [0, {}] (0: all cores)", kMaxSweepThreads)));
  const std::vector<Table> axes =
      top.tables("axis", "at least one [[axis]] table with parameter and values (or start, stop, count)");
  double solves = static_cast<double>(s.models.size());
  for (const Table& a : axes) {
    SweepAxis axis = read_axis(s, a);
    for (std::size_t k = 0; k < s.axes.size(); ++k)
      if (quantity_of(s.axes[k].parameter) == quantity_of(axis.parameter))
        a.fail("parameter", fmt::format("axis[{}] ({}) sweeps the same quantity already", k, s.axes[k].name));
    solves *= static_cast<double>(axis.values.size());
    if (solves > static_cast<double>(kMaxSweepSolves))
      a.fail_described("", fmt::format("({} points)", axis.values.size()),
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
  // The hold-up is written once: as its axis where it is swept, else as a result column (an
  // H_over_d axis sets it through the column's phi).
  const bool hold_up_swept = std::any_of(s.axes.begin(), s.axes.end(), [](const SweepAxis& a) {
    return a.parameter == SweepAxisParameter::hold_up_over_d;
  });
  const auto hold_up_cell = [&](const std::string& cell) { return hold_up_swept ? std::string() : cell + ","; };
  for (const auto& a : s.axes) csv += a.name + ",";
  csv += "model,status,h_over_d,u_b,u_s,u_b_over_u_s,l_s,u_b_over_sqrt_T_b,h_b_over_d,u_mean," +
         hold_up_cell("hold_up_over_d") + "R_a_effective,regime,newton_iterations,wall_time_s,message\n";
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
      csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{}{},{},{},{},\n", r.model, status, f(sm.h),
                         f(sm.u_b), f(sm.u_s), f(sm.u_b_over_u_s), f(sm.l_s), f(sm.u_b_over_sqrt_T_b),
                         f(p.result.h_b), f(sm.u_mean), hold_up_cell(f(p.scene.hold_up)), f(p.scene.R_a),
                         slip_regime(sm.u_b_over_u_s),
                         f(get("newton_iterations")), f(get("wall_time_s")));
    } else {
      csv += fmt::format("{},{},,,,,,,,,{}{:.8g},,,,{}\n", r.model, status,
                         hold_up_cell(fmt::format("{:.8g}", p.scene.hold_up)), p.scene.R_a,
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
