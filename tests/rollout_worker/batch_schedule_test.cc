// The worker's batch rules by hand.
#include "rollout_worker/batch_schedule.h"

#include <gtest/gtest.h>

namespace uavmec::worker {
namespace {

TEST(BatchSchedule, SyncBatchBPlaysWithVersionBMinusTheLag) {
  EXPECT_EQ(VersionForNextBatch(-1, 0), 0);
  EXPECT_EQ(VersionForNextBatch(4, 0), 5);
  EXPECT_EQ(VersionForNextBatch(4, 1), 4);
  EXPECT_EQ(VersionForNextBatch(-1, 1), 0);  // never below 0
  EXPECT_EQ(VersionForNextBatch(0, 1), 0);
}

TEST(BatchSchedule, SyncNextBatchFollowsTheLastUnlessFresh) {
  EXPECT_EQ(NextSyncBatch(4, 5, false), 5);
  EXPECT_EQ(NextSyncBatch(4, 4, false), 5);  // lag 1: batch 5 with version 4
  EXPECT_EQ(NextSyncBatch(4, 9, false), 9);  // the learner moved on past this worker
  EXPECT_EQ(NextSyncBatch(-1, 7, true), 7);  // a (re)started worker: the learner's version
  EXPECT_EQ(NextSyncBatch(12, 7, true), 7);  // a new learner resumed from an older checkpoint
}

TEST(BatchSchedule, AsyncCountRestartsWithEachVersion) {
  AsyncBatchCounter c;
  EXPECT_EQ(c.Next(0), 0);
  EXPECT_EQ(c.Next(0), 1);
  EXPECT_EQ(c.Next(0), 2);
  EXPECT_EQ(c.Next(3), 0);
  EXPECT_EQ(c.Next(3), 1);
  EXPECT_EQ(c.Next(0), 0);
}

}  // namespace
}  // namespace uavmec::worker
