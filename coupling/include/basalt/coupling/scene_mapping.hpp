// One case -> the continuum's own parameter types (docs/contributing.md, the dependency rule: coupling knows both
// sides; continuum/ and dem/ know only their own structs).
#pragma once

#include "basalt/continuum/local_model.hpp"
#include "basalt/continuum/nonlocal_model.hpp"
#include "basalt/continuum/scene.hpp"
#include "basalt/coupling/case.hpp"
#include "basalt/coupling/coarse_grain.hpp"
#include "basalt/dem/output.hpp"
#include "basalt/dem/params.hpp"
#include "basalt/dem/simulation.hpp"

#include <filesystem>
#include <string>

namespace basalt::coupling {

continuum::ContinuumScene continuum_scene(const Case& c);
// The case's kinetic-theory parameters (e_n, mu_p, phi_c, the Lambda switch) alone: no base is built.
continuum::KineticParameters kinetic_parameters(const Case& c);
// The statistics of the base's R_a^i: exact for a lattice and the flat plane; a random base is
// built as the DEM of the case builds it (its box and seed) and measured.
dem::RoughnessStats base_roughness(const Case& c);
continuum::LocalModelParameters local_parameters(const Case& c);
continuum::NonlocalModelParameters nonlocal_parameters(const Case& c);

// The DEM's parameter types. dem_run puts checkpoints into out/checkpoint.bin and applies the
// case check's time-step rule (kMinStepsPerContact at dem.max_impact_speed), so one rule holds.
dem::Material dem_material(const Case& c);
dem::Material dem_material(const Case::Particles& p);  // the material of [particles] alone
dem::BaseSpec dem_base(const Case& c);
dem::BaseSpec dem_base(const Case::Base& b);  // the base of [base] alone
dem::FlowSpec dem_flow(const Case& c);
dem::RunSpec dem_run(const Case& c, const std::filesystem::path& out);
// What makes one DEM run a different run from another (particles, base, slope, box, dt, seed;
// not t_max, the steady-state rule, averaging or outputs, which a resumed run may change), as
// "key=value; ..." text: the scene tag of its checkpoints (dem::Simulation::set_scene_tag).
std::string dem_scene_tag(const Case& c);
// A DEM contact record as the coarse-graining takes it: the force on the flow particle i and
// the branch x_i - x_j (both DEM branches point to the contact point; for the flat wall
// branch_j is zero and the branch ends on the wall).
ContactSample to_contact_sample(const dem::ContactRecord& r);
// Snapshots of [output] into out/snapshots/ (interval 0: none).
dem::SnapshotSpec dem_snapshots(const Case& c, const std::filesystem::path& out);

}  // namespace basalt::coupling
