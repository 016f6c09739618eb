// The expert buffer keeps the first `capacity` pairs it is given and nothing after, and its
// checkpointed state comes back only into a buffer it fits.
#include "rl/expert_buffer.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace uavmec::rl {
namespace {

constexpr int kObs = 3, kAlloc = 2, kCapacity = 5;

// Sample i has obs (100 + i, 200 + i, 300 + i), flight (i / 8, -i / 8), alloc (1000 + i,
// 2000 + i): every value names its sample, so a misplaced column shows. Eighths are exact floats.
ExpertSamples Samples(int first, int count, int obs_dim = kObs) {
  ExpertSamples s;
  s.obs_dim = obs_dim;
  s.flight_dim = kFlightDim;
  s.alloc_dim = kAlloc;
  s.count = count;
  for (int i = first; i < first + count; ++i) {
    for (int d = 0; d < obs_dim; ++d) s.obs.push_back(100.0f * (d + 1) + i);
    s.flight.push_back(i / 8.0f);
    s.flight.push_back(-i / 8.0f);
    s.alloc.push_back(1000.0f + i);
    s.alloc.push_back(2000.0f + i);
  }
  return s;
}

// Checks that column j of a saved state holds sample `sample`.
void ExpectColumn(const checkpoint::ExpertState& st, int j, int sample) {
  for (int d = 0; d < kObs; ++d) {
    EXPECT_EQ(st.obs(j * kObs + d), 100.0f * (d + 1) + sample) << "column " << j << " obs " << d;
  }
  EXPECT_EQ(st.flight(j * 2), sample / 8.0f) << "column " << j;
  EXPECT_EQ(st.flight(j * 2 + 1), -sample / 8.0f) << "column " << j;
  EXPECT_EQ(st.alloc(j * 2), 1000.0f + sample) << "column " << j;
  EXPECT_EQ(st.alloc(j * 2 + 1), 2000.0f + sample) << "column " << j;
}

std::string RestoreError(ExpertBuffer* b, const checkpoint::ExpertState& st) {
  try {
    b->Restore(st, "agent 2");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ExpertBuffer, KeepsTheFirstCapacitySamplesAndCountsTheRest) {
  ExpertBuffer b(kObs, kAlloc, kCapacity);
  EXPECT_EQ(b.capacity(), 5);
  EXPECT_EQ(b.size(), 0);
  EXPECT_EQ(b.Add(Samples(0, 3)), 0);
  EXPECT_EQ(b.size(), 3);
  EXPECT_FALSE(b.full());
  // Samples 3 and 4 fit, 5 and 6 do not.
  EXPECT_EQ(b.Add(Samples(3, 4)), 2);
  EXPECT_EQ(b.size(), 5);
  EXPECT_TRUE(b.full());
  // A full buffer refuses every later sample: a late or foreign sender cannot replace any.
  EXPECT_EQ(b.Add(Samples(20, 3)), 3);
  EXPECT_EQ(b.Add(Samples(30, 1)), 1);
  EXPECT_EQ(b.size(), 5);

  for (int j = 0; j < 5; ++j) {
    EXPECT_EQ(b.obs()(0, j), 100.0f + j);
    EXPECT_EQ(b.obs()(2, j), 300.0f + j);
  }
  checkpoint::ExpertState st;
  b.Save(&st);
  EXPECT_EQ(st.size(), 5);
  ASSERT_EQ(st.obs_size(), 5 * kObs);
  ASSERT_EQ(st.flight_size(), 5 * 2);
  ASSERT_EQ(st.alloc_size(), 5 * kAlloc);
  for (int j = 0; j < 5; ++j) ExpectColumn(st, j, j);
}

TEST(ExpertBuffer, SamplesOnlyFilledColumnsWithTheirOwnPairs) {
  ExpertBuffer b(kObs, kAlloc, kCapacity);
  b.Add(Samples(0, 3));  // columns 3 and 4 are unfilled (zero)
  Rng rng(7);
  Eigen::MatrixXf obs, flight, alloc;
  b.Sample(rng, 200, &obs, &flight, &alloc);
  ASSERT_EQ(obs.cols(), 200);
  std::set<int> seen;
  for (int c = 0; c < 200; ++c) {
    const int i = static_cast<int>(obs(0, c)) - 100;
    ASSERT_GE(i, 0);
    ASSERT_LT(i, 3);
    seen.insert(i);
    EXPECT_EQ(obs(1, c), 200.0f + i);
    EXPECT_EQ(flight(0, c), i / 8.0f);
    EXPECT_EQ(flight(1, c), -i / 8.0f);
    EXPECT_EQ(alloc(1, c), 2000.0f + i);
  }
  EXPECT_EQ(seen.size(), 3u);  // 200 uniform draws over 3 miss one with probability 3 (2/3)^200
}

TEST(ExpertBuffer, SaveRestoreRoundTripOfAPartialBuffer) {
  ExpertBuffer a(kObs, kAlloc, kCapacity);
  a.Add(Samples(0, 2));
  a.Add(Samples(2, 1));
  checkpoint::ExpertState st;
  a.Save(&st);
  ASSERT_EQ(st.size(), 3);
  ASSERT_EQ(st.obs_size(), 9);

  ExpertBuffer b(kObs, kAlloc, kCapacity);
  b.Restore(st, "agent 0");
  EXPECT_EQ(b.size(), 3);
  EXPECT_FALSE(b.full());
  checkpoint::ExpertState back;
  b.Save(&back);
  for (int j = 0; j < 3; ++j) ExpectColumn(back, j, j);
  // The restored buffer goes on filling after the restored pairs.
  EXPECT_EQ(b.Add(Samples(3, 4)), 2);
  b.Save(&back);
  ASSERT_EQ(back.size(), 5);
  for (int j = 0; j < 5; ++j) ExpectColumn(back, j, j);

  // A buffer exactly as large as the state takes it and is full.
  ExpertBuffer exact(kObs, kAlloc, 3);
  exact.Restore(st, "agent 0");
  EXPECT_TRUE(exact.full());
}

TEST(ExpertBuffer, RestoreRefusesAStateThatDoesNotFitNamingIt) {
  ExpertBuffer big(kObs, kAlloc, 6);
  big.Add(Samples(0, 6));
  checkpoint::ExpertState six;
  big.Save(&six);

  ExpertBuffer b(kObs, kAlloc, kCapacity);
  std::string e = RestoreError(&b, six);  // 6 > capacity 5
  EXPECT_NE(e.find("agent 2"), std::string::npos) << e;
  EXPECT_NE(e.find("expert buffer of 6 samples"), std::string::npos) << e;
  EXPECT_NE(e.find("capacity 5"), std::string::npos) << e;
  EXPECT_EQ(b.size(), 0);

  ExpertBuffer three(kObs, kAlloc, 3);
  three.Add(Samples(0, 3));
  checkpoint::ExpertState st;
  three.Save(&st);
  auto broken = [&](auto edit) {
    checkpoint::ExpertState s = st;
    edit(&s);
    return s;
  };
  using S = checkpoint::ExpertState;
  EXPECT_NE(RestoreError(&b, broken([](S* s) { s->mutable_obs()->RemoveLast(); })), "");
  EXPECT_NE(RestoreError(&b, broken([](S* s) { s->mutable_flight()->Add(0.0f); })), "");
  EXPECT_NE(RestoreError(&b, broken([](S* s) { s->mutable_alloc()->RemoveLast(); })), "");
  EXPECT_NE(RestoreError(&b, broken([](S* s) { s->set_size(2); })), "");
  EXPECT_NE(RestoreError(&b, broken([](S* s) { s->set_size(-1); })), "");
  EXPECT_EQ(b.size(), 0);
  // Another observation width: 3 samples of obs 3 are 9 floats, not the 12 of obs 4.
  ExpertBuffer wider(kObs + 1, kAlloc, kCapacity);
  EXPECT_NE(RestoreError(&wider, st), "");
  EXPECT_EQ(RestoreError(&b, st), "");
  EXPECT_EQ(b.size(), 3);
}

}  // namespace
}  // namespace uavmec::rl
