// `basalt shallow`: run a depth-averaged scene and write its fields, front and figure
// (shallow_case.hpp; docs/shallow.md, "Outputs").
#include <chrono>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "basalt/coupling/output.hpp"
#include "basalt/coupling/shallow_case.hpp"

namespace basalt::coupling {

namespace fs = std::filesystem;
namespace shallow = continuum::shallow;

namespace {

// A value for the CSV files: never NaN or infinity (the run stops before writing one).
std::string number(double x) { return fmt::format("{:.10g}", x); }

std::string csv_header(const ShallowCase& c, const std::string& units) {
  return fmt::format("# case: {}\n# model: shallow\n# source: {}\n# code: basalt {}\n# units: {}\n", c.name,
                     c.source, code_version(), units);
}

// The extent of the material: the faces of the first and last cells deeper than the threshold.
struct Extent {
  bool found = false;  // some cell is deeper, and some cell is not
  double rear = 0, front = 0;
};

Extent extent_of(const shallow::Solver& s, double threshold) {
  Extent e;
  const auto& h = s.state().h;
  int first = -1, last = -1, shallow_cells = 0;
  for (int i = 0; i < static_cast<int>(h.size()); ++i) {
    if (h[i] > threshold) {
      if (first < 0) first = i;
      last = i;
    } else {
      ++shallow_cells;
    }
  }
  if (first < 0 || shallow_cells == 0) return e;
  e.found = true;
  e.rear = first * s.dx();
  e.front = (last + 1) * s.dx();
  return e;
}

void append_fields(std::string& out, const shallow::Solver& s) {
  const auto& st = s.state();
  for (int i = 0; i < static_cast<int>(st.h.size()); ++i) {
    const double h = st.h[i], u = s.velocity(i);
    if (!std::isfinite(h) || !std::isfinite(st.q[i]))
      throw std::runtime_error(fmt::format("the solution is not finite at t = {:g}, x/d = {:g}", s.time(),
                                           s.x_centre(i)));
    out += fmt::format("{},{},{},{},{}\n", number(s.time()), number(s.x_centre(i)), number(h), number(u),
                       number(h * u));
  }
}

}  // namespace

int shallow_command(const ShallowCase& c, const fs::path& out, bool plot) {
  fs::create_directories(out);
  OutputDirLock lock(out);
  shallow::Solver solver(shallow_scene(c), shallow_initial_state(c));
  const double mass_start = solver.mass();

  std::string fields = csv_header(c, "t in sqrt(d/g), x/d along the slope, h/d normal to it, u_mean in "
                                     "sqrt(g d), flux = h u_mean in d sqrt(g d)");
  fields += "t,x_over_d,h_over_d,u_mean,flux\n";
  std::string front = csv_header(c, "t in sqrt(d/g), x/d of the downstream and upstream faces of the cells "
                                    "deeper than " + number(c.front_threshold_over_d) + " d");
  front += "t,x_front_over_d,x_rear_over_d\n";
  bool has_front = false;
  auto record = [&] {
    append_fields(fields, solver);
    if (const Extent e = extent_of(solver, c.front_threshold_over_d); e.found) {
      has_front = true;
      front += fmt::format("{},{},{}\n", number(solver.time()), number(e.front), number(e.rear));
    }
  };

  double solve_seconds = 0;
  record();
  const auto outputs = static_cast<long long>(std::ceil(c.t_end / c.output_every - 1e-9));
  for (long long k = 1; k <= outputs; ++k) {
    const double t = std::min(c.t_end, static_cast<double>(k) * c.output_every);
    const auto t0 = std::chrono::steady_clock::now();
    solver.advance_to(t, c.cfl);
    solve_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    record();
  }

  const auto& b = solver.boundary_mass();
  const double mass_end = solver.mass();
  const double imbalance = mass_end - mass_start - b.in_upstream + b.out_downstream;
  JsonObject summary;
  summary.set("case", c.name)
      .set("model", std::string("shallow"))
      .set("code_version", code_version())
      .set("source", c.source)
      .set("theta_deg", c.theta_deg)
      .set("length_over_d", c.length_over_d)
      .set("cells", static_cast<long long>(c.cells))
      .set("friction_law", c.friction_law)
      .set("alpha", c.alpha)
      .set("normal_stress_factor", c.normal_stress_factor)
      .set("t_end", solver.time())
      .set("steps", static_cast<long long>(solver.steps()))
      .set("wall_time_s", solve_seconds)
      .set("mass_start", mass_start)
      .set("mass_end", mass_end)
      .set("mass_in_upstream", b.in_upstream)
      .set("mass_out_downstream", b.out_downstream)
      .set("mass_balance_error", imbalance / std::max(mass_start, 1e-300))
      .set("has_front", has_front)
      .set("stretches", static_cast<long long>(c.stretches.size()));
  if (c.friction_law == "table")
    summary.set("friction_table", c.friction_table)
        .set("alpha_from_table", c.alpha_from_table)
        .set("normal_stress_factor_from_table", c.normal_stress_factor_from_table);
  for (std::size_t k = 0; k < c.stretches.size(); ++k) {
    const auto& s = c.stretches[k];
    summary.set(fmt::format("stretch{}_from_x_over_d", k), s.from_x_over_d)
        .set(fmt::format("stretch{}_R_a", k), s.R_a)
        .set(fmt::format("stretch{}_development_time", k), s.development_time)
        .set(fmt::format("stretch{}_level_over_d", k), s.level_over_d);
    if (s.mu_pw) summary.set(fmt::format("stretch{}_mu_pw", k), *s.mu_pw);
  }
  if (const Extent e = extent_of(solver, c.front_threshold_over_d); e.found)
    summary.set("x_front_over_d", e.front).set("x_rear_over_d", e.rear);

  write_file_atomically(out / "fields.csv", fields);
  if (has_front) write_file_atomically(out / "front.csv", front);
  write_file_atomically(out / "summary.json", summary.str());
  std::cout << fmt::format("shallow {}: {} steps to t = {:g} in {:.3f} s; mass {:.6g} -> {:.6g} (in {:.4g}, out "
                           "{:.4g}) -> {}\n",
                           c.name, solver.steps(), solver.time(), solve_seconds, mass_start, mass_end,
                           b.in_upstream, b.out_downstream, out.string());
  if (plot && c.plot) {
    std::vector<std::string> args{"--fields", (out / "fields.csv").string(), "--out", (out / "spacetime.png").string(),
                                  "--title", c.name};
    if (has_front) {
      args.emplace_back("--front");
      args.push_back((out / "front.csv").string());
    }
    std::string why;
    if (!run_plot_script("plot_shallow.py", args, &why)) throw std::runtime_error("plot not written: " + why);
  }
  return 0;
}

}  // namespace basalt::coupling
