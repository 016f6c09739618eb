// A live run read by another vendor's DDS (docs/interop.md): uavmec_fastdds_subscriber, built with
// eProsima Fast DDS from the unmodified IDL, joins a sync DPPOIL run (learner, expert generator,
// four workers, over loopback) and must read every topic; what it read is checked against the
// run's own outputs (learner_summary.json, the final checkpoint). A second Fast DDS subscriber in
// the same run announces Fast DDS's type information, as fastddsgen -typeobject code does by
// default, and reads nothing: the setting that the recipe turns off matters.
#include <cstdint>
#include <map>
#include <set>
#include <string>

#include "base/incarnation.h"
#include "fixture.h"
#include "rl/checkpoint_io.h"
#include "rl/checkpoint_state.h"
#include "rl/learner_core.h"
#include "uavmec.h"

namespace uavmec {
namespace {

constexpr const char* kTopics[] = {"RunInfo",    "LearnerStatus", "WorkerStatus",  "PolicyWeights",
                                   "Trajectory", "UavState",      "ExpertSamples", "ExpertStatus"};

class FastDds : public Integration {
 protected:
  std::unique_ptr<testing::Process> Subscriber(const std::string& tag,
                                               std::vector<std::string> extra = {}) {
    std::vector<std::string> argv = {
        Bin("uavmec_fastdds_subscriber"),
        "--profile",
        std::string(UAVMEC_SOURCE_DIR) + "/deploy/dds/fastdds_loopback.xml",
        "--out",
        dir() + "/" + tag + ".json",
        "--timeout",
        "150"};
    for (auto& a : Common()) argv.push_back(a);
    for (auto& a : extra) argv.push_back(a);
    return std::make_unique<testing::Process>(argv, dir() + "/" + tag + ".log");
  }
  nlohmann::json Seen(const std::string& tag) const {
    std::ifstream in(dir() + "/" + tag + ".json");
    return nlohmann::json::parse(in);
  }
};

// The weights hash of what the learner publishes for `uav` (PolicyWeights' flight_params then
// alloc_params, FNV-1a 64 over the float bits), from the learner core its final checkpoint
// restores.
std::string PublishedWeightsHash(const rl::LearnerCore& core, int uav) {
  const rl::ActorWeights w = core.Weights(uav);
  std::uint64_t h = rl::HashFloatBits(rl::kFnvOffsetBasis, w.flight.data(), w.flight.size());
  h = rl::HashFloatBits(h, w.alloc.data(), w.alloc.size());
  return std::to_string(h);
}

TEST_F(FastDds, FastDdsSubscriberReadsEveryTopicOfALiveRun) {
  const std::string cfg = Config("episodes: 32 seed: 3");
  // Started before the run, so that the volatile streams (trajectories, expert samples) are
  // matched before their first sample; the Fast DDS participants need ~1 s to start.
  auto reader = Subscriber("fastdds", {"--until-finished"});
  auto announcing = Subscriber("fastdds_announcing", {"--announce-type-information"});
  std::this_thread::sleep_for(2s);
  auto learner = Learner(cfg, "dppoil");
  auto expert = std::make_unique<testing::Process>(
      std::vector<std::string>{Bin("uavmec_expert"), "--config", cfg, "--run", run_, "--domain",
                               std::to_string(domain_)},
      dir() + "/expert.log");
  auto workers = Workers(cfg);
  ExpectExit(*learner, 0, 120s, "learner");
  ExpectExit(*expert, 0, 30s, "expert");
  for (auto& w : workers) ExpectExit(*w, 0, 30s, "worker");
  ExpectExit(*reader, 0, 30s, "Fast DDS subscriber");
  announcing->Signal(SIGTERM);
  ExpectExit(*announcing, 1, 30s, "announcing Fast DDS subscriber");

  const auto s = Summary();
  const auto seen = Seen("fastdds");
  // Every topic, at least once.
  for (const char* topic : kTopics) {
    EXPECT_GT(seen["samples"][topic].get<int>(), 0) << topic << "\n" << seen.dump(1);
  }
  EXPECT_TRUE(seen["never_read"].empty()) << seen.dump(1);

  // RunInfo: this run, its dimensions and protocol.
  const auto& info = seen["run_info"];
  EXPECT_EQ(info["run_id"], run_);
  EXPECT_EQ(info["protocol_version"], uavmec_kProtocolVersion);
  EXPECT_EQ(info["num_uavs"], 4);
  EXPECT_EQ(info["replicas"], 4);
  EXPECT_EQ(info["slots"], 10);
  EXPECT_EQ(info["groups"], 1);
  EXPECT_EQ(info["sync_mode"], true);
  EXPECT_GT(info["config_text_bytes"].get<int>(), 100);
  const std::string incarnation =
      IncarnationText(std::stoull(info["incarnation"].get<std::string>()));
  EXPECT_EQ(incarnation, s["incarnation"]);

  // LearnerStatus: the final version and episodes, and "finished".
  EXPECT_EQ(seen["learner"]["version"], s["version"]);
  EXPECT_EQ(seen["learner"]["episodes"], s["episodes"]);
  EXPECT_EQ(seen["learner"]["episodes"], 32);
  EXPECT_EQ(seen["learner"]["finished"], true);

  // PolicyWeights: each UAV's final version, bit for bit the weights of the final checkpoint.
  const auto ckpt = rl::ReadCheckpointFile(dir() + "/run/latest.ckpt");
  rl::LearnerCore core(rl::WithAlgorithm(ckpt.config(), ckpt.algo()), 1);
  core.Restore(ckpt);
  ASSERT_EQ(seen["weights"].size(), 4u) << seen.dump(1);
  for (int u = 0; u < 4; ++u) {
    SCOPED_TRACE("uav " + std::to_string(u));
    const auto& w = seen["weights"][std::to_string(u)];
    EXPECT_EQ(w["version"], s["version"]);
    EXPECT_EQ(w["version"], core.version(u));
    EXPECT_EQ(IncarnationText(std::stoull(w["incarnation"].get<std::string>())), s["incarnation"]);
    EXPECT_EQ(w["flight_params"], info["flight_params"]);
    EXPECT_EQ(w["alloc_params"], info["alloc_params"]);
    EXPECT_EQ(w["hash"], PublishedWeightsHash(core, u));
  }

  // Trajectory: every batch each worker sent, without a gap (by fragment_seq), up to the last the
  // learner took or beyond (a worker plays the batch after the last while the learner
  // finishes), enough UAV-episodes for the run, played with the versions of the run.
  std::int64_t uav_episodes = 0;
  ASSERT_EQ(s["senders"].size(), 4u) << s.dump(1);
  for (const auto& sender : s["senders"]) {
    const std::string key =
        std::to_string(sender["group"].get<int>()) + "/" + std::to_string(sender["uav"].get<int>());
    SCOPED_TRACE("sender " + key);
    const auto& t = seen["trajectory"]["senders"][key];
    ASSERT_TRUE(t.is_object()) << seen["trajectory"].dump(1);
    EXPECT_GE(t["last_seq"].get<int>(), sender["last_seq"].get<int>());
    EXPECT_EQ(t["fragments"].get<int>(), t["last_seq"].get<int>() + 1);
    uav_episodes += t["uav_episodes"].get<std::int64_t>();
  }
  EXPECT_GE(uav_episodes, 4 * 32);
  EXPECT_GE(seen["trajectory"]["max_policy_version"].get<int>(), s["version"].get<int>() - 1);
  EXPECT_LE(seen["trajectory"]["max_policy_version"].get<int>(), s["version"].get<int>());
  EXPECT_EQ(seen["trajectory"]["inconsistent"], 0);

  // UavState: the world's four UAVs, slots 0..10 (10 the final positions).
  EXPECT_EQ(seen["uav_state"]["senders"], nlohmann::json::array({"0/0", "0/1", "0/2", "0/3"}));
  EXPECT_EQ(seen["uav_state"]["max_slot"], 10);
  EXPECT_EQ(seen["uav_state"]["inconsistent"], 0);

  // WorkerStatus: the four workers, each having played batches.
  ASSERT_EQ(seen["workers"].size(), 4u) << seen.dump(1);
  for (const auto& [id, w] : seen["workers"].items()) {
    EXPECT_GT(w["batches"].get<int>(), 0) << id;
  }

  // ExpertStatus: the one expert, having sent messages.
  ASSERT_EQ(seen["experts"].size(), 1u) << seen.dump(1);
  for (const auto& [id, e] : seen["experts"].items()) {
    EXPECT_GT(e["batches"].get<int>(), 0) << id;
  }

  // ExpertSamples: every UAV's, at least the pairs the learner received (8 episodes x 10 slots
  // fill a UAV's buffer).
  std::int64_t expert_pairs = 0;
  ASSERT_EQ(seen["expert"]["uavs"].size(), 4u) << seen.dump(1);
  for (const auto& [uav, e] : seen["expert"]["uavs"].items()) {
    EXPECT_GE(e["pairs"].get<int>(), 8 * 10) << "uav " << uav;
    expert_pairs += e["pairs"].get<std::int64_t>();
  }
  EXPECT_GE(expert_pairs, s["expert_samples"].get<std::int64_t>());
  EXPECT_EQ(seen["expert"]["inconsistent"], 0);

  // With Fast DDS's type information announced, Cyclone drops its endpoints' announcements:
  // that subscriber discovers the run's writers (it is up and in the run) but is sent nothing.
  const auto refused = Seen("fastdds_announcing");
  for (const char* topic : kTopics) {
    EXPECT_GT(seen["matched_writers"][topic].get<int>(), 0) << topic;
    EXPECT_GT(refused["matched_writers"][topic].get<int>(), 0) << topic << "\n" << refused.dump(1);
    EXPECT_EQ(refused["samples"][topic], 0) << topic;
  }
  EXPECT_EQ(refused["never_read"].size(), std::size(kTopics));
}

}  // namespace
}  // namespace uavmec
