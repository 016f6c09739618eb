// uavmec_monitor against a real run: list shows every process with its endpoints, status every
// worker and marks a killed one LOST within the liveliness lease, echo prints samples as JSON;
// status shows the expert generator with its figures, and LOST once it is killed.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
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

// The expert in `status`, with figures that can be counted by hand. 2000 episodes of 10 slots
// are 20000 samples per UAV, 5 messages of at most 4096 each, 20 in all. First a whole fill: the
// expert's last row and its last ExpertStatus say done, 20 messages, 80000 samples, and the
// learner's buffer full as it heard it, and the learner received those 80000 samples. Then an
// expert whose learner stops (SIGSTOP) as soon as its reader matched: the first message goes
// out, the second blocks (unacknowledged, the first fills the writer's history), and the expert
// waits, live, until it is killed -9: LOST within the lease plus a refresh.
TEST_F(Monitor, StatusShowsTheExpertWithItsFiguresAndAKilledOneTurnsLost) {
  const std::string cfg = dir() + "/expert.pbtxt";
  std::ofstream(cfg) << "network { hidden: 32 } gail { expert_buffer_episodes: 2000 } "
                        "run { replicas: 4 episodes: 1000000 } scenario { slots: 10 }\n";
  auto status = Run({"status", "--plain", "--interval", "0.5", "--duration", "90"}, "status.log");
  auto echo = Run({"echo", "ExpertStatus", "--json", "--duration", "90"}, "echo_es.log");
  auto expert = [&](const std::string& log) {
    return std::make_unique<testing::Process>(
        std::vector<std::string>{Bin("uavmec_expert"), "--config", cfg, "--run", run_, "--domain",
                                 std::to_string(domain_)},
        dir() + "/" + log);
  };
  // Columns: state, run, host, doing, messages, samples, episodes, learner buffer, seen, waiting.
  auto last_row = [&](const std::string& state, const std::string& doing,
                      const std::string& messages) {
    std::vector<std::string> last;
    for (const auto& line : Lines(status->Log())) {
      const auto w = Words(line);
      if (w.size() >= 9 && w[0] == state && w[1] == run_ && w[3] == doing && w[4] == messages) {
        last = w;
      }
    }
    return last;
  };
  char host[64] = "";
  gethostname(host, sizeof host - 1);

  auto learner = Learner(cfg, "dppoil", {}, dir() + "/run1");
  auto whole = expert("expert1.log");
  ExpectExit(*whole, 0, 60s, "expert");
  ASSERT_TRUE(testing::WaitFor([&] { return !last_row("LOST", "done", "20").empty(); }, 5s))
      << status->Log() << whole->Log();
  learner->Signal(SIGTERM);
  ExpectExit(*learner, 0, 30s, "learner");
  {
    const auto w = last_row("LOST", "done", "20");
    EXPECT_EQ(w[2], host);
    EXPECT_EQ(w[5], "80000");
    EXPECT_EQ(w[6], "2000");
    EXPECT_EQ(w[7], "80000/80000");  // 2000 x 10 x 4 samples
    EXPECT_EQ(w[8], "full");
    EXPECT_EQ(Summary(dir() + "/run1")["expert_samples"], 80000) << "the learner received";
    EXPECT_NE(whole->Log().find("refilling: 2000 episodes, 20 messages, 80000 samples sent"),
              std::string::npos)
        << whole->Log();
  }

  learner = Learner(cfg, "dppoil", {}, dir() + "/run2");
  auto stuck = expert("expert2.log");
  ASSERT_TRUE(testing::WaitFor(
      [&] { return stuck->Log().find("filling: 0 episodes") != std::string::npos; }, 60s))
      << stuck->Log();
  learner->Signal(SIGSTOP);
  // Before the learner's participant lease (10 s) runs out and unmatches its reader.
  // The row of that message, then (refreshed within a second) the same with what it waits for.
  const bool waits = testing::WaitFor(
      [&] {
        const auto row = last_row("live", "filling", "1");
        return row.size() > 9 && row[9] != "-";
      },
      5s);
  const auto killed_at = std::chrono::steady_clock::now();
  stuck->Signal(SIGKILL);
  const bool lost = testing::WaitFor([&] { return !last_row("LOST", "filling", "1").empty(); }, 5s);
  const double lost_after =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - killed_at).count();
  learner->Signal(SIGCONT);
  learner->Signal(SIGTERM);
  ASSERT_TRUE(waits) << status->Log() << stuck->Log();
  {
    const auto w = last_row("live", "filling", "1");
    EXPECT_EQ(w[5], "4096");  // uav 0's first message
    EXPECT_EQ(w[6], "0");     // episodes count once the buffer's worth is out
    std::string waiting;
    for (size_t i = 9; i < w.size(); ++i) waiting += (i > 9 ? " " : "") + w[i];
    EXPECT_EQ(waiting, "the learner to fill its expert buffer");
  }
  ASSERT_TRUE(lost) << status->Log();
  // The 1 s lease, a 0.5 s refresh of the table and slack.
  EXPECT_LE(lost_after, 3.0) << status->Log();

  // The same figures whole, from echo: the first expert's last word and the second's.
  echo->Signal(SIGTERM);
  ExpectExit(*echo, 0, 10s, "echo");
  std::map<std::string, nlohmann::json> last;  // process_id -> its last sample
  for (const auto& line : Lines(echo->Log())) {
    if (line.empty() || line[0] != '{') continue;
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["run_id"], run_) << line;
    last[j["process_id"].get<std::string>()] = j;
  }
  ASSERT_EQ(last.size(), 2u) << echo->Log();
  std::vector<nlohmann::json> by_state;
  for (const auto& [id, j] : last) {
    EXPECT_EQ(id.rfind(std::string("expert@") + host + ":", 0), 0u) << id;
    by_state.push_back(j);
  }
  std::sort(by_state.begin(), by_state.end(),
            [](const auto& a, const auto& b) { return a["state"] < b["state"]; });
  EXPECT_EQ(by_state[0]["state"], "done");
  EXPECT_EQ(by_state[0]["batches"], 20);
  EXPECT_EQ(by_state[0]["samples"], 80000);
  EXPECT_EQ(by_state[0]["episodes"], 2000);
  EXPECT_EQ(by_state[0]["learner_full"], true);
  EXPECT_EQ(by_state[0]["learner_samples"], 80000);
  EXPECT_EQ(by_state[1]["state"], "filling");
  EXPECT_EQ(by_state[1]["batches"], 1);
  EXPECT_EQ(by_state[1]["samples"], 4096);
  status->Signal(SIGTERM);
}

}  // namespace
}  // namespace uavmec
