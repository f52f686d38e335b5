#include "basalt/coupling/profile_reader.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <stdexcept>
#include <string_view>
#include <vector>

#include <fmt/format.h>

namespace basalt::coupling {

std::vector<std::string> split_csv(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r' && c != ' ' && c != '\t') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

ProfileTable read_profile_csv(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot open profile " + file.string());
  auto fail = [&](std::size_t line, const std::string& msg) {
    throw std::runtime_error(fmt::format("{}:{}: {}", file.string(), line, msg));
  };
  ProfileTable t;
  continuum::Profile& p = t.profile;
  const char* names[9] = {"z_over_d", "phi", "u", "gammadot", "T", "P", "tau", "mu", "I"};
  std::vector<double>* cols[9] = {&p.z, &p.phi, &p.u, &p.gammadot, &p.T, &p.P, &p.tau, &p.mu, &p.I};
  std::vector<double>* errs[9] = {nullptr, &t.errors.phi, &t.errors.u, &t.errors.gammadot, &t.errors.T,
                                  &t.errors.P, &t.errors.tau, &t.errors.mu, &t.errors.I};
  int where[9], where_err[9];
  std::string s;
  std::size_t line = 0;
  bool have_header = false;
  std::size_t ncols = 0;
  while (std::getline(in, s)) {
    ++line;
    if (s.empty() || s.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (s[0] == '#') {
      const auto colon = s.find(':');
      if (colon != std::string::npos) {
        const auto b = s.find_first_not_of("# ");
        std::string key = s.substr(b, colon - b), val = s.substr(colon + 1);
        val.erase(0, val.find_first_not_of(' '));
        t.header[key] = val;
      }
      continue;
    }
    const auto f = split_csv(s);
    if (!have_header) {
      ncols = f.size();
      for (int c = 0; c < 9; ++c) {
        where[c] = where_err[c] = -1;
        for (std::size_t k = 0; k < f.size(); ++k) {
          if (f[k] == names[c]) where[c] = static_cast<int>(k);
          if (f[k] == std::string(names[c]) + "_err") where_err[c] = static_cast<int>(k);
        }
        if (where[c] < 0) fail(line, fmt::format("no column '{}' in the header", names[c]));
        if (where_err[c] >= 0) t.has_errors = true;
      }
      have_header = true;
      continue;
    }
    if (f.size() != ncols) fail(line, fmt::format("{} values, the header has {} columns", f.size(), ncols));
    auto number = [&](const std::string& v) {
      // an empty field is an undefined value (profile_csv); "nan"/"null" as older files wrote it
      if (v.empty() || v == "nan" || v == "NaN" || v == "null") return std::numeric_limits<double>::quiet_NaN();
      double x = 0;
      const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
      if (ec != std::errc() || ptr != v.data() + v.size()) fail(line, fmt::format("'{}' is not a number", v));
      return x;
    };
    for (int c = 0; c < 9; ++c) {
      cols[c]->push_back(number(f[where[c]]));
      if (errs[c] && t.has_errors)
        errs[c]->push_back(where_err[c] >= 0 ? number(f[where_err[c]]) : std::numeric_limits<double>::quiet_NaN());
    }
  }
  if (!have_header) fail(line, "no header line");
  if (p.size() == 0) fail(line, "no data rows");
  return t;
}

std::map<std::string, double> read_summary_numbers(const std::filesystem::path& file) {
  std::map<std::string, double> v;
  std::ifstream in(file);
  if (!in) return v;
  static const std::regex entry(R"re(^\s*"([A-Za-z0-9_]+)"\s*:\s*(-?[0-9.eE+-]+)\s*,?\s*$)re");
  std::string line;
  std::smatch m;
  while (std::getline(in, line))
    if (std::regex_match(line, m, entry)) v[m[1]] = std::stod(m[2]);
  return v;
}

double get_or_nan(const std::map<std::string, double>& numbers, const std::string& key) {
  const auto it = numbers.find(key);
  return it == numbers.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
}

}  // namespace basalt::coupling
