#include "basalt/coupling/block_average.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "basalt/dem/binary_io.hpp"

namespace basalt::coupling {

BlockAverager::BlockAverager(std::size_t n_channels, std::size_t max_blocks)
    : n_channels_(n_channels),
      max_blocks_(max_blocks),
      total_(n_channels, 0.0),
      partial_(n_channels, 0.0) {
  if (n_channels == 0) throw std::invalid_argument("BlockAverager: no channels");
  if (max_blocks < 2 * min_jackknife_blocks || max_blocks % 2 != 0)
    throw std::invalid_argument("BlockAverager: max_blocks must be even and >= 16");
  blocks_.reserve(max_blocks * n_channels);
}

void BlockAverager::add(std::span<const double> sample) {
  if (sample.size() != n_channels_)
    throw std::invalid_argument("BlockAverager::add: wrong number of channels");
  for (std::size_t c = 0; c < n_channels_; ++c) {
    total_[c] += sample[c];
    partial_[c] += sample[c];
  }
  ++n_samples_;
  if (++partial_count_ < block_length_) return;
  // The block is complete: store its mean.
  const double inv = 1.0 / static_cast<double>(block_length_);
  for (std::size_t c = 0; c < n_channels_; ++c) {
    blocks_.push_back(partial_[c] * inv);
    partial_[c] = 0.0;
  }
  partial_count_ = 0;
  if (++n_blocks_ == max_blocks_) merge_pairs();
}

std::string BlockAverager::state() const {
  dem::detail::Writer w;
  w.pod(static_cast<std::uint64_t>(n_channels_));
  w.pod(static_cast<std::uint64_t>(max_blocks_));
  w.pod(static_cast<std::uint64_t>(n_samples_));
  w.pod(static_cast<std::uint64_t>(partial_count_));
  w.pod(static_cast<std::uint64_t>(block_length_));
  w.pod(static_cast<std::uint64_t>(n_blocks_));
  w.vec(total_);
  w.vec(partial_);
  w.vec(blocks_);
  return std::move(w.buf);
}

void BlockAverager::restore_state(const std::string& bytes, const std::string& what) {
  dem::detail::Reader r;
  r.buf = bytes;
  r.path = what;
  const auto channels = r.pod<std::uint64_t>(), max_blocks = r.pod<std::uint64_t>();
  const auto samples = r.pod<std::uint64_t>(), partial_count = r.pod<std::uint64_t>();
  const auto block_length = r.pod<std::uint64_t>(), n_blocks = r.pod<std::uint64_t>();
  std::vector<double> total, partial, blocks;
  r.vec(total);
  r.vec(partial);
  r.vec(blocks);
  // The invariants add() keeps: every stored block holds block_length samples (a power of two),
  // the partial block fewer.
  const bool ok = r.at_end() && channels == n_channels_ && max_blocks == max_blocks_ &&
                  total.size() == n_channels_ && partial.size() == n_channels_ &&
                  n_blocks < max_blocks_ && blocks.size() == n_blocks * n_channels_ &&
                  block_length > 0 && (block_length & (block_length - 1)) == 0 &&
                  partial_count < block_length && samples == n_blocks * block_length + partial_count;
  if (!ok) throw std::runtime_error(what + ": the stored averaging state does not fit this averager");
  n_samples_ = samples;
  partial_count_ = partial_count;
  block_length_ = block_length;
  n_blocks_ = n_blocks;
  total_ = std::move(total);
  partial_ = std::move(partial);
  blocks_ = std::move(blocks);
  blocks_.reserve(max_blocks_ * n_channels_);
}

// Neighbouring blocks are averaged pairwise; every later block is twice as long, so the stored
// blocks always hold equal numbers of samples.
void BlockAverager::merge_pairs() {
  const std::size_t half = n_blocks_ / 2;
  for (std::size_t b = 0; b < half; ++b)
    for (std::size_t c = 0; c < n_channels_; ++c)
      blocks_[b * n_channels_ + c] =
          0.5 * (blocks_[2 * b * n_channels_ + c] + blocks_[(2 * b + 1) * n_channels_ + c]);
  blocks_.resize(half * n_channels_);
  n_blocks_ = half;
  block_length_ *= 2;
}

std::vector<double> BlockAverager::mean() const {
  std::vector<double> m(n_channels_, std::numeric_limits<double>::quiet_NaN());
  if (n_samples_ == 0) return m;
  for (std::size_t c = 0; c < n_channels_; ++c) m[c] = total_[c] / static_cast<double>(n_samples_);
  return m;
}

namespace {
// Delete-one-block jackknife standard errors of f at one grouping of the stored blocks.
std::vector<double> jackknife_errors(const BlockAverager::Function& f,
                                     const std::vector<double>& blocks, std::size_t n_channels,
                                     std::size_t group, std::size_t n_groups,
                                     std::size_t n_outputs) {
  std::vector<double> group_mean(n_groups * n_channels, 0.0), sum(n_channels, 0.0);
  for (std::size_t g = 0; g < n_groups; ++g)
    for (std::size_t b = g * group; b < (g + 1) * group; ++b)
      for (std::size_t c = 0; c < n_channels; ++c)
        group_mean[g * n_channels + c] += blocks[b * n_channels + c] / static_cast<double>(group);
  for (std::size_t g = 0; g < n_groups; ++g)
    for (std::size_t c = 0; c < n_channels; ++c) sum[c] += group_mean[g * n_channels + c];

  std::vector<std::vector<double>> loo(n_groups);
  std::vector<double> leave_one_out(n_channels);
  const double inv = 1.0 / static_cast<double>(n_groups - 1);
  for (std::size_t g = 0; g < n_groups; ++g) {
    for (std::size_t c = 0; c < n_channels; ++c)
      leave_one_out[c] = (sum[c] - group_mean[g * n_channels + c]) * inv;
    loo[g] = f(leave_one_out);
    if (loo[g].size() != n_outputs)
      throw std::logic_error("BlockAverager: function output size changed");
  }
  std::vector<double> err(n_outputs, 0.0);
  const double n = static_cast<double>(n_groups);
  for (std::size_t o = 0; o < n_outputs; ++o) {
    double m = 0.0;
    for (std::size_t g = 0; g < n_groups; ++g) m += loo[g][o];
    m /= n;
    double ss = 0.0;
    for (std::size_t g = 0; g < n_groups; ++g) ss += (loo[g][o] - m) * (loo[g][o] - m);
    err[o] = std::sqrt((n - 1.0) / n * ss);  // jackknife variance (n-1)/n sum (f_j - f_.)^2
  }
  return err;
}
}  // namespace

BlockedEstimate BlockAverager::estimate(const Function& f) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  BlockedEstimate e;
  e.value = f(mean());
  const std::size_t n_out = e.value.size();
  e.error.assign(n_out, nan);
  e.block_samples.assign(n_out, 0);
  e.n_blocks.assign(n_out, 0);
  e.plateau.assign(n_out, false);
  e.tau_int.assign(n_out, nan);
  if (n_blocks_ < 2) return e;

