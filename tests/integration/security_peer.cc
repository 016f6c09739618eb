// uavmec_security_peer: an outsider for the DDS Security tests. It joins a run's partition with
// whatever CYCLONEDDS_URI and UAVMEC_DDS_* say (no credentials, another CA's, a worker's),
// listens to every topic of the run, tries to write the learner's topics and floods what it may
// write with forged samples, then prints what it heard and what was refused, one fact a line:
//   participant: created | participant: refused: <message>
//   writer TOPIC: created | writer TOPIC: refused: <message>
//   reader TOPIC: created | reader TOPIC: refused: <message>
//   heard participants N publications M
//   heard TOPIC K samples
//   wrote TOPIC K samples
//   uavmec_security_peer [--run R] [--domain D] [--seconds S] [--marker TEXT]
// --marker is put into every string the forged samples carry (the capture test looks for it).
#include <dds/dds.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "transport/check.h"
#include "transport/endpoint.h"
#include "transport/entity.h"
#include "transport/sequence.h"

namespace {

using namespace uavmec;
using transport::DdsError;

// The peer's own writers: their samples reach its own readers and are not counted.
std::set<dds_instance_handle_t> own_writers;

template <typename T>
std::unique_ptr<transport::Reader<T>> TryReader(const transport::Subscriber& sub) {
  const char* name = transport::TopicTraits<T>::kName;
  try {
    auto r = std::make_unique<transport::Reader<T>>(sub);
    std::printf("reader %s: created\n", name);
    return r;
  } catch (const DdsError& e) {
    std::printf("reader %s: refused: %s\n", name, e.what());
    return nullptr;
  }
}

template <typename T>
std::unique_ptr<transport::Writer<T>> TryWriter(const transport::Publisher& pub) {
  const char* name = transport::TopicTraits<T>::kName;
  try {
    auto w = std::make_unique<transport::Writer<T>>(pub);
    dds_instance_handle_t handle = 0;
    transport::Check(dds_get_instance_handle(w->handle(), &handle), "dds_get_instance_handle");
    own_writers.insert(handle);
    std::printf("writer %s: created\n", name);
    return w;
  } catch (const DdsError& e) {
    std::printf("writer %s: refused: %s\n", name, e.what());
    return nullptr;
  }
}

template <typename T>
struct Listen {
  std::unique_ptr<transport::Reader<T>> reader;
  long samples = 0;
  void Poll() {
    if (!reader) return;
    reader->Take([this](const T&, const dds_sample_info_t& info) {
      if (own_writers.count(info.publication_handle) == 0) ++samples;
    });
  }
  void Print() const {
    if (reader) std::printf("heard %s %ld samples\n", transport::TopicTraits<T>::kName, samples);
  }
};

// Writes `sample` if the writer exists; a refused or timed-out write is not counted.
template <typename T>
void Send(const std::unique_ptr<transport::Writer<T>>& w, const T& sample, long* count) {
  if (!w) return;
  try {
    if (w->TryWrite(sample)) ++*count;
  } catch (const DdsError&) {
  }
}

void CopyName(char* dst, const std::string& text) { std::snprintf(dst, 65, "%s", text.c_str()); }

}  // namespace

