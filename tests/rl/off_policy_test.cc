// DDPG / MADDPG pieces, pinned by values: the heads' gradients, the deterministic policy gradient
// against finite differences, Polyak averaging, the replay ring, the exploration schedule and the
// deterministic actor's actions.
#include "rl/off_policy.h"

#include <gtest/gtest.h>

#include <cmath>

#include "rl/algorithm.h"
#include "rl/replay.h"
#include "rl_test_util.h"

namespace uavmec::rl {
namespace {

using testing::SmallConfig;

TEST(OffPolicy, SoftmaxAndItsGradientByHand) {
  Eigen::MatrixXf z(2, 1), p, dp(2, 1), dz;
  z << 0.0f, std::log(2.0f);
  SoftmaxColumns(z, &p);
  EXPECT_NEAR(p(0, 0), 1.0 / 3.0, 1e-6);
  EXPECT_NEAR(p(1, 0), 2.0 / 3.0, 1e-6);
  // dL/dp = (1, 0): dz_c = p_c (dp_c - p . dp) = (1/3 (1 - 1/3), 2/3 (0 - 1/3)).
  dp << 1.0f, 0.0f;
  SoftmaxBackward(p, dp, &dz);
  EXPECT_NEAR(dz(0, 0), 2.0 / 9.0, 1e-6);
  EXPECT_NEAR(dz(1, 0), -2.0 / 9.0, 1e-6);
}

TEST(OffPolicy, TanhGradientByHand) {
  Eigen::MatrixXf y(1, 2), dy(1, 2), dx;
  y << 0.5f, -0.8f;
  dy << 2.0f, 1.0f;
  TanhBackward(y, dy, &dx);
  EXPECT_FLOAT_EQ(dx(0, 0), 2.0f * (1.0f - 0.25f));
  EXPECT_FLOAT_EQ(dx(0, 1), 1.0f * (1.0f - 0.64f));
}

TEST(OffPolicy, PolyakStepsTowardsTheOnlineNetwork) {
  nn::Mlp<float> online({2, 3, 1}), target({2, 3, 1});
  for (auto& p : online.params()) p = 1.0f;
  for (auto& p : target.params()) p = 0.0f;
  PolyakUpdate(online, 0.25, &target);
  for (float p : target.params()) EXPECT_FLOAT_EQ(p, 0.25f);
  PolyakUpdate(online, 0.25, &target);  // 0.25 + 0.75 x 0.25
  for (float p : target.params()) EXPECT_FLOAT_EQ(p, 0.4375f);
}

// The actor's gradient of -mean Q(o, mu(o)), through the critic's action input, tanh and the
// softmax, against central differences of that loss.
TEST(OffPolicy, DeterministicPolicyGradientMatchesFiniteDifferences) {
  const config::RunConfig cfg = SmallConfig("network { hidden: 8 } ddpg { hidden: 8 }");
  const int od = 5, alloc_dim = 3, ad = kFlightDim + alloc_dim;
  DeterministicLearner learner(cfg, od, alloc_dim, od + ad, 11);
  Rng rng(3);
  // Larger weights than the init's small heads, so tanh and the softmax are far from linear.
  for (auto* mlp : {&learner.actor().flight(), &learner.actor().alloc(), &learner.critic()}) {
    for (auto& p : mlp->params()) p = static_cast<float>(rng.Normal());
  }
  Eigen::MatrixXf obs = Eigen::MatrixXf::Random(od, 4);
  Eigen::MatrixXf x(od + ad, 4);
  x.topRows(od) = obs;
  learner.ActorGradient(obs, &x, od);
  auto loss = [&] {
    Eigen::MatrixXf xx(od + ad, 4);
    xx.topRows(od) = obs;
    Eigen::MatrixXf f = learner.actor().flight().Forward(obs).array().tanh().matrix(), p;
    SoftmaxColumns(learner.actor().alloc().Forward(obs), &p);
    xx.middleRows(od, kFlightDim) = f;
    xx.bottomRows(alloc_dim) = p;
    return -static_cast<double>(learner.critic().Forward(xx).row(0).cast<double>().mean());
  };
  for (nn::Mlp<float>* net : {&learner.actor().flight(), &learner.actor().alloc()}) {
    const std::vector<float> analytic(net->grads().begin(), net->grads().end());
    for (std::size_t k = 0; k < analytic.size(); k += 7) {
      float& w = net->params()[k];
      const float w0 = w, h = 1e-2f;
      w = w0 + h;
      const double up = loss();
      w = w0 - h;
      const double down = loss();
      w = w0;
      const double numeric = (up - down) / (2 * h);
      EXPECT_NEAR(analytic[k], numeric, 2e-3 + 2e-2 * std::abs(numeric)) << "param " << k;
    }
  }
}

// MADDPG's pre-activation penalty l2 mean(u^2) by hand: with a zero critic (dQ/da = 0) and
// actors whose only non-zero parameters are the head biases, u is the bias in every column, so
// d/d(bias_k) = 2 l2 B u_k / (B action_dim) = 2 l2 u_k / action_dim, and no weight moves.
TEST(OffPolicy, PreactivationPenaltyGradientByHand) {
  const config::RunConfig cfg = SmallConfig("network { hidden: 4 } ddpg { hidden: 4 }");
  const int od = 3, alloc_dim = 3, ad = kFlightDim + alloc_dim;  // action_dim 5
  DeterministicLearner learner(cfg, od, alloc_dim, od + ad, 5);
  nn::Mlp<float>& flight = learner.actor().flight();
  nn::Mlp<float>& alloc = learner.actor().alloc();
  for (auto* mlp : {&flight, &alloc, &learner.critic()}) {
    for (auto& p : mlp->params()) p = 0.0f;
  }
  flight.bias(flight.num_layers() - 1) << 1.0f, -2.0f;
  alloc.bias(alloc.num_layers() - 1) << 0.5f, 0.0f, 1.0f;
  const Eigen::MatrixXf obs = Eigen::MatrixXf::Random(od, 4);
  Eigen::MatrixXf x = Eigen::MatrixXf::Zero(od + ad, 4);
  learner.set_preactivation_l2(0.5);  // 2 x 0.5 / 5 = 0.2 per unit of u
  EXPECT_EQ(learner.ActorGradient(obs, &x, od), 0.0);
  const Eigen::VectorXf gf = flight.bias_grad(flight.num_layers() - 1);
  const Eigen::VectorXf ga = alloc.bias_grad(alloc.num_layers() - 1);
  EXPECT_FLOAT_EQ(gf(0), 0.2f);
  EXPECT_FLOAT_EQ(gf(1), -0.4f);
  EXPECT_FLOAT_EQ(ga(0), 0.1f);
  EXPECT_FLOAT_EQ(ga(1), 0.0f);
  EXPECT_FLOAT_EQ(ga(2), 0.2f);
  float weights = 0;
  for (auto* mlp : {&flight, &alloc}) {
    for (int l = 0; l < mlp->num_layers(); ++l) weights += mlp->weight_grad(l).squaredNorm();
  }
  EXPECT_EQ(weights, 0.0f);
  // DDPG's 0: no gradient at all.
  learner.set_preactivation_l2(0);
  learner.ActorGradient(obs, &x, od);
  EXPECT_EQ(flight.bias_grad(flight.num_layers() - 1).squaredNorm(), 0.0f);
  EXPECT_EQ(alloc.bias_grad(alloc.num_layers() - 1).squaredNorm(), 0.0f);
}

TEST(OffPolicy, ReplayRingWrapsAndKeepsEachSuccessor) {
  ReplayBuffer rb(1, 1, 1, 5);
  // Four whole episodes of 2 slots: transitions 0..7 with obs = id, done on odd ids.
  for (int i = 0; i < 8; ++i) {
    const float v = static_cast<float>(i);
    rb.Append(&v, &v, &v, i % 2 == 1);
  }
  EXPECT_EQ(rb.size(), 5);
  EXPECT_EQ(rb.added(), 8);
  // Slots 0..2 were overwritten by ids 5, 6, 7; 3 and 4 hold ids 3 and 4.
  const float expected[] = {5, 6, 7, 3, 4};
  for (int i = 0; i < 5; ++i) EXPECT_EQ(rb.obs(i)[0], expected[i]) << i;
  EXPECT_TRUE(rb.done(2));   // id 7, just before the write position, ends its episode
  EXPECT_FALSE(rb.done(4));  // id 4 starts an episode whose second slot (id 5) wrapped to 0
  EXPECT_EQ(rb.obs(rb.Next(4))[0], 5.0f);
  // Uniform sampling over the 5 stored transitions.
  Rng rng(9);
  std::vector<std::int64_t> idx;
  rb.Sample(rng, 5000, &idx);
  std::vector<int> counts(5, 0);
  for (auto i : idx) ++counts.at(i);
  for (int c : counts) EXPECT_NEAR(c, 1000, 150);
  // A checkpoint round trip, and refusals of another shape.
  checkpoint::ReplayState state;
  rb.Save(&state);
  ReplayBuffer back(1, 1, 1, 5);
  back.Load(state, "test");
  for (int i = 0; i < 5; ++i) EXPECT_EQ(back.obs(i)[0], expected[i]);
  const float v = 7;
  back.Append(&v, &v, &v, false);
  rb.Append(&v, &v, &v, false);
  EXPECT_EQ(back.obs(3)[0], 7.0f);  // the write position travelled too
  EXPECT_EQ(back.obs(3)[0], rb.obs(3)[0]);
  ReplayBuffer wider(2, 1, 1, 5), smaller(1, 1, 1, 4);
  EXPECT_THROW(wider.Load(state, "test"), std::invalid_argument);
  EXPECT_THROW(smaller.Load(state, "test"), std::invalid_argument);
}

// Every rule of a checkpointed replay state, broken one at a time on a valid state, is refused
// with an error naming it; the valid states (filling and full) load.
TEST(OffPolicy, ReplayCheckpointRefusesEachBrokenRuleByName) {
  auto filled = [](int transitions) {
    ReplayBuffer rb(1, 2, 1, 6);
    for (int i = 0; i < transitions; ++i) {
      const float v[2] = {static_cast<float>(i), 0.5f};
      rb.Append(v, v, v, i % 2 == 1);  // episodes of two slots
    }
    checkpoint::ReplayState state;
    rb.Save(&state);
    return state;
  };
  struct Case {
    const char* name;
    int transitions;  // 4: filling (size 4, next 4); 8: full (size 6, next 2)
    void (*breaks)(checkpoint::ReplayState*);
    const char* named;
  };
  const Case cases[] = {
      {"obs width", 4, [](checkpoint::ReplayState* s) { s->set_obs_width(2); }, "widths"},
      {"capacity", 4, [](checkpoint::ReplayState* s) { s->set_capacity(5); }, "capacity 5"},
      {"negative size", 4, [](checkpoint::ReplayState* s) { s->set_size(-1); }, "size -1"},
      {"size above capacity", 8, [](checkpoint::ReplayState* s) { s->set_size(7); }, "size 7"},
      {"next off the end while filling", 4, [](checkpoint::ReplayState* s) { s->set_next(3); },
       "next 3"},
      {"next at capacity when full", 8, [](checkpoint::ReplayState* s) { s->set_next(6); },
       "next 6"},
      {"negative next when full", 8, [](checkpoint::ReplayState* s) { s->set_next(-1); },
       "next -1"},
      {"added below size", 8, [](checkpoint::ReplayState* s) { s->set_added(5); }, "added 5"},
      {"obs count", 4, [](checkpoint::ReplayState* s) { s->add_obs(1); }, "obs holds 5"},
      {"action count", 4, [](checkpoint::ReplayState* s) { s->mutable_action()->RemoveLast(); },
       "action holds 7"},
      {"reward count", 4, [](checkpoint::ReplayState* s) { s->add_reward(1); }, "reward holds 5"},
      {"done count", 4, [](checkpoint::ReplayState* s) { s->mutable_done()->push_back(1); },
       "done holds 5"},
      {"done flag not 0 or 1", 4, [](checkpoint::ReplayState* s) { (*s->mutable_done())[0] = 2; },
       "done[0]"},
      {"newest not an episode end (filling)", 4,
       [](checkpoint::ReplayState* s) { (*s->mutable_done())[3] = 0; }, "newest transition"},
      {"newest not an episode end (full)", 8,
       [](checkpoint::ReplayState* s) { (*s->mutable_done())[1] = 0; }, "newest transition"},
  };
  for (int transitions : {4, 8}) {
    ReplayBuffer ok(1, 2, 1, 6);
    EXPECT_NO_THROW(ok.Load(filled(transitions), "DDPG UAV 0")) << transitions;
  }
  for (const Case& c : cases) {
    checkpoint::ReplayState state = filled(c.transitions);
    c.breaks(&state);
    ReplayBuffer rb(1, 2, 1, 6);
    try {
      rb.Load(state, "DDPG UAV 0");
      ADD_FAILURE() << c.name << ": accepted";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("DDPG UAV 0 replay buffer"), std::string::npos) << c.name << ": " << what;
      EXPECT_NE(what.find(c.named), std::string::npos) << c.name << ": " << what;
    }
  }
}

TEST(OffPolicy, ExplorationScheduleByHand) {
  // E = 16, T = 30, one group: 480 transitions a version.
  config::RunConfig cfg = SmallConfig(
      "scenario { slots: 30 } run { replicas: 16 } exploration { warmup_transitions: 10000 "
      "sigma_decay_episodes: 160 final_sigma_fraction: 0.5 flight_sigma: 0.2 "
      "alloc_logit_sigma: 0.4 }");
  EXPECT_TRUE(ExplorationAt(cfg, 20).uniform);    // 9,600 < 10,000
  EXPECT_FALSE(ExplorationAt(cfg, 21).uniform);   // 10,080
  const Exploration at5 = ExplorationAt(cfg, 5);  // 80 episodes: half way down to 0.5
  EXPECT_DOUBLE_EQ(at5.flight_sigma, 0.2 * 0.75);
  EXPECT_DOUBLE_EQ(at5.alloc_logit_sigma, 0.4 * 0.75);
  EXPECT_DOUBLE_EQ(ExplorationAt(cfg, 100).flight_sigma, 0.2 * 0.5);  // past the decay
  cfg.mutable_exploration()->set_sigma_decay_episodes(0);
  EXPECT_DOUBLE_EQ(ExplorationAt(cfg, 100).flight_sigma, 0.2);  // constant
}

// The warm-up plays the Random baseline's distribution: flight uniform on [-1, 1] (mean 0,
// variance 1/3), allocation Dirichlet(1) over k = 5 (mean 1/5, variance (k - 1) / (k^2 (k + 1)) =
// 4/150). Normalised uniforms instead of exponentials would give a variance of about 0.014.
TEST(OffPolicy, WarmUpActionsFollowTheRandomBaselinesDistribution) {
  const int od = 3, k = 5, n = 4000;
  Actor actor(od, k, 8, 2, ActorKind::kDeterministic);
  Rng init(2);
  actor.Init(init, 0.0);
  actor.set_exploration({0.0, 0.0, true});
  const Eigen::MatrixXf obs = Eigen::MatrixXf::Zero(od, n);
  Eigen::MatrixXf flight(2, n), alloc(k, n);
  Rng rng(11);
  actor.Act(obs.data(), n, &rng, flight.data(), alloc.data(), nullptr, nullptr);
  EXPECT_LE(flight.cwiseAbs().maxCoeff(), 1.0f);
  for (int d = 0; d < 2; ++d) {
    const Eigen::ArrayXd x = flight.row(d).transpose().cast<double>().array();
    EXPECT_NEAR(x.mean(), 0.0, 0.04);
    EXPECT_NEAR((x - x.mean()).square().mean(), 1.0 / 3.0, 0.02);
  }
  for (int c = 0; c < k; ++c) {
    const Eigen::ArrayXd x = alloc.row(c).transpose().cast<double>().array();
    EXPECT_NEAR(x.mean(), 0.2, 0.011);
    EXPECT_NEAR((x - x.mean()).square().mean(), 4.0 / 150.0, 0.006);
  }
}

TEST(OffPolicy, DeterministicActorActsNoiselessOrExploresReproducibly) {
  const int od = 4, k = 3;
  Actor actor(od, k, 8, 2, ActorKind::kDeterministic);
  Rng init(5);
  actor.Init(init, 0.0);
  for (auto& p : actor.flight().params()) p = static_cast<float>(init.Normal());
  const Eigen::MatrixXf obs = Eigen::MatrixXf::Random(od, 6);
  Eigen::MatrixXf flight(2, 6), alloc(k, 6), mean_flight(2, 6), mean_alloc(k, 6);
  actor.Act(obs.data(), 6, nullptr, mean_flight.data(), mean_alloc.data(), nullptr, nullptr);
  // Noiseless: tanh of the flight head, softmax of the allocation head.
  Eigen::MatrixXf n;
  actor.obs_norm().Normalize(obs, &n);
  const Eigen::MatrixXf want = actor.flight().Forward(n).array().tanh().matrix();
  EXPECT_TRUE(mean_flight.isApprox(want, 1e-5f));
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(mean_alloc.col(i).sum(), 1.0f, 1e-5f);
  actor.set_exploration({0.3, 0.3, false});
  Rng a(7), b(7);
  std::vector<float> la(6), lb(6);
  actor.Act(obs.data(), 6, &a, flight.data(), alloc.data(), la.data(), lb.data());
  EXPECT_FALSE(flight.isApprox(mean_flight));
  EXPECT_LE(flight.cwiseAbs().maxCoeff(), 1.0f);
  EXPECT_EQ(la, std::vector<float>(6, 0.0f));  // no behaviour log-prob
  Eigen::MatrixXf flight2(2, 6), alloc2(k, 6);
  actor.Act(obs.data(), 6, &b, flight2.data(), alloc2.data(), nullptr, nullptr);
  EXPECT_EQ(flight, flight2);  // the same stream gives the same noise
  EXPECT_EQ(alloc, alloc2);
  actor.set_exploration({0.0, 0.0, true});
  actor.Act(obs.data(), 6, &a, flight.data(), alloc.data(), nullptr, nullptr);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(alloc.col(i).sum(), 1.0f, 1e-5f);
    EXPECT_GT(alloc.col(i).minCoeff(), 0.0f);
  }
  // Weights travel with their kind; a stochastic actor refuses them.
  const ActorWeights w = actor.ExportWeights(0, 3);
  EXPECT_EQ(w.kind, ActorKind::kDeterministic);
  EXPECT_EQ(w.flight.size(), actor.flight().num_params());  // no log-std
  Actor stochastic(od, k, 8, 2);
  EXPECT_THROW(stochastic.ImportWeights(w), std::invalid_argument);
}

}  // namespace
}  // namespace uavmec::rl
