// What every uavmec binary shares around its work: the exit codes, the stop signals, the log
// format and level, and the main that turns any error into a message and an exit code
// (docs/operations.md, "Exit codes" and "Logs").
#pragma once

#include <stdexcept>
#include <string>

namespace uavmec::process {

// Exit codes of every uavmec binary.
inline constexpr int kExitOk = 0;
inline constexpr int kExitError = 2;           // bad flags, unreadable config, DDS failure
inline constexpr int kExitConfigMismatch = 3;  // RunInfo disagrees with this process's config
inline constexpr int kExitLearnerGone = 4;     // no RunInfo within --learner-timeout at the start
inline constexpr int kExitStalled = 5;         // no progress for run.stall_timeout_s
inline constexpr int kExitAnotherLearner = 6;  // the learner: another one is running this run
// A stream the process reads had two writers at once and run.on_contested is STOP
// (transport/contest.h).
inline constexpr int kExitContested = 7;
// CLI11 exits 105-110 for bad flags and 0 for --help; ProcessMain maps a parse error to
// kExitError so that every bad command line gives the same code.

// A failure that ends the process with `code()`; what() is the message for stderr.
class ExitError : public std::runtime_error {
 public:
  ExitError(int code, const std::string& message) : std::runtime_error(message), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

// Thrown out of any wait once SIGINT or SIGTERM arrived: the process unwinds (DDS entities are
// deleted by RAII) and exits 0 without finishing its batch.
class Stopped : public std::exception {
 public:
  const char* what() const noexcept override { return "stopped by signal"; }
};

// The one stop mechanism: SIGINT / SIGTERM set a flag that StopRequested reads; no SA_RESTART,
// so sleeps end early. ProcessMain installs the handlers.
void InstallStopHandlers();
bool StopRequested();
// Throws Stopped if StopRequested().
void ThrowIfStopped();

// The levels --log-level takes, as spdlog names them.
inline constexpr const char* kLogLevels = "trace, debug, info, warn, error, critical, off";
// Sets spdlog's level; throws ExitError(kExitError) naming the level and kLogLevels when unknown.
void SetLogLevel(const std::string& level);

// The main of every binary: sets the log format ("[HH:MM:SS.mmm] [name] level: message", on
// stderr, so stdout keeps only results and progress lines), installs the stop handlers and
// calls run(argc, argv). Its return value is the exit code; Stopped exits kExitOk, ExitError its
// code, any other exception kExitError, each with one line "name: message" on stderr.
int ProcessMain(const char* name, int argc, char** argv, int (*run)(int, char**));

}  // namespace uavmec::process
