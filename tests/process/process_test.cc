// The main wrapper's exit codes, the log level and the command-line outcomes of every binary.
#include "process/process.h"

#include <gtest/gtest.h>

#include <csignal>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/clock.h"
#include "process/cli.h"
#include "process/wait_policy.h"

namespace uavmec::process {
namespace {

int Throws(int code) {
  static int which;
  which = code;
  return ProcessMain("uavmec_test", 0, nullptr, [](int, char**) -> int {
    if (which == kExitOk) throw Stopped();
    if (which == kExitError) throw std::runtime_error("boom");
    throw ExitError(which, "coded");
  });
}

TEST(ProcessMain, TurnsEachFailureIntoItsExitCode) {
  EXPECT_EQ(Throws(kExitStalled), kExitStalled);
  EXPECT_EQ(Throws(kExitAnotherLearner), kExitAnotherLearner);
  EXPECT_EQ(Throws(kExitError), kExitError);
  EXPECT_EQ(Throws(kExitOk), kExitOk);  // a signal's Stopped is a clean stop
  EXPECT_EQ(ProcessMain("uavmec_test", 0, nullptr, [](int, char**) { return 7; }), 7);
}

TEST(ProcessMain, SignalsSetTheOneStopFlag) {
  ProcessMain("uavmec_test", 0, nullptr, [](int, char**) {
    EXPECT_FALSE(StopRequested());
    std::raise(SIGTERM);  // handled: the flag, not the default action
    EXPECT_TRUE(StopRequested());
    EXPECT_THROW(ThrowIfStopped(), Stopped);
    return 0;
  });
}

TEST(LogLevel, KnownLevelsAndARefusalNamingTheChoices) {
  EXPECT_NO_THROW(SetLogLevel("debug"));
  EXPECT_NO_THROW(SetLogLevel("off"));
  try {
    SetLogLevel("loud");
    FAIL() << "no error";
  } catch (const ExitError& e) {
    EXPECT_EQ(e.code(), kExitError);
    EXPECT_NE(std::string(e.what()).find("'loud'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("warn"), std::string::npos);
  }
  SetLogLevel("info");
}

std::optional<int> Parse(std::vector<std::string> args) {
  CLI::App app{"test"};
  int n = 0;
  app.add_option("--n", n)->check(CLI::Range(0, 9));
  std::string level = "info";
  AddLogLevelOption(app, &level);
  std::vector<char*> argv;
  static std::string name = "uavmec_test";
  argv.push_back(name.data());
  for (auto& a : args) argv.push_back(a.data());
  return ParseCommandLine(app, static_cast<int>(argv.size()), argv.data());
}

TEST(ParseCommandLine, HelpIsOkABadLineIsAnErrorAGoodOneGoesOn) {
  EXPECT_EQ(Parse({"--help"}), kExitOk);
  EXPECT_EQ(Parse({"--bogus"}), kExitError);
  EXPECT_EQ(Parse({"--n", "12"}), kExitError);  // out of range
  EXPECT_EQ(Parse({"--n", "3", "--log-level", "warn"}), std::nullopt);
}

}  // namespace
}  // namespace uavmec::process

namespace uavmec::process {
namespace {

// The wait policy of every process that joins a run: the status at once and then once a second,
// the stall exit once run.stall_timeout_s has passed (naming the wait), never with 0.
TEST(WaitPolicy, PublishesTheStatusAtOnceThenEverySecond) {
  int published = 0;
  WaitPolicy wait(0, {[&] { ++published; }, nullptr});
  const std::int64_t since = MonotonicNs();
  wait.Waiting(since, "the first weights");
  EXPECT_EQ(published, 1);
  EXPECT_EQ(wait.waiting_for(), "the first weights");
  wait.Waiting(since, "the first weights");
  EXPECT_EQ(published, 1) << "not again within kWaitStatusS";
  wait.Done();
  EXPECT_EQ(wait.waiting_for(), "");
}

TEST(WaitPolicy, StallsOnceTheTimeoutHasPassedNamingTheWait) {
  WaitPolicy wait(0.5, {});
  const std::int64_t now = MonotonicNs();
  EXPECT_NO_THROW(wait.Waiting(now - NsFromSeconds(0.4), "weights version 3"));
  try {
    wait.Waiting(now - NsFromSeconds(0.6), "weights version 3");
    FAIL() << "no stall after 0.6 s of a 0.5 s timeout";
  } catch (const ExitError& e) {
    EXPECT_EQ(e.code(), kExitStalled);
    EXPECT_STREQ(e.what(), "stalled: waited 0 s (run.stall_timeout_s) for weights version 3");
  }
}

TEST(WaitPolicy, ATimeoutOfZeroWaitsForEver) {
  WaitPolicy wait(0, {});
  EXPECT_NO_THROW(wait.Waiting(MonotonicNs() - NsFromSeconds(1e6), "the learner"));
}

}  // namespace
}  // namespace uavmec::process
