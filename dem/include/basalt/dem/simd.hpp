#pragma once
// The instruction set of the contact laws (docs/dem.md, "Vector contact laws"). The laws of
// contact_law.hpp are compiled once per level (scalar, SSE2, AVX2 with FMA, AVX-512F with FMA)
// into every build; an Engine runs the level that RunSpec::simd names, or, when that is
// `automatic`, the one the environment variable BASALT_SIMD names (scalar|sse2|avx2|avx512|auto),
// or else the widest one this CPU runs.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "basalt/dem/contact_law.hpp"
#include "basalt/dem/force_buffers.hpp"
#include "basalt/dem/params.hpp"

namespace basalt::dem {

/// "scalar", "sse2", "avx2", "avx512" ("auto" for automatic).
const char* simd_level_name(SimdLevel level);
/// The level of a name as simd_level_name writes it; nullopt for any other string.
std::optional<SimdLevel> parse_simd_level(std::string_view name);
/// Whether the level's kernels are in this build (the vector ones: x86-64 builds).
bool simd_level_compiled(SimdLevel level);
/// Whether the level is compiled and this CPU and its operating system run it (xsimd's CPUID
/// reading and the compiler's __builtin_cpu_supports must both say so).
bool simd_level_supported(SimdLevel level);
/// The levels this process can run, scalar first.
std::vector<SimdLevel> supported_simd_levels();
/// The level an Engine with RunSpec::simd = `requested` runs (never automatic). Throws
/// std::invalid_argument for a level this process cannot run or a BASALT_SIMD it does not know.
SimdLevel resolve_simd_level(SimdLevel requested);
/// One line: the level `requested` resolves to and those this CPU runs, e.g.
/// "contact laws avx512 (this CPU: scalar sse2 avx2 avx512)".
std::string simd_report(SimdLevel requested = SimdLevel::automatic);

/// Sums of the laws over a batch (with energy only).
struct LawSums {
  double normal_damping = 0;
  double power = 0;  ///< sum of F . v over the contacts: the work rate of the contact forces on i
  TangentialEnergy tangential;
};

/// The laws (passes 3 and 4 of the force loop) over the first nc contacts of a batch at a level,
/// as the force loop calls them: reads the geometry columns, writes F_n, sqrt(R* delta),
/// sqrt(S_n m*) and (friction and mu > 0) F_t, updates the histories H[b.k[q]]. For tests and
/// benchmarks; `level` automatic resolves as resolve_simd_level does.
LawSums evaluate_contact_laws(SimdLevel level, const PairParams& p, ContactBatch& b,
                              std::uint32_t nc, TangentialHistory* H, double dt, bool friction,
                              bool energy, bool power);

}  // namespace basalt::dem
