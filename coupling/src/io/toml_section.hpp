#pragma once
// Reading TOML input files the way every basalt file is read (chute cases, depth-averaged scenes,
// sweeps):
// one table at a time through a Section, whose every typed read and every refusal forms the
// message the same way: file, line, dotted key, the value as written, and what is allowed
// (CaseError), with a "did you mean" for unknown keys. Internal to coupling/src.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "basalt/coupling/case.hpp"

namespace basalt::coupling::toml_input {

// ---- "did you mean" ------------------------------------------------------------------------

inline std::size_t edit_distance(std::string_view a, std::string_view b) {
  // Levenshtein, case-insensitive (a user who writes Theta_deg means theta_deg).
  auto lower = [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); };
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t subst = prev[j - 1] + (lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, subst});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

// The closest known name, when it is close enough to be a likely typo or a truncation.
inline std::optional<std::string_view> closest(std::string_view word,
                                        std::initializer_list<std::string_view> known) {
  std::optional<std::string_view> best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (auto k : known) {
    const std::size_t dist = edit_distance(word, k);
    const bool prefix = std::min(word.size(), k.size()) >= 3 &&
                        (k.starts_with(word) || word.starts_with(k));
    const bool near = dist <= 2 || dist * 3 <= std::max(word.size(), k.size());
    if ((near || prefix) && dist < best_d && dist < std::max(word.size(), k.size())) {
      best = k;
      best_d = dist;
    }
  }
  return best;
}

inline std::string join(std::initializer_list<std::string_view> names) {
  std::string s;
  for (auto n : names) {
    if (!s.empty()) s += ", ";
    s += n;
  }
  return s;
}

// ---- the document and its sections ---------------------------------------------------------

inline int line_of(const toml::source_region& r) { return static_cast<int>(r.begin.line); }

struct Doc {
  std::string file;
  std::vector<std::string> lines;  // the text, for quoting values exactly as written

  // The value as the file wrote it (a one-line value), else a normalised rendering.
  std::string quote(const toml::node& n) const {
    const auto& r = n.source();
    if (r.begin.line > 0 && r.begin.line == r.end.line && r.begin.line <= lines.size() &&
        r.end.column > r.begin.column && !n.is_table()) {
      const std::string& l = lines[r.begin.line - 1];
      const std::size_t b = r.begin.column - 1, e = std::min<std::size_t>(r.end.column - 1, l.size());
      if (b < e) {
        std::string s = l.substr(b, e - b);
        while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.pop_back();
        if (!s.empty()) return s;
      }
    }
    return render(n);
  }

  static std::string render(const toml::node& n) {
    switch (n.type()) {
      case toml::node_type::string: return fmt::format("\"{}\"", n.as_string()->get());
      case toml::node_type::integer: return fmt::format("{}", n.as_integer()->get());
      case toml::node_type::floating_point: {
        const double x = n.as_floating_point()->get();
        if (std::isnan(x)) return "nan";
        if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
        return fmt::format("{}", x);
      }
      case toml::node_type::boolean: return n.as_boolean()->get() ? "true" : "false";
      case toml::node_type::array: {
        std::string s = "[";
        for (const auto& e : *n.as_array()) s += (s.size() > 1 ? ", " : "") + render(e);
        return s + "]";
      }
      case toml::node_type::table: return "(table)";
      default: return "(date/time)";
    }
  }
};

inline std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::array: return "an array";
    case toml::node_type::table: return "a table";
    default: return "a date/time";
  }
}

// One table of the file with its dotted path. All reads and all failures go through it, so every
// message is formed the same way.
class Section {
 public:
  Section(const Doc& doc, const toml::table* t, std::string path, int line)
      : doc_(&doc), t_(t), path_(std::move(path)), line_(line) {}

  bool present() const { return t_ != nullptr; }
  int line() const { return line_; }
  const std::string& file() const { return doc_->file; }
  std::string dotted(std::string_view key) const {
    return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
  }
  const toml::node* find(std::string_view key) const { return t_ ? t_->get(key) : nullptr; }
  bool has(std::string_view key) const { return find(key) != nullptr; }
  int line_of_key(std::string_view key) const {
    const toml::node* n = find(key);
    const int l = n ? line_of(n->source()) : 0;
    return l > 0 ? l : line_;
  }

