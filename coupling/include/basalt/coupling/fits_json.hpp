// The fits of fits.hpp as JSON (fits.json of `basalt fit`, the fit fields of summary.json).
// See docs/fits.md.
#pragma once

#include <string>

#include "basalt/coupling/fits.hpp"
#include "basalt/coupling/output.hpp"

namespace basalt::coupling {

// All fitted values in one JSON object (keys alpha_, muI_, phiI_linear_, phiI_cubic_,
// slip_flat_, slip_Ra_, beta_ + add_fit_to_json's names; runs_used, runs_failed).
JsonObject law_fits_json(const LawFits& f);
// summary.json fields of a fit: <prefix><name>, <prefix><name>_err, <prefix>converged,
// <prefix>residual_norm, <prefix>reduced_chi2, <prefix>n_points.
void add_fit_to_json(JsonObject& j, const FitResult& r, const std::string& prefix);

}  // namespace basalt::coupling
