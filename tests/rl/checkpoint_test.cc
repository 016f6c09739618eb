#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "rl/checkpoint_io.h"
#include "rl/checkpoint_state.h"
#include "rl_test_util.h"

namespace uavmec::rl {
namespace {

using testing::FillExpert;
using testing::Round;
using testing::SmallConfig;

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "/uavmec_ckpt_" + std::to_string(getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::remove(dir_.c_str());
    path_ = dir_ + ".ckpt";
  }
  void TearDown() override { std::remove(path_.c_str()); }
  std::string ReadBytes() {
    std::ifstream in(path_, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  void WriteBytes(const std::string& s) {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out << s;
  }
  std::string ErrorOf() {
    try {
      ReadCheckpointFile(path_);
    } catch (const CheckpointError& e) {
      return e.what();
    }
    return "";
  }
  std::string dir_, path_;
};

TEST_F(CheckpointTest, RoundTripRestoresEverythingAndTrainingContinuesIdentically) {
  const config::RunConfig cfg = SmallConfig("gail { expert_buffer_episodes: 4 }");
  LearnerCore straight(WithAlgorithm(cfg, "dppoil")), stopped(WithAlgorithm(cfg, "dppoil"));
  FillExpert(straight);
  FillExpert(stopped);
  for (int k = 0; k < 3; ++k) {
    Round(straight, k);
    if (k < 2) Round(stopped, k);
  }
  WriteCheckpointFile(path_, stopped.ToCheckpoint());
  const checkpoint::Checkpoint loaded = ReadCheckpointFile(path_);
  EXPECT_EQ(loaded.SerializeAsString(), stopped.ToCheckpoint().SerializeAsString());
  EXPECT_EQ(loaded.version(), 2);
  EXPECT_EQ(loaded.counters().episodes(), 4);
  ASSERT_EQ(loaded.agents_size(), 4);
  EXPECT_GT(loaded.agents(0).networks(0).adam().step(), 0);

  LearnerCore resumed(WithAlgorithm(cfg, "dppoil"));
  resumed.Restore(loaded);
  // The expert buffer came back with the checkpoint: no expert generator is needed.
  EXPECT_TRUE(resumed.ExpertBufferFull());
  EXPECT_EQ(resumed.ToCheckpoint().SerializeAsString(), loaded.SerializeAsString());
  Round(resumed, 2);
  EXPECT_EQ(resumed.Weights(1).flight, straight.Weights(1).flight);
  EXPECT_EQ(resumed.Weights(3).alloc, straight.Weights(3).alloc);
  EXPECT_EQ(resumed.version(0), 3);
}

TEST_F(CheckpointTest, MappoResumesExactly) {
  const config::RunConfig cfg = WithAlgorithm(SmallConfig(), "mappo");
  LearnerCore straight(cfg), stopped(cfg);
  for (int k = 0; k < 3; ++k) {
    Round(straight, k);
    if (k < 2) Round(stopped, k);
  }
  WriteCheckpointFile(path_, stopped.ToCheckpoint());
  const checkpoint::Checkpoint loaded = ReadCheckpointFile(path_);
  ASSERT_EQ(loaded.algorithm_state().networks_size(), 1);
  EXPECT_EQ(loaded.algorithm_state().networks(0).name(), "central_critic");
  EXPECT_GT(loaded.algorithm_state().networks(0).adam().step(), 0);
  ASSERT_EQ(loaded.agents(0).networks_size(), 2);  // flight and alloc: no critic of its own
  LearnerCore resumed(cfg);
  resumed.Restore(loaded);
  EXPECT_EQ(resumed.ToCheckpoint().SerializeAsString(), loaded.SerializeAsString());
  Round(resumed, 2);
  EXPECT_EQ(resumed.Weights(2).flight, straight.Weights(2).flight);
  EXPECT_EQ(WeightsHash(resumed.ToCheckpoint()), WeightsHash(straight.ToCheckpoint()));
  // A PPO checkpoint is not MAPPO's.
  LearnerCore ppo(WithAlgorithm(SmallConfig(), "ppo"));
  EXPECT_THROW(resumed.Restore(ppo.ToCheckpoint()), std::invalid_argument);
}

// DDPG and MADDPG resume bit for bit with their replay buffers (the default), and a checkpoint
// without them (ddpg.checkpoint_replay false) still restores networks and statistics.
TEST_F(CheckpointTest, OffPolicyLearnersResumeExactly) {
  for (const char* algo : {"ddpg", "maddpg"}) {
    SCOPED_TRACE(algo);
    const config::RunConfig cfg = WithAlgorithm(
        SmallConfig(
            "exploration { warmup_transitions: 24 } ddpg { minibatch: 16 maddpg_minibatch: 16 }"),
        algo);
    LearnerCore straight(cfg), stopped(cfg);
    for (int k = 0; k < 4; ++k) {
      Round(straight, k);
      if (k < 3) Round(stopped, k);
    }
    WriteCheckpointFile(path_, stopped.ToCheckpoint());
    const checkpoint::Checkpoint loaded = ReadCheckpointFile(path_);
    ASSERT_EQ(loaded.agents(0).networks_size(), 6);  // actor, critic and their targets
    EXPECT_EQ(loaded.algorithm_state().replays_size(), std::string(algo) == "ddpg" ? 4 : 1);
    LearnerCore resumed(cfg);
    resumed.Restore(loaded);
    EXPECT_EQ(resumed.ToCheckpoint().SerializeAsString(), loaded.SerializeAsString());
    const auto stats = Round(resumed, 3);
    ASSERT_FALSE(stats.empty());
    EXPECT_GT(stats[0].Get("gradient_steps"), 0.0);
    EXPECT_EQ(WeightsHash(resumed.ToCheckpoint()), WeightsHash(straight.ToCheckpoint()));

    config::RunConfig lean = cfg;
    lean.mutable_ddpg()->set_checkpoint_replay(false);
    LearnerCore without(lean);
    for (int k = 0; k < 3; ++k) Round(without, k);
    const checkpoint::Checkpoint small = without.ToCheckpoint();
    EXPECT_EQ(small.algorithm_state().replays_size(), 0);
    EXPECT_LT(small.ByteSizeLong(), loaded.ByteSizeLong());
    LearnerCore refill(lean);
    refill.Restore(small);
    EXPECT_EQ(refill.Weights(1).flight, without.Weights(1).flight);
  }
}

TEST_F(CheckpointTest, TruncatedCorruptedAndForeignFilesFailClearly) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "ppo"));
  Round(core, 0);
  WriteCheckpointFile(path_, core.ToCheckpoint());
  const std::string good = ReadBytes();
  ASSERT_GT(good.size(), 1000u);

