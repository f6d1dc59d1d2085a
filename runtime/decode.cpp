#include "decode.hpp"

#include <cstring>

#include "tracksettle/load_count_t.hpp"
#include "tracksettle/maintenance_event_t.hpp"

namespace ts::runtime {
namespace {

class Reader {
 public:
  Reader(const void* d, std::size_t n) : p_(static_cast<const unsigned char*>(d)), n_(n) {}
  bool u64(std::uint64_t& v) {
    if (n_ - pos_ < 8 || pos_ > n_) return false;
    v = 0;
    for (int k = 0; k < 8; ++k) v = (v << 8) | p_[pos_ + static_cast<std::size_t>(k)];
    pos_ += 8;
    return true;
  }
  bool i64(std::int64_t& v) {
    std::uint64_t u;
    if (!u64(u)) return false;
    v = static_cast<std::int64_t>(u);
    return true;
  }
  bool u32(std::uint32_t& v) {
    if (n_ - pos_ < 4) return false;
    v = (std::uint32_t{p_[pos_]} << 24) | (std::uint32_t{p_[pos_ + 1]} << 16) |
        (std::uint32_t{p_[pos_ + 2]} << 8) | std::uint32_t{p_[pos_ + 3]};
    pos_ += 4;
    return true;
  }
  bool i32(std::int32_t& v) {
    std::uint32_t u;
    if (!u32(u)) return false;
    v = static_cast<std::int32_t>(u);
    return true;
  }
  bool f32(float& v) {
    std::uint32_t u;
    if (!u32(u)) return false;
    std::memcpy(&v, &u, 4);
    return true;
  }
  // LCM string: int32 length including the terminating NUL, the bytes, the NUL.
  bool str(std::string_view& s) {
    std::int32_t len;
    if (!i32(len) || len < 1 || static_cast<std::size_t>(len) > n_ - pos_) return false;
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

bool decode_load_count(const void* data, std::size_t size, LoadCount& m) {
  if (!data) return false;
  Reader r(data, size);
  std::int64_t hash;
  if (!r.i64(hash) || hash != load_count_hash()) return false;
  if (!r.i64(m.utime) || !r.str(m.source_id) || !r.i64(m.boot_id) || !r.i64(m.seq) ||
      !r.str(m.segment_id) || !r.i32(m.n_bins)) {
    return false;
  }
  if (m.n_bins < 0 || m.n_bins > kMaxBins) return false;
  for (std::int32_t k = 0; k < m.n_bins; ++k) {
    if (!r.f32(m.axle_load_t[static_cast<std::size_t>(k)])) return false;
  }
  for (std::int32_t k = 0; k < m.n_bins; ++k) {
    if (!r.i64(m.axles[static_cast<std::size_t>(k)])) return false;
  }
  return r.f32(m.speed_kmh) && r.done();
}

bool decode_maintenance(const void* data, std::size_t size, MaintenanceEvent& e) {
  if (!data) return false;
  Reader r(data, size);
  std::int64_t hash;
  if (!r.i64(hash) || hash != maintenance_hash()) return false;
  return r.i64(e.utime) && r.str(e.segment_id) && r.str(e.kind) && r.done();
}

}  // namespace ts::runtime
