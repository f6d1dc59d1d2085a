// The project's exit-code rule on top of CLI11: --help prints usage and exits 0; any parse
// error (unknown option, bad or missing value) prints CLI11's message naming the argument and
// exits 2 (CLI11's own codes differ per error kind).
#pragma once

#include <CLI/CLI.hpp>

#include <optional>

namespace ts::planning {

// nullopt: parsed, go on; otherwise the exit code to return.
inline std::optional<int> parse_or_exit(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  return std::nullopt;
}

}  // namespace ts::planning
