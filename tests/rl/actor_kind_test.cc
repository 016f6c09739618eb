// The actor each algorithm trains, pinned by name. The workers build the actor ActorKindOf names
// (RunInfo's actor_kind), so with a swapped kind they could play none of the learner's weights:
// the validator and Actor::SetWeights refuse weights of the other kind.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "rl/algorithm.h"
#include "rl/ddpg.h"
#include "rl/dppoil.h"
#include "rl/learner_core.h"
#include "rl/maddpg.h"
#include "rl/mappo.h"
#include "rl/ppo.h"
#include "rl_test_util.h"

namespace uavmec::rl {
namespace {

using testing::SmallConfig;

// docs/model.md sections 7 and 9: PPO's family samples a Gaussian flight and a Dirichlet
// allocation; DDPG's acts deterministically and explores with added noise.
const std::map<std::string, ActorKind>& Expected() {
  static const std::map<std::string, ActorKind> kExpected = {
      {"dppoil", ActorKind::kStochastic},    {"ppo", ActorKind::kStochastic},
      {"mappo", ActorKind::kStochastic},     {"ddpg", ActorKind::kDeterministic},
      {"maddpg", ActorKind::kDeterministic},
  };
  return kExpected;
}

TEST(ActorKind, EveryAlgorithmIsPinned) {
  std::vector<std::string> pinned;
  for (const auto& [name, kind] : Expected()) pinned.push_back(name);
  std::vector<std::string> known = AlgorithmNames();
  std::sort(known.begin(), known.end());
  EXPECT_EQ(known, pinned) << "an algorithm was added or renamed: pin its actor kind here";
}

TEST(ActorKind, EachClassDeclaresItsOwn) {
  EXPECT_EQ(Dppoil::kActorKind, ActorKind::kStochastic);
  EXPECT_EQ(Ppo::kActorKind, ActorKind::kStochastic);
  EXPECT_EQ(Mappo::kActorKind, ActorKind::kStochastic);
  EXPECT_EQ(Ddpg::kActorKind, ActorKind::kDeterministic);
  EXPECT_EQ(Maddpg::kActorKind, ActorKind::kDeterministic);
}

TEST(ActorKind, ActorKindOfIsTheClassKind) {
  for (const auto& [name, kind] : Expected()) {
    EXPECT_EQ(ActorKindOf(ParseAlgorithm(name)), kind) << name;
  }
  EXPECT_THROW(ActorKindOf(static_cast<config::Run::Algorithm>(config::Run::Algorithm_MAX + 1)),
               std::invalid_argument);
}

// What a built algorithm says it trains is what its weights carry, and what ActorKindOf tells the
// workers before any algorithm exists.
TEST(ActorKind, TheBuiltAlgorithmPublishesTheKindItDeclares) {
  for (const auto& [name, kind] : Expected()) {
    const config::RunConfig cfg = WithAlgorithm(SmallConfig(), name);
    const std::unique_ptr<Algorithm> algorithm = MakeAlgorithm(cfg, AgentLayout::FromConfig(cfg));
    EXPECT_EQ(algorithm->actor_kind(), kind) << name;
    EXPECT_EQ(algorithm->Weights(0, 0, 0).kind, kind) << name;
  }
}

}  // namespace
}  // namespace uavmec::rl
