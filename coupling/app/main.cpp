// The `basalt` command line. Each subcommand is a thin shell around the library: parse, call,
// report. Exit status: 0 success, 1 failure while running, 2 bad input (case file, dump or command
// line), 3 the scene has no steady flow in the requested model.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include "basalt/continuum/local_model.hpp"
#include "basalt/coupling/branches_command.hpp"
#include "basalt/coupling/case.hpp"
#include "basalt/coupling/closures_report.hpp"
#include "basalt/coupling/calibrate_command.hpp"
#include "basalt/coupling/compare_command.hpp"
#include "basalt/coupling/compare_fields_command.hpp"
#include "basalt/coupling/export_deck.hpp"
#include "basalt/coupling/fields_compare.hpp"
#include "basalt/coupling/import_fit_commands.hpp"
#include "basalt/coupling/lammps_dump.hpp"
#include "basalt/coupling/output.hpp"
#include "basalt/coupling/run_command.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/coupling/shallow_case.hpp"
#include "basalt/coupling/shear_command.hpp"
#include "basalt/coupling/wall_shear_command.hpp"
#include "basalt/coupling/solve_command.hpp"
#include "basalt/coupling/sweep_command.hpp"

namespace fs = std::filesystem;
using namespace basalt;

namespace {

coupling::RunOptions run_options(bool resume, bool quiet) {
  coupling::RunOptions o;
  o.resume = resume;
  o.progress = !quiet;
  return o;
}

constexpr int kFailed = 1, kBadInput = 2, kNoSteadyFlow = 3;

int cmd_check(const std::string& path) {
  const auto c = coupling::load_case(path);
  std::cout << coupling::describe_case(c);
  return 0;
}

int cmd_closures(const coupling::ClosureQuery& q) {
  std::cout << coupling::closures_json(q);
  return 0;
}

int cmd_solve(const std::string& path, std::vector<std::string> models, const fs::path& out,
              bool no_plot) {
  const auto c = coupling::load_case(path);
  if (models.empty())
    for (auto m : c.continuum.models) models.emplace_back(coupling::to_string(m));
  // Validate every name before solving anything.
  for (const auto& m : models) {
    bool known = false;
    for (const auto& n : coupling::continuum_model_names()) known |= (n == m);
    if (!known) {
      throw CLI::ValidationError("--model", "'" + m + "' is not available (allowed: " +
                                                coupling::continuum_model_list() + ")");
    }
  }
  const bool plot = c.output.plot && !no_plot;
  int status = 0;
  std::vector<fs::path> csvs;
  const auto scene = coupling::continuum_scene(c);
  for (const auto& m : models) {
    const fs::path dir = models.size() == 1 ? out : out / m;
    try {
      auto solved = coupling::solve_model(c, scene, m);
      coupling::write_model_outputs(c, solved, dir, plot);
      csvs.push_back(dir / "profile.csv");
      const auto& s = solved.result.summary;
      std::cout << fmt::format(
          "{:<12} h = {:.3f} d  u_b = {:.4f}  u_s = {:.4f}  u_mean = {:.4f}  l_s = {:.3f}  "
          "({:.2f} ms) -> {}\n",
          m, s.h, s.u_b, s.u_s, s.u_mean, s.l_s, 1e3 * solved.wall_time_s, dir.string());
    } catch (const continuum::NoSteadyFlow& e) {
      std::cerr << fmt::format("basalt solve: {}: model {}: {}\n", path, m, e.what());
      if (status == 0) status = kNoSteadyFlow;
    } catch (const continuum::ColumnSolveError& e) {
      std::cerr << fmt::format("basalt solve: {}: model {}: did not converge: {}\n  residual {:.3g}; "
                               "last converged: {}\n", path, m, e.what(), e.residual_norm(),
                               e.last_converged());
      for (const auto& h : e.history())
        std::cerr << fmt::format("  {} parameter {:.4g}: {} iterations, residual {:.3g}, flag {}\n",
                                 h.stage, h.parameter, h.iterations, h.residual, h.flag);
      status = kFailed;
    }
  }
  if (plot && csvs.size() > 1) {
    std::string why;
    if (!coupling::plot_profiles(csvs, out / "profiles.png", c.name, &why))
      throw std::runtime_error("plot not written: " + why);
  }
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"basalt: granular flow down smooth and rough inclines, DEM and continuum side by side"};
  app.set_version_flag("--version", "basalt " + basalt::coupling::code_version());
  app.require_subcommand(1);

  std::string case_path;
  auto* check = app.add_subcommand("check", "validate a case file and print the resolved scene");
  check->add_option("case", case_path, "case file (TOML)")->required();

