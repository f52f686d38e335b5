// The closure table as a file (shallow_closure.hpp; docs/shallow-closures.md, "Closures from the
// column"): written as CSV with its provenance, and read back with every line checked.
#include "basalt/continuum/shallow_closure.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>

#include "shallow_closure_internal.hpp"

namespace basalt::continuum::shallow {

namespace {
constexpr const char* kHeader = "R_a,h_over_d,s,theta_deg,u_mean,u_b,u_s,alpha,K";
constexpr const char* kColumns[] = {"R_a", "h_over_d", "s", "theta_deg", "u_mean", "u_b", "u_s", "alpha", "K"};
}  // namespace

std::string closure_table_csv(const ClosureTable& t) {
  std::string out;
  for (const auto& [key, value] : t.provenance) {
    std::string v = value;
    std::replace(v.begin(), v.end(), '\n', ' ');
    out.append("# ").append(key).append(": ").append(v).append("\n");
  }
  out += std::string(kHeader) + "\n";
  for (const ClosureBlock& b : t.blocks)
    for (const ClosureRow& r : b.rows)
      for (std::size_t k = 0; k < t.s.size(); ++k) {
        const double v[] = {b.R_a, r.h, t.s[k], r.theta_deg[k], r.u_mean[k], r.u_b[k], r.u_s[k], r.alpha[k], r.K[k]};
        for (std::size_t c = 0; c < 9; ++c) {
          if (!std::isfinite(v[c]))  // never write a NaN: a table with one is a failed tabulation
            throw std::runtime_error(std::string("closure table: ") + kColumns[c] + " is not finite at R_a = " +
                                     num(b.R_a) + ", h = " + num(r.h));
          if (c) out += ',';  // (appended apart: "," + num() trips GCC 12's -Wrestrict)
          out += num(v[c]);
        }
        out += "\n";
      }
  return out;
}

ClosureTable parse_closure_table(std::string_view text, const std::string& source) {
  ClosureTable t;
  std::istringstream in{std::string(text)};
  std::string line;
  int line_no = 0;
  bool header = false;
  std::size_t k = 0;  // the node of the current row
  auto fail = [&](const std::string& column, const std::string& value, const std::string& problem) {
    throw ClosureTableError(source + ":" + std::to_string(line_no) + ": " + column +
                            (value.empty() ? "" : " = " + value) + ": " + problem);
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line[0] == '#') {
      const auto colon = line.find(": ");
      if (!header && colon != std::string::npos && line.size() > 2)
        t.provenance.emplace_back(line.substr(2, colon - 2), line.substr(colon + 2));
      continue;
    }
    if (!header) {
      if (line != kHeader) fail("header", line, std::string("must be ") + kHeader);
      header = true;
      continue;
    }
    std::vector<std::string> cells;
    for (std::size_t pos = 0;;) {
      const std::size_t comma = line.find(',', pos);
      cells.push_back(line.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos));
      if (comma == std::string::npos) break;
      pos = comma + 1;
    }
    if (cells.size() != 9)
      fail("line", "", "has " + std::to_string(cells.size()) + " columns, needs 9 (" + std::string(kHeader) + ")");
    double v[9];
    for (std::size_t c = 0; c < 9; ++c) {
      const std::string& cell = cells[c];
      char* end = nullptr;
      v[c] = std::strtod(cell.c_str(), &end);
      if (cell.empty() || end != cell.c_str() + cell.size()) fail(kColumns[c], cell, "must be a number");
      if (!std::isfinite(v[c])) fail(kColumns[c], cell, "must be a finite number");
    }
    const double R_a = v[0], h = v[1], s = v[2];
    const bool new_block = t.blocks.empty() || R_a != t.blocks.back().R_a;
    const bool new_row = new_block || h != t.blocks.back().rows.back().h;
    if (new_row) {
      if (!t.blocks.empty() && k != t.s.size())
        fail("s", num(s), "the previous row (R_a, h) ends before s = 1: every row has the nodes of the first");
      k = 0;
      if (new_block) {
        if (!(R_a >= 0 && R_a <= 1)) fail("R_a", num(R_a), "must lie in [0, 1]");
        if (!t.blocks.empty() && !(R_a > t.blocks.back().R_a))
          fail("R_a", num(R_a), "blocks must come in increasing R_a");
        t.blocks.push_back({R_a, {}});
      } else if (!(h > t.blocks.back().rows.back().h)) {
        fail("h_over_d", num(h), "rows of a block must come in increasing h");
      }
      if (!(h > 0)) fail("h_over_d", num(h), "must be > 0");
      t.blocks.back().rows.push_back({h, {}, {}, {}, {}, {}, {}});
    }
    if (t.blocks.size() == 1 && t.blocks[0].rows.size() == 1) {  // the first row defines s
      if (!(t.s.empty() ? s == 0 : s > t.s.back()) || s > 1)
        fail("s", num(s), "the first row's s must increase from 0 to 1");
      t.s.push_back(s);
    } else if (k >= t.s.size() || s != t.s[k]) {
      fail("s", num(s), "every row must have the s nodes of the first row (" + list(t.s) + ")");
    }
    ClosureRow& r = t.blocks.back().rows.back();
    if (!r.theta_deg.empty() && !(v[3] > r.theta_deg.back())) fail("theta_deg", num(v[3]), "must increase along a row");
    if (!r.u_mean.empty() && !(v[4] > r.u_mean.back()))
      fail("u_mean", num(v[4]), "must increase along a row (mu_b(u_mean) is a function)");
    if (!(v[3] > 0 && v[3] < 90)) fail("theta_deg", num(v[3]), "must lie in (0, 90)");
    if (!(v[4] >= 0)) fail("u_mean", num(v[4]), "must be >= 0");
    if (!(v[7] >= 1 - 1e-9 && v[7] <= 2)) fail("alpha", num(v[7]), "must lie in [1, 2] (<u^2>/u_mean^2)");
    if (!(v[8] > 0)) fail("K", num(v[8]), "must be > 0");
    r.theta_deg.push_back(v[3]);
    r.u_mean.push_back(v[4]);
    r.u_b.push_back(v[5]);
    r.u_s.push_back(v[6]);
    r.alpha.push_back(v[7]);
    r.K.push_back(v[8]);
    ++k;
  }
  if (!header) fail("header", "", std::string("missing: the file has no line ") + kHeader);
  if (t.blocks.empty()) fail("rows", "", "the table has no rows");
  if (t.s.size() < 2 || t.s.back() != 1) fail("s", "", "the rows must run from s = 0 to s = 1");
  if (k != t.s.size()) fail("s", "", "the last row ends before s = 1");
  return t;
}

}  // namespace basalt::continuum::shallow
