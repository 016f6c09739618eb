// uavmec_fastdds_subscriber: a run read by another vendor's DDS. Built with eProsima Fast DDS 2.9
// from the unmodified idl/uavmec.idl (fastddsgen, at build time) and nothing of ours, as an
// outsider would build it; it joins a run's partitions, reads every topic and writes what it saw
// as one JSON object (docs/interop.md says which settings matter and why).
//
//   uavmec_fastdds_subscriber --profile deploy/dds/fastdds_loopback.xml --run R --domain D
//       --out seen.json [--until-finished] [--timeout S] [--announce-type-information]
//
// --announce-type-information registers the generated type objects and leaves Fast DDS's default
// of announcing them: what an outsider gets from fastddsgen -typeobject, which Cyclone 0.10
// refuses (the subscriber then reads nothing; tests/interop shows it).
// Exit 0 once every topic was read at least once, 1 if some topic never was (the JSON names it),
// 2 on bad arguments or a DDS entity that cannot be created.
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "uavmecPubSubTypes.h"
#include "uavmecTypeObject.h"

namespace {

namespace dds = eprosima::fastdds::dds;
using nlohmann::json;

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

// FNV-1a 64 over the bits of each float, in order: the hash the test recomputes from the
// learner's checkpoint (equal hashes mean bit-identical weights).
std::uint64_t HashFloats(std::uint64_t h, const std::vector<float>& v) {
  for (float f : v) {
    std::uint32_t bits;
    std::memcpy(&bits, &f, sizeof bits);
    h = (h ^ bits) * 1099511628211ULL;
  }
  return h;
}
constexpr std::uint64_t kFnvOffset = 1469598103934665603ULL;

// The reader QoS of each kind of topic, against the writers' QoS of common/transport/qos.cc: what
// a reader must request to be matched (requested <= offered) and to get the latest values of a
// transient-local topic.
enum class Kind {
  // RunInfo, PolicyWeights: reliable, transient-local, so a late reader gets the latest.
  kLatestValue,
  // Trajectory, ExpertSamples: reliable, so that every batch and every expert set is counted
  // (their writers then wait for this reader's acknowledgements too, as for the learner's; it
  // takes every 20 ms and keeps 64 per instance, so it acknowledges at once).
  kCounted,
  // UavState (a sample per slot, whose count says nothing), LearnerStatus, WorkerStatus (their
  // writers are best-effort): best-effort, the latest few.
  kLatest,
};

// A reader of one topic: takes what arrived and hands each valid sample to its handler.
class TopicReader {
 public:
  virtual ~TopicReader() = default;
  virtual const std::string& name() const = 0;
  virtual void TakeAll() = 0;
  virtual std::int64_t samples() const = 0;
  // Writers this reader was ever matched with, as Fast DDS sees it.
  virtual std::int32_t matched_writers() const = 0;
};

template <typename PubSubType>
class TypedReader : public TopicReader {
 public:
  using Sample = typename PubSubType::type;
  using Handler = std::function<void(const Sample&)>;

