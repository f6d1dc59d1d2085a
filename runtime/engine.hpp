// The settlement runtime's state machine: validates load counts and maintenance events, turns
// cumulative axle counts into cycle increments, accumulates settlement per segment by strain
// hardening, and produces predictions. No I/O here (the daemon owns LCM and SQLite), and no heap allocation on the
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
#include "posterior.hpp"

namespace ts::runtime {

constexpr int kMaxBins = 32;
constexpr std::size_t kMaxIdLength = 63;

// An id is 1-63 bytes with no control character (< 0x20 or 0x7f): ids are printed, logged and
// stored, and a newline or NUL in one only ever comes from a crafted or corrupted message.
bool valid_id(std::string_view id);

// A segment's status in settlement_prediction_t.status.
enum class Status : std::int8_t {
  Ok = 0,
  Warning = 1,  // P50 settlement at or over warning_mm
  Limit = 2,    // at or over limit_mm
  Stale = 3,    // no applied count for stale_after_s of wall-clock time
};

// Maintenance kinds, ordered: at the same utime a renewal comes after (and includes) a tamping.
enum class MaintenanceKind : std::int8_t { None = 0, Tamping = 1, Renewal = 2 };
// "tamping" | "renewal"; None for anything else.
MaintenanceKind parse_maintenance_kind(std::string_view kind);
const char* maintenance_kind_name(MaintenanceKind k);

// Kinds of settlement measurement (settlement_measurement_t.kind).
enum class MeasurementKind : std::int8_t { None = 0, GeometryCar = 1, Levelling = 2, Sensor = 3 };
// "geometry_car" | "levelling" | "sensor"; None for anything else.
MeasurementKind parse_measurement_kind(std::string_view kind);
const char* measurement_kind_name(MeasurementKind k);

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

// Cap of the condition factor beyond a stress-ratio law's failure line (Engine::condition_factor).
inline constexpr double kMaxConditionFactor = 1000.0;

struct Settings {
  double cycles_per_axle = 1.0;
  double reference_axle_t = 30.0;        // tonnes, maps to reference_stress_pa
  double reference_stress_pa = 420e3;    // the seed paper's freight case (30 t, 420 kPa)
  double max_axle_t = 80.0;              // heavier bins are rejected as absurd
  std::int64_t max_axles_per_message = 100000;  // a larger jump is rejected as absurd
  double rate_time_constant_s = 86400.0;  // traffic-rate moving average
  double horizon_s = 50.0 * 365.25 * 86400.0;  // time-to-limit beyond this is -1
  double stale_after_s = 600.0;           // wall-clock silence before a source is stale
  // Track length per load cycle for the speed -> frequency map f = v / L of a calibration with a
  // frequency factor (laws/factors.hpp: about 2 m, one cycle per axle of a bogie).
  double cycle_length_m = 2.0;
  // A utime further ahead than this of both the newest applied message and the receipt time
  // is absurd.
  std::int64_t max_future_us = 86400LL * 1000000LL;
  // A measured settlement outside [min_measured_mm, max_measured_mm], or a standard deviation
  // outside [min_sigma_mm, max_sigma_mm], is absurd (malformed). Slightly negative readings are
  // noise around zero just after a tamping.
  double min_measured_mm = -100.0, max_measured_mm = 1000.0;
  double min_sigma_mm = 0.01, max_sigma_mm = 100.0;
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
  std::int64_t last_maintenance_utime = 0;  // identity of the last applied maintenance event:
  MaintenanceKind last_maintenance_kind = MaintenanceKind::None;  // (segment, utime, kind)
  double last_receipt_wall_s = -1.0;       // wall clock (Unix s) of the last applied count; -1 never
  // Measured settlement: what was learnt about the segment's scale factor, and the identity of
  // the last applied measurement (its utime: one measurement per segment and microsecond).
  Posterior posterior;
  std::int64_t last_measurement_utime = 0;
  bool stale = false;                      // stale when last evaluated (update_stale / apply)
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
  std::uint32_t source = 0;            // index of its source in sources()
};

struct Source {  // one per source_id (its id is the key of the engine's index), for staleness by source
  double last_receipt_wall_s = -1.0;  // newest over its cursors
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

// Authentication of a message (auth.hpp): accepted, or why not. WrongSource: a load count or
// measurement signed by another key than its source_id's.
enum class AuthResult { Ok, Unsigned, UnknownKey, BadTag, WrongChannel, WrongSource, Malformed };

// Messages refused by authentication, by reason (each also counted as rejected, or malformed
// for an envelope that does not decode, in Counters).
struct AuthCounters {
  std::int64_t unsigned_messages = 0, unknown_key = 0, bad_tag = 0, wrong_channel = 0, wrong_source = 0;
};

// One applied maintenance event, stored in the commit that holds the state it produced.
struct MaintenanceEntry {
  std::uint32_t segment = 0;
  std::int64_t utime = 0;
  MaintenanceKind kind = MaintenanceKind::None;
};

// A decoded measurement (views into the receive buffer).
struct Measurement {
  std::int64_t utime = 0;
  std::string_view segment_id, source_id, kind;
  double settlement_mm = 0.0, sigma_mm = 0.0;
};

// One applied measurement, stored in the commit that holds the posterior it produced (fixed
// size: the source id is copied into the entry, no allocation).
struct MeasurementEntry {
  std::uint32_t segment = 0;
  std::int64_t utime = 0;
  MeasurementKind kind = MeasurementKind::None;
  double settlement_mm = 0.0, sigma_mm = 0.0;
  double forecast_mm = 0.0;  // the calibration's P50 (theta = 1) at utime, what it was compared with
  std::array<char, kMaxIdLength> source{};
  std::uint8_t source_len = 0;
  std::string_view source_id() const { return {source.data(), source_len}; }
};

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
  Status status = Status::Ok;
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

