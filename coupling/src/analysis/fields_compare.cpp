#include "basalt/coupling/fields_compare.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "basalt/continuum/profile.hpp"

namespace basalt::coupling {
namespace fs = std::filesystem;
using continuum::interpolate;  // linear, constant beyond the ends

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> v;
  std::stringstream s(line);
  for (std::string f; std::getline(s, f, ',');) v.push_back(f);
  return v;
}

// The named columns of a CSV file of numbers ('#' lines skipped, the first other line the
// header): one vector per name, rows in file order, with each row's line number; an optional
// column the file lacks stays empty. A missing required column, a row of another width and a
// value that is not a finite number are refused naming the file, the line and the column.
struct Columns {
  std::vector<std::vector<double>> values;
  std::vector<int> line;
};
Columns read_columns(const fs::path& path, const std::vector<std::string>& required,
                     const std::vector<std::string>& optional, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::vector<std::string> names = required;
  names.insert(names.end(), optional.begin(), optional.end());
  std::vector<int> col(names.size(), -1);
  Columns c;
  c.values.resize(names.size());
  std::string line;
  int n = 0;
  std::size_t width = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    const auto f = split(line);
    if (width == 0) {  // the header
      for (std::size_t q = 0; q < names.size(); ++q) {
        const auto it = std::find(f.begin(), f.end(), names[q]);
        if (it != f.end()) col[q] = static_cast<int>(it - f.begin());
        else if (q < required.size())
          throw std::runtime_error(fmt::format("{}:{}: no column {} ({})", path.string(), n, names[q], what));
      }
      width = f.size();
      continue;
    }
    if (f.size() != width)
      throw std::runtime_error(fmt::format("{}:{}: {} fields, the header has {}", path.string(), n, f.size(), width));
    for (std::size_t q = 0; q < names.size(); ++q) {
      if (col[q] < 0) continue;
      const std::string& field = f[static_cast<std::size_t>(col[q])];
      std::size_t used = 0;
      double v = 0;
      try {
        v = std::stod(field, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || !std::isfinite(v))
        throw std::runtime_error(fmt::format("{}:{}: {} = {} is not finite", path.string(), n, names[q], field));
      c.values[q].push_back(v);
    }
    c.line.push_back(n);
  }
  return c;
}

}  // namespace

FieldsSeries read_fields_csv(const fs::path& path) {
  const Columns c = read_columns(path, {"x_over_d", "h_over_d", "u_mean"}, {"t", "hold_up_over_d"},
                                 "a fields file needs x_over_d, h_over_d and u_mean");
  const auto &x = c.values[0], &h = c.values[1], &u = c.values[2], &t = c.values[3], &m = c.values[4];
  FieldsSeries s;
  for (std::size_t r = 0; r < x.size(); ++r) {
    const double tr = t.empty() ? 0.0 : t[r];
    if (s.t.empty() || tr != s.t.back()) {
      if (!s.t.empty() && tr < s.t.back())
        throw std::runtime_error(fmt::format("{}:{}: time {} after {}: rows must be in time order", path.string(),
                                             c.line[r], tr, s.t.back()));
      s.t.push_back(tr);
      s.x.emplace_back();
      s.h.emplace_back();
      s.u.emplace_back();
      s.hold_up.emplace_back();
    }
    if (!s.x.back().empty() && !(x[r] > s.x.back().back()))
      throw std::runtime_error(fmt::format("{}:{}: x = {} not after the previous bin", path.string(), c.line[r], x[r]));
    s.x.back().push_back(x[r]);
    s.h.back().push_back(h[r]);
    s.u.back().push_back(u[r]);
    s.hold_up.back().push_back(m.empty() ? -1.0 : m[r]);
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

std::vector<double> implied_basal_friction(const std::vector<double>& m, const std::vector<double>& h,
                                           const std::vector<double>& u, double dx, double theta_deg, double alpha,
                                           double K) {
  const std::size_t n = h.size();
  if (n < 3 || u.size() != n || m.size() != n || !(dx > 0))
    throw std::invalid_argument("implied_basal_friction: needs >= 3 bins of m, h and u");
  const double theta = theta_deg * std::numbers::pi / 180.0, c = std::cos(theta);
  std::vector<double> mu(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t l = (i + n - 1) % n, r = (i + 1) % n;
    const double momentum_flux = alpha * (m[r] * u[r] * u[r] - m[l] * u[l] * u[l]) / (2 * dx);
    const double pressure = 0.5 * K * c * (m[r] * h[r] - m[l] * h[l]) / (2 * dx);
    mu[i] = std::tan(theta) - (momentum_flux + pressure) / (m[i] * c);
  }
  return mu;
}

StressMeans read_fields_stress_mean(const std::filesystem::path& file) {
  const Columns c = read_columns(file, {"x_over_d", "tau_b", "tau_b_err", "sigma_b", "S_face", "momentum_flux", "S_hydrostatic"},
                                 {}, "a fields_stress_mean.csv of basalt run");
  StressMeans s{c.values[0], c.values[1], c.values[2], c.values[3], c.values[4], c.values[5], c.values[6]};
  if (s.x.size() < 2) throw std::runtime_error(file.string() + ": fewer than 2 bins");
  return s;
}

StretchBalance stretch_balance(const StressMeans& s, const std::vector<double>& hold_up, double dx, double theta_deg,
                               double a, double b) {
  const std::size_t n = s.x.size();
  if (hold_up.size() != n || !(dx > 0))
    throw std::invalid_argument("stretch_balance: the hold-up needs the stress file's bins");
  const double theta = theta_deg * std::numbers::pi / 180.0;
  StretchBalance r;
  double friction = 0, load = 0, friction_var = 0;
  std::size_t first = n, last = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (!(s.x[k] >= a && s.x[k] < b)) continue;
    first = std::min(first, k), last = std::max(last, k);
    ++r.bins;
    r.gravity += hold_up[k] * std::sin(theta) * dx;
    r.base += s.tau_b[k] * dx;
    friction -= s.tau_b[k], load += s.sigma_b[k], friction_var += s.tau_b_err[k] * s.tau_b_err[k];
  }
  if (r.bins == 0) throw std::invalid_argument(fmt::format("stretch_balance: no bin in [{}, {})", a, b));
  // the faces: the first bin's upstream face and the one after the last bin (periodic)
  const std::size_t after = (last + 1) % n, before = (first + n - 1) % n;
  const auto face_mean = [&](const std::vector<double>& v, std::size_t up, std::size_t down) {
    return 0.5 * (v[up] + v[down]);
  };
  r.contact_in = s.S_face[first] - s.S_face[after];
  r.momentum_in = face_mean(s.momentum_flux, before, first) - face_mean(s.momentum_flux, last, after);
  r.residual = r.gravity + r.base + r.contact_in + r.momentum_in;
  r.mu_b = friction / load;
  r.mu_b_err = std::sqrt(friction_var) / load;
  r.K_a = s.S_face[first] / face_mean(s.S_hydrostatic, before, first);
  r.K_b = s.S_face[after] / face_mean(s.S_hydrostatic, last, after);
  return r;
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

}  // namespace basalt::coupling
