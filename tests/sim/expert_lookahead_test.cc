// expert.route ROUTE_LOOKAHEAD (docs/model.md section 10): the flight that earns most, over the
// next slots, of the slot reward at the waypoints reached minus the propulsion of reaching them.
// Pinned by hand on one-UAV scenarios where the greedy route and the lookahead part, where
// hovering wins, and where the horizon, the episode's end and this slot's service decide; then
// its invariants over whole episodes, its config, and the default route left as it was.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "config/config.h"
#include "sim/heuristic_policies.h"
#include "sim/layout.h"
#include "sim/sub_area.h"
#include "sim/world.h"
#include "sim_test_util.h"

namespace uavmec::sim {
namespace {

// One UAV at (500, 500) over `sds`, hand channel (log2(1 + SNR) = 8 straight below, 7.3379 at
// 60 m, 6.0854 at 120 m), fixed tasks: every covered task fits f_max = 2e10 four times over, so
// the first S covered are served. Default physics and weights: w_move r_Move of a slot's flight
// is 9.4579 hovering, 7.1742 for 60 m, 10.0086 for 100 m, 20 for 150 m. A waypoint's value is
// 100 / (S 10) x sum fairness x log2(1 + SNR) + 5 / S x served + 20 (r_Res, when any served).
std::vector<float> Flight(ExpertRoute route, int horizon, const std::vector<Point>& sds,
                          const std::function<void(SimParams*)>& tweak = {}) {
  SimParams p = testing::OneUav();
  testing::SetHandChannel(&p);
  testing::SetFixedTasks(&p);
  if (tweak) tweak(&p);
  p.expert_route = route;
  p.expert_lookahead_slots = horizon;
  return testing::FirstExpertAction(p, sds).a1;
}

void ExpectFlight(const std::vector<float>& a1, float heading, float distance) {
  EXPECT_FLOAT_EQ(a1[0], heading);
  EXPECT_FLOAT_EQ(a1[1], distance);
}

// s0 60 m east; s1 and s2 60 m apart, 300 m north. Greedy: s1 covers two SDs, s0 one: 150 m
// north (heading pi / 2: -0.5; distance 1). The lookahead cannot reach the pair within two slots;
// this slot serves s0 (fairness 29/30 next slot). V(here) = 2.5 x 29/30 x 7.3379 + 21.25 =
// 38.983, V(s0) = 2.5 x 29/30 x 8 + 21.25 = 40.583. Two slots: to s0 and back 40.583 - 7.174 +
// 38.983 - 7.174 = 65.218 beats hovering first, 38.983 - 9.458 + 40.583 - 7.174 = 62.934: 60 m
// east (heading 0: -1; distance 2 x 60 / 150 - 1 = -0.2). One slot: 33.409 against 29.525.
TEST(ExpertLookahead, PassesUpAFarRicherTargetForANearOne) {
  const std::vector<Point> sds = {{560, 500}, {500, 800}, {500, 860}};
  ExpectFlight(Flight(ExpertRoute::kGreedy, 2, sds), -0.5f, 1.0f);
  ExpectFlight(Flight(ExpertRoute::kLookahead, 2, sds), -1.0f, -0.2f);
  ExpectFlight(Flight(ExpertRoute::kLookahead, 1, sds), -1.0f, -0.2f);
}

// Three SDs straight below; s2 150 m east with three more 120 m around it (north, south, east),
// out of reach from here. Greedy: s2 covers four, here three: 150 m east. V(here) = 2.5 x 29/30
// x 24 + 3.75 + 20 = 81.75, V(s2) = 2.5 x (8 + 3 x 6.0854) + 5 + 20 = 90.641: one slot's gain
// of 8.891 does not repay the extra 20 - 9.458 = 10.542 of the flight, so one slot of lookahead
// hovers (72.292 against 70.641); two slots count the gain twice: 151.824 (east, then hover)
// against 144.584 (hover twice).
TEST(ExpertLookahead, HoversWhenTheFlightDoesNotPayWithinTheHorizon) {
  const std::vector<Point> sds = {{500, 500}, {500, 500}, {650, 500}, {770, 500},
                                  {650, 620}, {500, 500}, {650, 380}};
  ExpectFlight(Flight(ExpertRoute::kGreedy, 2, sds), -1.0f, 1.0f);
  ExpectFlight(Flight(ExpertRoute::kLookahead, 1, sds), -1.0f, -1.0f);
  ExpectFlight(Flight(ExpertRoute::kLookahead, 2, sds), -1.0f, 1.0f);
  ExpectFlight(Flight(ExpertRoute::kLookahead, 3, sds), -1.0f, 1.0f);
}

// s0 60 m east, s1 150 m north with s2 60 m beyond it. V(s1) = 2.5 x (8 + 7.3379) + 22.5 =
// 60.845: two slots of lookahead fly north (94.515 against 70.370 hovering, 65.218 east). The
// flight of slot t is served at t + 1, so the horizon is the slots left after this one: with two
// slots in the episode one slot of lookahead, still north (40.845 against 33.409); in the last
// slot nothing more is served and only the flight's cost counts: the cheapest, 60 m east (7.174
// against hovering's 9.458).
TEST(ExpertLookahead, TheHorizonEndsWithTheEpisode) {
  const std::vector<Point> sds = {{560, 500}, {500, 650}, {500, 710}};
  ExpectFlight(Flight(ExpertRoute::kLookahead, 2, sds), -0.5f, 1.0f);
  ExpectFlight(Flight(ExpertRoute::kLookahead, 2, sds, [](SimParams* p) { p->slots = 2; }), -0.5f,
               1.0f);
  ExpectFlight(Flight(ExpertRoute::kLookahead, 2, sds, [](SimParams* p) { p->slots = 1; }), -1.0f,
               -0.2f);
}

// S = 1: this slot serves s0 straight below, so staying serves it next slot at fairness 29/30,
// while s1, 100 m east, is fresh: V(here) = 10 x 29/30 x 8 + 25 = 102.333, V(s1) = 105. Moving
// costs 10.009 against hovering's 9.458: 190.534 (east, then hover) against 187.867 (hover
// twice). Were this slot's service left out, the two would be worth 105 each and hovering
// would win (191.084): 100 m east, distance 2 x 100 / 150 - 1 = 1/3.
TEST(ExpertLookahead, ThisSlotsServiceCountsInTheNextSlotsFairness) {
  const std::vector<Point> sds = {{500, 500}, {600, 500}};
  const auto one_served = [](SimParams* p) { p->max_served = 1; };
  ExpectFlight(Flight(ExpertRoute::kGreedy, 2, sds, one_served), -1.0f, -1.0f);
  ExpectFlight(Flight(ExpertRoute::kLookahead, 2, sds, one_served), -1.0f, 1.0f / 3.0f);
}

// A waypoint serves its SDs cheapest f_min first while they fit, as the allocation does. S = 2 and
// f_max = 4e9: s0 straight below needs 0.6673 of f_max (f_min 8e9 / 3), s1 100 m away 0.7224
// (log2(1 + SNR) = 6.5103, f_min 2.8868e9), so one is served. This slot serves s0. Next slot:
// here serves s0 again, 5 x 29/30 x 8 + 2.5 + 20 = 61.167; above s1 it serves s1,
// 5 x 8 + 22.5 = 62.5. One slot of lookahead: 62.5 - 10.009 = 52.491 beats 61.167 - 9.458 =
// 51.709, 100 m east. Serving the neediest first would give 55.052 here and 53.967 there, and
// hovering would win.
TEST(ExpertLookahead, AWaypointServesItsCheapestSdsFirst) {
  const std::vector<Point> sds = {{500, 500}, {600, 500}};
  const auto tight = [](SimParams* p) {
    p->max_served = 2;
    p->uav_cpu_hz = 4e9;
  };
  ExpectFlight(Flight(ExpertRoute::kLookahead, 1, sds, tight), -1.0f, 1.0f / 3.0f);
}

// s4 straight below and s0 100 m east are served this slot (fairness 29/30 next); s1 lies exactly
// d_max beyond s0, with s2 and s3 60 m either side of it (161.6 m from s0): out of reach from
// here. V(here) = V(s0) = V(s4) = 2.5 x 29/30 x (8 + 6.5103) + 2.5 + 20 = 57.566, V(s1) = 2.5 x
// (8 + 2 x 7.3379) + 3.75 + 20 = 80.439. Two slots: east, then on to s1, 57.566 - 10.009 +
// 80.439 - 20 = 107.997, against 57.566 - 9.458 + 48.108 = 96.217 hovering first. Were a waypoint
// exactly d_max away out of the plan's reach, east would be worth 95.666 and the UAV would hover.
TEST(ExpertLookahead, AWaypointExactlyDmaxAwayIsWithinTheNextFlight) {
  const std::vector<Point> sds = {{600, 500}, {750, 500}, {750, 560}, {750, 440}, {500, 500}};
  ExpectFlight(Flight(ExpertRoute::kLookahead, 2, sds), -1.0f, 1.0f / 3.0f);
}

// S = 1, three slots: s0 30 m west is served this slot, s1 130 m east is fresh. V(here) = 10 x
// 29/30 x 7.8143 + 25 = 100.538 (s0 from 30 m), V(s0) = 102.333, V(s1) = 105. A 30 m flight costs
// 7.713, less than hovering's 9.458; 130 m costs 15.004. Best: west, back to the start, west
// again, 94.620 + 92.825 + 94.620 = 282.065, against east and staying there, 89.996 + 2 x 95.542
// = 281.080, and hovering first, 278.576. A plan that went on from the start as if it were still
// at s0 would value west at 280.371 and fly east.
TEST(ExpertLookahead, AReturnToTheStartGoesOnWithTheStartsOwnPlan) {
  const std::vector<Point> sds = {{470, 500}, {630, 500}};
  const auto one_served = [](SimParams* p) { p->max_served = 1; };
  ExpectFlight(Flight(ExpertRoute::kLookahead, 3, sds, one_served), 0.0f, -0.6f);
}

// Nothing covered here (V = 0); s0 and s1 130 m west and east, each alone: V = 2.5 x 8 + 1.25 +
// 20 = 41.25, 41.25 - 15.004 = 26.246 either way against hovering's -9.458. The tie goes to the
// lowest index: west (heading pi, distance 2 x 130 / 150 - 1).
TEST(ExpertLookahead, ATieBetweenWaypointsGoesToTheLowestIndex) {
  ExpectFlight(Flight(ExpertRoute::kLookahead, 1, {{370, 500}, {630, 500}}), 0.0f,
               2.0f * 130.0f / 150.0f - 1.0f);
}

// ThisSlotsServiceCountsInTheNextSlotsFairness with the SDs' indices swapped: s1 straight below is
// served this slot as connection 0, so the fairness of staying drops for s1 (local index 1), not
// for s0, 100 m east: V(here) = 102.333, V(s0) = 105, and the UAV flies east, 190.534 against
// 187.867. Lowering s0's fairness instead would keep it hovering (191.084).
TEST(ExpertLookahead, ThisSlotsServiceCountsForTheServedSdsOwnIndex) {
  const std::vector<Point> sds = {{600, 500}, {500, 500}};
  const auto one_served = [](SimParams* p) { p->max_served = 1; };
  ExpectFlight(Flight(ExpertRoute::kLookahead, 2, sds, one_served), -1.0f, 1.0f / 3.0f);
}

// S = 2: s1 and s2 65 m west and east of the UAV (130 m apart: neither covers the other), both
// connected and served; s0 480 m north, whose upload (log2(1 + SNR) = 1.6615: 2.41 s) misses
// every deadline. V(here) = 100 / (2 x 10) x 29/30 x 2 x 7.2413 + 5 + 20 = 94.999, V(s1) = V(s2) =
// 5 x 29/30 x 8 + 2.5 + 20 = 61.167, a 65 m flight 7.316: hovering, 85.541 against 53.851. The
// rates of here's SDs go with their local indices 1 and 2; at indices 0 and 1 the first would be
// s0's, infeasible, V(here) 57.500, and the UAV would leave.
TEST(ExpertLookahead, TheUavsOwnWaypointRatesItsConnectedSdsByTheirDistances) {
  const std::vector<Point> sds = {{500, 980}, {435, 500}, {565, 500}};
  const auto two_served = [](SimParams* p) { p->max_served = 2; };
  ExpectFlight(Flight(ExpertRoute::kLookahead, 1, sds, two_served), -1.0f, -1.0f);
}

// The waypoint's need carries the allocation's margin 1 / (1 - 1e-3): S = 1, one SD 130 m east
// and f_max = 1.0005 f_min of its task served from straight above (8e9 / 3 Hz), so its need is
// 1 / (1.0005 x 0.999) = 1.0005 > 1 and the allocation there would serve nobody: V(s0) = 0, and
// hovering (-9.458) beats the flight (-15.004). Without the margin (0.9995 fits) the flight would
// look worth 105 - 15.004.
TEST(ExpertLookahead, AWaypointsNeedCarriesTheSmoothingMargin) {
  const auto tight = [](SimParams* p) {
    p->max_served = 1;
    p->uav_cpu_hz = 8e9 / 3 * 1.0005;
  };
  ExpectFlight(Flight(ExpertRoute::kLookahead, 1, {{630, 500}}, tight), -1.0f, -1.0f);
}

// The route weighs with the environment's reward weights. The scenario of
// HoversWhenTheFlightDoesNotPayWithinTheHorizon at half w_move: the flight east costs 10 - 4.729
// = 5.271 more than hovering, less than the 8.891 it gains, so one slot of lookahead flies. With
// w_off = w_num = 0 only r_Res is left: an SD 140 m east, out of R from here, is worth w_res = 20
// a slot once above it; two slots repay the flight (20 - 17.320 + 20 - 9.458 = 13.222 against
// hovering twice, -18.916), where without r_Res hovering would win (-18.916 against -26.778).
TEST(ExpertLookahead, WeighsWithTheEnvironmentsRewardWeights) {
  const std::vector<Point> sds = {{500, 500}, {500, 500}, {650, 500}, {770, 500},
                                  {650, 620}, {500, 500}, {650, 380}};
  ExpectFlight(
      Flight(ExpertRoute::kLookahead, 1, sds, [](SimParams* p) { p->weights[kMove] = 10; }), -1.0f,
      1.0f);
  const auto res_only = [](SimParams* p) { p->weights[kOff] = p->weights[kNum] = 0; };
  ExpectFlight(Flight(ExpertRoute::kLookahead, 2, {{640, 500}}, res_only), -1.0f,
               2.0f * 140 / 150 - 1);
}

// No SD within one slot's flight: the plan would only ever hover, so the lookahead heads for the
// greedy target, 150 m towards (900, 500); an empty cell hovers.
TEST(ExpertLookahead, WithNothingInReachItFliesAsTheGreedyRoute) {
  const std::vector<Point> sds = {{900, 500}, {100, 100}};
  ExpectFlight(Flight(ExpertRoute::kLookahead, 2, sds), -1.0f, 1.0f);
  ExpectFlight(Flight(ExpertRoute::kLookahead, 2, {}), -1.0f, -1.0f);
}

// FNV-1a over the bits of every action of the Expert on the default scenario (4 UAVs, 4
// replicas, two episodes).
std::uint64_t ActionDigest(const SimParams& p) {
  const Layout layout = Layout::Generate(p);
  const int replicas = 4;
  World world(p, layout, replicas);
  std::vector<ExpertPolicy> experts;
  for (int u = 0; u < p.num_uavs; ++u) experts.emplace_back(p, world.sub(u));
  std::uint64_t h = 1469598103934665603ULL;
  // Each action rounded to 1e-4: the build types round the floats differently in the last bits
  // (Release and the sanitizer build differ there), the decisions and their sizes do not.
  auto mix = [&](const float* v, int count) {
    for (int j = 0; j < count; ++j) {
      const auto q = static_cast<std::uint32_t>(std::lround(v[j] * 1e4f) + (1 << 20));
      for (int b = 0; b < 4; ++b) {
        h ^= (q >> (8 * b)) & 0xffu;
        h *= 1099511628211ULL;
      }
    }
  };
  for (int episode = 0; episode < 2; ++episode) {
    world.Reset(7, replicas * episode);
    while (!world.Done()) {
      world.Observe();
      for (int u = 0; u < p.num_uavs; ++u) {
        experts[u].Act(world.sub(u), world.obs(u), world.a1(u), world.a2(u));
        mix(world.a1(u), 2 * replicas);
        mix(world.a2(u), p.AllocDim() * replicas);
      }
      world.Step();
    }
  }
  return h;
}

// The default is the greedy route, and it flies as it did before the lookahead existed: the
// digest of the float bits matched the Expert of the commit before it (026e6ed) in the Release
// build; this digest of the rounded actions was taken from that same, unchanged behaviour, and
// is the same in the sanitizer build, whose last bits differ.
TEST(ExpertLookahead, TheDefaultRouteIsTodaysGreedyExpertBitForBit) {
  const SimParams defaults = config::ToSimParams(config::DefaultConfig());
  EXPECT_EQ(defaults.expert_route, ExpertRoute::kGreedy);
  EXPECT_EQ(SimParams{}.expert_route, ExpertRoute::kGreedy);
  EXPECT_EQ(ActionDigest(defaults), 16254404385850570225u);
  SimParams lookahead = defaults;
  lookahead.expert_route = ExpertRoute::kLookahead;
  EXPECT_NE(ActionDigest(lookahead), ActionDigest(defaults));
}

// Whole episodes of the default scenario: every flight is in the learner's encoding, lands on an
// SD position of the cell or stays where it was, and the route plays the same twice.
TEST(ExpertLookahead, FliesBetweenWaypointsWithinTheEncodingOverWholeEpisodes) {
  SimParams p;
  p.expert_route = ExpertRoute::kLookahead;
  const Layout layout = Layout::Generate(p);
  const int replicas = 4;
  World world(p, layout, replicas);
  std::vector<ExpertPolicy> experts;
  for (int u = 0; u < p.num_uavs; ++u) experts.emplace_back(p, world.sub(u));
  world.Reset(3, 0);
  int flights = 0, hovers = 0, moves = 0;
  PlayEpisodes(
      world,
      [&](int u, int) { experts[u].Act(world.sub(u), world.obs(u), world.a1(u), world.a2(u)); },
      [&](int u, int) {
        const SubAreaBatch& sub = world.sub(u);
        for (int r = 0; r < replicas; ++r) {
          const float* a = world.a1(u) + 2 * r;
          EXPECT_GE(a[0], -1.0f);
          EXPECT_LE(a[0], 1.0f);
          EXPECT_GE(a[1], -1.0f);
          EXPECT_LE(a[1], 1.0f);
          const SlotRecord& rec = sub.record(r);
          EXPECT_LE(rec.distance, p.max_flight_m + 1e-6);
          double nearest = INFINITY;
          for (int i = 0; i < sub.num_sds(); ++i) {
            const Point& q = sub.sd_position(i);
            nearest = std::min(nearest, std::hypot(q[0] - rec.next_pos[0], q[1] - rec.next_pos[1]));
          }
          const bool stayed = rec.distance == 0;
          EXPECT_TRUE(stayed || nearest < 1e-3) << "uav " << u << " replica " << r;
          hovers += stayed;
          moves += !stayed;
          ++flights;
        }
      });
  EXPECT_EQ(flights, 30 * p.num_uavs * replicas);
  EXPECT_GT(moves, 0);
  EXPECT_EQ(ActionDigest(p), ActionDigest(p));
}

TEST(ExpertLookahead, ConfigSelectsItAndRefusesBadHorizonsByName) {
  const auto error_of = [](const std::string& text) -> std::string {
    try {
      config::ParseConfig(text, "test");
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  const SimParams p = config::ToSimParams(
      config::ParseConfig("expert { route: ROUTE_LOOKAHEAD lookahead_slots: 3 }", "test"));
  EXPECT_EQ(p.expert_route, ExpertRoute::kLookahead);
  EXPECT_EQ(p.expert_lookahead_slots, 3);
  EXPECT_EQ(config::ToSimParams(config::DefaultConfig()).expert_lookahead_slots, 2);
  EXPECT_NE(error_of("expert { lookahead_slots: 0 }").find("expert.lookahead_slots must be > 0"),
            std::string::npos);
  EXPECT_NE(error_of("expert { route: ROUTE_LOOKAHEAD lookahead_slots: 31 }")
                .find("expert.lookahead_slots must not exceed scenario.slots (got 31)"),
            std::string::npos);
  EXPECT_EQ(error_of("expert { route: ROUTE_LOOKAHEAD lookahead_slots: 30 }"), "");
  EXPECT_EQ(error_of("scenario { slots: 5 } expert { route: ROUTE_LOOKAHEAD lookahead_slots: 5 }"),
            "");
  EXPECT_NE(error_of("scenario { slots: 5 } expert { route: ROUTE_LOOKAHEAD lookahead_slots: 6 }")
                .find("expert.lookahead_slots"),
            std::string::npos);
  // The greedy route never reads the horizon: its default does not refuse a one-slot episode.
  EXPECT_EQ(error_of("scenario { slots: 1 }"), "");
  EXPECT_NE(error_of("expert { route: ROUTE_SIDEWAYS }").find("ROUTE_SIDEWAYS"), std::string::npos);
}

}  // namespace
}  // namespace uavmec::sim
