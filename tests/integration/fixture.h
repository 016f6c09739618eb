// The integration tests' fixture: a test folder, a run name and DDS domain of its own (so tests
// run in parallel), the loopback profile, and helpers that start the real processes and read what
// they leave (learner_summary.json, metrics.csv, checkpoints).
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "process.h"
#include "rl/checkpoint_io.h"
#include "rl/checkpoint_state.h"

namespace uavmec {

using namespace std::chrono_literals;

constexpr char kSmall[] =
    "network { hidden: 32 } gail { expert_buffer_episodes: 8 } "
    "run { replicas: 4 checkpoint_every_updates: 2 peer_timeout_s: 0.5 ";

class Integration : public ::testing::Test {
 protected:
  void SetUp() override {
    // A parameterised test is named "Name/0": a slash has no place in a folder or partition.
    std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::replace(name.begin(), name.end(), '/', '_');
    dir_ = ::testing::TempDir() + "/uavmec_it_" + name + "_" + std::to_string(getpid());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    // A partition name has at most 64 characters.
    run_ = "it-" + name.substr(0, 40) + "-" + std::to_string(getpid());
    domain_ = 20 + getpid() % 200;
    setenv("CYCLONEDDS_URI",
           ("file://" + std::string(UAVMEC_SOURCE_DIR) + "/deploy/dds/loopback.xml").c_str(), 1);
  }
  void TearDown() override {
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }

 public:
  const std::string& dir() const { return dir_; }

  // Writes a config (kSmall plus `run_extra` inside run { } and `scenario_extra` inside
  // scenario { }, which always has 10 slots) and returns its path.
  std::string Config(const std::string& run_extra, const std::string& scenario_extra = "",
                     const std::string& file = "config.pbtxt") {
    const std::string path = dir_ + "/" + file;
    std::ofstream(path) << kSmall << run_extra << " } scenario { slots: 10 " << scenario_extra
                        << " }\n";
    return path;
  }
  std::string Bin(const char* name) const { return std::string(UAVMEC_BIN_DIR) + "/" + name; }
  std::vector<std::string> Common() const {
    return {"--run", run_, "--domain", std::to_string(domain_)};
  }
  std::unique_ptr<testing::Process> Learner(const std::string& config, const std::string& algo,
                                            std::vector<std::string> extra = {},
                                            const std::string& out = "") {
    std::vector<std::string> argv = {Bin("uavmec_learner"),
                                     "--config",
                                     config,
                                     "--algo",
                                     algo,
                                     "--out",
                                     out.empty() ? dir_ + "/run" : out};
    for (auto& a : Common()) argv.push_back(a);
    for (auto& a : extra) argv.push_back(a);
    return std::make_unique<testing::Process>(
        argv, dir_ + "/learner" + std::to_string(learners_++) + ".log");
  }
  std::unique_ptr<testing::Process> Worker(int uav, int group, const std::string& config,
                                           const std::string& tag = "",
                                           const std::vector<std::string>& extra = {}) {
    // No --replicas: a worker takes E from the learner's RunInfo.
    std::vector<std::string> argv = {
        Bin("uavmec_worker"), "--uav", std::to_string(uav), "--group", std::to_string(group),
        "--config",           config};
    for (auto& a : Common()) argv.push_back(a);
    for (auto& a : extra) argv.push_back(a);
    return std::make_unique<testing::Process>(argv, dir_ + "/worker_g" + std::to_string(group) +
                                                        "_u" + std::to_string(uav) + tag + ".log");
  }
  std::vector<std::unique_ptr<testing::Process>> Workers(const std::string& config,
                                                         int groups = 1) {
    std::vector<std::unique_ptr<testing::Process>> w;
    for (int g = 0; g < groups; ++g)
      for (int u = 0; u < 4; ++u) w.push_back(Worker(u, g, config));
    return w;
  }
  nlohmann::json Summary(const std::string& out = "") const {
    std::ifstream in((out.empty() ? dir_ + "/run" : out) + "/learner_summary.json");
    return nlohmann::json::parse(in);
  }
  int MetricsRows(const std::string& out = "") const {
    std::ifstream in((out.empty() ? dir_ + "/run" : out) + "/metrics.csv");
    int rows = -1;  // the header
    for (std::string line; std::getline(in, line);) ++rows;
    return rows;
  }
  static void ExpectExit(testing::Process& p, int code, std::chrono::milliseconds timeout,
                         const char* what) {
    const auto rc = p.Wait(timeout);
    ASSERT_TRUE(rc.has_value()) << what << " did not exit in time; log:\n" << p.Log();
    EXPECT_EQ(*rc, code) << what << " log:\n" << p.Log();
  }

  std::string dir_, run_;
  int domain_ = 0, learners_ = 0;
};

// Whether a log or a message says `what`.
inline bool Contains(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

inline std::string WeightsHash(const std::string& ckpt_path) {
  return std::to_string(rl::WeightsHash(rl::ReadCheckpointFile(ckpt_path)));
}

}  // namespace uavmec
