// `basalt shear`: the rheometer's case file, the block averages of its samples and its outputs
// (shear_command.hpp; docs/dem-simple-shear.md).
#include "basalt/coupling/shear_command.hpp"

#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "../io/case_sections.hpp"
#include "../io/toml_section.hpp"
#include "basalt/coupling/output.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/dem/contact_law.hpp"

namespace basalt::coupling {

namespace fs = std::filesystem;
using toml_input::Section;

namespace {

ShearCase read_shear(const toml::table& root, const std::string& file, std::string_view text) {
  const toml_input::Doc doc{file, toml_input::split_lines(text)};
  const Section top(doc, &root, "", 1);
  top.only({"name", "particles", "shear"});
  ShearCase c;
  c.source = file;
  const auto name = top.string("name");
  if (!name || name->empty()) top.fail_missing("name", "the case name, a non-empty string");
  c.name = *name;
  c.particles = case_sections::read_particles_section(top.table("particles", true, "table [particles] (d, density, ...)"));
  const Section s = top.table("shear", true, "table [shear] with solid_fraction and shear_rate");
  s.only({"solid_fraction", "shear_rate", "particles", "insert_fraction", "strain_grow", "strain_develop",
          "strain_average", "sample_strain", "dt", "skin_over_d", "seed"});
  dem::SimpleShearSpec& p = c.spec;
  p.solid_fraction = s.required_number("solid_fraction", "the solid fraction held by the box, in (0.05, 0.66)");
  if (!(p.solid_fraction > 0.05 && p.solid_fraction < 0.66))
    s.fail("solid_fraction", "must be in (0.05, 0.66) (a dilute gas to beyond random close packing)");
  p.shear_rate = s.required_number("shear_rate", "the shear rate in 1/s, > 0");
  if (!(p.shear_rate > 0 && p.shear_rate <= 1e4)) s.fail("shear_rate", "must be in (0, 1e4] 1/s");
  if (auto i = s.integer("particles")) {
    if (*i < 50 || *i > 200000) s.fail("particles", "must be an integer in [50, 200000]");
    p.particles = static_cast<int>(*i);
  }
  auto strain = [&](const char* key, double& v, bool zero_ok) {
    if (auto x = s.number(key)) {
      if (!(zero_ok ? *x >= 0 : *x > 0) || !(*x <= 1e4))
        s.fail(key, zero_ok ? "must be in [0, 1e4] (a strain)" : "must be in (0, 1e4] (a strain)");
      v = *x;
    }
  };
  strain("strain_grow", p.strain_grow, true);
  strain("strain_develop", p.strain_develop, true);
  strain("strain_average", p.strain_average, false);
  strain("sample_strain", p.sample_strain, false);
  if (!(p.sample_strain * 20 <= p.strain_average))
    s.fail(s.has("sample_strain") ? "sample_strain" : "strain_average",
           fmt::format("strain_average = {} must hold at least 20 samples of sample_strain = {} (the block errors "
                       "need them)", p.strain_average, p.sample_strain));
  if (auto x = s.number("insert_fraction")) {
    if (!(*x > 0 && *x <= std::min(0.3, p.solid_fraction)))
      s.fail("insert_fraction", "must be in (0, min(0.3, solid_fraction)] (random insertion without overlap)");
    p.insert_fraction = *x;
  } else {
    p.insert_fraction = std::min(p.insert_fraction, p.solid_fraction);
  }
  if (auto x = s.number("dt")) {
    if (!(*x > 0 && *x <= 1e-3)) s.fail("dt", "must be in (0, 1e-3] s");
    p.dt = *x;
  }
  if (auto x = s.number("skin_over_d")) {
    if (!(*x > 0 && *x <= 1)) s.fail("skin_over_d", "must be in (0, 1]");
    p.skin_over_d = *x;
  }
  if (auto i = s.integer("seed")) {
    if (*i < 0) s.fail("seed", "must be an integer >= 0");
    p.seed = static_cast<std::uint64_t>(*i);
  }
  // A strain step of the shear far above a collision time would not resolve the contacts.
  if (!(p.shear_rate * p.dt <= 1e-3))
    s.fail("shear_rate", fmt::format("times dt = {} s is {}; it must be <= 1e-3 (at least 1000 steps per unit of "
                                     "strain)", p.dt, p.shear_rate * p.dt));
  // The contacts must be resolved: a head-on collision of two of the smallest grains at five times
  // the shear's velocity difference across a grain, gammadot d (5 to 10 times the velocity
  // fluctuations sqrt(T) = (0.5 - 1.1) gammadot d of the stored runs), lasts kMinStepsPerContact
  // steps at least, the chute cases' rule (case.hpp)
  const auto& m = c.particles;
  const double r = 0.5 * m.d * (1.0 - m.size_spread), mass = m.density * 4.0 / 3.0 * 3.141592653589793 * r * r * r;
  const double E_star = m.youngs_modulus / (2.0 * (1.0 - m.poisson_ratio * m.poisson_ratio));
  const double v = 5.0 * p.shear_rate * m.d;
  const double steps = dem::hertz_contact_time(0.5 * mass, 0.5 * r, E_star, v) / p.dt;
  if (!(steps >= kMinStepsPerContact))
    s.fail(s.has("dt") ? "dt" : "shear_rate",
           fmt::format("resolves a collision of the smallest grains at 5 gammadot d = {:.3g} m/s in {:.1f} steps; it "
                       "needs at least {} (a smaller dt or shear rate)", v, steps, kMinStepsPerContact));
  return c;
}

// Channels: S (9), T, spin, contacts, sliding.
constexpr std::size_t kChannels = 13;

}  // namespace

ShearCase parse_shear_case(std::string_view text, const std::string& source_name) {
  return read_shear(toml_input::parse_document(text, source_name), source_name, text);
}

ShearCase load_shear_case(const std::string& path) {
  return parse_shear_case(toml_input::read_input_file(path), path);
}

const std::vector<std::string>& shear_quantity_names() {
  static const std::vector<std::string> names{"P", "p_mean", "tau", "T", "mu", "I", "alpha", "P_over_rho_T", "viscosity",
                                              "N1", "N2", "asymmetry", "contacts", "sliding", "spin_over_T"};
  return names;
}

ShearRheology shear_rheology(const dem::Material& material, const dem::SimpleShearSpec& spec,
                             const dem::SimpleShearResult& result) {
  BlockAverager avg(kChannels);
  for (const auto& s : result.samples) {
    double row[kChannels];
    for (int c = 0; c < 9; ++c) row[c] = s.S[c];
    row[9] = s.T;
    row[10] = s.spin;
    row[11] = s.contacts_per_particle;
    row[12] = s.sliding_fraction;
    avg.add(row);
  }
  const double rho = material.density, d = result.mean_diameter, gd = spec.shear_rate;
  ShearRheology r;
  r.estimate = avg.estimate([&](std::span<const double> m) {
    // P is the normal stress on the planes of constant z, as in the chute's profiles (sigma_zz)
    // and the column (N = f1 T); p_mean the trace's third
    const double P = m[8], p_mean = (m[0] + m[4] + m[8]) / 3.0, tau = -m[2], T = m[9];
    return std::vector<double>{P,
                               p_mean,
                               tau,
                               T,
                               tau / P,
                               gd * d / std::sqrt(P / rho),
                               std::sqrt(T) / (gd * d),
                               P / (rho * T),
                               tau / (rho * d * std::sqrt(T) * gd),
                               (m[0] - m[8]) / P,
                               (m[8] - m[4]) / P,
                               (m[6] - m[2]) / (2.0 * tau),
                               m[11],
                               m[12],
                               2.0 * m[10] / (3.0 * T)};
  });
  r.solid_fraction = result.solid_fraction;
  r.box_over_d = result.box / material.d;
  r.mean_diameter = d;
  return r;
}

int shear_command(const ShearCase& c, const fs::path& out, bool quiet) {
  fs::create_directories(out);
  OutputDirLock lock(out);
  const dem::Material material = dem_material(c.particles);
  const auto t0 = std::chrono::steady_clock::now();
  double next_report = 0;
  const double total = c.spec.strain_grow + c.spec.strain_develop + c.spec.strain_average;
  const auto result = dem::run_simple_shear(material, c.spec, [&](double strain) {
    if (quiet || strain < next_report) return;
    next_report = strain + 0.1 * total;
    std::cerr << fmt::format("shear {}: strain {:.1f} of {:.1f}\n", c.name, strain, total);
  });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const ShearRheology r = shear_rheology(material, c.spec, result);

  JsonObject j;
  j.set("case", c.name).set("model", std::string("dem_simple_shear")).set("source", c.source)
      .set("code_version", code_version())
      .set("units", std::string("SI: P, tau in Pa, T in m^2/s^2, shear_rate in 1/s; the rest dimensionless (d the "
                                "mean diameter of the grains drawn, rho their density)"));
  j.set("solid_fraction", r.solid_fraction).set("shear_rate", c.spec.shear_rate)
      .set("particles", static_cast<long long>(c.spec.particles)).set("box_over_d", r.box_over_d)
      .set("mean_diameter", r.mean_diameter).set("strain_grow", c.spec.strain_grow)
      .set("strain_develop", c.spec.strain_develop).set("strain_average", c.spec.strain_average)
      .set("sample_strain", c.spec.sample_strain).set("dt", c.spec.dt)
      .set("seed", static_cast<long long>(c.spec.seed)).set("samples", static_cast<long long>(result.samples.size()))
      .set("steps", static_cast<long long>(result.steps)).set("rebuilds", static_cast<long long>(result.rebuilds))
      .set("wall_time_s", wall);
  const auto& names = shear_quantity_names();
  bool converged = true;
  for (std::size_t k = 0; k < names.size(); ++k) {
    j.set(names[k], r.estimate.value[k]).set(names[k] + "_err", r.estimate.error[k]);
    converged = converged && r.estimate.plateau[k];
  }
  j.set("errors_converged", converged);
  double max_overlap = 0, max_momentum = 0;
  for (const auto& s : result.samples) {
    max_overlap = std::max(max_overlap, s.max_overlap);
    for (double p : s.mean_peculiar_momentum) max_momentum = std::max(max_momentum, std::abs(p));
  }
  double deviation = 0;  // the largest slab's mean peculiar velocity over the streaming range
  for (double u : result.slab_u) deviation = std::max(deviation, std::abs(u) / (c.spec.shear_rate * result.box));
  j.set("profile_deviation", deviation);
  j.set("max_overlap_over_radius", max_overlap)
      .set("max_mean_peculiar_velocity_over_gammadot_d", max_momentum / (c.spec.shear_rate * r.mean_diameter));
  write_file_atomically(out / "shear.json", j.str());

  std::string csv = fmt::format("# case: {}\n# model: dem_simple_shear\n# source: {}\n# code: basalt {}\n", c.name,
                                c.source, code_version());
  csv += "strain,S_xx,S_yy,P,tau,T,mu,contacts,sliding,max_overlap\n";
  for (const auto& s : result.samples) {
    const double P = s.S[8], tau = -s.S[2];
    csv += fmt::format("{:.6g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.6g},{:.6g},{:.6g}\n", s.strain, s.S[0],
                       s.S[4], P, tau, s.T, tau / P, s.contacts_per_particle, s.sliding_fraction, s.max_overlap);
  }
  write_file_atomically(out / "series.csv", csv);
  std::string slabs = fmt::format("# case: {}\n# model: dem_simple_shear\n# source: {}\n# code: basalt {}\n", c.name,
                                  c.source, code_version());
  slabs += "# units: z/d; u the mean peculiar velocity along x over gammadot d; T over (gammadot d)^2\n";
  slabs += "z_over_d,phi,u_over_gammadot_d,T_over_gammadot_d2\n";
  const double gd_d = c.spec.shear_rate * r.mean_diameter;
  for (std::size_t b = 0; b < result.slab_z.size(); ++b)
    slabs += fmt::format("{:.6g},{:.6g},{:.6g},{:.6g}\n", result.slab_z[b] / r.mean_diameter, result.slab_phi[b],
                         result.slab_u[b] / gd_d, result.slab_T[b] / (gd_d * gd_d));
  write_file_atomically(out / "slabs.csv", slabs);
  if (!quiet) {
    const auto& v = r.estimate.value;
    const auto& e = r.estimate.error;
    std::cout << fmt::format("shear {}: phi = {:.4f}  mu = {:.4f} +- {:.4f}  I = {:.4f} +- {:.4f}  alpha = {:.4f} +- "
                             "{:.4f}  P/(rho T) = {:.2f}  ({:.0f} s) -> {}\n",
                             c.name, r.solid_fraction, v[4], e[4], v[5], e[5], v[6], e[6], v[7], wall, out.string());
  }
  return 0;
}

}  // namespace basalt::coupling