  [[noreturn]] void fail(std::string_view key, const std::string& problem) const {
    const toml::node* n = find(key);
    throw CaseError(doc_->file, line_of_key(key), 0, dotted(key), n ? doc_->quote(*n) : "(missing)",
                    problem);
  }
  [[noreturn]] void fail_missing(std::string_view key, const std::string& what) const {
    throw CaseError(doc_->file, line_, 0, dotted(key), "(missing)",
                    fmt::format("required: {}", what));
  }
  // One element of the array `key`, refused at its own line with the element as written.
  [[noreturn]] void fail_element(std::string_view key, const toml::node& element,
                                 const std::string& problem) const {
    const int l = line_of(element.source());
    throw CaseError(doc_->file, l > 0 ? l : line_of_key(key), 0, dotted(key), doc_->quote(element), problem);
  }
  // A value described rather than quoted (an array too long to show); an empty key names this
  // section itself, at its own line.
  [[noreturn]] void fail_described(std::string_view key, const std::string& described,
                                   const std::string& problem) const {
    throw CaseError(doc_->file, key.empty() ? line_ : line_of_key(key), 0,
                    key.empty() ? path_ : dotted(key), described, problem);
  }
  // A value that is not in the file (a default) but is the one at fault.
  [[noreturn]] void fail_default(std::string_view key, const std::string& shown, int line,
                                 const std::string& problem) const {
    throw CaseError(doc_->file, line, 0, dotted(key), shown + " (default)", problem);
  }

  // Refuses every key not in `known`, suggesting the closest known one.
  void only(std::initializer_list<std::string_view> known) const {
    if (!t_) return;
    for (const auto& [k, v] : *t_) {
      const std::string_view name = k.str();
      if (std::find(known.begin(), known.end(), name) != known.end()) continue;
      std::string problem = path_.empty() ? std::string("unknown key at the top level")
                                          : fmt::format("unknown key in [{}]", path_);
      if (auto s = closest(name, known)) problem += fmt::format("; did you mean '{}'?", dotted(*s));
      problem += fmt::format(" (allowed: {})", join(known));
      int l = line_of(k.source());
      if (l <= 0) l = line_of(v.source());
      throw CaseError(doc_->file, l > 0 ? l : line_, 0, dotted(name), doc_->quote(v), problem);
    }
  }

  // ---- typed reads (nullopt when absent) ----
  std::optional<double> number(std::string_view key) const {
    const toml::node* n = find(key);
    if (!n) return std::nullopt;
    double x = 0;
    if (const std::string why = number_problem(*n, x); !why.empty()) fail(key, why);
    return x;
  }
  // An element of the array `key` read as number(key) reads a value.
  double number_element(std::string_view key, const toml::node& element) const {
    double x = 0;
    if (const std::string why = number_problem(element, x); !why.empty()) fail_element(key, element, why);
    return x;
  }
  std::optional<std::int64_t> integer(std::string_view key) const {
    const toml::node* n = find(key);
    if (!n) return std::nullopt;
    if (auto i = n->as_integer()) return i->get();
    fail(key, fmt::format("must be an integer, got {}", type_name(*n)));
  }
  std::optional<std::string> string(std::string_view key) const {
    const toml::node* n = find(key);
    if (!n) return std::nullopt;
    if (auto s = n->as_string()) return s->get();
    fail(key, fmt::format("must be a string, got {}", type_name(*n)));
  }
  std::optional<bool> boolean(std::string_view key) const {
    const toml::node* n = find(key);
    if (!n) return std::nullopt;
    if (auto b = n->as_boolean()) return b->get();
    fail(key, fmt::format("must be a boolean (true or false), got {}", type_name(*n)));
  }
  const toml::array* array(std::string_view key, const std::string& of_what) const {
    const toml::node* n = find(key);
    if (!n) return nullptr;
    if (auto a = n->as_array()) return a;
    fail(key, fmt::format("must be an array of {}, got {}", of_what, type_name(*n)));
  }

