// The settlement runtime's state machine: validates load counts, turns cumulative axle counts
// into cycle increments, accumulates settlement per segment by strain hardening, and produces
// predictions. No I/O here (the daemon owns LCM and SQLite), and no heap allocation on the
// per-message path once the segments and sources are known.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "laws/factors.hpp"
#include "laws/laws.hpp"

namespace ts::runtime {

constexpr int kMaxBins = 32;
constexpr std::size_t kMaxIdLength = 63;

struct Calibration {
  std::int64_t id = 0;
  std::array<laws::Law, 3> settlement;  // P10, P50, P90 curves (mm at the reference load)
  bool has_breakage = false;
  laws::Law breakage;
  double load_exponent = 1.0;  // F = (q / q_ref)^n
  // The whole factor model (runtime/calibration_factors.hpp); has_factors false for a row
  // stored without it (then power family, n = load_exponent, k = j = 0).
  laws::FactorModel factors;
  bool has_factors = false;
};

struct Settings {
  double cycles_per_axle = 1.0;
  double reference_axle_t = 30.0;        // tonnes, maps to reference_stress_pa
  double reference_stress_pa = 420e3;    // the seed paper's freight case (30 t, 420 kPa)
  double max_axle_t = 80.0;              // heavier bins are rejected as absurd
  std::int64_t max_axles_per_message = 100000;  // a larger jump is rejected as absurd
  double rate_time_constant_s = 86400.0;  // traffic-rate moving average
  double horizon_s = 50.0 * 365.25 * 86400.0;  // time-to-limit beyond this is -1
  double stale_after_s = 600.0;           // wall-clock silence before a source is stale
  std::int64_t max_future_us = 86400LL * 1000000LL;  // utime further ahead of the newest is absurd
};

struct Segment {
  std::string id, line;
  double chainage_from_m = 0.0, chainage_to_m = 0.0;
  double warning_mm = 0.0, limit_mm = 0.0;
  // State.
  std::int64_t axles_total = 0;
  std::array<double, 3> settlement_mm{};   // since the last tamping, P10/P50/P90 curves
  double breakage_cycles = 0.0;            // sum n F since the last renewal
  double rate_cycles_per_s = 0.0;
  double mean_factor = 1.0;                // traffic-weighted load factor (moving average)
  double factor_weight = 0.0;
  std::int64_t last_utime = 0;             // newest message time of an applied count
  double pending_cycles = 0.0;             // cycles not yet in the rate (same utime)
  std::int64_t last_maintenance_utime = 0;
  double last_receipt_wall_s = -1.0;
  bool dirty = false;                      // changed since the last commit began
  bool pending = false;                    // in the commit in flight, row not yet written
  bool publish = false;                    // changed since the last prediction (in changed())
};

struct Cursor {  // one per (source_id, segment_id)
  std::string source_id, segment_id;
  std::int64_t boot_id = 0, seq = 0;
  std::int32_t n_bins = 0;
  // Its bins (axle-load centres and cumulative counts) live in the engine's pools, n_bins
  // values from bins_at (room for bins_cap): a cursor costs what its station reports, not
  // kMaxBins (10,000 cursors of 3 bins: 0.4 MB instead of 3.8 MB).
  std::uint32_t bins_at = 0, bins_cap = 0;
  double last_receipt_wall_s = -1.0;
  bool dirty = false;
  bool pending = false;
  std::uint32_t segment = UINT32_MAX;  // index of its segment (set by add_cursor; none if unknown)
};

struct Counters {
  std::int64_t received = 0, applied = 0, duplicate = 0, out_of_order = 0, malformed = 0,
               unknown_segment = 0, rejected = 0;
};

// A decoded load count with fixed storage (no heap): ids as views into the receive buffer.
struct LoadCount {
  std::int64_t utime = 0;
  std::string_view source_id, segment_id;
  std::int64_t boot_id = 0, seq = 0;
  std::int32_t n_bins = 0;
  std::array<float, kMaxBins> axle_load_t{};
  std::array<std::int64_t, kMaxBins> axles{};
  float speed_kmh = 0.0f;
};

enum class Outcome { Applied, Duplicate, OutOfOrder, Malformed, UnknownSegment, Rejected };

// One applied increment, for the optional audit log (fixed size: no allocation per message).
struct AuditEntry {
  std::uint32_t segment = 0, cursor = 0;  // indices into segments() and cursors()
  std::int64_t utime = 0, boot_id = 0, seq = 0, axles = 0;
  double cycles = 0.0, settlement_mm = 0.0;  // cycles of this increment; P50 settlement after it
};

struct Prediction {
  std::int64_t utime = 0;
  const Segment* segment = nullptr;
  double settlement_mm = 0.0, p10_mm = 0.0, p90_mm = 0.0, breakage = 0.0;
  std::int64_t limit_p10_utime = -1, limit_p50_utime = -1, limit_p90_utime = -1;
  std::int8_t status = 0;
};

struct TransparentHash {
  using is_transparent = void;
  std::size_t operator()(std::string_view s) const { return std::hash<std::string_view>{}(s); }
};

// Told before the engine changes a segment or cursor that an incremental commit still has to
// write (the store writes the old row first, so the transaction holds the state of the moment
// the commit began).
class CommitHook {
 public:
  virtual ~CommitHook() = default;
  virtual void before_change(Segment& s, Cursor* c) = 0;
};

class Engine {
 public:
  Engine(Calibration calibration, Settings settings);

