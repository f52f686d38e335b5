// The import of a set of LAMMPS / LIGGGHTS dumps into a time-averaged profile (`basalt import`;
// docs/coarse-graining-dumps.md): flow and base particles told apart, frames coarse-grained, checks.
#include "basalt/coupling/lammps_dump.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <string_view>
#include <unordered_map>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace basalt::coupling {
namespace fs = std::filesystem;

namespace {
bool contains(const std::vector<int>& v, int t) { return std::find(v.begin(), v.end(), t) != v.end(); }

double min_image(double dx, double L, bool periodic) {
  return periodic ? dx - L * std::round(dx / L) : dx;
}

std::string file_list(const std::vector<fs::path>& files) {
  std::string s;
  for (const auto& f : files) s += (s.empty() ? "" : ", ") + f.string();
  return s;
}

// The coarse-grainer sizes its depth grid from the first frame's highest particle; a stray
// particle far above the flow (or a dump in other units than its radii) would ask for millions
// of points. No chute flow is this deep.
constexpr double kMaxDepthPoints = 4000;

// The first frame's flow must lie above the base and within kMaxDepthPoints slabs of it.
void check_flow_height(const AtomFrame& f, const std::vector<std::size_t>& flow, double z_base, double d,
                       const ImportSettings& s, const fs::path& file) {
  std::size_t top = flow.front();
  for (auto i : flow)
    if (f.z[i] + f.radius[i] > f.z[top] + f.radius[top]) top = i;
  const double height = f.z[top] + f.radius[top] - z_base;
  const double dz = s.coarse_graining.bin_width * d;
  if (!(height > 0))
    throw std::runtime_error(fmt::format(
        "import: {} timestep {}: every flow particle lies below the base surface z = {:g} (give "
        "--z-base or --base-types for this dump)", file.string(), f.timestep, z_base));
  if (s.coarse_graining.n_points == 0 && !(1.25 * height / dz <= kMaxDepthPoints))
    throw std::runtime_error(fmt::format(
        "import: {} timestep {}: particle id {} reaches {:.4g} d above the base, which would need "
        "{:.4g} depth points of {:g} d (at most {:g}): a particle far from the flow, or a dump whose "
        "positions and radii are in different units", file.string(), f.timestep, f.id[top], height / d,
        std::ceil(1.25 * height / dz), s.coarse_graining.bin_width, kMaxDepthPoints));
}

// A refusal of the coarse-grainer (no particle above the base, no row dense enough, ...) is
// about the dumps: it is passed on with the file and timestep in front.
template <class Step>
void coarse_grain_step(Step&& step, const std::string& where) {
  try {
    step();
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(where + ": " + e.what());
  } catch (const DumpFormatError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(where + ": " + e.what());
  }
}

// The coarse-grained profile may hold NaN where a quantity is undefined (u of an empty slab,
// T of a slab with one particle, mu where P = 0: the CSV leaves them empty), but never an
// infinity, and z and phi are always defined: either would come from values that overflow.
void check_profile(const CoarseGrainedProfile& cg, const std::vector<fs::path>& files) {
  const continuum::Profile& p = cg.profile;
  const std::pair<const char*, const std::vector<double>*> cols[] = {
      {"z", &p.z}, {"phi", &p.phi}, {"u", &p.u}, {"gammadot", &p.gammadot}, {"T", &p.T},
      {"P", &p.P}, {"tau", &p.tau}, {"mu", &p.mu}, {"I", &p.I}};
  for (const auto& [name, v] : cols)
    for (std::size_t k = 0; k < v->size(); ++k) {
      const bool always_defined = v == &p.z || v == &p.phi;
      if (std::isinf((*v)[k]) || (always_defined && std::isnan((*v)[k])))
        throw std::runtime_error(fmt::format(
            "import: {}: the profile's {} is {} at z = {:g} d: the dumps hold values too large or "
            "too small for double precision", file_list(files), name, (*v)[k], p.z[k]));
    }
}
}  // namespace