  coupling::ClosureQuery q;
  auto* closures = app.add_subcommand("closures", "print the kinetic-theory closures and laws as JSON");
  closures->add_option("--phi", q.phi, "solid volume fraction")->check(CLI::Range(1e-9, 0.58));
  closures->add_option("--e-n", q.e_n, "normal restitution")->check(CLI::Range(1e-9, 1.0));
  closures->add_option("--mu-p", q.mu_p, "interparticle friction")->check(CLI::NonNegativeNumber);
  closures->add_option("--theta", q.theta_deg, "slope angle (deg) for slip laws and h_stop")
      ->check(CLI::Range(0.0, 89.999));
  closures->add_option("--R-a", q.R_a, "base roughness for the slip laws")->check(CLI::Range(0.0, 1.0));
  closures->add_option("--mu-pw", q.mu_pw, "particle-wall friction")->check(CLI::PositiveNumber);
  closures->add_flag("!--no-lambda", q.berzi_lambda, "switch off the paper's extra factor on J");

  std::vector<std::string> models;
  std::string out = "out";
  bool no_plot = false;
  auto* solve = app.add_subcommand("solve", "solve continuum models on a case");
  solve->add_option("case", case_path, "case file (TOML)")->required();
  solve->add_option("--model", models, "local, local_basal, column, nonlocal (repeatable; default: the case's models)");
  solve->add_option("--out", out, "output directory")->required();
  solve->add_flag("--no-plot", no_plot, "do not write the PNG plot");

  bool resume = false, quiet = false;
  auto* run = app.add_subcommand("run", "DEM: fill, run to steady state, average; profiles + series");
  run->add_option("case", case_path, "case file (TOML)")->required();
  run->add_option("--out", out, "output directory")->required();
  run->add_flag("--resume", resume, "continue from OUT/checkpoint.bin when it exists");
  run->add_flag("--quiet", quiet, "no progress line");
  auto* hstop = app.add_subcommand("hstop", "DEM h_stop protocol (paper section 2.3)");
  hstop->add_option("case", case_path, "case file (TOML)")->required();
  hstop->add_option("--out", out, "output directory")->required();
  hstop->add_flag("--resume", resume, "continue from OUT/checkpoint.bin when it exists");
  hstop->add_flag("--quiet", quiet, "no progress line");

  coupling::ImportRequest imp;
  double theta_in = -1, R_a_in = -1, z_base_in = 0;
  long long first_step = std::numeric_limits<long long>::min(), last_step = std::numeric_limits<long long>::max();
  auto* import = app.add_subcommand("import", "LAMMPS/LIGGGHTS dumps -> profiles (model dem)");
  import->add_option("dumps", imp.atom_dumps, "dump custom files (id type x y z vx vy vz radius ...)")
      ->required()->check(CLI::ExistingFile);
  import->add_option("--contacts", imp.contact_dumps, "dump local files of contact forces")
      ->check(CLI::ExistingFile);
  import->add_option("--out", out, "output directory")->required();
  import->add_option("--name", imp.name, "case name written into the outputs");
  import->add_option("--flow-types", imp.settings.flow_types, "atom types of flow particles");
  import->add_option("--base-types", imp.settings.base_types, "atom types of fixed base particles");
  import->add_option("--rho-p", imp.settings.rho_p, "particle density when the dump has no mass")
      ->check(CLI::PositiveNumber);
  auto* zb = import->add_option("--z-base", z_base_in, "dump z of the apparent base surface");
  import->add_option("--first-step", first_step, "first timestep of the averaging window");
  import->add_option("--last-step", last_step, "last timestep of the averaging window");
  import->add_option("--stride", imp.settings.stride, "use every k-th frame")->check(CLI::PositiveNumber);
  import->add_option("--bin", imp.settings.coarse_graining.bin_width, "slab thickness in d")
      ->check(CLI::PositiveNumber);
  import->add_option("--theta", theta_in, "slope (deg): enables the u_Bag fits and h_b")
      ->check(CLI::Range(0.0, 89.999));
  import->add_option("--R-a", R_a_in, "base roughness, recorded in summary.json")->check(CLI::Range(0.0, 1.0));
  import->add_flag("--no-plot", no_plot, "do not write the PNG plot");
  std::string contact_columns;
  import->add_option("--contact-columns", contact_columns,
                     "the contact dump's id1,id2,fx,fy,fz columns, by name or position (#k), e.g. "
                     "#1,#2,#4,#5,#6 for the exported LIGGGHTS deck");
  bool force_on_second = false;
  import->add_flag("--force-on-second", force_on_second,
                   "the contact dump's force is the force on id2 from id1 (default: on id1)");