int main(int argc, char** argv) {
  std::string run = "security-peer", marker = "uavmec-peer-marker";
  int domain = 0;
  double seconds = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--run")
      run = argv[i + 1];
    else if (flag == "--domain")
      domain = std::atoi(argv[i + 1]);
    else if (flag == "--seconds")
      seconds = std::atof(argv[i + 1]);
    else if (flag == "--marker")
      marker = argv[i + 1];
    else {
      std::fprintf(stderr, "uavmec_security_peer: unknown flag %s\n", argv[i]);
      return 2;
    }
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  std::optional<transport::RunSession> session;
  try {
    session.emplace(run, domain);
    std::printf("participant: created\n");
  } catch (const DdsError& e) {
    std::printf("participant: refused: %s\n", e.what());
    return 2;
  }
  const auto& pub = session->publisher();
  const auto& sub = session->subscriber();
  // The streams kept to their users (each UAV's weights, each world's states) in partitions of
  // their own: the peer reads them all and writes into them as a worker or the learner would.
  const transport::Subscriber streams(session->participant(), transport::RunAndStreams{run});
  std::vector<transport::Publisher> uav_publishers;
  uav_publishers.reserve(4);
  for (int u = 0; u < 4; ++u) {
    uav_publishers.emplace_back(session->participant(), transport::UavPartition(run, u));
  }
  const transport::Publisher group0(session->participant(), transport::GroupPartition(run, 0));
  Listen<uavmec_RunInfo> run_info{TryReader<uavmec_RunInfo>(sub)};
  Listen<uavmec_PolicyWeights> weights{TryReader<uavmec_PolicyWeights>(streams)};
  Listen<uavmec_LearnerStatus> learner_status{TryReader<uavmec_LearnerStatus>(sub)};
  Listen<uavmec_WorkerStatus> worker_status{TryReader<uavmec_WorkerStatus>(sub)};
  Listen<uavmec_ExpertStatus> expert_status{TryReader<uavmec_ExpertStatus>(sub)};
  Listen<uavmec_Trajectory> trajectories{TryReader<uavmec_Trajectory>(sub)};
  Listen<uavmec_UavState> states{TryReader<uavmec_UavState>(streams)};
  std::vector<std::unique_ptr<transport::Writer<uavmec_PolicyWeights>>> weights_writers;
  for (const auto& uav_publisher : uav_publishers) {
    weights_writers.push_back(TryWriter<uavmec_PolicyWeights>(uav_publisher));
  }
  auto run_info_writer = TryWriter<uavmec_RunInfo>(pub);
  auto status_writer = TryWriter<uavmec_LearnerStatus>(pub);
  auto expert_status_writer = TryWriter<uavmec_ExpertStatus>(pub);
  auto trajectory_writer = TryWriter<uavmec_Trajectory>(pub);
  auto state_writer = TryWriter<uavmec_UavState>(group0);

  // Discovery as DDS itself reports it: a participant or writer that authenticated, or any
  // other on an unsecured domain.
  const dds_entity_t participant = session->participant().handle();
  const dds_entity_t participants_reader = transport::Check(
      dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr),
      "dds_create_reader(DCPSParticipant)");
  const dds_entity_t publications_reader = transport::Check(
      dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
      "dds_create_reader(DCPSPublication)");
  dds_guid_t own;
  transport::Check(dds_get_guid(participant, &own), "dds_get_guid");
  std::set<std::string> remote_participants, remote_publications;
  auto guid_text = [](const unsigned char* v, size_t n) { return std::string(v, v + n); };

  // Forged samples: the learner's topics claim a far-future version, the run's trajectory streams
  // are claimed for every uav; a process that received one would count or log it.
  std::vector<float> params(64, 0.25f);
  std::vector<std::uint32_t> shape = {8, 8};
  uavmec_PolicyWeights w;
  std::memset(&w, 0, sizeof w);
  w.version = 1000000;
  w.incarnation = 0x5eed;
  transport::BindSequence(&w.flight_shape, shape, uavmec_kMaxLayerDims, "flight_shape");
  transport::BindSequence(&w.flight_params, params, uavmec_kMaxActorParams, "flight_params");
  uavmec_RunInfo info;
  std::memset(&info, 0, sizeof info);
  info.incarnation = 0x5eed;
  CopyName(info.learner_id, marker);
  uavmec_LearnerStatus status;
  std::memset(&status, 0, sizeof status);
  CopyName(status.process_id, marker);
  status.incarnation = 0x5eed;
  status.finished = true;
  uavmec_ExpertStatus expert;
  std::memset(&expert, 0, sizeof expert);
  CopyName(expert.process_id, marker);
  CopyName(expert.run_id, marker);
  uavmec_Trajectory t;
  std::memset(&t, 0, sizeof t);
  CopyName(t.run_id, marker);

  uavmec_UavState state;
  std::memset(&state, 0, sizeof state);
  long wrote_weights = 0, wrote_info = 0, wrote_status = 0, wrote_trajectories = 0,
       wrote_states = 0, wrote_expert_status = 0;
  const dds_time_t end = dds_time() + static_cast<dds_duration_t>(seconds * 1e9);
  for (std::uint32_t round = 0; dds_time() < end; ++round) {
    for (std::uint32_t u = 0; u < 4; ++u) {
      w.uav = u;
      Send(weights_writers[u], w, &wrote_weights);
      t.uav = u;
      t.fragment_seq = round;
      Send(trajectory_writer, t, &wrote_trajectories);
      state.uav = u;
      Send(state_writer, state, &wrote_states);
    }
    Send(run_info_writer, info, &wrote_info);
    Send(status_writer, status, &wrote_status);
    Send(expert_status_writer, expert, &wrote_expert_status);
    run_info.Poll();
    weights.Poll();
    learner_status.Poll();
    worker_status.Poll();
    expert_status.Poll();
    trajectories.Poll();
    states.Poll();
    void* samples[16] = {};
    dds_sample_info_t infos[16];
    for (int n; (n = dds_take(participants_reader, samples, infos, 16, 16)) > 0;) {
      for (int i = 0; i < n; ++i) {
        const auto* p = static_cast<const dds_builtintopic_participant_t*>(samples[i]);
        if (infos[i].valid_data && std::memcmp(p->key.v, own.v, 12) != 0)
          remote_participants.insert(guid_text(p->key.v, 16));
      }
      dds_return_loan(participants_reader, samples, n);
    }
    for (int n; (n = dds_take(publications_reader, samples, infos, 16, 16)) > 0;) {
      for (int i = 0; i < n; ++i) {
        const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
        if (infos[i].valid_data && std::memcmp(e->participant_key.v, own.v, 12) != 0)
          remote_publications.insert(std::string(e->topic_name) + "/" + guid_text(e->key.v, 16));
      }
      dds_return_loan(publications_reader, samples, n);
    }
    dds_sleepfor(DDS_MSECS(100));
  }
  std::printf("heard participants %zu publications %zu\n", remote_participants.size(),
              remote_publications.size());
  run_info.Print();
  weights.Print();
  learner_status.Print();
  worker_status.Print();
  expert_status.Print();
  trajectories.Print();
  states.Print();
  if (weights_writers[0]) std::printf("wrote PolicyWeights %ld samples\n", wrote_weights);
  if (run_info_writer) std::printf("wrote RunInfo %ld samples\n", wrote_info);
  if (status_writer) std::printf("wrote LearnerStatus %ld samples\n", wrote_status);
  if (expert_status_writer) {
    std::printf("wrote ExpertStatus %ld samples\n", wrote_expert_status);
  }
  if (trajectory_writer) std::printf("wrote Trajectory %ld samples\n", wrote_trajectories);
  if (state_writer) std::printf("wrote UavState %ld samples\n", wrote_states);
  return 0;
}
