// The command-line pieces every binary shares (CLI11).
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>

#include "process/process.h"

namespace uavmec::process {

// --log-level LEVEL into *level (checked by SetLogLevel once parsed).
inline CLI::Option* AddLogLevelOption(CLI::App& app, std::string* level) {
  return app.add_option("--log-level", *level, std::string("Log level: ") + kLogLevels)
      ->capture_default_str();
}

// Parses argv. Returns the exit code when the process should stop here: kExitOk after --help,
// kExitError after a bad command line (CLI11's message printed); nullopt to go on.
inline std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --help-all
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitError;
  }
  return std::nullopt;
}

}  // namespace uavmec::process
