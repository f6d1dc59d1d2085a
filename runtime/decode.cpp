#include "decode.hpp"

#include <cstring>
#include <type_traits>

#include "tracksettle/load_count_t.hpp"
#include "tracksettle/maintenance_event_t.hpp"
#include "tracksettle/settlement_measurement_t.hpp"

namespace ts::runtime {
namespace {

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
  bool done() const { return pos_ == n_; }

 private:
  const unsigned char* p_;
  std::size_t n_, pos_ = 0;
};

}  // namespace

std::int64_t load_count_hash() { return tracksettle::load_count_t::getHash(); }
std::int64_t maintenance_hash() { return tracksettle::maintenance_event_t::getHash(); }
std::int64_t measurement_hash() { return tracksettle::settlement_measurement_t::getHash(); }

bool decode_load_count(const void* data, std::size_t size, LoadCount& m) {
  if (!data) return false;
  Reader r(data, size);
  std::int64_t hash;
  if (!r.sint(hash) || hash != load_count_hash()) return false;
  if (!r.sint(m.utime) || !r.str(m.source_id) || !r.sint(m.boot_id) || !r.sint(m.seq) ||
      !r.str(m.segment_id) || !r.sint(m.n_bins)) {
    return false;
  }
  if (m.n_bins < 0 || m.n_bins > kMaxBins) return false;
  for (std::int32_t k = 0; k < m.n_bins; ++k) {
    if (!r.f32(m.axle_load_t[static_cast<std::size_t>(k)])) return false;
  }
  for (std::int32_t k = 0; k < m.n_bins; ++k) {
    if (!r.sint(m.axles[static_cast<std::size_t>(k)])) return false;
  }
  return r.f32(m.speed_kmh) && r.done();
}

bool decode_maintenance(const void* data, std::size_t size, MaintenanceEvent& e) {
  if (!data) return false;
  Reader r(data, size);
  std::int64_t hash;
  if (!r.sint(hash) || hash != maintenance_hash()) return false;
  return r.sint(e.utime) && r.str(e.segment_id) && r.str(e.kind) && r.done();
}

}  // namespace ts::runtime

namespace ts::runtime {

bool decode_measurement(const void* data, std::size_t size, Measurement& m) {
  if (!data) return false;
  Reader r(data, size);
  std::int64_t hash;
  if (!r.sint(hash) || hash != measurement_hash()) return false;
  return r.sint(m.utime) && r.str(m.segment_id) && r.f64(m.settlement_mm) && r.f64(m.sigma_mm) &&
         r.str(m.source_id) && r.str(m.kind) && r.done();
}

}  // namespace ts::runtime
