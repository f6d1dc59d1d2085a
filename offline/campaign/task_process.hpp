// One task of a campaign run as a child process on this machine (`tracksettle-offline sample`
// or `sim`): what a local worker slot and an MPI worker rank both do.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ts::campaign {

// What to run; travels to an MPI worker as one message (encode/decode).
struct Launch {
  std::int64_t task = 0;           // index in the farm
  std::vector<std::string> args;   // after the program: {"sim", "--config", ...}
  std::string out_dir;             // the task's output directory
  std::string checkpoint;          // present: the task resumes from it (--resume); absent: out_dir is cleared first
  std::string log;                 // stdout and stderr are appended here
  std::string result_db;           // case: the run's own results database (progress, results)
  std::string run_id;              // case: its run id there
  int threads = 1;                 // OMP_NUM_THREADS
  std::string encode() const;
  static Launch decode(const std::string& bytes);  // throws std::runtime_error on a malformed message
};

class TaskProcess {
 public:
  // Starts `exe` with the launch's arguments. The child gets SIGTERM if this process dies (it
  // then checkpoints and stops), so a killed campaign leaves no orphan writing its files.
  TaskProcess(const Launch& l, const std::string& exe);
  TaskProcess(const TaskProcess&) = delete;
  TaskProcess& operator=(const TaskProcess&) = delete;

  // The exit status once the process has ended (128 + signal when a signal ended it).
  std::optional<int> poll();
  bool signaled() const { return signaled_; }  // a signal ended it (poll's 128 + signal)
  bool resumed() const { return resumed_; }    // started with --resume from its checkpoint
  // Asks it to checkpoint and stop (SIGTERM); poll() then reports it.
  void stop();
  bool stopped_by_campaign() const { return stopped_; }
  pid_t pid() const { return pid_; }
  double wall_s() const;
  // Cycles done so far (the case's results database; -1 when it has none yet).
  std::int64_t cycles_done() const;
  const Launch& launch() const { return l_; }

 private:
  Launch l_;
  pid_t pid_ = -1;
  bool stopped_ = false, signaled_ = false, resumed_ = false;
  std::chrono::steady_clock::time_point t0_;
};

// The message that says why a task ended: its log's last line that says so ("error: ...",
// "sample: NOT PREPARED: ...", "... the ballast failed ..."), else its last line.
std::string log_message(const std::string& log_path);

// The bytes of a case's results database after its process ended, with what its write-ahead log
// still held folded in (a process killed outright leaves committed rows in DB-wal); "" when the
// file does not exist.
std::string database_bytes(const std::string& path);

// "exit 3", "killed by signal 9": how a task's process ended.
std::string exit_text(int code, bool signaled);

// This program's own path (/proc/self/exe), for the children it starts.
std::string self_exe();

}  // namespace ts::campaign
