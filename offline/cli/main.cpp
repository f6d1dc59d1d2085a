// tracksettle-offline: the high-fidelity side of tracksettle (DEM, and with later issues FEM,
// the coupled TPSA model, calibration and campaigns).
//
// Exit codes: 0 success; 2 usage or input error (message names the input); 3 the simulation
// became unstable (message names the body and the likely cause); 4 `sample`: the sample is not
// prepared; 5 `sim`: the ballast or the subgrade failed (the run is stored with status
// "failed"); 130 stopped by a signal (checkpointed); 1 any other failure.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli/commands.hpp"
#include "common/input.hpp"
#include "dem/world.hpp"

namespace {

// OpenMP threads that spin while they wait make a run 4-10x slower when the cores are shared
// (two runs, or a run beside a build); threads that sleep at once cost a futex wake-up at every
// step's barrier. A short spin (GOMP_SPINCOUNT = 1000, a few microseconds) keeps most of both:
// measured on this 2-core VM, 7,360 discs on 2 threads, alone 5.1e7 disc-steps/s (sleeping at
// once 4.2e7) and two such runs at once 3.7 s (sleeping 3.0 s, spinning 7-11 s).
// `--dedicated` (sim, dem) says the run has the machine to itself: a longer spin (10,000) then
// bridges the gaps between a step's barriers. Measured on the TPSA reference model, 2 threads,
// 30 cycles: 14.1-14.7 s with 1,000, 7.9-8.5 s with 10,000, bit for bit the same results; but two
// such runs at once took 27.0 s with 10,000 against 8.5-8.7 s with 1,000.
// The OpenMP runtime reads its settings once, when it is loaded, so the program restarts itself
// once with the setting unless the user chose a policy (OMP_WAIT_POLICY or GOMP_SPINCOUNT).
void default_wait_policy(int argc, char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr || std::getenv("GOMP_SPINCOUNT") != nullptr) return;
  bool dedicated = false;
  for (int k = 1; k < argc; ++k) dedicated = dedicated || std::strcmp(argv[k], "--dedicated") == 0;
  ::setenv("GOMP_SPINCOUNT", dedicated ? "10000" : "1000", 1);
  ::execv("/proc/self/exe", argv);  // returns only on failure: then go on as we are
}

}  // namespace

int main(int argc, char** argv) {
  default_wait_policy(argc, argv);
  CLI::App app{"tracksettle-offline: DEM and FE simulation and calibration of railway ballast (tracksettle)"};
  app.require_subcommand(1);
  std::vector<ts::cli::Runner> runners;
  runners.push_back(ts::cli::add_dem_command(app));
  runners.push_back(ts::cli::add_sample_command(app));
  runners.push_back(ts::cli::add_fit_command(app));
  runners.push_back(ts::cli::add_fem_command(app));
  runners.push_back(ts::cli::add_sim_command(app));
  runners.push_back(ts::cli::add_campaign_command(app));
  // `tracksettle-offline NOSUCH --help` would print the top help: an unknown subcommand is a
  // usage error whatever follows it.
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands({})) known = known || sub->get_name() == argv[1];
    if (!known) {
      std::fprintf(stderr, "error: unknown command '%s' (see tracksettle-offline --help)\n", argv[1]);
      return ts::io::kExitUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return ts::io::kExitUsage;
  }
  try {
    for (auto& run : runners) {
      const int rc = run();
      if (rc >= 0) return rc;
    }
    return ts::io::kExitUsage;
  } catch (const ts::io::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return ts::io::kExitUsage;
  } catch (const ts::dem::BlowUp& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
