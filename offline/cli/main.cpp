// tracksettle-offline: the high-fidelity side of tracksettle (DEM, and with later issues FEM,
// the coupled TPSA model, calibration and campaigns).
//
// Exit codes: 0 success; 2 usage or input error (message names the input); 3 the simulation
// became unstable (message names the body and the likely cause); 1 any other failure.
#include <cstdio>
#include <exception>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli/commands.hpp"
#include "common/input.hpp"
#include "dem/world.hpp"

int main(int argc, char** argv) {
  CLI::App app{"tracksettle-offline: DEM and FE simulation and calibration of railway ballast (tracksettle)"};
  app.require_subcommand(1);
  std::vector<ts::cli::Runner> runners;
  runners.push_back(ts::cli::add_dem_command(app));
  runners.push_back(ts::cli::add_sample_command(app));
  runners.push_back(ts::cli::add_fit_command(app));
  runners.push_back(ts::cli::add_fem_command(app));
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
