// The rollout worker's batch loop against a fake learner and no peers: no DDS, no processes.
// Each test scripts what the learners say (announcements, weights, status) as the worker's
// trajectories arrive, and checks what the worker plays, sends and reports.
#include <gtest/gtest.h>
#include <unistd.h>

#include <functional>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "config/config.h"
#include "process/process.h"
#include "rl/learner_core.h"
#include "rollout_worker/learner_link.h"
#include "rollout_worker/worker.h"

namespace uavmec::worker {
namespace {

constexpr std::uint64_t kA = 0xaa, kB = 0xbb;

// One UAV over a 1 x 1 grid: a world with no peers, so the lockstep never waits.
config::RunConfig OneUavConfig() {
  config::RunConfig c = config::ParseConfig(
      "scenario { num_uavs: 1 grid_rows: 1 grid_cols: 1 slots: 3 } network { hidden: 8 } "
      "run { algorithm: PPO replicas: 2 groups: 1 sync: true sync_lag: 0 }");
  config::ValidateConfig(c);
  return c;
}

// The weights a learner of `config` publishes at `version`.
rl::ActorWeights WeightsAt(const config::RunConfig& config, std::int64_t version) {
  rl::LearnerCore core(config, 1);
  rl::ActorWeights w = core.Weights(0);
  w.version = version;
  return w;
}

// No peers: nothing ever arrives.
class NoPeers : public StateLink {
 public:
  void Send(std::uint32_t, std::uint32_t, const std::vector<double>&) override {}
  void Receive(const std::function<void(const PeerState&)>&) override {}
  void WaitForData(std::int64_t) override {}
};

// The learners as the worker sees them. What they say next is scripted by the test: queue_* are
// handed over at the next Take, and on_send reacts to each trajectory the worker sends.
class FakeLearners : public LearnerLink {
 public:
  std::vector<std::pair<std::uint64_t, LearnerInfo>> queued_learners;
  std::vector<std::pair<std::uint64_t, rl::ActorWeights>> queued_weights;
  std::set<std::uint64_t> alive{kA};
  bool finished = false;
  std::int64_t waiting_batch = -1;
  bool missing = false;
  std::uint64_t followed = 0;
  std::vector<rl::Trajectory> sent;
  std::vector<WorkerReport> reports;
  std::function<void(FakeLearners&)> on_send = [](FakeLearners&) {};
  int weights_waits = 0;

