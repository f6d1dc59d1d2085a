// The task farm against a reference model of its documented rules (campaign/farm.hpp), driven by
// random interleavings of hand-outs, ends of every kind and coordinator restarts; the farm's
// state goes through the campaign database exactly as the coordinator writes it (a row on each
// hand-out and each end) and a restart reads it back from there alone.
#include <filesystem>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "campaign/farm.hpp"
#include "results/results_db.hpp"

namespace fs = std::filesystem;
using ts::campaign::Ending;
using ts::campaign::Farm;
using ts::results::TaskRecord;

namespace {

// The rules, written out plainly.
struct Model {
  struct T {
    std::string id, dep, status = "pending";
    bool sample = false;
    int attempts = 0;
  };
  std::vector<T> t;
  std::optional<std::size_t> next() const {
    for (std::size_t k = 0; k < t.size(); ++k) {
      if (t[k].status != "pending") continue;
      bool ready = true;
      for (const T& d : t)
        if (d.id == t[k].dep && d.status != "finished") ready = false;
      if (ready) return k;
    }
    return std::nullopt;
  }
  void end(std::size_t k, int code, bool stopped) {
    T& x = t[k];
    if (code == 0) x.status = "finished";
    else if (code == 5 || code == 2 || code == 4) x.status = "failed";
    else if (stopped && (code == 130 || code == 143)) x.status = "pending";
    else x.status = ++x.attempts >= 2 ? "failed" : "pending";
    if (x.sample && x.status == "failed")
      for (T& c : t)
        if (c.dep == x.id && c.status != "finished" && c.status != "failed") c.status = "failed";
  }
  void restart() {
    for (T& x : t)
      if (x.status == "running") x.status = "pending";
  }
};

}  // namespace

TEST_CASE("the farm follows its rules under random interleavings, ends and restarts", "[farm]") {
  const fs::path db_path = fs::temp_directory_path() / ("ts_farm_" + std::to_string(::getpid()) + ".sqlite");
  const std::vector<int> codes = {0, 0, 0, 5, 2, 4, 1, 3, 130, 143, 137, 139};
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    fs::remove(db_path);
    auto db = std::make_unique<ts::results::ResultsDb>(ts::results::ResultsDb::open(db_path.string()));
    // 1-3 samples, 2-9 cases, each case on a random sample (or the track's own: none).
    std::vector<TaskRecord> tasks;
    Model m;
    const int samples = 1 + static_cast<int>(rng() % 3), cases = 2 + static_cast<int>(rng() % 8);
    for (int s = 0; s < samples; ++s) {
      TaskRecord r;
      r.campaign = "f";
      r.task_id = "sample-s" + std::to_string(s + 1);
      r.kind = "sample";
      tasks.push_back(r);
      m.t.push_back({r.task_id, "", "pending", true, 0});
    }
    for (int c = 0; c < cases; ++c) {
      TaskRecord r;
      r.campaign = "f";
      r.task_id = "c" + std::to_string(c + 1);
      r.kind = "case";
      const int dep = static_cast<int>(rng() % static_cast<std::uint64_t>(samples + 1)) - 1;
      if (dep >= 0) r.depends_on = tasks[static_cast<std::size_t>(dep)].task_id;
      tasks.push_back(r);
      m.t.push_back({r.task_id, r.depends_on, "pending", false, 0});
    }
    for (std::size_t k = 0; k < tasks.size(); ++k) tasks[k].seq = static_cast<std::int64_t>(k);
    db->put_tasks(tasks);
    auto farm = std::make_unique<Farm>(db->read_tasks("f"));
    std::vector<std::size_t> running;
    for (int step = 0; step < 400 && !farm->all_ended(); ++step) {
      const auto op = rng() % 10;
      if (op < 4) {  // a free worker asks for a task
        const std::optional<std::size_t> want = m.next();
        const std::optional<std::size_t> got = farm->take("w");
        REQUIRE(got == want);
        if (got) {
          m.t[*got].status = "running";
          running.push_back(*got);
          db->put_tasks({farm->task(*got)});
        }
      } else if (op < 9 && !running.empty()) {  // a running task's process ends
        const std::size_t i = static_cast<std::size_t>(rng() % running.size());
        const std::size_t k = running[i];
        running.erase(running.begin() + static_cast<std::ptrdiff_t>(i));
        const int code = codes[static_cast<std::size_t>(rng() % codes.size())];
        const bool stopped = rng() % 4 == 0;
        const std::vector<std::size_t> changed = farm->end(k, ts::campaign::classify(code, stopped), code, "why " + std::to_string(code), 1.0);
        m.end(k, code, stopped);
        REQUIRE(changed.front() == k);
        db->end_task(farm->task(k), "");
        std::vector<TaskRecord> more;
        for (std::size_t j = 1; j < changed.size(); ++j) more.push_back(farm->task(changed[j]));
        if (!more.empty()) db->put_tasks(more);
        if (code != 0 && m.t[k].status == "failed") CHECK(farm->task(k).error.find("why " + std::to_string(code)) != std::string::npos);
      } else if (op == 9) {  // the coordinator dies and is restarted: only the database remains
        db.reset();
        db = std::make_unique<ts::results::ResultsDb>(ts::results::ResultsDb::open(db_path.string()));
        farm = std::make_unique<Farm>(db->read_tasks("f"));
        m.restart();
        running.clear();
      }
      for (std::size_t k = 0; k < m.t.size(); ++k) {
        INFO("step " << step << " task " << m.t[k].id);
        REQUIRE(farm->tasks()[k].status == m.t[k].status);
        REQUIRE(farm->tasks()[k].attempts == m.t[k].attempts);
      }
    }
    // Drive to the end: every task ends finished or failed, none twice at once.
    while (!farm->all_ended()) {
      const std::optional<std::size_t> k = farm->take("w");
      if (k) {
        farm->end(*k, Ending::Done, 0, "", 1.0);
        m.end(*k, 0, false);
      } else {
        for (std::size_t r : running) {
          farm->end(r, Ending::Done, 0, "", 1.0);
          m.end(r, 0, false);
        }
        running.clear();
      }
    }
    for (std::size_t k = 0; k < m.t.size(); ++k) {
      CHECK(farm->tasks()[k].status == m.t[k].status);
      const bool ended = m.t[k].status == "finished" || m.t[k].status == "failed";
      CHECK(ended);
    }
  }
  fs::remove(db_path);
}

TEST_CASE("classify: results, refusals, the campaign's own stops and crashes", "[farm]") {
  CHECK(ts::campaign::classify(0, false) == Ending::Done);
  CHECK(ts::campaign::classify(5, false) == Ending::BallastFailed);
  CHECK(ts::campaign::classify(2, true) == Ending::Refused);
  CHECK(ts::campaign::classify(4, false) == Ending::Refused);
  CHECK(ts::campaign::classify(130, true) == Ending::Stopped);
  CHECK(ts::campaign::classify(143, true) == Ending::Stopped);
  CHECK(ts::campaign::classify(130, false) == Ending::Crashed);  // stopped by someone else: counts
  CHECK(ts::campaign::classify(137, true) == Ending::Crashed);   // SIGKILL is never the campaign's
  CHECK(ts::campaign::classify(3, false) == Ending::Crashed);
}
