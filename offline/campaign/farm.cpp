#include "campaign/farm.hpp"

#include <algorithm>

namespace ts::campaign {

Ending classify(int exit_code, bool stopped_by_campaign) {
  if (exit_code == 0) return Ending::Done;
  if (exit_code == 5) return Ending::BallastFailed;
  if (exit_code == 2 || exit_code == 4) return Ending::Refused;
  // A process the campaign stopped checkpoints and exits 130; one that a stop signal ended
  // before it could (SIGTERM, SIGINT, SIGHUP) counts as stopped too. SIGKILL and anything else
  // is the process's own end.
  if (stopped_by_campaign && (exit_code == 130 || exit_code == 128 + 15 || exit_code == 128 + 2 || exit_code == 128 + 1))
    return Ending::Stopped;
  return Ending::Crashed;
}

Farm::Farm(std::vector<results::TaskRecord> tasks) : tasks_(std::move(tasks)) {
  for (results::TaskRecord& t : tasks_)
    if (t.status == "running") t.status = "pending";  // stopped with the campaign that ran it
  for (std::size_t k = 0; k < tasks_.size(); ++k)
    if (tasks_[k].kind == "sample" && tasks_[k].status == "failed") fail_dependents(k);
}

std::optional<std::size_t> Farm::take(const std::string& worker) {
  for (std::size_t k = 0; k < tasks_.size(); ++k) {
    results::TaskRecord& t = tasks_[k];
    if (t.status != "pending") continue;
    if (!t.depends_on.empty()) {
      const auto dep = std::find_if(tasks_.begin(), tasks_.end(), [&](const results::TaskRecord& d) { return d.task_id == t.depends_on; });
      if (dep != tasks_.end() && dep->status != "finished") continue;
    }
    t.status = "running";
    t.worker = worker;
    return k;
  }
  return std::nullopt;
}

std::vector<std::size_t> Farm::end(std::size_t k, Ending e, int exit_code, const std::string& message, double wall_s) {
  results::TaskRecord& t = tasks_[k];
  std::vector<std::size_t> changed = {k};
  t.wall_s += wall_s;
  if (e != Ending::Stopped) t.exit_code = exit_code;
  switch (e) {
    case Ending::Done:
      t.status = "finished";
      t.error.clear();
      break;
    case Ending::BallastFailed:
    case Ending::Refused:
      t.status = "failed";
      t.error = message;
      break;
    case Ending::Stopped:
      t.status = "pending";
      break;
    case Ending::Crashed:
      ++t.attempts;
      t.error = message;
      t.status = t.attempts >= kMaxAttempts ? "failed" : "pending";
      if (t.status == "failed") t.error = "failed " + std::to_string(t.attempts) + " times; last: " + message;
      break;
  }
  if (t.kind == "sample" && t.status == "failed") {
    const std::vector<std::size_t> more = fail_dependents(k);
    changed.insert(changed.end(), more.begin(), more.end());
  }
  return changed;
}

std::vector<std::size_t> Farm::fail_dependents(std::size_t sample) {
  std::vector<std::size_t> out;
  for (std::size_t k = 0; k < tasks_.size(); ++k) {
    results::TaskRecord& t = tasks_[k];
    if (t.depends_on != tasks_[sample].task_id || t.status == "failed" || t.status == "finished") continue;
    t.status = "failed";
    t.error = "its sample (" + tasks_[sample].task_id + ") failed: " + tasks_[sample].error;
    out.push_back(k);
  }
  return out;
}

bool Farm::all_ended() const {
  return std::none_of(tasks_.begin(), tasks_.end(),
                      [](const results::TaskRecord& t) { return t.status == "pending" || t.status == "running"; });
}

std::size_t Farm::count(const std::string& status) const {
  return static_cast<std::size_t>(
      std::count_if(tasks_.begin(), tasks_.end(), [&](const results::TaskRecord& t) { return t.status == status; }));
}

}  // namespace ts::campaign