  void TakeLearners(
      const std::function<void(std::uint64_t, const LearnerInfo&)>& on_learner) override {
    auto q = std::move(queued_learners);
    queued_learners.clear();
    for (auto& [incarnation, info] : q) on_learner(incarnation, info);
  }
  void TakeWeights(
      std::uint64_t,
      const std::function<void(std::uint64_t, rl::ActorWeights)>& on_weights) override {
    auto q = std::move(queued_weights);
    queued_weights.clear();
    for (auto& [incarnation, w] : q) on_weights(incarnation, std::move(w));
  }
  void WaitForWeights(std::int64_t) override {
    ++weights_waits;
    usleep(1000);
  }
  void Follow(std::uint64_t incarnation) override { followed = incarnation; }
  void PollStatus() override {}
  bool Finished() const override { return finished; }
  bool Alive(std::uint64_t incarnation) const override { return alive.count(incarnation) > 0; }
  double SilentFor() const override { return 0; }
  void Rearm() override {}
  std::int64_t WaitingBatch() const override { return waiting_batch; }
  bool MissesThisWorker() const override { return missing; }
  void WaitForLearnerReader() override {}
  bool TrySend(const rl::Trajectory& t) override {
    sent.push_back(t);
    on_send(*this);
    return true;
  }
  void PublishStatus(const WorkerReport& r) override { reports.push_back(r); }
};

WorkerSetup SetupFor(double stall_timeout_s) {
  WorkerSetup s;
  s.uav = 0;
  s.group = 0;
  s.learner_incarnation = kA;
  s.learner = LearnerInfo{"learner@a:1", -1};
  s.stall_timeout_s = stall_timeout_s;
  s.quiet = true;
  s.resend_after_s = 0.05;
  return s;
}

struct Outcome {
  int code = -1;
  std::string message;  // the ExitError's, if one ended the loop
};

// Runs a worker of `cfg` over `learners` and no peers to its end.
Outcome Play(const config::RunConfig& cfg, FakeLearners* learners, const WorkerSetup& setup) {
  NoPeers peers;
  Worker worker(setup, cfg, learners, &peers);
  Outcome o;
  try {
    o.code = worker.Run();
  } catch (const process::ExitError& e) {
    o.code = e.code();
    o.message = e.what();
  }
  return o;
}

// Learners whose learner A has published version 0, as RunInfo's transient-local weights are.
FakeLearners StartedAtVersionZero(const config::RunConfig& cfg) {
  FakeLearners l;
  l.queued_weights.emplace_back(kA, WeightsAt(cfg, 0));
  return l;
}

TEST(WorkerLoop, FirstWeightsThatNeverComeStallWithTheWaitNamed) {
  const auto cfg = OneUavConfig();
  FakeLearners learners;
  const Outcome out = Play(cfg, &learners, SetupFor(0.2));
  EXPECT_EQ(out.code, process::kExitStalled) << out.message;
  EXPECT_NE(out.message.find("for the first weights of learner 00000000000000aa"),
            std::string::npos)
      << out.message;
  EXPECT_TRUE(learners.sent.empty());
  ASSERT_FALSE(learners.reports.empty()) << "a waiting worker publishes its status";
  EXPECT_EQ(learners.reports.back().waiting_for, "the first weights of learner 00000000000000aa");
  EXPECT_EQ(learners.reports.back().incarnation, kA);
  EXPECT_EQ(learners.followed, kA);
}

TEST(WorkerLoop, TheNextVersionThatNeverComesStallsAfterTheFirstBatch) {
  const auto cfg = OneUavConfig();
  FakeLearners learners = StartedAtVersionZero(cfg);
  const Outcome out = Play(cfg, &learners, SetupFor(0.2));
  EXPECT_EQ(out.code, process::kExitStalled) << out.message;
  EXPECT_NE(out.message.find("for weights version 1 of learner 00000000000000aa"),
            std::string::npos)
      << out.message;
  ASSERT_EQ(learners.sent.size(), 1u);
  EXPECT_EQ(learners.sent[0].policy_version, 0);
  EXPECT_EQ(learners.sent[0].first_episode, 0);
  EXPECT_EQ(learners.sent[0].replicas, 2);
  EXPECT_EQ(learners.sent[0].slots, 3);
  EXPECT_GT(learners.weights_waits, 0);
}

// Sync mode, lag 0: batch b is played with version b. Versions 0, 1, 2 come one per trajectory;
// the learner says finished with the third.
TEST(WorkerLoop, PlaysBatchBWithVersionBUntilTheLearnerFinishes) {
  const auto cfg = OneUavConfig();
  FakeLearners learners = StartedAtVersionZero(cfg);
  learners.on_send = [&cfg](FakeLearners& l) {
    if (l.sent.size() == 3) {
      l.finished = true;
      return;
    }
    l.queued_weights.emplace_back(kA, WeightsAt(cfg, static_cast<std::int64_t>(l.sent.size())));
  };
  const Outcome out = Play(cfg, &learners, SetupFor(5));
  EXPECT_EQ(out.code, process::kExitOk) << out.message;
  ASSERT_EQ(learners.sent.size(), 3u);
  for (int b = 0; b < 3; ++b) {
    EXPECT_EQ(learners.sent[b].policy_version, b);
    EXPECT_EQ(learners.sent[b].fragment_seq, static_cast<std::uint64_t>(b));
    // (b x groups + group) x kMaxBatchesPerVersion (64) x replicas (2)
    EXPECT_EQ(learners.sent[b].first_episode, 128 * b);
  }
  EXPECT_EQ(learners.reports.back().batches, 3);
  EXPECT_EQ(learners.reports.back().version, 2);
}

// Learner A goes after batch 2; learner B, resumed from a checkpoint at version 1 (older than
// the worker's last batch), announces itself with its weights. The worker follows B and plays the
// batch B needs next (batch 1 with version 1), not the batch after its own last one.
TEST(WorkerLoop, ALearnerThatChangesIncarnationIsFollowedAtItsOwnVersion) {
  const auto cfg = OneUavConfig();
  FakeLearners learners = StartedAtVersionZero(cfg);
  learners.on_send = [&cfg](FakeLearners& l) {
    if (l.sent.size() < 3) {
      l.queued_weights.emplace_back(kA, WeightsAt(cfg, static_cast<std::int64_t>(l.sent.size())));
    } else if (l.sent.size() == 3) {
      l.alive = {kB};
      l.queued_learners.emplace_back(kB, LearnerInfo{"learner@b:2", 1});
      l.queued_weights.emplace_back(kB, WeightsAt(cfg, 1));
    } else {
      l.finished = true;
    }
  };
  const Outcome out = Play(cfg, &learners, SetupFor(5));
  EXPECT_EQ(out.code, process::kExitOk) << out.message;
  ASSERT_EQ(learners.sent.size(), 4u);
  EXPECT_EQ(learners.sent[2].policy_version, 2);
  EXPECT_EQ(learners.sent[3].policy_version, 1);
  EXPECT_EQ(learners.sent[3].first_episode, 1 * 128) << "batch 1 again, for the new learner";
  EXPECT_EQ(learners.sent[3].fragment_seq, 3u) << "the sender's sequence goes on";
  EXPECT_EQ(learners.followed, kB);
  EXPECT_EQ(learners.reports.back().incarnation, kB);
}

// A learner that is not alive yet cannot take over: while A is heard, B's weights wait aside and
// the worker goes on waiting for A's next version.
TEST(WorkerLoop, AnotherLearnerDoesNotTakeOverWhileTheFollowedOneIsAlive) {
  const auto cfg = OneUavConfig();
  FakeLearners learners;
  learners.alive = {kA, kB};
  learners.queued_weights.emplace_back(kA, WeightsAt(cfg, 0));
  learners.on_send = [&cfg](FakeLearners& l) {
    if (l.sent.size() == 1) {
      l.queued_learners.emplace_back(kB, LearnerInfo{"learner@b:2", 5});
      l.queued_weights.emplace_back(kB, WeightsAt(cfg, 5));
    }
  };
  const Outcome out = Play(cfg, &learners, SetupFor(0.2));
  EXPECT_EQ(out.code, process::kExitStalled) << out.message;
  EXPECT_NE(out.message.find("weights version 1 of learner 00000000000000aa"), std::string::npos)
      << out.message;
  EXPECT_EQ(learners.sent.size(), 1u);
  EXPECT_EQ(learners.followed, kA);
}

// The learner says it misses batch 0 of this worker: the held copy goes again, unchanged
// (same fragment, same data), once resend_after_s has passed; then version 1 comes.
TEST(WorkerLoop, ABatchTheLearnerMissesIsSentAgainUnchanged) {
  const auto cfg = OneUavConfig();
  FakeLearners learners = StartedAtVersionZero(cfg);
  learners.on_send = [&cfg](FakeLearners& l) {
    if (l.sent.size() == 1) {
      l.waiting_batch = 0;
      l.missing = true;
    } else if (l.sent.size() == 2) {
      l.waiting_batch = 1;
      l.missing = false;
      l.queued_weights.emplace_back(kA, WeightsAt(cfg, 1));
    } else {
      l.finished = true;
    }
  };
  const Outcome out = Play(cfg, &learners, SetupFor(5));
  EXPECT_EQ(out.code, process::kExitOk) << out.message;
  ASSERT_EQ(learners.sent.size(), 3u);
  EXPECT_EQ(learners.sent[1].fragment_seq, 0u);
  EXPECT_EQ(learners.sent[1].first_episode, learners.sent[0].first_episode);
  EXPECT_EQ(learners.sent[1].obs, learners.sent[0].obs);
  EXPECT_EQ(learners.sent[1].flight, learners.sent[0].flight);
  EXPECT_EQ(learners.sent[2].fragment_seq, 1u);
  EXPECT_EQ(learners.sent[2].policy_version, 1);
}

// Not missing (another sender is): nothing is sent again, however long the wait.
TEST(WorkerLoop, ABatchOfAnotherSenderIsNotSentAgain) {
  const auto cfg = OneUavConfig();
  FakeLearners learners = StartedAtVersionZero(cfg);
  learners.on_send = [](FakeLearners& l) { l.waiting_batch = 0; };
  const Outcome out = Play(cfg, &learners, SetupFor(0.3));
  EXPECT_EQ(out.code, process::kExitStalled) << out.message;
  EXPECT_EQ(learners.sent.size(), 1u);
}

// --max-batches ends the worker after that many batches even while the learner goes on.
TEST(WorkerLoop, MaxBatchesEndsTheWorker) {
  const auto cfg = OneUavConfig();
  FakeLearners learners = StartedAtVersionZero(cfg);
  learners.on_send = [&cfg](FakeLearners& l) {
    l.queued_weights.emplace_back(kA, WeightsAt(cfg, static_cast<std::int64_t>(l.sent.size())));
  };
  WorkerSetup setup = SetupFor(5);
  setup.max_batches = 2;
  const Outcome out = Play(cfg, &learners, setup);
  EXPECT_EQ(out.code, process::kExitOk) << out.message;
  EXPECT_EQ(learners.sent.size(), 2u);
}

}  // namespace
}  // namespace uavmec::worker
