// One case -> the continuum's own parameter types (DESIGN.md section 2: coupling knows both
// sides; continuum/ and dem/ know only their own structs).
#pragma once

#include "basalt/continuum/local_model.hpp"
#include "basalt/continuum/scene.hpp"
#include "basalt/coupling/case.hpp"

namespace basalt::coupling {

continuum::ContinuumScene continuum_scene(const Case& c);
continuum::LocalModelParameters local_parameters(const Case& c);

}  // namespace basalt::coupling
