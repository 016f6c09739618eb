#include "process/process.h"

#include <signal.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <csignal>
#include <cstdio>
#include <memory>

namespace uavmec::process {
namespace {

volatile std::sig_atomic_t g_stop = 0;

void OnSignal(int) { g_stop = 1; }

}  // namespace

void InstallStopHandlers() {
  struct sigaction sa;
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool StopRequested() { return g_stop != 0; }

void ThrowIfStopped() {
  if (StopRequested()) throw Stopped();
}

void SetLogLevel(const std::string& level) {
  const spdlog::level::level_enum l = spdlog::level::from_str(level);
  // from_str answers "off" for any name it does not know.
  if (l == spdlog::level::off && level != "off") {
    throw ExitError(kExitError,
                    "--log-level '" + level + "' is not a level; use one of " + kLogLevels);
  }
  spdlog::set_level(l);
}

int ProcessMain(const char* name, int argc, char** argv, int (*run)(int, char**)) {
  try {
    // Not registered by name: a second ProcessMain in one process (the tests) replaces it.
    spdlog::set_default_logger(
        std::make_shared<spdlog::logger>(name, std::make_shared<spdlog::sinks::stderr_sink_mt>()));
    spdlog::set_pattern(std::string("[%H:%M:%S.%e] [") + name + "] %l: %v");
    InstallStopHandlers();
    return run(argc, argv);
  } catch (const Stopped&) {
    std::fprintf(stderr, "%s: stopped by signal\n", name);
    return kExitOk;
  } catch (const ExitError& e) {
    std::fprintf(stderr, "%s: %s\n", name, e.what());
    return e.code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", name, e.what());
    return kExitError;
  }
}

}  // namespace uavmec::process
