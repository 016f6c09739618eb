// Which batch a rollout worker plays next and with which weights (docs/architecture.md, "The
// batch and version protocol"): plain rules, unit-tested by hand.
#pragma once

#include <algorithm>
#include <cstdint>

namespace uavmec::worker {

// Sync mode: batch b is played with weights version max(0, b - sync_lag), so the batch after
// `played_batch` needs this version.
inline std::int64_t VersionForNextBatch(std::int64_t played_batch, int sync_lag) {
  return std::max<std::int64_t>(0, played_batch + 1 - sync_lag);
}

// Sync mode: the batch to play with weights `version` in use. The learner consumes batch v at
// version v, so a (re)started worker (nothing played yet) or one whose learner was replaced
// plays batch `version` (the learner keeps no older weights); otherwise the batch after the last.
inline std::int64_t NextSyncBatch(std::int64_t played_batch, std::int64_t version, bool fresh) {
  return fresh ? version : std::max(played_batch + 1, version);
}

// Async mode: batch k of weights version v is the k-th played with it; the count restarts at 0
// whenever the version changes.
class AsyncBatchCounter {
 public:
  // The index of the next batch played with `version`.
  int Next(std::int64_t version) {
    if (version != version_) {
      version_ = version;
      k_ = 0;
    }
    return k_++;
  }

 private:
  std::int64_t version_ = -1;
  int k_ = 0;
};

}  // namespace uavmec::worker
