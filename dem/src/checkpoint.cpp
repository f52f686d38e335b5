// Binary checkpoints of the Engine: everything the next step depends on (state, forces, lists,
// histories, reference positions, counters, ledger), so that a resumed single-thread run
// continues bitwise identically. Written atomically: temp file, fsync, rename, fsync(dir).
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <type_traits>
#include <array>

#include "basalt/dem/engine.hpp"
#include "basalt/dem/binary_io.hpp"

namespace basalt::dem {

namespace {

constexpr char kMagic[8] = {'B', 'S', 'L', 'T', 'D', 'E', 'M', '1'};
// Version 3 appends the extension bytes of the layer above (Simulation's protocol state) to
// version 2's engine state; version 4 adds the contact records of the last step when it
// recorded them (a sample owed by a checkpoint written inside a sampling step needs them)
// and closes the file with a checksum of everything before it. Versions 2 and 3 are still
// read (without an extension, without records, without a checksum).
constexpr std::uint32_t kVersion = 4;
constexpr std::uint32_t kOldestReadable = 2;

using detail::Reader;
using detail::Writer;

}  // namespace

namespace detail {

void check_seal(Reader& r) {
  std::uint64_t stored = 0;
  r.need(sizeof(stored));
  const std::size_t body = r.buf.size() - sizeof(stored);
  std::memcpy(&stored, r.buf.data() + body, sizeof(stored));
  if (body < r.pos || stored != checksum(r.buf.data(), body))
    throw std::runtime_error("checkpoint " + r.path + " is corrupted (its checksum does not match its "
                             "contents): it was damaged or cut short after it was written");
  r.buf.resize(body);
}

Reader read_checkpoint_file(const std::string& path) {
  Reader r;
  r.path = path;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open checkpoint " + path);
  r.buf.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return r;
}

void write_atomically(const std::string& path, const std::string& data, const char* what) {
  // The temporary name carries the process id: two processes never write the same one.
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const auto fail = [&](const char* doing, int err) {
    ::unlink(tmp.c_str());
    throw std::runtime_error(std::string("cannot ") + doing + " " + what + " " + tmp + ": " + std::strerror(err));
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) fail("write", errno);
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t w = ::write(fd, data.data() + done, data.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      fail("write", err);
    }
    done += static_cast<std::size_t>(w);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    fail("flush", err);
  }
  if (::close(fd) != 0) fail("flush", errno);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + std::strerror(err));
  }
  // make the rename itself durable
  auto dir = std::filesystem::absolute(path).parent_path();
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

}  // namespace detail

void Engine::save_checkpoint(const std::string& path) const {
  Writer w;
  w.buf.append(kMagic, sizeof(kMagic));
  w.pod(kVersion);
  // identity of the scene (checked on load)
  w.pod(L_); w.pod(W_); w.pod(run_.dt); w.pod(static_cast<std::uint64_t>(base_.size()));
  w.pod(flat_wall_);
  for (const auto& p : pair_) { w.pod(p.E_star); w.pod(p.c_n); w.pod(p.mu); }
  // dynamic state
  w.pod(time_); w.pod(step_); w.pod(next_id_);
  w.pod(std::array<double, 3>{g_[0], g_[1], g_[2]}); w.pod(rebuild_count_);
  w.pod(lists_valid_); w.pod(forces_valid_);
  for (const auto* v : checkpoint_arrays(*this)) w.vec(*v);
  w.vec(id_);
  w.vec(wall_hist_);
  w.vec(ff_start_); w.vec(ff_j_); w.vec(ff_hist_);
  w.vec(fb_start_); w.vec(fb_j_); w.vec(fb_hist_);
  w.vec(thread_begin_);
  w.pod(threads_eff_);
  w.pod(ledger_);
  w.vec(base_.x); w.vec(base_.y); w.vec(base_.z); w.pod(base_.radius);
  w.vec(contacts_);
  // The layer above stores its protocol state here, so that interval, signal and failure
  // checkpoints written from inside step() carry it too.
  w.str(checkpoint_extension_provider_ ? checkpoint_extension_provider_() : std::string());
  detail::seal(w);
  detail::write_atomically(path, w.buf, "checkpoint");
}