  WriteBytes(good.substr(0, good.size() / 2));
  EXPECT_NE(ErrorOf().find("truncated"), std::string::npos) << ErrorOf();
  WriteBytes(good.substr(0, 10));
  EXPECT_NE(ErrorOf().find("truncated"), std::string::npos) << ErrorOf();
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x5a;
  WriteBytes(flipped);
  EXPECT_NE(ErrorOf().find("CRC"), std::string::npos) << ErrorOf();
  WriteBytes("scenario { num_uavs: 4 }\n" + good);
  EXPECT_NE(ErrorOf().find("not a uavmec checkpoint"), std::string::npos) << ErrorOf();
  WriteBytes(good + "x");
  EXPECT_NE(ErrorOf().find("trailing"), std::string::npos) << ErrorOf();
  std::remove(path_.c_str());
  EXPECT_NE(ErrorOf().find("cannot open"), std::string::npos) << ErrorOf();
}

TEST_F(CheckpointTest, MismatchedCheckpointsAreRefusedByName) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "ppo"));
  Round(core, 0);
  const checkpoint::Checkpoint ckpt = core.ToCheckpoint();
  LearnerCore other_algo(WithAlgorithm(SmallConfig(), "dppoil"));
  EXPECT_THROW(other_algo.Restore(ckpt), std::invalid_argument);
  LearnerCore wider(WithAlgorithm(SmallConfig("network { hidden: 32 }"), "ppo"));
  try {
    wider.Restore(ckpt);
    FAIL() << "restored a checkpoint of other layer sizes";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("agent 0 flight layer sizes"), std::string::npos)
        << e.what();
  }
  checkpoint::Checkpoint short_params = ckpt;
  short_params.mutable_agents(2)->mutable_networks(1)->mutable_params()->RemoveLast();
  LearnerCore same(WithAlgorithm(SmallConfig(), "ppo"));
  try {
    same.Restore(short_params);
    FAIL() << "restored a network with a missing parameter";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("agent 2 alloc has"), std::string::npos) << e.what();
  }
}

// The weights hash is FNV-1a 64 over the float bits of every network's parameters, the agents'
// and then the algorithm's own (MAPPO's central critic): 1.0f (0x3f800000) then 2.0f
// (0x40000000) from the offset basis give 0xc4bd2b91554cf799, then 0x9a68a08731c8b8fb.
TEST(WeightsHash, CoversTheAgentsAndTheAlgorithmsNetworksByHand) {
  checkpoint::Checkpoint c;
  c.add_agents()->add_networks()->add_params(1.0f);
  EXPECT_EQ(WeightsHash(c), 0xc4bd2b91554cf799ULL);
  c.mutable_algorithm_state()->add_networks()->add_params(2.0f);
  EXPECT_EQ(WeightsHash(c), 0x9a68a08731c8b8fbULL);
}

