#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "campaign/campaign.hpp"
#include "cli/commands.hpp"
#include "common/input.hpp"

namespace ts::cli {

Runner add_campaign_command(CLI::App& app) {
  auto o = std::make_shared<campaign::Options>();
  auto quiet = std::make_shared<bool>(false);
  auto status = std::make_shared<std::string>();
  auto status_all = std::make_shared<bool>(false);
  CLI::App* sub = app.add_subcommand(
      "campaign", "Run a calibration campaign: the cases of a plan (grid or Latin hypercube over TRACK.toml keys) into one database");
  sub->add_option("--plan", o->plan, "Campaign plan (PLAN.toml; offline/campaign/README.md)")->check(CLI::ExistingFile);
  sub->add_option("--db", o->db, "Results database the cases are written into (created if missing)")->required();
  sub->add_flag("--status", *status_all, "Print where the database's campaigns stand (with --name: one) and exit; read-only");
  sub->add_option("--name", *status, "With --status: the campaign to show")->needs("--status");
  sub->add_option("--jobs", o->jobs, "Cases run at once on this machine (ignored under mpirun: one per worker rank)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  sub->add_option("--worker-timeout", o->worker_timeout_s,
                  "Under mpirun: seconds a busy worker rank may stay silent before its case is handed out again (it reports every 2 s)")
      ->check(CLI::Range(5.0, 86400.0))
      ->capture_default_str();
  sub->add_option("--out", o->out, "Campaign directory: samples, cases, logs, checkpoints (default: NAME beside the database)");
  sub->add_flag("--quiet", *quiet, "No progress output");
  sub->footer(
      "Rerun the same command to resume: finished tasks are skipped, interrupted ones resume from their checkpoints. "
      "Under mpirun rank 0 coordinates and owns the database, every other rank runs one case at a time.\n"
      "Exit codes: 0 every case ended with a result (finished, or stopped as failed by the ballast); 1 some task failed "
      "with an error (stored in campaign_tasks.error); 2 a bad plan or option; 130 stopped by a signal.\n"
#ifdef TS_HAVE_MPI
      "This build: with MPI (mpirun -np N tracksettle-offline campaign ...: 1 coordinator, N-1 workers)."
#else
      "This build: without MPI (local workers only; install libopenmpi-dev and rebuild for the task farm)."
#endif
  );
  return [sub, o, quiet, status, status_all]() -> int {
    if (!sub->parsed()) return -1;
    o->progress = !*quiet;
    if (*status_all) {
      if (!o->plan.empty()) throw io::InputError("--status reads the database only: give --name NAME, not --plan");
      if (!std::filesystem::exists(o->db)) throw io::InputError("--db " + o->db + ": no such file");
      return campaign::print_status(o->db, *status);
    }
    if (o->plan.empty()) throw io::InputError("--plan is required (or --status to show a database's campaigns)");
    if (campaign::under_mpi()) return campaign::run_mpi(*o);
    auto w = campaign::local_workers(o->jobs);
    return campaign::run_campaign(*o, *w);
  };
}

}  // namespace ts::cli
