#include "nn/normalizer.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "base/rng.h"

namespace uavmec::nn {
namespace {

Eigen::MatrixXd RandomData(Eigen::Index rows, Eigen::Index cols, std::uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j) {
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = 3.0 * i - 1.0 + (i + 1) * rng.Normal();
  }
  return m;
}

void ExpectMatchesBatch(const RunningMeanStd& rms, const Eigen::MatrixXd& data) {
  const Eigen::VectorXd mean = data.rowwise().mean();
  const Eigen::VectorXd var = (data.colwise() - mean).rowwise().squaredNorm() / data.cols();
  EXPECT_DOUBLE_EQ(rms.count(), double(data.cols()));
  for (int d = 0; d < rms.dim(); ++d) {
    EXPECT_NEAR(rms.mean()(d), mean(d), 1e-12 * (1 + std::abs(mean(d))));
    EXPECT_NEAR(rms.Variance(d), var(d), 1e-10 * var(d));
  }
}

TEST(RunningMeanStdTest, StartsAsIdentity) {
  RunningMeanStd rms(2);
  EXPECT_EQ(rms.count(), 0.0);
  EXPECT_EQ(rms.Variance(0), 1.0);
  Eigen::MatrixXf x(2, 1), y;
  x << 0.5f, -3.0f;
  rms.Normalize(x, &y);
  EXPECT_NEAR(y(0), 0.5f, 1e-6f);
  EXPECT_NEAR(y(1), -3.0f, 1e-6f);
}

TEST(RunningMeanStdTest, ChunkedUpdatesEqualBatchStatistics) {
  const Eigen::MatrixXd data = RandomData(4, 1000, 31);
  RunningMeanStd rms(4);
  // Uneven chunks, including a single column.
  rms.Update(data.leftCols(1));
  rms.Update(data.middleCols(1, 300));
  rms.Update(data.middleCols(301, 699));
  ExpectMatchesBatch(rms, data);
}

TEST(RunningMeanStdTest, MergeEqualsBatchStatistics) {
  const Eigen::MatrixXd data = RandomData(3, 700, 32);
  RunningMeanStd a(3), b(3), empty(3);
  a.Update(data.leftCols(200));
  b.Update(data.rightCols(500));
  a.Merge(b);
  a.Merge(empty);  // merging nothing changes nothing
  ExpectMatchesBatch(a, data);
  // ...not even into an empty one: it stays the identity (count 0, mean 0, variance 1), not 0 / 0.
  RunningMeanStd fresh(3);
  fresh.Merge(empty);
  EXPECT_EQ(fresh.count(), 0.0);
  for (int d = 0; d < 3; ++d) {
    EXPECT_EQ(fresh.mean()(d), 0.0);
    EXPECT_EQ(fresh.Variance(d), 1.0);
  }
}

TEST(RunningMeanStdTest, FloatUpdateUsesDoubleAccumulators) {
  // A large offset with a small spread: float accumulation would lose the variance.
  Eigen::MatrixXf x(1, 10000);
  for (int i = 0; i < x.cols(); ++i) x(0, i) = 1000.0f + ((i % 2) ? 0.01f : -0.01f);
  RunningMeanStd rms(1);
  for (int c = 0; c < 100; ++c) rms.Update(x.middleCols(100 * c, 100));
  const Eigen::MatrixXd xd = x.cast<double>();
  ExpectMatchesBatch(rms, xd);
}

TEST(RunningMeanStdTest, NormalizesAndClips) {
  Eigen::MatrixXd data(1, 4);
  data << 1.0, 3.0, 1.0, 3.0;  // mean 2, variance 1
  RunningMeanStd rms(1);
  rms.Update(data);
  Eigen::MatrixXd x(1, 4), y;
  x << 2.0, 3.0, 100.0, -100.0;
  rms.Normalize(x, &y);
  const double s = 1.0 / std::sqrt(1.0 + 1e-8);
  EXPECT_NEAR(y(0), 0.0, 1e-15);
  EXPECT_NEAR(y(1), s, 1e-15);
  EXPECT_EQ(y(2), 10.0);
  EXPECT_EQ(y(3), -10.0);
}

TEST(RunningMeanStdTest, StateRoundTrip) {
  const Eigen::MatrixXd data = RandomData(3, 50, 33);
  RunningMeanStd a(3);
  a.Update(data);
  RunningMeanStd b(3);
  const std::vector<double> mean(a.mean().data(), a.mean().data() + 3);
  const std::vector<double> m2(a.m2().data(), a.m2().data() + 3);
  b.SetState(a.count(), {mean.data(), 3}, {m2.data(), 3});
  Eigen::MatrixXf ya, yb;
  a.Normalize(data.cast<float>(), &ya);
  b.Normalize(data.cast<float>(), &yb);
  EXPECT_EQ(ya, yb);
  EXPECT_GT(ya.cwiseAbs().maxCoeff(), 0.1f);
  EXPECT_THROW(b.SetState(1.0, {mean.data(), 2}, {m2.data(), 3}), std::invalid_argument);
}

TEST(ReturnScalerTest, MatchesReferenceImplementation) {
  const int envs = 3;
  const int steps = 40;
  const double gamma = 0.9;
  ReturnScaler scaler(envs, gamma);
  Rng rng(34);
  std::vector<double> returns(envs, 0.0);
  std::vector<double> history;  // every discounted return seen, for the reference variance
  for (int t = 0; t < steps; ++t) {
    std::vector<double> r(envs);
    std::vector<std::uint8_t> done(envs);
    for (int e = 0; e < envs; ++e) {
      r[e] = rng.Normal() + e;
      done[e] = (t % (10 + e)) == 9 + e;
    }
    scaler.Update({r.data(), r.size()}, {done.data(), done.size()});
    for (int e = 0; e < envs; ++e) {
      returns[e] = gamma * returns[e] + r[e];
      history.push_back(returns[e]);
      if (done[e]) returns[e] = 0.0;
    }
    for (int e = 0; e < envs; ++e) EXPECT_DOUBLE_EQ(scaler.returns()[e], returns[e]);
  }
  double mean = 0.0;
  for (double h : history) mean += h;
  mean /= history.size();
  double var = 0.0;
  for (double h : history) var += (h - mean) * (h - mean);
  var /= history.size();
  EXPECT_NEAR(scaler.Std(), std::sqrt(var + 1e-8), 1e-12);
  EXPECT_NEAR(scaler.Scale(1.5), 1.5 / std::sqrt(var + 1e-8), 1e-12);
  EXPECT_EQ(scaler.Scale(1e9), 10.0);
  EXPECT_EQ(scaler.Scale(-1e9), -10.0);
}

// Two tiny batches, dims 2: A = (1, -1), (2, 0), (3, 1) and B = (10, 4), (20, 4).
// A: mean (2, 0), m2 (2, 2); B: mean (15, 4), m2 (50, 0). Their concatenation:
// mean (36/5, 8/5) = (7.2, 1.6), m2 = (6.2^2 + 5.2^2 + 4.2^2 + 2.8^2 + 12.8^2,
// 2.6^2 + 1.6^2 + 0.6^2 + 2.4^2 + 2.4^2) = (254.8, 21.2), population variance (50.96, 4.24).
Eigen::MatrixXd BatchA() {
  Eigen::MatrixXd a(2, 3);
  a << 1, 2, 3, -1, 0, 1;
  return a;
}
Eigen::MatrixXd BatchB() {
  Eigen::MatrixXd b(2, 2);
  b << 10, 20, 4, 4;
  return b;
}

void ExpectConcatenationMoments(const RunningMeanStd& rms) {
  EXPECT_DOUBLE_EQ(rms.count(), 5.0);
  EXPECT_NEAR(rms.mean()(0), 7.2, 1e-14);
  EXPECT_NEAR(rms.mean()(1), 1.6, 1e-14);
  EXPECT_NEAR(rms.m2()(0), 254.8, 1e-12);
  EXPECT_NEAR(rms.m2()(1), 21.2, 1e-12);
  EXPECT_NEAR(rms.Variance(0), 50.96, 1e-12);
  EXPECT_NEAR(rms.Variance(1), 4.24, 1e-12);
}

TEST(RunningMeanStdTest, TinyBatchesMatchTheConcatenationByHand) {
  RunningMeanStd a(2), b(2), ab(2), ba(2);
  a.Update(BatchA());
  b.Update(BatchB());
  EXPECT_NEAR(a.mean()(0), 2.0, 1e-15);
  EXPECT_NEAR(a.m2()(1), 2.0, 1e-15);
  EXPECT_NEAR(b.mean()(0), 15.0, 1e-15);
  EXPECT_NEAR(b.m2()(0), 50.0, 1e-15);
  EXPECT_EQ(b.m2()(1), 0.0);
  // Two updates, and a merge in either order.
  ab.Update(BatchA());
  ab.Update(BatchB());
  ExpectConcatenationMoments(ab);
  ba = b;
  ba.Merge(a);
  ExpectConcatenationMoments(ba);
  a.Merge(b);
  ExpectConcatenationMoments(a);
  // Merging into an empty normaliser copies the other's moments.
  RunningMeanStd empty(2);
  empty.Merge(a);
  ExpectConcatenationMoments(empty);
}

TEST(RunningMeanStdTest, NormalizeDividesByTheStdOfTheMergedMoments) {
  RunningMeanStd rms(2);
  rms.Update(BatchA());
  rms.Update(BatchB());
  // One std above the mean in dim 0, two below in dim 1:
  // 1 / sqrt(1 + 1e-8 / 50.96) and -2 / sqrt(1 + 1e-8 / 4.24).
  Eigen::MatrixXd x(2, 1), y;
  x << 7.2 + std::sqrt(50.96), 1.6 - 2 * std::sqrt(4.24);
  rms.Normalize(x, &y);
  EXPECT_NEAR(y(0), 0.99999999990188383, 1e-14);
  EXPECT_NEAR(y(1), -1.9999999976415094, 1e-14);
  // A zero-variance dimension divides by sqrt(1e-8) = 1e-4 and clips at 10.
  RunningMeanStd flat(2);
  flat.Update(BatchB());
  Eigen::MatrixXd z(2, 2), w;
  z << 15, 15, 4 + 1e-4, 5;
  flat.Normalize(z, &w);
  EXPECT_NEAR(w(1, 0), 1.0, 1e-9);
  EXPECT_EQ(w(1, 1), 10.0);
  EXPECT_NEAR(w(0, 0), 0.0, 1e-15);
}

}  // namespace
}  // namespace uavmec::nn