void Engine::load_checkpoint(const std::string& path) {
  Reader r = detail::read_checkpoint_file(path);
  r.need(sizeof(kMagic));
  if (std::memcmp(r.buf.data(), kMagic, sizeof(kMagic)) != 0)
    throw std::runtime_error(path + " is not a basalt DEM checkpoint");
  r.pos = sizeof(kMagic);
  const auto version = r.pod<std::uint32_t>();
  if (version < kOldestReadable || version > kVersion)
    throw std::runtime_error("checkpoint " + path + " has format version " + std::to_string(version) +
                             "; this basalt reads versions " + std::to_string(kOldestReadable) +
                             " to " + std::to_string(kVersion));
  if (version >= 4) detail::check_seal(r);
  const double L = r.pod<double>(), W = r.pod<double>(), dt = r.pod<double>();
  const auto nb = r.pod<std::uint64_t>();
  const bool flat = r.pod<bool>();
  bool same = L == L_ && W == W_ && dt == run_.dt && nb == base_.size() && flat == flat_wall_;
  for (const auto& p : pair_) {
    const double E = r.pod<double>(), c = r.pod<double>(), mu = r.pod<double>();
    same = same && E == p.E_star && c == p.c_n && mu == p.mu;
  }
  if (!same)
    throw std::runtime_error("checkpoint " + path +
                             " was written for a different scene (box, dt, base or materials)");
  time_ = r.pod<double>();
  step_ = r.pod<std::uint64_t>();
  next_id_ = r.pod<std::uint32_t>();
  const auto g = r.pod<std::array<double, 3>>();
  g_[0] = g[0]; g_[1] = g[1]; g_[2] = g[2];
  rebuild_count_ = r.pod<std::uint64_t>();
  lists_valid_ = r.pod<bool>();
  forces_valid_ = r.pod<bool>();
  for (auto* v : checkpoint_arrays(*this)) r.vec(*v);
  r.vec(id_);
  r.vec(wall_hist_);
  r.vec(ff_start_); r.vec(ff_j_); r.vec(ff_hist_);
  r.vec(fb_start_); r.vec(fb_j_); r.vec(fb_hist_);
  r.vec(thread_begin_);
  threads_eff_ = r.pod<int>();
  ghosts_valid_ = false;
  ledger_ = r.pod<EnergyLedger>();
  r.vec(base_.x); r.vec(base_.y); r.vec(base_.z);
  base_.radius = r.pod<double>();
  if (version >= 4) r.vec(contacts_);
  else contacts_.clear();
  // version 2 had no protocol state: the layer above sees an empty extension
  loaded_checkpoint_extension_ = version >= 3 ? r.str() : std::string();
  if (!r.at_end())
    throw std::runtime_error("checkpoint " + path + " has " + std::to_string(r.buf.size() - r.pos) +
                             " trailing bytes after its end: it is not a basalt checkpoint of version " +
                             std::to_string(version));
  checkpoint_version_ = version;
  check_loaded_state(path);
  refresh_jdata();  // predicted velocities are rebuilt from the state by the next step
  // the thread partition belongs to the thread count that wrote it
  if (threads_eff_ > run_.threads) lists_valid_ = false;
}

namespace {

// A compressed-row list (start offsets per particle, then entries): the offsets start at 0,
// never decrease and end at the entry count, and every entry indexes one of `targets`.
bool valid_rows(const std::vector<std::uint32_t>& start, const std::vector<std::uint32_t>& j,
                std::size_t rows, std::size_t targets) {
  if (start.empty()) return j.empty();  // no list built yet
  if (start.size() != rows + 1 || start.front() != 0 || start.back() != j.size()) return false;
  for (std::size_t i = 0; i + 1 < start.size(); ++i)
    if (start[i] > start[i + 1]) return false;
  for (auto k : j)
    if (k >= targets) return false;
  return true;
}

template <class T>
bool all_finite(const T* p, std::size_t n) {
  static_assert(std::is_trivially_copyable_v<T> && sizeof(T) % sizeof(double) == 0);
  const std::size_t m = n * sizeof(T) / sizeof(double);
  for (std::size_t k = 0; k < m; ++k) {
    double v;
    std::memcpy(&v, reinterpret_cast<const char*>(p) + k * sizeof(double), sizeof(double));
    if (!std::isfinite(v)) return false;
  }
  return true;
}

}  // namespace

