#include "campaign/campaign.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "campaign/farm.hpp"
#include "campaign/plan.hpp"
#include "common/input.hpp"
#include "results/results_db.hpp"
#include "sim/track_config.hpp"

namespace ts::campaign {
namespace fs = std::filesystem;
namespace {

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_campaign_signal(int) { g_stop = 1; }

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Writes `text` to `p` unless it already holds it (atomically: a temporary, then rename).
void write_if_changed(const fs::path& p, const std::string& text) {
  if (fs::exists(p) && read_text(p) == text) return;
  const fs::path tmp = p.string() + ".tmp";
  {
    std::ofstream o(tmp, std::ios::binary | std::ios::trunc);
    o << text;
    if (!o.flush()) throw std::runtime_error(tmp.string() + ": cannot write");
  }
  fs::rename(tmp, p);
}

// One coordinator per campaign directory: a second one waits for the first one's task
// processes to stop (they hold the lock too: the descriptor is inherited), then gives up.
class DirLock {
 public:
  DirLock(const fs::path& p, const std::string& what) {
    fd_ = ::open(p.c_str(), O_RDWR | O_CREAT, 0644);  // no O_CLOEXEC: the task processes keep it
    if (fd_ < 0) throw io::InputError(p.string() + ": cannot open the campaign's lock file: " + std::strerror(errno));
    for (int k = 0; ::flock(fd_, LOCK_EX | LOCK_NB) != 0; ++k) {
      if (k == 0) std::fprintf(stderr, "campaign: %s is in use (another campaign process, or task processes still stopping); waiting up to 60 s\n", what.c_str());
      if (k >= 600) throw std::runtime_error(what + " is in use by another campaign process");
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  ~DirLock() { ::close(fd_); }
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;

 private:
  int fd_ = -1;
};

std::int64_t track_cycles(const Plan& p) {
  if (p.cycles > 0) return p.cycles;
  const toml::table t = io::parse_toml_file(p.track);
  return t["load"]["cycles"].value_or<std::int64_t>(10000);
}

std::string sample_task_id(std::int64_t seed) { return "sample-s" + std::to_string(seed); }

// The tasks of a plan: one sample per seed, then the cases.
std::vector<results::TaskRecord> tasks_of(const Plan& p) {
  std::vector<results::TaskRecord> out;
  for (std::int64_t seed : p.seeds) {
    results::TaskRecord t;
    t.campaign = p.name;
    t.task_id = sample_task_id(seed);
    t.kind = "sample";
    t.sample_seed = seed;
    t.params_json = "{\"seed\": " + std::to_string(seed) + "}";
    toml::table s = io::parse_toml_file(p.sample);
    if (!s.contains("sample")) s.insert("sample", toml::table{});
    toml::table* st = s["sample"].as_table();
    if (st == nullptr) throw io::InputError(p.file + ": sample = " + p.sample + ": `sample` there is not a table");
    st->insert_or_assign("seed", seed);
    std::ostringstream o;
    o << "# Sample of campaign " << p.name << ", seed " << seed << " (from " << fs::path(p.sample).filename().string() << ")\n" << s << "\n";
    t.config_toml = o.str();
    out.push_back(std::move(t));
  }
  const std::int64_t cycles = track_cycles(p);
  std::string own_sample;
  if (p.seeds.empty()) {
    const toml::table t = io::parse_toml_file(p.track);
    const auto s = t["sample"].value<std::string>();
    if (!s) throw io::InputError(p.file + ": track = " + p.track + ": it names no `sample` (give the plan a `sample` to prepare)");
    fs::path sp = *s;
    if (sp.is_relative()) sp = fs::path(p.track).parent_path() / sp;
    own_sample = fs::absolute(sp).lexically_normal().string();
  }
  for (const Case& c : p.cases) {
    results::TaskRecord t;
    t.campaign = p.name;
    t.task_id = c.id;
    t.kind = "case";
    t.run_id = run_id(p, c);
    t.point = c.point;
    t.sample_seed = c.sample_seed;
    t.params_json = values_json(p, c);
    if (c.sample_seed > 0) t.depends_on = sample_task_id(c.sample_seed);
    // Relative to the case's config file (DIR/cases/c001.toml): the campaign directory moves whole.
    const std::string sample = c.sample_seed > 0 ? "../samples/seed-" + std::to_string(c.sample_seed) + "/sample.toml" : own_sample;
    t.config_toml = case_track_toml(p, c, sample);
    t.cycles_planned = cycles;
    out.push_back(std::move(t));
  }
  for (std::size_t k = 0; k < out.size(); ++k) out[k].seq = static_cast<std::int64_t>(k);
  return out;
}

Launch launch_of(const results::TaskRecord& t, const fs::path& dir, const Plan& p) {
  Launch l;
  if (t.kind == "sample") {
    const fs::path d = dir / "samples" / ("seed-" + std::to_string(t.sample_seed));
    l.args = {"sample", "--config", d.string() + ".toml", "--out", d.string(), "--quiet", "--no-vtk"};
    if (p.keep_samples) l.args.push_back("--keep");
    l.out_dir = d.string();
    l.checkpoint = (d / "checkpoint.bin").string();
    l.log = d.string() + ".log";
  } else {
    const fs::path d = dir / "cases" / t.task_id;
    l.args = {"sim", "--config", d.string() + ".toml", "--out", d.string(), "--quiet", "--threads", std::to_string(p.threads),
              "--checkpoint-every", std::to_string(p.checkpoint_every)};
    l.out_dir = d.string();
    l.checkpoint = (d / "checkpoint.bin").string();
    l.log = d.string() + ".log";
    l.result_db = (d / "results.sqlite").string();
    l.run_id = t.run_id;
  }
  l.threads = p.threads;
  return l;
}

std::string format_duration(double s) {
  char buf[32];
  if (!std::isfinite(s)) return "?";
  if (s < 90) std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 5400) std::snprintf(buf, sizeof buf, "%.1f min", s / 60);
  else std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  return buf;
}

class LocalWorkers final : public Workers {
 public:
  explicit LocalWorkers(int jobs) : exe_(self_exe()), slots_(static_cast<std::size_t>(jobs)) {}
  std::optional<std::string> free_slot() override {
    for (std::size_t k = 0; k < slots_.size(); ++k)
      if (!slots_[k]) return "local-" + std::to_string(k + 1);
    return std::nullopt;
  }
  void start(const std::string& slot, const Launch& l) override {
    slots_[std::stoul(slot.substr(6)) - 1] = std::make_unique<TaskProcess>(l, exe_);
  }
  std::vector<Ended> poll() override {
    std::vector<Ended> out;
    for (auto& s : slots_) {
      if (!s) continue;
      const std::optional<int> rc = s->poll();
      if (!rc) continue;
      Ended e;
      e.task = s->launch().task;
      e.exit_code = *rc;
      e.stopped = s->stopped_by_campaign();
      e.signaled = s->signaled();
      e.resumed = s->resumed();
      e.wall_s = s->wall_s();
      e.message = log_message(s->launch().log);
      e.case_db = s->launch().result_db;
      out.push_back(std::move(e));
      s.reset();
    }
    return out;
  }
  std::vector<std::pair<std::int64_t, std::int64_t>> progress() override {
    std::vector<std::pair<std::int64_t, std::int64_t>> out;
    for (auto& s : slots_)
      if (s) out.emplace_back(s->launch().task, s->cycles_done());
    return out;
  }
  void stop_all() override {
    for (auto& s : slots_)
      if (s) s->stop();
  }
  std::size_t busy() const override {
    std::size_t n = 0;
    for (const auto& s : slots_) n += s ? 1 : 0;
    return n;
  }
  std::string describe() const override { return std::to_string(slots_.size()) + " local worker(s)"; }

