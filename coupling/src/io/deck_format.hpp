// Number formats and seeds shared by the exported deck's data file and its input scripts
// (export_deck.cpp, deck_scripts.cpp). Internal to coupling/src/io.
#pragma once

#include <cstdint>
#include <string>

#include <fmt/format.h>

namespace basalt::coupling::deck_format {

// %.17g: the base centres must be bit-identical to basalt's after parsing.
inline std::string g17(double v) { return fmt::format("{:.17g}", v); }
inline std::string g(double v) { return fmt::format("{:.10g}", v); }

// LIGGGHTS wants prime seeds > 10000 for its templates and insertions.
inline constexpr int kSizeClasses = 11;
inline constexpr long kPrimes[] = {15485863,  15485867,  32452843,  32452867,  49979687,  49979693,
                                   67867967,  67867979,  86028121,  86028157,  104395301, 104395303};
inline long prime_seed(std::uint64_t seed) {
  auto is_prime = [](long n) {
    if (n < 2) return false;
    for (long k = 2; k * k <= n; ++k)
      if (n % k == 0) return false;
    return true;
  };
  long n = 100000 + 1000 * static_cast<long>(seed % 100000);
  while (!is_prime(n)) ++n;
  return n;
}

}  // namespace basalt::coupling::deck_format