  // Standard errors at every level that still has enough jackknife blocks (level 0 always).
  std::vector<std::vector<double>> se;
  std::vector<std::size_t> groups;
  for (std::size_t g = 1; g == 1 || n_blocks_ / g >= min_jackknife_blocks; g *= 2) {
    se.push_back(jackknife_errors(f, blocks_, n_channels_, g, n_blocks_ / g, n_out));
    groups.push_back(g);
  }
  for (std::size_t o = 0; o < n_out; ++o) {
    std::size_t chosen = se.size() - 1;
    bool plateau = false;
    const double s0 = se[0][o];
    if (s0 == 0.0) {
      chosen = 0;
      plateau = true;
    } else if (std::isfinite(s0)) {
      // Smallest level whose blocks (i) are at least block_factor times the integrated
      // correlation time that blocks of that length measure, tau(B) = (s_B/s_1)^2/2, and
      // (ii) satisfy the Lee, Needs & Towler (2011) criterion B^3 > 2 N (s_B/s_1)^4, whose
      // margin grows as N^(1/3): it also covers a slow component of small variance under fast
      // noise, for which (i) alone stops early (tau(B) is then dominated by the fast part).
      const double N = static_cast<double>(n_blocks_);
      for (std::size_t k = 0; k < se.size(); ++k) {
        const double B = static_cast<double>(groups[k]);
        const double ratio = se[k][o] / s0, r2 = ratio * ratio;
        if (B >= block_factor * 0.5 * r2 && B * B * B > 2.0 * N * r2 * r2) {
          chosen = k;
          plateau = true;
          break;
        }
      }
    }
    e.error[o] = std::isfinite(e.value[o]) ? se[chosen][o] : nan;
    e.block_samples[o] = groups[chosen] * block_length_;
    e.n_blocks[o] = n_blocks_ / groups[chosen];
    e.plateau[o] = plateau;
    const double ratio = s0 > 0.0 ? se[chosen][o] / s0 : 1.0;
    e.tau_int[o] = std::isfinite(e.error[o]) ? 0.5 * ratio * ratio * static_cast<double>(block_length_) : nan;
  }
  return e;
}

BlockedEstimate BlockAverager::estimate_channels() const {
  return estimate([](std::span<const double> m) { return std::vector<double>(m.begin(), m.end()); });
}

}  // namespace basalt::coupling
