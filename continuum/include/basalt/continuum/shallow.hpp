// Depth-averaged (Savage-Hutter type) granular flow along an incline: depth h(x, t) normal to
// the slope, depth-averaged velocity u(x, t) along it, discharge q = h u. In units of d and
// sqrt(g d) (time in sqrt(d/g)):
//
//   h_t + q_x = 0
//   q_t + (alpha q^2/h + K cos(theta) h^2/2)_x
//       = -K cos(theta) h b_x + h sin(theta) - mu_b(h, Fr) h cos(theta) sgn(u)
//
// b(x) is an optional bed elevation normal to the slope (a bump), alpha = <u^2>/u^2 the
// momentum shape factor, K the normal-stress (earth-pressure) factor, mu_b the basal closure of
// the cell's base stretch (shallow_friction.hpp).
//
// Basal-layer development (optional; docs/shallow-closures.md, "Basal-layer development"): a
// layer does not take the friction of a new base at once. It carries weights w_k (sum 1) of the
// scene's distinct base closures, transported with the layer and relaxing towards the base it is
// on over that base's development time tau:
//
//   (h w_k)_t + (q w_k)_x = h (delta_k - w_k) / tau,   mu_b = sum_k w_k mu_k(h, Fr),
//
// delta_k = 1 on the cell's own base, 0 elsewhere. tau = 0 gives the base's friction at once.
//
// Numerics (docs/shallow-numerics.md, "Numerics"): finite volumes on a uniform mesh of cells on [0, L];
// MUSCL reconstruction (monotonized-central limiter) of h, u and h + b; hydrostatic
// reconstruction (Audusse et al. 2004) for the bed, which keeps a lake at rest at rest and
// h >= 0; the HLL flux; SSP-RK2 (Heun) under a CFL condition; the Coulomb friction as a
// projection (Mangeney et al. 2003, Bouchut et al. 2003): when the driving impulse of a step
// cannot overcome the friction, the momentum is set to zero instead of reversing.
#pragma once

#include <cstdint>
#include <vector>

#include "basalt/continuum/shallow_friction.hpp"

namespace basalt::continuum::shallow {

// What lies beyond an end of the domain, as the state of ghost cells.
enum class BoundaryKind {
  periodic,  // both ends: the other end of the domain
  wall,      // a closed end: the mirror image, velocity reversed (no mass flux)
  outflow,   // transmissive: the boundary cell repeated (material leaves freely)
  inflow,    // prescribed depth and discharge (h, q) of the ghost state
};

struct Boundary {
  BoundaryKind kind = BoundaryKind::wall;
  double h = 0.0, q = 0.0;  // the ghost state of an inflow boundary; q > 0 flows in the +x sense
};

struct Scene {
  double theta_deg = 0.0;
  double length = 0.0;  // L/d
  int cells = 0;
  Boundary upstream, downstream;  // at x = 0 and x = L
  double alpha = 1.25;            // momentum shape factor; 1.25: Bagnold's no-slip profile
  // Depth below which the shape factor falls linearly to 1 at h = 0 (shape_factor()): a layer
  // thinner than about a grain has no shear profile. With a constant alpha > 1 the momentum
  // flux alpha h u^2 hands each newly wetted cell alpha times its neighbour's speed, and a
  // front accelerates without bound.
  double plug_depth = 1.0;
  double K = 1.0;                 // normal-stress factor of the depth-averaged pressure
  // Depth below which a cell counts as dry: its velocity is zero and it carries no momentum.
  double dry_depth = 1e-9;
  // Depth below which the velocity q/h is desingularised (Kurganov & Petrova 2007), so that
  // the thin film a front leaves ahead of itself cannot race away at q/h -> infinity.
  double thin_depth = 1e-6;
  // Basal closure of each cell (size `cells`), or one for all cells (size 1).
  std::vector<BasalFriction> friction;
  std::vector<double> bed;  // b at cell centres (size `cells`); empty: no bump
  // Friction added to each cell's closure (size `cells`; empty: none): where two bases meet, a
  // layer leaving one lattice for another is resisted beyond either's uniform flows
  // (docs/shallow-closures.md, "Where bases meet").
  std::vector<double> friction_excess;
  // Basal-layer development: empty `bases` leaves it off, and each cell has its `friction` at
  // once. Otherwise the cells' friction is that of the weights above, and `friction` is unused.
  struct Development {
    std::vector<BasalFriction> bases;     // the distinct base closures
    std::vector<int> base_of_cell;        // size `cells`: the base under each cell
    std::vector<double> development_time; // size bases.size(): tau of each base, sqrt(d/g), >= 0
  } development;
};

// The velocity of depth h and discharge q: q/h above `thin_depth`, below it
// sqrt(2) h q / sqrt(h^4 + thin^4), which goes to zero with h (Kurganov & Petrova 2007).
double desingularised_velocity(double h, double q, double thin_depth);

// The shape factor at depth h: 1 + (alpha - 1) min(1, h/plug_depth).
double shape_factor(double h, double alpha, double plug_depth);

// One value per cell, cell i centred at x = (i + 1/2) L/cells.
struct State {
  std::vector<double> h, q;
  // With basal-layer development: the weights w_k of each base (bases.size() rows of `cells`
  // values, summing to 1 in every cell). Empty in an initial state: every cell adapted to its own
  // base.
  std::vector<std::vector<double>> adapted;
};

// Mass through the ends since the start, positive into the domain at x = 0 and out of it at x = L.
struct BoundaryMass {
  double in_upstream = 0.0, out_downstream = 0.0;
};

class Solver {
 public:
  // Throws std::invalid_argument on an inconsistent scene or initial state.
  Solver(Scene scene, State initial);

