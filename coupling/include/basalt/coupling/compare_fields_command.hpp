#pragma once
// `basalt compare-fields`: the depth-averaged fields of fields_compare.hpp side by side.
//
//   basalt compare-fields REFERENCE_DIR MODEL_DIR --out DIR
//
// REFERENCE_DIR (the DEM) and MODEL_DIR (the depth-averaged model) each hold fields.csv; DIR
// gets errors.csv (one row per reference output time), errors.md (the table and its summary)
// and, for a steady chute whose reference holds fields_mean.csv, the errors of the model's last
// output against that mean.
#include <filesystem>

namespace basalt::coupling {

int compare_fields_command(const std::filesystem::path& reference, const std::filesystem::path& model,
                           const std::filesystem::path& out, double wet_h_over_d);

}  // namespace basalt::coupling
