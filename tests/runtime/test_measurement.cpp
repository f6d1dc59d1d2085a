// Measured settlement (runtime/README.md, "Measured settlement"): the posterior over the
// settlement scale factor theta against closed forms, the exactly-once rules, tamping and
// renewal, persistence and the upgrade of a database written by the previous runtime, and the
// assimilation on synthetic truth (coverage of the P10-P90 band, the error of the P50 time to
// the limit as measurements arrive, the due list).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "fixtures.hpp"
#include "posterior.hpp"
#include "tracksettle/settlement_measurement_t.hpp"

using namespace ts::runtime;
using namespace ts::runtime::test;

namespace {

constexpr std::int64_t kHourUs = 3600000000LL;
constexpr std::int64_t kDayUs = 24 * kHourUs;
constexpr std::int64_t kT0 = 1767225600000000LL;  // message(...) stamps seq k at kT0 + k hours

tracksettle::settlement_measurement_t measurement(const char* seg, std::int64_t utime, double mm, double sigma = 1.5,
                                                  const char* kind = "geometry_car") {
  tracksettle::settlement_measurement_t m;
  m.utime = utime;
  m.segment_id = seg;
  m.settlement_mm = mm;
  m.sigma_mm = sigma;
  m.source_id = "car-1";
  m.kind = kind;
  return m;
}

// Through the encoder and the hand decoder, as the daemon receives it.
Outcome feed_m(Engine& e, const tracksettle::settlement_measurement_t& m, double now = 0.0) {
  std::vector<unsigned char> buf(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  Measurement d;
  REQUIRE(decode_measurement(buf.data(), buf.size(), d));
  return e.measure(d, now);
}

// Standard normal quantile by bisection on erfc (independent of the posterior code).
double normal_quantile(double p) {
  double lo = -10.0, hi = 10.0;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// The posterior's quantiles by brute force in theta itself (not ln theta): 2e5-point midpoint
// rule of LogNormal(theta; 0, s0) exp(-A theta^2/2 + B theta) over (0, hi].
std::array<double, 3> brute_quantiles(double s0, double a, double b, double hi) {
  const int n = 200000;
  std::vector<double> w(n);
  double peak = -INFINITY;
  for (int k = 0; k < n; ++k) {
    const double t = hi * (k + 0.5) / n, u = std::log(t);
    w[static_cast<std::size_t>(k)] = -u - 0.5 * u * u / (s0 * s0) - 0.5 * a * t * t + b * t;
    peak = std::max(peak, w[static_cast<std::size_t>(k)]);
  }
  double total = 0.0;
  for (double& x : w) total += (x = std::exp(x - peak));
  std::array<double, 3> out{};
  const std::array<double, 3> q = {0.1, 0.5, 0.9};
  for (std::size_t j = 0; j < 3; ++j) {
    double c = 0.0;
    int k = 0;
    while (k < n - 1 && c + w[static_cast<std::size_t>(k)] < q[j] * total) c += w[static_cast<std::size_t>(k++)];
    out[j] = hi * (k + (q[j] * total - c) / w[static_cast<std::size_t>(k)]) / n;
  }
  return out;
}

}  // namespace

TEST_CASE("posterior over theta: prior, sharp-likelihood limit and brute-force integration", "[runtime][measurement]") {
  // The fixture calibration: log law, P10 1.5 + 1.2 ln N, P90 2.5 + 1.8 ln N. sigma0 is the mean
  // of ln(s90/s10) / (2 z90) over N = 1e3..1e7 (runtime/posterior.hpp), computed here by hand.
  double sum = 0.0;
  for (double N : {1e3, 1e4, 1e5, 1e6, 1e7}) sum += std::log((2.5 + 1.8 * std::log(N)) / (1.5 + 1.2 * std::log(N)));
  const double s0 = sum / 5.0 / (2.0 * normal_quantile(0.9));
  const Engine e = make_engine();
  CHECK(e.prior_sigma_ln() == Approx(s0).epsilon(1e-12));
  // No data: the log-normal prior, theta_q = exp(z_q s0). The grid quantiles are linear
  // interpolations on 512 points over the mass: 1e-4 relative.
  const auto prior = theta_quantiles(s0, 0.0, 0.0);
  CHECK(prior[0] == Approx(std::exp(-kZ90 * s0)).epsilon(1e-4));
  CHECK(prior[1] == Approx(1.0).epsilon(1e-4));
  CHECK(prior[2] == Approx(std::exp(kZ90 * s0)).epsilon(1e-4));
  // Many precise measurements: the likelihood dominates, the posterior tends to
  // Normal(B/A, 1/A) (Bernstein-von Mises); 400 measurements of s = 10 mm with sigma 1 mm
  // reading theta = 1.3: A = 4e4, sd = 0.005. The prior shifts the mean by
  // -(ln 1.3 / s0^2) / (A 1.3) ~ 3e-4 at most (its log-gradient over the likelihood's curvature).
  {
    Posterior p;
    for (int k = 0; k < 400; ++k) assimilate(p, s0, 10.0, 13.0, 1.0);
    CHECK(p.info_a == Approx(4e4));
    CHECK(p.theta[1] == Approx(1.3).margin(5e-4));
    CHECK(p.theta[2] - p.theta[0] == Approx(2.0 * kZ90 * 0.005).epsilon(0.02));
  }
  // In between (one measurement as informative as the prior): against brute force in theta.
  for (const auto& [a, b] : {std::pair{30.0, 45.0}, std::pair{400.0, 300.0}, std::pair{2.0, 6.0}}) {
    INFO("A " << a << " B " << b);
    const auto got = theta_quantiles(s0, a, b);
    const auto ref = brute_quantiles(s0, a, b, 6.0);
    for (std::size_t j = 0; j < 3; ++j) CHECK(got[j] == Approx(ref[j]).epsilon(2e-4));
  }
}

TEST_CASE("measurements: every outcome counted, nothing but an applied one changes state", "[runtime][measurement]") {
  Engine e = make_engine();
  REQUIRE(feed(e, message("seg-0", 1, {0, 1000, 0})) == Outcome::Applied);
  const std::int64_t t = kT0 + kHourUs;  // the count's time
  auto unchanged = [&](const Posterior& before) {
    const Posterior& p = e.find_segment("seg-0")->posterior;
    return p.measurements == before.measurements && p.info_a == before.info_a && p.info_b == before.info_b &&
           p.theta == before.theta;
  };
  const Posterior none = e.find_segment("seg-0")->posterior;
  const std::vector<std::pair<tracksettle::settlement_measurement_t, Outcome>> bad = {
      {measurement("seg-0", t, NAN), Outcome::Malformed},
      {measurement("seg-0", t, INFINITY), Outcome::Malformed},
      {measurement("seg-0", t, 5000.0), Outcome::Malformed},     // > max_measured_mm
      {measurement("seg-0", t, -500.0), Outcome::Malformed},     // < min_measured_mm
      {measurement("seg-0", t, 12.0, 0.0), Outcome::Malformed},  // sigma 0 would be infinitely sure
      {measurement("seg-0", t, 12.0, -1.0), Outcome::Malformed},
      {measurement("seg-0", t, 12.0, NAN), Outcome::Malformed},
      {measurement("seg-0", t, 12.0, 1e6), Outcome::Malformed},
      {measurement("seg-0", t, 12.0, 1.5, "drone"), Outcome::Malformed},
      {measurement("seg-0", 0, 12.0), Outcome::Malformed},
      {measurement("seg-0\n", t, 12.0), Outcome::Malformed},
      {measurement("seg-9", t, 12.0), Outcome::UnknownSegment},
      {measurement("seg-0", t + 3 * kDayUs, 12.0), Outcome::Rejected},  // > max_future_us ahead
  };
  for (const auto& [m, o] : bad) {
    INFO(m.segment_id << " " << m.settlement_mm << " " << m.sigma_mm << " " << m.kind << " " << m.utime);
    CHECK(feed_m(e, m) == o);
    CHECK(unchanged(none));
  }
  auto src = measurement("seg-0", t, 12.0);
  src.source_id = "car\x7f";
  CHECK(feed_m(e, src) == Outcome::Malformed);
  CHECK(e.measurement_log().empty());
  // Applied once; the same datagram again is a duplicate; an older one out of order.
  CHECK(feed_m(e, measurement("seg-0", t, 12.0)) == Outcome::Applied);
  const Posterior once = e.find_segment("seg-0")->posterior;
  CHECK(once.measurements == 1);
  CHECK(feed_m(e, measurement("seg-0", t, 12.0)) == Outcome::Duplicate);
  CHECK(feed_m(e, measurement("seg-0", t - kHourUs, 11.0)) == Outcome::OutOfOrder);
  CHECK(unchanged(once));
  // Measured before a tamping: out of order (it saw settlement the tamping removed).
  e.maintenance("seg-0", "tamping", t + 2 * kHourUs, 0.0);
  CHECK(feed_m(e, measurement("seg-0", t + kHourUs, 11.0)) == Outcome::OutOfOrder);
  CHECK(unchanged(once));
  const Counters& m = e.measurement_counters();
  CHECK(m.received == static_cast<std::int64_t>(bad.size()) + 5);
  CHECK(m.applied == 1);
  CHECK(m.duplicate == 1);
  CHECK(m.out_of_order == 2);
  CHECK(m.unknown_segment == 1);
  CHECK(m.rejected == 1);
  CHECK(m.malformed == static_cast<std::int64_t>(bad.size()) - 1);  // + the bad source, - unknown, - future
  CHECK(e.counters().received == m.received + 1 + e.maintenance_counters().received);
  CHECK(e.measurement_log().size() == 1);
}

TEST_CASE("a measurement is compared with the forecast of its own time; tamping keeps what was learnt, renewal does not",
          "[runtime][measurement]") {
  Engine e = make_engine();
  // 24 counts an hour apart, 1,000 axles each at 30 t (F = 1, load exponent 1): a constant rate
  // of 1000/3600 cycles/s once the second count has set it.
  for (int k = 1; k <= 24; ++k) REQUIRE(feed(e, message("seg-0", k, {0, 0, 1000 * k}, 1, {20.f, 25.f, 30.f})) == Outcome::Applied);
  const Segment& s = *e.find_segment("seg-0");
  // Log law s50 = 2 + 1.5 ln N: at the newest count N = 24,000; 5 h earlier, N = 19,000.
  CHECK(e.forecast_at(s, kT0 + 24 * kHourUs) == Approx(2.0 + 1.5 * std::log(24000.0)).epsilon(1e-12));
  CHECK(e.forecast_at(s, kT0 + 19 * kHourUs) == Approx(2.0 + 1.5 * std::log(19000.0)).epsilon(1e-9));
  CHECK(e.forecast_at(s, kT0 + 30 * kHourUs) == s.settlement_mm[1]);  // newer than the counts: as counted
  // A measurement of 1.4 times the forecast, delivered 5 h late.
  const double f19 = 2.0 + 1.5 * std::log(19000.0);
  REQUIRE(feed_m(e, measurement("seg-0", kT0 + 19 * kHourUs, 1.4 * f19, 0.5)) == Outcome::Applied);
  CHECK(e.measurement_log().back().forecast_mm == Approx(f19).epsilon(1e-9));
  CHECK(s.posterior.info_a == Approx(f19 * f19 / 0.25).epsilon(1e-9));
  CHECK(s.posterior.info_b == Approx(f19 * 1.4 * f19 / 0.25).epsilon(1e-9));
  const Posterior learnt = s.posterior;
  CHECK(learnt.theta[1] > 1.3);  // pulled from the prior's 1 towards the measured 1.4
  CHECK(learnt.theta[1] < 1.4);
  REQUIRE(learnt.theta[1] * s.settlement_mm[1] < 30.0);  // not at the limit yet
  // Predictions are the P50 curve scaled by the theta quantiles.
  const Prediction p = e.predict(s, 0.0);
  CHECK(p.settlement_mm == Approx(learnt.theta[1] * s.settlement_mm[1]));
  CHECK(p.p10_mm == Approx(learnt.theta[0] * s.settlement_mm[1]));
  CHECK(p.p90_mm == Approx(learnt.theta[2] * s.settlement_mm[1]));
  // Time to the 30 mm limit on the scaled P50 curve: theta (2 + 1.5 ln N) = 30 at the current
  // rate (closed form, as in the runtime tests' unmeasured case).
  const double n_lim = std::exp((30.0 / learnt.theta[1] - 2.0) / 1.5);
  const double secs = (n_lim - 24000.0) / (1000.0 / 3600.0);
  CHECK(static_cast<double>(p.limit_p50_utime - s.last_utime) == Approx(secs * 1e6).epsilon(1e-6));
  CHECK(p.limit_p10_utime <= p.limit_p50_utime);
  // Tamping: the settlement goes, the posterior stays.
  REQUIRE(e.maintenance("seg-0", "tamping", kT0 + 24 * kHourUs, 0.0) == Outcome::Applied);
  CHECK(s.settlement_mm[1] == 0.0);
  CHECK(s.posterior.theta == learnt.theta);
  CHECK(s.posterior.info_a == learnt.info_a);
  // Renewal: new ballast, back to the prior.
  REQUIRE(e.maintenance("seg-0", "renewal", kT0 + 24 * kHourUs, 0.0) == Outcome::Applied);
  CHECK_FALSE(s.posterior.measured());
  CHECK(s.posterior.info_a == 0.0);
}

TEST_CASE("posterior and measurement log survive restarts; a crash keeps both or neither", "[runtime][measurement][store]") {
  const std::string db = fresh_db("ts_measurement_store.sqlite", 2);
  Posterior stored;
  {
    Store st(db);
    Engine e(st.load_calibration(0), Settings{});
    st.load(e);
    e.set_commit_hook(&st);
    for (int k = 1; k <= 3; ++k) REQUIRE(feed(e, message("seg-0", k, {0, 1000 * k, 0})) == Outcome::Applied);
    REQUIRE(feed_m(e, measurement("seg-0", kT0 + 3 * kHourUs, 20.0)) == Outcome::Applied);
    st.commit(e);
    stored = e.find_segment("seg-0")->posterior;
    // An incremental commit in flight when the next measurement arrives: the transaction holds
    // the posterior of the moment it began, the new measurement waits for the next one.
    REQUIRE(feed(e, message("seg-0", 4, {0, 4000, 0})) == Outcome::Applied);
    st.begin_commit(e);
    REQUIRE(feed_m(e, measurement("seg-0", kT0 + 4 * kHourUs, 22.0)) == Outcome::Applied);
    REQUIRE(st.continue_commit(e, 1000));
    // "Crash": the store is closed without committing the second measurement.
    e.set_commit_hook(nullptr);
  }
  Store st(db);
  Engine e(st.load_calibration(0), Settings{});
  st.load(e);
  const Segment& s = *e.find_segment("seg-0");
  CHECK(s.posterior.measurements == stored.measurements);
  CHECK(s.posterior.info_a == stored.info_a);
  CHECK(s.posterior.info_b == stored.info_b);
  CHECK(s.posterior.theta == stored.theta);  // recomputed from the sums: the same numbers
  CHECK(s.last_measurement_utime == kT0 + 3 * kHourUs);
  CHECK(s.axles_total == 4000);  // the count before the measurement was committed
  sqlite3_stmt* q = nullptr;
  REQUIRE(sqlite3_prepare_v2(st.handle(), "SELECT COUNT(*), MAX(utime), MAX(forecast_mm), MAX(kind) FROM measurement", -1, &q,
                             nullptr) == SQLITE_OK);
  REQUIRE(sqlite3_step(q) == SQLITE_ROW);
  CHECK(sqlite3_column_int(q, 0) == 1);
  CHECK(sqlite3_column_int64(q, 1) == kT0 + 3 * kHourUs);
  CHECK(sqlite3_column_double(q, 2) == Approx(2.0 + 1.5 * std::log(3000.0)));
  CHECK(std::string(reinterpret_cast<const char*>(sqlite3_column_text(q, 3))) == "geometry_car");
  sqlite3_finalize(q);
  // The re-sent measurement after the restart: a duplicate; the lost one is applied now.
  CHECK(feed_m(e, measurement("seg-0", kT0 + 3 * kHourUs, 20.0)) == Outcome::Duplicate);
  CHECK(feed_m(e, measurement("seg-0", kT0 + 4 * kHourUs, 22.0)) == Outcome::Applied);
  // The newest message time includes measurements.
  CHECK(e.newest_utime() == kT0 + 4 * kHourUs);
}

TEST_CASE("a schema-3 database written by the previous runtime is upgraded in place", "[runtime][measurement][store]") {
  const std::string db = test_db_path("ts_v3_main.sqlite");
  std::filesystem::copy_file(std::string(TRACKSETTLE_SOURCE_DIR) + "/tests/runtime/data/v3_main.sqlite", db);
  // What it holds before the upgrade, read with SQLite alone.
  auto rows = [&](const std::string& sql) {
    sqlite3* h = nullptr;
    REQUIRE(sqlite3_open(db.c_str(), &h) == SQLITE_OK);
    std::vector<std::string> out;
    sqlite3_exec(
        h, sql.c_str(),
        [](void* o, int n, char** v, char**) {
          std::string r;
          for (int k = 0; k < n; ++k) r += std::string(v[k] ? v[k] : "NULL") + "|";
          static_cast<std::vector<std::string>*>(o)->push_back(r);
          return 0;
        },
        &out, nullptr);
    sqlite3_close(h);
    return out;
  };
  const std::string v3_cols =
      "segment_id, calibration_id, axles_total, equivalent_cycles, settlement_p10_mm, settlement_mm, settlement_p90_mm, "
      "breakage_cycles, rate_cycles_per_s, mean_factor, factor_weight, last_utime, pending_cycles, "
      "last_maintenance_utime, last_maintenance_kind, last_heard_unix_s";
  const auto state = rows("SELECT " + v3_cols + " FROM segment_state ORDER BY segment_id");
  const auto cursors = rows("SELECT * FROM source_cursor ORDER BY segment_id");
  const auto maint = rows("SELECT * FROM maintenance");
  const auto audit = rows("SELECT * FROM audit ORDER BY rowid");
  REQUIRE(rows("PRAGMA user_version") == std::vector<std::string>{"3|"});
  REQUIRE(state.size() == 3);
  REQUIRE(maint.size() == 1);
  REQUIRE(audit.size() == 30);
  {
    Store st(db);
    Engine e(st.load_calibration(0), Settings{});
    st.load(e);
    CHECK(e.find_segment("seg-1")->last_maintenance_kind == MaintenanceKind::Tamping);
    CHECK_FALSE(e.find_segment("seg-0")->posterior.measured());
    CHECK(e.find_segment("seg-0")->axles_total == 40);
  }
  CHECK(rows("PRAGMA user_version") == std::vector<std::string>{std::to_string(Store::kSchemaVersion) + "|"});
  CHECK(rows("SELECT " + v3_cols + " FROM segment_state ORDER BY segment_id") == state);
  CHECK(rows("SELECT * FROM source_cursor ORDER BY segment_id") == cursors);
  CHECK(rows("SELECT * FROM maintenance") == maint);
  CHECK(rows("SELECT * FROM audit ORDER BY rowid") == audit);
  CHECK(rows("SELECT measurements, theta_p50, last_measurement_utime FROM segment_state WHERE segment_id = 'seg-2'") ==
        std::vector<std::string>{"0|1.0|0|"});
  // And it goes on: a measurement is applied and stored.
  Store st(db);
  Engine e(st.load_calibration(0), Settings{});
  st.load(e);
  const Segment& s = *e.find_segment("seg-2");
  CHECK(feed_m(e, measurement("seg-2", s.last_utime, 2.0 * s.settlement_mm[1])) == Outcome::Applied);
  st.commit(e);
  CHECK(rows("SELECT COUNT(*) FROM measurement") == std::vector<std::string>{"1|"});
}

namespace {

// Synthetic truth: a power-law calibration S = K1 N^0.2 with K1 = 0.8 / 1.0 / 1.25 on the
// P10 / P50 / P90 curves (sigma0 = ln(1.25/0.8) / (2 z90) = 0.174), all axles at the 30 t
// reference (F = 1), so the forecast of a segment is s50(N) exactly and its truth theta s50(N).
Calibration power_calibration() {
  Calibration c;
  c.id = 1;
  for (std::size_t b = 0; b < 3; ++b) c.settlement[b] = {ts::laws::Family::Power, {std::array{0.8, 1.0, 1.25}[b], 0.2, 0.0}};
  return c;
}

struct Line {
  Engine engine;
  std::vector<double> theta, axles_per_day;
  Line(int n, std::mt19937_64& rng, double limit_mm, double horizon_years)
      : engine(power_calibration(), [&] {
          Settings s;
          s.horizon_s = horizon_years * 365.25 * 86400.0;
          return s;
        }()) {
    std::normal_distribution<double> z(0.0, 1.0);
    std::uniform_real_distribution<double> rate(50000.0, 100000.0);
    for (int k = 0; k < n; ++k) {
      Segment s;
      s.id = "seg-" + std::to_string(k);
      s.limit_mm = limit_mm;
      s.warning_mm = 0.8 * limit_mm;
      engine.add_segment(s);
      theta.push_back(std::exp(engine.prior_sigma_ln() * z(rng)));  // truth drawn from the prior
      axles_per_day.push_back(std::round(rate(rng)));
    }
  }
  // Day d's cumulative count on every segment (one source, one 30 t bin).
  void count(int d) {
    for (std::size_t k = 0; k < theta.size(); ++k) {
      auto m = message(("seg-" + std::to_string(k)).c_str(), d, {static_cast<std::int64_t>(axles_per_day[k] * d)}, 1, {30.0f});
      m.utime = kT0 + d * kDayUs;
      REQUIRE(feed(engine, m) == Outcome::Applied);
    }
  }
  double truth_mm(std::size_t k, int d) const { return theta[k] * std::pow(axles_per_day[k] * d, 0.2); }
  // True P50 time to the limit from day d, in days: theta (r t)^0.2 = limit.
  double truth_days_to_limit(std::size_t k, int d) const {
    const double n_lim = std::pow(engine.segments()[k].limit_mm / theta[k], 5.0);
    return n_lim / axles_per_day[k] - d;
  }
  double predicted_days_to_limit(std::size_t k) const {
    const Segment& s = engine.segments()[k];
    const Prediction p = engine.predict(s, 0.0);
    return p.limit_p50_utime < 0 ? INFINITY : 1e-6 * static_cast<double>(p.limit_p50_utime - s.last_utime) / 86400.0;
  }
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return 0.5 * (v[(v.size() - 1) / 2] + v[v.size() / 2]);
}

}  // namespace

TEST_CASE("synthetic truth: 200 segments measured every 4 weeks with sigma 1.5 mm", "[runtime][measurement][synthetic]") {
  std::mt19937_64 rng(20261217);
  std::normal_distribution<double> noise(0.0, 1.5);
  constexpr int kSegs = 200, kRounds = 13;  // a year of 4-weekly measurements
  // Limit 45 mm: s50 reaches it at N = 45^5 = 1.8e8 cycles, 5-10 years at 50,000-100,000
  // axles a day; theta from 0.6 to 1.6 takes it to 0.7-68 years (horizon 200 years).
  Line line(kSegs, rng, 45.0, 200.0);
  // Binomial(200, 0.8): mean 160, sd sqrt(200 0.8 0.2) = 5.66; two-sided 99.9 % (+-3.29 sd):
  // 142 to 178 segments with the truth inside their P10-P90.
  auto covered = [&] {
    int n = 0;
    for (std::size_t k = 0; k < kSegs; ++k) {
      const Posterior& p = line.engine.segments()[k].posterior;
      n += p.theta[0] <= line.theta[k] && line.theta[k] <= p.theta[2];
    }
    return n;
  };
  std::vector<double> median_err_days, median_rel_err;
  auto record_error = [&](int d) {
    std::vector<double> err, rel;
    for (std::size_t k = 0; k < kSegs; ++k) {
      const double truth = line.truth_days_to_limit(k, d), pred = line.predicted_days_to_limit(k);
      err.push_back(std::abs(pred - truth));
      rel.push_back(std::abs(pred - truth) / truth);
    }
    median_err_days.push_back(median(err));
    median_rel_err.push_back(median(rel));
  };
  int day = 0;
  std::vector<int> coverage;
  for (int round = 0; round <= kRounds; ++round) {
    for (int k = 0; k < 28; ++k) line.count(++day);
    if (round == 0) {
      record_error(day);  // before any measurement: the calibration's P50
      CHECK(covered() == 0);  // nothing measured: no posterior yet (the prior alone)
      CHECK(theta_quantiles(line.engine.prior_sigma_ln(), 0, 0)[1] == Approx(1.0).epsilon(1e-4));
    }
    if (round == kRounds) break;
    for (std::size_t k = 0; k < kSegs; ++k) {
      const double y = line.truth_mm(k, day) + noise(rng);
      const auto m = measurement(("seg-" + std::to_string(k)).c_str(), kT0 + day * kDayUs, y);
      REQUIRE(feed_m(line.engine, m) == Outcome::Applied);
    }
    record_error(day);
    coverage.push_back(covered());
  }
  std::printf("synthetic truth, %d segments, sigma 1.5 mm every 28 days:\n  measurements  P10-P90 coverage  "
              "median |P50 time-to-limit error| (days, relative)\n",
              kSegs);
  for (std::size_t r = 0; r < median_err_days.size(); ++r)
    std::printf("  %12zu  %16s  %10.1f  %6.3f\n", r, r == 0 ? "-" : std::to_string(coverage[r - 1]).c_str(),
                median_err_days[r], median_rel_err[r]);
  for (const int c : coverage) {
    CHECK(c >= 142);
    CHECK(c <= 178);
  }
  // The error falls as measurements arrive: by half after 3, by 4/5 after 13, and (a
  // year of them) the curve is non-increasing within the sampling noise of a median.
  CHECK(median_err_days[3] < 0.5 * median_err_days[0]);
  CHECK(median_err_days[kRounds] < 0.2 * median_err_days[0]);
  for (std::size_t r = 2; r < median_err_days.size(); ++r) CHECK(median_err_days[r] < 1.15 * median_err_days[r - 1]);
}

TEST_CASE("a segment measured far above its forecast moves up the due list", "[runtime][measurement][synthetic]") {
  std::mt19937_64 rng(7);
  Line line(20, rng, 45.0, 200.0);
  for (int d = 1; d <= 56; ++d) line.count(d);
  auto rank_of = [&](std::size_t who) {  // 1 = due first, by the P50 date
    const double mine = line.predicted_days_to_limit(who);
    int r = 1;
    for (std::size_t k = 0; k < line.theta.size(); ++k) r += k != who && line.predicted_days_to_limit(k) < mine;
    return r;
  };
  // The segment due last by the calibration alone (nothing measured yet).
  std::size_t last = 0;
  for (std::size_t k = 0; k < line.theta.size(); ++k)
    if (line.predicted_days_to_limit(k) > line.predicted_days_to_limit(last)) last = k;
  REQUIRE(rank_of(last) == 20);
  const Segment& s = line.engine.segments()[last];
  REQUIRE(feed_m(line.engine, measurement(s.id.c_str(), s.last_utime, 2.0 * s.settlement_mm[1])) == Outcome::Applied);
  // Measured at twice its forecast: theta ~ 2 puts it at 45/2 = 22.5 mm of P50 settlement on
  // the calibration's curve, N = 22.5^5 = 5.8e6 cycles, under 4 months away: first.
  CHECK(rank_of(last) == 1);
}
