// Prints basalt's column solution summary as JSON, for the independent scipy implementation
// (bench/column_scipy.py) and the work-precision script (bench/column_work_precision.py).
//   column_reference [--phi-c X] [--wall DILATION SLIP_FACTOR [--wall-layer OMEGA MASS [--layer-dissipated CHI]]]
//                    [--length-floor]
//                    THETA R_A M [mesh_density refine_tolerance max_refinements repeats]
// (--phi-c: the kinetic closures' jamming fraction; default the library's, the paper's 0.58;
//  --wall: the calibrated wall with one node of these values instead of the base energy flux;
//  --wall-layer: its wall layer (W3), viscosity factor and mass;
//  --layer-dissipated: the share of the layer's extra shear work dissipated in place (W4);
//  --length-floor: the correlation length floored at d, L >= d)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "basalt/continuum/column.hpp"

using namespace basalt::continuum;

int main(int argc, char** argv) {
  ContinuumScene s;
  ColumnOptions o;
  if (argc > 2 && std::string(argv[1]) == "--phi-c") {
    s.kinetic.phi_c = std::atof(argv[2]);
    argv += 2;
    argc -= 2;
  }
  if (argc > 3 && std::string(argv[1]) == "--wall") {  // a calibrated wall of one node
    o.base_condition = BaseCondition::calibrated_wall;
    o.wall_table = {{0.0}, {std::atof(argv[2])}, {std::atof(argv[3])}};
    argv += 3;
    argc -= 3;
  }
  if (argc > 3 && std::string(argv[1]) == "--wall-layer") {  // (W3) on that wall
    o.wall_table.wall_layer_viscosity = std::atof(argv[2]);
    o.wall_table.wall_layer_mass = std::atof(argv[3]);
    argv += 3;
    argc -= 3;
  }
  if (argc > 2 && std::string(argv[1]) == "--layer-dissipated") {  // (W4) in that layer
    o.wall_table.layer_work_dissipated = {std::atof(argv[2])};
    argv += 2;
    argc -= 2;
  }
  if (argc > 1 && std::string(argv[1]) == "--length-floor") {
    o.correlation_length_floor = true;
    argv += 1;
    argc -= 1;
  }
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s THETA R_A M [density refine_tol max_refinements repeats]\n",
                 argv[0]);
    return 2;
  }
  s.theta_deg = std::atof(argv[1]);
  s.R_a = std::atof(argv[2]);
  s.hold_up = std::atof(argv[3]);
  if (argc > 4) o.mesh_density = std::atof(argv[4]);
  if (argc > 5) o.refine_tolerance = std::atof(argv[5]);
  if (argc > 6) o.max_refinements = std::atoi(argv[6]);
  const int repeats = argc > 7 ? std::atoi(argv[7]) : 1;
  o.max_nodes = 200000;
  try {
    ModelResult r;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < repeats; ++i) r = solve_column(s, o);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / repeats;
    const double D = r.extras.at("D_base");  // NaN on a calibrated wall: JSON null
    const std::string d_base = std::isfinite(D) ? std::to_string(D) : "null";
    std::printf("{\"u_wall\": %.12g, \"T_wall\": %.12g, \"phi_wall\": %.12g, \"Q_base\": %.12g, "
                "\"D_base\": %s, \"u_s\": %.12g, \"u_b\": %.12g, \"h\": %.12g, \"h_b\": %.12g, "
                "\"nodes\": %g, \"newton_iterations\": %g, \"wall_time_s\": %.6g}\n",
                r.extras.at("u_wall"), r.extras.at("T_wall"), r.extras.at("phi_wall"),
                r.extras.at("Q_base"), d_base.c_str(), r.summary.u_s, r.summary.u_b,
                r.summary.h, r.h_b, r.extras.at("mesh_nodes"), r.extras.at("newton_iterations"),
                wall);
  } catch (const std::exception& e) {
    std::printf("{\"error\": \"%s\"}\n", e.what());
    return 1;
  }
  return 0;
}