  double required_number(std::string_view key, const std::string& what) const {
    if (auto x = number(key)) return *x;
    fail_missing(key, what);
  }
  double number_or(std::string_view key, double fallback) const { return number(key).value_or(fallback); }

  // A sub-table; `required` tables that are absent are refused here.
  Section table(std::string_view key, bool required, const std::string& what) const {
    const toml::node* n = find(key);
    if (!n) {
      if (required) fail_missing(key, what);
      return Section(*doc_, nullptr, dotted(key), line_);
    }
    const toml::table* t = n->as_table();
    if (!t) fail(key, fmt::format("must be a table [{}], got {}", dotted(key), type_name(*n)));
    int l = line_of(t->source());
    if (l <= 0 && !t->empty()) l = line_of(t->cbegin()->second.source());  // implicit table
    return Section(*doc_, t, dotted(key), l > 0 ? l : line_);
  }
  // The tables of a required, non-empty array of tables ([[key]]), each with its index.
  std::vector<Section> tables(std::string_view key, const std::string& what) const {
    const toml::node* n = find(key);
    if (!n) fail_missing(key, what);
    const toml::array* a = n->as_array();
    if (!a || a->empty()) fail(key, "must be a non-empty array of tables [[" + dotted(key) + "]]");
    std::vector<Section> out;
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::table* t = a->get(i)->as_table();
      if (!t) fail(key, "must be an array of tables [[" + dotted(key) + "]]");
      const int l = line_of(t->source());
      out.emplace_back(*doc_, t, fmt::format("{}[{}]", dotted(key), i), l > 0 ? l : line_);
    }
    return out;
  }

 private:
  // Sets x to the finite number n holds (an integer is a fine float), else says why it cannot.
  static std::string number_problem(const toml::node& n, double& x) {
    if (auto i = n.as_integer()) {
      x = static_cast<double>(i->get());
    } else if (auto f = n.as_floating_point()) {
      x = f->get();
    } else {
      return fmt::format("must be a number, got {}", type_name(n));
    }
    return std::isfinite(x) ? std::string() : std::string("must be a finite number");
  }

  const Doc* doc_;
  const toml::table* t_;
  std::string path_;
  int line_;
};

// ---- range checks, each with the words the message needs ----------------------------------

inline double positive(const Section& s, std::string_view key, double x, std::string_view unit = "") {
  if (!(x > 0)) s.fail(key, fmt::format("must be > 0{}", unit.empty() ? "" : fmt::format(" ({})", unit)));
  return x;
}
inline double non_negative(const Section& s, std::string_view key, double x, std::string_view why = "") {
  if (!(x >= 0)) s.fail(key, fmt::format("must be >= 0{}", why));
  return x;
}

// An integer in [lo, hi]; any other value, of another type too, is refused with `what`, which
// says so.
inline std::int64_t integer_in(const Section& s, std::string_view key, std::int64_t lo, std::int64_t hi,
                               const std::string& what) {
  const toml::node* n = s.find(key);
  const auto* i = n ? n->as_integer() : nullptr;
  if (!i || i->get() < lo || i->get() > hi) s.fail(key, what);
  return i->get();
}

// The text of an input file, or a CaseError naming it when it cannot be opened or read.
inline std::string read_input_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CaseError(path, 0, 0, "", "", "cannot open the case file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw CaseError(path, 0, 0, "", "", "cannot read the case file");
  return text.str();
}

// The TOML document of a file, or a CaseError at the syntax error's line and column.
inline toml::table parse_document(std::string_view text, const std::string& source_name) {
  try {
    return toml::parse(text, std::string_view(source_name));
  } catch (const toml::parse_error& e) {
    throw CaseError(source_name, static_cast<int>(e.source().begin.line),
                    static_cast<int>(e.source().begin.column), "", "",
                    fmt::format("TOML syntax error: {}", e.description()));
  }
}

inline std::vector<std::string> split_lines(std::string_view text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) {
      lines.emplace_back(text.substr(start));
      break;
    }
    lines.emplace_back(text.substr(start, end - start));
    start = end + 1;
  }
  return lines;
}

}  // namespace basalt::coupling::toml_input
