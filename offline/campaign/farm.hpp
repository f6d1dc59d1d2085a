// The task farm's rules, apart from any process or message: which task runs next, and what an
// ended process means for its task. Local workers (`--jobs`) and MPI ranks share it; its state is
// the `campaign_tasks` rows (results/results_db.hpp), so a campaign stopped anywhere resumes.
//
// Rules (offline/campaign/README.md):
//   - tasks are handed out in their order, a case only once its sample task has finished;
//   - exit 0: finished; `sim` exit 5 (the ballast failed, a result): failed at once; exit 2 (the
//     input is invalid) or 4 (`sample`: the sample misses its targets), which no rerun changes:
//     failed at once;
//   - stopped by the campaign itself (it was interrupted): pending again, no attempt counted;
//   - any other end (killed, crashed, unstable): one attempt counted, pending again (resumed from
//     its checkpoint); the second such end fails it with its error;
//   - a sample that fails fails every case that needs it;
//   - a campaign restarted finds its running tasks pending (their processes were stopped with it).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "results/results_db.hpp"

namespace ts::campaign {

enum class Ending {
  Done,           // exit 0
  BallastFailed,  // sim exit 5: the run stopped as "failed" (a result)
  Refused,        // exit 2 (invalid input) or 4 (`sample`: the sample is not prepared): a rerun ends the same
  Stopped,        // the campaign stopped it (SIGTERM it sent; exit 130)
  Crashed,        // anything else: a signal, exit 1, 3, ...
};

// exit_code: the process's exit status, or 128 + signal when a signal ended it.
Ending classify(int exit_code, bool stopped_by_campaign);

class Farm {
 public:
  static constexpr int kMaxAttempts = 2;

  explicit Farm(std::vector<results::TaskRecord> tasks);

  // The next task to run, marked running on `worker`; nullopt when none is ready.
  std::optional<std::size_t> take(const std::string& worker);
  // A task's process ended. Returns the tasks whose rows changed (this one first, then the
  // cases failed with their sample).
  std::vector<std::size_t> end(std::size_t task, Ending e, int exit_code, const std::string& message, double wall_s);

  bool all_ended() const;  // nothing pending or running
  std::size_t count(const std::string& status) const;
  const std::vector<results::TaskRecord>& tasks() const { return tasks_; }
  results::TaskRecord& task(std::size_t k) { return tasks_[k]; }

 private:
  std::vector<std::size_t> fail_dependents(std::size_t sample);
  std::vector<results::TaskRecord> tasks_;
};

}  // namespace ts::campaign
