#include "basalt/coupling/fields_compare.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "basalt/continuum/profile.hpp"
#include "basalt/coupling/output.hpp"

namespace basalt::coupling {
namespace fs = std::filesystem;
using continuum::interpolate;  // linear, constant beyond the ends

namespace {

// A dense layer's packing fraction: the hold-up of a wet DEM bin against the model's depth.
constexpr double kDensePacking = 0.6;

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> v;
  std::stringstream s(line);
  for (std::string f; std::getline(s, f, ',');) v.push_back(f);
  return v;
}

}  // namespace

FieldsSeries read_fields_csv(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  FieldsSeries s;
  std::string line;
  int n = 0, ct = -1, cx = -1, ch = -1, cu = -1, cm = -1;
  std::size_t columns = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    const auto f = split(line);
    if (cx < 0) {  // the header
      for (std::size_t i = 0; i < f.size(); ++i) {
        if (f[i] == "t") ct = static_cast<int>(i);
        if (f[i] == "x_over_d") cx = static_cast<int>(i);
        if (f[i] == "h_over_d") ch = static_cast<int>(i);
        if (f[i] == "u_mean") cu = static_cast<int>(i);
        if (f[i] == "hold_up_over_d") cm = static_cast<int>(i);
      }
      if (cx < 0 || ch < 0 || cu < 0)
        throw std::runtime_error(fmt::format("{}:{}: not a fields file (need columns x_over_d, h_over_d, u_mean)",
                                             path.string(), n));
      columns = f.size();
      continue;
    }
    if (f.size() != columns)
      throw std::runtime_error(fmt::format("{}:{}: {} fields, the header has {}", path.string(), n, f.size(), columns));
    double v[5] = {0, 0, 0, 0, -1};
    const int cols[5] = {ct, cx, ch, cu, cm};
    for (int k = 0; k < 5; ++k) {
      if (cols[k] < 0) continue;
      std::size_t used = 0;
      try {
        v[k] = std::stod(f[static_cast<std::size_t>(cols[k])], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || !std::isfinite(v[k]))
        throw std::runtime_error(fmt::format("{}:{}: '{}' is not a finite number", path.string(), n,
                                             f[static_cast<std::size_t>(cols[k])]));
    }
    if (s.t.empty() || v[0] != s.t.back()) {
      if (!s.t.empty() && v[0] < s.t.back())
        throw std::runtime_error(fmt::format("{}:{}: time {} after {}: rows must be in time order", path.string(),
                                             n, v[0], s.t.back()));
      s.t.push_back(v[0]);
      s.x.emplace_back();
      s.h.emplace_back();
      s.u.emplace_back();
      s.hold_up.emplace_back();
    }
    if (!s.x.back().empty() && !(v[1] > s.x.back().back()))
      throw std::runtime_error(fmt::format("{}:{}: x = {} not after the previous bin", path.string(), n, v[1]));
    s.x.back().push_back(v[1]);
    s.h.back().push_back(v[2]);
    s.u.back().push_back(v[3]);
    s.hold_up.back().push_back(v[4]);
  }
  if (s.t.empty()) throw std::runtime_error(path.string() + ": no rows");
  return s;
}

void front_and_rear(const std::vector<double>& x, const std::vector<double>& wet, double threshold, double& front,
                    double& rear) {
  front = rear = -1;
  const double half = x.size() > 1 ? 0.5 * (x[1] - x[0]) : 0.5;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (wet[i] > threshold) {
      if (rear < 0) rear = x[i] - half;
      front = x[i] + half;
    }
}

