// The depth-averaged solver (shallow.hpp; equations in docs/shallow.md, numerics in docs/shallow-numerics.md).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "basalt/continuum/shallow.hpp"

namespace basalt::continuum::shallow {

namespace {

constexpr int kGhosts = 2;  // the MUSCL slope of the cell beyond each end needs a second ghost

// Monotonized-central limiter: the centred slope, bounded by twice either one-sided slope, and
// zero at an extremum. The reconstructed edge values stay between the neighbours' averages, so
// h >= 0 at every edge.
double mc_slope(double left_difference, double right_difference) {
  if (left_difference * right_difference <= 0.0) return 0.0;
  const double m = std::min({2.0 * std::abs(left_difference), 2.0 * std::abs(right_difference),
                             0.5 * std::abs(left_difference + right_difference)});
  return std::copysign(m, left_difference);
}

// Ghost cell g (0 or 1) beyond an end, in extended indices: the ghost, its mirror image inside,
// the cell next to the boundary, and the periodic image.
struct GhostCell {
  int ghost, mirror, nearest, image;
};
GhostCell ghost_cell(int g, bool at_upstream, int n) {
  const int j = at_upstream ? kGhosts - 1 - g : n + kGhosts + g;
  return {j, at_upstream ? kGhosts + g : n + kGhosts - 1 - g, at_upstream ? kGhosts : n + kGhosts - 1,
          at_upstream ? j + n : j - n};
}

struct Flux {
  double h, q;
};

// The physical flux of mass and momentum: (h u, a h u^2 + g' h^2/2), g' = K cos(theta), a the
// shape factor at depth h.
Flux physical_flux(double h, double u, double a, double g) {
  return {h * u, a * h * u * u + 0.5 * g * h * h};
}

// Half the spread of the two signal speeds a u -+ r. With a constant shape factor the flux
// Jacobian's eigenvalues give r = sqrt(a (a - 1) u^2 + g' h); on the ramp below plug_depth,
// where a h = h + (alpha - 1) h^2/plug_depth, they give r = sqrt((a^2 - 1) u^2 + g' h).
double acoustic_radius(double h, double u, double a, bool on_ramp, double g) {
  const double kinetic = on_ramp ? a * a - 1.0 : a * (a - 1.0);
  return std::sqrt(kinetic * u * u + g * std::max(h, 0.0));
}

struct FluxModel {
  double alpha, plug_depth, g, dry;
};

// HLL flux between the (hydrostatically reconstructed) states L and R, with Davis's bounds and,
// next to a dry state, the speed u -+ 2 sqrt(g' h) of a front running into it (Toro 2001).
// Both bounds enclose u on their side, so the HLL middle state has h >= 0.
Flux hll_flux(double hl, double ul, double hr, double ur, const FluxModel& m, double& max_speed) {
  const bool left_dry = hl <= m.dry, right_dry = hr <= m.dry;
  if (left_dry && right_dry) return {0.0, 0.0};
  const double al = shape_factor(hl, m.alpha, m.plug_depth), ar = shape_factor(hr, m.alpha, m.plug_depth);
  const double rl = acoustic_radius(hl, ul, al, hl < m.plug_depth, m.g);
  const double rr = acoustic_radius(hr, ur, ar, hr < m.plug_depth, m.g);
  double s_l, s_r;
  if (right_dry) {
    s_l = al * ul - rl;
    s_r = std::max(al * ul + rl, ul + 2.0 * std::sqrt(m.g * hl));
  } else if (left_dry) {
    s_l = std::min(ar * ur - rr, ur - 2.0 * std::sqrt(m.g * hr));
    s_r = ar * ur + rr;
  } else {
    s_l = std::min(al * ul - rl, ar * ur - rr);
    s_r = std::max(al * ul + rl, ar * ur + rr);
  }
  max_speed = std::max({max_speed, std::abs(s_l), std::abs(s_r)});
  const Flux fl = physical_flux(hl, ul, al, m.g), fr = physical_flux(hr, ur, ar, m.g);
  if (s_l >= 0.0) return fl;
  if (s_r <= 0.0) return fr;
  const double w = 1.0 / (s_r - s_l);
  return {w * (s_r * fl.h - s_l * fr.h + s_l * s_r * (hr - hl)),
          w * (s_r * fl.q - s_l * fr.q + s_l * s_r * (hr * ur - hl * ul))};
}

// Coulomb friction as a projection (Mangeney et al. 2003): `impulse` >= 0 is the most momentum
// the friction can remove in the step; it removes it against the motion the other forces
// would give, and stops the layer (q = 0, not reversed) when that motion is smaller.
double apply_friction(double q_without_friction, double impulse) {
  if (std::abs(q_without_friction) <= impulse) return 0.0;
  return q_without_friction - std::copysign(impulse, q_without_friction);
}

[[noreturn]] void invalid(const std::string& what) {
  throw std::invalid_argument("shallow solver: " + what);
}

void check_scene(const Scene& s, const State& init) {
  const auto n = static_cast<std::size_t>(s.cells);
  if (s.cells < 4) invalid("cells must be >= 4, got " + std::to_string(s.cells));
  if (!(s.length > 0.0) || !std::isfinite(s.length)) invalid("length must be > 0");
  if (!(std::abs(s.theta_deg) < 90.0)) invalid("theta_deg must lie in (-90, 90)");
  if (!(s.alpha >= 1.0) || !std::isfinite(s.alpha)) invalid("alpha must be >= 1 (<u^2> >= u^2)");
  if (!(s.K > 0.0) || !std::isfinite(s.K)) invalid("K must be > 0");
  if (!(s.dry_depth > 0.0)) invalid("dry_depth must be > 0");
  if (!(s.plug_depth > 0.0) || !std::isfinite(s.plug_depth)) invalid("plug_depth must be > 0");
  if (!(s.thin_depth >= s.dry_depth)) invalid("thin_depth must be >= dry_depth");
  if (!s.friction_excess.empty()) {
    if (s.friction_excess.size() != n) invalid("friction_excess needs one value per cell");
    for (double e : s.friction_excess)
      if (!std::isfinite(e) || std::abs(e) > 1.0) invalid("friction_excess must be finite, |excess| <= 1");
  }
  if ((s.upstream.kind == BoundaryKind::periodic) != (s.downstream.kind == BoundaryKind::periodic))
    invalid("a periodic boundary must be periodic at both ends");
  for (const Boundary* b : {&s.upstream, &s.downstream})
    if (b->kind == BoundaryKind::inflow && !(b->h > 0.0 && std::isfinite(b->q)))
      invalid("an inflow boundary needs h > 0 and a finite q");
  const auto& dev = s.development;
  if (dev.bases.empty() && s.friction.size() != 1 && s.friction.size() != n)
    invalid("friction must hold 1 or `cells` closures, got " + std::to_string(s.friction.size()));
  if (!dev.bases.empty()) {
    const auto k = dev.bases.size();
    if (dev.base_of_cell.size() != n) invalid("development: base_of_cell must hold `cells` values");
    if (dev.development_time.size() != k) invalid("development: development_time must hold one value per base");
    for (int b : dev.base_of_cell)
      if (b < 0 || static_cast<std::size_t>(b) >= k) invalid("development: base_of_cell out of range");
    for (double tau : dev.development_time)
      if (!(tau >= 0.0) || !std::isfinite(tau)) invalid("development: development_time must be finite and >= 0");
    if (!init.adapted.empty()) {
      if (init.adapted.size() != k) invalid("development: the initial weights must hold one row per base");
      for (std::size_t i = 0; i < n; ++i) {
        double sum = 0.0;
        for (const auto& w : init.adapted) {
          if (w.size() != n || !(w[i] >= 0.0 && w[i] <= 1.0))
            invalid("development: initial weights must lie in [0, 1] (cell " + std::to_string(i) + ")");
          sum += w[i];
        }
        if (std::abs(sum - 1.0) > 1e-9) invalid("development: initial weights must sum to 1 (cell " + std::to_string(i) + ")");
      }
    }
  } else if (!init.adapted.empty()) {
    invalid("initial weights of basal-layer development given, but the scene has no development");
  }
  if (!s.bed.empty() && s.bed.size() != n) invalid("bed must be empty or hold `cells` values");
  if (init.h.size() != n || init.q.size() != n) invalid("the initial state must hold `cells` values");
  for (std::size_t i = 0; i < n; ++i)
    if (!(init.h[i] >= 0.0) || !std::isfinite(init.h[i]) || !std::isfinite(init.q[i]))
      invalid("initial h must be finite and >= 0 and q finite (cell " + std::to_string(i) + ")");
  for (double b : s.bed)
    if (!std::isfinite(b)) invalid("bed elevations must be finite");
}

}  // namespace

double shape_factor(double h, double alpha, double plug_depth) {
  return 1.0 + (alpha - 1.0) * std::min(1.0, h / plug_depth);
}

double desingularised_velocity(double h, double q, double thin_depth) {
  if (h >= thin_depth) return q / h;
  const double h2 = h * h, t2 = thin_depth * thin_depth;
  return std::numbers::sqrt2 * h * q / std::sqrt(h2 * h2 + t2 * t2);
}

Solver::Solver(Scene scene, State initial) : scene_(std::move(scene)), u_(std::move(initial)) {
  check_scene(scene_, u_);
  const int n = scene_.cells;
  dx_ = scene_.length / n;
  const double theta = scene_.theta_deg * std::numbers::pi / 180.0;
  cos_theta_ = std::cos(theta);
  g_normal_ = scene_.K * cos_theta_;
  g_along_ = std::sin(theta);
  if (!develops())
    friction_of_cell_ = scene_.friction.size() == 1
                            ? std::vector<BasalFriction>(static_cast<std::size_t>(n), scene_.friction[0])
                            : scene_.friction;
  const auto ext = static_cast<std::size_t>(n + 2 * kGhosts);
  for (auto* v : {&ext_h_, &ext_u_, &ext_eta_, &ext_b_, &edge_h_l_, &edge_h_r_, &edge_u_l_,
                  &edge_u_r_, &edge_b_l_, &edge_b_r_})
    v->assign(ext, 0.0);
  for (auto* v : {&flux_h_, &flux_q_to_left_, &flux_q_to_right_})
    v->assign(static_cast<std::size_t>(n + 1), 0.0);
  for (auto* r : {&rates0_, &rates1_}) {
    r->h.assign(static_cast<std::size_t>(n), 0.0);
    r->q.assign(static_cast<std::size_t>(n), 0.0);
  }
  tau0_.assign(static_cast<std::size_t>(n), 0.0);
  tau1_.assign(static_cast<std::size_t>(n), 0.0);
  if (develops()) {
    const std::size_t k = scene_.development.bases.size(), cells = static_cast<std::size_t>(n);
    if (u_.adapted.empty()) {  // every cell adapted to its own base
      u_.adapted.assign(k, std::vector<double>(cells, 0.0));
      for (std::size_t i = 0; i < cells; ++i) u_.adapted[static_cast<std::size_t>(scene_.development.base_of_cell[i])][i] = 1.0;
    }
    for (auto* r : {&rates0_, &rates1_}) r->hw.assign(k, std::vector<double>(cells, 0.0));
    hw_stage_.assign(k, std::vector<double>(cells, 0.0));
    for (auto* v : {&ext_w_, &edge_w_l_, &edge_w_r_}) v->assign(ext, 0.0);
  }
  stage_ = u_;
  keep_thin_cells_slow(u_);
}

// The friction of cell i at (h, Fr): its closure's and the cell's excess where bases meet.
double Solver::cell_friction(const State& s, int i, double h, double froude) const {
  const double excess = scene_.friction_excess.empty() ? 0.0 : scene_.friction_excess[static_cast<std::size_t>(i)];
  return closure_friction(s, i, h, froude) + excess;
}

// The closure's friction of cell i: its base's, or with development the weighted mean of the
// bases' frictions (a base with tau = 0 takes its own friction at once, whatever the weights).
double Solver::closure_friction(const State& s, int i, double h, double froude) const {
  if (!develops()) return basal_friction(friction_of_cell_[static_cast<std::size_t>(i)], h, froude);
  const auto& dev = scene_.development;
  const auto own = static_cast<std::size_t>(dev.base_of_cell[static_cast<std::size_t>(i)]);
  if (dev.development_time[own] == 0.0) return basal_friction(dev.bases[own], h, froude);
  double mu = 0.0;
  for (std::size_t k = 0; k < dev.bases.size(); ++k) {
    const double w = s.adapted[k][static_cast<std::size_t>(i)];
    if (w > 0.0) mu += w * basal_friction(dev.bases[k], h, froude);
  }
  return mu;
}

double Solver::basal_friction_of_cell(int i) const {
  const double h = u_.h[static_cast<std::size_t>(i)];
  if (h <= scene_.dry_depth) return 0.0;
  const double froude = std::abs(velocity(i)) / std::sqrt(h * cos_theta_);
  return cell_friction(u_, i, h, froude);
}

// The weights ride on the mass flux of the last evaluate_rates(s): the upwind edge value of each
// weight (MUSCL, monotonized central, in w) times the interface's mass flux, so a uniform weight
// stays uniform and the mass of each base's share is conserved.
void Solver::transport_weights(const State& s, Rates& r) {
  const int n = scene_.cells;
  const auto& dev = scene_.development;
  for (std::size_t k = 0; k < dev.bases.size(); ++k) {
    const auto& w = s.adapted[k];
    for (int i = 0; i < n; ++i) ext_w_[static_cast<std::size_t>(i + kGhosts)] = w[static_cast<std::size_t>(i)];
    auto own_base = [&](int cell) { return dev.base_of_cell[static_cast<std::size_t>(cell)] == static_cast<int>(k) ? 1.0 : 0.0; };
    auto fill_end = [&](const Boundary& bc, bool at_upstream) {
      for (int g = 0; g < kGhosts; ++g) {
        const auto [j, mirror, nearest, image] = ghost_cell(g, at_upstream, n);
        double v = 0.0;
        switch (bc.kind) {
          case BoundaryKind::periodic: v = ext_w_[static_cast<std::size_t>(image)]; break;
          case BoundaryKind::wall: v = ext_w_[static_cast<std::size_t>(mirror)]; break;
          case BoundaryKind::outflow: v = ext_w_[static_cast<std::size_t>(nearest)]; break;
          // what flows in arrives adapted to the base it flows onto
          case BoundaryKind::inflow: v = own_base(at_upstream ? 0 : n - 1); break;
        }
        ext_w_[static_cast<std::size_t>(j)] = v;
      }
    };
    fill_end(scene_.upstream, true);
    fill_end(scene_.downstream, false);
    for (int j = 1; j <= n + 2; ++j) {
      const auto u = static_cast<std::size_t>(j);
      const double sw = mc_slope(ext_w_[u] - ext_w_[u - 1], ext_w_[u + 1] - ext_w_[u]);
      edge_w_l_[u] = ext_w_[u] - 0.5 * sw;
      edge_w_r_[u] = ext_w_[u] + 0.5 * sw;
    }
    auto flux = [&](int interface) {
      const double f = flux_h_[static_cast<std::size_t>(interface)];
      const auto jl = static_cast<std::size_t>(interface + kGhosts - 1), jr = jl + 1;
      return f * (f > 0.0 ? edge_w_r_[jl] : edge_w_l_[jr]);
    };
    const double inv_dx = 1.0 / dx_;
    double left = flux(0);
    for (int i = 0; i < n; ++i) {
      const double right = flux(i + 1);
      r.hw[k][static_cast<std::size_t>(i)] = -(right - left) * inv_dx;
      left = right;
    }
  }
}

// The relaxation towards the cell's own base over dt, exactly: w_k -> delta_k + (w_k - delta_k) e^(-dt/tau).
void Solver::relax_weights(State& s, double dt) const {
  const auto& dev = scene_.development;
  for (std::size_t i = 0; i < s.h.size(); ++i) {
    const auto own = static_cast<std::size_t>(dev.base_of_cell[i]);
    const double tau = dev.development_time[own];
    const double keep = tau > 0.0 ? std::exp(-dt / tau) : 0.0;
    for (std::size_t k = 0; k < dev.bases.size(); ++k) {
      const double target = k == own ? 1.0 : 0.0;
      s.adapted[k][i] = target + (s.adapted[k][i] - target) * keep;
    }
  }
}

// w_k = (h w_k)/h where the cell is wet (bounded to [0, 1] and summed to 1 against round-off); a
// dry cell's layer, if one arrives, is adapted to its own base.
void Solver::weights_from_conserved(State& s, const std::vector<std::vector<double>>& hw) const {
  const auto& dev = scene_.development;
  for (std::size_t i = 0; i < s.h.size(); ++i) {
    const double h = s.h[i];
    double sum = 0.0;
    if (h > scene_.dry_depth) {
      for (std::size_t k = 0; k < dev.bases.size(); ++k) {
        s.adapted[k][i] = std::clamp(hw[k][i] / h, 0.0, 1.0);
        sum += s.adapted[k][i];
      }
    }
    if (sum > 0.0) {
      for (auto& w : s.adapted) w[i] /= sum;
    } else {
      for (std::size_t k = 0; k < dev.bases.size(); ++k)
        s.adapted[k][i] = static_cast<int>(k) == dev.base_of_cell[i] ? 1.0 : 0.0;
    }
  }
}

// Below thin_depth the discharge is reset to h times the desingularised velocity (above it,
// nothing changes), and a dry cell carries no momentum.
void Solver::keep_thin_cells_slow(State& s) const {
  for (std::size_t i = 0; i < s.h.size(); ++i) {
    const double h = s.h[i];
    if (h <= scene_.dry_depth)
      s.q[i] = 0.0;
    else if (h < scene_.thin_depth)
      s.q[i] = h * desingularised_velocity(h, s.q[i], scene_.thin_depth);
  }
}

double Solver::velocity(int i) const {
  const double h = u_.h[i];
  return h > scene_.dry_depth ? desingularised_velocity(h, u_.q[i], scene_.thin_depth) : 0.0;
}

double Solver::mass() const {
  double m = 0.0;
  for (double h : u_.h) m += h;
  return m * dx_;
}

// Ghost cells: extended index j = i + kGhosts. Each boundary fills the two cells beyond its end.
void Solver::fill_ghosts(const State& s) {
  const int n = scene_.cells;
  const double dry = scene_.dry_depth;
  for (int i = 0; i < n; ++i) {
    const int j = i + kGhosts;
    const double h = s.h[i];
    ext_h_[j] = h;
    ext_u_[j] = h > dry ? desingularised_velocity(h, s.q[i], scene_.thin_depth) : 0.0;
    ext_b_[j] = scene_.bed.empty() ? 0.0 : scene_.bed[i];
  }
  auto fill_end = [&](const Boundary& bc, bool at_upstream) {
    for (int g = 0; g < kGhosts; ++g) {
      const auto [j, mirror, nearest, image] = ghost_cell(g, at_upstream, n);
      switch (bc.kind) {
        case BoundaryKind::periodic:
          ext_h_[j] = ext_h_[image];
          ext_u_[j] = ext_u_[image];
          ext_b_[j] = ext_b_[image];
          break;
        case BoundaryKind::wall:
          ext_h_[j] = ext_h_[mirror];
          ext_u_[j] = -ext_u_[mirror];
          ext_b_[j] = ext_b_[mirror];
          break;
        case BoundaryKind::outflow:
          ext_h_[j] = ext_h_[nearest];
          ext_u_[j] = ext_u_[nearest];
          ext_b_[j] = ext_b_[nearest];
          break;
        case BoundaryKind::inflow:
          ext_h_[j] = bc.h;
          ext_u_[j] = bc.q / bc.h;
          ext_b_[j] = ext_b_[nearest];
          break;
      }
    }
  };
  fill_end(scene_.upstream, true);
  fill_end(scene_.downstream, false);
  for (std::size_t j = 0; j < ext_h_.size(); ++j) ext_eta_[j] = ext_h_[j] + ext_b_[j];
}

void Solver::evaluate_rates(const State& s, Rates& r) {
  const int n = scene_.cells;
  const double g = g_normal_, dry = scene_.dry_depth;
  fill_ghosts(s);
  // MUSCL edge values in cells -1 .. n. The surface eta = h + b is limited and the bed takes
  // its centred slope, h = eta - b at the edges: a flat surface stays flat over any bed, and
  // where eta or b is clipped at an extremum the other's slope is the consistent one. A cell
  // whose edge depth would be negative (a shoreline over a rising bed) limits h instead and
  // takes b = eta - h at its edges (Audusse et al. 2004), which keeps h >= 0 and a lake at rest.
  for (int j = 1; j <= n + 2; ++j) {
    const double se = mc_slope(ext_eta_[j] - ext_eta_[j - 1], ext_eta_[j + 1] - ext_eta_[j]);
    const double sb = 0.5 * (ext_b_[j + 1] - ext_b_[j - 1]);
    const double eta_l = ext_eta_[j] - 0.5 * se, eta_r = ext_eta_[j] + 0.5 * se;
    edge_b_l_[j] = ext_b_[j] - 0.5 * sb;
    edge_b_r_[j] = ext_b_[j] + 0.5 * sb;
    edge_h_l_[j] = eta_l - edge_b_l_[j];
    edge_h_r_[j] = eta_r - edge_b_r_[j];
    if (edge_h_l_[j] < 0.0 || edge_h_r_[j] < 0.0) {
      const double sh = mc_slope(ext_h_[j] - ext_h_[j - 1], ext_h_[j + 1] - ext_h_[j]);
      edge_h_l_[j] = ext_h_[j] - 0.5 * sh;
      edge_h_r_[j] = ext_h_[j] + 0.5 * sh;
      edge_b_l_[j] = eta_l - edge_h_l_[j];
      edge_b_r_[j] = eta_r - edge_h_r_[j];
    }
    const double su =
        ext_h_[j] > dry ? mc_slope(ext_u_[j] - ext_u_[j - 1], ext_u_[j + 1] - ext_u_[j]) : 0.0;
    edge_u_l_[j] = ext_u_[j] - 0.5 * su;
    edge_u_r_[j] = ext_u_[j] + 0.5 * su;
  }
  r.max_speed = 0.0;
  // Interface k lies between cells k-1 and k (extended k+1 and k+2).
  for (int k = 0; k <= n; ++k) {
    const int jl = k + kGhosts - 1, jr = k + kGhosts;
    const double hl = edge_h_r_[jl], hr = edge_h_l_[jr];
    const double ul = edge_u_r_[jl], ur = edge_u_l_[jr];
    // Hydrostatic reconstruction: both sides see the higher bed; a surface below it is dry.
    const double b_star = std::max(edge_b_r_[jl], edge_b_l_[jr]);
    const double hl_star = std::max(0.0, hl + edge_b_r_[jl] - b_star);
    const double hr_star = std::max(0.0, hr + edge_b_l_[jr] - b_star);
    Flux f;
    if (ul == 0.0 && ur == 0.0) {
      // Both sides at rest (held by friction, or a lake at rest). No mass crosses, and the
      // pressure passed across is that of the shallower side: the deeper side is pushed towards
      // it by the difference, and the shallower side, a dry cell included, is not pushed by a
      // neighbour whose material has not reached it. The HLL flux would instead diffuse mass
      // between two resting states and push momentum without mass into a dry cell, so that a
      // deposit held by friction would creep and shed a film racing ahead of it.
      const double h_min = std::min(hl_star, hr_star);
      f = {0.0, 0.5 * g * h_min * h_min};
      r.max_speed = std::max(r.max_speed, std::sqrt(g * std::max(hl_star, hr_star)));
    } else {
      f = hll_flux(hl_star, ul, hr_star, ur, {scene_.alpha, scene_.plug_depth, g, dry}, r.max_speed);
    }
    flux_h_[k] = f.h;
    // The pressure difference between the edge depth and its hydrostatic reconstruction, which
    // with the centred source below balances the bed slope exactly for a lake at rest.
    flux_q_to_left_[k] = f.q + 0.5 * g * (hl * hl - hl_star * hl_star);
    flux_q_to_right_[k] = f.q + 0.5 * g * (hr * hr - hr_star * hr_star);
  }
  const double inv_dx = 1.0 / dx_;
  for (int i = 0; i < n; ++i) {
    const int j = i + kGhosts;
    const double bed_source =
        -0.5 * g * (edge_h_l_[j] + edge_h_r_[j]) * (edge_b_r_[j] - edge_b_l_[j]);
    r.h[i] = -(flux_h_[i + 1] - flux_h_[i]) * inv_dx;
    r.q[i] = (-(flux_q_to_left_[i + 1] - flux_q_to_right_[i]) + bed_source) * inv_dx +
             g_along_ * s.h[i];
  }
  r.flux_in = flux_h_[0];
  r.flux_out = flux_h_[n];
}

// Magnitude of the basal friction force per unit length, mu_b h cos(theta) (the normal stress
// at the base is h cos(theta)).
void Solver::friction_impulse_rate(const State& s, std::vector<double>& tau) const {
  const int n = scene_.cells;
  for (int i = 0; i < n; ++i) {
    const double h = s.h[i];
    if (h <= scene_.dry_depth) {
      tau[i] = 0.0;
      continue;
    }
    const double u = desingularised_velocity(h, s.q[i], scene_.thin_depth);
    const double froude = std::abs(u) / std::sqrt(h * cos_theta_);
    // a negative excess may take a cell's friction down to 0, not below (friction never drives)
    tau[i] = std::max(0.0, cell_friction(s, i, h, froude)) * h * cos_theta_;
  }
}

double Solver::step(double cfl, double dt_max) {
  if (!(cfl > 0.0 && cfl <= 1.0)) invalid("cfl must lie in (0, 1]");
  if (!(dt_max > 0.0)) invalid("dt_max must be > 0");
  const int n = scene_.cells;
  evaluate_rates(u_, rates0_);
  double dt = dt_max;
  if (rates0_.max_speed > 0.0) dt = std::min(dt, cfl * dx_ / rates0_.max_speed);
  if (!std::isfinite(dt)) invalid("no signal speed and no finite dt_max: nothing sets the step");
  // Development is split as relaxation (dt/2), transport with the layer (dt), relaxation (dt/2):
  // Strang's splitting, second order like the rest of the step. The relaxation leaves h and q,
  // and so the mass fluxes evaluate_rates just computed, as they are.
  if (develops()) {
    relax_weights(u_, 0.5 * dt);
    transport_weights(u_, rates0_);
  }
  friction_impulse_rate(u_, tau0_);

  // Stage 1: a forward-Euler step of the whole operator, friction by projection.
  for (int i = 0; i < n; ++i) {
    stage_.h[i] = u_.h[i] + dt * rates0_.h[i];
    stage_.q[i] = apply_friction(u_.q[i] + dt * rates0_.q[i], dt * tau0_[i]);
  }
  if (develops()) {
    for (std::size_t k = 0; k < hw_stage_.size(); ++k)
      for (int i = 0; i < n; ++i) hw_stage_[k][i] = u_.h[i] * u_.adapted[k][i] + dt * rates0_.hw[k][i];
    weights_from_conserved(stage_, hw_stage_);
  }
  keep_thin_cells_slow(stage_);
  evaluate_rates(stage_, rates1_);
  if (develops()) transport_weights(stage_, rates1_);
  friction_impulse_rate(stage_, tau1_);
  // Stage 2 (Heun): the mean of both stages' rates over dt; the friction impulse is the mean
  // of both stages' too, applied once as a projection, so that a layer comes to rest within
  // the step where the friction first outweighs its momentum, and then stays at rest.
  for (int i = 0; i < n; ++i) {
    const double h_new = 0.5 * (u_.h[i] + stage_.h[i] + dt * rates1_.h[i]);
    const double q_free = u_.q[i] + 0.5 * dt * (rates0_.q[i] + rates1_.q[i]);
    if (develops())
      for (std::size_t k = 0; k < hw_stage_.size(); ++k)  // the stage's h w_k is not needed again
        hw_stage_[k][i] = 0.5 * (u_.h[i] * u_.adapted[k][i] + hw_stage_[k][i] + dt * rates1_.hw[k][i]);
    u_.h[i] = h_new;
    u_.q[i] = apply_friction(q_free, 0.5 * dt * (tau0_[i] + tau1_[i]));
  }
  if (develops()) {
    weights_from_conserved(u_, hw_stage_);
    relax_weights(u_, 0.5 * dt);
  }
  keep_thin_cells_slow(u_);
  boundary_mass_.in_upstream += 0.5 * dt * (rates0_.flux_in + rates1_.flux_in);
  boundary_mass_.out_downstream += 0.5 * dt * (rates0_.flux_out + rates1_.flux_out);
  t_ += dt;
  ++steps_;
  return dt;
}

void Solver::advance_to(double t, double cfl) {
  while (t_ < t) {
    const double remaining = t - t_;
    const double dt = step(cfl, remaining);
    if (dt == remaining) t_ = t;  // land exactly on the requested time
  }
}

}  // namespace basalt::continuum::shallow
