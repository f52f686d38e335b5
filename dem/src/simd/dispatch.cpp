// Choice of the instruction set of the contact laws and the distance test at run time
// (docs/dem-force-loop.md, "Vector contact laws").
// Compiled with the build's ordinary flags: nothing here may use an instruction the CPU lacks.
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <xsimd/xsimd.hpp>

#include "../contact_law_pass.hpp"
#include "../contact_select.hpp"
#include "../kick_drift.hpp"
#include "basalt/dem/simd.hpp"

namespace basalt::dem {

namespace {

constexpr SimdLevel kLevels[] = {SimdLevel::scalar, SimdLevel::sse2, SimdLevel::avx2,
                                 SimdLevel::avx512};

// What the CPU runs. xsimd reads CPUID (8.1 reads neither the OS's register state nor, in its
// AVX test, the right leaf); GCC's __builtin_cpu_supports also checks that the OS saves the
// registers (XGETBV). A level needs both.
bool cpu_runs(SimdLevel level) {
#if defined(__x86_64__) || defined(__i386__)
  const auto x = xsimd::available_architectures();
  switch (level) {
    case SimdLevel::scalar: return true;
    case SimdLevel::sse2: return x.sse2 && __builtin_cpu_supports("sse2");
    case SimdLevel::avx2:
      return x.fma3_avx2 && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case SimdLevel::avx512:
      return x.avx512f && x.fma3_avx2 && __builtin_cpu_supports("avx512f") &&
             __builtin_cpu_supports("fma");
    case SimdLevel::automatic: return false;
  }
  return false;
#else
  return level == SimdLevel::scalar;
#endif
}

}  // namespace

const char* simd_level_name(SimdLevel level) {
  switch (level) {
    case SimdLevel::automatic: return "auto";
    case SimdLevel::scalar: return "scalar";
    case SimdLevel::sse2: return "sse2";
    case SimdLevel::avx2: return "avx2";
    case SimdLevel::avx512: return "avx512";
  }
  return "?";
}

std::optional<SimdLevel> parse_simd_level(std::string_view name) {
  for (SimdLevel l : {SimdLevel::automatic, SimdLevel::scalar, SimdLevel::sse2, SimdLevel::avx2,
                      SimdLevel::avx512})
    if (name == simd_level_name(l)) return l;
  return std::nullopt;
}

bool simd_level_compiled(SimdLevel level) {
  switch (level) {
    case SimdLevel::scalar: return true;
#if defined(BASALT_HAVE_SIMD_SSE2)
    case SimdLevel::sse2: return true;
#endif
#if defined(BASALT_HAVE_SIMD_AVX2)
    case SimdLevel::avx2: return true;
#endif
#if defined(BASALT_HAVE_SIMD_AVX512)
    case SimdLevel::avx512: return true;
#endif
    default: return false;
  }
}

bool simd_level_supported(SimdLevel level) {
  return simd_level_compiled(level) && cpu_runs(level);
}

std::vector<SimdLevel> supported_simd_levels() {
  std::vector<SimdLevel> v;
  for (SimdLevel l : kLevels)
    if (simd_level_supported(l)) v.push_back(l);
  return v;
}

namespace {
std::string supported_list() {
  std::string s;
  for (SimdLevel l : supported_simd_levels()) s += std::string(s.empty() ? "" : " ") + simd_level_name(l);
  return s;
}
}  // namespace

SimdLevel resolve_simd_level(SimdLevel requested) {
  std::string from = "RunSpec::simd";
  if (requested == SimdLevel::automatic) {
    const char* env = std::getenv("BASALT_SIMD");
    if (env && *env) {
      const std::optional<SimdLevel> l = parse_simd_level(env);
      if (!l)
        throw std::invalid_argument(std::string("BASALT_SIMD = \"") + env +
                                    "\" is not a level; one of auto, scalar, sse2, avx2, avx512");
      requested = *l;
      from = "BASALT_SIMD";
    }
  }
  if (requested == SimdLevel::automatic) return supported_simd_levels().back();
  if (!simd_level_supported(requested))
    throw std::invalid_argument(from + " = " + simd_level_name(requested) + ": " +
                                (simd_level_compiled(requested) ? "this CPU does not run it"
                                                                : "not in this build") +
                                " (it runs: " + supported_list() + ")");
  return requested;
}

std::string simd_report(SimdLevel requested) {
  return std::string("contact laws ") + simd_level_name(resolve_simd_level(requested)) +
         " (this CPU: " + supported_list() + ")";
}

namespace contact {

#if defined(BASALT_HAVE_SIMD_AVX512) && !defined(BASALT_HAVE_SIMD_AVX2)
#error "the avx512 level runs AVX2's distance test: build both"
#endif

namespace {
// f(level's tag) for a level in this build, else std::invalid_argument naming `what`.
template <class F>
decltype(auto) at_level(SimdLevel level, const char* what, F f) {
  switch (level) {
#if defined(BASALT_HAVE_SIMD_SSE2)
    case SimdLevel::sse2: return f(std::integral_constant<SimdLevel, SimdLevel::sse2>());
#endif
#if defined(BASALT_HAVE_SIMD_AVX2)
    case SimdLevel::avx2: return f(std::integral_constant<SimdLevel, SimdLevel::avx2>());
#endif
#if defined(BASALT_HAVE_SIMD_AVX512)
    case SimdLevel::avx512: return f(std::integral_constant<SimdLevel, SimdLevel::avx512>());
#endif
    case SimdLevel::scalar: return f(std::integral_constant<SimdLevel, SimdLevel::scalar>());
    default: break;
  }
  throw std::invalid_argument(std::string(what) + ": level " + simd_level_name(level) +
                              " is not in this build");
}
}  // namespace

const LawKernels& law_kernels(SimdLevel level) {
  return at_level(level, "contact laws", [](auto l) -> const LawKernels& {
    return level_kernels<decltype(l)::value>();
  });
}

// (AVX-512 runs AVX2's: select_kernels.cpp says why; a CPU that runs avx512 runs avx2, cpu_runs)
const SelectKernels& select_kernels(SimdLevel level) {
  return at_level(level, "distance test", [](auto l) -> const SelectKernels& {
    constexpr SimdLevel L = decltype(l)::value == SimdLevel::avx512 ? SimdLevel::avx2 : decltype(l)::value;
    return level_select_kernels<L>();
  });
}

}  // namespace contact

namespace kick {
// (AVX-512 runs AVX2's: drift_kernels.cpp says why)
const DriftKernels& drift_kernels(SimdLevel level) {
  return contact::at_level(level, "kick-drift", [](auto l) -> const DriftKernels& {
    constexpr SimdLevel L = decltype(l)::value == SimdLevel::avx512 ? SimdLevel::avx2 : decltype(l)::value;
    return level_drift_kernels<L>();
  });
}
}  // namespace kick

LawSums evaluate_contact_laws(SimdLevel level, const PairParams& p, ContactBatch& b,
                              std::uint32_t nc, TangentialHistory* H, double dt, bool friction,
                              bool energy, bool power) {
  if (nc > b.cap) throw std::invalid_argument("evaluate_contact_laws: nc exceeds the batch");
  const contact::LawKernels& k = contact::law_kernels(resolve_simd_level(level));
  return k.fn[friction][energy][power](p, contact::law_columns(b), nc, H, dt);
}

}  // namespace basalt::dem