  // One load count. now_wall_s: the receipt time on the wall clock (Unix s), for staleness
  // and the future-time window.
  Outcome apply(const LoadCount& m, double now_wall_s);
  // Counts a load count that could not be decoded.
  void count_malformed() { count(Outcome::Malformed); }
  // Counts a message refused by authentication (any type): rejected, and by its reason.
  void count_unauthenticated(AuthResult why);
  const AuthCounters& auth_counters() const { return auth_; }
  // One maintenance event: tamping resets the settlement since tamping; renewal also resets
  // breakage. Identity (segment, utime, kind): the segment's last applied event again is a
  // duplicate; an older one, or one older than the segment's newest applied count, is out of
  // order; utime <= 0, an unknown kind or a bad id is malformed; more than max_future_us past
  // both the newest message and now_wall_s (the receipt time) is rejected (runtime/README.md).
  Outcome maintenance(std::string_view segment_id, std::string_view kind, std::int64_t utime, double now_wall_s);
  // Counts a maintenance event that could not be decoded.
  void count_malformed_maintenance() {
    count(Outcome::Malformed);
    count_in(maint_counters_, Outcome::Malformed);
  }

  // One settlement measurement: assimilated into the segment's posterior (runtime/README.md,
  // "Measured settlement"). Identity (segment, utime): the last applied one's utime again is a
  // duplicate; an older one, or one from before the segment's last maintenance event, is out of
  // order; bad ids, an unknown kind, utime <= 0, non-finite or absurd values are malformed;
  // too far in the future is rejected.
  Outcome measure(const Measurement& m, double now_wall_s);
  // Counts a measurement that could not be decoded.
  void count_malformed_measurement() {
    count(Outcome::Malformed);
    count_in(meas_counters_, Outcome::Malformed);
  }
  // The P50 settlement of the calibration (theta = 1) at utime: the stored one, or before the
  // newest count, traced back along the P50 curve at the segment's traffic rate and load factor.
  double forecast_at(const Segment& s, std::int64_t utime) const;
  // The curves a segment's predictions use: the calibration's P10/P50/P90 until it is measured,
  // then the P50 curve scaled by the posterior's theta quantiles; and its settlement on them.
  std::array<laws::Law, 3> curves(const Posterior& p) const;
  static std::array<double, 3> band(const std::array<double, 3>& state_mm, const Posterior& p);
  double prior_sigma_ln() const { return sigma0_; }

  Prediction predict(const Segment& s, double now_wall_s) const;
  bool is_stale(const Segment& s, double now_wall_s) const {
    return s.last_receipt_wall_s >= 0.0 && now_wall_s - s.last_receipt_wall_s > set_.stale_after_s;
  }
  // Re-evaluates every segment's staleness at now_wall_s; a segment whose staleness changed goes
  // into changed() so its new status is published. Returns the number of stale segments.
  int update_stale(double now_wall_s);
  // Cycles at the reference load that give the segment's P50 settlement: s50(N) = S50.
  double equivalent_cycles(const Segment& s) const { return cal_.settlement[1].inverse(s.settlement_mm[1]); }
  // Settlement increment for n cycles at load factor F on curve b (strain hardening).
  static double harden(const laws::Law& law, double s_mm, double factor, double cycles);