ImportResult import_dumps(const std::vector<fs::path>& atom_dumps,
                          const std::vector<fs::path>& contact_dumps, const ImportSettings& s) {
  if (atom_dumps.empty()) throw std::invalid_argument("import: no dump files given");
  if (s.stride == 0) throw std::invalid_argument("import: stride must be >= 1");
  ImportResult res;
  std::unique_ptr<ProfileAccumulator> acc;
  std::size_t contact_file = 0;
  std::unique_ptr<ContactDumpReader> creader;
  ContactFrame cframe;
  bool cframe_valid = false;
  // The contact frame with this timestep, reading forward through the contact dumps.
  auto contacts_at = [&](long long ts, const fs::path& atom_file) -> const ContactFrame& {
    for (;;) {
      if (cframe_valid && cframe.timestep == ts) return cframe;
      if (cframe_valid && cframe.timestep > ts) break;
      if (!creader) {
        if (contact_file >= contact_dumps.size()) break;
        creader = std::make_unique<ContactDumpReader>(contact_dumps[contact_file++], s.contact_columns);
      }
      cframe_valid = creader->next(cframe);
      if (!cframe_valid) creader.reset();
    }
    throw std::runtime_error(fmt::format("import: no contact frame for timestep {} of {} in the contact dumps {}",
                                         ts, atom_file.string(), file_list(contact_dumps)));
  };

  long long last_ts = std::numeric_limits<long long>::min();
  std::size_t in_window = 0;
  AtomFrame f;
  std::vector<double> x, y, z, vx, vy, vz, r, m;
  std::vector<ContactSample> contacts;
  for (const auto& file : atom_dumps) {
    AtomDumpReader reader(file);
    while (reader.next(f)) {
      if (f.timestep <= last_ts) {
        res.warnings.push_back(fmt::format("{}: timestep {} repeated or out of order, skipped",
                                           file.string(), f.timestep));
        continue;
      }
      last_ts = f.timestep;
      if (f.timestep < s.first_timestep || f.timestep > s.last_timestep) continue;
      if (in_window++ % s.stride != 0) continue;

      // Split flow and base particles; index flow particles by id.
      std::vector<std::size_t> flow, base;
      for (std::size_t i = 0; i < f.size(); ++i) {
        const bool is_base = contains(s.base_types, f.type[i]);
        const bool is_flow = !is_base && (s.flow_types.empty() || contains(s.flow_types, f.type[i]));
        if (is_base) base.push_back(i);
        else if (is_flow) flow.push_back(i);
      }
      if (flow.empty()) throw std::runtime_error(fmt::format("import: {} timestep {}: no flow particles",
                                                             file.string(), f.timestep));
      if (!acc) {
        // Scales and the base height from the first frame used.
        double z0;
        if (s.z_base) z0 = *s.z_base;
        else if (!base.empty()) {
          double zs = 0, rs = 0;
          for (auto i : base) zs += f.z[i], rs += f.radius[i];
          z0 = (zs + rs) / static_cast<double>(base.size());
        } else {
          // No base particles: a flat wall at the bottom of the box, as basalt's and the
          // exported decks' flat bases are (checked below, once d is known).
          z0 = f.box.lo[2];
        }
        double dsum = 0, rho_sum = 0, lowest = std::numeric_limits<double>::infinity();
        for (auto i : flow) {
          dsum += 2 * f.radius[i];
          lowest = std::min(lowest, f.z[i] - f.radius[i]);
          const double V = 4.0 / 3.0 * std::numbers::pi * std::pow(f.radius[i], 3);
          if (!f.density.empty()) rho_sum += f.density[i];
          else if (!f.mass.empty()) rho_sum += f.mass[i] / V;
        }
        res.scales.d = dsum / static_cast<double>(flow.size());
        check_flow_height(f, flow, z0, res.scales.d, s, file);
        // The box's zlo is the base only if the flow rests on it; a dump that left its base
        // particles out would be measured from the wrong origin.
        if (!s.z_base && base.empty() && std::abs(lowest - z0) > 0.05 * res.scales.d)
          throw std::runtime_error(fmt::format(
              "import: {} timestep {} has no base particles (base types: {}) and its lowest flow "
              "particle's bottom is {:.3g} d above the box's zlo = {:g}, so the base surface "
              "cannot be taken from the box: give --z-base Z, the dump z of the apparent base "
              "surface (the top of the base particles, or the flat wall's height), or "
              "--base-types for base particles that are in the dump",
              file.string(), f.timestep,
              s.base_types.empty() ? std::string("none") : fmt::format("{}", fmt::join(s.base_types, " ")),
              (lowest - z0) / res.scales.d, z0));
        res.scales.g = s.g;
        if (!f.density.empty() || !f.mass.empty()) res.scales.rho_p = rho_sum / static_cast<double>(flow.size());
        else if (s.rho_p > 0) res.scales.rho_p = s.rho_p;
        else throw std::runtime_error(fmt::format("import: {} has neither a mass nor a density column; "
                                                  "give the particle density (rho_p)", file.string()));
        if (!(std::isfinite(res.scales.rho_p) && res.scales.rho_p > 0))
          throw std::runtime_error(fmt::format("import: {} timestep {}: the particle density from the "
                                               "masses and radii is {:g}, not a finite number > 0",
                                               file.string(), f.timestep, res.scales.rho_p));
        if (!f.box.periodic(0) || !f.box.periodic(1))
          res.warnings.push_back("box is not periodic in x and y ('pp'); slabs still use Lx Ly as area");
        res.box = {f.box.length(0), f.box.length(1)};
        res.z_base = z0;
        res.n_flow = flow.size();
        res.n_base = base.size();
        res.first_timestep = f.timestep;
        acc = std::make_unique<ProfileAccumulator>(res.box, res.scales, s.coarse_graining);
      }
      const std::size_t n = flow.size();
      for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &r, &m}) v->resize(n);
      std::unordered_map<long long, std::size_t> flow_index, base_index;
      flow_index.reserve(2 * n);
      for (std::size_t k = 0; k < n; ++k) {
        const std::size_t i = flow[k];
        x[k] = f.x[i], y[k] = f.y[i], z[k] = f.z[i] - res.z_base;
        vx[k] = f.vx[i], vy[k] = f.vy[i], vz[k] = f.vz[i];
        r[k] = f.radius[i];
        const double V = 4.0 / 3.0 * std::numbers::pi * r[k] * r[k] * r[k];
        m[k] = !f.mass.empty() ? f.mass[i] : (!f.density.empty() ? f.density[i] * V : res.scales.rho_p * V);
        flow_index[f.id[i]] = k;
      }
      contacts.clear();
      if (!contact_dumps.empty()) {
        for (auto i : base) base_index[f.id[i]] = i;
        const ContactFrame& cf = contacts_at(f.timestep, file);
        const double Lx = f.box.length(0), Ly = f.box.length(1);
        const bool px = f.box.periodic(0), py = f.box.periodic(1);
        for (std::size_t k = 0; k < cf.size(); ++k) {
          long long a = cf.id1[k], b = cf.id2[k];
          Vec3 F{cf.fx[k], cf.fy[k], cf.fz[k]};
          auto fa = flow_index.find(a);
          if (fa == flow_index.end() && b > 0) {  // id1 is not a flow particle: swap the pair
            std::swap(a, b);
            F = {-F[0], -F[1], -F[2]};
            fa = flow_index.find(a);
          }
          if (fa == flow_index.end()) {
            if (base_index.count(a) && base_index.count(b)) continue;  // base-base: not the flow
            throw DumpFormatError(creader ? creader->file() : contact_dumps.back(), cf.line[k],
                                  fmt::format("contact {} {} names no flow particle of timestep {} of {}",
                                              cf.id1[k], cf.id2[k], f.timestep, file.string()));
          }
          ContactSample c;
          c.i = fa->second;
          c.force = F;
          const std::size_t ia = flow[c.i];
          if (b <= 0) {  // flat wall at z = z_base, contact point below the centre
            c.base = true;
            c.branch = {0.0, 0.0, f.z[ia] - res.z_base};
          } else {
            std::size_t ib;
            if (auto fb = flow_index.find(b); fb != flow_index.end()) ib = flow[fb->second];
            else if (auto bb = base_index.find(b); bb != base_index.end()) ib = bb->second, c.base = true;
            else
              throw DumpFormatError(creader ? creader->file() : contact_dumps.back(), cf.line[k],
                                    fmt::format("contact partner {} is neither a flow nor a base particle of "
                                                "timestep {} of {} (missing from the atom dump, or of another type)",
                                                b, f.timestep, file.string()));
            c.branch = {min_image(f.x[ia] - f.x[ib], Lx, px), min_image(f.y[ia] - f.y[ib], Ly, py),
                        f.z[ia] - f.z[ib]};
            if (!std::isfinite(c.branch[0]) || !std::isfinite(c.branch[1]) || !std::isfinite(c.branch[2]))
              throw DumpFormatError(creader ? creader->file() : contact_dumps.back(), cf.line[k],
                                    fmt::format("contact {} {}: the particles' positions in {} timestep {} are too "
                                                "far apart for a branch vector", cf.id1[k], cf.id2[k],
                                                file.string(), f.timestep));
          }
          contacts.push_back(c);
        }
      }
      ParticleSample ps{x, y, z, vx, vy, vz, r, m};
      coarse_grain_step([&] { acc->add_sample(ps, contacts); },
                        fmt::format("import: {} timestep {}", file.string(), f.timestep));
      res.last_timestep = f.timestep;
      ++res.frames;
    }
  }
  if (!acc)
    throw std::runtime_error(fmt::format("import: {}: no frame inside the timestep window [{}, {}] ({})",
                                         file_list(atom_dumps), s.first_timestep, s.last_timestep,
                                         last_ts == std::numeric_limits<long long>::min()
                                             ? "the dumps hold no frame at all" : "every frame lies outside it"));
  std::vector<fs::path> inputs = atom_dumps;
  inputs.insert(inputs.end(), contact_dumps.begin(), contact_dumps.end());
  coarse_grain_step([&] { res.cg = acc->result(); },
                    fmt::format("import: {} (box Lx x Ly = {:g} x {:g}, the area of a slab)",
                                file_list(inputs), res.box.Lx, res.box.Ly));
  check_profile(res.cg, inputs);
  if (res.cg.clipped_particles > 0)
    res.warnings.push_back(fmt::format("{} particle-samples reached above the top depth point and were "
                                       "partly ignored", res.cg.clipped_particles));
  if (!res.cg.errors_converged)
    res.warnings.push_back("the blocking analysis found no plateau for some columns: their standard "
                           "errors are lower bounds (average over a longer window)");
  return res;
}

}  // namespace basalt::coupling
