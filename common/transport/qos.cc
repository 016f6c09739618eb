#include "transport/qos.h"

#include <new>
#include <stdexcept>
#include <string>

#include "transport/contest.h"

namespace uavmec::transport {

Qos::Qos() : qos_(dds_create_qos()) {
  if (qos_ == nullptr) throw std::bad_alloc();
}

Qos AnnouncingThisProcess(const Qos& base) {
  static const std::string name = ThisProcessName();
  Qos q;
  dds_copy_qos(q.get(), base.get());
  dds_qset_userdata(q.get(), name.data(), name.size());
  return q;
}

Qos::~Qos() {
  if (qos_ != nullptr) dds_delete_qos(qos_);
}

Qos::Qos(Qos&& other) noexcept : qos_(other.qos_) { other.qos_ = nullptr; }

Qos& Qos::operator=(Qos&& other) noexcept {
  if (this != &other) {
    if (qos_ != nullptr) dds_delete_qos(qos_);
    qos_ = other.qos_;
    other.qos_ = nullptr;
  }
  return *this;
}

namespace {

// Every endpoint starts here: the data representation written out (docs/interop.md). XCDR1 (plain
// CDR, encapsulation CDR_LE) is what Cyclone 0.10 writes for these @final types anyway, the first
// of its default [XCDR1, XCDR2], so the bytes on the wire are unchanged; saying so keeps them
// from changing with a Cyclone default, and it is the representation another vendor's reader
// of the IDL (Fast DDS 2.9's generated types) decodes. A reader that accepts only XCDR1 is not
// matched to a writer offering XCDR2: refused at discovery, not misread.
Qos Xcdr1() {
  Qos q;
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q.get(), 1, &xcdr1);
  return q;
}

Qos Reliable() {
  Qos q = Xcdr1();
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, kMaxBlockingTime);
  return q;
}

// Transient-local, where what a late joiner receives is set by the durability service's history,
// not by the writer's history QoS (docs/architecture.md, "Cyclone facts the code relies on").
Qos LatestValueWriter() {
  Qos q = Reliable();
  dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_durability_service(q.get(), 0, DDS_HISTORY_KEEP_LAST, 1, DDS_LENGTH_UNLIMITED,
                              DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_writer_data_lifecycle(q.get(), false);
  return q;
}

Qos LatestValueReader() {
  Qos q = Reliable();
  dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
  return q;
}

Qos Status() {
  Qos q = Xcdr1();
  dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC, kLivelinessLease);
  return q;
}

Qos UavState(dds_duration_t deadline, int32_t depth) {
  Qos q = Reliable();
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, depth);
  dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC, kLivelinessLease);
  dds_qset_deadline(q.get(), deadline);
  return q;
}

}  // namespace

Qos TrajectoryWriterQos() {
  Qos q = Reliable();
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, kTrajectoryWriterDepth);
  dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC, kLivelinessLease);
  return q;
}

Qos TrajectoryReaderQos() {
  Qos q = Reliable();
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_ALL, 0);
  dds_qset_resource_limits(q.get(), kTrajectoryReaderMaxSamples, DDS_LENGTH_UNLIMITED,
                           kTrajectoryReaderMaxPerInstance);
  dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC, kLivelinessLease);
  return q;
}

// Weights keep the two newest versions per uav (late joiners still get only the latest): a
// pipelined sync worker needs version b while the learner may already have published b + 1.
Qos WeightsWriterQos() {
  Qos q = LatestValueWriter();
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, kWeightsDepth);
  return q;
}
Qos WeightsReaderQos() {
  Qos q = LatestValueReader();
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, kWeightsReaderDepth);
  return q;
}

Qos ExpertWriterQos() {
  Qos q = Reliable();
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_ALL, 0);
  dds_qset_resource_limits(q.get(), kExpertWriterMaxSamples, DDS_LENGTH_UNLIMITED,
                           kExpertWriterMaxSamples);
  return q;
}

Qos ExpertReaderQos() {
  Qos q = Reliable();
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_ALL, 0);
  dds_qset_resource_limits(q.get(), kExpertReaderMaxSamples, DDS_LENGTH_UNLIMITED,
                           kExpertReaderMaxSamples);
  return q;
}

Qos UavStateWriterQos(dds_duration_t deadline) { return UavState(deadline, kUavStateDepth); }
Qos UavStateReaderQos(dds_duration_t deadline) { return UavState(deadline, kUavStateReaderDepth); }

Qos RunInfoWriterQos() { return LatestValueWriter(); }
Qos RunInfoReaderQos() {
  // RunInfo has no key, so every writer's sample lands in one instance: with keep-last 1 a
  // stranger's would replace the learner's before it is taken, and the contest go unseen.
  Qos q = LatestValueReader();
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, kRunInfoReaderDepth);
  return q;
}

Qos StatusWriterQos() { return Status(); }
Qos StatusReaderQos() { return Status(); }

bool IsValidPartitionName(std::string_view name) {
  if (name.empty() || name.size() > 64) return false;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.';
    if (!ok) return false;
  }
  return true;
}

std::string GroupPartition(std::string_view run, int group) {
  return std::string(run) + "/g" + std::to_string(group);
}

std::string UavPartition(std::string_view run, int uav) {
  return std::string(run) + "/u" + std::to_string(uav);
}

bool IsStreamPartitionName(std::string_view name) {
  const size_t slash = name.rfind('/');
  if (slash == std::string_view::npos || !IsValidPartitionName(name.substr(0, slash))) {
    return false;
  }
  const std::string_view stream = name.substr(slash + 1);
  if (stream.size() < 2 || stream.size() > 6 || (stream[0] != 'g' && stream[0] != 'u')) {
    return false;
  }
  for (char c : stream.substr(1)) {
    if (c < '0' || c > '9') return false;
  }
  return true;
}

Qos PartitionQos(std::string_view name) {
  if (!IsValidPartitionName(name) && !IsStreamPartitionName(name)) {
    throw std::invalid_argument("invalid run (partition) name '" + std::string(name) +
                                "': use 1-64 letters, digits, '_', '-' or '.'");
  }
  Qos q;
  const std::string terminated(name);
  dds_qset_partition1(q.get(), terminated.c_str());
  return q;
}

}  // namespace uavmec::transport
