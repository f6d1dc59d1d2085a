// The campaign as an MPI task farm: rank 0 runs the coordinator (campaign.cpp) over the other
// ranks, each of which runs one task at a time as a child process (task_process.hpp) and sends
// back its end and the case's results database. Rank 0 alone writes the campaign database.
//
// Messages (tags): 0 -> w  kTask (a Launch), kStop (checkpoint and stop the current task),
//                          kExit (no more tasks);
//                  w -> 0  kProgress ("task cycles"), kDone (a header) then kDb (the case's
//                          results database, the file's bytes; empty when it has none), kGone
//                          (the rank was signalled: its task checkpointed and reported, it leaves).
// Every rank waits with MPI_Iprobe and a short sleep, never in a blocking receive: OpenMPI's
// blocking calls poll a core at 100 %, and a rank that waits must leave the cores to the tasks.
#include "campaign/campaign.hpp"
#include "common/input.hpp"

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <thread>

#ifdef TS_HAVE_MPI
#include <mpi.h>
#endif

namespace ts::campaign {

#ifndef TS_HAVE_MPI

int run_mpi(const Options&) {
  throw std::runtime_error("this build of tracksettle-offline has no MPI (configure with libopenmpi-dev installed); run "
                           "the campaign with --jobs N instead");
}

#else

namespace {

enum Tag : int { kTask = 1, kStop = 2, kExit = 3, kProgress = 4, kDone = 5, kDb = 6, kGone = 7 };

volatile std::sig_atomic_t g_worker_stop = 0;
extern "C" void on_worker_signal(int) { g_worker_stop = 1; }

// False when the message could not be sent (the rank has died: MPI_ERRORS_RETURN is set).
bool send(const std::string& s, int to, int tag) {
  return MPI_Send(s.data(), static_cast<int>(s.size()), MPI_BYTE, to, tag, MPI_COMM_WORLD) == MPI_SUCCESS;
}

std::string receive(int from, int tag, MPI_Status* st = nullptr) {
  MPI_Status s;
  MPI_Probe(from, tag, MPI_COMM_WORLD, &s);
  int n = 0;
  MPI_Get_count(&s, MPI_BYTE, &n);
  std::string b(static_cast<std::size_t>(n), '\0');
  MPI_Recv(b.data(), n, MPI_BYTE, s.MPI_SOURCE, s.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  if (st) *st = s;
  return b;
}

// Non-blocking: whether a message waits (any source when from < 0).
bool waiting(int from, int tag, MPI_Status* st) {
  int flag = 0;
  MPI_Iprobe(from < 0 ? MPI_ANY_SOURCE : from, tag < 0 ? MPI_ANY_TAG : tag, MPI_COMM_WORLD, &flag, st);
  return flag != 0;
}

class MpiWorkers final : public Workers {
 public:
  MpiWorkers(int ranks, double timeout_s)
      : busy_(static_cast<std::size_t>(ranks), -1), alive_(static_cast<std::size_t>(ranks), true), dead_(static_cast<std::size_t>(ranks), false),
        heard_(static_cast<std::size_t>(ranks)), timeout_s_(timeout_s) {}
  std::optional<std::string> free_slot() override {
    for (std::size_t r = 1; r < busy_.size(); ++r)
      if (busy_[r] < 0 && alive_[r]) return "rank-" + std::to_string(r);
    return std::nullopt;
  }
  void start(const std::string& slot, const Launch& l) override {
    const int r = std::stoi(slot.substr(5));
    busy_[static_cast<std::size_t>(r)] = l.task;
    launches_[l.task] = l;
    heard_[static_cast<std::size_t>(r)] = std::chrono::steady_clock::now();
    if (!send(l.encode(), r, kTask)) heard_[static_cast<std::size_t>(r)] -= std::chrono::hours(1);  // unreachable: dead at the next poll
  }
  std::vector<Ended> poll() override {
    std::vector<Ended> out;
    MPI_Status st;
    while (waiting(-1, kProgress, &st)) {
      heard_[static_cast<std::size_t>(st.MPI_SOURCE)] = std::chrono::steady_clock::now();
      std::istringstream in(receive(st.MPI_SOURCE, kProgress));
      std::int64_t task = 0, cycles = 0;
      in >> task >> cycles;
      progress_[task] = cycles;
    }
    while (waiting(-1, kDone, &st)) {
      const int r = st.MPI_SOURCE;
      std::istringstream in(receive(r, kDone));
      Ended e;
      int stopped = 0, signaled = 0, resumed = 0;
      in >> e.task >> e.exit_code >> stopped >> signaled >> resumed >> e.wall_s;
      e.stopped = stopped != 0;
      e.signaled = signaled != 0;
      e.resumed = resumed != 0;
      in.get();
      std::getline(in, e.message, '\0');
      const std::string db = receive(r, kDb);
      const Launch& l = launches_[e.task];
      if (!db.empty() && !l.result_db.empty()) {
        // The case's results as the worker sent them, beside its directory (rank 0 need not see
        // the worker's files to store them).
        e.case_db = l.out_dir + ".received.sqlite";
        std::ofstream o(e.case_db, std::ios::binary | std::ios::trunc);
        o << db;
        if (!o.flush()) throw std::runtime_error(e.case_db + ": cannot write the received results");
      }
      busy_[static_cast<std::size_t>(r)] = -1;
      progress_.erase(e.task);
      out.push_back(std::move(e));
    }
    // A rank leaves only after reporting its task (messages from one rank arrive in order).
    while (waiting(-1, kGone, &st)) {
      receive(st.MPI_SOURCE, kGone);
      alive_[static_cast<std::size_t>(st.MPI_SOURCE)] = false;
      std::fprintf(stderr, "campaign: rank %d was signalled and left\n", st.MPI_SOURCE);
    }
    // A busy rank reports every 2 s; one silent for longer than the timeout has died (under
    // `mpirun --mca orte_enable_recovery 1` the job outlives it): its task is handed out again.
    const auto now = std::chrono::steady_clock::now();
    for (std::size_t r = 1; r < busy_.size(); ++r) {
      if (busy_[r] < 0 || std::chrono::duration<double>(now - heard_[r]).count() < timeout_s_) continue;
      Ended e;
      e.task = busy_[r];
      e.exit_code = 128 + SIGKILL;
      e.signaled = true;
      e.message = "worker rank " + std::to_string(r) + " stopped answering (nothing for " + std::to_string(static_cast<int>(timeout_s_)) +
                  " s): presumed dead";
      std::fprintf(stderr, "campaign: %s; it gets no more tasks\n", e.message.c_str());
      alive_[r] = false;
      dead_[r] = true;
      busy_[r] = -1;
      progress_.erase(e.task);
      out.push_back(std::move(e));
    }
    return out;
  }
  std::vector<std::pair<std::int64_t, std::int64_t>> progress() override {
    std::vector<std::pair<std::int64_t, std::int64_t>> out;
    for (std::size_t r = 1; r < busy_.size(); ++r)
      if (busy_[r] >= 0) out.emplace_back(busy_[r], progress_.count(busy_[r]) ? progress_[busy_[r]] : -1);
    return out;
  }
  void stop_all() override {
    for (std::size_t r = 1; r < busy_.size(); ++r)
      if (busy_[r] >= 0) send("", static_cast<int>(r), kStop);
  }
  std::size_t busy() const override {
    std::size_t n = 0;
    for (std::size_t r = 1; r < busy_.size(); ++r) n += busy_[r] >= 0 ? 1 : 0;
    return n;
  }
  std::string describe() const override { return std::to_string(busy_.size() - 1) + " MPI worker rank(s)"; }
  bool any_dead() const {
    for (bool d : dead_)
      if (d) return true;
    return false;
  }
  bool any_alive() const override {
    for (std::size_t r = 1; r < alive_.size(); ++r)
      if (alive_[r]) return true;
    return false;
  }
  void release_all() {
    // Every rank but the dead, those that left too: they wait for it before MPI_Finalize.
    for (std::size_t r = 1; r < busy_.size(); ++r)
      if (!dead_[r]) send("", static_cast<int>(r), kExit);
  }

 private:
  std::vector<std::int64_t> busy_;  // per rank: the task it runs, -1 idle (rank 0: the coordinator)
  std::vector<bool> alive_;         // per rank: false once it has left (kGone) or died
  std::vector<bool> dead_;          // per rank: it stopped answering
  std::vector<std::chrono::steady_clock::time_point> heard_;  // per rank: its last message
  double timeout_s_;
  std::map<std::int64_t, Launch> launches_;
  std::map<std::int64_t, std::int64_t> progress_;
};

// A signalled worker (a scheduler's SIGTERM reaches every rank) stops its task so that it
// checkpoints, reports it, and leaves; rank 0 hands it nothing more.
// The header of a kDone message (the Ended fields rank 0 reads back in MpiWorkers::poll).
std::string done_header(std::int64_t task, int rc, bool stopped, bool signaled, bool resumed, double wall, const std::string& message) {
  std::ostringstream h;
  h << task << ' ' << rc << ' ' << (stopped ? 1 : 0) << ' ' << (signaled ? 1 : 0) << ' ' << (resumed ? 1 : 0) << ' ' << wall << ' '
    << message << '\0';
  return h.str();
}

void worker_loop() {
  const std::string exe = self_exe();
  std::signal(SIGTERM, on_worker_signal);
  std::signal(SIGINT, on_worker_signal);
  MPI_Status st;
  while (true) {
    if (g_worker_stop) {
      send("", 0, kGone);
      // Rank 0 may still send (a task handed out before it saw kGone, then kExit): drain until kExit.
      while (true) {
        if (!waiting(0, -1, &st)) {
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
          continue;
        }
        const int tag = st.MPI_TAG;
        const std::string m = receive(0, tag);
        if (tag == kExit) return;
        if (tag == kTask) {  // not run: reported as stopped, so it goes back to pending
          const Launch l = Launch::decode(m);
          send(done_header(l.task, 130, true, false, false, 0.0, "the worker rank was signalled"), 0, kDone);
          send(std::string(), 0, kDb);
        }
      }
    }
    if (!waiting(0, -1, &st)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    const std::string msg = receive(0, st.MPI_TAG);
    if (st.MPI_TAG == kExit) return;
    if (st.MPI_TAG != kTask) continue;  // a stop for a task that already ended
    const Launch l = Launch::decode(msg);
    int rc = 0;
    bool stopped = false, signaled = false, resumed = false;
    double wall = 0.0;
    std::string message;
    try {
      TaskProcess p(l, exe);
      auto last = std::chrono::steady_clock::now();
      while (true) {
        // A stop first, then the poll: a child that mpirun's signal reached too (it exits 130 at
        // once) is then known to have been stopped, not counted as a crash.
        if (waiting(0, kStop, &st)) {
          receive(0, kStop);
          p.stop();
        }
        if (g_worker_stop && !p.stopped_by_campaign()) p.stop();
        if (const std::optional<int> r = p.poll()) {
          rc = *r;
          break;
        }
        const auto now = std::chrono::steady_clock::now();
        if (now - last > std::chrono::seconds(2)) {
          last = now;
          send(std::to_string(l.task) + " " + std::to_string(p.cycles_done()), 0, kProgress);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      stopped = p.stopped_by_campaign();
      signaled = p.signaled();
      resumed = p.resumed();
      wall = p.wall_s();
      message = log_message(l.log);
    } catch (const std::exception& e) {
      rc = 1;
      message = e.what();
    }
    send(done_header(l.task, rc, stopped, signaled, resumed, wall, message), 0, kDone);
    send(database_bytes(l.result_db), 0, kDb);
  }
}

}  // namespace

int run_mpi(const Options& o) {
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SINGLE, &provided);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  // A send to a dead rank returns an error instead of aborting the job.
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
  if (rank != 0) {
    worker_loop();
    MPI_Finalize();
    return 0;
  }
  int rc = 0;
  MpiWorkers w(size, o.worker_timeout_s);
  try {
    if (size < 2) throw io::InputError("campaign under mpirun needs at least 2 ranks (rank 0 coordinates, the others run cases)");
    rc = run_campaign(o, w);
  } catch (const std::exception& e) {
    // Workers may be running cases: an orderly end would wait for them. Abort the job; the
    // cases get SIGTERM with their ranks (they checkpoint), and a rerun resumes.
    std::fprintf(stderr, "error: %s\n", e.what());
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, dynamic_cast<const io::InputError*>(&e) ? io::kExitUsage : 1);
    return 1;
  }
  w.release_all();
  if (w.any_dead()) {
    // MPI_Finalize is collective: with a dead rank it would wait for ever. The campaign is
    // stored and the results printed; end the job here with the campaign's exit code.
    std::fflush(stdout);
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, rc);
    return rc;
  }
  MPI_Finalize();
  return rc;
}

#endif

}  // namespace ts::campaign
