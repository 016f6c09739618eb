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

// The S nearest covered SDs are connected however few SDs the observation shows: with K = 1 < S =
// 3, three SDs at 10, 20 and 30 m are all connected and served (the first shown and flagged, the
// other two only in the slot's record), with f = f_max / 3 each under the hand channel.
TEST_F(OneUavTest, FewerObservedThanSStillConnectsTheSNearest) {
  SimParams p = OneUav();
  testing::SetHandChannel(&p);
  testing::SetFixedTasks(&p);
  p.observed_sds = 1;
  p.max_served = 3;
  Build(p, {{530, 500}, {510, 500}, {520, 500}, {700, 500}});
  const double pos[2] = {500, 500};
  sub_->Observe(pos, obs_.data());
  ASSERT_EQ(params_.ObsDim(), 3 + 7 + 0);
  EXPECT_FLOAT_EQ(obs_[3 + 5], 1.0f);  // the one shown (10 m) is flagged connected
  const std::vector<float> thirds = {1.0f / 3, 1.0f / 3, 1.0f / 3, 0.0f};
  sub_->Step(kHover, thirds.data());
  const SlotRecord& rec = sub_->record(0);
  ASSERT_EQ(rec.num_connected, 3);
  EXPECT_EQ(rec.connected[0].sd, 1);
  EXPECT_EQ(rec.connected[1].sd, 2);
  EXPECT_EQ(rec.connected[2].sd, 0);
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(rec.connected[k].served) << k;
  EXPECT_EQ(sub_->stats(0).offloads, 3);
  EXPECT_DOUBLE_EQ(rec.terms[kNum], 1.0);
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

// scenario.free_flight: the same flights end where they were aimed, out of the cell, clipped only
// by the area: 400 m west from (250, 250) to x = 0 (the area's edge too), then 400 m east to
// (400, 250) and 400 m further to (800, 250), inside UAV 1's cell [500, 1000) x [0, 500). The
// UAV still serves only its own cell's SDs: from (800, 250) its SD at (100, 100) is out of
// reach, so nothing connects; the observation places it 800 / 500 = 1.6 cell widths east.
TEST_F(OneUavTest, FreeFlightLeavesTheCellAndServesOnlyTheOwnCellsSds) {
  SimParams p;
  p.max_flight_m = 400;
  p.free_flight = true;
  params_ = p;
  layout_ = MakeLayout(p, {{100, 100}, {900, 100}});
  SubAreaBatch sub(p, layout_, 0, 1);
  sub.Reset(1, &kEpisode0);
  const float west_full[2] = {0.0f, 1.0f};
  const float east_full[2] = {-1.0f, 1.0f};  // theta = 0, d = d_max
  sub.Step(west_full, AllTo(p, 4).data());
  EXPECT_DOUBLE_EQ(sub.position(0)[0], 0.0);
  sub.Step(east_full, AllTo(p, 4).data());
  EXPECT_NEAR(sub.position(0)[0], 400.0, 1e-9);
  sub.Step(east_full, AllTo(p, 4).data());
  EXPECT_NEAR(sub.position(0)[0], 800.0, 1e-9);
  EXPECT_NEAR(sub.position(0)[1], 250.0, 1e-9);
  EXPECT_NEAR(sub.record(0).distance, 400.0, 1e-9);
  EXPECT_EQ(SubAreaOf(p, sub.position(0)), 1);
  const double all[8] = {800, 250, 750, 250, 250, 750, 750, 750};
  std::vector<float> obs(p.ObsDim());
  sub.Observe(all, obs.data());
  EXPECT_NEAR(obs[0], 1.6f, 1e-6);
  EXPECT_NEAR(obs[1], 0.5f, 1e-6);
  sub.Step(kHover, AllTo(p, 4).data());
  EXPECT_EQ(sub.record(0).num_connected, 0);
  // Without the option the same flights stay in the cell.
  p.free_flight = false;
  SubAreaBatch clipped(p, layout_, 0, 1);
  clipped.Reset(1, &kEpisode0);
  clipped.Step(west_full, AllTo(p, 4).data());
  clipped.Step(east_full, AllTo(p, 4).data());
  clipped.Step(east_full, AllTo(p, 4).data());
  EXPECT_DOUBLE_EQ(clipped.position(0)[0], 500.0);
  EXPECT_EQ(FlightBounds(p, 1).x0, 500.0);
  p.free_flight = true;
  EXPECT_EQ(FlightBounds(p, 1).x0, 0.0);
  EXPECT_EQ(FlightBounds(p, 1).x1, 1000.0);
}

// A slot built by hand (docs/model.md sections 2, 3, 6) where no constant is a default: the hand
// channel (R = 8 Mbit/s below the UAV), fixed tasks (f_min = 8e9 / 3), S = 2, f_max = 10 GHz,
// kappa = 2e-28, Gamma_ref = 4, lambda = 2 over T = 10 slots, tau = 4 s, d_max = 80 m (v_max =
// 20 m/s), the propulsion set of PropulsionPower.OtherParameterSet and weights (1, ..., 6).
SimParams HandSlotParams() {
  SimParams p = OneUav();
  testing::SetHandChannel(&p);
  testing::SetFixedTasks(&p);
  p.max_served = 2;
  p.uav_cpu_hz = 1e10;
  p.kappa = 2e-28;
  p.gamma_ref = 4;
  p.fairness_lambda = 2;
  p.slots = 10;
  p.slot_s = 4;
  p.max_flight_m = 80;
  p.blade_power_w = 50;
  p.induced_power_w = 100;
  p.tip_speed_mps = 100;
  p.hover_induced_velocity_mps = 5;
  p.fuselage_drag_ratio = 0.5;
  p.air_density = 1.2;
  p.rotor_solidity = 0.04;
  p.rotor_disc_area_m2 = 0.6;
  p.weights = {1, 2, 3, 4, 5, 6};
  return p;
}

// P(0) / P(20) and P(5) / P(20) for that propulsion set (150 / 138.5515026, 129.8901378 / ...).
constexpr double kHoverMove = 1.0826299041420312;
constexpr double kFiveMpsMove = 0.93748631606098093;

TEST_F(OneUavTest, HandBuiltSlotsPinDelayEnergyFairnessAndEveryNormaliser) {
  Build(HandSlotParams(), {{500, 500}, {800, 500}});   // the second SD is out of coverage
  const std::vector<float> half = {0.5f, 0.0f, 0.5f};  // f = 5 GHz to the SD below
  struct Expect {
    float a1_1;  // d = 80 (a1_1 + 1) / 2, east
    std::vector<float> a2;
    bool served;
    int b_before;
    double off, e_move, reward;
  };
  // Served: T_off = 0.5 + 4e9 / 5e9 = 1.3 s, E_comp = 2e-28 x 25e18 x 4e9 = 20 J; r_Off =
  // fairness x 8 / (S Gamma_ref) = fairness, fairness = 1 - 2 b / 10; r_Num = 1/2; r_Res =
  // 5e9 / 1e10 = 0.5; r_Comp = 20 / (kappa f_max^2 D_max C_max = 80) = 0.25; hover r_Move = P(0) /
  // P(v_max), P(0) tau = 150 x 4 = 600 J. Slot 2 gives 2.6 GHz < f_min = 2.667 GHz: a violation.
  // Slot 3 flies 20 m: v = 20 / 4 = 5 m/s, e_move = P(5) x 4 = 519.56 J.
  // reward = 1 r_Off + 2 r_Num + 3 r_Res - 4 r_Move - 5 r_Comp + 6 r_U2U (r_U2U = 0 with N = 1).
  const Expect slots[4] = {
      {-1.0f, half, true, 0, 1.0, 600, 1 + 1 + 1.5 - 4 * kHoverMove - 1.25},
      {-1.0f, half, true, 1, 0.8, 600, 0.8 + 1 + 1.5 - 4 * kHoverMove - 1.25},
      {-1.0f, {0.26f, 0.0f, 0.74f}, false, 2, 0.0, 600, -4 * kHoverMove},
      {-0.5f, half, true, 2, 0.6, 519.56055110296932, 0.6 + 1 + 1.5 - 4 * kFiveMpsMove - 1.25},
  };
  double total_reward = 0;
  for (int t = 0; t < 4; ++t) {
    SCOPED_TRACE(t);
    const Expect& e = slots[t];
    const float a1[2] = {-1.0f, e.a1_1};
    StepSlot(a1, e.a2);
    total_reward += e.reward;
    const SlotRecord& rec = sub_->record(0);
    ASSERT_EQ(rec.num_connected, 1);
    const ConnectedSd& c = rec.connected[0];
    EXPECT_EQ(c.sd, 0);
    EXPECT_NEAR(c.rate_bps, 8e6, 1e-6);
    EXPECT_NEAR(c.f_min_hz, 8e9 / 3, 1e-3);
    EXPECT_NEAR(c.f_hz, e.a2[0] * 1e10, 1e-3);
    EXPECT_EQ(c.served, e.served);
    EXPECT_EQ(c.b_before, e.b_before);
    EXPECT_NEAR(c.delay_s, e.served ? 1.3 : 0.0, 1e-12);
    EXPECT_NEAR(c.e_comp_j, e.served ? 20.0 : 0.0, 1e-9);
    EXPECT_NEAR(rec.e_move, e.e_move, 1e-9);
    EXPECT_NEAR(rec.terms[kOff], e.off, 1e-12);
    EXPECT_NEAR(rec.terms[kNum], e.served ? 0.5 : 0.0, 1e-15);
    EXPECT_NEAR(rec.terms[kRes], e.served ? 0.5 : 0.0, 1e-12);
    EXPECT_NEAR(rec.terms[kMove], t == 3 ? kFiveMpsMove : kHoverMove, 1e-12);
    EXPECT_NEAR(rec.terms[kComp], e.served ? 0.25 : 0.0, 1e-12);
    EXPECT_EQ(rec.terms[kU2u], 0.0);
    EXPECT_NEAR(rec.reward, e.reward, 1e-11);
    EXPECT_NEAR(reward_, e.reward, 1e-5);
    // The observation of this slot: the SD straight below, f_min / f_max = 0.2667, connected.
    EXPECT_FLOAT_EQ(obs_[3 + 4], static_cast<float>(8e9 / 3 / 1e10));
    EXPECT_FLOAT_EQ(obs_[3 + 5], 1.0f);
  }
  EXPECT_NEAR(sub_->position(0)[0], 520.0, 1e-9);
  const EpisodeStats& st = sub_->stats(0);
  EXPECT_EQ(st.offloads, 3);
  EXPECT_EQ(st.violations, 1);
  EXPECT_NEAR(st.fairness_total, 1.0 + 0.8 + 0.6, 1e-12);
  EXPECT_NEAR(st.delay_total, 3 * 1.3, 1e-12);
  EXPECT_NEAR(st.AverageDelay(), 1.3, 1e-12);
  EXPECT_NEAR(st.e_comp, 60.0, 1e-9);
  EXPECT_NEAR(st.e_move, 3 * 600 + 519.56055110296932, 1e-9);
  EXPECT_NEAR(st.EnergyTotal(), 60 + 3 * 600 + 519.56055110296932, 1e-9);
  EXPECT_NEAR(st.extrinsic_return, total_reward, 1e-10);
  EXPECT_EQ(sub_->offloads(0, 0), 3);
}

TEST_F(OneUavTest, ComputeTermIsNormalisedByTheLargestTask) {
  // Tasks drawn from D in [1, 4] Mb and C in [500, 1000]: the normaliser is kappa f_max^2 D_max
  // C_max = 2e-28 x 1e20 x 4e6 x 1000 = 80 J whatever the draw; T_off = D / 8e6 + D C / f.
  SimParams p = HandSlotParams();
  p.task_bits_min = 1e6;
  p.cycles_per_bit_min = 500;
  Build(p, {{500, 500}});
  const float hover[2] = {-1.0f, -1.0f};
  for (int t = 0; t < 3; ++t) {
    StepSlot(hover, {1.0f, 0.0f, 0.0f});  // f = f_max
    const ConnectedSd& c = sub_->record(0).connected[0];
    ASSERT_TRUE(c.served);
    EXPECT_GE(c.bits, 1e6);
    EXPECT_LE(c.bits, 4e6);
    EXPECT_NEAR(c.e_comp_j, 2e-28 * 1e20 * c.bits * c.cycles_per_bit, 1e-12);
    EXPECT_NEAR(sub_->record(0).terms[kComp], 2e-28 * 1e20 * c.bits * c.cycles_per_bit / 80.0,
                1e-12);
    EXPECT_NEAR(c.delay_s, c.bits / 8e6 + c.bits * c.cycles_per_bit / 1e10, 1e-12);
    EXPECT_NEAR(sub_->record(0).terms[kRes], 1.0, 1e-12);
  }
}

TEST(RewardTerms, U2uTermOnNextPositionsWithThreeUavs) {
  // L = 900 m in a 1 x 3 grid: UAV 1 owns x in [300, 600) and starts at (450, 450); it flies
  // 100 m north (theta = pi / 2, d = 200 (0 + 1) / 2). The others' next positions are (150, 450)
  // and (750, 850): r_U2U = (sqrt(300^2 + 100^2) + sqrt(300^2 + 300^2)) / ((N - 1) L sqrt 2)
  // = 740.4918347 / 2545.5844123 = 0.2908926654; only w_U2U = 3 is non-zero.
  SimParams p;
  p.area_m = 900;
  p.grid_rows = 1;
  p.grid_cols = 3;
  p.num_uavs = 3;
  p.observed_uavs = 2;
  p.max_flight_m = 200;
  p.weights = {0, 0, 0, 0, 0, 3};
  const Layout layout = MakeLayout(p, {{350, 100}});
  SubAreaBatch sub(p, layout, 1, 1);
  sub.Reset(3, &kEpisode0);
  ASSERT_DOUBLE_EQ(sub.position(0)[0], 450.0);
  const float a1[2] = {-0.5f, 0.0f};
  sub.Step(a1, AllTo(p, p.max_served).data());
  EXPECT_NEAR(sub.position(0)[1], 550.0, 1e-9);
  const double next[6] = {150, 450, 0, 0, 750, 850};  // UAV 1's own entry is ignored
  float reward = 0, terms[kNumRewardTerms];
  sub.FinishSlot(next, &reward, terms);
  EXPECT_NEAR(sub.record(0).terms[kU2u], 0.290892665416654983, 1e-12);
  EXPECT_NEAR(sub.record(0).reward, 0.872677996249964949, 1e-12);
}

TEST(Observation, OwnPositionTimeOffloadsAndTheNearestOtherUavs) {
  // Default 2 x 2 grid: UAV 0 owns [0, 500)^2 and starts at (250, 250). The others at (800, 250),
  // (250, 700) and (900, 900): 550, 450 and 650 sqrt 2 m away, so q = 3 lists UAV 2, 1, 3 with
  // (cos, sin, h / (L sqrt 2)) = (0, 1, 450 / 1414.21), (1, 0, 550 / 1414.21), (0.7071, 0.7071,
  // 0.65).
  SimParams p;
  const Layout layout = MakeLayout(p, {{260, 250}});
  SubAreaBatch sub(p, layout, 0, 1);
  sub.Reset(1, &kEpisode0);
  const double all[8] = {0, 0, 800, 250, 250, 700, 900, 900};
  std::vector<float> obs(p.ObsDim());
  sub.Observe(all, obs.data());
  EXPECT_FLOAT_EQ(obs[0], 0.5f);
  EXPECT_FLOAT_EQ(obs[1], 0.5f);
  EXPECT_FLOAT_EQ(obs[2], 0.0f);
  // The SD's distance over the sub-area's diagonal (500 sqrt 2 m), not the whole area's.
  EXPECT_NEAR(obs[3 + 2], 10.0 / (500.0 * std::sqrt(2.0)), 1e-7);
  const int u = 3 + 7 * p.observed_sds;
  const float expected[9] = {0.0f,        1.0f,        0.31819805f, 1.0f, 0.0f,
                             0.38890873f, 0.70710678f, 0.70710678f, 0.65f};
  for (int j = 0; j < 9; ++j) EXPECT_NEAR(obs[u + j], expected[j], 1e-6) << j;

  // One slot: serve the SD and fly 100 m east. Then x / Lx = 350 / 500, t / T = 1/30 and the SD's
  // b_m / T = 1/30.
  const float east[2] = {-1.0f, 1.0f / 3.0f};  // d = 150 (1/3 + 1) / 2 = 100
  sub.Step(east, AllTo(p, 0).data());
  float reward = 0, terms[kNumRewardTerms];
  sub.FinishSlot(all, &reward, terms);
  sub.Observe(all, obs.data());
  EXPECT_NEAR(obs[0], 0.7f, 1e-6);
  EXPECT_FLOAT_EQ(obs[1], 0.5f);
  EXPECT_FLOAT_EQ(obs[2], 1.0f / 30.0f);
  EXPECT_FLOAT_EQ(obs[3 + 3], 1.0f / 30.0f);
  EXPECT_FLOAT_EQ(obs[3 + 0], -1.0f);  // the SD now lies west
  EXPECT_NEAR(obs[3 + 2], 90.0 / (500.0 * std::sqrt(2.0)), 1e-7);

  // Fewer shown UAVs than others: q = 2 keeps the two nearest.
  SimParams q2 = p;
  q2.observed_uavs = 2;
  SubAreaBatch sub2(q2, layout, 0, 1);
  sub2.Reset(1, &kEpisode0);
  std::vector<float> obs2(q2.ObsDim());
  ASSERT_EQ(q2.ObsDim(), 3 + 70 + 6);
  sub2.Observe(all, obs2.data());
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(obs2[u + j], expected[j], 1e-6) << j;
}

// Section 5's rows for K = 1 SD and q = 1 UAV, by hand: position and time, then the SD's cos, sin
// (the only negative ones), distance, offloads, f_min share, connected, present, then the UAV's
// cos, sin and distance. (That real observations lie inside them, the DDS runs pin: the learner
// drops a trajectory that does not.)
TEST(Observation, BoundsFollowTheLayoutOfSectionFive) {
  SimParams p;
  p.observed_sds = 1;
  p.observed_uavs = 1;
  const ObservationRange b = ObservationBounds(p);
  constexpr float kLo[] = {0, 0, 0, -1, -1, 0, 0, 0, 0, 0, -1, -1, 0};
  ASSERT_EQ(b.lo.size(), 13u);
  ASSERT_EQ(b.hi.size(), 13u);
  for (size_t i = 0; i < 13; ++i) {
    EXPECT_EQ(b.lo[i], kLo[i]) << "component " << i;
    EXPECT_EQ(b.hi[i], 1.0f) << "component " << i;
  }
}

TEST(Observation, OwnPositionIsRelativeToTheUavsOwnCell) {
  // UAV 3 owns [500, 1000)^2, starts at (750, 750) and flies 150 m west to (600, 750).
  SimParams p;
  const Layout layout = MakeLayout(p, {{900, 900}});
  SubAreaBatch sub(p, layout, 3, 1);
  sub.Reset(1, &kEpisode0);
  const double all[8] = {250, 250, 750, 250, 250, 750, 0, 0};
  const float west[2] = {0.0f, 1.0f};
  sub.Step(west, AllTo(p, 4).data());
  float reward = 0, terms[kNumRewardTerms];
  sub.FinishSlot(all, &reward, terms);
  std::vector<float> obs(p.ObsDim());
  sub.Observe(all, obs.data());
  EXPECT_NEAR(obs[0], 0.2f, 1e-6);
  EXPECT_NEAR(obs[1], 0.5f, 1e-6);
}

// Non-square cells (1 x 2 grid: 500 m wide, 1000 m tall) keep each axis to its own side: UAV 1
// owns [500, 1000) x [0, 1000), starts at its centre (750, 500) and flies 150 m south to (750,
// 350), below the cell's x range. Its own position is (250 / 500, 350 / 1000); the SD 100 m
// further south is at h / sqrt(500^2 + 1000^2) = 100 / 1118.034; UAV 0, 500 m west, at 500 /
// (1000 sqrt 2). K = 2, S = 1, q = 1.
TEST(Observation, NonSquareCellsNormaliseByTheirOwnWidthHeightAndDiagonal) {
  SimParams p;
  p.num_uavs = 2;
  p.grid_rows = 1;
  p.grid_cols = 2;
  p.observed_uavs = 1;
  p.observed_sds = 2;
  p.max_served = 1;
  const Layout layout = MakeLayout(p, {{750, 250}});
  SubAreaBatch sub(p, layout, 1, 1);
  sub.Reset(1, &kEpisode0);
  const float south[2] = {0.5f, 1.0f};  // theta = 3 pi / 2, d = 150
  sub.Step(south, AllTo(p, 1).data());
  EXPECT_NEAR(sub.position(0)[0], 750.0, 1e-9);
  EXPECT_NEAR(sub.position(0)[1], 350.0, 1e-9);
  const double all[4] = {250, 350, 0, 0};
  float reward = 0, terms[kNumRewardTerms];
  sub.FinishSlot(all, &reward, terms);
  std::vector<float> obs(p.ObsDim());
  ASSERT_EQ(p.ObsDim(), 3 + 7 * 2 + 3);
  sub.Observe(all, obs.data());
  EXPECT_NEAR(obs[0], 0.5f, 1e-6);
  EXPECT_NEAR(obs[1], 0.35f, 1e-6);
  EXPECT_NEAR(obs[3 + 0], 0.0f, 1e-6);  // the SD: straight south
  EXPECT_NEAR(obs[3 + 1], -1.0f, 1e-6);
  EXPECT_NEAR(obs[3 + 2], 100.0 / 1118.033988749895, 1e-6);
  EXPECT_EQ(obs[3 + 7 + 6], 0.0f);            // one SD for K = 2: the second slot is padding
  EXPECT_NEAR(obs[3 + 14 + 0], -1.0f, 1e-6);  // UAV 0: west
  EXPECT_NEAR(obs[3 + 14 + 1], 0.0f, 1e-6);
  EXPECT_NEAR(obs[3 + 14 + 2], 500.0 / (1000.0 * std::sqrt(2.0)), 1e-6);
}

// Ties in distance go to the lower index, for SDs and for other UAVs alike. A 1 x 3 grid, UAV 1
// at the centre (500, 500) of [333.3, 666.7) x [0, 1000): its SDs are global 1 (550, 500) and 2
// (450, 500), local 0 and 1, 50 m east and west, with S = 1 and K = 2; UAVs 0 and 2 stand 300 m
// west and east, q = 1.
TEST(Observation, EquidistantSdsAndUavsRankTheLowerIndexFirst) {
  SimParams p;
  p.num_uavs = 3;
  p.grid_rows = 1;
  p.grid_cols = 3;
  p.observed_uavs = 1;
  p.observed_sds = 2;
  p.max_served = 1;
  const Layout layout = MakeLayout(p, {{100, 100}, {550, 500}, {450, 500}});
  SubAreaBatch sub(p, layout, 1, 1);
  sub.Reset(1, &kEpisode0);
  ASSERT_NEAR(sub.position(0)[0], 500.0, 1e-9);
  const double all[6] = {200, 500, 0, 0, 800, 500};
  std::vector<float> obs(p.ObsDim());
  sub.Observe(all, obs.data());
  EXPECT_FLOAT_EQ(obs[3 + 0], 1.0f);  // nearest SD: east, connected
  EXPECT_FLOAT_EQ(obs[3 + 5], 1.0f);
  EXPECT_FLOAT_EQ(obs[3 + 7 + 0], -1.0f);  // then west, not connected (S = 1)
  EXPECT_FLOAT_EQ(obs[3 + 7 + 5], 0.0f);
  EXPECT_FLOAT_EQ(obs[3 + 14 + 0], -1.0f);  // the one UAV shown: UAV 0, west
  sub.Step(kHover, AllTo(p, 0).data());
  ASSERT_EQ(sub.record(0).num_connected, 1);
  EXPECT_EQ(sub.record(0).connected[0].sd, 1);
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

// Coverage is a closed disc: an SD exactly R = 120 m from the UAV is connected (and flagged in its
// observation), one a millimetre further is not. 120^2 is exact in double, so the first distance
// is exactly R.
TEST_F(OneUavTest, AnSdExactlyAtTheCoverageRadiusIsConnected) {
  SimParams p = OneUav();
  p.coverage_radius_m = 120;
  Build(p, {{620, 500}, {500, 379.999}});
  const double pos[2] = {500, 500};
  sub_->Observe(pos, obs_.data());
  sub_->Step(kHover, AllTo(params_, 4).data());
  const SlotRecord& rec = sub_->record(0);
  ASSERT_EQ(rec.num_connected, 1);
  EXPECT_EQ(rec.connected[0].sd, 0);
  EXPECT_FLOAT_EQ(obs_[3 + 5], 1.0f);      // the 120 m SD: connected
  EXPECT_FLOAT_EQ(obs_[3 + 7 + 5], 0.0f);  // the 120.001 m SD: observed, not connected
}

}  // namespace
}  // namespace uavmec::sim
