// `tracksettle-offline campaign`: the cases of a plan (plan.hpp) run on local worker processes
// (`--jobs`) or, under mpirun, on MPI worker ranks; one coordinator hands out the tasks (farm.hpp)
// and is the only writer of the campaign's results database. offline/campaign/README.md.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "campaign/task_process.hpp"

namespace ts::campaign {

struct Options {
  std::string plan, db;
  std::string out;     // the campaign's directory (default: NAME beside the database)
  int jobs = 1;        // local worker processes
  double worker_timeout_s = 30.0;  // mpirun: a busy rank silent this long is presumed dead
  bool progress = true;
};

// A task's process ended (on whichever worker ran it).
struct Ended {
  std::int64_t task = 0;
  int exit_code = 0;       // 128 + signal when a signal ended it
  bool stopped = false;    // the campaign asked it to stop
  bool signaled = false;   // a signal ended it
  bool resumed = false;    // it was started from its checkpoint
  double wall_s = 0.0;
  std::string message;     // why it ended (its log's last error line)
  std::string case_db;     // a case: its results database as it ended ("" none)
};

// Where tasks run: local child processes, or MPI worker ranks.
class Workers {
 public:
  virtual ~Workers() = default;
  virtual std::optional<std::string> free_slot() = 0;
  virtual void start(const std::string& slot, const Launch& l) = 0;
  virtual std::vector<Ended> poll() = 0;  // the tasks that ended since the last call
  virtual std::vector<std::pair<std::int64_t, std::int64_t>> progress() = 0;  // (task, cycles done) of those running
  virtual void stop_all() = 0;            // asks every running task to checkpoint and stop
  virtual std::size_t busy() const = 0;
  virtual std::string describe() const = 0;
  // False once every worker has left (MPI ranks that were signalled): the campaign then stops.
  virtual bool any_alive() const { return true; }
};

std::unique_ptr<Workers> local_workers(int jobs);

// The coordinator. Returns the exit code: 0 every case ended with a result (finished, or the
// ballast failed); 1 some task failed with an error (listed; stored in campaign_tasks.error);
// 130 stopped by a signal (rerun the same command to resume). Throws io::InputError (exit 2)
// for a bad plan, or a plan that differs from the one the campaign began with.
int run_campaign(const Options& o, Workers& w);

// Prints where the campaigns of a database stand (all, or the one named): each task's status,
// cycles, wall time and error. Read-only: safe beside a running campaign. Returns 0, or 2 when
// the named campaign is not there.
int print_status(const std::string& db, const std::string& name);

// Whether this process was started by mpirun (an MPI launcher's environment).
bool under_mpi();
// Under mpirun: rank 0 coordinates (run_campaign over the other ranks), every other rank runs
// the tasks it is handed. Throws std::runtime_error when this build has no MPI.
int run_mpi(const Options& o);

}  // namespace ts::campaign