  std::string export_engine = "liggghts";
  auto* exp = app.add_subcommand("export", "LIGGGHTS/LAMMPS input deck for the same scene");
  exp->add_option("case", case_path, "case file (TOML)")->required();
  exp->add_option("--engine", export_engine, "liggghts (default) or lammps")
      ->check(CLI::IsMember({"liggghts", "lammps"}));
  exp->add_option("--out", out, "output directory")->required();

  std::vector<std::string> fit_inputs;
  auto* fit = app.add_subcommand("fit", "fit the paper's laws to profiles (own or imported DEM)");
  fit->add_option("profiles", fit_inputs, "profile.csv files (summary.json beside each)")
      ->required()->check(CLI::ExistingFile);
  fit->add_option("--out", out, "output directory")->required();
  fit->add_flag("--no-plot", no_plot, "do not write the PNG figures");

  std::vector<std::string> calibrate_runs;
  bool leave_one_out = false;
  auto* calibrate = app.add_subcommand(
      "calibrate", "fit the nonlocal model's closure to stored DEM runs (docs/nonlocal_model.md)");
  calibrate->add_option("runs", calibrate_runs, "run directories (case.toml, dem/profile.csv, dem/summary.json)")
      ->required()->check(CLI::ExistingDirectory);
  calibrate->add_option("--out", out, "the parameter file to write (TOML)")->required();
  calibrate->add_flag("--leave-one-out", leave_one_out, "also predict each run from a fit to the others");
  std::vector<std::string> softness_runs;
  calibrate->add_option("--softness", softness_runs,
                        "with --model column_wall: runs at a node's roughness with another softness (other particles' stiffness), which "
                        "measure how the wall's dilation follows the grains' softness")
      ->check(CLI::ExistingDirectory);
  std::vector<std::string> hstop_runs;
  calibrate->add_option("--hstop", hstop_runs,
                        "with --model pouliquen: h_stop runs (case.toml, hstop.json of `basalt hstop`) whose stop "
                        "angles give the static branch, theta1 and A, of their roughness")
      ->check(CLI::ExistingDirectory);
  std::vector<std::string> friction_files;
  calibrate->add_option("--friction", friction_files,
                        "with --model development: `--model pouliquen` files holding the friction laws of the bases the "
                        "development runs start from and run on")
      ->check(CLI::ExistingFile);
  std::string calibrate_model = "nonlocal";
  calibrate->add_option("--model", calibrate_model,
                        "nonlocal (the fluidity model's base closure, default), kinetic (phi_c of the "
                        "kinetic-theory closures), column_wall (the column's calibrated wall) or pouliquen "
                        "(the basal friction of steady uniform runs, per roughness) or development (how long a layer "
                        "takes to adapt to a new base)")
      ->check(CLI::IsMember({"nonlocal", "kinetic", "column_wall", "pouliquen", "development"}));

  std::string reuse;
  auto* compare = app.add_subcommand("compare", "DEM and every continuum model side by side");
  compare->add_option("case", case_path, "case file (TOML)")->required();
  compare->add_option("--out", out, "output directory")->required();
  compare->add_option("--reuse", reuse, "a finished DEM run or import (its directory) instead of a new run")
      ->check(CLI::ExistingDirectory);
  compare->add_flag("--resume", resume, "resume the DEM run from OUT/dem/checkpoint.bin");
  compare->add_flag("--quiet", quiet, "no progress line");

  std::string sweep_path;
  auto* sweep = app.add_subcommand("sweep", "continuum parameter study with continuation");
  sweep->add_option("sweep", sweep_path, "sweep file (TOML)")->required();
  sweep->add_option("--out", out, "output directory")->required();
  sweep->add_flag("--no-plot", no_plot, "do not write the PNG figures");