  TypedReader(dds::DomainParticipant* participant, dds::Subscriber* subscriber,
              const std::string& topic_name, Kind kind, bool announce_types, Handler handler)
      : name_(topic_name), handler_(std::move(handler)) {
    dds::TypeSupport type(new PubSubType());
    // No type information or type object in discovery: Fast DDS 2.9 announces the pre-1.3 XTypes
    // form, which Cyclone 0.10 finds invalid, and it then drops the whole endpoint announcement
    // ("invalid parameter list ... pid 75 (TYPE_INFORMATION) invalid"), so nothing matches
    // (docs/interop.md). Without it Cyclone matches by type name, as with a peer without XTypes.
    type->auto_fill_type_information(announce_types);
    type->auto_fill_type_object(announce_types);
    if (type.register_type(participant) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("cannot register type " + type.get_type_name());
    }
    topic_ = participant->create_topic(topic_name, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    if (topic_ == nullptr) throw std::runtime_error("cannot create topic " + topic_name);
    dds::DataReaderQos qos;
    // The profile's reader settings (history memory policy) first, then the topic's contract.
    if (subscriber->get_datareader_qos_from_profile("uavmec_reader", qos) !=
        eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("the profile has no data_reader 'uavmec_reader'");
    }
    qos.reliability().kind =
        kind == Kind::kLatest ? dds::BEST_EFFORT_RELIABILITY_QOS : dds::RELIABLE_RELIABILITY_QOS;
    qos.durability().kind = kind == Kind::kLatestValue ? dds::TRANSIENT_LOCAL_DURABILITY_QOS
                                                       : dds::VOLATILE_DURABILITY_QOS;
    qos.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = kind == Kind::kLatestValue ? 8 : kind == Kind::kCounted ? 64 : 4;
    // Plain CDR (XCDR1) is all this build reads. Fast DDS 2.9 leaves this out of its
    // announcement, and none announced means XCDR1, so Cyclone keeps a writer that offers only
    // XCDR2 unmatched instead of sending what this build cannot decode.
    qos.type_consistency().representation.m_value = {dds::XCDR_DATA_REPRESENTATION};
    reader_ = subscriber->create_datareader(topic_, qos);
    if (reader_ == nullptr) throw std::runtime_error("cannot create a reader of " + topic_name);
  }

  const std::string& name() const override { return name_; }
  std::int64_t samples() const override { return samples_; }
  std::int32_t matched_writers() const override {
    dds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return status.total_count;
  }

  void TakeAll() override {
    Sample sample;
    dds::SampleInfo info;
    while (reader_->take_next_sample(&sample, &info) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      ++samples_;
      handler_(sample);
    }
  }

 private:
  std::string name_;
  Handler handler_;
  dds::Topic* topic_ = nullptr;
  dds::DataReader* reader_ = nullptr;
  std::int64_t samples_ = 0;
};

// Every topic's reader, in one subscriber: a topic more is one Add.
struct Readers {
  dds::DomainParticipant* participant;
  dds::Subscriber* subscriber;
  bool announce_types;
  std::vector<std::unique_ptr<TopicReader>> all;

  template <typename PubSubType>
  void Add(const std::string& topic_name, Kind kind,
           typename TypedReader<PubSubType>::Handler handler) {
    all.push_back(std::make_unique<TypedReader<PubSubType>>(
        participant, subscriber, topic_name, kind, announce_types, std::move(handler)));
  }
};

// What the run's samples said, by topic.
struct Seen {
  json run_info = json::object();
  std::uint32_t learner_version = 0, learner_episodes = 0;
  bool learner_finished = false;
  std::uint64_t learner_incarnation = 0;
  struct Weights {
    std::uint32_t version = 0;
    std::uint64_t incarnation = 0, hash = 0;
    std::size_t flight_params = 0, alloc_params = 0;
  };
  std::map<std::uint32_t, Weights> weights;  // by uav: the newest version
  std::map<std::string, std::pair<std::uint32_t, std::uint32_t>> workers;  // batches, version
  std::map<std::string, std::pair<std::uint32_t, std::string>> experts;    // batches, state
  // Trajectory by sender "group/uav": the distinct fragment_seq seen (a re-sent batch counts once)
  // and the UAV-episodes they hold (replicas each).
  struct Sender {
    std::set<std::uint32_t> fragments;
    std::int64_t uav_episodes = 0;
  };
  std::map<std::string, Sender> trajectory_senders;
  std::uint32_t trajectory_max_version = 0;
  std::int64_t trajectory_inconsistent = 0;
  std::set<std::string> state_senders;
  std::uint32_t state_max_slot = 0;
  std::int64_t state_inconsistent = 0;
  // ExpertSamples by uav: the distinct seq seen and the pairs they hold.
  std::map<std::uint32_t, std::pair<std::set<std::uint32_t>, std::int64_t>> expert;
  std::int64_t expert_inconsistent = 0;
};

std::string SenderKey(std::uint32_t group, std::uint32_t uav) {
  return std::to_string(group) + "/" + std::to_string(uav);
}

int Run(int argc, char** argv) {
  std::string profile, run, out;
  int domain = -1;
  double timeout_s = 120;
  bool until_finished = false, announce_types = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    // The whole value as a number, or an error naming the option.
    auto number = [&](auto parse) {
      const std::string v = value();
      std::size_t used = 0;
      try {
        const auto n = parse(v, &used);
        if (used == v.size()) return n;
      } catch (const std::exception&) {
      }
      throw std::invalid_argument(a + ": '" + v + "' is not a number");
    };
    if (a == "--profile") {
      profile = value();
    } else if (a == "--run") {
      run = value();
    } else if (a == "--domain") {
      domain = number([](const std::string& v, std::size_t* used) { return std::stoi(v, used); });
    } else if (a == "--out") {
      out = value();
    } else if (a == "--timeout") {
      timeout_s =
          number([](const std::string& v, std::size_t* used) { return std::stod(v, used); });
    } else if (a == "--until-finished") {
      until_finished = true;
    } else if (a == "--announce-type-information") {
      announce_types = true;
    } else {
      throw std::invalid_argument("unknown argument '" + a + "'");
    }
  }
  if (profile.empty() || run.empty() || out.empty() || domain < 0 || domain > 232 ||
      !(timeout_s > 0)) {
    throw std::invalid_argument(
        "usage: uavmec_fastdds_subscriber --profile FASTDDS.xml --run NAME --domain 0-232 "
        "--out FILE.json [--until-finished] [--timeout S > 0] [--announce-type-information]");
  }
  if (announce_types) registeruavmecTypes();

