#include "rl/actor.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "nn/distributions.h"
#include "nn/init.h"

namespace uavmec::rl {
namespace {

// Writes the normalised point e / sum into col, every component at least 1e-6 (renormalised), so
// that a float allocation always lies strictly inside the simplex, as the Dirichlet's samples do.
template <typename Col>
void StoreSimplex(double* e, double sum, int k, Col col) {
  double total = 0;
  for (int c = 0; c < k; ++c) total += e[c] = std::max(e[c] / sum, 1e-6);
  for (int c = 0; c < k; ++c) col[c] = static_cast<float>(e[c] / total);
}

}  // namespace

std::vector<int> LayerSizes(int input, int hidden, int layers, int output) {
  std::vector<int> sizes{input};
  for (int l = 0; l < layers; ++l) sizes.push_back(hidden);
  sizes.push_back(output);
  return sizes;
}

Actor::Actor(int obs_dim, int alloc_dim, int hidden, int layers, ActorKind kind)
    : kind_(kind),
      flight_(LayerSizes(obs_dim, hidden, layers, kFlightDim)),
      alloc_(LayerSizes(obs_dim, hidden, layers, alloc_dim)),
      log_std_(Eigen::VectorXf::Zero(kFlightDim)),
      obs_norm_(obs_dim),
      simplex_(alloc_dim) {}

void Actor::Init(Rng& rng, double initial_log_std) {
  flight_.InitOrthogonal(rng, nn::kPolicyHeadGain);
  alloc_.InitOrthogonal(rng, nn::kPolicyHeadGain);
  log_std_.setConstant(static_cast<float>(initial_log_std));
}

void Actor::Act(const float* obs, int batch, Rng* rng, float* flight, float* alloc,
                float* logp_flight, float* logp_alloc) {
  const Eigen::Map<const Eigen::MatrixXf> raw(obs, obs_dim(), batch);
  obs_norm_.Normalize(raw, &obs_n_);
  Eigen::Map<Eigen::MatrixXf> flight_out(flight, kFlightDim, batch),
      alloc_out(alloc, alloc_dim(), batch);
  if (kind_ == ActorKind::kDeterministic) {
    ActDeterministic(batch, rng, &flight_out, &alloc_out);
    if (rng && logp_flight) Eigen::Map<Eigen::RowVectorXf>(logp_flight, batch).setZero();
    if (rng && logp_alloc) Eigen::Map<Eigen::RowVectorXf>(logp_alloc, batch).setZero();
    return;
  }
  const auto mean = flight_.Forward(obs_n_);
  if (rng) {
    nn::DiagGaussian<float>::Sample(mean, log_std_, *rng, &flight_sample_);
    flight_out = flight_sample_;
    nn::DiagGaussian<float>::LogProb(mean, log_std_, flight_sample_, &logp_);
    if (logp_flight) Eigen::Map<Eigen::RowVectorXf>(logp_flight, batch) = logp_;
  } else {
    flight_out = mean;
  }
  const auto z = alloc_.Forward(obs_n_);
  if (rng) {
    nn::Dirichlet<float>::Sample(z, *rng, &alloc_sample_);
    alloc_out = alloc_sample_;
    nn::Dirichlet<float>::LogProb(z, alloc_sample_, &logp_);
    if (logp_alloc) Eigen::Map<Eigen::RowVectorXf>(logp_alloc, batch) = logp_;
  } else {
    nn::Dirichlet<float>::Mean(z, &alloc_sample_);
    alloc_out = alloc_sample_;
  }
}

void Actor::ActDeterministic(int batch, Rng* rng, Eigen::Map<Eigen::MatrixXf>* flight_out,
                             Eigen::Map<Eigen::MatrixXf>* alloc_out) {
  const int k = alloc_dim();
  const bool explore = rng != nullptr;
  if (explore && exploration_.uniform) {
    // Warm-up: the Random baseline's actions, from the same stream.
    for (int i = 0; i < batch; ++i) {
      for (int d = 0; d < kFlightDim; ++d) {
        (*flight_out)(d, i) = static_cast<float>(rng->Uniform(-1.0, 1.0));
      }
      double sum = 0;
      for (int c = 0; c < k; ++c) sum += simplex_[c] = -std::log1p(-rng->Uniform());
      StoreSimplex(simplex_.data(), sum, k, alloc_out->col(i));
    }
    return;
  }
  const auto pre = flight_.Forward(obs_n_);
  for (int i = 0; i < batch; ++i) {
    for (int d = 0; d < kFlightDim; ++d) {
      double a = std::tanh(static_cast<double>(pre(d, i)));
      if (explore && exploration_.flight_sigma > 0) {
        a = std::clamp(a + exploration_.flight_sigma * rng->Normal(), -1.0, 1.0);
      }
      (*flight_out)(d, i) = static_cast<float>(a);
    }
  }
  const auto z = alloc_.Forward(obs_n_);
  double* e = simplex_.data();
  for (int i = 0; i < batch; ++i) {
    double top = -INFINITY;
    for (int c = 0; c < k; ++c) {
      e[c] = z(c, i);
      if (explore && exploration_.alloc_logit_sigma > 0) {
        e[c] += exploration_.alloc_logit_sigma * rng->Normal();
      }
      top = std::max(top, e[c]);
    }
    double sum = 0;
    for (int c = 0; c < k; ++c) sum += e[c] = std::exp(e[c] - top);
    StoreSimplex(e, sum, k, alloc_out->col(i));
  }
}

ActorWeights Actor::ExportWeights(int uav, std::int64_t version) const {
  ActorWeights w;
  w.kind = kind_;
  w.uav = uav;
  w.version = version;
  w.flight_sizes = flight_.sizes();
  w.alloc_sizes = alloc_.sizes();
  const auto fp = flight_.params();
  w.flight.assign(fp.begin(), fp.end());
  if (kind_ == ActorKind::kStochastic) {
    w.flight.insert(w.flight.end(), log_std_.data(), log_std_.data() + log_std_.size());
  }
  const auto ap = alloc_.params();
  w.alloc.assign(ap.begin(), ap.end());
  w.obs_mean.resize(obs_dim());
  w.obs_var.resize(obs_dim());
  for (int d = 0; d < obs_dim(); ++d) {
    w.obs_mean[d] = static_cast<float>(obs_norm_.mean()[d]);
    w.obs_var[d] = static_cast<float>(obs_norm_.Variance(d));
  }
  return w;
}

void Actor::ImportWeights(const ActorWeights& w) {
  if (w.kind != kind_) {
    throw std::invalid_argument(
        std::string("actor weights: a ") +
        (w.kind == ActorKind::kDeterministic ? "deterministic" : "stochastic") +
        " actor's, this actor is " +
        (kind_ == ActorKind::kDeterministic ? "deterministic" : "stochastic"));
  }
  const std::size_t log_std_size = kind_ == ActorKind::kStochastic ? kFlightDim : 0;
  if (w.flight_sizes != flight_.sizes() || w.alloc_sizes != alloc_.sizes()) {
    throw std::invalid_argument("actor weights: layer sizes differ from this actor's");
  }
  if (w.flight.size() != flight_.num_params() + log_std_size ||
      w.alloc.size() != alloc_.num_params() ||
      w.obs_mean.size() != static_cast<std::size_t>(obs_dim()) ||
      w.obs_var.size() != static_cast<std::size_t>(obs_dim())) {
    throw std::invalid_argument("actor weights: array lengths differ from the layer sizes");
  }
  std::copy(w.flight.begin(), w.flight.begin() + flight_.num_params(), flight_.params().begin());
  std::copy(w.flight.begin() + flight_.num_params(), w.flight.end(), log_std_.data());
  std::copy(w.alloc.begin(), w.alloc.end(), alloc_.params().begin());
  // Mean and variance as a count-1 state: only the normalisation they give matters to an actor.
  std::vector<double> mean(w.obs_mean.begin(), w.obs_mean.end()),
      m2(w.obs_var.begin(), w.obs_var.end());
  obs_norm_.SetState(1.0, {mean.data(), mean.size()}, {m2.data(), m2.size()});
}

}  // namespace uavmec::rl
