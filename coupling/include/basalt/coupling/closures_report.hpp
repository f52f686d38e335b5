// `basalt closures`: every closure of docs/closures.md evaluated at one state, as JSON.
#pragma once

#include <string>

namespace basalt::coupling {

struct ClosureQuery {
  double phi = 0.5;
  double e_n = 0.8;
  double mu_p = 0.5;
  double theta_deg = 25.0;  // for the slip laws and h_stop
  double R_a = 0.25;
  double mu_pw = 0.5;
  bool berzi_lambda = true;
};

// Throws std::domain_error (with the reason) for states outside a closure's domain.
std::string closures_json(const ClosureQuery& q);

}  // namespace basalt::coupling
