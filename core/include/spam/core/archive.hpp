#pragma once
// A small binary archive for checkpoints: little-endian fixed-width values, length-prefixed
// strings and arrays, and named sections so that a reader that meets the wrong data says what it
// expected. A file holds one framed archive:
//
//   "SPAMCKPT" | u32 format version | u64 payload length | payload | u32 CRC-32 of the payload
//
// so that a truncated or corrupted file is refused before anything is read from it. Every read
// is bounds-checked and throws CheckpointError naming the source and what was being read.
#include <array>
#include <bit>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <span>
#include <stdexcept>
#include <ostream>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace spam {

static_assert(std::endian::native == std::endian::little, "checkpoints are written little-endian");

/// A checkpoint that cannot be used: truncated, corrupted, or not from this case.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// CRC-32 (IEEE 802.3, the polynomial of zlib and PNG), table-driven.
inline std::uint32_t crc32(std::string_view bytes) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t n = 0; n < 256; ++n) {
      std::uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[n] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFu;
  for (const char ch : bytes) c = table[(c ^ std::uint8_t(ch)) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

class ArchiveWriter {
 public:
  /// A writer that keeps nothing and only counts the bytes: a first pass over a large save
  /// sizes the real one exactly (the doubling growth of a string would otherwise hold up to
  /// three times the checkpoint while it grows).
  static ArchiveWriter counter() {
    ArchiveWriter w;
    w.counting_ = true;
    return w;
  }
  void reserve(std::size_t n) { bytes_.reserve(n); }
  /// Bytes written (or counted) so far.
  std::size_t size() const { return counting_ ? counted_ : bytes_.size(); }
  /// Bytes copied as they are (another archive's, say), without a length.
  void append(std::string_view bytes) { raw(bytes.data(), bytes.size()); }

  void section(std::string_view name) { str(name); }
  void u64(std::uint64_t v) { raw(&v, sizeof v); }
  void i64(std::int64_t v) { raw(&v, sizeof v); }
  void f64(double v) { raw(&v, sizeof v); }
  void boolean(bool v) { u64(v ? 1 : 0); }
  void str(std::string_view s) {
    u64(s.size());
    raw(s.data(), s.size());
  }
  template <class T>
  void array(std::span<const T> v) {
    static_assert(std::is_trivially_copyable_v<T>);
    u64(v.size());
    raw(v.data(), v.size() * sizeof(T));
  }
  template <class T>
  void array(const std::vector<T>& v) {
    array(std::span<const T>(v));
  }
  const std::string& bytes() const { return bytes_; }

 private:
  void raw(const void* p, std::size_t n) {
    if (counting_) {
      counted_ += n;
    } else {
      bytes_.append(static_cast<const char*>(p), n);
    }
  }
  std::string bytes_;
  bool counting_ = false;
  std::size_t counted_ = 0;
};

class ArchiveReader {
 public:
  /// `source` names the file in messages.
  ArchiveReader(std::string_view payload, std::string source) : data_(payload), source_(std::move(source)) {}

  /// Reads a section name and checks it.
  void section(std::string_view expected) {
    const std::string found = str("section name");
    if (found != expected) fail(std::string("expected section \"") + std::string(expected) + "\", found \"" + found + "\"");
  }
  std::uint64_t u64(const char* what) { return value<std::uint64_t>(what); }
  std::int64_t i64(const char* what) { return value<std::int64_t>(what); }
  double f64(const char* what) { return value<double>(what); }
  bool boolean(const char* what) {
    const std::uint64_t v = u64(what);
    if (v > 1) fail(std::string(what) + ": expected 0 or 1, found " + std::to_string(v));
    return v == 1;
  }
  std::string str(const char* what) {
    const std::size_t n = length(what, 1);
    std::string s(data_.substr(at_, n));
    at_ += n;
    return s;
  }
  template <class T>
  std::vector<T> array(const char* what) {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::size_t n = length(what, sizeof(T));
    std::vector<T> v(n);
    if (n) std::memcpy(v.data(), data_.data() + at_, n * sizeof(T));
    at_ += n * sizeof(T);
    return v;
  }
  /// An array that must have exactly `n` elements.
  template <class T>
  std::vector<T> array(const char* what, std::size_t n) {
    std::vector<T> v = array<T>(what);
    if (v.size() != n) fail(std::string(what) + ": expected " + std::to_string(n) + " values, found " + std::to_string(v.size()));
    return v;
  }
  /// A count of items that take at least `bytes_each` bytes each, checked against what remains.
  std::size_t count(const char* what, std::size_t bytes_each) { return length(what, bytes_each); }
  void expect_end() const {
    if (at_ != data_.size()) fail(std::to_string(data_.size() - at_) + " unread bytes at the end");
  }
  [[noreturn]] void fail(const std::string& why) const {
    throw CheckpointError(source_ + ": " + why + " (at byte " + std::to_string(at_) + "); the checkpoint does not match this build or case");
  }
  const std::string& source() const { return source_; }

 private:
  template <class T>
  T value(const char* what) {
    if (data_.size() - at_ < sizeof(T)) fail(std::string("truncated inside ") + what);
    T v;
    std::memcpy(&v, data_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  // A length prefix, checked against the bytes that remain before anything is allocated.
  std::size_t length(const char* what, std::size_t element) {
    const std::uint64_t n = u64(what);
    if (n > (data_.size() - at_) / element) fail(std::string("truncated inside ") + what);
    return std::size_t(n);
  }

  std::string_view data_;
  std::size_t at_ = 0;
  std::string source_;
};

inline constexpr std::string_view kCheckpointMagic = "SPAMCKPT";
inline constexpr std::uint32_t kCheckpointVersion = 3;  // 2: the system section holds the measured displacement; 3: the run section the adaptive step

/// Writes a payload in the checkpoint frame (magic, version, length, payload, CRC-32) to `out`,
/// piece by piece (no framed copy of a large payload in memory).
inline void write_framed_checkpoint(std::ostream& out, std::string_view payload) {
  const std::uint32_t version = kCheckpointVersion, crc = crc32(payload);
  const std::uint64_t n = payload.size();
  out.write(kCheckpointMagic.data(), std::streamsize(kCheckpointMagic.size()));
  out.write(reinterpret_cast<const char*>(&version), sizeof version);
  out.write(reinterpret_cast<const char*>(&n), sizeof n);
  out.write(payload.data(), std::streamsize(payload.size()));
  out.write(reinterpret_cast<const char*>(&crc), sizeof crc);
}

/// The same, as a string.
inline std::string frame_checkpoint(const std::string& payload) {
  std::ostringstream out;
  write_framed_checkpoint(out, payload);
  return std::move(out).str();
}

/// The payload of a framed checkpoint, after checking its magic, version, length and CRC-32.
inline std::string_view unframe_checkpoint(std::string_view file, const std::string& source) {
  const std::size_t head = kCheckpointMagic.size() + 4 + 8;
  if (file.size() < head + 4 || file.substr(0, kCheckpointMagic.size()) != kCheckpointMagic) {
    throw CheckpointError(source + ": not a spam checkpoint (no SPAMCKPT header)");
  }
  std::uint32_t version, stored;
  std::uint64_t n;
  std::memcpy(&version, file.data() + kCheckpointMagic.size(), 4);
  std::memcpy(&n, file.data() + kCheckpointMagic.size() + 4, 8);
  if (version != kCheckpointVersion) {
    throw CheckpointError(source + ": checkpoint format version " + std::to_string(version) + ", this spam-run reads version " +
                          std::to_string(kCheckpointVersion));
  }
  if (n != file.size() - head - 4) {
    throw CheckpointError(source + ": truncated or padded: the header promises " + std::to_string(n) + " bytes of data, the file holds " +
                          std::to_string(file.size() - head - 4));
  }
  const std::string_view payload = file.substr(head, n);
  std::memcpy(&stored, file.data() + head + n, 4);
  if (const std::uint32_t crc = crc32(payload); crc != stored) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "checksum mismatch (stored %08x, computed %08x)", stored, crc);
    throw CheckpointError(source + ": " + buf + ": the file is corrupted");
  }
  return payload;
}

}  // namespace spam