  // Every message, load counts and maintenance events together (runtime_status_t).
  const Counters& counters() const { return counters_; }
  Counters& counters() { return counters_; }
  // Maintenance events only (a part of counters()).
  const Counters& maintenance_counters() const { return maint_counters_; }
  // Measurements only (a part of counters()).
  const Counters& measurement_counters() const { return meas_counters_; }
  std::vector<Segment>& segments() { return segments_; }
  const std::vector<Segment>& segments() const { return segments_; }
  std::vector<Cursor>& cursors() { return cursors_; }
  const std::vector<Source>& sources() const { return sources_; }
  // The newest utime of an applied message (restored from the segments' stored state).
  std::int64_t newest_utime() const { return newest_utime_; }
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
  // Applied maintenance events not yet stored (the store drains them on each commit).
  std::vector<MaintenanceEntry>& maintenance_log() { return maint_log_; }
  // Applied measurements not yet stored (likewise).
  std::vector<MeasurementEntry>& measurement_log() { return meas_log_; }
  // Indices of the segments changed since the caller last cleared the list, each once, in the
  // order they changed; the publisher walks this instead of every segment.
  std::vector<std::uint32_t>& changed() { return changed_; }
  void set_commit_hook(CommitHook* h) { hook_ = h; }
  // Distinct sources none of whose counts was applied for stale_after_s.
  int stale_sources(double now_wall_s) const;
  Segment* find_segment(std::string_view id);

 private:
  Calibration cal_;
  Settings set_;
  std::vector<Segment> segments_;
  std::vector<Cursor> cursors_;
  std::vector<Source> sources_;
  std::unordered_map<std::string, std::size_t, TransparentHash, std::equal_to<>> seg_index_;
  // Cursor key: the source id's length in decimal, ':', the source id, the segment id (built in
  // a reused buffer): unambiguous for any bytes in either id.
  std::unordered_map<std::string, std::size_t, TransparentHash, std::equal_to<>> cur_index_;
  std::unordered_map<std::string, std::size_t, TransparentHash, std::equal_to<>> src_index_;
  std::string key_;
  std::int64_t newest_utime_ = 0;
  Counters counters_, maint_counters_, meas_counters_;
  AuthCounters auth_;
  std::vector<MaintenanceEntry> maint_log_;
  std::vector<MeasurementEntry> meas_log_;
  double sigma0_ = 0.01;  // prior of ln theta
  std::vector<std::uint32_t> changed_;
  std::vector<AuditEntry> audit_;
  CommitHook* hook_ = nullptr;
  std::vector<float> bin_load_;
  std::vector<std::int64_t> bin_axles_;
  void ensure_bins(Cursor& c, int n);
  bool audit_on_ = false;
  std::int64_t audit_overflow_ = 0;
  void mark_changed(Segment& s);
  const std::string& cursor_key(std::string_view source_id, std::string_view segment_id);
  static Outcome count_in(Counters& c, Outcome o);
  Outcome count(Outcome o) { return count_in(counters_, o); }
  // More than max_future_us past both the newest applied utime and the receipt time: the
  // receipt time keeps a line that was silent (or a daemon that was down) for longer than
  // max_future_us from rejecting every count after it; the newest utime, restored from the
  // store, stops a count far in the future from moving "newest" with it.
  bool too_far_ahead(std::int64_t utime, double now_wall_s) const;
  // The steps of apply(): field validation; future time, ordering and jump checks (which give
  // each bin's base count and the total increment); the settlement model; the traffic rate;
  // the cursor's new counts; the audit entry.
  bool valid(const LoadCount& m) const;
  bool valid(const Measurement& m) const;
  Outcome check_order(const LoadCount& m, const Cursor* cur, std::array<std::int64_t, kMaxBins>& base,
                      std::int64_t& total) const;
  double condition_factor(double q_pa, float speed_kmh) const;
  void advance_model(Segment& seg, const LoadCount& m, const std::array<std::int64_t, kMaxBins>& base,
                     double& cycles, double& factor_cycles) const;
  void advance_rate(Segment& seg, std::int64_t utime, double cycles, double factor_cycles) const;
  void store_counts(Cursor& cur, const LoadCount& m, double now_wall_s);
  void record_audit(const Segment& seg, const Cursor& cur, const LoadCount& m, std::int64_t total, double cycles);
};

}  // namespace ts::runtime