 private:
  std::string exe_;
  std::vector<std::unique_ptr<TaskProcess>> slots_;
};

// Every case's TRACK.toml through sim's own reader before anything is written: when every case
// is refused (an unknown key, a value no case accepts) the plan is wrong, exit 2. A plan where
// only some cases are refused runs; those fail alone with the same message from sim.
void check_cases(const Plan& p) {
  const fs::path probe = fs::temp_directory_path() / ("ts_campaign_check_" + std::to_string(::getpid()) + ".toml");
  std::size_t cases = 0, refused = 0;
  std::string first;
  const std::string sample = fs::absolute(p.file).string();  // any file that exists: the reader checks only that
  for (const Case& c : p.cases) {
    ++cases;
    {
      std::ofstream o(probe, std::ios::trunc);
      o << case_track_toml(p, c, sample);
    }
    try {
      sim::load_track_config(probe.string());
    } catch (const io::InputError& e) {
      if (refused++ == 0) {
        first = e.what();
        const std::string at = probe.string() + ": ";
        if (first.rfind(at, 0) == 0) first = first.substr(at.size());
        first = c.id + ": " + first;
      }
    }
    if (refused < cases) break;  // one case accepted: the plan can run
  }
  std::error_code ec;
  fs::remove(probe, ec);
  if (cases > 0 && refused == cases)
    throw io::InputError(p.file + ": every case of the plan is refused by sim's config reader (" + std::to_string(cases) +
                         " of " + std::to_string(cases) + "); the first, " + first);
}

}  // namespace

std::unique_ptr<Workers> local_workers(int jobs) { return std::make_unique<LocalWorkers>(jobs); }

bool under_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "MPI_LOCALNRANKS"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

int print_status(const std::string& db_path, const std::string& name) {
  const results::ResultsDb db = results::ResultsDb::open_read(db_path);
  std::vector<std::string> names;
  if (!name.empty()) {
    if (!db.find_campaign(name)) throw io::InputError(db_path + ": no campaign \"" + name + "\" in table campaigns");
    names.push_back(name);
  } else {
    names = db.campaign_names();
    if (names.empty()) std::printf("%s: no campaigns\n", db_path.c_str());
  }
  for (const std::string& n : names) {
    const results::CampaignRecord c = *db.find_campaign(n);
    const std::vector<results::TaskRecord> tasks = db.read_tasks(n);
    std::map<std::string, int> by;
    std::int64_t planned = 0, done = 0;
    for (const results::TaskRecord& t : tasks) {
      ++by[t.status];
      if (t.kind == "case") {
        planned += t.cycles_planned;
        done += t.cycles_done;
      }
    }
    std::printf("campaign %s (%s, %lld cases, began %s): %s; tasks %d finished, %d failed, %d running, %d pending; "
                "case cycles %lld of %lld\n", n.c_str(), c.design.c_str(), static_cast<long long>(c.cases), c.created_utc.c_str(),
                c.status.c_str(), by["finished"], by["failed"], by["running"], by["pending"], static_cast<long long>(done),
                static_cast<long long>(planned));
    std::printf("%-10s %-8s %-9s %8s %9s %-8s  %s\n", "task", "status", "seed", "cycles", "wall_s", "worker", "values / error");
    for (const results::TaskRecord& t : tasks)
      std::printf("%-10s %-8s %-9lld %8lld %9.1f %-8s  %s\n", t.task_id.c_str(), t.status.c_str(), static_cast<long long>(t.sample_seed),
                  static_cast<long long>(t.cycles_done), t.wall_s, t.worker.c_str(),
                  t.status == "failed" ? t.error.c_str() : t.params_json.c_str());
  }
  return 0;
}

int run_campaign(const Options& o, Workers& workers) {
  auto log = [&](const std::string& s) {
    if (o.progress) std::fprintf(stderr, "campaign: %s\n", s.c_str());
  };
  const Plan plan = load_plan(o.plan);
  std::vector<results::TaskRecord> want = tasks_of(plan);
  check_cases(plan);
  fs::path dir;
  try {
    dir = fs::absolute(o.out.empty() ? fs::absolute(o.db).parent_path() / plan.name : fs::path(o.out)).lexically_normal();
    fs::create_directories(dir / "samples");
    fs::create_directories(dir / "cases");
  } catch (const fs::filesystem_error& e) {
    throw io::InputError("--out " + dir.string() + ": cannot create the campaign directory: " + e.code().message());
  }
  // One coordinator per campaign directory, and per campaign of a database (two directories
  // for one campaign would run every case twice).
  DirLock lock(dir / "campaign.lock", "the campaign directory " + dir.string());
  DirLock db_lock(fs::path(fs::absolute(o.db).string() + "." + plan.name + ".lock"), "campaign " + plan.name + " of " + o.db);

  std::optional<results::ResultsDb> opened;
  try {
    opened.emplace(results::ResultsDb::open(o.db));
  } catch (const std::runtime_error& e) {
    throw io::InputError(std::string("--db ") + e.what());
  }
  results::ResultsDb& db = *opened;
  std::vector<results::TaskRecord> stored;
  if (auto prior = db.find_campaign(plan.name)) {
    stored = db.read_tasks(plan.name);
    bool same = stored.size() == want.size();
    std::string first;
    for (std::size_t k = 0; same && k < want.size(); ++k) {
      same = stored[k].task_id == want[k].task_id && stored[k].config_toml == want[k].config_toml;
      if (!same) first = want[k].task_id;
    }
    if (!same)
      throw io::InputError(o.plan + ": the plan differs from the one campaign \"" + plan.name + "\" began with in " + o.db +
                           (first.empty() ? " (another number of tasks)" : " (task " + first + " differs)") +
                           "; give the changed plan another name");
    // keep_samples newly set: the samples that missed their targets, and their cases, run again.
    if (plan.keep_samples) {
      std::vector<results::TaskRecord> reopened;
      for (results::TaskRecord& t : stored)
        if (t.kind == "sample" && t.status == "failed" && t.exit_code == 4) {
          t.status = "pending";
          t.attempts = 0;
          t.error.clear();
          reopened.push_back(t);
          for (results::TaskRecord& c : stored)
            if (c.depends_on == t.task_id && c.status == "failed" && c.error.rfind("its sample", 0) == 0) {
              c.status = "pending";
              c.error.clear();
              reopened.push_back(c);
            }
        }
      if (!reopened.empty()) {
        db.put_tasks(reopened);
        log("keep_samples: " + std::to_string(reopened.size()) + " task(s) whose sample missed its targets run again");
      }
    }
    const std::size_t ended = static_cast<std::size_t>(std::count_if(stored.begin(), stored.end(), [](const results::TaskRecord& t) {
      return t.status == "finished" || t.status == "failed";
    }));
    log("resuming campaign " + plan.name + ": " + std::to_string(ended) + " of " + std::to_string(stored.size()) + " tasks ended");
  } else {
    // A new campaign: what an earlier campaign of this name left in the directory (checkpoints of
    // another plan or build) is not resumed.
    std::size_t cleared = 0;
    for (const results::TaskRecord& t : want) {
      const Launch l = launch_of(t, dir, plan);
      std::error_code ec;
      cleared += fs::exists(l.out_dir) ? 1 : 0;
      fs::remove_all(l.out_dir, ec);
      fs::remove(l.log, ec);
      fs::remove(l.out_dir + ".received.sqlite", ec);
    }
    if (cleared > 0)
      log("a new campaign " + plan.name + " in " + o.db + ": cleared " + std::to_string(cleared) +
          " task directories an earlier campaign of that name left in " + dir.string());
    results::CampaignRecord c;
    c.name = plan.name;
    c.plan_file = fs::absolute(o.plan).string();
    c.plan_toml = plan.text;
    c.design = plan.design;
    c.cases = static_cast<std::int64_t>(plan.cases.size());
    c.code_version = TRACKSETTLE_VERSION;
    c.created_utc = results::utc_now();
    db.create_campaign(c, want);  // one transaction: a kill here leaves no half-made campaign
    stored = want;
  }
  db.set_campaign_status(plan.name, "running");
  for (const results::TaskRecord& t : want) {
    const fs::path cfg = t.kind == "sample" ? dir / "samples" / ("seed-" + std::to_string(t.sample_seed) + ".toml")
                                            : dir / "cases" / (t.task_id + ".toml");
    write_if_changed(cfg, t.config_toml);
  }
  Farm farm(std::move(stored));
  db.put_tasks(farm.tasks());
  log(plan.name + ": " + std::to_string(plan.cases.size()) + " cases (" + std::to_string(plan.cases.size() / std::max<std::size_t>(1, plan.seeds.size())) +
      " design points x " + std::to_string(std::max<std::size_t>(1, plan.seeds.size())) + " sample seeds, " + plan.design + "), " +
      std::to_string(plan.seeds.size()) + " samples, on " + workers.describe() + "; directory " + dir.string());

  g_stop = 0;
  std::signal(SIGINT, on_campaign_signal);
  std::signal(SIGTERM, on_campaign_signal);
  std::signal(SIGHUP, on_campaign_signal);
  bool stopping = false;
  const auto t0 = std::chrono::steady_clock::now();
  auto last_print = t0;
  std::int64_t planned = 0, done_at_start = 0;
  for (const results::TaskRecord& t : farm.tasks())
    if (t.kind == "case") {
      planned += t.cycles_planned;
      if (t.status == "finished" || t.status == "failed") done_at_start += t.cycles_planned;
    }
  std::map<std::int64_t, std::int64_t> running_cycles;
  while (true) {
    if ((g_stop || !workers.any_alive()) && !stopping) {
      stopping = true;
      log(std::string(g_stop ? "stopping" : "no workers left") + ": the running tasks checkpoint and stop (rerun the same command to resume)");
      workers.stop_all();
    }
    while (!stopping) {
      const std::optional<std::string> slot = workers.free_slot();
      if (!slot) break;
      const std::optional<std::size_t> k = farm.take(*slot);
      if (!k) break;
      results::TaskRecord& t = farm.task(*k);
      Launch l = launch_of(t, dir, plan);
      l.task = static_cast<std::int64_t>(*k);
      db.put_tasks({t});
      workers.start(*slot, l);
      log(t.task_id + " started on " + *slot + (fs::exists(l.checkpoint) ? " (resumed from its checkpoint)" : ""));
    }
    for (const Ended& e : workers.poll()) {
      const std::size_t k = static_cast<std::size_t>(e.task);
      results::TaskRecord& t = farm.task(k);
      const Ending how = classify(e.exit_code, e.stopped);
      std::string message = e.message;
      std::optional<results::RunRecord> run;
      if (t.kind == "case" && !e.case_db.empty() && fs::exists(e.case_db)) {
        try {
          run = results::ResultsDb::open_read(e.case_db).find_run(t.run_id);
        } catch (const std::exception&) {
        }
      }
      if (how == Ending::BallastFailed && run && !run->error.empty()) message = "the ballast failed: " + run->error;
      if (how == Ending::Crashed) message = exit_text(e.exit_code, e.signaled) + ": " + message;
      Ending as = how;
      if (how == Ending::Refused && e.resumed) {
        // Its checkpoint was refused: written by another build or input (the program was rebuilt
        // between two runs of the campaign), or damaged. The task starts again from scratch,
        // nothing counted; refused again without a checkpoint, it fails.
        const Launch l = launch_of(t, dir, plan);
        std::error_code ec;
        fs::remove(l.checkpoint, ec);
        log(t.task_id + ": its checkpoint was refused (" + message + "); it starts again from scratch");
        as = Ending::Stopped;
      }
      const std::vector<std::size_t> changed = farm.end(k, as, e.exit_code, message, e.wall_s);
      if (run) t.cycles_done = run->cycles_done;
      running_cycles.erase(e.task);
      std::string merge, run_status;
      if (t.kind == "case" && (t.status == "finished" || (t.status == "failed" && as != Ending::Refused))) {
        merge = e.case_db;
        if (how == Ending::Crashed) run_status = "error";  // failed twice: its rows so far, marked
      }
      db.end_task(t, merge, run_status);
      std::vector<results::TaskRecord> more;
      for (std::size_t j = 1; j < changed.size(); ++j) more.push_back(farm.task(changed[j]));
      if (!more.empty()) db.put_tasks(more);
      if (as == Ending::Stopped && how != Ending::Stopped) {
      } else if (how == Ending::Stopped) log(t.task_id + " stopped (checkpointed)");
      else if (t.status == "finished") log(t.task_id + " finished (" + std::to_string(t.cycles_done) + " cycles, " + format_duration(e.wall_s) + ")");
      else if (t.status == "failed") log(t.task_id + " failed: " + t.error);
      else log(t.task_id + " ended (" + message + "); handed out again (attempt " + std::to_string(t.attempts + 1) + " of " + std::to_string(Farm::kMaxAttempts) + ")");
      for (std::size_t j = 1; j < changed.size(); ++j) log(farm.task(changed[j]).task_id + " failed: " + farm.task(changed[j]).error);
    }
    if (stopping && workers.busy() == 0) break;
    if (!stopping && farm.all_ended()) break;
    const auto now = std::chrono::steady_clock::now();
    if (o.progress && now - last_print > std::chrono::seconds(5)) {
      last_print = now;
      std::int64_t done = 0;
      std::size_t cases_ended = 0, cases_failed = 0;
      for (const results::TaskRecord& t : farm.tasks())
        if (t.kind == "case" && (t.status == "finished" || t.status == "failed")) {
          done += t.cycles_planned;
          ++cases_ended;
          cases_failed += t.status == "failed" ? 1 : 0;
        }
      std::string run_list;
      for (const auto& [task, cycles] : workers.progress()) {
        running_cycles[task] = std::max<std::int64_t>(0, cycles);
        const results::TaskRecord& t = farm.task(static_cast<std::size_t>(task));
        run_list += (run_list.empty() ? "" : ", ") + t.task_id + (t.kind == "case" ? " " + std::to_string(std::max<std::int64_t>(0, cycles)) + "/" + std::to_string(t.cycles_planned) : "");
      }
      for (const auto& [task, cycles] : running_cycles) done += cycles;
      const double el = std::chrono::duration<double>(now - t0).count();
      const double rate = static_cast<double>(done - done_at_start) / el;
      char buf[160];
      std::snprintf(buf, sizeof buf, "%zu of %zu cases ended (%zu failed); %.3g cycles/s; ETA %s", cases_ended, plan.cases.size(),
                    cases_failed, rate, rate > 0 ? format_duration(static_cast<double>(planned - done) / rate).c_str() : "?");
      log(std::string(buf) + (run_list.empty() ? "" : "; running " + run_list));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  std::signal(SIGHUP, SIG_DFL);
  const bool ended = farm.all_ended();
  db.set_campaign_status(plan.name, ended ? "finished" : "stopped");
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::size_t errors = 0;
  std::printf("campaign %s: %s after %s; database %s, directory %s\n", plan.name.c_str(), ended ? "every task ended" : "stopped",
              format_duration(el).c_str(), o.db.c_str(), dir.c_str());
  std::printf("%-10s %-8s %-9s %8s %9s  %s\n", "task", "status", "seed", "cycles", "wall_s", "values / error");
  for (const results::TaskRecord& t : farm.tasks()) {
    std::printf("%-10s %-8s %-9lld %8lld %9.1f  %s\n", t.task_id.c_str(), t.status.c_str(), static_cast<long long>(t.sample_seed),
                static_cast<long long>(t.cycles_done), t.wall_s, t.status == "failed" ? t.error.c_str() : t.params_json.c_str());
    if (t.status == "failed" && t.exit_code != 5) ++errors;
  }
  if (!ended) return 130;
  if (errors > 0) {
    std::fprintf(stderr, "campaign: %zu task(s) failed with an error (campaign_tasks.error in %s)\n", errors, o.db.c_str());
    return 1;
  }
  return 0;
}

}  // namespace ts::campaign
