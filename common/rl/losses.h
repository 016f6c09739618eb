// The losses of docs/model.md section 8 and their gradients w.r.t. what the networks output,
// written once, templated on the scalar so the gradient checks run them in double.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace uavmec::rl {

template <typename S>
using Row = Eigen::Matrix<S, 1, Eigen::Dynamic>;

// GAE (Schulman et al. 2016): delta_t = r_t + gamma V_{t+1} (1 - done_t) - V_t,
// A_t = delta_t + gamma lambda (1 - done_t) A_{t+1}, over one stream of n steps in time order.
// The stream must end with done = 1 (episodes here are complete: time is in the observation).
template <typename S>
void GaeAdvantages(const S* reward, const S* value, const unsigned char* done, int n, double gamma,
                   double lambda, S* advantage) {
  double next_value = 0, next_adv = 0;
  for (int t = n - 1; t >= 0; --t) {
    const double keep = done[t] ? 0.0 : 1.0;
    const double delta = reward[t] + gamma * next_value * keep - value[t];
    next_adv = delta + gamma * lambda * keep * next_adv;
    advantage[t] = static_cast<S>(next_adv);
    next_value = value[t];
  }
}

struct SurrogateStats {
  double loss = 0, approx_kl = 0, clip_fraction = 0;
};

// PPO's clipped surrogate (Schulman et al. 2017), as a loss to minimise:
//   L = -mean_i min(r_i A_i, clip(r_i, 1 - eps, 1 + eps) A_i),  r_i = exp(logp_i - logp_old_i).
// dlogp = dL/dlogp (the clipped branch has no gradient). approx_kl is the low-variance estimator
// mean((r - 1) - log r) (Schulman's "k3"), clip_fraction the share with |r - 1| > eps.
template <typename S>
SurrogateStats ClippedSurrogate(const Row<S>& logp, const Row<S>& logp_old, const Row<S>& adv,
                                double eps, Row<S>* dlogp) {
  const Eigen::Index n = logp.cols();
  dlogp->resize(n);
  SurrogateStats st;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double log_ratio = static_cast<double>(logp[i]) - logp_old[i];
    const double ratio = std::exp(log_ratio);
    const double a = adv[i];
    const double unclipped = ratio * a;
    const double clipped = std::clamp(ratio, 1.0 - eps, 1.0 + eps) * a;
    st.loss -= std::min(unclipped, clipped);
    (*dlogp)[i] = static_cast<S>(unclipped <= clipped ? -unclipped / n : 0.0);
    st.approx_kl += (ratio - 1.0) - log_ratio;
    st.clip_fraction += std::abs(ratio - 1.0) > eps ? 1.0 : 0.0;
  }
  st.loss /= n;
  st.approx_kl /= n;
  st.clip_fraction /= n;
  return st;
}

// MSE value loss L = coef * mean (V - R)^2; dvalue = dL/dV.
template <typename S>
double ValueLoss(const Row<S>& value, const Row<S>& target, double coef, Row<S>* dvalue) {
  const Eigen::Index n = value.cols();
  dvalue->resize(n);
  double loss = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double d = static_cast<double>(value[i]) - target[i];
    loss += d * d;
    (*dvalue)[i] = static_cast<S>(2.0 * coef * d / n);
  }
  return coef * loss / n;
}

inline double LogSigmoid(double x) {
  return x >= 0 ? -std::log1p(std::exp(-x)) : x - std::log1p(std::exp(x));
}

struct DiscriminatorStats {
  double loss = 0, accuracy = 0, expert_d = 0, agent_d = 0;
};

// GAIL's discriminator loss (Ho and Ermon 2016), D = sigmoid(logit) the probability of "expert":
// binary cross-entropy with expert pairs labelled 1 and agent pairs 0, over equal counts:
//   L = -(1/2n) [sum_e log D(x_e) + sum_a log(1 - D(x_a))].
template <typename S>
DiscriminatorStats DiscriminatorLoss(const Row<S>& expert_logit, const Row<S>& agent_logit,
                                     Row<S>* dexpert, Row<S>* dagent) {
  const Eigen::Index ne = expert_logit.cols(), na = agent_logit.cols();
  const double total = static_cast<double>(ne + na);
  dexpert->resize(ne);
  dagent->resize(na);
  DiscriminatorStats st;
  for (Eigen::Index i = 0; i < ne; ++i) {
    const double l = expert_logit[i], d = 1.0 / (1.0 + std::exp(-l));
    st.loss -= LogSigmoid(l);
    (*dexpert)[i] = static_cast<S>((d - 1.0) / total);
    st.accuracy += l > 0 ? 1.0 : 0.0;
    st.expert_d += d;
  }
  for (Eigen::Index i = 0; i < na; ++i) {
    const double l = agent_logit[i], d = 1.0 / (1.0 + std::exp(-l));
    st.loss -= LogSigmoid(-l);
    (*dagent)[i] = static_cast<S>(d / total);
    st.accuracy += l < 0 ? 1.0 : 0.0;
    st.agent_d += d;
  }
  st.loss /= total;
  st.accuracy /= total;
  st.expert_d /= std::max<double>(1, ne);
  st.agent_d /= std::max<double>(1, na);
  return st;
}

}  // namespace uavmec::rl
