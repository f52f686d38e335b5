// What the branch report says of the traced curves (docs/column-branches.md, "Branches and their
// stability"): each point's levitation flag, the curves split at their folds into branches,
// and the branch a cold solve reached.
#pragma once

#include <string>
#include <vector>

#include "basalt/continuum/column_branches.hpp"

namespace basalt::continuum::column {

// One traced curve before it is split at its folds.
struct Curve {
  std::vector<BranchPoint> points;  // in arclength order
  std::string start = "range end", end = "range end";
};

// A number in the report's notes and in the messages (6 significant digits).
std::string fmt_num(double v);

// Collisional over kinetic (streaming) pressure at volume fraction phi: f1/phi - 1 =
// 2 (1 + e_n) phi g0. Below 1 the layer is a gas carried by free flights: levitated.
double collisional_ratio(double phi, const KineticConstants& k);

// The branch a state (p, T_wall, phi_wall, u_s) lies on, -1 for none: linear interpolation in p
// between the neighbouring points of each branch.
int branch_of(const std::vector<Branch>& branches, double p, double T_wall, double phi_wall, double u_s);

// Splits a curve at its folds into branches.
void split_curve(Curve& c, int curve_id, std::vector<Branch>& out, std::vector<BranchPoint>& folds);

}  // namespace basalt::continuum::column
