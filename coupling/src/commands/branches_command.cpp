#include "basalt/coupling/branches_command.hpp"

#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <stdexcept>

#include "basalt/coupling/case.hpp"
#include "basalt/coupling/output.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/coupling/solve_command.hpp"

namespace basalt::coupling {
namespace fs = std::filesystem;
using continuum::Branch;
using continuum::BranchParameter;
using continuum::BranchPoint;
using continuum::BranchReport;
using continuum::SweepPoint;

namespace {

// The column name of the parameter in the outputs (the hold-up in the sweep tables' name).
std::string column_name(BranchParameter p) {
  return p == BranchParameter::hold_up ? "hold_up_over_d" : continuum::to_string(p);
}

// A number for the CSV: empty when not finite (the convention of table.csv).
std::string num(double v) { return std::isfinite(v) ? fmt::format("{:.10g}", v) : std::string(); }
// A number for the JSON: null when not finite.
std::string jnum(double v) { return std::isfinite(v) ? fmt::format("{:.10g}", v) : std::string("null"); }

std::string jstr(const std::string& s) {
  std::string o = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      o += '\\';
      o += ch;
    } else if (c < 0x20) {
      o += fmt::format("\\u{:04x}", static_cast<unsigned>(c));
    } else {
      o += ch;
    }
  }
  return o + "\"";
}

std::string stability_word(const BranchPoint& q) {
  if (!q.stability_known) return "";
  return q.stable ? "stable" : "unstable";
}

std::string branch_stability(const Branch& b) {
  if (b.stable()) return "stable";
  if (b.unstable()) return "unstable";
  for (const auto& q : b.points)
    if (q.stability_known) return "mixed";
  return "unknown";
}

std::string branch_levitation(const Branch& b) {
  if (b.levitated()) return "levitated";
  return b.any_levitated() ? "partly levitated" : "not levitated";
}

std::string status_word(SweepPoint::Status s) {
  switch (s) {
    case SweepPoint::Status::converged: return "converged";
    case SweepPoint::Status::no_steady_flow: return "no_steady_flow";
    case SweepPoint::Status::failed: return "failed";
  }
  return "failed";
}

}  // namespace

BranchParameter branch_parameter(const std::string& name) {
  if (name == "theta") return BranchParameter::theta_deg;
  if (name == "R_a") return BranchParameter::R_a;
  if (name == "hold_up") return BranchParameter::hold_up;
  throw std::invalid_argument("--parameter '" + name + "' is not available (allowed: theta, R_a, hold_up)");
}

std::string branches_csv(const BranchReport& r, const std::string& case_name, const std::string& command) {
  const std::string pname = column_name(r.continuation.parameter);
  std::string csv = fmt::format(
      "# branches: {}\n# case: {}\n# code: basalt {}\n"
      "# units: velocities in sqrt(g d), lengths in d, T in g d, eigenvalues in 1/sqrt(d/g)\n"
      "# levitated: the wall's collisional pressure below its kinetic one, 2 (1 + e_n) phi_wall g0 < 1\n",
      command, case_name, code_version());
  csv += "curve,branch,point," + pname +
         ",arclength,dp_ds,fold,T_wall,phi_wall,u_wall,u_s,u_mean,h_over_d,collisional_ratio_wall,levitated,"
         "stability,unstable_modes,leading_eigenvalue_re,leading_eigenvalue_im,residual,mesh_nodes\n";
  for (const Branch& b : r.branches) {
    for (std::size_t i = 0; i < b.points.size(); ++i) {
      const BranchPoint& q = b.points[i];
      csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", b.curve, b.id, i,
                         num(q.parameter), num(q.arclength), num(q.dp_ds), q.fold ? 1 : 0, num(q.T_wall),
                         num(q.phi_wall), num(q.u_wall), num(q.u_s), num(q.u_mean), num(q.h),
                         num(q.collisional_ratio), q.levitated ? 1 : 0, stability_word(q),
                         q.stability_known ? std::to_string(q.unstable_modes) : std::string(),
                         q.stability_known ? num(q.leading_eigenvalue.real()) : std::string(),
                         q.stability_known ? num(q.leading_eigenvalue.imag() + 0.0) : std::string(), num(q.residual),
                         q.state.m.size());
    }
  }
  return csv;
}

