// `basalt shallow-closures CASE --out FILE`: the closures of the depth-averaged solver tabulated
// from a steady column model of the case's material (shallow_closure.hpp; docs/shallow-closures.md,
// "Closures from the column").
#include <algorithm>
#include <chrono>
#include <iostream>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>

#include "basalt/continuum/local_model.hpp"
#include "basalt/continuum/nonlocal_model.hpp"
#include "basalt/coupling/output.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/coupling/shallow_case.hpp"
#include "basalt/coupling/solve_command.hpp"

namespace basalt::coupling {

namespace shallow = continuum::shallow;

namespace {

// Where the model's constants come from: the compiled defaults are the calibration file's.
std::string nonlocal_constants(const continuum::NonlocalClosure& c) {
  const continuum::NonlocalClosure d{};
  const bool calibrated = c.A == d.A && c.wall_slip_factor == d.wall_slip_factor &&
                          c.critical_roughness == d.critical_roughness &&
                          c.wall_fluidity_rough == d.wall_fluidity_rough &&
                          c.wall_fluidity_slip == d.wall_fluidity_slip;
  return fmt::format("A = {}, wall_slip_factor = {}, critical_roughness = {}, wall_fluidity_rough = {}, "
                     "wall_fluidity_slip = {} ({})",
                     c.A, c.wall_slip_factor, c.critical_roughness, c.wall_fluidity_rough, c.wall_fluidity_slip,
                     calibrated ? "cases/calibration/nonlocal.toml, the compiled defaults"
                                : "the case's [continuum.nonlocal], not the shipped calibration");
}

}  // namespace

int shallow_closures_command(const ShallowClosuresRequest& r) {
  // The table needs closures smooth over its whole (theta, R_a, h) grid: the nonlocal model on its
  // calibrated closure (N6), not on the measured wall, whose cells stand at three slopes and the
  // campaign's bases and which falls back on the closure outside them (docs/shallow-closures.md).
  Case c = load_case(r.case_path);
  c.continuum.nonlocal_wall = continuum::NonlocalWallSource::calibrated;
  const auto& names = continuum_model_names();
  if (std::find(names.begin(), names.end(), r.model) == names.end())
    throw CaseError("(command line)", 0, 0, "--model", r.model, "must be one of " + continuum_model_list());
  const continuum::ContinuumScene base = continuum_scene(c);
  const continuum::NonlocalModelParameters nl = nonlocal_parameters(c);
  const shallow::SteadySolve solve = [&](double theta_deg, double R_a, double h) {
    continuum::ContinuumScene s = base;
    s.theta_deg = theta_deg;
    s.R_a = R_a;
    return shallow::solve_at_depth(
        [&](const continuum::ContinuumScene& at) { return solve_scene(c, at, r.model); }, s, h, nl.mu_I, nl.phi_I);
  };

  const auto t0 = std::chrono::steady_clock::now();
  shallow::ClosureTable table;
  try {
    table = shallow::tabulate_closures(r.grid, solve, r.threads);
  } catch (const std::invalid_argument& e) {
    throw CaseError("(command line)", 0, 0, "the grid (--R-a, --h, --branch-nodes, --froude-max)", "as given",
                    e.what());
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::vector<std::pair<std::string, std::string>> head = {
      {"basalt", "closure table of the depth-averaged solver (docs/shallow-closures.md, \"Closures from the column\")"},
      {"format", "1"},
      {"model", r.model},
      {"case", c.source},
      {"material", fmt::format("mu_pw = {}, e_n_base = {}, e_n = {}, mu_p = {} (of the case)", base.mu_pw,
                               base.e_n_base, base.kinetic.e_n, base.kinetic.mu_p)},
      {"mu_I", fmt::format("mu_s = {}, mu_inf = {}, I0 = {}", nl.mu_I.mu_s, nl.mu_I.mu_inf, nl.mu_I.I0)},
      {"phi_I", fmt::format("phi_c = {}, kappa = {} (linear)", nl.phi_I.phi_c, nl.phi_I.kappa)},
      {"h_stop", fmt::format("A = {}, theta1_deg = {}, theta2_deg = {} (paper eq. 2.2, imposed by the model)",
                             nl.hstop.A, nl.hstop.theta1_deg, nl.hstop.theta2_deg)},
  };
  if (r.model == "nonlocal") {
    head.emplace_back("nonlocal", nonlocal_constants(nl.closure));
    head.emplace_back("nodes", std::to_string(nl.nodes));
  }
  head.emplace_back("code", "basalt " + code_version());
  head.emplace_back("command", r.command);
  const unsigned threads = r.threads == 0 ? std::max(1u, std::thread::hardware_concurrency()) : r.threads;
  head.emplace_back("tabulation_time_s", fmt::format("{:.2f} ({} thread{})", seconds, threads, threads == 1 ? "" : "s"));
  head.emplace_back("units", "h in d, velocities in sqrt(g d), theta in degrees; s = position along the steady "
                             "branch of (R_a, h), 0 at its edge theta_stop, 1 at its top");
  head.emplace_back("definitions", "u_mean = int phi u / int phi; alpha = int phi u^2 int phi / (int phi u)^2; "
                                   "K = int P / (cos theta phibar h^2/2); u_b = u at z = 0.5 d; mu_b = tan theta");
  table.provenance.insert(table.provenance.begin(), head.begin(), head.end());

  if (r.out.has_parent_path()) std::filesystem::create_directories(r.out.parent_path());
  write_file_atomically(r.out, shallow::closure_table_csv(table));
  std::size_t rows = 0;
  for (const auto& b : table.blocks) rows += b.rows.size();
  std::cout << fmt::format("shallow-closures {}: {} roughnesses, {} depths, {} nodes per branch in {:.2f} s -> {}\n",
                           r.model, table.blocks.size(), rows, table.s.size(), seconds, r.out.string());
  return 0;
}

}  // namespace basalt::coupling
