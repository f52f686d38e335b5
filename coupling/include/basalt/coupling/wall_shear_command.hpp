// `basalt wall-shear`: the rheometer with walls (dem/include/basalt/dem/wall_shear.hpp) run from a
// case file; its samples coarse-grained from each wall as the chute's are from its base, and the
// walls' state measured as the chute's basal state is (docs/dem-wall-shear.md).
//
// The case file: name, [particles] and [base] as in a chute case (the base a lattice: both walls
// are it), and [wall_shear] (docs/dem-wall-shear.md, "Case file"). Every problem is a CaseError
// naming the file, the line, the dotted key, the value as written and what is allowed.
//
// Outputs (each written atomically): OUT/wall_shear.json (the inputs, the lid's speed and the
// gap, the stresses on both walls, the bulk's I and phi, and each wall's u_b, gammadot_b, T_b,
// phi_b, l_s and u_b/sqrt(T_b) with standard errors), OUT/profile_bottom.csv and
// OUT/profile_top.csv (the profile from each wall, the chute's schema: z from the wall's apparent
// surface, u relative to it), OUT/series.csv (every sample, the developing ones too), and
// OUT/checkpoint.bin, from which `--resume` continues an interrupted run or lengthens t_average.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

#include "basalt/coupling/block_average.hpp"
#include "basalt/coupling/case.hpp"
#include "basalt/coupling/coarse_grain.hpp"
#include "basalt/dem/wall_shear.hpp"

namespace basalt::coupling {

struct WallShearCase {
  std::string name, source;
  Case::Particles particles;
  Case::Base base;
  dem::WallShearSpec spec;
  double checkpoint_interval = 1.0;  ///< [s] of simulated time between OUT/checkpoint.bin writes; 0: at the end only
};

WallShearCase parse_wall_shear_case(std::string_view toml_text, const std::string& source_name);
WallShearCase load_wall_shear_case(const std::string& path);

/// The samples of a run, coarse-grained from each wall. In the top wall's frame (turned over about
/// the y axis and moving with the lid) the lid is the base: z' = Z - z, x' = -x, v' = R(v - V_lid)
/// with R = diag(-1, 1, -1), so both profiles read like a chute's from its base.
class WallShearProfiles {
 public:
  WallShearProfiles(double L, double W, const Scales& scales, std::size_t n_points);
  void add(const dem::WallShearFrame& f);
  CoarseGrainedProfile bottom() const { return bottom_.result(); }
  CoarseGrainedProfile top() const { return top_.result(); }
  std::size_t samples() const { return bottom_.samples(); }
  /// The box, the rows and both walls' accumulators, for a checkpoint; from_state makes them
  /// again (`what` names the checkpoint in errors).
  std::string state() const;
  static std::unique_ptr<WallShearProfiles> from_state(const std::string& bytes, const Scales& scales,
                                                       const std::string& what);

 private:
  double L_, W_;
  std::size_t n_points_;
  ProfileAccumulator bottom_, top_;
  std::vector<double> x_, z_, vx_, vz_;  // the top frame's coordinates, reused per sample
  std::vector<ContactSample> contacts_;
};

/// Runs the case into `out`, checkpointing to OUT/checkpoint.bin (every c.checkpoint_interval of
/// simulated time, at the end, and on SIGINT/SIGTERM); with `resume` a checkpoint there continues
/// (dem::WallShearCheckpoints: every input but t_average the same).
int wall_shear_command(const WallShearCase& c, const std::filesystem::path& out, bool quiet, bool resume = false);

}  // namespace basalt::coupling
