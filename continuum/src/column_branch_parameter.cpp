// The continuation parameter (column_branches.hpp): its name, its value in a scene, a scene
// with it set, and the range and options a trace accepts (column_branch_parameter.hpp).
#include "column_branch_parameter.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "column_branch_report.hpp"

namespace basalt::continuum {

std::string to_string(BranchParameter p) {
  switch (p) {
    case BranchParameter::theta_deg: return "theta_deg";
    case BranchParameter::R_a: return "R_a";
    case BranchParameter::hold_up: return "hold_up";
  }
  return "";
}

double parameter_value(const ContinuumScene& s, BranchParameter p) {
  switch (p) {
    case BranchParameter::theta_deg: return s.theta_deg;
    case BranchParameter::R_a: return s.R_a;
    case BranchParameter::hold_up: return s.hold_up;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

ContinuumScene with_parameter(ContinuumScene s, BranchParameter p, double value) {
  switch (p) {
    case BranchParameter::theta_deg: s.theta_deg = value; break;
    case BranchParameter::R_a:
      s.R_a = value;
      s.R_a_mean = value;
      s.R_a_spread = 0.0;
      break;
    case BranchParameter::hold_up: s.hold_up = value; break;
  }
  return s;
}

namespace column {

void check_range(const ContinuumScene& scene, const ColumnOptions& opt, const ContinuationOptions& c) {
  const std::string name = to_string(c.parameter);
  if (!std::isfinite(c.from) || !std::isfinite(c.to) || !(c.from < c.to))
    throw std::invalid_argument("column branches: the range of " + name + " must be finite with from < to, got [" +
                                fmt_num(c.from) + ", " + fmt_num(c.to) + "]");
  auto in = [&](double lo, bool lo_open, double hi, bool hi_open, const std::string& what) {
    for (double v : {c.from, c.to})
      if ((lo_open ? !(v > lo) : !(v >= lo)) || (hi_open ? !(v < hi) : !(v <= hi)))
        throw std::invalid_argument("column branches: " + name + " = " + fmt_num(v) + " is outside " + what);
  };
  switch (c.parameter) {
    case BranchParameter::theta_deg: in(0.0, true, 90.0, true, "(0, 90) degrees"); break;
    case BranchParameter::R_a:
      in(0.0, true, 1.0, false, "(0, 1] (R_a = 0 is the flat base, another base model)");
      if (scene.R_a == 0.0) throw std::invalid_argument("column branches: R_a continuation needs a bumpy base");
      break;
    case BranchParameter::hold_up:
      in(100.0 * opt.m_eps, true, 1e4, false, "(100 m_eps, 1e4] d (the free-surface cutoff is m_eps = " +
                                                  fmt_num(opt.m_eps) + ")");
      break;
  }
  if (c.seeds < 2 || c.seeds > 1000)
    throw std::invalid_argument("column branches: seeds must lie in [2, 1000], got " + std::to_string(c.seeds));
  if (!(c.min_step > 0.0 && c.initial_step >= c.min_step && c.max_step >= c.initial_step && c.max_step <= 1.0))
    throw std::invalid_argument("column branches: steps must satisfy 0 < min_step <= initial_step <= max_step <= 1");
  if (!(c.max_lnT_change > 0.0) || !(c.remesh_factor >= 1.0) || c.max_points < 1 ||
      !(c.time_limit_s > 0.0))
    throw std::invalid_argument("column branches: max_lnT_change > 0, remesh_factor >= 1, "
                                "max_points >= 1 and time_limit_s > 0 are required");
}

}  // namespace column
}  // namespace basalt::continuum