// Each structural rule of a checkpoint, broken in turn on a valid PPO checkpoint, is refused
// with an error naming it, and the refused restore leaves the core as it was (everything is
// checked before anything is copied).
TEST(CheckpointRules, EachBrokenRuleIsRefusedByNameAndChangesNothing) {
  using C = checkpoint::Checkpoint;
  LearnerCore trained(WithAlgorithm(SmallConfig(), "ppo"));
  Round(trained, 0);
  const C valid = trained.ToCheckpoint();
  struct Case {
    const char* name;
    void (*breaks)(C*);
    const char* named;
  };
  const Case cases[] = {
      {"algorithm", [](C* c) { c->set_algo("ddpg"); }, "algorithm is 'ddpg'"},
      {"agent count", [](C* c) { c->mutable_agents()->RemoveLast(); }, "holds 3 agents"},
      {"agents at different versions in sync mode",
       [](C* c) { c->mutable_agents(1)->set_version(c->agents(0).version() + 1); },
       "different versions"},
      {"network count", [](C* c) { c->mutable_agents(0)->mutable_networks()->RemoveLast(); },
       "agent 0 has 2 networks, expected 3"},
      {"network name", [](C* c) { c->mutable_agents(1)->mutable_networks(0)->set_name("critic"); },
       "is 'critic', expected 'flight'"},
      {"optimiser moments",
       [](C* c) { c->mutable_agents(0)->mutable_networks(2)->mutable_adam()->add_m(0); },
       "optimiser state has"},
      {"observation normaliser width",
       [](C* c) { c->mutable_agents(3)->mutable_obs_stats()->add_mean(0); }, "dimensions"},
      {"RNG words", [](C* c) { c->mutable_agents(0)->add_rng_state(1); }, "RNG state has 5 words"},
  };
  for (const Case& k : cases) {
    C broken = valid;
    k.breaks(&broken);
    LearnerCore core(WithAlgorithm(SmallConfig(), "ppo"));
    Round(core, 0);
    Round(core, 1);  // a state of its own, unlike `valid`
    const std::string before = core.ToCheckpoint().SerializeAsString();
    try {
      core.Restore(broken);
      ADD_FAILURE() << k.name << ": accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(k.named), std::string::npos)
          << k.name << ": " << e.what();
    }
    EXPECT_TRUE(core.ToCheckpoint().SerializeAsString() == before)
        << k.name << ": changed the core";
  }
}

TEST_F(CheckpointTest, AFailedWriteLeavesThePreviousCheckpointIntact) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "ppo"));
  WriteCheckpointFile(path_, core.ToCheckpoint());
  const std::string before = ReadBytes();
  EXPECT_THROW(WriteCheckpointFile("/nonexistent/dir/latest.ckpt", core.ToCheckpoint()),
               CheckpointError);
  Round(core, 0);
  WriteCheckpointFile(path_, core.ToCheckpoint());  // replaces atomically
  EXPECT_NE(ReadBytes(), before);
  EXPECT_EQ(ReadCheckpointFile(path_).version(), 1);
}

// A writer killed mid-write leaves "<path>.tmp.<pid>"; only a dead process's temp file is stale.
TEST(CheckpointTemps, RemovesOnlyTheTempFilesOfProcessesThatAreGone) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("uavmec_ckpt_temps_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // A pid that certainly ran and exited: a child reaped before its file is looked at.
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) _exit(0);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  const std::string dead = std::to_string(child), alive = std::to_string(getpid());

  const std::vector<std::string> names = {
      "latest.ckpt",
      "latest.ckpt.tmp." + dead,           // stale: removed
      "latest.ckpt.tmp." + alive,          // a live writer's: kept
      "latest.ckpt.tmp.abc",               // not a pid
      "latest.ckpt.tmp." + dead + ".old",  // not a pid either
      "latest.ckpt.tmp.",                  // no pid
      "latest.ckpt.tmp.-" + dead,          // kill(-pid) would ask about a process group
      "other.ckpt.tmp." + dead,            // another checkpoint's
      "other.tmp.1",
  };
  for (const auto& n : names) std::ofstream(dir / n) << "x";

  const std::vector<std::string> removed =
      RemoveStaleCheckpointTemps((dir / "latest.ckpt").string());
  EXPECT_EQ(removed, std::vector<std::string>{(dir / ("latest.ckpt.tmp." + dead)).string()});
  for (const auto& n : names) {
    EXPECT_EQ(fs::exists(dir / n), n != "latest.ckpt.tmp." + dead) << n;
  }
  // Nothing stale is left: a second pass removes nothing.
  EXPECT_TRUE(RemoveStaleCheckpointTemps((dir / "latest.ckpt").string()).empty());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace uavmec::rl