FieldsErrors compare_at(const FieldsSeries& ref, std::size_t k, const FieldsSeries& model, double wet_h) {
  FieldsErrors e;
  e.t = ref.t[k];
  // the model's two outputs around t (the last one beyond its end)
  const auto& mt = model.t;
  std::size_t j = static_cast<std::size_t>(std::upper_bound(mt.begin(), mt.end(), e.t) - mt.begin());
  const std::size_t a = j == 0 ? 0 : std::min(j - 1, mt.size() - 1), b = std::min(j, mt.size() - 1);
  const double w = (a == b) ? 0.0 : (e.t - mt[a]) / (mt[b] - mt[a]);
  const auto& xr = ref.x[k];
  std::vector<double> hm(xr.size()), um(xr.size());
  for (std::size_t i = 0; i < xr.size(); ++i) {
    hm[i] = (1 - w) * interpolate(model.x[a], model.h[a], xr[i]) + w * interpolate(model.x[b], model.h[b], xr[i]);
    um[i] = (1 - w) * interpolate(model.x[a], model.u[a], xr[i]) + w * interpolate(model.x[b], model.u[b], xr[i]);
  }
  // A DEM bin is wet when it holds a dense layer wet_h deep (hold-up above kDensePacking wet_h):
  // a bin with a few saltating grains has the depth 2 z_com of grains in flight (tens of d) but
  // almost no hold-up, and counts as dry (depth 0).
  const bool has_hold_up = !ref.hold_up[k].empty() && ref.hold_up[k][0] >= 0;
  const std::vector<double>& wetness = has_hold_up ? ref.hold_up[k] : ref.h[k];
  const double wet_at = has_hold_up ? kDensePacking * wet_h : wet_h;
  double dh = 0, nh = 0, du = 0, nu = 0;
  for (std::size_t i = 0; i < xr.size(); ++i) {
    const bool wet = wetness[i] > wet_at;
    const double hr = wet ? ref.h[k][i] : 0.0;
    dh += (hm[i] - hr) * (hm[i] - hr);
    nh += hr * hr;
    if (wet) {
      du += (um[i] - ref.u[k][i]) * (um[i] - ref.u[k][i]);
      nu += ref.u[k][i] * ref.u[k][i];
    }
  }
  e.h_l2 = nh > 0 ? std::sqrt(dh / nh) : 0;
  e.u_l2 = nu > 0 ? std::sqrt(du / nu) : 0;
  front_and_rear(xr, wetness, wet_at, e.front_ref, e.rear_ref);
  front_and_rear(xr, hm, wet_h, e.front_model, e.rear_model);
  return e;
}

namespace {

// A steady (periodic) chute: the model's last output against the DEM's mean over its steady
// window (fields_mean.csv, with standard errors). Writes steady.csv bin by bin; returns the
// errors.md section.
std::string steady_comparison(const fs::path& reference, const fs::path& model, const fs::path& out,
                              const FieldsSeries& mod, double wet_h) {
  const FieldsSeries mean = read_fields_csv(reference / "fields_mean.csv");
  FieldsSeries last;
  const std::size_t n = mod.t.size() - 1;
  last.t = {0.0};
  last.x = {mod.x[n]}, last.h = {mod.h[n]}, last.u = {mod.u[n]}, last.hold_up = {mod.hold_up[n]};
  const FieldsErrors e = compare_at(mean, 0, last, wet_h);
  std::string csv = fmt::format(
      "# reference: {} (mean over its steady window)\n# model: {} at its last output, t = {:.6g} sqrt(d/g)\n"
      "# h, u: the reference's bin values, the model interpolated linearly in x onto the bins\n"
      "x_over_d,h_ref,h_model,u_ref,u_model\n",
      (reference / "fields_mean.csv").string(), (model / "fields.csv").string(), mod.t[n]);
  const auto& x = mean.x[0];
  double h_lo = 1e300, h_hi = -1e300, u_lo = 1e300, u_hi = -1e300;
  double hm_lo = 1e300, hm_hi = -1e300, um_lo = 1e300, um_hi = -1e300;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double hm = interpolate(last.x[0], last.h[0], x[i]), um = interpolate(last.x[0], last.u[0], x[i]);
    csv += fmt::format("{:.8g},{:.8g},{:.8g},{:.8g},{:.8g}\n", x[i], mean.h[0][i], hm, mean.u[0][i], um);
    h_lo = std::min(h_lo, mean.h[0][i]), h_hi = std::max(h_hi, mean.h[0][i]);
    u_lo = std::min(u_lo, mean.u[0][i]), u_hi = std::max(u_hi, mean.u[0][i]);
    hm_lo = std::min(hm_lo, hm), hm_hi = std::max(hm_hi, hm);
    um_lo = std::min(um_lo, um), um_hi = std::max(um_hi, um);
  }
  write_file_atomically(out / "steady.csv", csv);
  return fmt::format(
      "\n## Steady state\n\nThe model's last output (t = {:.4g} sqrt(d/g)) against the reference's mean over its "
      "steady window (fields_mean.csv); bin by bin in steady.csv.\n\n"
      "| quantity | relative L2 | reference range | model range |\n|---|---|---|---|\n"
      "| h (d) | {:.3f} | {:.3f} … {:.3f} | {:.3f} … {:.3f} |\n| u (sqrt(g d)) | {:.3f} | {:.3f} … {:.3f} | {:.3f} … "
      "{:.3f} |\n",
      mod.t[n], e.h_l2, h_lo, h_hi, hm_lo, hm_hi, e.u_l2, u_lo, u_hi, um_lo, um_hi);
}

}  // namespace

