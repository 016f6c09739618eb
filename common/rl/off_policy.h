// What DDPG and MADDPG share (docs/model.md section 9): the deterministic actor's heads and their
// gradients, and one agent's actor and Q critic with their target networks and optimisers.
//
// Reading map of one gradient step (Ddpg::Train, Maddpg::Train):
//   targets   a' = mu'(o') from the target actor(s); y = scale r + gamma (1 - done) Q'(o', a')
//   critic    one Adam step on the MSE of Q(o, a) to y
//   actor     the deterministic policy gradient: one Adam step on -mean Q(o, mu(o)), dQ/da taken
//             from the critic's input gradient and carried through tanh and the softmax, plus
//             (MADDPG) l2 mean(u^2) of the pre-activations u (pre-tanh flight, allocation logits)
//   Polyak    theta' <- tau theta + (1 - tau) theta' for the actor and the critic
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "base/rng.h"
#include "config.pb.h"
#include "nn/mlp.h"
#include "nn/optimizer.h"
#include "rl/actor.h"
#include "rl/algorithm.h"
#include "rl/checkpoint_state.h"

namespace uavmec::rl {

// p = softmax of every column of z.
void SoftmaxColumns(const Eigen::MatrixXf& z, Eigen::MatrixXf* p);
// dL/dz of p = softmax(z) given dL/dp: dz_c = p_c (dp_c - sum_k p_k dp_k), column by column.
void SoftmaxBackward(const Eigen::MatrixXf& p, const Eigen::MatrixXf& dp, Eigen::MatrixXf* dz);
// dL/dx of y = tanh(x) given y and dL/dy: dy (1 - y^2).
void TanhBackward(const Eigen::MatrixXf& y, const Eigen::MatrixXf& dy, Eigen::MatrixXf* dx);

// Polyak averaging: target <- tau online + (1 - tau) target, parameter by parameter.
void PolyakUpdate(const nn::Mlp<float>& online, double tau, nn::Mlp<float>* target);

// The figures of one agent's off-policy round (OffPolicyMetricNames' columns): sums over the
// round's gradient steps, averaged here.
UpdateStats OffPolicyStats(double critic_loss, double actor_q, double grad_actor,
                           double grad_critic, int steps, std::int64_t replay_size,
                           std::int64_t transitions);

// One agent's deterministic actor (tanh flight, softmax allocation; its observation normaliser
// is the actor's) and Q critic of `critic_input` inputs, both with targets.
class DeterministicLearner {
 public:
  DeterministicLearner(const config::RunConfig& config, int obs_dim, int alloc_dim,
                       int critic_input, std::uint64_t seed);

  Actor& actor() { return actor_; }
  const Actor& actor() const { return actor_; }
  Rng& rng() { return rng_; }
  int action_dim() const { return kFlightDim + alloc_dim_; }

  // The target actor's actions (action_dim x B) on normalised observations.
  void ActTarget(const Eigen::MatrixXf& obs_n, Eigen::MatrixXf* action);
  // Q'(x) of the target critic.
  const Eigen::RowVectorXf& TargetQ(const Eigen::MatrixXf& x);
  // One critic step towards y; returns the MSE, adds the gradient norm to *grad_norm.
  double CriticStep(const Eigen::MatrixXf& x, const Eigen::RowVectorXf& y, double* grad_norm);
  // One actor step: writes mu(obs_n) into rows [action_row, action_row + action_dim) of x (the
  // rest of x as given), ascends mean Q(x); returns that mean Q, adds the gradient norm.
  double ActorStep(const Eigen::MatrixXf& obs_n, Eigen::MatrixXf* x, int action_row,
                   double* grad_norm);
  // ActorStep's gradient alone: sets the actor networks' grads() to d(-mean Q(x))/dtheta (plus
  // the pre-activation penalty's), with mu(obs_n) written into x as above; returns mean Q. For
  // tests and ActorStep.
  double ActorGradient(const Eigen::MatrixXf& obs_n, Eigen::MatrixXf* x, int action_row);
  nn::Mlp<float>& critic() { return critic_; }
  void Polyak(double tau);
  // Weight of the actor's pre-activation penalty (Lowe et al.'s MADDPG; 0, DDPG's, leaves the
  // actor loss -mean Q): keeps the softmax and tanh heads out of saturation, where the policy
  // gradient vanishes.
  void set_preactivation_l2(double l2) { preactivation_l2_ = l2; }

  // Checkpoint order: flight (actor), alloc, critic, then their targets (no optimiser).
  std::vector<NetworkState> Networks();
  // Networks, observation normaliser and RNG into / out of one checkpoint agent.
  void Save(checkpoint::Agent* out);
  void Restore(const checkpoint::Agent& in, const std::string& who);
  // network.anneal_learning_rate: ddpg.actor_learning_rate and ddpg.critic_learning_rate on the
  // schedule every annealing learner follows (AnnealedLearningRate); a no-op when it is off.
  void ScheduleLearningRates(const config::RunConfig& config, const TrainingProgress& progress);

 private:
  config::RunConfig config_;
  int alloc_dim_;
  Actor actor_;
  nn::Mlp<float> target_flight_, target_alloc_, critic_, target_critic_;
  nn::Adam<float> flight_adam_, alloc_adam_, critic_adam_;
  Rng rng_;
  double preactivation_l2_ = 0;
  Eigen::MatrixXf pre_flight_, flight_, alloc_, dflight_, dalloc_, dpre_flight_, dz_, dx_, logits_;
  Eigen::RowVectorXf q_, dq_;
};

}  // namespace uavmec::rl
