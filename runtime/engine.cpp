#include "engine.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ts::runtime {

Engine::Engine(Calibration calibration, Settings settings) : cal_(calibration), set_(settings) {
  key_.reserve(2 * kMaxIdLength + 2);
}

Segment& Engine::add_segment(const Segment& s) {
  seg_index_[s.id] = segments_.size();
  segments_.push_back(s);
  // Each segment is in changed() at most once, so this capacity keeps the message path free of
  // allocation.
  if (changed_.capacity() < segments_.size()) changed_.reserve(2 * segments_.size());
  return segments_.back();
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

Cursor& Engine::add_cursor(const Cursor& c, const float* loads, const std::int64_t* axles) {
  key_.assign(c.source_id).append(1, '\n').append(c.segment_id);
  cur_index_[key_] = cursors_.size();
  cursors_.push_back(c);
  Cursor& nc = cursors_.back();
  nc.bins_cap = 0;
  ensure_bins(nc, std::max(1, c.n_bins));
  for (int k = 0; k < c.n_bins; ++k) {
    bin_load_[nc.bins_at + static_cast<std::uint32_t>(k)] = loads ? loads[k] : 0.0f;
    bin_axles_[nc.bins_at + static_cast<std::uint32_t>(k)] = axles ? axles[k] : 0;
  }
  const Segment* s = find_segment(c.segment_id);
  cursors_.back().segment = s ? static_cast<std::uint32_t>(s - segments_.data()) : UINT32_MAX;
  return cursors_.back();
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

Outcome Engine::apply(const LoadCount& m, double now_wall_s) {
  ++counters_.received;
  // Field validation: everything finite and in range before anything is touched.
  auto malformed = [&] {
    ++counters_.malformed;
    return Outcome::Malformed;
  };
  if (m.source_id.empty() || m.source_id.size() > kMaxIdLength || m.segment_id.empty() ||
      m.segment_id.size() > kMaxIdLength) {
    return malformed();
  }
  if (m.n_bins < 1 || m.n_bins > kMaxBins || m.utime <= 0 || m.seq < 0 || m.boot_id < 0) return malformed();
  if (!std::isfinite(m.speed_kmh) || m.speed_kmh < 0.0f || m.speed_kmh > 1000.0f) return malformed();
  for (int k = 0; k < m.n_bins; ++k) {
    const float a = m.axle_load_t[static_cast<std::size_t>(k)];
    if (!std::isfinite(a) || !(a > 0.0f) || a > set_.max_axle_t) return malformed();
    if (m.axles[static_cast<std::size_t>(k)] < 0) return malformed();
    if (k > 0 && !(a > m.axle_load_t[static_cast<std::size_t>(k - 1)])) return malformed();
  }
  // One hash lookup once a source is known: its cursor holds the segment's index.
  key_.assign(m.source_id).append(1, '\n').append(m.segment_id);
  auto it = cur_index_.find(std::string_view(key_));
  Cursor* cur = it == cur_index_.end() ? nullptr : &cursors_[it->second];
  Segment* seg = cur ? (cur->segment == UINT32_MAX ? nullptr : &segments_[cur->segment]) : find_segment(m.segment_id);
  if (!seg) {
    ++counters_.unknown_segment;
    return Outcome::UnknownSegment;
  }
  if (newest_utime_ > 0 && m.utime > newest_utime_ + set_.max_future_us) {
    ++counters_.rejected;
    return Outcome::Rejected;
  }
  bool fresh = false;
  if (!cur) {
    Cursor c;
    c.source_id.assign(m.source_id);
    c.segment_id.assign(m.segment_id);
    c.boot_id = m.boot_id;
    c.seq = -1;
    c.n_bins = m.n_bins;
    cur = &add_cursor(c);
    fresh = true;
  }
  // Ordering: a smaller boot_id, or an older seq within the boot, is out of order; the same
  // seq again is a duplicate; a larger boot_id starts new counters from zero.
  std::array<std::int64_t, kMaxBins> base{};
  if (!fresh) {
    if (m.boot_id < cur->boot_id) {
      ++counters_.out_of_order;
      return Outcome::OutOfOrder;
    }
    if (m.boot_id == cur->boot_id) {
      if (m.seq == cur->seq) {
        ++counters_.duplicate;
        return Outcome::Duplicate;
      }
      if (m.seq < cur->seq) {
        ++counters_.out_of_order;
        return Outcome::OutOfOrder;
      }
      // Same boot: the bins must be the same and no count may go down.
      if (m.n_bins != cur->n_bins) {
        ++counters_.rejected;
        return Outcome::Rejected;
      }
      const float* cl = loads(*cur);
      const std::int64_t* ca = axles(*cur);
      for (int k = 0; k < m.n_bins; ++k) {
        const std::size_t u = static_cast<std::size_t>(k);
        if (m.axle_load_t[u] != cl[k] || m.axles[u] < ca[k]) {
          ++counters_.rejected;
          return Outcome::Rejected;
        }
        base[u] = ca[k];
      }
    }
  }
  std::int64_t total = 0;
  for (int k = 0; k < m.n_bins; ++k) total += m.axles[static_cast<std::size_t>(k)] - base[static_cast<std::size_t>(k)];
  if (total > set_.max_axles_per_message) {
    ++counters_.rejected;
    return Outcome::Rejected;
  }
  if (hook_ && (seg->pending || cur->pending)) hook_->before_change(*seg, cur);
  // Apply: each bin's cycles advance every band's curve by strain hardening.
  double cycles_all = 0.0, factor_cycles = 0.0;
  for (int k = 0; k < m.n_bins; ++k) {
    const std::size_t u = static_cast<std::size_t>(k);
    const std::int64_t d = m.axles[u] - base[u];
    if (d <= 0) continue;
    const double n = static_cast<double>(d) * set_.cycles_per_axle;
    const double q = set_.reference_stress_pa * m.axle_load_t[u] / set_.reference_axle_t;
    const double F = laws::load_factor(q, set_.reference_stress_pa, cal_.load_exponent);
    for (std::size_t b = 0; b < 3; ++b) seg->settlement_mm[b] = harden(cal_.settlement[b], seg->settlement_mm[b], F, n);
    seg->breakage_cycles += n * F;
    cycles_all += n;
    factor_cycles += n * F;
  }
  seg->axles_total += total;
  // Traffic in message time: this message's cycles happened in (last_utime, utime]; cycles at
  // an unchanged utime wait in pending_cycles; the first message of a segment starts the clock.
  // Rate and mean load factor are moving averages with one time constant; a message with no
  // new axles lowers the rate, as it should.
  if (seg->last_utime > 0 && m.utime > seg->last_utime) {
    const double dt = 1e-6 * static_cast<double>(m.utime - seg->last_utime);
    const double keep = std::exp(-dt / set_.rate_time_constant_s);
    const double inst = (seg->pending_cycles + cycles_all) / dt;
    seg->rate_cycles_per_s = seg->rate_cycles_per_s == 0.0 ? inst : inst + keep * (seg->rate_cycles_per_s - inst);
    seg->pending_cycles = 0.0;
    seg->factor_weight *= keep;
  } else if (seg->last_utime > 0) {
    seg->pending_cycles += cycles_all;
  }
  if (cycles_all > 0.0) {
    seg->mean_factor = (seg->mean_factor * seg->factor_weight + factor_cycles) / (seg->factor_weight + cycles_all);
    seg->factor_weight += cycles_all;
  }
  seg->last_utime = std::max(seg->last_utime, m.utime);
  seg->last_receipt_wall_s = now_wall_s;
  mark_changed(*seg);
  newest_utime_ = std::max(newest_utime_, m.utime);
  cur->boot_id = m.boot_id;
  cur->seq = m.seq;
  cur->n_bins = m.n_bins;
  ensure_bins(*cur, m.n_bins);
  for (int k = 0; k < m.n_bins; ++k) {
    bin_load_[cur->bins_at + static_cast<std::uint32_t>(k)] = m.axle_load_t[static_cast<std::size_t>(k)];
    bin_axles_[cur->bins_at + static_cast<std::uint32_t>(k)] = m.axles[static_cast<std::size_t>(k)];
  }
  cur->last_receipt_wall_s = now_wall_s;
  cur->dirty = true;
  if (audit_on_) {
    if (audit_.size() < audit_.capacity()) {
      AuditEntry a;
      a.segment = static_cast<std::uint32_t>(seg - segments_.data());
      a.cursor = static_cast<std::uint32_t>(cur - cursors_.data());
      a.utime = m.utime;
      a.boot_id = m.boot_id;
      a.seq = m.seq;
      a.axles = total;
      a.cycles = cycles_all;
      a.settlement_mm = seg->settlement_mm[1];
      audit_.push_back(a);
    } else {
      ++audit_overflow_;
    }
  }
  ++counters_.applied;
  return Outcome::Applied;
}

bool Engine::maintenance(std::string_view segment_id, std::string_view kind, std::int64_t utime) {
  Segment* s = find_segment(segment_id);
  if (!s) return false;
  if (kind != "tamping" && kind != "renewal") return false;
  if (hook_ && s->pending) hook_->before_change(*s, nullptr);
  s->settlement_mm = {0.0, 0.0, 0.0};
  if (kind == "renewal") s->breakage_cycles = 0.0;
  s->last_maintenance_utime = utime;
  mark_changed(*s);
  return true;
}

Prediction Engine::predict(const Segment& s, double now_wall_s) const {
  Prediction p;
  p.segment = &s;
  p.utime = s.last_utime;
  p.p10_mm = s.settlement_mm[0];
  p.settlement_mm = s.settlement_mm[1];
  p.p90_mm = s.settlement_mm[2];
  p.breakage = cal_.has_breakage ? cal_.breakage.value(s.breakage_cycles) : 0.0;
  // Time to the limit on each curve at the current traffic (rate and mean load factor): the
  // P90 settlement curve gives the earliest (P10) time.
  const std::array<std::int64_t*, 3> out = {&p.limit_p90_utime, &p.limit_p50_utime, &p.limit_p10_utime};
  for (std::size_t b = 0; b < 3; ++b) {
    const double S = s.settlement_mm[b];
    std::int64_t t = -1;
    if (s.limit_mm > 0.0 && S >= s.limit_mm) {
      t = s.last_utime;
    } else if (s.limit_mm > 0.0 && s.rate_cycles_per_s > 0.0) {
      const double F = s.mean_factor;
      const double n_now = cal_.settlement[b].inverse(S / F);
      const double n_lim = cal_.settlement[b].inverse(s.limit_mm / F);
      const double secs = (n_lim - n_now) / s.rate_cycles_per_s;
      if (std::isfinite(secs) && secs <= set_.horizon_s) t = s.last_utime + static_cast<std::int64_t>(secs * 1e6);
    }
    *out[b] = t;
  }
  if (s.last_receipt_wall_s >= 0.0 && now_wall_s - s.last_receipt_wall_s > set_.stale_after_s) {
    p.status = 3;
  } else if (s.limit_mm > 0.0 && p.settlement_mm >= s.limit_mm) {
    p.status = 2;
  } else if (s.warning_mm > 0.0 && p.settlement_mm >= s.warning_mm) {
    p.status = 1;
  }
  return p;
}

int Engine::stale_sources(double now_wall_s) const {
  int n = 0;
  for (const Cursor& c : cursors_) n += c.last_receipt_wall_s >= 0.0 && now_wall_s - c.last_receipt_wall_s > set_.stale_after_s;
  return n;
}

}  // namespace ts::runtime