int compare_fields_command(const fs::path& reference, const fs::path& model, const fs::path& out, double wet_h) {
  if (!(wet_h > 0)) throw std::invalid_argument("--wet-h must be > 0");
  const FieldsSeries ref = read_fields_csv(reference / "fields.csv");
  const FieldsSeries mod = read_fields_csv(model / "fields.csv");
  fs::create_directories(out);
  std::string csv = fmt::format(
      "# reference: {}\n# model: {}\n# h_L2, u_L2: relative L2 errors of the model on the reference's bins (u where "
      "the reference is deeper than {} d); fronts and rears: outer faces of the wet bins (the DEM's: hold-up above "
      "{} x {} d; a dry DEM bin has depth 0)\n# front_err: (model - reference) / (reference front travel since t = "
      "0), once that travel spans 5 bins (empty before)\n"
      "t,h_L2,u_L2,x_front_ref,x_front_model,front_err,x_rear_ref,x_rear_model\n",
      (reference / "fields.csv").string(), (model / "fields.csv").string(), wet_h, kDensePacking, wet_h);
  // The front error is a fraction of the reference front's travel, counted once that travel
  // spans 5 bins (before, the binning alone makes it a large fraction).
  const double min_travel = ref.x[0].size() > 1 ? 5 * (ref.x[0][1] - ref.x[0][0]) : 5.0;
  double h_max = 0, u_max = 0, front_max = 0;
  std::vector<FieldsErrors> all;
  double front0 = -1;
  for (std::size_t k = 0; k < ref.t.size(); ++k) {
    const FieldsErrors e = compare_at(ref, k, mod, wet_h);
    if (k == 0) front0 = e.front_ref;
    const double travel = e.front_ref - front0;
    const bool counted = travel >= min_travel && e.front_model >= 0;
    const double front_err = counted ? (e.front_model - e.front_ref) / travel : 0.0;
    csv += fmt::format("{:.8g},{:.6g},{:.6g},{:.8g},{:.8g},{},{:.8g},{:.8g}\n", e.t, e.h_l2, e.u_l2, e.front_ref,
                       e.front_model, counted ? fmt::format("{:.6g}", front_err) : std::string(), e.rear_ref,
                       e.rear_model);
    h_max = std::max(h_max, e.h_l2);
    u_max = std::max(u_max, e.u_l2);
    front_max = std::max(front_max, std::abs(front_err));
    all.push_back(e);
  }
  write_file_atomically(out / "errors.csv", csv);
  const FieldsErrors& last = all.back();
  std::string md = fmt::format(
      "# Depth-averaged fields: {} against {}\n\n"
      "| quantity | largest over the {} reference times | at the last ({:.4g} sqrt(d/g)) |\n|---|---|---|\n"
      "| h, relative L2 | {:.3f} | {:.3f} |\n| u, relative L2 (wet bins) | {:.3f} | {:.3f} |\n"
      "| front, error / travel | {:.3f} | front {:.2f} d (reference {:.2f} d) |\n"
      "| deposit length | | model {:.2f} d, reference {:.2f} d |\n\nPer time: errors.csv.\n",
      model.string(), reference.string(), ref.t.size(), last.t, h_max, last.h_l2, u_max, last.u_l2, front_max,
      last.front_model, last.front_ref, last.front_model - last.rear_model, last.front_ref - last.rear_ref);
  if (fs::exists(reference / "fields_mean.csv")) md += steady_comparison(reference, model, out, mod, wet_h);
  write_file_atomically(out / "errors.md", md);
  std::cout << md;
  return 0;
}

}  // namespace basalt::coupling