  auto* factory = dds::DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_file(profile) !=
      eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("cannot load the Fast DDS profile " + profile);
  }
  dds::DomainParticipant* participant = factory->create_participant_with_profile(
      static_cast<dds::DomainId_t>(domain), "uavmec_participant");
  if (participant == nullptr) {
    throw std::runtime_error("cannot create a participant from profile 'uavmec_participant' of " +
                             profile);
  }
  // The run's own partition and every stream partition of it ("<run>/g<group>" for UavState,
  // "<run>/u<uav>" for PolicyWeights): a wildcard that matches this run's streams only, as a run
  // name has no '/'.
  dds::SubscriberQos sub_qos = dds::SUBSCRIBER_QOS_DEFAULT;
  sub_qos.partition().push_back(run.c_str());
  sub_qos.partition().push_back((run + "/*").c_str());
  dds::Subscriber* subscriber = participant->create_subscriber(sub_qos);
  if (subscriber == nullptr) throw std::runtime_error("cannot create the subscriber");

  Seen seen;
  Readers readers{participant, subscriber, announce_types, {}};
  // One Add per topic: its type, its name, its kind of QoS and what to keep of a sample.
  readers.Add<uavmec::RunInfoPubSubType>(
      "RunInfo", Kind::kLatestValue, [&](const uavmec::RunInfo& s) {
        seen.run_info = {{"run_id", s.run_id().to_string()},
                         {"protocol_version", s.protocol_version()},
                         {"config_hash", std::to_string(s.config_hash())},
                         {"num_uavs", s.num_uavs()},
                         {"groups", s.groups()},
                         {"replicas", s.replicas()},
                         {"slots", s.slots()},
                         {"obs_dim", s.obs_dim()},
                         {"flight_params", s.flight_params()},
                         {"alloc_params", s.alloc_params()},
                         {"sync_mode", s.sync_mode()},
                         {"incarnation", std::to_string(s.incarnation())},
                         {"config_text_bytes", s.config_text().size()}};
      });
  readers.Add<uavmec::LearnerStatusPubSubType>(
      "LearnerStatus", Kind::kLatest, [&](const uavmec::LearnerStatus& s) {
        seen.learner_version = std::max(seen.learner_version, s.version());
        seen.learner_episodes = std::max(seen.learner_episodes, s.episodes());
        seen.learner_finished = seen.learner_finished || s.finished();
        seen.learner_incarnation = s.incarnation();
      });
  readers.Add<uavmec::WorkerStatusPubSubType>("WorkerStatus", Kind::kLatest,
                                              [&](const uavmec::WorkerStatus& s) {
                                                auto& w = seen.workers[s.process_id().to_string()];
                                                w.first = std::max(w.first, s.batches());
                                                w.second = std::max(w.second, s.version());
                                              });
  readers.Add<uavmec::ExpertStatusPubSubType>("ExpertStatus", Kind::kLatest,
                                              [&](const uavmec::ExpertStatus& s) {
                                                auto& e = seen.experts[s.process_id().to_string()];
                                                e.first = std::max(e.first, s.batches());
                                                e.second = s.state().to_string();
                                              });
  readers.Add<uavmec::PolicyWeightsPubSubType>(
      "PolicyWeights", Kind::kLatestValue, [&](const uavmec::PolicyWeights& s) {
        auto& w = seen.weights[s.uav()];
        if (s.version() < w.version && w.hash != 0) return;  // an older one, late
        w.version = s.version();
        w.incarnation = s.incarnation();
        w.hash = HashFloats(HashFloats(kFnvOffset, s.flight_params()), s.alloc_params());
        w.flight_params = s.flight_params().size();
        w.alloc_params = s.alloc_params().size();
      });
  readers.Add<uavmec::TrajectoryPubSubType>(
      "Trajectory", Kind::kCounted, [&](const uavmec::Trajectory& s) {
        auto& sender = seen.trajectory_senders[SenderKey(s.group(), s.uav())];
        if (sender.fragments.insert(s.fragment_seq()).second) sender.uav_episodes += s.replicas();
        seen.trajectory_max_version = std::max(seen.trajectory_max_version, s.policy_version());
        const bool consistent = s.obs().size() == std::size_t{s.steps()} * s.obs_dim() &&
                                s.reward().size() == s.steps() &&
                                s.offloads().size() == s.replicas();
        if (!consistent) ++seen.trajectory_inconsistent;
      });
  readers.Add<uavmec::UavStatePubSubType>(
      "UavState", Kind::kLatest, [&](const uavmec::UavState& s) {
        seen.state_senders.insert(SenderKey(s.group(), s.uav()));
        seen.state_max_slot = std::max(seen.state_max_slot, s.slot());
        if (s.positions().size() != 2 * std::size_t{s.replicas()}) ++seen.state_inconsistent;
      });
  readers.Add<uavmec::ExpertSamplesPubSubType>(
      "ExpertSamples", Kind::kCounted, [&](const uavmec::ExpertSamples& s) {
        auto& e = seen.expert[s.uav()];
        if (e.first.insert(s.seq()).second) e.second += s.count();
        if (s.obs().size() != std::size_t{s.count()} * s.obs_dim()) ++seen.expert_inconsistent;
      });

  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  // After the learner's "finished", a moment more for the last weights and statuses in flight.
  double finished_at = -1;
  constexpr double kAfterFinishedS = 1.0;
  while (!g_stop && elapsed() < timeout_s) {
    for (auto& r : readers.all) r->TakeAll();
    if (until_finished && seen.learner_finished) {
      if (finished_at < 0) finished_at = elapsed();
      if (elapsed() - finished_at >= kAfterFinishedS) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (auto& r : readers.all) r->TakeAll();

  json j;
  j["vendor"] = "eProsima Fast DDS";
  j["run"] = run;
  j["seconds"] = elapsed();
  j["samples"] = json::object();
  j["matched_writers"] = json::object();
  j["never_read"] = json::array();
  for (const auto& r : readers.all) {
    j["samples"][r->name()] = r->samples();
    j["matched_writers"][r->name()] = r->matched_writers();
    if (r->samples() == 0) j["never_read"].push_back(r->name());
  }
  j["run_info"] = seen.run_info;
  j["learner"] = {{"version", seen.learner_version},
                  {"episodes", seen.learner_episodes},
                  {"finished", seen.learner_finished},
                  {"incarnation", std::to_string(seen.learner_incarnation)}};
  j["weights"] = json::object();
  for (const auto& [uav, w] : seen.weights) {
    j["weights"][std::to_string(uav)] = {{"version", w.version},
                                         {"incarnation", std::to_string(w.incarnation)},
                                         {"hash", std::to_string(w.hash)},
                                         {"flight_params", w.flight_params},
                                         {"alloc_params", w.alloc_params}};
  }
  j["experts"] = json::object();
  for (const auto& [id, e] : seen.experts) {
    j["experts"][id] = {{"batches", e.first}, {"state", e.second}};
  }
  j["workers"] = json::object();
  for (const auto& [id, w] : seen.workers) {
    j["workers"][id] = {{"batches", w.first}, {"version", w.second}};
  }
  j["trajectory"] = {{"senders", json::object()},
                     {"max_policy_version", seen.trajectory_max_version},
                     {"inconsistent", seen.trajectory_inconsistent}};
  for (const auto& [key, sender] : seen.trajectory_senders) {
    j["trajectory"]["senders"][key] = {
        {"fragments", sender.fragments.size()},
        {"last_seq", sender.fragments.empty() ? -1 : std::int64_t{*sender.fragments.rbegin()}},
        {"uav_episodes", sender.uav_episodes}};
  }
  j["uav_state"] = {{"senders", seen.state_senders},
                    {"max_slot", seen.state_max_slot},
                    {"inconsistent", seen.state_inconsistent}};
  j["expert"] = {{"uavs", json::object()}, {"inconsistent", seen.expert_inconsistent}};
  for (const auto& [uav, e] : seen.expert) {
    j["expert"]["uavs"][std::to_string(uav)] = {{"messages", e.first.size()}, {"pairs", e.second}};
  }

  std::ofstream(out) << j.dump(1) << "\n";
  participant->delete_contained_entities();
  factory->delete_participant(participant);
  if (!j["never_read"].empty()) {
    std::fprintf(stderr, "uavmec_fastdds_subscriber: never read: %s\n",
                 j["never_read"].dump().c_str());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uavmec_fastdds_subscriber: %s\n", e.what());
    return 2;
  }
}