std::string branches_summary_json(const BranchReport& r, const std::string& case_name, const std::string& command) {
  const std::string pname = column_name(r.continuation.parameter);
  std::string o = "{\n";
  o += "  \"case\": " + jstr(case_name) + ",\n";
  o += "  \"model\": \"column\",\n";
  o += "  \"code_version\": " + jstr(code_version()) + ",\n";
  o += "  \"command\": " + jstr(command) + ",\n";
  o += "  \"units\": \"velocities in sqrt(g d), lengths in d, T in g d, eigenvalues in 1/sqrt(d/g)\",\n";
  o += "  \"parameter\": " + jstr(pname) + ",\n";
  o += "  \"from\": " + jnum(r.continuation.from) + ",\n  \"to\": " + jnum(r.continuation.to) + ",\n";
  o += "  \"stability_capacity\": " +
       jstr(r.continuation.capacity == continuum::StabilityCapacity::isobaric ? "isobaric" : "isochoric") + ",\n";
  o += "  \"levitation_criterion\": \"2 (1 + e_n) phi_wall g0(phi_wall) < 1 (collisional below kinetic pressure at the wall)\",\n";
  o += "  \"curves\": " + std::to_string(r.curves) + ",\n";
  o += "  \"wall_time_s\": " + jnum(r.wall_time_s) + ",\n";
  o += "  \"folds\": [";
  for (std::size_t i = 0; i < r.folds.size(); ++i) {
    const BranchPoint& f = r.folds[i];
    o += fmt::format("{}\n    {{\"{}\": {}, \"T_wall\": {}, \"phi_wall\": {}, \"u_s\": {}, \"leading_eigenvalue\": {}, \"levitated\": {}}}",
                     i ? "," : "", pname, jnum(f.parameter), jnum(f.T_wall), jnum(f.phi_wall), jnum(f.u_s),
                     f.stability_known ? jnum(f.leading_eigenvalue.real()) : std::string("null"),
                     f.levitated ? "true" : "false");
  }
  o += r.folds.empty() ? "],\n" : "\n  ],\n";
  o += "  \"branches\": [";
  for (std::size_t i = 0; i < r.branches.size(); ++i) {
    const Branch& b = r.branches[i];
    double pmin = INFINITY, pmax = -INFINITY, tmin = INFINITY, tmax = -INFINITY;
    for (const auto& q : b.points) {
      pmin = std::min(pmin, q.parameter);
      pmax = std::max(pmax, q.parameter);
      tmin = std::min(tmin, q.T_wall);
      tmax = std::max(tmax, q.T_wall);
    }
    o += fmt::format(
        "{}\n    {{\"id\": {}, \"curve\": {}, \"points\": {}, \"{}_min\": {}, \"{}_max\": {}, \"T_wall_min\": {}, "
        "\"T_wall_max\": {}, \"stability\": {}, \"levitation\": {}, \"start\": {}, \"end\": {}}}",
        i ? "," : "", b.id, b.curve, b.points.size(), pname, jnum(pmin), pname, jnum(pmax), jnum(tmin), jnum(tmax),
        jstr(branch_stability(b)), jstr(branch_levitation(b)), jstr(b.start), jstr(b.end));
  }
  o += r.branches.empty() ? "],\n" : "\n  ],\n";
  o += "  \"reached_by_cold_start\": [";
  for (std::size_t i = 0; i < r.reached.size(); ++i) {
    const auto& t = r.reached[i];
    const bool ok = t.status == SweepPoint::Status::converged;
    o += fmt::format("{}\n    {{\"{}\": {}, \"status\": {}, \"branch\": {}, \"T_wall\": {}, \"phi_wall\": {}, "
                     "\"u_s\": {}, \"levitated\": {}, \"message\": {}}}",
                     i ? "," : "", pname, jnum(t.parameter), jstr(status_word(t.status)),
                     t.branch >= 0 ? std::to_string(t.branch) : std::string("null"), ok ? jnum(t.T_wall) : "null",
                     ok ? jnum(t.phi_wall) : "null", ok ? jnum(t.u_s) : "null", t.levitated ? "true" : "false",
                     jstr(t.message));
  }
  o += r.reached.empty() ? "],\n" : "\n  ],\n";
  o += "  \"notes\": [";
  for (std::size_t i = 0; i < r.notes.size(); ++i) o += std::string(i ? "," : "") + "\n    " + jstr(r.notes[i]);
  o += r.notes.empty() ? "]\n" : "\n  ]\n";
  return o + "}\n";
}

int branches_command(const BranchesRequest& req) {
  const Case c = load_case(req.case_path);
  continuum::ContinuationOptions opt;
  opt.parameter = branch_parameter(req.parameter);
  opt.from = req.from;
  opt.to = req.to;
  opt.seeds = req.seeds;
  const continuum::ContinuumScene scene = continuum_scene(c);
  const BranchReport r = continuum::trace_branches(scene, column_options(c), opt);
  fs::create_directories(req.out);
  write_file_atomically(req.out / "branches.csv", branches_csv(r, c.name, req.command));
  write_file_atomically(req.out / "summary.json", branches_summary_json(r, c.name, req.command));
  const std::string pname = column_name(opt.parameter);
  std::cout << fmt::format("{}: {} branch(es) on {} curve(s), {} fold(s) over {} in [{:g}, {:g}] ({:.2f} s) -> {}\n",
                           c.name, r.branches.size(), r.curves, r.folds.size(), pname, opt.from, opt.to,
                           r.wall_time_s, req.out.string());
  for (const auto& f : r.folds)
    std::cout << fmt::format("  fold at {} = {:.6g}: T_wall = {:.4g}, phi_wall = {:.4f}\n", pname, f.parameter,
                             f.T_wall, f.phi_wall);
  for (const Branch& b : r.branches) {
    double pmin = INFINITY, pmax = -INFINITY;
    for (const auto& q : b.points) {
      pmin = std::min(pmin, q.parameter);
      pmax = std::max(pmax, q.parameter);
    }
    std::cout << fmt::format("  branch {}: {} in [{:.6g}, {:.6g}], {} points, {}, {}\n", b.id, pname, pmin, pmax,
                             b.points.size(), branch_stability(b), branch_levitation(b));
  }
  for (const auto& t : r.reached) {
    if (t.status != SweepPoint::Status::converged) {
      std::cout << fmt::format("  cold start at {} = {:g}: {}\n", pname, t.parameter, t.message);
      continue;
    }
    std::cout << fmt::format("  cold start at {} = {:g}: branch {} (T_wall = {:.4g}, phi_wall = {:.4f}){}\n", pname,
                             t.parameter, t.branch, t.T_wall, t.phi_wall, t.levitated ? ", LEVITATED" : "");
    if (t.levitated)
      std::cerr << fmt::format("basalt branches: {}: at {} = {:g} the cold start reaches a levitated state "
                               "(phi_wall = {:.4f}, T_wall = {:.4g})\n",
                               req.case_path, pname, t.parameter, t.phi_wall, t.T_wall);
  }
  return r.branches.empty() ? 3 : 0;
}

}  // namespace basalt::coupling
