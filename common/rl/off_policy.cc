#include "rl/off_policy.h"

#include <algorithm>
#include <cmath>

#include "nn/init.h"
#include "rl/losses.h"
#include "rl/ppo_util.h"

namespace uavmec::rl {
namespace {

nn::AdamOptions AdamWithLr(const config::Network& n, double lr) {
  nn::AdamOptions o = AdamFrom(n);
  o.lr = lr;
  return o;
}

}  // namespace

void SoftmaxColumns(const Eigen::MatrixXf& z, Eigen::MatrixXf* p) {
  p->resize(z.rows(), z.cols());
  for (Eigen::Index i = 0; i < z.cols(); ++i) {
    const float top = z.col(i).maxCoeff();
    p->col(i) = (z.col(i).array() - top).exp().matrix();
    p->col(i) /= p->col(i).sum();
  }
}

void SoftmaxBackward(const Eigen::MatrixXf& p, const Eigen::MatrixXf& dp, Eigen::MatrixXf* dz) {
  dz->resize(p.rows(), p.cols());
  for (Eigen::Index i = 0; i < p.cols(); ++i) {
    const float inner = p.col(i).dot(dp.col(i));
    dz->col(i) = (p.col(i).array() * (dp.col(i).array() - inner)).matrix();
  }
}

void TanhBackward(const Eigen::MatrixXf& y, const Eigen::MatrixXf& dy, Eigen::MatrixXf* dx) {
  *dx = (dy.array() * (1.0f - y.array().square())).matrix();
}

void PolyakUpdate(const nn::Mlp<float>& online, double tau, nn::Mlp<float>* target) {
  const auto src = online.params();
  auto dst = target->params();
  const float t = static_cast<float>(tau);
  for (std::size_t i = 0; i < src.size(); ++i) dst[i] = t * src[i] + (1.0f - t) * dst[i];
}

DeterministicLearner::DeterministicLearner(const config::RunConfig& config, int obs_dim,
                                           int alloc_dim, int critic_input, std::uint64_t seed)
    : config_(config),
      alloc_dim_(alloc_dim),
      actor_(obs_dim, alloc_dim, config.network().hidden(), config.network().layers(),
             ActorKind::kDeterministic),
      target_flight_(actor_.flight().sizes()),
      target_alloc_(actor_.alloc().sizes()),
      critic_(LayerSizes(critic_input, config.ddpg().hidden(), config.network().layers(), 1)),
      target_critic_(critic_.sizes()),
      flight_adam_(actor_.flight().num_params(),
                   AdamWithLr(config.network(), config.ddpg().actor_learning_rate())),
      alloc_adam_(actor_.alloc().num_params(),
                  AdamWithLr(config.network(), config.ddpg().actor_learning_rate())),
      critic_adam_(critic_.num_params(),
                   AdamWithLr(config.network(), config.ddpg().critic_learning_rate())),
      rng_(seed) {
  actor_.Init(rng_, 0.0);
  critic_.InitOrthogonal(rng_, nn::kCriticHeadGain);
  // Targets start as copies (Lillicrap et al. 2016).
  PolyakUpdate(actor_.flight(), 1.0, &target_flight_);
  PolyakUpdate(actor_.alloc(), 1.0, &target_alloc_);
  PolyakUpdate(critic_, 1.0, &target_critic_);
}

void DeterministicLearner::ScheduleLearningRates(const config::RunConfig& config,
                                                 const TrainingProgress& progress) {
  if (!config.network().anneal_learning_rate()) return;
  const double actor_lr = AnnealedLearningRate(config.ddpg().actor_learning_rate(), progress);
  flight_adam_.set_lr(actor_lr);
  alloc_adam_.set_lr(actor_lr);
  critic_adam_.set_lr(AnnealedLearningRate(config.ddpg().critic_learning_rate(), progress));
}

void DeterministicLearner::ActTarget(const Eigen::MatrixXf& obs_n, Eigen::MatrixXf* action) {
  action->resize(action_dim(), obs_n.cols());
  action->topRows(kFlightDim) = target_flight_.Forward(obs_n).array().tanh().matrix();
  logits_ = target_alloc_.Forward(obs_n);
  SoftmaxColumns(logits_, &alloc_);
  action->bottomRows(alloc_dim_) = alloc_;
}

const Eigen::RowVectorXf& DeterministicLearner::TargetQ(const Eigen::MatrixXf& x) {
  q_ = target_critic_.Forward(x).row(0);
  return q_;
}

double DeterministicLearner::CriticStep(const Eigen::MatrixXf& x, const Eigen::RowVectorXf& y,
                                        double* grad_norm) {
  q_ = critic_.Forward(x).row(0);
  const double loss = ValueLoss<float>(q_, y, 1.0, &dq_);
  critic_.ZeroGrad();
  critic_.Backward(x, dq_);
  *grad_norm += nn::ClipGradNorm<float>({critic_.grads()}, config_.ddpg().max_grad_norm());
  critic_adam_.Step(critic_.params(), critic_.grads());
  return loss;
}

double DeterministicLearner::ActorGradient(const Eigen::MatrixXf& obs_n, Eigen::MatrixXf* x,
                                           int action_row) {
  const int b = static_cast<int>(obs_n.cols());
  pre_flight_ = actor_.flight().Forward(obs_n);
  flight_ = pre_flight_.array().tanh().matrix();
  logits_ = actor_.alloc().Forward(obs_n);
  SoftmaxColumns(logits_, &alloc_);
  x->middleRows(action_row, kFlightDim) = flight_;
  x->middleRows(action_row + kFlightDim, alloc_dim_) = alloc_;
  q_ = critic_.Forward(*x).row(0);
  const double mean_q = Mean(q_);
  // L = -mean Q: dL/dQ = -1/B per sample; dQ/da from the critic's input gradient.
  dq_.setConstant(b, -1.0f / static_cast<float>(b));
  // The critic is held fixed here: only dQ/da of this agent's action rows is needed.
  critic_.BackwardToInput(dq_, action_row, action_dim(), &dx_);
  dflight_ = dx_.topRows(kFlightDim);
  dalloc_ = dx_.bottomRows(alloc_dim_);
  TanhBackward(flight_, dflight_, &dpre_flight_);
  SoftmaxBackward(alloc_, dalloc_, &dz_);
  if (preactivation_l2_ > 0) {
    // + l2 mean(u^2) over the B x action_dim pre-activations u = (pre-tanh flight, logits).
    const float g =
        static_cast<float>(2.0 * preactivation_l2_ / (static_cast<double>(b) * action_dim()));
    dpre_flight_ += g * pre_flight_;
    dz_ += g * logits_;
  }
  actor_.flight().ZeroGrad();
  actor_.flight().Backward(obs_n, dpre_flight_);
  actor_.alloc().ZeroGrad();
  actor_.alloc().Backward(obs_n, dz_);
  return mean_q;
}

double DeterministicLearner::ActorStep(const Eigen::MatrixXf& obs_n, Eigen::MatrixXf* x,
                                       int action_row, double* grad_norm) {
  const double mean_q = ActorGradient(obs_n, x, action_row);
  nn::Mlp<float>& flight = actor_.flight();
  nn::Mlp<float>& alloc = actor_.alloc();
  *grad_norm +=
      nn::ClipGradNorm<float>({flight.grads(), alloc.grads()}, config_.ddpg().max_grad_norm());
  flight_adam_.Step(flight.params(), flight.grads());
  alloc_adam_.Step(alloc.params(), alloc.grads());
  return mean_q;
}

void DeterministicLearner::Polyak(double tau) {
  PolyakUpdate(actor_.flight(), tau, &target_flight_);
  PolyakUpdate(actor_.alloc(), tau, &target_alloc_);
  PolyakUpdate(critic_, tau, &target_critic_);
}

UpdateStats OffPolicyStats(double critic_loss, double actor_q, double grad_actor,
                           double grad_critic, int steps, std::int64_t replay_size,
                           std::int64_t transitions) {
  AverageOver({&critic_loss, &actor_q, &grad_actor, &grad_critic}, steps);
  UpdateStats out;
  out.Set("critic_loss", critic_loss);
  out.Set("actor_q", actor_q);
  out.Set("grad_norm_actor", grad_actor);
  out.Set("grad_norm_critic", grad_critic);
  out.Set("gradient_steps", steps);
  out.Set("replay_size", static_cast<double>(replay_size));
  out.samples = static_cast<int>(transitions);
  return out;
}

void DeterministicLearner::Save(checkpoint::Agent* out) {
  SaveNetworks(Networks(), out->mutable_networks());
  SaveStats(actor_.obs_norm(), out->mutable_obs_stats());
  SaveRng(rng_, out->mutable_rng_state());
}

void DeterministicLearner::Restore(const checkpoint::Agent& in, const std::string& who) {
  LoadNetworks(in.networks(), Networks(), who);
  LoadStats(in.obs_stats(), &actor_.obs_norm(), who + " observation normaliser");
  LoadRng(in.rng_state(), &rng_, who);
}

std::vector<NetworkState> DeterministicLearner::Networks() {
  return {{"flight", &actor_.flight(), &flight_adam_}, {"alloc", &actor_.alloc(), &alloc_adam_},
          {"critic", &critic_, &critic_adam_},         {"target_flight", &target_flight_, nullptr},
          {"target_alloc", &target_alloc_, nullptr},   {"target_critic", &target_critic_, nullptr}};
}

}  // namespace uavmec::rl
