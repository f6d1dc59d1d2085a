// The results database (offline/results): schema migration of a contract-only (version 0)
// database in place, refusal of what it cannot read, random interleavings of writes and reopens
// against a reference model, and SIGKILLs at random points of a writer.
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <random>
#include <string>

#include "results/results_db.hpp"

using namespace ts;

namespace {

std::string fresh(const std::string& name) {
  const std::string p = (std::filesystem::temp_directory_path() / ("ts_results_" + name + "_" + std::to_string(::getpid()))).string();
  for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(p + ext);
  return p;
}

void sql(const std::string& path, const std::string& text) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
  REQUIRE(sqlite3_exec(db, text.c_str(), nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(db);
}

}  // namespace

TEST_CASE("a contract-only database (version 0) is read as it is and upgraded in place", "[results]") {
  const std::string p = fresh("v0");
  sql(p,
      "CREATE TABLE runs(run_id TEXT PRIMARY KEY, deviator_kpa REAL, confining_kpa REAL, frequency_hz REAL);"
      "CREATE TABLE cycles(run_id TEXT, cycle INTEGER, settlement_mm REAL, broken_bond_fraction REAL);"
      "INSERT INTO runs VALUES('a', 420, 10, 15);"
      "INSERT INTO cycles VALUES('a', 0, 0, 0), ('a', 10, 1.5, 0.01), ('a', 100, 2.5, NULL);");
  {
    const auto before = results::ResultsDb::open_read(p);
    CHECK(before.schema_version() == 0);
    const auto runs = before.read_runs();
    REQUIRE(runs.size() == 1);
    CHECK(runs[0].cycle.size() == 3);
    CHECK(std::isnan(runs[0].broken_bond_fraction[2]));
  }
  auto db = results::ResultsDb::open(p);
  CHECK(db.schema_version() == results::kSchemaVersion);
  const auto runs = db.read_runs();
  REQUIRE(runs.size() == 1);
  CHECK(runs[0].run.deviator_kpa == 420.0);
  CHECK(runs[0].settlement_mm[2] == 2.5);
  // The new columns exist and are written; the old rows are kept.
  db.put_cycles("a", {{.cycle = 1000, .settlement_mm = 3.0, .broken_bond_fraction = 0.02, .axial_strain_pct = 1.0}});
  CHECK(db.read_cycles("a").size() == 4);
  CHECK(db.read_cycles("a").back().axial_strain_pct == 1.0);
}

TEST_CASE("the results database refuses what it cannot read, and changes nothing", "[results]") {
  const std::string newer = fresh("newer");
  sql(newer, "CREATE TABLE runs(run_id TEXT PRIMARY KEY); PRAGMA user_version = 99;");
  CHECK_THROWS_WITH(results::ResultsDb::open(newer), Catch::Contains("newer than this build"));
  CHECK_THROWS_WITH(results::ResultsDb::open_read(newer), Catch::Contains("newer than this build"));
  const std::string broken = fresh("broken");
  sql(broken, "CREATE TABLE runs(run_id TEXT PRIMARY KEY, deviator_kpa REAL); INSERT INTO runs VALUES('x', 1);");
  CHECK_THROWS_WITH(results::ResultsDb::open(broken), Catch::Contains("lacks the contract column confining_kpa"));
  // Nothing was changed: still version 0, still no cycles table.
  const auto db = results::ResultsDb::open_read(broken);
  CHECK(db.schema_version() == 0);
  const std::string junk = fresh("junk");
  {
    std::FILE* f = std::fopen(junk.c_str(), "wb");
    std::fputs("this is not a database, it is a text file of some length to fill a page ......", f);
    std::fclose(f);
  }
  CHECK_THROWS_WITH(results::ResultsDb::open(junk), Catch::Contains(junk));
}

TEST_CASE("random interleavings of writes, truncations and reopens match a reference model", "[results]") {
  // Reference model of the documented rules: cycles keyed by (run, cycle), a rewrite replaces,
  // truncate_after(run, c) removes that run's cycles > c; runs keyed by id, put_run replaces.
  const std::string p = fresh("random");
  std::mt19937_64 rng(7);
  std::map<std::string, std::map<std::int64_t, double>> model;
  std::map<std::string, double> run_q;
  auto db = std::make_unique<results::ResultsDb>(results::ResultsDb::open(p));
  const std::vector<std::string> ids = {"a", "b", "c\nd", "'; DROP TABLE runs; --", ""};
  for (int op = 0; op < 600; ++op) {
    const std::string& id = ids[rng() % ids.size()];
    switch (rng() % 5) {
      case 0: {
        results::RunRecord r;
        r.run_id = id;
        r.deviator_kpa = static_cast<double>(rng() % 500);
        db->put_run(r);
        run_q[id] = r.deviator_kpa;
        break;
      }
      case 1:
      case 2: {
        std::vector<results::CycleRecord> rows;
        const int n = static_cast<int>(rng() % 4);
        for (int k = 0; k < n; ++k) {
          results::CycleRecord c;
          c.cycle = static_cast<std::int64_t>(rng() % 20);
          c.settlement_mm = static_cast<double>(rng() % 1000) / 10.0;
          rows.push_back(c);
          model[id][c.cycle] = c.settlement_mm;
        }
        db->put_cycles(id, rows);
        break;
      }
      case 3: {
        const std::int64_t c = static_cast<std::int64_t>(rng() % 20) - 1;
        db->truncate_after(id, c);
        auto& m = model[id];
        m.erase(m.upper_bound(c), m.end());
        break;
      }
      case 4:
        db.reset();
        db = std::make_unique<results::ResultsDb>(results::ResultsDb::open(p));
        break;
    }
  }
  for (const auto& [id, m] : model) {
    const auto rows = db->read_cycles(id);
    REQUIRE(rows.size() == m.size());
    auto it = m.begin();
    for (const auto& r : rows) {
      CHECK(r.cycle == it->first);
      CHECK(r.settlement_mm == it->second);
      ++it;
    }
  }
  const auto runs = db->read_runs();
  REQUIRE(runs.size() == run_q.size());
  for (const auto& r : runs) CHECK(r.run.deviator_kpa == run_q.at(r.run.run_id));
}

TEST_CASE("a writer killed at random points leaves whole batches only", "[results][kill]") {
  // The child writes batches of 50 cycles (one transaction each) with settlement = batch number;
  // killed anywhere, the database must open and hold whole batches 0..k-1, nothing torn.
  std::mt19937_64 rng(11);
  std::size_t most = 0;
  for (int trial = 0; trial < 8; ++trial) {
    const std::string p = fresh("kill" + std::to_string(trial));
    results::ResultsDb::open(p);  // created before the child starts
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      auto db = results::ResultsDb::open(p);
      for (int batch = 0;; ++batch) {
        std::vector<results::CycleRecord> rows(50);
        for (int k = 0; k < 50; ++k) {
          rows[static_cast<std::size_t>(k)].cycle = batch * 50 + k;
          rows[static_cast<std::size_t>(k)].settlement_mm = batch;
        }
        db.put_cycles("run", rows);
      }
    }
    ::usleep(static_cast<useconds_t>(20000 + rng() % 200000));
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    const auto db = results::ResultsDb::open(p);
    const auto rows = db.read_cycles("run");
    INFO("trial " << trial << ": " << rows.size() << " rows");
    CHECK(rows.size() % 50 == 0);
    most = std::max(most, rows.size());
    for (std::size_t k = 0; k < rows.size(); ++k) {
      CHECK(rows[k].cycle == static_cast<std::int64_t>(k));
      CHECK(rows[k].settlement_mm == static_cast<double>(k / 50));
    }
  }
  CHECK(most >= 100);  // the kills landed while batches were being written, not before the first
}
