// tracksettle-offline: the high-fidelity side of tracksettle (DEM, and with later issues FEM,
// the coupled TPSA model, calibration and campaigns).
//
// Exit codes: 0 success; 2 usage or input error (message names the input); 3 the simulation
// became unstable (message names the body and the likely cause); 1 any other failure.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli/commands.hpp"
#include "common/input.hpp"
#include "dem/world.hpp"

namespace {

// OpenMP threads that spin while they wait make a run 4-10x slower when the cores are shared
// (two runs, or a run beside a build). The OpenMP runtime reads OMP_WAIT_POLICY once, when it is
// loaded, so the program restarts itself once with PASSIVE unless the user chose a policy.
void default_passive_wait(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  ::execv("/proc/self/exe", argv);  // returns only on failure: then go on as we are
}

}  // namespace

int main(int argc, char** argv) {
  default_passive_wait(argv);
  CLI::App app{"tracksettle-offline: DEM and FE simulation and calibration of railway ballast (tracksettle)"};
  app.require_subcommand(1);
  std::vector<ts::cli::Runner> runners;
  runners.push_back(ts::cli::add_dem_command(app));
  runners.push_back(ts::cli::add_sample_command(app));
  runners.push_back(ts::cli::add_fit_command(app));
  runners.push_back(ts::cli::add_fem_command(app));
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