  std::string fields_ref, fields_model;
  double wet_h = 0.5;
  auto* compare_fields = app.add_subcommand(
      "compare-fields", "depth-averaged fields side by side: a DEM run against basalt shallow (docs/shallow.md)");
  compare_fields->add_option("reference", fields_ref, "directory with the reference fields.csv (the DEM)")->required();
  compare_fields->add_option("model", fields_model, "directory with the model's fields.csv")->required();
  compare_fields->add_option("--out", out, "output directory")->required();
  compare_fields->add_option("--wet-h", wet_h, "depth (d) above which a bin holds material (default 0.5)")
      ->check(CLI::PositiveNumber);
  auto* shear = app.add_subcommand("shear", "DEM rheometer: homogeneous simple shear at constant volume (docs/dem-simple-shear.md)");
  shear->add_option("case", case_path, "rheometer case file (TOML: name, [particles], [shear])")->required();
  shear->add_option("--out", out, "output directory")->required();
  shear->add_flag("--quiet", quiet, "no progress lines");
  auto* wall_shear = app.add_subcommand(
      "wall-shear", "DEM rheometer with walls: plane shear between two bumpy walls at imposed stresses (docs/dem-wall-shear.md)");
  wall_shear->add_option("case", case_path, "case file (TOML: name, [particles], [base], [wall_shear])")->required();
  wall_shear->add_option("--out", out, "output directory")->required();
  wall_shear->add_flag("--quiet", quiet, "no progress lines");
  wall_shear->add_flag("--resume", resume, "continue from OUT/checkpoint.bin when it exists (also: a longer t_average)");
  auto* shallow = app.add_subcommand("shallow", "depth-averaged flow along the slope (docs/shallow.md)");
  shallow->add_option("case", case_path, "depth-averaged case file (TOML)")->required();
  shallow->add_option("--out", out, "output directory")->required();
  shallow->add_flag("--no-plot", no_plot, "do not write spacetime.png");

  coupling::ShallowClosuresRequest closures_req;
  std::string closures_out;
  auto* shallow_closures = app.add_subcommand(
      "shallow-closures", "tabulate the depth-averaged closures from a column model (docs/shallow-closures.md)");
  shallow_closures->add_option("case", closures_req.case_path, "chute case file: material and model constants")
      ->required();
  shallow_closures->add_option("--out", closures_out, "the table file to write (CSV)")->required();
  shallow_closures->add_option("--model", closures_req.model, "column model (default nonlocal)")
      ->check(CLI::IsMember(coupling::continuum_model_names()));
  shallow_closures->add_option("--R-a", closures_req.grid.R_a, "roughnesses, increasing in [0, 1]");
  shallow_closures->add_option("--h", closures_req.grid.h, "depths h/d, increasing, > 0");
  shallow_closures->add_option("--branch-nodes", closures_req.grid.branch_nodes, "nodes along each steady branch")
      ->check(CLI::Range(4, 1000));
  shallow_closures->add_option("--froude-max", closures_req.grid.froude_max, "top of the branches")
      ->check(CLI::PositiveNumber);
  shallow_closures->add_option("--threads", closures_req.threads,
                               "threads sampling the grid at once (0: every core; the table is the same for any)")
      ->check(CLI::Range(0, 256));

