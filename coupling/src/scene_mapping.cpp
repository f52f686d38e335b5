#include "basalt/coupling/scene_mapping.hpp"

namespace basalt::coupling {

continuum::ContinuumScene continuum_scene(const Case& c) {
  continuum::ContinuumScene s;
  s.theta_deg = c.flow.theta_deg;
  s.hold_up = derive(c).hold_up_over_d;
  s.R_a = c.base.kind == BaseKind::flat ? 0.0 : c.base.roughness;
  s.mu_pw = c.base.wall_friction;
  s.e_n_base = c.base.restitution;
  s.kinetic.e_n = c.particles.restitution;
  s.kinetic.mu_p = c.particles.friction;
  s.kinetic.berzi_lambda = c.continuum.berzi_lambda;
  return s;
}

continuum::LocalModelParameters local_parameters(const Case& c) {
  continuum::LocalModelParameters p;
  p.alpha = c.continuum.alpha;
  p.beta = c.continuum.beta;
  p.slip_height = 0.5 * c.output.bin_over_d;  // centre of the lowest bin, where u_b is read
  return p;
}

}  // namespace basalt::coupling
