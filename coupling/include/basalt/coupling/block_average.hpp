// Time averages with standard errors from block averaging, one sample at a time.
//
// A BlockAverager keeps, for each of n channels, the running total over all samples (for the
// reported mean) and a bounded list of block means (for the error): blocks start one sample
// long; when the list reaches `max_blocks` neighbouring blocks are merged pairwise and the block
// length doubles. Memory is therefore O(n_channels * max_blocks), whatever the run length.
//
// Errors of any function of the channel means (ratios such as u = <sum m v>/<sum m>, finite
// differences such as du/dz, ...) come from a delete-one-block jackknife at block level k
// (B = 2^k stored blocks merged per jackknife block). Block length rule (per output,
// Flyvbjerg-Petersen blocking): the blocking curve tau(B) = (s_B / s_1)^2 / 2, s_B the standard
// error at block size B, is the integrated autocorrelation time (in stored blocks) that blocks
// of size B resolve; the level used is the smallest, among those with at least
// `min_jackknife_blocks` blocks, with both
//   (i)  B >= block_factor * tau(B): blocks at least 10 integrated correlation times (5 times
//        the statistical inefficiency 2 tau): the error is then at most ~5 % low for an
//        exponentially decaying correlation;
//   (ii) B^3 > 2 N (s_B / s_1)^4 (Lee, Needs & Towler 2011; N stored blocks): a margin growing
//        as N^(1/3), needed for a slow component of small variance under fast noise, where
//        tau(B) at short blocks sees mostly the fast part and (i) alone stops too early.
// If no level satisfies both, the largest such level is used and `plateau` is false for that
// output: the run is too short for its correlation time and the error is a lower bound.
// See docs/coarse-graining-errors.md, "Standard errors".
#pragma once

#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace basalt::coupling {

struct BlockedEstimate {
  std::vector<double> value;               // f(means over all samples)
  std::vector<double> error;               // jackknife standard error at the chosen level
  std::vector<std::size_t> block_samples;  // samples per jackknife block used, per output
  std::vector<std::size_t> n_blocks;       // number of jackknife blocks used, per output
  std::vector<bool> plateau;               // the blocking criterion was met, per output
  // Integrated autocorrelation time of each output, in samples: tau(B) at the level used times
  // the samples per stored block (exact blocking estimate while every sample is stored, i.e.
  // up to max_blocks samples; an upper bound when stored blocks hold several samples).
  std::vector<double> tau_int;
};

class BlockAverager {
 public:
  using Function = std::function<std::vector<double>(std::span<const double> channel_means)>;

  explicit BlockAverager(std::size_t n_channels, std::size_t max_blocks = 512);

  void add(std::span<const double> sample);  // one value per channel

  std::size_t channels() const { return n_channels_; }
  std::size_t samples() const { return n_samples_; }
  std::size_t stored_blocks() const { return n_blocks_; }
  std::size_t samples_per_block() const { return block_length_; }
  std::vector<double> mean() const;  // over all samples added

  // Value and standard error of every output of f (f must return the same number of outputs
  // for every argument; NaN outputs give NaN errors).
  BlockedEstimate estimate(const Function& f) const;
  // The channel means themselves.
  BlockedEstimate estimate_channels() const;

  /// Everything add() has accumulated, as bytes (for checkpoints of an averaging window);
  /// restore_state() takes them back into an averager of the same channels and max_blocks and
  /// throws std::runtime_error, naming `what`, on bytes that are not such a state.
  std::string state() const;
  void restore_state(const std::string& bytes, const std::string& what);

  static constexpr std::size_t min_jackknife_blocks = 8;
  static constexpr double block_factor = 10.0;  // c of the rule B >= c tau(B)

 private:
  void merge_pairs();

  std::size_t n_channels_, max_blocks_;
  std::size_t n_samples_ = 0;
  std::vector<double> total_;    // sum over all samples
  std::vector<double> partial_;  // sum over the samples of the block being filled
  std::size_t partial_count_ = 0;
  std::size_t block_length_ = 1;  // samples per stored block
  std::vector<double> blocks_;    // n_blocks_ x n_channels_ block means, row-major
  std::size_t n_blocks_ = 0;
};

// Optional standard-error columns (DEM profiles): one vector per quantity, same length.
struct ProfileErrors {
  std::vector<double> phi, u, gammadot, T, P, tau, mu, I;
};

}  // namespace basalt::coupling
