// uavmec_monitor against a real run: list shows every process with its endpoints, status every
// worker and marks a killed one LOST within the liveliness lease, echo prints samples as JSON.
#include <signal.h>

#include <chrono>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "fixture.h"

namespace uavmec {
namespace {

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

std::vector<std::string> Words(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream in(line);
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

class Monitor : public Integration {
 protected:
  std::unique_ptr<testing::Process> Run(std::vector<std::string> args, const std::string& log) {
    std::vector<std::string> argv = {Bin("uavmec_monitor")};
    for (auto& a : args) argv.push_back(a);
    for (auto& a : Common()) argv.push_back(a);
    return std::make_unique<testing::Process>(argv, dir() + "/" + log);
  }
  // Runs the monitor to its end and returns its output.
  std::string Output(std::vector<std::string> args, const std::string& log) {
    auto m = Run(std::move(args), log);
    ExpectExit(*m, 0, 60s, log.c_str());
    return m->Log();
  }
};

TEST_F(Monitor, ListStatusAndEchoSeeTheRunAndAKilledWorkerTurnsLost) {
  const std::string cfg = Config("episodes: 1000000");
  auto learner = Learner(cfg, "ppo");
  auto workers = Workers(cfg);
  // The run is under way once a worker status reports batches.
  const std::string first =
      Output({"echo", "WorkerStatus", "--json", "--count", "8"}, "echo_ws.log");
  int parsed = 0;
  for (const auto& line : Lines(first)) {
    if (line.empty() || line[0] != '{') continue;
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["run_id"], run_);
    EXPECT_TRUE(j.contains("batches") && j.contains("timeouts") && j.contains("waiting_for"));
    ++parsed;
  }
  EXPECT_EQ(parsed, 8) << first;

  // list: the learner and four workers, each with its role's writers, and no mismatch.
  const std::string listing = Output({"list", "--wait", "2"}, "list.log");
  int learners = 0, worker_count = 0;
  std::string role;
  std::map<std::string, std::set<std::string>> writers;  // role -> topics written
  std::set<std::string> weight_partitions;
  for (const auto& line : Lines(listing)) {
    const auto w = Words(line);
    if (w.size() >= 2 && (w[1] == "uavmec_learner" || w[1] == "uavmec_worker")) {
      role = w[0];
      (role == "learner" ? learners : worker_count)++;
      EXPECT_NE(line.find("pid "), std::string::npos) << line;
    } else if (w.size() >= 2 && w[0] == "writer") {
      writers[role].insert(w[1]);
      // The run's partition, but a world's states and a UAV's weights in their own (protocol 6).
      if (w[1] == "UavState") {
        EXPECT_NE(line.find("[" + run_ + "/g0]"), std::string::npos) << line;
      } else if (w[1] == "PolicyWeights") {
        const size_t at = line.find("[" + run_ + "/u");
        EXPECT_NE(at, std::string::npos) << line;
        if (at != std::string::npos) weight_partitions.insert(line.substr(at, run_.size() + 5));
      } else {
        EXPECT_NE(line.find("[" + run_ + "]"), std::string::npos) << line;
      }
    }
  }
  EXPECT_EQ(weight_partitions, (std::set<std::string>{"[" + run_ + "/u0]", "[" + run_ + "/u1]",
                                                      "[" + run_ + "/u2]", "[" + run_ + "/u3]"}))
      << "one weights writer per UAV, each in its UAV's partition:\n"
      << listing;
  EXPECT_EQ(learners, 1) << listing;
  EXPECT_EQ(worker_count, 4) << listing;
  EXPECT_EQ(writers["learner"],
            (std::set<std::string>{"LearnerStatus", "PolicyWeights", "RunInfo"}))
      << listing;
  EXPECT_EQ(writers["worker"], (std::set<std::string>{"Trajectory", "UavState", "WorkerStatus"}))
      << listing;
  EXPECT_NE(listing.find("no QoS mismatch"), std::string::npos) << listing;

  // The same as JSON: five participants, each with its pid.
  const std::string listing_json = Output({"list", "--wait", "2", "--json"}, "list_json.log");
  const auto j = nlohmann::json::parse(listing_json.substr(listing_json.find('{')));
  ASSERT_EQ(j["participants"].size(), 5u) << listing_json;
  for (const auto& p : j["participants"]) EXPECT_GT(p["pid"].get<long long>(), 0) << p.dump();
  EXPECT_TRUE(j["mismatches"].empty()) << listing_json;

  // echo of the transient-local RunInfo and of the summarised weights.
  const std::string info = Output({"echo", "RunInfo", "--json", "--count", "1"}, "echo_ri.log");
  EXPECT_NE(info.find("\"run_id\":\"" + run_ + "\""), std::string::npos) << info;
  const std::string weights =
      Output({"echo", "PolicyWeights", "--json", "--count", "1"}, "echo_pw.log");
  EXPECT_NE(weights.find("\"flight_norm\":"), std::string::npos) << weights;

  // status: four live workers, then worker (0, 3) killed and shown LOST within the lease plus
  // one refresh of the table.
  auto status = Run({"status", "--plain", "--interval", "0.5", "--duration", "10"}, "status.log");
  std::this_thread::sleep_for(4s);
  const auto killed_at = std::chrono::steady_clock::now();
  workers[3]->Signal(SIGKILL);
  ExpectExit(*status, 0, 30s, "monitor status");
  const auto ended_at = std::chrono::steady_clock::now();
  const double kill_before_end = std::chrono::duration<double>(ended_at - killed_at).count();
  const auto out = Lines(status->Log());
  double table_t = -1, started_t = -1, lost_t = -1;
  double last_t = 0;
  int live_before = 0;
  for (const auto& line : out) {
    if (line.rfind("--- ", 0) == 0) {
      table_t = std::stod(line.substr(4));
      last_t = table_t;
      continue;
    }
    const auto w = Words(line);
    if (w.size() < 5 || w[1] != run_) continue;
    if (w[2] == "0" && w[3] == "3" && w[0] == "LOST" && lost_t < 0) lost_t = table_t;
    if (w[0] == "live" && table_t > 2 && table_t < 3.5) ++live_before;
    if (started_t < 0) started_t = table_t;
  }
  EXPECT_GE(live_before, 4) << status->Log();  // all four in the tables of 2-3.5 s
  ASSERT_GE(lost_t, 0) << status->Log();
  // The kill happened kill_before_end seconds before the monitor's last table (to within the
  // process exit); the LOST mark came within the 1 s lease plus a 0.5 s refresh and slack.
  const double kill_t = last_t - kill_before_end;
  EXPECT_LE(lost_t - kill_t, 2.5) << "killed at ~" << kill_t << " s, LOST at " << lost_t << " s\n"
                                  << status->Log();
  learner->Signal(SIGTERM);
  for (int u = 0; u < 3; ++u) workers[u]->Signal(SIGTERM);
}

}  // namespace
}  // namespace uavmec
