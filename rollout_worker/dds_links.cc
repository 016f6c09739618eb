#include "rollout_worker/dds_links.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstring>

#include "process/process.h"
#include "sim/layout.h"
#include "transport/convert.h"

namespace uavmec::worker {
namespace {

constexpr dds_duration_t kMatchTimeout = DDS_SECS(10);
// The peers' own match of this worker's writer completes within milliseconds of ours; without
// this settle time the first slot-0 state is often lost to one of them.
constexpr dds_duration_t kMatchSettle = DDS_MSECS(300);

// Under run.on_contested STOP, after a Take: the samples are back with DDS before the throw.
void StopIfContested(const transport::ContestLedger& contests) {
  if (const std::string why = contests.StopBecause(); !why.empty()) {
    throw process::ExitError(process::kExitContested, why + " (run.on_contested STOP)");
  }
}

// Records `stream` contested and says so once.
void Contest(transport::ContestLedger* contests, const transport::Stream& stream) {
  if (!contests->MarkContested(stream)) return;
  spdlog::error("contested stream {}: {}", stream.Text(), contests->Describe(stream));
}

// Whether `writer` speaks for `stream` (the owner of `key`, or the one taking over from a gone
// owner), counted in `contests`; a second writer is an impostor, and a contest once it outlasts
// the grace.
template <typename Key>
bool FromOwner(transport::WriterOwnership<Key>* owners, const Key& key,
               const transport::Stream& stream, dds_entity_t reader, dds_instance_handle_t writer,
               transport::ContestLedger* contests) {
  const transport::Ownership owner = owners->Check(key, writer, reader);
  if (owner == transport::Ownership::kTakeover) contests->OwnerChanged(stream);
  const bool impostor = owner == transport::Ownership::kImpostor;
  contests->Count(stream, reader, writer, !impostor);
  if (impostor && contests->SecondWriter(stream)) Contest(contests, stream);
  return !impostor;
}

}  // namespace

DdsStateLink::DdsStateLink(const transport::RunSession& session, const std::string& run,
                           const sim::SimParams& params, const transport::RunDims& dims, int group,
                           int uav, process::OnceLog* logged, transport::ContestLedger* contests)
    : params_(params),
      dims_(dims),
      group_(group),
      uav_(uav),
      logged_(logged),
      contests_(contests),
      publisher_(session.participant(), transport::GroupPartition(run, group)),
      subscriber_(session.participant(), transport::GroupPartition(run, group)),
      reader_(subscriber_),
      writer_(publisher_) {}

void DdsStateLink::Send(std::uint32_t episode, std::uint32_t slot,
                        const std::vector<double>& positions) {
  uavmec_UavState s;
  transport::BindUavState(group_, uav_, episode, slot, positions, &s);
  writer_.Write(s);
}

void DdsStateLink::Receive(const std::function<void(const PeerState&)>& on_state) {
  reader_.Take([&](const uavmec_UavState& s, const dds_sample_info_t& info) {
    ++taken_;
    // The partition keeps other worlds out; a sample that claims another group anyway is a
    // stranger's, and this worker's own is not a peer's.
    if (s.group != static_cast<std::uint32_t>(group_) || s.uav == static_cast<std::uint32_t>(uav_))
      return;
    // Where the peer can be: its cell, or the area when UAVs fly freely.
    const sim::Bounds b =
        sim::FlightBounds(params_, static_cast<int>(std::min(s.uav, dims_.num_uavs - 1)));
    const transport::SampleCheck check =
        transport::CheckUavState(s, dims_, transport::Box{b.x0, b.x1, b.y0, b.y1});
    if (!check.ok()) {
      logged_->Warn("state " + std::to_string(s.uav) + transport::RejectCauseName(check.cause()),
                    "dropped UavState from uav " + std::to_string(s.uav) + ": " + check.message());
      return;
    }
    if (!FromOwner(&owner_, s.uav, transport::Stream{"UavState", group_, s.uav}, reader_.handle(),
                   info.publication_handle, contests_)) {
      logged_->Warn("state impostor " + std::to_string(s.uav),
                    "dropped UavState for uav " + std::to_string(s.uav) +
                        " from a second writer while the first is there");
      return;
    }
    on_state(PeerState{static_cast<int>(s.uav), s.episode, s.slot, s.positions._buffer});
  });
  StopIfContested(*contests_);
}

void DdsStateLink::WaitForData(std::int64_t timeout_ns) { reader_.WaitForData(timeout_ns); }

void DdsStateLink::WaitForPeers(std::uint32_t peers) {
  if (!writer_.WaitForMatch(kMatchTimeout, peers) || !reader_.WaitForMatch(kMatchTimeout, peers)) {
    spdlog::warn("only {} / {} of the {} peer workers matched after {} s; starting anyway",
                 writer_.MatchedReaders(), reader_.MatchedWriters(), peers,
                 kMatchTimeout / DDS_NSECS_IN_SEC);
  }
  dds_sleepfor(kMatchSettle);
}

DdsLearnerLink::DdsLearnerLink(const transport::RunSession& session, const config::RunConfig& cfg,
                               const transport::RunDims& dims, const std::string& run, int group,
                               int uav, process::OnceLog* logged,
                               transport::ContestLedger* contests)
    : cfg_(cfg),
      dims_(dims),
      run_(run),
      group_(group),
      uav_(uav),
      logged_(logged),
      contests_(contests),
      process_id_(transport::ProcessId("worker")),
      run_info_reader_(session.subscriber()),
      weights_subscriber_(session.participant(), transport::UavPartition(run, uav)),
      weights_reader_(weights_subscriber_),
      trajectory_writer_(session.publisher()),
      status_writer_(session.publisher()),
      watch_(session) {}

LearnerInfo DdsLearnerLink::LearnerOf(const uavmec_RunInfo& info) {
  return LearnerInfo{std::string(info.learner_id), info.resumed_version};
}

// A learner that passes the checks (protocol, dimensions, this worker's config) is one this
// worker may follow once its own is gone.
void DdsLearnerLink::TakeLearners(
    const std::function<void(std::uint64_t, const LearnerInfo&)>& on_learner) {
  run_info_reader_.Take([&](const uavmec_RunInfo& info, const dds_sample_info_t& sample) {
    const transport::Stream stream{"RunInfo"};
    const auto [first, fresh] = first_run_info_.try_emplace(info.incarnation, info);
    const bool forged = !fresh && !transport::SameRunInfo(first->second, info);
    contests_->Count(stream, run_info_reader_.handle(), sample.publication_handle, !forged);
    if (forged) {
      Contest(contests_, stream);
      return;
    }
    if (announced_.count(info.incarnation)) return;
    std::string why;
    if (info.protocol_version != uavmec_kProtocolVersion) {
      why = "protocol version " + std::to_string(info.protocol_version);
    } else if (const auto check = transport::CheckRunInfo(info); !check.ok()) {
      why = check.message();
    } else if (transport::RunDims::FromRunInfo(info).obs_dim != dims_.obs_dim ||
               info.num_uavs != dims_.num_uavs || info.actor_kind != dims_.actor_kind ||
               info.flight_params != dims_.flight_params ||
               info.alloc_params != dims_.alloc_params) {
      why = "dimensions differ from this run's";
    } else {
      why = transport::ConfigMismatch(cfg_, info);
    }
    if (!why.empty()) {
      logged_->Warn("runinfo " + transport::IncarnationText(info.incarnation),
                    "ignoring the RunInfo of learner " + std::string(info.learner_id) + " (" +
                        transport::IncarnationText(info.incarnation) + "): " + why);
      return;
    }
    announced_.insert(info.incarnation);
    on_learner(info.incarnation, LearnerOf(info));
  });
  StopIfContested(*contests_);
}

// Each sample is validated in full before anything held is touched.
void DdsLearnerLink::TakeWeights(
    std::uint64_t followed,
    const std::function<void(std::uint64_t, rl::ActorWeights)>& on_weights) {
  weights_reader_.Take([&](const uavmec_PolicyWeights& w, const dds_sample_info_t& info) {
    ++weights_taken_;
    if (w.uav != static_cast<std::uint32_t>(uav_)) return;  // a stranger's, in this partition
    const transport::SampleCheck check = transport::CheckPolicyWeights(w, dims_);
    if (!check.ok()) {
      logged_->Warn(std::string("weights ") + transport::RejectCauseName(check.cause()),
                    "dropped PolicyWeights v" + std::to_string(w.version) + ": " + check.message());
      return;
    }
    if (w.incarnation == followed) {
      if (!FromOwner(&weights_owner_, w.incarnation, transport::Stream{"PolicyWeights", -1, uav_},
                     weights_reader_.handle(), info.publication_handle, contests_)) {
        logged_->Warn("weights impostor", "dropped PolicyWeights v" + std::to_string(w.version) +
                                              " from a second writer claiming the learner " +
                                              transport::IncarnationText(w.incarnation) +
                                              " while its own writer is there");
        return;
      }
    }
    on_weights(w.incarnation, transport::ToWeights(w));
  });
  StopIfContested(*contests_);
}

void DdsLearnerLink::WaitForWeights(std::int64_t timeout_ns) {
  weights_reader_.WaitForData(timeout_ns);
}

bool DdsLearnerLink::MissesThisWorker() const {
  return watch_.Missing(static_cast<std::uint32_t>(group_), static_cast<std::uint32_t>(uav_),
                        dims_.num_uavs);
}

void DdsLearnerLink::WaitForLearnerReader() {
  if (!trajectory_writer_.WaitForMatch(kMatchTimeout)) {
    spdlog::warn("no Trajectory reader (learner) matched after {} s; starting anyway",
                 kMatchTimeout / DDS_NSECS_IN_SEC);
  }
}

bool DdsLearnerLink::TrySend(const rl::Trajectory& t) {
  uavmec_Trajectory s;
  transport::TrajectoryScratch keep;
  transport::BindTrajectory(t, run_, &keep, &s);
  return trajectory_writer_.TryWrite(s);
}

void DdsLearnerLink::PublishStatus(const WorkerReport& r) {
  uavmec_WorkerStatus s;
  std::memset(&s, 0, sizeof s);
  transport::CopyString(s.process_id, sizeof s.process_id, process_id_);
  transport::CopyString(s.run_id, sizeof s.run_id, run_);
  s.group = group_;
  s.uav = uav_;
  s.episode = r.episode;
  s.version = static_cast<std::uint32_t>(r.version);
  s.timeouts = static_cast<std::uint32_t>(r.timeouts);
  s.batches = static_cast<std::uint32_t>(r.batches);
  s.incarnation = r.incarnation;
  transport::CopyString(s.waiting_for, sizeof s.waiting_for, r.waiting_for);
  transport::CopyString(s.contested, sizeof s.contested, contests_->ContestedList());
  status_writer_.Write(s);
}

}  // namespace uavmec::worker
