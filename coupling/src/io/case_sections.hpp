#pragma once
// The readers of a case file's tables that live outside case.cpp (internal to coupling/src/io).
#include "basalt/coupling/case.hpp"
#include "toml_section.hpp"

namespace basalt::coupling::case_sections {

// [particles] (case.cpp), for the other inputs made of the flow material (the rheometer's case).
Case::Particles read_particles_section(const toml_input::Section& s);
// [base] (case.cpp), for the rheometer with walls, whose walls are a chute case's base.
Case::Base read_base_section(const toml_input::Section& s);

// [dem] (case_dem.cpp); particles_section is where a default time step's fault is pointed to.
Case::Dem read_dem(const toml_input::Section& s, const toml_input::Section& particles_section,
                   const Case::Particles& p);
// Refuses a run the machine cannot hold or finish (particles against memory, core-time against
// a month) before it starts (case_dem.cpp).
void check_run_cost(const toml_input::Section& dem, const toml_input::Section& flow, const Case& c);

// [continuum] with its [continuum.column] and [continuum.nonlocal] tables (case_continuum.cpp).
Case::Continuum read_continuum(const toml_input::Section& s, const Case::Flow& flow);

}  // namespace basalt::coupling::case_sections
