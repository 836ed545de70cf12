#pragma once
// Little-endian record encoding and decoding shared by the MCAP writer and reader.

#include <teleop/mcap/mcap.hpp>

#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

namespace teleop::mcap::detail {

inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

/// Appends little-endian fields to a byte vector.
class Out {
 public:
  explicit Out(std::vector<std::uint8_t>& bytes) : b_(bytes) {}
  void U8(std::uint8_t v) { b_.push_back(v); }
  void U16(std::uint16_t v) { Le(v, 2); }
  void U32(std::uint32_t v) { Le(v, 4); }
  void U64(std::uint64_t v) { Le(v, 8); }
  void Bytes(const void* data, std::size_t size) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    b_.insert(b_.end(), p, p + size);
  }
  void Str(const std::string& s) {
    U32(static_cast<std::uint32_t>(s.size()));
    Bytes(s.data(), s.size());
  }
  void StrMap(const std::map<std::string, std::string>& m) {
    const std::size_t at = Reserve32();
    for (const auto& [k, v] : m) {
      Str(k);
      Str(v);
    }
    Patch32(at);
  }
  /// Placeholder for a u32 byte length of what follows; Patch32 fills it in.
  std::size_t Reserve32() {
    U32(0);
    return b_.size();
  }
  void Patch32(std::size_t at) {
    const auto n = static_cast<std::uint32_t>(b_.size() - at);
    for (int i = 0; i < 4; ++i) b_[at - 4 + i] = static_cast<std::uint8_t>(n >> (8 * i));
  }
  /// Opcode + u64 length placeholder; EndRecord fills it in.
  std::size_t BeginRecord(Opcode op) {
    U8(static_cast<std::uint8_t>(op));
    U64(0);
    return b_.size();
  }
  void EndRecord(std::size_t at) {
    const std::uint64_t n = b_.size() - at;
    for (int i = 0; i < 8; ++i) b_[at - 8 + i] = static_cast<std::uint8_t>(n >> (8 * i));
  }

 private:
  void Le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  std::vector<std::uint8_t>& b_;
};

/// Reads little-endian fields from [p, end); every read is bounds-checked (throws McapError
/// naming `what`).
class In {
 public:
  In(const std::uint8_t* p, const std::uint8_t* end, std::string what)
      : p_(p), end_(end), what_(std::move(what)) {}
  std::uint8_t U8() { return static_cast<std::uint8_t>(Le(1)); }
  std::uint16_t U16() { return static_cast<std::uint16_t>(Le(2)); }
  std::uint32_t U32() { return static_cast<std::uint32_t>(Le(4)); }
  std::uint64_t U64() { return Le(8); }
  const std::uint8_t* Take(std::uint64_t n) {
    Need(n);
    const std::uint8_t* at = p_;
    p_ += n;
    return at;
  }
  /// The next `n` bytes as their own reader.
  In Sub(std::uint64_t n) {
    const std::uint8_t* at = Take(n);
    return In(at, at + n, what_);
  }
  std::string Str() {
    const std::uint32_t n = U32();
    const std::uint8_t* at = Take(n);
    return std::string(reinterpret_cast<const char*>(at), n);
  }
  std::map<std::string, std::string> StrMap() {
    const std::uint32_t n = U32();
    In inner = Sub(n);
    std::map<std::string, std::string> m;
    while (!inner.empty()) {
      std::string k = inner.Str();
      m[k] = inner.Str();
    }
    return m;
  }
  bool empty() const { return p_ == end_; }
  std::uint64_t left() const { return static_cast<std::uint64_t>(end_ - p_); }
  const std::uint8_t* pos() const { return p_; }

 private:
  void Need(std::uint64_t n) const {
    if (static_cast<std::uint64_t>(end_ - p_) < n) {
      throw McapError(what_ + ": expected " + std::to_string(n) + " more bytes, found " +
                      std::to_string(end_ - p_));
    }
  }
  std::uint64_t Le(int n) {
    Need(static_cast<std::uint64_t>(n));
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(p_[i]) << (8 * i);
    p_ += n;
    return v;
  }
  const std::uint8_t* p_;
  const std::uint8_t* end_;
  std::string what_;
};

/// Compresses `in` into `out` (replaced) with `c` (not kNone). Throws McapError.
void Compress(Compression c, const std::vector<std::uint8_t>& in, std::vector<std::uint8_t>& out);
/// Decompresses exactly `size` bytes. Throws McapError naming `what`.
std::vector<std::uint8_t> Decompress(const std::string& compression, const std::uint8_t* data,
                                     std::size_t length, std::uint64_t size,
                                     const std::string& what);

}  // namespace teleop::mcap::detail
