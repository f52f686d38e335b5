#pragma once
// The readers of a case file's tables that live outside case.cpp (internal to coupling/src/io).
#include "basalt/coupling/case.hpp"
#include "toml_section.hpp"

namespace basalt::coupling::case_sections {

// [continuum] with its [continuum.column] and [continuum.nonlocal] tables (case_continuum.cpp).
Case::Continuum read_continuum(const toml_input::Section& s, const Case::Flow& flow);

}  // namespace basalt::coupling::case_sections
