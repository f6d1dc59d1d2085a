// Subcommands of tracksettle-offline. Each registers its options on the app and returns the
// function that runs it (exit code).
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace ts::cli {

using Runner = std::function<int()>;

Runner add_dem_command(CLI::App& app);
Runner add_sample_command(CLI::App& app);
Runner add_fit_command(CLI::App& app);
Runner add_fem_command(CLI::App& app);
Runner add_sim_command(CLI::App& app);
Runner add_campaign_command(CLI::App& app);

}  // namespace ts::cli
