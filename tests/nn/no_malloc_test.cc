// Steady-state hot paths must not touch the heap (docs/throughput.md). This binary compiles the nn
// sources with EIGEN_RUNTIME_NO_MALLOC and assertions on, so any Eigen allocation made while
// allocation is switched off aborts the test.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include "base/rng.h"
#include "nn/distributions.h"
#include "nn/mlp.h"
#include "nn/normalizer.h"
#include "nn/optimizer.h"

namespace uavmec::nn {
namespace {

// Switches Eigen's allocation guard off for the lifetime of the object.
class NoMalloc {
 public:
  NoMalloc() { Eigen::internal::set_is_malloc_allowed(false); }
  ~NoMalloc() { Eigen::internal::set_is_malloc_allowed(true); }
};

TEST(NoMallocTest, GuardIsActive) {
  // The guard itself must work, or the tests below prove nothing.
  EXPECT_DEATH(
      {
        NoMalloc guard;
        Eigen::MatrixXf m(10, 10);
        m.setZero();
      },
      "");
}

TEST(NoMallocTest, MlpForwardBackwardAndPenalty) {
  Rng rng(1);
  Mlp<float> policy({82, 64, 64, 2});
  policy.InitOrthogonal(rng, kPolicyHeadGain);
  Mlp<float> disc({89, 64, 64, 1});
  disc.InitOrthogonal(rng, 1.0);
  const Eigen::MatrixXf x = Eigen::MatrixXf::Random(82, 480);
  const Eigen::MatrixXf xd = Eigen::MatrixXf::Random(89, 120);
  const Eigen::MatrixXf dy = Eigen::MatrixXf::Random(2, 480);
  const Eigen::MatrixXf dyd = Eigen::MatrixXf::Random(1, 120);
  Eigen::MatrixXf dx(82, 120);
  Adam<float> adam(policy.num_params());
  policy.Reserve(480);  // first use sizes the buffers
  disc.Reserve(120);
  disc.Forward(xd);
  {
    NoMalloc guard;
    for (int mb = 0; mb < 4; ++mb) {  // minibatches as column blocks, then a smaller batch
      const auto block = x.middleCols(120 * mb, 120);
      policy.ZeroGrad();
      policy.Forward(block);
      policy.Backward(block, dy.middleCols(120 * mb, 120), &dx);
      ClipGradNorm<float>({policy.grads()}, kMaxGradNorm);
      adam.Step(policy.params(), policy.grads());
    }
    policy.Forward(x.leftCols(16));
    disc.ZeroGrad();
    disc.Forward(xd);
    disc.Backward(xd, dyd);
    disc.AccumulateGradientPenalty(xd, 10.0f);
  }
  EXPECT_TRUE(AsConstVector(policy.params()).allFinite());
}

TEST(NoMallocTest, DistributionsAndNormalizer) {
  Rng rng(2);
  const Eigen::MatrixXf mean = Eigen::MatrixXf::Random(2, 120);
  const Eigen::VectorXf log_std = Eigen::VectorXf::Constant(2, -0.5f);
  const Eigen::MatrixXf z = Eigen::MatrixXf::Random(5, 120);
  const Eigen::RowVectorXf w = Eigen::RowVectorXf::Constant(120, 0.1f);
  Eigen::MatrixXf a(2, 120), dmean(2, 120), x(5, 120), dz(5, 120), obs(82, 120), nobs(82, 120);
  Eigen::VectorXf dlog_std(2);
  Eigen::RowVectorXf logp(120), h(120);
  obs.setRandom();
  RunningMeanStd rms(82);
  DirichletTerms terms;  // grown once, as a PPO agent's first minibatch grows it
  x.setConstant(0.2f);
  Dirichlet<float>::LogProbEntropy(z, x, &logp, &h, &terms);
  {
    NoMalloc guard;
    DiagGaussian<float>::Sample(mean, log_std, rng, &a);
    DiagGaussian<float>::LogProb(mean, log_std, a, &logp);
    DiagGaussian<float>::LogProbGrad(mean, log_std, a, w, &dmean, &dlog_std);
    Dirichlet<float>::Sample(z, rng, &x);
    Dirichlet<float>::LogProbEntropy(z, x, &logp, &h);
    Dirichlet<float>::LogProbEntropyGrad(z, x, w, w, &dz);
    Dirichlet<float>::LogProbEntropy(z, x, &logp, &h, &terms);
    Dirichlet<float>::LogProbEntropyGrad(z, x, w, w, &dz, &terms);
    rms.Update(obs);
    rms.Normalize(obs, &nobs);
  }
  EXPECT_TRUE(dz.allFinite());
  EXPECT_TRUE(nobs.allFinite());
}

}  // namespace
}  // namespace uavmec::nn
