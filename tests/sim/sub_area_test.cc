#include "sim/sub_area.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/physics.h"
#include "sim_test_util.h"

namespace uavmec::sim {
namespace {

using testing::AllTo;
using testing::MakeLayout;
using testing::OneUav;

constexpr std::int64_t kEpisode0 = 0;
const float kHover[2] = {-1.0f, -1.0f};  // theta = 0, d = 0

class OneUavTest : public ::testing::Test {
 protected:
  void Build(const SimParams& p, const std::vector<Point>& sds) {
    params_ = p;
    layout_ = MakeLayout(p, sds);
    sub_ = std::make_unique<SubAreaBatch>(params_, layout_, 0, 1);
    sub_->Reset(7, &kEpisode0);
    obs_.resize(params_.ObsDim());
  }
  void StepSlot(const float* a1, const std::vector<float>& a2) {
    const double pos[2] = {sub_->position(0)[0], sub_->position(0)[1]};
    sub_->Observe(pos, obs_.data());
    sub_->Step(a1, a2.data());
    const double next[2] = {sub_->position(0)[0], sub_->position(0)[1]};
    sub_->FinishSlot(next, &reward_, terms_);
  }
  SimParams params_;
  Layout layout_;
  std::unique_ptr<SubAreaBatch> sub_;
  std::vector<float> obs_;
  float reward_ = 0, terms_[kNumRewardTerms] = {};
};

TEST_F(OneUavTest, ConnectsTheSNearestCoveredSdsInOrderOfDistance) {
  // Distances from the start (500, 500): 10, 50, 30, 119, 121, 100, 60.
  Build(OneUav(),
        {{510, 500}, {500, 550}, {470, 500}, {500, 381}, {621, 500}, {400, 500}, {500, 560}});
  const double pos[2] = {500, 500};
  sub_->Observe(pos, obs_.data());
  sub_->Step(kHover, AllTo(params_, 4).data());
  const SlotRecord& rec = sub_->record(0);
  ASSERT_EQ(rec.num_connected, 4);  // S = 4 of the 6 covered
  EXPECT_EQ(rec.connected[0].sd, 0);
  EXPECT_EQ(rec.connected[1].sd, 2);
  EXPECT_EQ(rec.connected[2].sd, 1);
  EXPECT_EQ(rec.connected[3].sd, 6);
  // Observation: nearest first; the first four flagged connected, the 121 m one not covered.
  const float diag = static_cast<float>(std::hypot(1000.0, 1000.0));
  EXPECT_FLOAT_EQ(obs_[3 + 0], 1.0f);  // cos towards (510, 500)
  EXPECT_FLOAT_EQ(obs_[3 + 1], 0.0f);
  EXPECT_FLOAT_EQ(obs_[3 + 2], 10.0f / diag);
  EXPECT_FLOAT_EQ(obs_[3 + 7 * 1 + 0], -1.0f);  // (470, 500) lies to the west
  EXPECT_FLOAT_EQ(obs_[3 + 7 * 3 + 5], 1.0f);   // 4th nearest: connected
  EXPECT_FLOAT_EQ(obs_[3 + 7 * 4 + 5], 0.0f);   // 5th nearest (100 m): covered, not connected
  EXPECT_FLOAT_EQ(obs_[3 + 7 * 6 + 2], 121.0f / diag);
  for (int k = 0; k < 7; ++k) EXPECT_FLOAT_EQ(obs_[3 + 7 * k + 6], 1.0f);       // present
  for (int j = 3 + 7 * 7; j < params_.ObsDim(); ++j) EXPECT_EQ(obs_[j], 0.0f);  // zero padding
}

TEST_F(OneUavTest, FewerCoveredThanSConnectsOnlyTheCovered) {
  Build(OneUav(), {{510, 500}, {700, 500}, {500, 300}});
  sub_->Step(kHover, AllTo(params_, 0).data());
  EXPECT_EQ(sub_->record(0).num_connected, 1);
  EXPECT_EQ(sub_->stats(0).violations, 0);
}

TEST_F(OneUavTest, ServedAndMissedDeadlines) {
  Build(OneUav(), {{510, 500}, {520, 500}});
  std::vector<float> a2 = AllTo(params_, 0);
  StepSlot(kHover, a2);
  const SlotRecord& rec = sub_->record(0);
  ASSERT_EQ(rec.num_connected, 2);
  const ConnectedSd& served = rec.connected[0];
  const ConnectedSd& missed = rec.connected[1];
  EXPECT_TRUE(served.served);
  EXPECT_DOUBLE_EQ(served.f_hz, params_.uav_cpu_hz);
  EXPECT_DOUBLE_EQ(served.delay_s, served.bits / served.rate_bps +
                                       served.bits * served.cycles_per_bit / served.f_hz);
  EXPECT_DOUBLE_EQ(served.e_comp_j,
                   params_.kappa * served.f_hz * served.f_hz * served.bits * served.cycles_per_bit);
  EXPECT_FALSE(missed.served);  // f = 0 < f_min
  EXPECT_EQ(missed.e_comp_j, 0.0);
  EXPECT_EQ(sub_->stats(0).offloads, 1);
  EXPECT_EQ(sub_->stats(0).violations, 1);
  EXPECT_DOUBLE_EQ(sub_->stats(0).e_comp, served.e_comp_j);
  EXPECT_DOUBLE_EQ(rec.terms[kNum], 1.0 / params_.max_served);

  // Exactly f_min is enough; a hair less is not.
  const double f_min = sub_->ConnectedMinFrequency(0, 0);
  std::vector<float> exact(params_.AllocDim(), 0.0f);
  exact[0] = std::nextafter(static_cast<float>(f_min / params_.uav_cpu_hz), 2.0f);
  exact[4] = 1.0f - exact[0];
  StepSlot(kHover, exact);
  EXPECT_TRUE(sub_->record(0).connected[0].served);
  const double f_min2 = sub_->ConnectedMinFrequency(0, 0);
  std::vector<float> short_alloc(params_.AllocDim(), 0.0f);
  short_alloc[0] = std::nextafter(static_cast<float>(f_min2 / params_.uav_cpu_hz), 0.0f);
  short_alloc[0] = std::nextafter(short_alloc[0], 0.0f);
  StepSlot(kHover, short_alloc);
  EXPECT_FALSE(sub_->record(0).connected[0].served);
}

TEST_F(OneUavTest, InfeasibleTasksAreNeverServed) {
  SimParams p = OneUav();
  p.coverage_radius_m = 200;
  p.sd_tx_power_w = 1e-3;
  p.task_bits_min = 4e6;
  p.deadline_s_min = p.deadline_s_max = 1;  // the upload alone takes > 1 s at 190 m
  Build(p, {{690, 500}});
  sub_->Observe(nullptr, obs_.data());
  EXPECT_TRUE(std::isinf(sub_->ConnectedMinFrequency(0, 0)));
  EXPECT_FLOAT_EQ(obs_[3 + 4], 1.0f);  // min(f_min / f_max, 1)
  sub_->Step(kHover, AllTo(params_, 0).data());
  const SlotRecord& rec = sub_->record(0);
  ASSERT_EQ(rec.num_connected, 1);
  EXPECT_FALSE(rec.connected[0].served);
  EXPECT_TRUE(std::isinf(rec.connected[0].f_min_hz));
  EXPECT_EQ(sub_->stats(0).violations, 1);
}

TEST_F(OneUavTest, FairnessCountsOffloadsBeforeThisSlot) {
  Build(OneUav(), {{500, 500}});
  const double se = SpectralEfficiency(params_, 0.0);
  for (int t = 0; t < 5; ++t) {
    StepSlot(kHover, AllTo(params_, 0));
    const ConnectedSd& c = sub_->record(0).connected[0];
    ASSERT_TRUE(c.served);
    EXPECT_EQ(c.b_before, t);
    const double fairness = 1.0 - 1.0 * t / params_.slots;
    EXPECT_NEAR(sub_->record(0).terms[kOff], fairness * se / (params_.max_served * 10.0), 1e-12);
  }
  EXPECT_EQ(sub_->offloads(0, 0), 5);
  EXPECT_NEAR(sub_->stats(0).fairness_total, (30 + 29 + 28 + 27 + 26) / 30.0, 1e-12);
}

TEST_F(OneUavTest, PositionsAreClippedToTheSubAreaAndEnergyUsesTheFlownDistance) {
  SimParams p;  // 2 x 2 grid; UAV 0 owns [0, 500) x [0, 500) and starts at (250, 250)
  p.max_flight_m = 400;
  params_ = p;
  layout_ = MakeLayout(p, {{100, 100}});
  SubAreaBatch sub(p, layout_, 0, 1);
  sub.Reset(1, &kEpisode0);
  const float west_full[2] = {0.0f, 1.0f};  // theta = pi, d = d_max
  sub.Step(west_full, AllTo(p, 4).data());
  const SlotRecord& rec = sub.record(0);
  EXPECT_DOUBLE_EQ(rec.d_cmd, 400.0);
  EXPECT_DOUBLE_EQ(sub.position(0)[0], 0.0);
  EXPECT_NEAR(sub.position(0)[1], 250.0, 1e-9);
  EXPECT_NEAR(rec.distance, 250.0, 1e-9);
  EXPECT_NEAR(rec.e_move, PropulsionPower(p, 250.0 / 5.0) * 5.0, 1e-9);
  // An action beyond [-1, 1] is clipped the same way.
  const float beyond[2] = {3.0f, 7.0f};  // clipped to (1, 1): theta = 2 pi, d = d_max, east
  sub.Step(beyond, AllTo(p, 4).data());
  EXPECT_NEAR(sub.position(0)[0], 400.0, 1e-9);
  EXPECT_NEAR(sub.record(0).theta, 2 * 3.14159265358979323846, 1e-12);
}

TEST(RewardTerms, EachTermAndTheWeightedSum) {
  SimParams p;  // 4 UAVs; look at UAV 0 with the others at fixed positions
  const Layout layout = MakeLayout(p, {{260, 250}, {250, 280}, {240, 240}, {900, 900}});
  SubAreaBatch sub(p, layout, 0, 1);
  sub.Reset(3, &kEpisode0);
  std::vector<double> all = {250, 250, 750, 250, 250, 750, 750, 750};
  std::vector<float> obs(p.ObsDim());
  sub.Observe(all.data(), obs.data());
  const std::vector<float> a2 = {0.5f, 0.3f, 0.0f, 0.0f, 0.2f};  // third SD gets nothing
  const float a1[2] = {-0.5f, 0.0f};                             // theta = pi / 2, d = 75
  sub.Step(a1, a2.data());
  all[0] = sub.position(0)[0];
  all[1] = sub.position(0)[1];
  float reward = 0, terms[kNumRewardTerms];
  sub.FinishSlot(all.data(), &reward, terms);
  const SlotRecord& rec = sub.record(0);
  ASSERT_EQ(rec.num_connected, 3);
  EXPECT_NEAR(sub.position(0)[1], 325.0, 1e-9);

  double off = 0, res = 0, comp = 0;
  int served = 0;
  for (int k = 0; k < 3; ++k) {
    const ConnectedSd& c = rec.connected[k];
    if (!c.served) continue;
    ++served;
    const Point& sd = layout.sds[c.sd];
    off += 1.0 * SpectralEfficiency(p, std::hypot(sd[0] - 250.0, sd[1] - 250.0));  // fairness 1
    res += c.f_hz;
    comp += c.e_comp_j;
  }
  ASSERT_EQ(served, 2);
  EXPECT_NEAR(rec.terms[kOff], off / (4 * 10.0), 1e-9);
  EXPECT_DOUBLE_EQ(rec.terms[kNum], 0.5);
  EXPECT_NEAR(rec.terms[kRes], 0.8, 1e-7);
  EXPECT_NEAR(rec.terms[kMove], PropulsionPower(p, 15.0) / PropulsionPower(p, 30.0), 1e-12);
  EXPECT_NEAR(rec.terms[kComp], comp / (1e-28 * 4e20 * 5e6 * 1500), 1e-12);
  const double spread =
      std::hypot(500, 325 - 250) + std::hypot(0, 750 - 325) + std::hypot(500, 750 - 325);
  EXPECT_NEAR(rec.terms[kU2u], spread / (3 * 1000 * std::sqrt(2.0)), 1e-12);
  const double expected = 100 * rec.terms[kOff] + 5 * rec.terms[kNum] + 20 * rec.terms[kRes] -
                          20 * rec.terms[kMove] - 10 * rec.terms[kComp] + 1 * rec.terms[kU2u];
  EXPECT_NEAR(rec.reward, expected, 1e-9);
  EXPECT_FLOAT_EQ(reward, static_cast<float>(expected));
  for (int j = 0; j < kNumRewardTerms; ++j)
    EXPECT_FLOAT_EQ(terms[j], static_cast<float>(rec.terms[j]));
}

}  // namespace
}  // namespace uavmec::sim
