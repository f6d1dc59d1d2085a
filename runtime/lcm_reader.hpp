// A bounds-checked reader of LCM's encoding (big-endian integers and floats, strings as int32
// length with the NUL, then the bytes), shared by the hand decoders (decode.cpp, auth.cpp).
// Every read returns false rather than pass the end.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <type_traits>

namespace ts::runtime {

class Reader {
 public:
  Reader(const void* d, std::size_t n) : p_(static_cast<const unsigned char*>(d)), n_(n) {}
  // A big-endian unsigned integer of sizeof(U) bytes.
  template <typename U>
  bool be(U& v) {
    if (n_ - pos_ < sizeof(U)) return false;
    v = 0;
    for (std::size_t k = 0; k < sizeof(U); ++k) v = static_cast<U>((v << 8) | p_[pos_ + k]);
    pos_ += sizeof(U);
    return true;
  }
  // A big-endian two's-complement integer.
  template <typename S>
  bool sint(S& v) {
    std::make_unsigned_t<S> u;
    if (!be(u)) return false;
    v = static_cast<S>(u);
    return true;
  }
  bool f64(double& v) {
    std::uint64_t u;
    if (!be(u)) return false;
    std::memcpy(&v, &u, 8);
    return true;
  }
  bool f32(float& v) {
    std::uint32_t u;
    if (!be(u)) return false;
    std::memcpy(&v, &u, 4);
    return true;
  }
  // LCM string: int32 length including the terminating NUL, the bytes, the NUL.
  bool str(std::string_view& s) {
    std::int32_t len;
    if (!sint(len) || len < 1 || static_cast<std::size_t>(len) > n_ - pos_) return false;
    const char* c = reinterpret_cast<const char*>(p_ + pos_);
    if (c[len - 1] != '\0') return false;
    s = std::string_view(c, static_cast<std::size_t>(len - 1));
    if (s.find('\0') != std::string_view::npos) return false;
    pos_ += static_cast<std::size_t>(len);
    return true;
  }
  // n bytes as they are (a byte array): `at` points at them in the buffer.
  bool raw(std::size_t n, const unsigned char*& at) {
    if (n_ - pos_ < n) return false;
    at = p_ + pos_;
    pos_ += n;
    return true;
  }
  bool done() const { return pos_ == n_; }

 private:
  const unsigned char* p_;
  std::size_t n_, pos_ = 0;
};

}  // namespace ts::runtime
