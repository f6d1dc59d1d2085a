#include "campaign/task_process.hpp"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace ts::campaign {
namespace {

void put_string(std::string& o, const std::string& s) {
  const std::uint64_t n = s.size();
  o.append(reinterpret_cast<const char*>(&n), sizeof n);
  o += s;
}
std::string get_string(const std::string& b, std::size_t& at) {
  std::uint64_t n = 0;
  if (at + sizeof n > b.size()) throw std::runtime_error("campaign: a task message is truncated");
  std::memcpy(&n, b.data() + at, sizeof n);
  at += sizeof n;
  if (n > b.size() - at) throw std::runtime_error("campaign: a task message is truncated");
  std::string s = b.substr(at, n);
  at += n;
  return s;
}

}  // namespace

std::string Launch::encode() const {
  std::string o;
  put_string(o, std::to_string(task));
  put_string(o, std::to_string(threads));
  for (const std::string* s : {&out_dir, &checkpoint, &log, &result_db, &run_id}) put_string(o, *s);
  put_string(o, std::to_string(args.size()));
  for (const std::string& a : args) put_string(o, a);
  return o;
}

Launch Launch::decode(const std::string& b) {
  Launch l;
  std::size_t at = 0;
  try {
    l.task = std::stoll(get_string(b, at));
    l.threads = std::stoi(get_string(b, at));
    for (std::string* s : {&l.out_dir, &l.checkpoint, &l.log, &l.result_db, &l.run_id}) *s = get_string(b, at);
    const std::size_t n = std::stoul(get_string(b, at));
    if (n > 1000) throw std::runtime_error("campaign: a task message has too many arguments");
    for (std::size_t k = 0; k < n; ++k) l.args.push_back(get_string(b, at));
  } catch (const std::logic_error&) {
    throw std::runtime_error("campaign: a task message is malformed");
  }
  return l;
}

std::string self_exe() {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("campaign: cannot find this program's path (/proc/self/exe): " + ec.message());
  return p.string();
}

TaskProcess::TaskProcess(const Launch& l, const std::string& exe) : l_(l), t0_(std::chrono::steady_clock::now()) {
  namespace fs = std::filesystem;
  std::vector<std::string> argv = {exe};
  argv.insert(argv.end(), l.args.begin(), l.args.end());
  if (!l.checkpoint.empty() && fs::exists(l.checkpoint)) {
    argv.push_back("--resume");
    resumed_ = true;
  } else if (!l.out_dir.empty()) {
    std::error_code ec;
    fs::remove_all(l.out_dir, ec);  // a start from scratch: nothing of an earlier try is kept
  }
  if (!l.log.empty()) fs::create_directories(fs::path(l.log).parent_path());
  const int log = l.log.empty() ? -1 : ::open(l.log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (!l.log.empty() && log < 0) throw std::runtime_error(l.log + ": cannot open the task's log: " + std::strerror(errno));
  std::vector<char*> cargv;
  for (std::string& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  // The environment is built before fork: the child of a threaded process (an MPI rank has
  // progress threads) may call only async-signal-safe functions, and setenv is not one.
  std::vector<std::string> env = {"OMP_NUM_THREADS=" + std::to_string(l.threads)};
  for (char** e = environ; *e != nullptr; ++e)
    if (std::strncmp(*e, "OMP_NUM_THREADS=", 16) != 0) env.emplace_back(*e);
  std::vector<char*> cenv;
  for (std::string& e : env) cenv.push_back(e.data());
  cenv.push_back(nullptr);
  const pid_t parent = ::getpid();
  pid_ = ::fork();
  if (pid_ < 0) {
    if (log >= 0) ::close(log);
    throw std::runtime_error(std::string("campaign: cannot start a task process: ") + std::strerror(errno));
  }
  if (pid_ == 0) {
    // The child: only async-signal-safe calls until exec. Its own process group: a terminal's
    // SIGINT or SIGHUP, or mpirun's signal to a rank's group, reaches the campaign alone, which
    // stops its tasks with SIGTERM (they checkpoint) and knows it did.
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(128 + SIGTERM);  // the parent died before prctl
    if (log >= 0) {
      ::dup2(log, 1);
      ::dup2(log, 2);
    }
    ::execve(cargv[0], cargv.data(), cenv.data());
    ::_exit(127);
  }
  if (log >= 0) ::close(log);
}

std::optional<int> TaskProcess::poll() {
  int status = 0;
  const pid_t r = ::waitpid(pid_, &status, WNOHANG);
  if (r == 0) return std::nullopt;
  if (r < 0) {  // not our child any more: count it as killed
    signaled_ = true;
    return 128 + SIGKILL;
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) {
    signaled_ = true;
    return 128 + WTERMSIG(status);
  }
  return std::nullopt;
}

void TaskProcess::stop() {
  stopped_ = true;
  ::kill(pid_, SIGTERM);
}

double TaskProcess::wall_s() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

std::int64_t TaskProcess::cycles_done() const {
  if (l_.result_db.empty() || !std::filesystem::exists(l_.result_db)) return -1;
  sqlite3* db = nullptr;
  std::int64_t n = -1;
  if (sqlite3_open_v2(l_.result_db.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_busy_timeout(db, 200);
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db, "SELECT max(cycle) FROM cycles WHERE run_id = ?", -1, &st, nullptr) == SQLITE_OK) {
      sqlite3_bind_text(st, 1, l_.run_id.c_str(), -1, SQLITE_TRANSIENT);
      if (sqlite3_step(st) == SQLITE_ROW && sqlite3_column_type(st, 0) != SQLITE_NULL) n = sqlite3_column_int64(st, 0);
    }
    sqlite3_finalize(st);
  }
  sqlite3_close(db);
  return n;
}

std::string database_bytes(const std::string& path) {
  namespace fs = std::filesystem;
  if (path.empty() || !fs::exists(path)) return "";
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) == SQLITE_OK) {
    sqlite3_busy_timeout(db, 5000);
    sqlite3_exec(db, "PRAGMA wal_checkpoint(TRUNCATE)", nullptr, nullptr, nullptr);
  }
  sqlite3_close(db);
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string exit_text(int code, bool signaled) {
  if (signaled) return "killed by signal " + std::to_string(code - 128) + " (" + (code - 128 < NSIG ? strsignal(code - 128) : "?") + ")";
  return "exit " + std::to_string(code);
}

std::string log_message(const std::string& log_path) {
  std::ifstream in(log_path);
  std::string line, last, error;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    last = line;
    if (line.rfind("error:", 0) == 0 || line.find(": error:") != std::string::npos || line.find("NOT PREPARED") != std::string::npos ||
        line.find("the ballast failed") != std::string::npos)
      error = line;
  }
  std::string m = !error.empty() ? error : last;
  if (m.size() > 2000) m = m.substr(0, 2000) + "...";
  return m.empty() ? "(no output; log " + log_path + ")" : m;
}

}  // namespace ts::campaign
