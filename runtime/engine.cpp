#include "engine.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

namespace ts::runtime {

bool valid_id(std::string_view id) {
  if (id.empty() || id.size() > kMaxIdLength) return false;
  for (const char ch : id) {
    const auto b = static_cast<unsigned char>(ch);
    if (b < 0x20 || b == 0x7f) return false;
  }
  return true;
}

MaintenanceKind parse_maintenance_kind(std::string_view kind) {
  if (kind == "tamping") return MaintenanceKind::Tamping;
  if (kind == "renewal") return MaintenanceKind::Renewal;
  return MaintenanceKind::None;
}

const char* maintenance_kind_name(MaintenanceKind k) {
  switch (k) {
    case MaintenanceKind::Tamping: return "tamping";
    case MaintenanceKind::Renewal: return "renewal";
    case MaintenanceKind::None: break;
  }
  return "none";
}

MeasurementKind parse_measurement_kind(std::string_view kind) {
  if (kind == "geometry_car") return MeasurementKind::GeometryCar;
  if (kind == "levelling") return MeasurementKind::Levelling;
  if (kind == "sensor") return MeasurementKind::Sensor;
  return MeasurementKind::None;
}

const char* measurement_kind_name(MeasurementKind k) {
  switch (k) {
    case MeasurementKind::GeometryCar: return "geometry_car";
    case MeasurementKind::Levelling: return "levelling";
    case MeasurementKind::Sensor: return "sensor";
    case MeasurementKind::None: break;
  }
  return "none";
}

Engine::Engine(Calibration calibration, Settings settings)
    : cal_(calibration), set_(settings), sigma0_(ts::runtime::prior_sigma_ln(calibration.settlement)) {
  key_.reserve(2 * kMaxIdLength + 24);
  maint_log_.reserve(256);  // the daemon commits after each applied event; this never fills
  meas_log_.reserve(256);   // likewise for measurements
}

Segment& Engine::add_segment(const Segment& s) {
  seg_index_[s.id] = segments_.size();
  segments_.push_back(s);
  // Each segment is in changed() at most once, so this capacity keeps the message path free of
  // allocation.
  if (changed_.capacity() < segments_.size()) changed_.reserve(2 * segments_.size());
  // The future-time check goes on from the stored state: the newest applied message is the
  // newest count or maintenance event of some segment.
  newest_utime_ = std::max({newest_utime_, s.last_utime, s.last_maintenance_utime, s.last_measurement_utime});
  // The quantiles follow from the stored sums and this calibration's prior.
  Segment& added = segments_.back();
  if (added.posterior.measured())
    added.posterior.theta = theta_quantiles(sigma0_, added.posterior.info_a, added.posterior.info_b);
  return added;
}

void Engine::reserve_segments(std::size_t n) {
  segments_.reserve(n);
  seg_index_.reserve(n);
  changed_.reserve(n);
}

void Engine::reserve_cursors(std::size_t n) {
  cursors_.reserve(n);
  cur_index_.reserve(n);
  bin_load_.reserve(8 * n);  // room for 8 bins a cursor before the pools grow
  bin_axles_.reserve(8 * n);
}

void Engine::ensure_bins(Cursor& c, int n) {
  const std::uint32_t need = static_cast<std::uint32_t>(n);
  if (need <= c.bins_cap) return;
  // A new slot at the end (a restarted counter with more bins; the old slot is left unused).
  c.bins_at = static_cast<std::uint32_t>(bin_load_.size());
  c.bins_cap = need;
  bin_load_.resize(bin_load_.size() + need, 0.0f);
  bin_axles_.resize(bin_axles_.size() + need, 0);
}

void Engine::mark_changed(Segment& s) {
  s.dirty = true;
  if (!s.publish) {
    s.publish = true;
    changed_.push_back(static_cast<std::uint32_t>(&s - segments_.data()));
  }
}

const std::string& Engine::cursor_key(std::string_view source_id, std::string_view segment_id) {
  char len[24];
  const auto r = std::to_chars(len, len + sizeof len, source_id.size());
  key_.assign(len, r.ptr).append(1, ':').append(source_id).append(segment_id);
  return key_;
}

Cursor& Engine::add_cursor(const Cursor& c, const float* loads, const std::int64_t* axles) {
  cur_index_[cursor_key(c.source_id, c.segment_id)] = cursors_.size();
  cursors_.push_back(c);
  Cursor& nc = cursors_.back();
  nc.bins_cap = 0;
  ensure_bins(nc, std::max(1, c.n_bins));
  for (int k = 0; k < c.n_bins; ++k) {
    bin_load_[nc.bins_at + static_cast<std::uint32_t>(k)] = loads ? loads[k] : 0.0f;
    bin_axles_[nc.bins_at + static_cast<std::uint32_t>(k)] = axles ? axles[k] : 0;
  }
  const Segment* s = find_segment(c.segment_id);
  nc.segment = s ? static_cast<std::uint32_t>(s - segments_.data()) : UINT32_MAX;
  auto [it, added] = src_index_.try_emplace(c.source_id, sources_.size());
  if (added) sources_.push_back(Source{});
  nc.source = static_cast<std::uint32_t>(it->second);
  Source& src = sources_[it->second];
  src.last_receipt_wall_s = std::max(src.last_receipt_wall_s, c.last_receipt_wall_s);
  return nc;
}

Segment* Engine::find_segment(std::string_view id) {
  auto it = seg_index_.find(id);
  return it == seg_index_.end() ? nullptr : &segments_[it->second];
}

double Engine::harden(const laws::Law& law, double s_mm, double factor, double cycles) {
  if (!(cycles > 0.0) || !(factor > 0.0)) return s_mm;
  // N* such that F s(N*) = S, then S' = F s(N* + n).
  const double n_star = law.inverse(s_mm / factor);
  if (!std::isfinite(n_star)) return s_mm;  // the law at this load never gets there
  return factor * law.value(n_star + cycles);
}

Outcome Engine::count_in(Counters& c, Outcome o) {
  ++c.received;
  switch (o) {
    case Outcome::Applied: ++c.applied; break;
    case Outcome::Duplicate: ++c.duplicate; break;
    case Outcome::OutOfOrder: ++c.out_of_order; break;
    case Outcome::Malformed: ++c.malformed; break;
    case Outcome::UnknownSegment: ++c.unknown_segment; break;
    case Outcome::Rejected: ++c.rejected; break;
  }
  return o;
}

// Everything finite and in range before anything is looked up.
bool Engine::valid(const LoadCount& m) const {
  if (!valid_id(m.source_id) || !valid_id(m.segment_id)) return false;
  if (m.n_bins < 1 || m.n_bins > kMaxBins || m.utime <= 0 || m.seq < 0 || m.boot_id < 0) return false;
  if (!std::isfinite(m.speed_kmh) || m.speed_kmh < 0.0f || m.speed_kmh > 1000.0f) return false;
  for (int k = 0; k < m.n_bins; ++k) {
    const float a = m.axle_load_t[static_cast<std::size_t>(k)];
    if (!std::isfinite(a) || !(a > 0.0f) || a > set_.max_axle_t) return false;
    if (m.axles[static_cast<std::size_t>(k)] < 0) return false;
    if (k > 0 && !(a > m.axle_load_t[static_cast<std::size_t>(k - 1)])) return false;
  }
  return true;
}

// Ordering against the cursor (none yet: a new counter from zero): a smaller boot_id, or an
// older seq within the boot, is out of order; the same seq again a duplicate; a larger boot_id
// starts new counters from zero. Within a boot the bins must be the same and no count may go
// down. The increment is summed with overflow checks: each bin's difference is >= 0 and at
// most its count, but the sum of crafted bins can pass int64, and so can the segment's total.
Outcome Engine::check_order(const LoadCount& m, const Cursor* cur, std::array<std::int64_t, kMaxBins>& base,
                            std::int64_t& total) const {
  base.fill(0);
  if (cur && m.boot_id < cur->boot_id) return Outcome::OutOfOrder;
  if (cur && m.boot_id == cur->boot_id) {
    if (m.seq == cur->seq) return Outcome::Duplicate;
    if (m.seq < cur->seq) return Outcome::OutOfOrder;
    if (m.n_bins != cur->n_bins) return Outcome::Rejected;
    const float* cl = loads(*cur);
    const std::int64_t* ca = axles(*cur);
    for (int k = 0; k < m.n_bins; ++k) {
      const std::size_t u = static_cast<std::size_t>(k);
      if (m.axle_load_t[u] != cl[k] || m.axles[u] < ca[k]) return Outcome::Rejected;
      base[u] = ca[k];
    }
  }
  total = 0;
  for (int k = 0; k < m.n_bins; ++k) {
    const std::size_t u = static_cast<std::size_t>(k);
    const std::int64_t d = m.axles[u] - base[u];  // 0 <= base <= axles: cannot overflow
    if (d > set_.max_axles_per_message || __builtin_add_overflow(total, d, &total)) return Outcome::Rejected;
  }
  return total > set_.max_axles_per_message ? Outcome::Rejected : Outcome::Applied;
}

// The calibration's condition factor G for a bin's stress q and the train's speed. A row with
// the whole factor model (runtime/calibration_factors.hpp) gives G(q, -, f) with the loading
// frequency f = v / cycle_length_m (speed 0 = unknown: the reference frequency; the segment's
// confinement is not known here: the reference confinement); an older row gives (q/q_ref)^n.
// Beyond a stress-ratio law's failure line G is infinite: capped at kMaxConditionFactor, so a
// segment loaded past failure reaches its limit at once instead of storing infinity.
double Engine::condition_factor(double q_pa, float speed_kmh) const {
  if (!cal_.has_factors) return laws::load_factor(q_pa, set_.reference_stress_pa, cal_.load_exponent);
  const double f = speed_kmh > 0.0f ? laws::frequency_from_speed(speed_kmh, set_.cycle_length_m)
                                    : std::numeric_limits<double>::quiet_NaN();
  const double G = cal_.factors.factor(q_pa, std::numeric_limits<double>::quiet_NaN(), f);
  return std::isfinite(G) ? G : kMaxConditionFactor;
}

// Each bin's cycles advance every band's curve by strain hardening, and the breakage.
void Engine::advance_model(Segment& seg, const LoadCount& m, const std::array<std::int64_t, kMaxBins>& base,
                           double& cycles, double& factor_cycles) const {
  cycles = factor_cycles = 0.0;
  for (int k = 0; k < m.n_bins; ++k) {
    const std::size_t u = static_cast<std::size_t>(k);
    const std::int64_t d = m.axles[u] - base[u];
    if (d <= 0) continue;
    const double n = static_cast<double>(d) * set_.cycles_per_axle;
    const double q = set_.reference_stress_pa * m.axle_load_t[u] / set_.reference_axle_t;
    const double F = condition_factor(q, m.speed_kmh);
    for (std::size_t b = 0; b < 3; ++b) seg.settlement_mm[b] = harden(cal_.settlement[b], seg.settlement_mm[b], F, n);
    seg.breakage_cycles += n * F;
    cycles += n;
    factor_cycles += n * F;
  }
}

// Traffic in message time: a message's cycles happened in (last_utime, utime]; cycles at an
// unchanged utime wait in pending_cycles; the first message of a segment starts the clock.
// Rate and mean load factor are moving averages with one time constant; a message with no new
// axles lowers the rate, as it should.
void Engine::advance_rate(Segment& seg, std::int64_t utime, double cycles, double factor_cycles) const {
  if (seg.last_utime > 0 && utime > seg.last_utime) {
    const double dt = 1e-6 * static_cast<double>(utime - seg.last_utime);
    const double keep = std::exp(-dt / set_.rate_time_constant_s);
    const double inst = (seg.pending_cycles + cycles) / dt;
    seg.rate_cycles_per_s = seg.rate_cycles_per_s == 0.0 ? inst : inst + keep * (seg.rate_cycles_per_s - inst);
    seg.pending_cycles = 0.0;
    seg.factor_weight *= keep;
  } else if (seg.last_utime > 0) {
    seg.pending_cycles += cycles;
  }
  if (cycles > 0.0) {
    seg.mean_factor = (seg.mean_factor * seg.factor_weight + factor_cycles) / (seg.factor_weight + cycles);
    seg.factor_weight += cycles;
  }
  seg.last_utime = std::max(seg.last_utime, utime);
}

void Engine::store_counts(Cursor& cur, const LoadCount& m, double now_wall_s) {
  cur.boot_id = m.boot_id;
  cur.seq = m.seq;
  cur.n_bins = m.n_bins;
  ensure_bins(cur, m.n_bins);
  for (int k = 0; k < m.n_bins; ++k) {
    bin_load_[cur.bins_at + static_cast<std::uint32_t>(k)] = m.axle_load_t[static_cast<std::size_t>(k)];
    bin_axles_[cur.bins_at + static_cast<std::uint32_t>(k)] = m.axles[static_cast<std::size_t>(k)];
  }
  cur.last_receipt_wall_s = now_wall_s;
  Source& src = sources_[cur.source];
  src.last_receipt_wall_s = std::max(src.last_receipt_wall_s, now_wall_s);
  cur.dirty = true;
}

void Engine::record_audit(const Segment& seg, const Cursor& cur, const LoadCount& m, std::int64_t total, double cycles) {
  if (!audit_on_) return;
  if (audit_.size() == audit_.capacity()) {
    ++audit_overflow_;
    return;
  }
  AuditEntry a;
  a.segment = static_cast<std::uint32_t>(&seg - segments_.data());
  a.cursor = static_cast<std::uint32_t>(&cur - cursors_.data());
  a.utime = m.utime;
  a.boot_id = m.boot_id;
  a.seq = m.seq;
  a.axles = total;
  a.cycles = cycles;
  a.settlement_mm = seg.settlement_mm[1];
  audit_.push_back(a);
}

Outcome Engine::apply(const LoadCount& m, double now_wall_s) {
  if (!valid(m)) return count(Outcome::Malformed);
  // One hash lookup once a source is known: its cursor holds the segment's index.
  auto it = cur_index_.find(std::string_view(cursor_key(m.source_id, m.segment_id)));
  Cursor* cur = it == cur_index_.end() ? nullptr : &cursors_[it->second];
  Segment* seg = cur ? (cur->segment == UINT32_MAX ? nullptr : &segments_[cur->segment]) : find_segment(m.segment_id);
  if (!seg) return count(Outcome::UnknownSegment);
  if (too_far_ahead(m.utime, now_wall_s)) return count(Outcome::Rejected);
  std::array<std::int64_t, kMaxBins> base;
  std::int64_t total = 0;
  const Outcome o = check_order(m, cur, base, total);
  if (o != Outcome::Applied) return count(o);
  std::int64_t new_total = 0;
  if (__builtin_add_overflow(seg->axles_total, total, &new_total)) return count(Outcome::Rejected);
  // Only now, with the message accepted, is a new (source, segment) counter created: a
  // rejected first message leaves nothing behind that a restart would not also have.
  if (!cur) {
    Cursor c;
    c.source_id.assign(m.source_id);
    c.segment_id.assign(m.segment_id);
    c.boot_id = m.boot_id;
    c.seq = -1;
    c.n_bins = m.n_bins;
    cur = &add_cursor(c);
  }
  if (hook_ && (seg->pending || cur->pending)) hook_->before_change(*seg, cur);
  double cycles = 0.0, factor_cycles = 0.0;
  advance_model(*seg, m, base, cycles, factor_cycles);
  seg->axles_total = new_total;
  advance_rate(*seg, m.utime, cycles, factor_cycles);
  seg->last_receipt_wall_s = now_wall_s;
  seg->stale = false;
  mark_changed(*seg);
  newest_utime_ = std::max(newest_utime_, m.utime);
  store_counts(*cur, m, now_wall_s);
  record_audit(*seg, *cur, m, total, cycles);
  return count(Outcome::Applied);
}

bool Engine::too_far_ahead(std::int64_t utime, double now_wall_s) const {
  // Nothing applied yet: no reference (the first message sets it). The receipt time only ever
  // widens the window, so a board whose clock is unset (1970) works as with the newest alone.
  if (newest_utime_ <= 0) return false;
  const double now_us = now_wall_s * 1e6;
  const std::int64_t wall = now_us > 0.0 && now_us < 9e18 ? static_cast<std::int64_t>(now_us) : 0;
  // Subtraction, not ref + max_future_us: both are positive, so it cannot overflow.
  return utime - std::max(newest_utime_, wall) > set_.max_future_us;
}

Outcome Engine::maintenance(std::string_view segment_id, std::string_view kind_name, std::int64_t utime,
                            double now_wall_s) {
  auto done = [&](Outcome o) {
    count_in(maint_counters_, o);
    return count(o);
  };
  const MaintenanceKind kind = parse_maintenance_kind(kind_name);
  if (!valid_id(segment_id) || kind == MaintenanceKind::None || utime <= 0) return done(Outcome::Malformed);
  Segment* s = find_segment(segment_id);
  if (!s) return done(Outcome::UnknownSegment);
  if (too_far_ahead(utime, now_wall_s)) return done(Outcome::Rejected);
  // Events are ordered by (utime, kind); the segment remembers its last applied one.
  const auto key = std::make_pair(utime, kind);
  const auto last = std::make_pair(s->last_maintenance_utime, s->last_maintenance_kind);
  if (key == last) return done(Outcome::Duplicate);
  // Older than the last event, or than traffic already applied: applying it would erase that
  // traffic's settlement, so it is refused (never re-ordered).
  if (key < last || utime < s->last_utime) return done(Outcome::OutOfOrder);
  if (hook_ && s->pending) hook_->before_change(*s, nullptr);
  s->settlement_mm = {0.0, 0.0, 0.0};
  // Tamping rearranges the same ballast: what was learnt about the segment (its posterior over
  // theta) is kept. Renewal replaces the ballast the calibration's spread describes: back to the
  // prior.
  if (kind == MaintenanceKind::Renewal) {
    s->breakage_cycles = 0.0;
    s->posterior = Posterior{};
  }
  s->last_maintenance_utime = utime;
  s->last_maintenance_kind = kind;
  mark_changed(*s);
  newest_utime_ = std::max(newest_utime_, utime);
  maint_log_.push_back(MaintenanceEntry{static_cast<std::uint32_t>(s - segments_.data()), utime, kind});
  return done(Outcome::Applied);
}

bool Engine::valid(const Measurement& m) const {
  if (!valid_id(m.segment_id) || !valid_id(m.source_id) || parse_measurement_kind(m.kind) == MeasurementKind::None)
    return false;
  if (m.utime <= 0 || !std::isfinite(m.settlement_mm) || !std::isfinite(m.sigma_mm)) return false;
  return m.settlement_mm >= set_.min_measured_mm && m.settlement_mm <= set_.max_measured_mm &&
         m.sigma_mm >= set_.min_sigma_mm && m.sigma_mm <= set_.max_sigma_mm;
}

double Engine::forecast_at(const Segment& s, std::int64_t utime) const {
  const double S = s.settlement_mm[1];
  const double F = s.mean_factor;
  if (utime >= s.last_utime || !(s.rate_cycles_per_s > 0.0) || !(F > 0.0) || !(S > 0.0)) return S;
  // The cycles counted after utime, at the traffic rate, come off the P50 curve.
  const laws::Law& law = cal_.settlement[1];
  const double n = law.inverse(S / F) - s.rate_cycles_per_s * 1e-6 * static_cast<double>(s.last_utime - utime);
  return n > 0.0 && std::isfinite(n) ? F * law.value(n) : 0.0;
}

Outcome Engine::measure(const Measurement& m, double now_wall_s) {
  auto done = [&](Outcome o) {
    count_in(meas_counters_, o);
    return count(o);
  };
  if (!valid(m)) return done(Outcome::Malformed);
  Segment* s = find_segment(m.segment_id);
  if (!s) return done(Outcome::UnknownSegment);
  if (too_far_ahead(m.utime, now_wall_s)) return done(Outcome::Rejected);
  if (m.utime == s->last_measurement_utime) return done(Outcome::Duplicate);
  // Measured before the last applied one, or before the last tamping or renewal (it measured
  // settlement the maintenance has since removed).
  if (m.utime < s->last_measurement_utime || m.utime < s->last_maintenance_utime) return done(Outcome::OutOfOrder);
  if (hook_ && s->pending) hook_->before_change(*s, nullptr);
  const double forecast = forecast_at(*s, m.utime);
  assimilate(s->posterior, sigma0_, forecast, m.settlement_mm, m.sigma_mm);
  s->last_measurement_utime = m.utime;
  mark_changed(*s);
  newest_utime_ = std::max(newest_utime_, m.utime);
  MeasurementEntry e;
  e.segment = static_cast<std::uint32_t>(s - segments_.data());
  e.utime = m.utime;
  e.kind = parse_measurement_kind(m.kind);
  e.settlement_mm = m.settlement_mm;
  e.sigma_mm = m.sigma_mm;
  e.forecast_mm = forecast;
  e.source_len = static_cast<std::uint8_t>(m.source_id.size());
  std::copy(m.source_id.begin(), m.source_id.end(), e.source.begin());
  meas_log_.push_back(e);
  return done(Outcome::Applied);
}

std::array<laws::Law, 3> Engine::curves(const Posterior& p) const {
  if (!p.measured()) return cal_.settlement;
  const laws::Law& law = cal_.settlement[1];
  return {law.scaled(p.theta[0]), law.scaled(p.theta[1]), law.scaled(p.theta[2])};
}

std::array<double, 3> Engine::band(const std::array<double, 3>& state_mm, const Posterior& p) {
  if (!p.measured()) return state_mm;
  return {p.theta[0] * state_mm[1], p.theta[1] * state_mm[1], p.theta[2] * state_mm[1]};
}

void Engine::count_unauthenticated(AuthResult why) {
  switch (why) {
    case AuthResult::Ok: return;
    case AuthResult::Malformed: count(Outcome::Malformed); return;
    case AuthResult::Unsigned: ++auth_.unsigned_messages; break;
    case AuthResult::UnknownKey: ++auth_.unknown_key; break;
    case AuthResult::BadTag: ++auth_.bad_tag; break;
    case AuthResult::WrongChannel: ++auth_.wrong_channel; break;
    case AuthResult::WrongSource: ++auth_.wrong_source; break;
  }
  count(Outcome::Rejected);
}

int Engine::update_stale(double now_wall_s) {
  int n = 0;
  for (Segment& s : segments_) {
    const bool st = is_stale(s, now_wall_s);
    n += st;
    if (st == s.stale) continue;
    s.stale = st;
    // Published, not stored: staleness follows from last_receipt_wall_s, which is.
    if (!s.publish) {
      s.publish = true;
      changed_.push_back(static_cast<std::uint32_t>(&s - segments_.data()));
    }
  }
  return n;
}

Prediction Engine::predict(const Segment& s, double now_wall_s) const {
  Prediction p;
  p.segment = &s;
  p.utime = s.last_utime;
  // A measured segment: the P50 curve scaled by the posterior's theta quantiles.
  const std::array<laws::Law, 3> law = curves(s.posterior);
  const std::array<double, 3> band_mm = band(s.settlement_mm, s.posterior);
  p.p10_mm = band_mm[0];
  p.settlement_mm = band_mm[1];
  p.p90_mm = band_mm[2];
  p.breakage = cal_.has_breakage ? cal_.breakage.value(s.breakage_cycles) : 0.0;
  // Time to the limit on each curve at the current traffic (rate and mean load factor): the
  // P90 settlement curve gives the earliest (P10) time.
  const std::array<std::int64_t*, 3> out = {&p.limit_p90_utime, &p.limit_p50_utime, &p.limit_p10_utime};
  for (std::size_t b = 0; b < 3; ++b) {
    const double S = band_mm[b];
    std::int64_t t = -1;
    if (s.limit_mm > 0.0 && S >= s.limit_mm) {
      t = s.last_utime;
    } else if (s.limit_mm > 0.0 && s.rate_cycles_per_s > 0.0) {
      const double F = s.mean_factor;
      const double n_now = law[b].inverse(S / F);
      const double n_lim = law[b].inverse(s.limit_mm / F);
      const double secs = (n_lim - n_now) / s.rate_cycles_per_s;
      // The conversion and the sum are range-checked (a configured horizon could pass int64 µs).
      if (std::isfinite(secs) && secs >= 0.0 && secs <= set_.horizon_s && secs * 1e6 < 9e18 &&
          __builtin_add_overflow(s.last_utime, static_cast<std::int64_t>(secs * 1e6), &t)) {
        t = -1;
      }
    }
    *out[b] = t;
  }
  // Both thresholds inclusive: at exactly warning_mm the status is Warning.
  if (is_stale(s, now_wall_s)) {
    p.status = Status::Stale;
  } else if (s.limit_mm > 0.0 && p.settlement_mm >= s.limit_mm) {
    p.status = Status::Limit;
  } else if (s.warning_mm > 0.0 && p.settlement_mm >= s.warning_mm) {
    p.status = Status::Warning;
  }
  return p;
}

int Engine::stale_sources(double now_wall_s) const {
  int n = 0;
  for (const Source& c : sources_) n += c.last_receipt_wall_s >= 0.0 && now_wall_s - c.last_receipt_wall_s > set_.stale_after_s;
  return n;
}

}  // namespace ts::runtime