// What the next steps index with or divide by; a file that passes may still hold a state that
// the physics checks of step() then stop (an overlap beyond bound, a particle lost).
void Engine::check_loaded_state(const std::string& path) const {
  const std::size_t N = x_.size(), nb = base_.x.size();
  const auto refuse = [&](const std::string& what) {
    throw std::runtime_error("checkpoint " + path + " is corrupted: " + what);
  };
  for (const auto* v : checkpoint_arrays(*this)) {
    if (v->size() != N) refuse("per-particle arrays of different lengths");
    if (!all_finite(v->data(), N)) refuse("a non-finite particle value");
  }
  if (id_.size() != N || wall_hist_.size() != N) refuse("per-particle arrays of different lengths");
  if (base_.y.size() != nb || base_.z.size() != nb || !all_finite(base_.x.data(), nb) ||
      !all_finite(base_.y.data(), nb) || !all_finite(base_.z.data(), nb))
    refuse("the base layer");
  if (!(std::isfinite(time_) && time_ >= 0) || !all_finite(g_, 3) || !all_finite(&ledger_, 1))
    refuse("time, gravity or energy ledger not finite");
  if (!(std::abs(std::hypot(g_[0], g_[1], g_[2]) - run_.gravity) <= 1e-9 * run_.gravity))
    refuse("gravity of another magnitude than the run's");
  for (std::size_t i = 0; i < N; ++i) {
    if (id_[i] >= next_id_) refuse("a particle id beyond the next free id");
    if (!(radius_[i] > 0 && radius_[i] <= 1.000001 * r_max_))
      refuse("a particle radius outside (0, " + std::to_string(r_max_) + "] m");
    if (!(mass_[i] > 0 && inv_mass_[i] > 0 && inv_inertia_[i] > 0)) refuse("a non-positive mass or inertia");
    // positions are folded into the box at each list rebuild; between rebuilds they stay
    // within a skin of it
    if (x_[i] < -L_ || x_[i] > 2 * L_ || y_[i] < -W_ || y_[i] > 2 * W_) refuse("a particle outside the periodic box");
  }
  if (!valid_rows(ff_start_, ff_j_, N, N) || ff_hist_.size() != ff_j_.size())
    refuse("the flow-flow neighbour list");
  if (!valid_rows(fb_start_, fb_j_, N, nb) || fb_hist_.size() != fb_j_.size())
    refuse("the flow-base neighbour list");
  if (!all_finite(ff_hist_.data(), ff_hist_.size()) || !all_finite(fb_hist_.data(), fb_hist_.size()) ||
      !all_finite(wall_hist_.data(), wall_hist_.size()))
    refuse("a non-finite tangential history");
  // the force loop keeps per-thread sums in arrays of 64
  if (threads_eff_ < 1 || threads_eff_ > 64) refuse("thread count " + std::to_string(threads_eff_));
  if (!thread_begin_.empty()) {
    if (thread_begin_.size() != static_cast<std::size_t>(threads_eff_) + 1 || thread_begin_.front() != 0 ||
        thread_begin_.back() != N)
      refuse("the thread partition");
    for (std::size_t t = 0; t + 1 < thread_begin_.size(); ++t)
      if (thread_begin_[t] > thread_begin_[t + 1]) refuse("the thread partition");
  }
  for (const auto& c : contacts_)
    if (c.i >= N || c.kind > ContactKind::flow_wall || (c.kind == ContactKind::flow_flow && c.j >= N) ||
        (c.kind == ContactKind::flow_base && c.j >= nb) || !all_finite(c.f, 3) || !all_finite(c.branch_i, 3) ||
        !all_finite(c.branch_j, 3))
      refuse("a contact record");
}

}  // namespace basalt::dem