  // One SSP-RK2 step with dt = cfl dx / (largest signal speed), shortened to dt_max; returns
  // the dt taken.
  double step(double cfl, double dt_max);
  // Steps until time `t` (the last step is shortened to land on it).
  void advance_to(double t, double cfl);

  const State& state() const { return u_; }
  const Scene& scene() const { return scene_; }
  double time() const { return t_; }
  std::int64_t steps() const { return steps_; }
  double dx() const { return dx_; }
  double x_centre(int i) const { return (i + 0.5) * dx_; }
  double mass() const;  // sum of h dx
  const BoundaryMass& boundary_mass() const { return boundary_mass_; }
  // Velocity of cell i: q/h, 0 in a dry cell.
  double velocity(int i) const;
  // Basal friction coefficient of cell i in the current state (with development: the weighted one).
  double basal_friction_of_cell(int i) const;

 private:
  struct Rates {  // the explicit right-hand side and what it exchanges with the ends
    std::vector<double> h, q;
    std::vector<std::vector<double>> hw;  // of h w_k, with basal-layer development
    double flux_in = 0.0, flux_out = 0.0;
    double max_speed = 0.0;
  };
  void fill_ghosts(const State& s);
  void evaluate_rates(const State& s, Rates& r);
  void friction_impulse_rate(const State& s, std::vector<double>& tau) const;
  void keep_thin_cells_slow(State& s) const;
  bool develops() const { return !scene_.development.bases.empty(); }
  double cell_friction(const State& s, int i, double h, double froude) const;    // closure + excess
  double closure_friction(const State& s, int i, double h, double froude) const;  // the closure's
  void transport_weights(const State& s, Rates& r);
  void relax_weights(State& s, double dt) const;
  void weights_from_conserved(State& s, const std::vector<std::vector<double>>& hw) const;

  Scene scene_;
  State u_, stage_;
  double dx_ = 0.0, t_ = 0.0;
  std::int64_t steps_ = 0;
  double g_normal_ = 0.0, g_along_ = 0.0, cos_theta_ = 1.0;  // K cos theta, sin theta, cos theta
  BoundaryMass boundary_mass_;
  // Work arrays, sized once. Extended arrays hold two ghost cells at each end.
  std::vector<double> ext_h_, ext_u_, ext_eta_, ext_b_;
  std::vector<double> edge_h_l_, edge_h_r_, edge_u_l_, edge_u_r_, edge_b_l_, edge_b_r_;
  std::vector<double> flux_h_, flux_q_to_left_, flux_q_to_right_;
  Rates rates0_, rates1_;
  std::vector<double> tau0_, tau1_;
  std::vector<BasalFriction> friction_of_cell_;
  std::vector<double> ext_w_, edge_w_l_, edge_w_r_;  // one weight at a time, with ghosts
  std::vector<std::vector<double>> hw_stage_;        // h w_k after a stage's transport
};

}  // namespace basalt::continuum::shallow
