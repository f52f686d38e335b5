#pragma once
// The small lattice-base scenes of the protocol tests: one place for the specs they share.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "basalt/dem/params.hpp"

namespace basalt::dem::test {

struct Scene {
  Material m;
  BaseSpec b;
  FlowSpec f;
  RunSpec r;
};

// A layer of H/d on a lattice base (r = 2) of roughness R_a in an L x W periodic box, with a
// strict settle (KE per particle 1e-8 J) so that the fill ends in a packing at rest.
inline Scene lattice_scene(double R_a, double theta_deg, double H_over_d, double L_over_d, double W_over_d) {
  Scene s;
  s.b.kind = BaseKind::lattice;
  s.b.size_ratio = 2;
  s.b.roughness = R_a;
  s.f.theta_deg = theta_deg;
  s.f.H_over_d = H_over_d;
  s.f.L_over_d = L_over_d;
  s.f.W_over_d = W_over_d;
  s.r.settle_ke_per_particle = 1e-8;
  // The protocol tests' scenarios (how many h_stop stages, when a checkpoint falls) were set on
  // the reference trajectory: the scalar contact laws. The vector levels' trajectories differ by
  // round-off, which a flow amplifies (tests/dem/test_simd*.cpp test them).
  s.r.simd = SimdLevel::scalar;
  return s;
}

// The small flowing scenes of the protocol tests: the paper's dt with the time-step check
// relaxed to 10 steps per contact (their impacts are slow), one thread (bitwise resumes), and a
// short, loose steady-state test (well under a second of simulated time).
inline Scene small_flowing_scene(double theta_deg, double L_over_d) {
  Scene s = lattice_scene(0.75, theta_deg, 4, L_over_d, 5);
  s.r.dt = 1e-5;
  s.r.min_steps_per_contact = 10;
  s.r.threads = 1;
  s.r.steady_window = 0.05;
  s.r.steady_tolerance = 0.3;
  return s;
}

// A temporary file name unique to this process (tests run in parallel).
inline std::string temp_path(const std::string& prefix, const std::string& name) {
  return (std::filesystem::temp_directory_path() / (prefix + std::to_string(::getpid()) + "_" + name)).string();
}
inline std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
inline void write_bytes(const std::string& path, const std::string& b) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << b;
}

}  // namespace basalt::dem::test
