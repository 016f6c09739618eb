// QoS of every uavmec endpoint, as named profiles in one place (docs/architecture.md "Topics and
// QoS"; the Cyclone facts behind each choice are in its "Cyclone facts the code relies on").
// Readers and writers get their topic's profile by default (see topics.h); pass another Qos only in
// tests.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <string_view>

namespace uavmec::transport {

// Owner of a dds_qos_t. Move-only.
class Qos {
 public:
  // An empty QoS (every policy unset, i.e. the DDS default). Throws std::bad_alloc.
  Qos();
  ~Qos();
  Qos(Qos&& other) noexcept;
  Qos& operator=(Qos&& other) noexcept;
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;

  dds_qos_t* get() const { return qos_; }

 private:
  dds_qos_t* qos_;
};

// `base` with this process's name (transport::ThisProcessName) as USER_DATA: every writer of the
// project carries it, so that a reader can name who wrote a contested stream (contest.h).
Qos AnnouncingThisProcess(const Qos& base);

// Automatic liveliness lease on the topics whose writers' death matters (Trajectory, UavState,
// status): a killed process is seen after ~0.3 s instead of the 7-10 s participant lease.
inline constexpr dds_duration_t kLivelinessLease = DDS_SECS(1);
// How long a reliable write may block on a full history (slow or unreachable reader) before it
// returns TIMEOUT and the sample is not sent.
inline constexpr dds_duration_t kMaxBlockingTime = DDS_SECS(1);

// Trajectory: the writer keeps the last few batches for retransmission; the reader keeps all it has
// not taken, bounded so a stalled learner pushes back on the workers (reliable + SAMPLE_REJECTED
// means re-delivery, not loss) instead of growing without limit.
inline constexpr int32_t kTrajectoryWriterDepth = 8;
inline constexpr int32_t kTrajectoryReaderMaxPerInstance = 32;
inline constexpr int32_t kTrajectoryReaderMaxSamples = 256;  // ~50 MB at the default sizes
// ExpertSamples: keep-all with limits, so the generator is throttled by the learner
// (back-pressure).
inline constexpr int32_t kExpertWriterMaxSamples = 16;
inline constexpr int32_t kExpertReaderMaxSamples = 64;
// UavState: the lockstep needs the latest position and, at most, the one before it. The reader
// keeps more, as the weights reader does (kWeightsReaderDepth): a peer's instance may also be
// written by a stranger, whose samples must not push the peer's out before they are taken.
inline constexpr int32_t kUavStateDepth = 2;
inline constexpr int32_t kUavStateReaderDepth = 8;
// A peer whose UavState is older than this raises requested_deadline_missed on the reader.
inline constexpr dds_duration_t kUavStateDeadline = DDS_SECS(1);

// Every profile below also pins the data representation to XCDR1 (plain CDR), writers and
// readers alike (docs/interop.md, "The settings that matter").

// RunInfo readers keep a few samples of the one (keyless) instance, so that a second writer's
// sample is seen beside the learner's (contest.h).
inline constexpr int32_t kRunInfoReaderDepth = 8;

// Reliable, keep-last kTrajectoryWriterDepth, automatic liveliness kLivelinessLease.
Qos TrajectoryWriterQos();
// Reliable, keep-all with kTrajectoryReader* resource limits, automatic liveliness
// kLivelinessLease.
Qos TrajectoryReaderQos();

// PolicyWeights history per uav: the version in use and the one after it.
inline constexpr int32_t kWeightsDepth = 2;
// Reliable, transient-local with durability-service keep-last 1 (what a late joiner gets),
// keep-last kWeightsDepth, and no autodispose on unregister: a dead learner's last weights stay
// readable (NOT_ALIVE_NO_WRITERS) instead of being disposed.
Qos WeightsWriterQos();
// The reader keeps more: it shares each uav's instance with whatever else writes it (a
// stranger's samples, dropped by the worker after the take), which must not push the learner's
// out of the cache before the worker takes them.
inline constexpr int32_t kWeightsReaderDepth = 8;
// Reliable, transient-local, keep-last kWeightsReaderDepth.
Qos WeightsReaderQos();

// Reliable, keep-all, at most kExpertWriterMaxSamples unacknowledged; a write blocks up to
// kMaxBlockingTime and then fails with TIMEOUT.
Qos ExpertWriterQos();
// Reliable, keep-all, at most kExpertReaderMaxSamples held.
Qos ExpertReaderQos();

// Reliable, keep-last kUavStateDepth (the reader kUavStateReaderDepth), automatic liveliness
// kLivelinessLease, deadline `deadline` (a writer's deadline must be <= its readers', so give both
// ends the same value).
Qos UavStateWriterQos(dds_duration_t deadline = kUavStateDeadline);
Qos UavStateReaderQos(dds_duration_t deadline = kUavStateDeadline);

// RunInfo: as weights (reliable, transient-local depth 1, no autodispose).
Qos RunInfoWriterQos();
Qos RunInfoReaderQos();

// LearnerStatus / WorkerStatus / ExpertStatus: best-effort, keep-last 1, automatic liveliness
// kLivelinessLease.
// Monitors must read them best-effort too (a reliable reader does not match a best-effort writer).
Qos StatusWriterQos();
Qos StatusReaderQos();

// A publisher or subscriber QoS placing its endpoints in the one partition `name`: a run's
// partition or one of its stream partitions. Throws std::invalid_argument unless
// IsValidPartitionName(name) or IsStreamPartitionName(name).
Qos PartitionQos(std::string_view name);

// True for a non-empty name of at most 64 letters, digits, '_', '-' and '.': no DDS partition
// wildcard characters ('*', '?', '[', ']', '\\'), so a run name never matches another run's.
bool IsValidPartitionName(std::string_view name);

// The partitions that keep a stream to those who use it (docs/architecture.md, "Who receives
// what"): a world's UavState in "<run>/g<group>", one UAV's PolicyWeights in "<run>/u<uav>". A
// run name has no '/', so no run's partition is another's stream partition, and "<run>/*" (the
// monitor's, the security grants') matches exactly this run's streams.
std::string GroupPartition(std::string_view run, int group);
std::string UavPartition(std::string_view run, int uav);
// True for "<valid run name>/g<digits>" or "<valid run name>/u<digits>".
bool IsStreamPartitionName(std::string_view name);

}  // namespace uavmec::transport
