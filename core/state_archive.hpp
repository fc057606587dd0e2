#pragma once
// Byte archive of a run's dynamic state, for checkpoints and exact resume. Values
// are copied bit for bit (doubles included), so a restored engine continues exactly as the
// saved one would have. Each part starts with a tag; a reader that meets a different tag, or
// runs out of bytes, throws: a checkpoint from another build or a damaged file is refused
// instead of being read as numbers.
//
// The bytes are the machine's own (raw memcpy of doubles and integers): a checkpoint resumes on
// a machine of the same byte order and floating-point format, which is what "bit for bit" needs
// anyway. The archive starts with a header (kStateFormat and a byte-order marker) so that an
// archive of another format or byte order is refused by name, not misread.
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace millsim {

/// The archive's format: bump when the layout of the header or of the parts changes.
inline constexpr std::uint32_t kStateFormat = 4;  // 2: the soft engine's contact states cache-line aligned; 3: the event engine's per-ball event lists; 4: the soft engine's contact-step counts
/// Written as a native uint32: reads back as 0x04030201 on a machine of the other byte order.
inline constexpr std::uint32_t kByteOrderMark = 0x01020304u;

/// Types copied as raw bytes: plain numbers and structs of them (Eigen's fixed-size vectors
/// are standard-layout arrays of doubles, though not formally trivially copyable).
template <class T>
inline constexpr bool kBitwise = std::is_standard_layout_v<T> && std::is_trivially_destructible_v<T>;

class StateWriter {
 public:
  StateWriter() {
    put(kStateFormat);
    put(kByteOrderMark);
  }
  void tag(const char* name) { text(name); }
  template <class T>
  void put(const T& v) {
    static_assert(kBitwise<T>);
    append(&v, sizeof(T));
  }
  template <class T>
  void put(const std::vector<T>& v) {
    static_assert(kBitwise<T>);
    put(static_cast<std::uint64_t>(v.size()));
    append(v.data(), sizeof(T) * v.size());
  }
  void text(const std::string& s) {
    put(static_cast<std::uint64_t>(s.size()));
    append(s.data(), s.size());
  }
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }

 private:
  void append(const void* p, std::size_t n) {
    if (n == 0) return;
    const std::size_t at = bytes_.size();
    bytes_.resize(at + n);
    std::memcpy(bytes_.data() + at, p, n);
  }
  std::vector<std::uint8_t> bytes_;
};

class StateReader {
 public:
  /// Throws for an archive of another format or byte order.
  explicit StateReader(const std::vector<std::uint8_t>& bytes) : bytes_(bytes) {
    const auto format = get<std::uint32_t>();
    const auto mark = get<std::uint32_t>();
    if (mark != kByteOrderMark)
      throw std::runtime_error("checkpoint state: written on a machine of another byte order; a checkpoint resumes only where "
                               "its numbers read back bit for bit");
    if (format != kStateFormat)
      throw std::runtime_error("checkpoint state: format " + std::to_string(format) + ", this build reads format " +
                               std::to_string(kStateFormat));
  }
  /// Throws unless the next part is `name`.
  void tag(const char* name) {
    const std::string got = text();
    if (got != name)
      throw std::runtime_error("checkpoint state: expected part '" + std::string(name) + "', found '" + got.substr(0, 40) +
                               "' (written by another build, or damaged)");
  }
  template <class T>
  void get(T& v) {
    static_assert(kBitwise<T>);
    need(sizeof(T));
    std::memcpy(static_cast<void*>(&v), bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
  }
  template <class T>
  T get() {
    T v{};
    get(v);
    return v;
  }
  template <class T>
  void get(std::vector<T>& v) {
    static_assert(kBitwise<T>);
    const auto n = get<std::uint64_t>();
    if (n > (bytes_.size() - pos_) / (sizeof(T) ? sizeof(T) : 1)) fail();
    v.resize(n);
    if (n) std::memcpy(static_cast<void*>(v.data()), bytes_.data() + pos_, sizeof(T) * n);  // data() may be null when empty
    pos_ += sizeof(T) * n;
  }
  /// A vector whose length is fixed by the scene (balls, cells): a different length is refused.
  template <class T>
  void get_sized(std::vector<T>& v, std::size_t expected, const char* what) {
    get(v);
    if (v.size() != expected)
      throw std::runtime_error("checkpoint state: " + std::string(what) + " has " + std::to_string(v.size()) +
                               " entries, the scene needs " + std::to_string(expected));
  }
  std::string text() {
    const auto n = get<std::uint64_t>();
    need(n);
    std::string s(reinterpret_cast<const char*>(bytes_.data() + pos_), n);
    pos_ += n;
    return s;
  }
  bool at_end() const { return pos_ == bytes_.size(); }

 private:
  void need(std::uint64_t n) const {
    if (n > bytes_.size() - pos_) fail();
  }
  [[noreturn]] static void fail() { throw std::runtime_error("checkpoint state: truncated or damaged"); }
  const std::vector<std::uint8_t>& bytes_;
  std::size_t pos_ = 0;
};

}  // namespace millsim
