#include "decode.hpp"

#include "lcm_reader.hpp"
#include "tracksettle/load_count_t.hpp"
#include "tracksettle/maintenance_event_t.hpp"
#include "tracksettle/settlement_measurement_t.hpp"

namespace ts::runtime {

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
