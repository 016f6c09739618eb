#include "sim/world.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <new>
#include <vector>

#include "sim/heuristic_policies.h"

// Counts heap allocations so the test can show that a steady-state slot makes none.
static std::atomic<long> g_allocations{0};
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
// The nothrow forms too (std::stable_sort's temporary buffer takes one): under AddressSanitizer an
// allocation left to its own operator new and freed by the delete below is a mismatch.
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  ++g_allocations;
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace uavmec::sim {
namespace {

struct Rollout {
  std::vector<float> obs, rewards, terms;
  std::vector<double> positions;
};

// Plays replica `r` of a world under the random policy and records everything it emits.
Rollout Play(const SimParams& p, int replicas, std::uint64_t seed, std::int64_t first, int r) {
  const Layout layout = Layout::Generate(p);
  World world(p, layout, replicas);
  std::vector<RandomPolicy> policies;
  for (int u = 0; u < p.num_uavs; ++u) policies.emplace_back(p, u, replicas);
  world.Reset(seed, first);
  std::vector<std::int64_t> ids(replicas);
  for (int i = 0; i < replicas; ++i) ids[i] = first + i;
  for (auto& pol : policies) pol.BeginEpisodes(seed, ids.data());
  Rollout out;
  while (!world.Done()) {
    world.Observe();
    for (int u = 0; u < p.num_uavs; ++u) {
      policies[u].Act(world.sub(u), world.obs(u), world.a1(u), world.a2(u));
      const float* o = world.obs(u) + r * p.ObsDim();
      out.obs.insert(out.obs.end(), o, o + p.ObsDim());
    }
    world.Step();
    for (int u = 0; u < p.num_uavs; ++u) {
      out.rewards.push_back(world.reward(u)[r]);
      const float* t = world.terms(u) + r * kNumRewardTerms;
      out.terms.insert(out.terms.end(), t, t + kNumRewardTerms);
      out.positions.push_back(world.sub(u).position(r)[0]);
      out.positions.push_back(world.sub(u).position(r)[1]);
    }
  }
  return out;
}

bool SameBits(const Rollout& a, const Rollout& b) {
  auto same = [](const auto& x, const auto& y) {
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0;
  };
  return same(a.obs, b.obs) && same(a.rewards, b.rewards) && same(a.terms, b.terms) &&
         same(a.positions, b.positions);
}

TEST(World, SameSeedSameEpisodeBitForBit) {
  const SimParams p;
  EXPECT_TRUE(SameBits(Play(p, 4, 11, 0, 2), Play(p, 4, 11, 0, 2)));
  EXPECT_FALSE(SameBits(Play(p, 4, 11, 0, 2), Play(p, 4, 12, 0, 2)));
  EXPECT_FALSE(SameBits(Play(p, 4, 11, 0, 2), Play(p, 4, 11, 0, 1)));
}

TEST(World, AnEpisodeDoesNotDependOnTheBatchItRunsIn) {
  SimParams p;
  p.start = StartPosition::kUniform;
  // Episode 5 as replica 5 of a batch of 8, and alone.
  EXPECT_TRUE(SameBits(Play(p, 8, 3, 0, 5), Play(p, 1, 3, 5, 0)));
}

// positions() is what the other UAVs' observations and r_U2U read: [uav][replica][x, y] of every
// sub-area's own position, after Reset and after each Step. Uniform starts make x and y differ.
TEST(World, PositionsHoldEachUavsXAndYByReplica) {
  SimParams p;
  p.start = StartPosition::kUniform;
  const int replicas = 3;
  World world(p, Layout::Generate(p), replicas);
  std::vector<RandomPolicy> policies;
  for (int u = 0; u < p.num_uavs; ++u) policies.emplace_back(p, u, replicas);
  world.Reset(7, 0);
  const std::int64_t ids[replicas] = {0, 1, 2};
  for (auto& pol : policies) pol.BeginEpisodes(7, ids);
  auto expect_gathered = [&](int slot) {
    for (int u = 0; u < p.num_uavs; ++u) {
      for (int r = 0; r < replicas; ++r) {
        const Point& q = world.sub(u).position(r);
        ASSERT_NE(q[0], q[1]);
        EXPECT_EQ(world.positions()[(u * replicas + r) * 2], q[0]) << slot << " " << u << " " << r;
        EXPECT_EQ(world.positions()[(u * replicas + r) * 2 + 1], q[1])
            << slot << " " << u << " " << r;
      }
    }
  };
  expect_gathered(0);
  for (int slot = 1; slot <= 3; ++slot) {
    world.Observe();
    for (int u = 0; u < p.num_uavs; ++u) {
      policies[u].Act(world.sub(u), world.obs(u), world.a1(u), world.a2(u));
    }
    world.Step();
    expect_gathered(slot);
  }
}

// reward(n) and terms(n) are what the learners store for UAV n: each UAV's own slot record, not
// UAV 0's, on a 1 x 3 grid with two replicas.
TEST(World, EachUavsRewardAndTermsAreItsOwn) {
  SimParams p;
  p.num_uavs = 3;
  p.grid_rows = 1;
  p.grid_cols = 3;
  p.observed_uavs = 2;
  p.start = StartPosition::kUniform;
  const int replicas = 2;
  World world(p, Layout::Generate(p), replicas);
  std::vector<RandomPolicy> policies;
  for (int u = 0; u < p.num_uavs; ++u) policies.emplace_back(p, u, replicas);
  world.Reset(5, 0);
  const std::int64_t ids[replicas] = {0, 1};
  for (auto& pol : policies) pol.BeginEpisodes(5, ids);
  for (int slot = 0; slot < 3; ++slot) {
    world.Observe();
    for (int u = 0; u < p.num_uavs; ++u) {
      policies[u].Act(world.sub(u), world.obs(u), world.a1(u), world.a2(u));
    }
    world.Step();
    for (int u = 0; u < p.num_uavs; ++u) {
      for (int r = 0; r < replicas; ++r) {
        const SlotRecord& rec = world.sub(u).record(r);
        ASSERT_GT(rec.terms[kMove], 0.0);
        EXPECT_EQ(world.reward(u)[r], static_cast<float>(rec.reward)) << u << " " << r;
        for (int j = 0; j < kNumRewardTerms; ++j) {
          EXPECT_EQ(world.terms(u)[r * kNumRewardTerms + j], static_cast<float>(rec.terms[j]))
              << "uav " << u << " replica " << r << " term " << j;
        }
      }
    }
  }
}

TEST(World, ObservationLayoutAndRanges) {
  const SimParams p;
  EXPECT_EQ(p.ObsDim(), 82);
  const Rollout r = Play(p, 2, 5, 0, 0);
  for (float v : r.obs) {
    EXPECT_GE(v, -1.0f);
    EXPECT_LE(v, 1.0f);
  }
}

TEST(World, LayoutAssignsEverySdToTheCellThatContainsIt) {
  const SimParams p;
  const Layout layout = Layout::Generate(p);
  int total = 0;
  for (int u = 0; u < p.num_uavs; ++u) {
    const Bounds b = SubAreaBounds(p, u);
    for (int m : layout.sds_by_uav[u]) {
      EXPECT_GE(layout.sds[m][0], b.x0);
      EXPECT_LT(layout.sds[m][0], b.x1);
      EXPECT_GE(layout.sds[m][1], b.y0);
      EXPECT_LT(layout.sds[m][1], b.y1);
    }
    total += static_cast<int>(layout.sds_by_uav[u].size());
  }
  EXPECT_EQ(total, p.num_sds);
  // The half-open rule on boundaries, and the outer edge to the last cell.
  EXPECT_EQ(SubAreaOf(p, {500.0, 100.0}), 1);
  EXPECT_EQ(SubAreaOf(p, {499.999, 100.0}), 0);
  EXPECT_EQ(SubAreaOf(p, {1000.0, 1000.0}), 3);
}

// A 3 x 2 grid (cells 500 m wide, 333.3 m tall): UAV n owns row n / 2, column n % 2, and the cell
// of a point is found with the same row-major rule.
TEST(World, NonSquareGridsIndexCellsRowMajor) {
  SimParams p;
  p.num_uavs = 6;
  p.grid_rows = 3;
  p.grid_cols = 2;
  EXPECT_EQ(SubAreaOf(p, {600.0, 100.0}), 1);
  EXPECT_EQ(SubAreaOf(p, {100.0, 500.0}), 2);
  EXPECT_EQ(SubAreaOf(p, {600.0, 500.0}), 3);
  EXPECT_EQ(SubAreaOf(p, {100.0, 900.0}), 4);
  EXPECT_EQ(SubAreaOf(p, {1000.0, 1000.0}), 5);
  const Bounds b = SubAreaBounds(p, 3);
  EXPECT_DOUBLE_EQ(b.x0, 500.0);
  EXPECT_DOUBLE_EQ(b.x1, 1000.0);
  EXPECT_DOUBLE_EQ(b.y0, 1000.0 / 3);
  EXPECT_DOUBLE_EQ(b.y1, 2000.0 / 3);
  for (int u = 0; u < p.num_uavs; ++u) EXPECT_EQ(SubAreaOf(p, SubAreaBounds(p, u).Centre()), u);
}

// Uniform starts are uniform over the UAV's own cell, each axis over its own side: on the 3 x 2
// grid, 400 replicas of each UAV start inside its cell and reach within a tenth of each edge
// (each miss has probability 0.9^400, about 5e-19).
TEST(World, UniformStartsSpanEachUavsOwnCell) {
  SimParams p;
  p.num_uavs = 6;
  p.grid_rows = 3;
  p.grid_cols = 2;
  p.start = StartPosition::kUniform;
  const Layout layout = Layout::Generate(p);
  const int replicas = 400;
  std::vector<std::int64_t> ids(replicas);
  for (int r = 0; r < replicas; ++r) ids[r] = r;
  for (int u = 0; u < p.num_uavs; ++u) {
    SubAreaBatch sub(p, layout, u, replicas);
    sub.Reset(9, ids.data());
    const Bounds b = SubAreaBounds(p, u);
    Point lo = {b.x1, b.y1}, hi = {b.x0, b.y0};
    for (int r = 0; r < replicas; ++r) {
      const Point& q = sub.position(r);
      for (int a = 0; a < 2; ++a) {
        lo[a] = std::min(lo[a], q[a]);
        hi[a] = std::max(hi[a], q[a]);
      }
    }
    const double w = b.x1 - b.x0, h = b.y1 - b.y0;
    EXPECT_GE(lo[0], b.x0) << u;
    EXPECT_LT(lo[0], b.x0 + 0.1 * w) << u;
    EXPECT_GT(hi[0], b.x1 - 0.1 * w) << u;
    EXPECT_LE(hi[0], b.x1) << u;
    EXPECT_GE(lo[1], b.y0) << u;
    EXPECT_LT(lo[1], b.y0 + 0.1 * h) << u;
    EXPECT_GT(hi[1], b.y1 - 0.1 * h) << u;
    EXPECT_LE(hi[1], b.y1) << u;
  }
}

TEST(World, SteadyStateSlotsMakeNoHeapAllocation) {
  for (const ExpertRoute route : {ExpertRoute::kGreedy, ExpertRoute::kLookahead}) {
    SimParams p;
    p.expert_route = route;
    const Layout layout = Layout::Generate(p);
    World world(p, layout, 16);
    std::vector<ExpertPolicy> experts;
    for (int u = 0; u < p.num_uavs; ++u) experts.emplace_back(p, world.sub(u));
    world.Reset(1, 0);
    const long before = g_allocations.load();
    for (int episode = 0; episode < 2; ++episode) {
      world.Reset(1, 16 * episode);
      while (!world.Done()) {
        world.Observe();
        for (int u = 0; u < p.num_uavs; ++u) {
          experts[u].Act(world.sub(u), world.obs(u), world.a1(u), world.a2(u));
        }
        world.Step();
      }
    }
    EXPECT_EQ(g_allocations.load() - before, 0)
        << (route == ExpertRoute::kLookahead ? "lookahead" : "greedy") << " route";
  }
}

}  // namespace
}  // namespace uavmec::sim