  // Set-up (not on the per-message path).
  Segment& add_segment(const Segment& s);
  void reserve_segments(std::size_t n);
  // A cursor with its n_bins bin values (restored from the store, or zeros when null).
  Cursor& add_cursor(const Cursor& c, const float* loads = nullptr, const std::int64_t* axles = nullptr);
  const float* loads(const Cursor& c) const { return bin_load_.data() + c.bins_at; }
  const std::int64_t* axles(const Cursor& c) const { return bin_axles_.data() + c.bins_at; }
  void reserve_cursors(std::size_t n);

  // One message. now_wall_s: the receipt time on the wall clock (staleness only).
  Outcome apply(const LoadCount& m, double now_wall_s);
  // Counts a message that could not be decoded.
  void count_malformed() {
    ++counters_.received;
    ++counters_.malformed;
  }
  // Tamping resets the settlement since tamping; renewal also resets breakage. Returns false
  // for an unknown segment or kind.
  bool maintenance(std::string_view segment_id, std::string_view kind, std::int64_t utime);

  Prediction predict(const Segment& s, double now_wall_s) const;
  // Cycles at the reference load that give the segment's P50 settlement: s50(N) = S50.
  double equivalent_cycles(const Segment& s) const { return cal_.settlement[1].inverse(s.settlement_mm[1]); }
  // Settlement increment for n cycles at load factor F on curve b (strain hardening).
  static double harden(const laws::Law& law, double s_mm, double factor, double cycles);

  const Counters& counters() const { return counters_; }
  Counters& counters() { return counters_; }
  std::vector<Segment>& segments() { return segments_; }
  const std::vector<Segment>& segments() const { return segments_; }
  std::vector<Cursor>& cursors() { return cursors_; }
  const Calibration& calibration() const { return cal_; }
  const Settings& settings() const { return set_; }
  // Audit log of applied increments: a buffer of `capacity` entries that the store drains on
  // each commit. audit_nearly_full() tells the daemon to commit early; a full buffer is never
  // overwritten (the message is still applied, the entry counted in audit_overflow()).
  void enable_audit(std::size_t capacity) {
    audit_.reserve(capacity);
    audit_on_ = capacity > 0;
  }
  bool audit_enabled() const { return audit_on_; }
  std::vector<AuditEntry>& audit() { return audit_; }
  bool audit_nearly_full() const { return audit_on_ && audit_.size() + 4096 >= audit_.capacity(); }
  std::int64_t audit_overflow() const { return audit_overflow_; }
  // Indices of the segments changed since the caller last cleared the list, each once, in the
  // order they changed; the publisher walks this instead of every segment.
  std::vector<std::uint32_t>& changed() { return changed_; }
  void set_commit_hook(CommitHook* h) { hook_ = h; }
  int stale_sources(double now_wall_s) const;
  Segment* find_segment(std::string_view id);

 private:
  Calibration cal_;
  Settings set_;
  std::vector<Segment> segments_;
  std::vector<Cursor> cursors_;
  std::unordered_map<std::string, std::size_t, TransparentHash, std::equal_to<>> seg_index_;
  // Cursor key: source_id + '\n' + segment_id, built in a reused buffer.
  std::unordered_map<std::string, std::size_t, TransparentHash, std::equal_to<>> cur_index_;
  std::string key_;
  std::int64_t newest_utime_ = 0;
  Counters counters_;
  std::vector<std::uint32_t> changed_;
  std::vector<AuditEntry> audit_;
  CommitHook* hook_ = nullptr;
  std::vector<float> bin_load_;
  std::vector<std::int64_t> bin_axles_;
  void ensure_bins(Cursor& c, int n);
  bool audit_on_ = false;
  std::int64_t audit_overflow_ = 0;
  void mark_changed(Segment& s);
};

}  // namespace ts::runtime
