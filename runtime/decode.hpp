// Hand-written, bounds-checked decoders for the messages the runtime receives (LCM 1.3.1's
// generated decoders can throw or misbehave on hostile lengths). They never allocate: strings
// come back as views into the buffer. Each returns false for anything malformed: wrong
// fingerprint, truncated, a string without its terminator, n_bins out of range, trailing bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "engine.hpp"

namespace ts::runtime {

bool decode_load_count(const void* data, std::size_t size, LoadCount& out);

struct MaintenanceEvent {
  std::int64_t utime = 0;
  std::string_view segment_id, kind;
};
bool decode_maintenance(const void* data, std::size_t size, MaintenanceEvent& out);

// settlement_measurement_t into a Measurement (strings as views into the buffer).
bool decode_measurement(const void* data, std::size_t size, Measurement& out);

// Fingerprints of the types (the generated getHash()), checked by the decoders.
std::int64_t load_count_hash();
std::int64_t maintenance_hash();
std::int64_t measurement_hash();

}  // namespace ts::runtime
