#pragma once
// The instruction set of the contact laws and the force loop's distance test (docs/dem-force-loop.md,
// "Vector contact laws"). The laws of contact_law.hpp and the distance test are compiled once per
// level (scalar, SSE2, AVX2 with FMA, AVX-512F with FMA) into every build; an Engine runs the
// level that RunSpec::simd names, or, when that is `automatic`, the one the environment variable
// BASALT_SIMD names (scalar|sse2|avx2|avx512|auto), or else the widest one this CPU runs.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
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

/// The particles and lists that the distance test (pass 1 of the force loop) reads: an engine's
/// (Engine::distance_test_input) or a test's own. particles: the flow particles (x, y, z, r are
/// read). Flow-flow: the candidates of particle i are the entries [ff_start[i], ff_start[i + 1])
/// (ff_start has one element per particle and one more), entry k's partner ff_partner[k] and
/// its periodic image code ff_image[k] = (sx + 1) + 3 (sy + 1), sx, sy in {-1, 0, 1}: the
/// separation is x_i - x_j + (sx L, sy W). Flow-base the same, partners indexing base_x, _y, _z
/// (spheres of radius base_radius). The flat wall z = wall_z, when flat_wall: one candidate per
/// particle.
struct DistanceTestInput {
  std::span<const PackedParticle> particles;
  std::span<const std::uint32_t> ff_start, ff_partner;
  std::span<const std::uint8_t> ff_image;
  std::span<const std::uint32_t> fb_start, fb_partner;
  std::span<const std::uint8_t> fb_image;
  std::span<const double> base_x, base_y, base_z;
  double base_radius = 0;
  bool flat_wall = false;
  double wall_z = 0;
  double L = 0, W = 0;
};

/// What the distance test updates with friction, by kind (0 flow-flow, 1 flow-base: one per
/// list entry; 2 the wall: one per particle): whether each candidate touched at the last test,
/// and its tangential history, cleared where a contact opened.
struct DistanceTestState {
  std::vector<std::uint8_t> touched[3];
  std::vector<TangentialHistory> history[3];
};

/// What the distance test selected, by kind as in DistanceTestState: touching[kind] contacts;
/// with `record`, the particle i[kind] and list entry k[kind] (the wall: the particle) of each,
/// in the order the force loop's batches receive them, and the particle before which each block
/// ended. The batches are kept from run to run.
struct DistanceTestOutput {
  std::size_t touching[3] = {0, 0, 0};
  std::vector<std::uint32_t> i[3], k[3];
  std::vector<std::uint32_t> block_end;
  ContactBatch batch[3];
};

/// The distance test (pass 1 of the force loop) on given lists, at a level, as the force loop
/// runs it on one thread: for tests and benchmarks.
class DistanceTest {
 public:
  /// Checks the lists (std::invalid_argument names what is wrong) and the batch capacities, by
  /// kind (each at least the longest list of its kind; distance_test_capacities gives the force
  /// loop's), and keeps views of `in`'s arrays.
  DistanceTest(const DistanceTestInput& in, const std::array<std::uint32_t, 3>& capacity);
  /// Every particle, in blocks whose batches hold `capacity` candidates; with friction (`state`
  /// not null, sized as the lists) the flags and histories are updated as the force loop does the
  /// engine's. `level` automatic resolves as resolve_simd_level does.
  void run(SimdLevel level, DistanceTestState* state, bool record, DistanceTestOutput& out) const;

 private:
  DistanceTestInput in_;
  std::array<std::uint32_t, 3> capacity_;
  std::vector<std::uint32_t> ff_owner_, fb_owner_;  // the particle of each entry
};
/// The force loop's batch capacities for these lists (it keeps larger ones from longer lists
/// before).
std::array<std::uint32_t, 3> distance_test_capacities(const DistanceTestInput& in);

}  // namespace basalt::dem
