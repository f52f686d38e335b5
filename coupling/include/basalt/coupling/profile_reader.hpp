// Reader of the profile.csv files written by profile_csv() (docs/user-guide.md, "Outputs"), so that
// `basalt fit` can fit profiles from basalt's own runs, imported dumps or continuum models.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "basalt/continuum/profile.hpp"
#include "basalt/coupling/output.hpp"

namespace basalt::coupling {

struct ProfileTable {
  continuum::Profile profile;
  ProfileErrors errors;  // filled (NaN where missing) only when has_errors
  bool has_errors = false;
  std::map<std::string, std::string> header;  // "# key: value" comment lines (case, model, ...)
};

// Columns are found by name (z_over_d, phi, u, gammadot, T, P, tau, mu, I and optional
// <name>_err), so their order does not matter; "nan" reads as NaN. Throws DumpFormatError-like
// std::runtime_error "file:line: ..." on a missing column or a malformed number.
ProfileTable read_profile_csv(const std::filesystem::path& file);

// The fields of one CSV line, blanks and carriage returns dropped (an empty field stays).
std::vector<std::string> split_csv(const std::string& line);

// The numeric entries of a flat summary.json as basalt writes it (one "key": value a line);
// null, strings and booleans are skipped. A missing file gives an empty map.
std::map<std::string, double> read_summary_numbers(const std::filesystem::path& file);
// The value of key, NaN when absent.
double get_or_nan(const std::map<std::string, double>& numbers, const std::string& key);

}  // namespace basalt::coupling
