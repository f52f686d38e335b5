// Pass 1 of the force loop at the scalar level (contact_select.hpp), compiled apart from it and
// without contraction of a * b + c (dem/CMakeLists.txt) like the vector levels
// (dem/src/simd/select_kernels.cpp), and the distance test on given lists for tests and
// benchmarks (DistanceTest, basalt/dem/simd.hpp).
#include "contact_select.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace basalt::dem {

namespace contact {

namespace {
constexpr SelectKernels kScalarKernels = make_select_kernels<double>();
}  // namespace

std::uint32_t longest_list(std::span<const std::uint32_t> start) {
  std::uint32_t m = 0;
  for (std::size_t i = 0; i + 1 < start.size(); ++i) m = std::max(m, start[i + 1] - start[i]);
  return m;
}

template <>
const SelectKernels& level_select_kernels<SimdLevel::scalar>() {
  return kScalarKernels;
}

std::array<std::uint32_t, 3> block_capacities(std::span<const std::uint32_t> ff_start,
                                              std::span<const std::uint32_t> fb_start) {
  constexpr std::uint32_t kBlock = 256;
  return {std::max(kBlock, longest_list(ff_start)), std::max(kBlock / 4, longest_list(fb_start)),
          kBlock / 4};
}

}  // namespace contact

std::array<std::uint32_t, 3> distance_test_capacities(const DistanceTestInput& in) {
  return contact::block_capacities(in.ff_start, in.fb_start);
}

namespace {

// A list of N particles' candidates: start of N + 1 increasing entries, partners below `partners`,
// image codes below 9.
void check_list(const char* kind, std::size_t N, std::span<const std::uint32_t> start,
                std::span<const std::uint32_t> partner, std::span<const std::uint8_t> image,
                std::size_t partners) {
  const std::string what = std::string("DistanceTest: ") + kind + " list ";
  if (start.size() != N + 1 || start[0] != 0) throw std::invalid_argument(what + "start");
  for (std::size_t i = 0; i < N; ++i)
    if (start[i + 1] < start[i]) throw std::invalid_argument(what + "start decreases");
  if (partner.size() != start[N] || image.size() != start[N])
    throw std::invalid_argument(what + "length");
  for (std::size_t k = 0; k < partner.size(); ++k)
    if (partner[k] >= partners || image[k] >= 9) throw std::invalid_argument(what + "entry");
}

}  // namespace

DistanceTest::DistanceTest(const DistanceTestInput& in, const std::array<std::uint32_t, 3>& capacity)
    : in_(in), capacity_(capacity) {
  const std::size_t N = in.particles.size();
  check_list("flow-flow", N, in.ff_start, in.ff_partner, in.ff_image, N);
  check_list("flow-base", N, in.fb_start, in.fb_partner, in.fb_image, in.base_x.size());
  if (in.base_y.size() != in.base_x.size() || in.base_z.size() != in.base_x.size())
    throw std::invalid_argument("DistanceTest: base coordinates");
  if (capacity[0] < contact::longest_list(in.ff_start) ||
      capacity[1] < contact::longest_list(in.fb_start) || capacity[2] < 1)
    throw std::invalid_argument("DistanceTest: a capacity below the longest list");
  ff_owner_.resize(in.ff_partner.size());
  fb_owner_.resize(in.fb_partner.size());
  for (std::uint32_t i = 0; i < N; ++i) {
    std::fill(ff_owner_.begin() + in.ff_start[i], ff_owner_.begin() + in.ff_start[i + 1], i);
    std::fill(fb_owner_.begin() + in.fb_start[i], fb_owner_.begin() + in.fb_start[i + 1], i);
  }
}

void DistanceTest::run(SimdLevel level, DistanceTestState* state, bool record,
                       DistanceTestOutput& out) const {
  using namespace contact;
  const SelectKernels& kernels = select_kernels(resolve_simd_level(level));
  const DistanceTestInput& in = in_;
  const std::size_t N = in.particles.size();
  const std::size_t entries[3] = {in.ff_partner.size(), in.fb_partner.size(), N};
  if (state)
    for (int c = 0; c < 3; ++c)
      if (state->touched[c].size() != entries[c] || state->history[c].size() != entries[c])
        throw std::invalid_argument("DistanceTest: state sized unlike the lists");
  for (int c = 0; c < 3; ++c) {
    if (out.batch[c].cap != capacity_[c]) out.batch[c].reserve(capacity_[c]);
    out.touching[c] = 0;
    out.i[c].clear();
    out.k[c].clear();
  }
  out.block_end.clear();
  const ImageShifts shift = image_shifts(in.L, in.W);
  const PackedParticle* P = in.particles.data();
  auto flags = [&](int c) {
    return ContactState{state ? state->touched[c].data() : nullptr,
                        state ? state->history[c].data() : nullptr};
  };
  const SelectionPass s{
      P,
      FlowFlowContacts{P, in.ff_start.data(), in.ff_partner.data(), in.ff_image.data(), &shift, 0.0,
                       ff_owner_.data()},
      FlowBaseContacts{in.fb_start.data(), in.fb_partner.data(), in.fb_image.data(), &shift,
                       in.base_x.data(), in.base_y.data(), in.base_z.data(), in.base_radius, 0.0,
                       P, fb_owner_.data()},
      FlatWallContacts{in.wall_z, 0.0, P},
      in.flat_wall,
      selection_of(out.batch[0]),
      selection_of(out.batch[1]),
      selection_of(out.batch[2]),
      flags(0), flags(1), flags(2)};
  const SelectFn select = kernels.fn[state != nullptr];
  const std::uint32_t n_particles = static_cast<std::uint32_t>(N);
  for (std::uint32_t i = 0; i < n_particles;) {
    SelectedCounts n;
    const std::uint32_t end = select(s, i, n_particles, n);
    const std::uint32_t got[3] = {n.ff, n.fb, n.wall};
    for (int c = 0; c < 3; ++c) {
      out.touching[c] += got[c];
      if (record) {
        out.i[c].insert(out.i[c].end(), out.batch[c].i.begin(), out.batch[c].i.begin() + got[c]);
        out.k[c].insert(out.k[c].end(), out.batch[c].k.begin(), out.batch[c].k.begin() + got[c]);
      }
    }
    if (record) out.block_end.push_back(end);
    i = end;
  }
}

}  // namespace basalt::dem