  coupling::BranchesRequest branches_req;
  std::string branches_out;
  auto* branches = app.add_subcommand(
      "branches",
      "every steady branch of the column over a parameter range, with stability (docs/column-branches.md)");
  branches->add_option("case", branches_req.case_path, "case file (TOML)")->required();
  branches->add_option("--parameter", branches_req.parameter, "the continuation parameter: theta, R_a or hold_up")
      ->required()->check(CLI::IsMember({"theta", "R_a", "hold_up"}));
  branches->add_option("--from", branches_req.from, "start of the range (theta in degrees, hold_up in d)")->required();
  branches->add_option("--to", branches_req.to, "end of the range, above --from")->required();
  branches->add_option("--seeds", branches_req.seeds, "cold solves spread over the range (default 5)")
      ->check(CLI::Range(2, 1000));
  branches->add_option("--out", branches_out, "output directory")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kBadInput;
  }

  try {
    if (*check) return cmd_check(case_path);
    if (*closures) return cmd_closures(q);
    if (*solve) return cmd_solve(case_path, models, out, no_plot);
    if (*run) return coupling::run_dem_case(coupling::load_case(case_path), out, run_options(resume, quiet));
    if (*import) {
      if (*zb) imp.settings.z_base = z_base_in;
      if (!contact_columns.empty())
        imp.settings.contact_columns = coupling::parse_contact_columns(contact_columns);
      imp.settings.contact_columns.force_on_first = !force_on_second;
      imp.settings.first_timestep = first_step;
      imp.settings.last_timestep = last_step;
      if (theta_in >= 0) imp.theta_deg = theta_in;
      if (R_a_in >= 0) imp.R_a = R_a_in;
      imp.plot = !no_plot;
      return coupling::import_command(imp, out);
    }
    if (*fit) {
      std::vector<fs::path> files(fit_inputs.begin(), fit_inputs.end());
      return coupling::fit_command(files, out, !no_plot);
    }
    if (*exp)
      return coupling::export_command(coupling::load_case(case_path),
                                      coupling::parse_peer_engine(export_engine), out);
    if (*calibrate) {
      coupling::CalibrateRequest req;
      req.runs.assign(calibrate_runs.begin(), calibrate_runs.end());
      req.out = out;
      req.leave_one_out = leave_one_out;
      req.model = calibrate_model == "kinetic"       ? coupling::CalibratedModel::kinetic
                  : calibrate_model == "column_wall" ? coupling::CalibratedModel::column_wall
                  : calibrate_model == "pouliquen"   ? coupling::CalibratedModel::pouliquen
                  : calibrate_model == "development" ? coupling::CalibratedModel::development
                                                     : coupling::CalibratedModel::nonlocal;
      req.command = "basalt calibrate";
      if (calibrate_model != "nonlocal") req.command += " --model " + calibrate_model;
      for (const auto& r : calibrate_runs) req.command += " " + r;
      // Run lists that only one model reads: recorded in the command, refused with another model.
      auto model_only_runs = [&](const char* flag, const std::vector<std::string>& dirs,
                                 coupling::CalibratedModel only, const char* only_name,
                                 std::vector<std::filesystem::path>& into) {
        into.assign(dirs.begin(), dirs.end());
        if (dirs.empty()) return true;
        if (req.model != only) {
          std::cerr << "basalt calibrate: " << flag << " is for --model " << only_name << " only\n";
          return false;
        }
        req.command += std::string(" ") + flag;
        for (const auto& r : dirs) req.command += " " + r;
        return true;
      };
      if (!model_only_runs("--softness", softness_runs, coupling::CalibratedModel::column_wall, "column_wall",
                           req.softness_runs) ||
          !model_only_runs("--hstop", hstop_runs, coupling::CalibratedModel::pouliquen, "pouliquen", req.hstop_runs) ||
          !model_only_runs("--friction", friction_files, coupling::CalibratedModel::development, "development",
                           req.friction_files))
        return 2;
      req.command += " --out " + out + (leave_one_out ? " --leave-one-out" : "");
      return coupling::calibrate_command(req);
    }
    if (*sweep) return coupling::sweep_command(coupling::load_sweep(sweep_path), out, !no_plot);
    if (*compare) {
      coupling::CompareRequest req;
      if (!reuse.empty()) req.reuse = reuse;
      req.run = run_options(resume, quiet);
      return coupling::compare_command(coupling::load_case(case_path), out, req);
    }
    if (*compare_fields) return coupling::compare_fields_command(fields_ref, fields_model, out, wet_h);
    if (*shear) return coupling::shear_command(coupling::load_shear_case(case_path), out, quiet);
    if (*wall_shear) return coupling::wall_shear_command(coupling::load_wall_shear_case(case_path), out, quiet, resume);
    if (*shallow) return coupling::shallow_command(coupling::load_shallow_case(case_path), out, !no_plot);
    if (*shallow_closures) {
      closures_req.out = closures_out;
      closures_req.command = "basalt";
      for (int i = 1; i < argc; ++i) closures_req.command += std::string(" ") + argv[i];
      return coupling::shallow_closures_command(closures_req);
    }
    if (*branches) {
      branches_req.out = branches_out;
      branches_req.command = "basalt";
      for (int i = 1; i < argc; ++i) branches_req.command += std::string(" ") + argv[i];
      try {
        return coupling::branches_command(branches_req);
      } catch (const std::invalid_argument& e) {  // a range outside the parameter's domain
        const std::string what = e.what();
        const bool range = what.rfind("column branches:", 0) == 0;
        std::cerr << "basalt branches: " << (range ? "--from/--to: " : "") << what << "\n";
        return kBadInput;
      }
    }
    if (*hstop) return coupling::run_hstop_case(coupling::load_case(case_path), out, run_options(resume, quiet));
  } catch (const coupling::CaseError& e) {
    std::cerr << "basalt: " << e.what() << "\n";
    return kBadInput;
  } catch (const coupling::DumpFormatError& e) {  // a malformed dump is bad input too
    std::cerr << "basalt: " << e.what() << "\n";
    return kBadInput;
  } catch (const CLI::Error& e) {
    std::cerr << "basalt: " << e.what() << "\n";
    return kBadInput;
  } catch (const std::domain_error& e) {
    std::cerr << "basalt: outside the domain of the model: " << e.what() << "\n";
    return kBadInput;
  } catch (const std::exception& e) {
    std::cerr << "basalt: " << e.what() << "\n";
    return kFailed;
  }
  return 0;
}
