#include "basalt/coupling/import_fit_commands.hpp"

#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "basalt/coupling/coarse_grain.hpp"
#include "basalt/coupling/fits.hpp"
#include "basalt/coupling/fits_json.hpp"
#include "basalt/coupling/output.hpp"
#include "basalt/coupling/profile_reader.hpp"

namespace basalt::coupling {
namespace fs = std::filesystem;

int import_command(const ImportRequest& r, const fs::path& out) {
  const ImportResult im = import_dumps(r.atom_dumps, r.contact_dumps, r.settings);
  for (const auto& w : im.warnings) std::cerr << "basalt import: warning: " << w << "\n";
  double h_b = std::nan("");
  std::string note;
  VelocityProfileAnalysis va;
  if (r.theta_deg) {
    try {
      va = analyse_velocity_profile(im.cg.profile, &im.cg.errors, *r.theta_deg);
      if (va.converged) h_b = va.h_b;
      else note = "u_Bag2 fit did not converge";
    } catch (const std::exception& e) {
      note = e.what();
    }
  }
  std::string source;
  for (const auto& f : r.atom_dumps) {
    if (!source.empty()) source += ' ';
    source += f.string();
  }
  // The summary needs two rows at least: a profile of one slab is refused naming the dumps.
  const auto result = [&] {
    try {
      return dem_model_result(im.cg, h_b);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(fmt::format("import: {}: {} (the profile has {} row(s) of {:g} d)", source,
                                           e.what(), im.cg.profile.size(),
                                           r.settings.coarse_graining.bin_width));
    }
  }();
  const OutputHeader header{r.name, "dem", source};
  write_file_atomically(out / "profile.csv", profile_csv(header, im.cg.profile, &im.cg.errors));
  JsonObject s = summary_json(header, result, r.theta_deg.value_or(std::nan("")),
                              r.R_a.value_or(std::nan("")), std::nan(""), 0.0);
  s.set("imported", true)
      .set("frames", static_cast<long long>(im.frames))
      .set("n_flow", static_cast<long long>(im.n_flow))
      .set("n_base", static_cast<long long>(im.n_base))
      .set("first_timestep", im.first_timestep)
      .set("last_timestep", im.last_timestep)
      .set("d", im.scales.d)
      .set("rho_p", im.scales.rho_p)
      .set("z_base", im.z_base)
      .set("mu_w", im.cg.mu_w)
      .set("u_b1", va.u_b1)
      .set("u_b2", va.u_b2)
      .set("h_b_err", va.h_b_err)
      .set("fit_note", note);
  write_file_atomically(out / "summary.json", s.str());
  if (r.plot) {
    std::string why;
    if (!plot_profiles({out / "profile.csv"}, out / "profile.png", r.name + ": imported DEM", &why))
      std::cerr << "basalt import: " << why << "\n";
  }
  std::cout << fmt::format("import  {} frames, {} flow particles, h = {:.2f} d, u_b = {:.3f}, "
                           "u_s = {:.3f} -> {}\n",
                           im.frames, im.n_flow, im.cg.h, result.summary.u_b, result.summary.u_s,
                           out.string());
  return 0;
}


int fit_command(const std::vector<fs::path>& profiles, const fs::path& out, bool plot) {
  std::vector<RunProfile> runs;
  for (const auto& p : profiles) {
    const ProfileTable t = read_profile_csv(p);
    const auto numbers = read_summary_numbers(p.parent_path() / "summary.json");
    RunProfile r;
    r.name = p.parent_path().filename().string();
    if (r.name.empty()) r.name = p.string();
    r.profile = t.profile;
    if (t.has_errors) r.errors = t.errors;
    r.theta_deg = get_or_nan(numbers, "theta_deg");
    if (!std::isfinite(r.theta_deg))
      throw std::invalid_argument(p.string() + ": no theta_deg in " +
                                  (p.parent_path() / "summary.json").string() +
                                  " (every profile needs its slope)");
    r.R_a = get_or_nan(numbers, "R_a");
    const double mu_pw = get_or_nan(numbers, "mu_pw");
    if (std::isfinite(mu_pw)) r.mu_pw = mu_pw;
    r.e_n = get_or_nan(numbers, "e_n");
    runs.push_back(std::move(r));
  }
  const LawFits f = fit_laws(runs);
  write_file_atomically(out / "fits.json", law_fits_json(f).str());
  std::vector<fs::path> tables;
  for (const auto& [law, csv] : law_fits_plot_csv(f)) {
    write_file_atomically(out / (law + ".csv"), csv);
    tables.push_back(out / (law + ".csv"));
  }
  for (const auto& r : f.runs)
    std::cout << fmt::format("{:<24} {}\n", r.name, r.ok ? (r.analysis.converged ? "analysed" : "analysed (u_Bag2 not converged)") : "skipped: " + r.message);
  auto show = [](const char* law, const FitResult& r) {
    std::string vals;
    if (r.converged)
      for (std::size_t i = 0; i < r.names.size(); ++i)
      vals += fmt::format(" {} = {:.4g} +- {:.2g}", r.names[i], r.values[i], r.errors[i]);
    std::cout << fmt::format("{:<16} {}{}\n", law, r.converged ? "" : "NOT CONVERGED: " + r.message, vals);
  };
  show("alpha", f.alpha);
  show("mu(I)", f.mu_of_I);
  show("phi(I) linear", f.phi_of_I_linear);
  show("phi(I) cubic", f.phi_of_I_cubic);
  show("slip flat", f.slip.flat);
  show("slip roughness", f.slip.roughness);
  show("beta", f.beta);
  if (plot) {
    std::vector<std::string> args{"--out", out.string()};
    for (const auto& t : tables) args.push_back(t.string());
    std::string why;
    if (!run_plot_script("plot_fits.py", args, &why)) std::cerr << "basalt fit: plots not written: " << why << "\n";
  }
  return 0;
}

}  // namespace basalt::coupling
