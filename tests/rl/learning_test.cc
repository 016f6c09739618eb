// Learning, measured on a small budget (the note has the full 4,000 and 20,000-episode runs): on
// the paper scenario with E = 16, PPO, DPPOIL and MAPPO evaluated deterministically on the same
// task seeds must serve at least 1.5x Random's offloads and come within reach of the Expert's
// return.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "config/config.h"
#include "eval/evaluator.h"
#include "eval/report.h"
#include "learner/inprocess.h"
#include "rl/checkpoint_io.h"
#include "rl/rollout.h"

namespace uavmec {
namespace {

constexpr std::int64_t kEpisodes = 2000;
constexpr std::int64_t kEvalEpisodes = 20;

double Total(const eval::EvalResult& r, const char* metric) {
  std::vector<double> v;
  for (const auto& ep : r.episodes) {
    sim::EpisodeStats s;
    for (const auto& u : ep) s += u;
    v.push_back(eval::MetricValue(s, metric));
  }
  return eval::Summarize(v).mean;
}

eval::EvalResult EvaluateCheckpoint(const std::string& path) {
  const checkpoint::Checkpoint ckpt = rl::ReadCheckpointFile(path);
  auto core = std::make_shared<rl::LearnerCore>(rl::WithAlgorithm(ckpt.config(), ckpt.algo()), 1);
  core->Restore(ckpt);
  eval::EvalOptions o;
  o.episodes = kEvalEpisodes;
  return eval::Evaluate(
      ckpt.config(),
      [core](const sim::SubAreaBatch& sub) -> std::unique_ptr<sim::Policy> {
        return std::make_unique<rl::LearnedPolicy>(core->NewActor(sub.uav()));
      },
      o);
}

class Learning : public ::testing::TestWithParam<std::string> {};

TEST_P(Learning, BeatsRandomAndApproachesTheExpert) {
  const config::RunConfig cfg =
      config::LoadConfigFile(std::string(UAVMEC_SOURCE_DIR) + "/deploy/configs/paper.pbtxt");
  const sim::SimParams p = config::ToSimParams(cfg);
  eval::EvalOptions o;
  o.episodes = kEvalEpisodes;
  const auto random = eval::Evaluate(cfg, eval::HeuristicPolicyFactory("random", p), o);
  const auto expert = eval::Evaluate(cfg, eval::HeuristicPolicyFactory("expert", p), o);

  learner::LearnerOptions run;
  run.config = rl::WithAlgorithm(cfg, GetParam());
  run.config.mutable_run()->set_episodes(kEpisodes);
  run.out_dir =
      ::testing::TempDir() + "/uavmec_learning_" + GetParam() + "_" + std::to_string(getpid());
  run.quiet = true;
  ASSERT_EQ(learner::RunInProcess(run), 0);
  const auto learned = EvaluateCheckpoint(run.out_dir + "/latest.ckpt");
  std::filesystem::remove_all(run.out_dir);

  const double offloads = Total(learned, "offloads"), ret = Total(learned, "extrinsic_return");
  std::printf(
      "%s after %lld episodes: offloads %.1f (random %.1f, expert %.1f), return %.1f "
      "(random %.1f, expert %.1f)\n",
      GetParam().c_str(), static_cast<long long>(kEpisodes), offloads, Total(random, "offloads"),
      Total(expert, "offloads"), ret, Total(random, "extrinsic_return"),
      Total(expert, "extrinsic_return"));
  EXPECT_GE(offloads, 1.5 * Total(random, "offloads"));
  EXPECT_GE(ret, 0.97 * Total(expert, "extrinsic_return"));
}

INSTANTIATE_TEST_SUITE_P(PpoFamily, Learning, ::testing::Values("ppo", "dppoil", "mappo"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace uavmec
