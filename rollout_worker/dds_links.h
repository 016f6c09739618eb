// The rollout worker's two ports over DDS (worker.h's StateLink and LearnerLink): every inbound
// sample validated against the run's dimensions and taken only from the writer that owns its
// stream (transport/ownership.h), so the batch loop sees only what it may use. A stream with two
// writers at once is recorded in the worker's ContestLedger (transport/contest.h); under
// run.on_contested STOP the link then throws ExitError(kExitContested) naming both writers.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <string>

#include "config.pb.h"
#include "process/once_log.h"
#include "rollout_worker/learner_link.h"
#include "rollout_worker/position_exchange.h"
#include "sim/params.h"
#include "transport/contest.h"
#include "transport/endpoint.h"
#include "transport/ownership.h"
#include "transport/run_member.h"
#include "transport/validate.h"

namespace uavmec::worker {

// UavState over DDS for the position exchange: this worker's world (group) only, each state
// validated against the run's dimensions and the sender's sub-area, and from the sender's own
// writer while that writer is alive.
class DdsStateLink : public StateLink {
 public:
  // The link's endpoints live in the world's own partition (transport::GroupPartition), so the
  // states of other worlds never reach this process.
  DdsStateLink(const transport::RunSession& session, const std::string& run,
               const sim::SimParams& params, const transport::RunDims& dims, int group, int uav,
               process::OnceLog* logged, transport::ContestLedger* contests);
  void Send(std::uint32_t episode, std::uint32_t slot,
            const std::vector<double>& positions) override;
  void Receive(const std::function<void(const PeerState&)>& on_state) override;
  void WaitForData(std::int64_t timeout_ns) override;
  // Waits until `peers` other workers match in both directions (a reader drops what a writer
  // sends before the reader has matched it, even when the writer already sees the reader).
  void WaitForPeers(std::uint32_t peers) override;
  // Samples the reader gave this process, before any check: what the network delivered here.
  std::int64_t samples_taken() const { return taken_; }

 private:
  const sim::SimParams params_;
  const transport::RunDims dims_;
  const int group_, uav_;
  process::OnceLog* logged_;            // the worker's, outlives the link
  transport::ContestLedger* contests_;  // the worker's, outlives the link
  transport::Publisher publisher_;      // in GroupPartition
  transport::Subscriber subscriber_;    // in GroupPartition
  transport::Reader<uavmec_UavState> reader_;
  transport::WriterOwnership<std::uint32_t> owner_;  // by peer uav
  transport::Writer<uavmec_UavState> writer_;
  std::int64_t taken_ = 0;
};

// RunInfo, PolicyWeights and LearnerStatus in; Trajectory and WorkerStatus out.
class DdsLearnerLink : public LearnerLink {
 public:
  // `cfg` is the worker's config with the learner's choices applied: another learner's RunInfo is
  // accepted only if it agrees with it (transport::ConfigMismatch) and with `dims`.
  DdsLearnerLink(const transport::RunSession& session, const config::RunConfig& cfg,
                 const transport::RunDims& dims, const std::string& run, int group, int uav,
                 process::OnceLog* logged, transport::ContestLedger* contests);

  void TakeLearners(
      const std::function<void(std::uint64_t, const LearnerInfo&)>& on_learner) override;
  void TakeWeights(std::uint64_t followed,
                   const std::function<void(std::uint64_t, rl::ActorWeights)>& on_weights) override;
  void WaitForWeights(std::int64_t timeout_ns) override;
  void Follow(std::uint64_t incarnation) override { watch_.Follow(incarnation); }
  void PollStatus() override { watch_.Poll(); }
  bool Finished() const override { return watch_.finished(); }
  bool Alive(std::uint64_t incarnation) const override { return watch_.Alive(incarnation); }
  double SilentFor() const override { return watch_.SilentFor(); }
  void Rearm() override { watch_.Rearm(); }
  std::int64_t WaitingBatch() const override { return watch_.waiting_batch(); }
  bool MissesThisWorker() const override;
  void WaitForLearnerReader() override;
  bool TrySend(const rl::Trajectory& trajectory) override;
  void PublishStatus(const WorkerReport& report) override;
  // Weights samples the reader gave this process, before any check (its UAV's partition only).
  std::int64_t weights_taken() const { return weights_taken_; }

  // The learner of a RunInfo as the follower keeps it.
  static LearnerInfo LearnerOf(const uavmec_RunInfo& info);

 private:
  const config::RunConfig cfg_;
  const transport::RunDims dims_;
  const std::string run_;
  const int group_, uav_;
  process::OnceLog* logged_;            // the worker's, outlives the link
  transport::ContestLedger* contests_;  // the worker's, outlives the link
  const std::string process_id_;
  transport::Reader<uavmec_RunInfo> run_info_reader_;
  transport::Subscriber weights_subscriber_;  // in this UAV's UavPartition
  transport::Reader<uavmec_PolicyWeights> weights_reader_;
  transport::WriterOwnership<std::uint64_t> weights_owner_;  // by learner incarnation
  transport::Writer<uavmec_Trajectory> trajectory_writer_;
  transport::Writer<uavmec_WorkerStatus> status_writer_;
  transport::LearnerWatch watch_;
  std::set<std::uint64_t> announced_;  // incarnations handed to the worker
  // The first RunInfo heard of each incarnation: another with other contents is a forgery of one.
  std::map<std::uint64_t, uavmec_RunInfo> first_run_info_;
  std::int64_t weights_taken_ = 0;
};

}  // namespace uavmec::worker
