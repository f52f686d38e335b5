#pragma once
// The byte-level helpers of the checkpoint format: the engine state, the protocol state
// Simulation stores beside it, and the state an averaging observer stores inside that (the
// coupling layer's accumulators); and the atomic file write that checkpoints and snapshots
// share. Native byte order and layout: a checkpoint is read by the build that wrote it.
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace basalt::dem::detail {

/// Appends trivially copyable values and vectors of them (length first) to a byte string.
struct Writer {
  std::string buf;
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    buf.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    pod(static_cast<std::uint64_t>(v.size()));
    if (!v.empty()) buf.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void str(const std::string& s) {
    pod(static_cast<std::uint64_t>(s.size()));
    buf += s;
  }
};

/// Reads what Writer wrote; a short buffer is reported as a truncated file `path`.
struct Reader {
  std::string buf;
  std::size_t pos = 0;
  std::string path;
  void need(std::size_t n) const {
    if (n > buf.size() || pos > buf.size() - n)
      throw std::runtime_error("checkpoint " + path + " is truncated");
  }
  template <class T>
  T pod() {
    T v;
    need(sizeof(T));
    std::memcpy(&v, buf.data() + pos, sizeof(T));
    pos += sizeof(T);
    return v;
  }
  template <class T>
  void vec(std::vector<T>& v) {
    const auto n = pod<std::uint64_t>();
    if (n > buf.size() / sizeof(T)) need(buf.size() + 1);  // absurd length: truncated
    need(n * sizeof(T));
    v.resize(n);
    if (n) std::memcpy(v.data(), buf.data() + pos, n * sizeof(T));
    pos += n * sizeof(T);
  }
  std::string str() {
    const auto n = pod<std::uint64_t>();
    need(n);
    std::string s = buf.substr(pos, n);
    pos += n;
    return s;
  }
  bool at_end() const { return pos == buf.size(); }
};

/// 64-bit FNV-1a hash of `bytes`: the checksum that closes a checkpoint (format version 4),
/// so that a file damaged after it was written is refused instead of resumed.
inline std::uint64_t checksum(const char* bytes, std::size_t n) {
  std::uint64_t h = 14695981039346656037ULL;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(bytes[i]);
    h *= 1099511628211ULL;
  }
  return h;
}

/// Appends the checksum of everything `w` holds, which closes a checkpoint.
inline void seal(Writer& w) { w.pod(checksum(w.buf.data(), w.buf.size())); }

/// Checks the checksum that seal() appended against everything before it, from r.pos on (the
/// header already read), and drops it from r.buf; a mismatch is a damaged or truncated file.
void check_seal(Reader& r);

/// The whole file at `path`, in a Reader that names it in its errors.
Reader read_checkpoint_file(const std::string& path);

/// Write `data` to `path` so that a reader sees the old file or the new one, never a part:
/// `path.tmp.<pid>`, write, fsync, rename, fsync of the directory (the rename itself is
/// durable); on any failure the temporary file is removed and the message names it and the
/// system's reason (a full disk: "No space left on device").
/// `what` names the kind of file in error messages ("checkpoint", "snapshot").
void write_atomically(const std::string& path, const std::string& data, const char* what);

}  // namespace basalt::dem::detail
