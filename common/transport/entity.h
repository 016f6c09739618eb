// RAII owners of Cyclone DDS entities: participant, publisher and subscriber (in a run's
// partition), and waitset. Each deletes its entity in its destructor; all are move-only.
//
// Lifetime: dds_delete of a parent deletes its children, so destroy children (readers, writers,
// waitsets) before their participant; declaring the participant first in a class does that. A child
// that outlives its parent is harmless: its own dds_delete then fails quietly.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace uavmec::transport {

// Owner of one DDS entity handle (0 = none).
class Entity {
 public:
  Entity() = default;
  // Takes ownership of `handle` (> 0), as returned by a successful dds_create_*.
  explicit Entity(dds_entity_t handle) noexcept : handle_(handle) {}
  ~Entity() { Reset(); }
  Entity(Entity&& other) noexcept : handle_(other.handle_) { other.handle_ = 0; }
  Entity& operator=(Entity&& other) noexcept;
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;

  dds_entity_t handle() const { return handle_; }
  explicit operator bool() const { return handle_ > 0; }
  // Deletes the entity now (and, through DDS, its children).
  void Reset() noexcept;

 private:
  dds_entity_t handle_ = 0;
};

// A domain participant. The domain's configuration comes from CYCLONEDDS_URI (deploy/dds/*.xml),
// which this never overrides; the default domain id is the one that configuration names.
class Participant {
 public:
  // Throws DdsError (e.g. "Failed to find a free participant index" shows up as an error here).
  explicit Participant(dds_domainid_t domain = DDS_DOMAIN_DEFAULT);
  dds_entity_t handle() const { return entity_.handle(); }

 private:
  Entity entity_;
};

// A publisher whose writers live in the one partition `partition` (the run name).
class Publisher {
 public:
  // Throws std::invalid_argument for a name that IsValidPartitionName rejects, DdsError otherwise.
  Publisher(const Participant& participant, std::string_view partition);
  dds_entity_t handle() const { return entity_.handle(); }
  const std::string& partition() const { return partition_; }

 private:
  Entity entity_;
  std::string partition_;
};

// Tag for a subscriber in every run's partition.
struct AllRuns {};
// A subscriber in one run's partition and all its stream partitions (qos.h, GroupPartition and
// UavPartition): what a monitor of one run reads.
struct RunAndStreams {
  std::string run;
};

// A subscriber whose readers live in the one partition `partition` (the run name).
class Subscriber {
 public:
  // Throws as Publisher does.
  Subscriber(const Participant& participant, std::string_view partition);
  // Readers in every partition (the DDS wildcard "*"), for monitors: only a reader may match
  // across runs, so no process of a run ever gets a sample from another through this.
  Subscriber(const Participant& participant, AllRuns);
  // Readers in `run.run` and "<run>/*", for a monitor of one run.
  Subscriber(const Participant& participant, const RunAndStreams& run);
  dds_entity_t handle() const { return entity_.handle(); }
  const std::string& partition() const { return partition_; }

 private:
  Entity entity_;
  std::string partition_;
};

// What one process of a run needs: a participant plus a publisher and a subscriber in the run's
// partition, so that runs sharing a domain never see each other's samples.
class RunSession {
 public:
  explicit RunSession(std::string_view run_name, dds_domainid_t domain = DDS_DOMAIN_DEFAULT);

  const Participant& participant() const { return participant_; }
  const Publisher& publisher() const { return publisher_; }
  const Subscriber& subscriber() const { return subscriber_; }

 private:
  Participant participant_;  // first: destroyed last
  Publisher publisher_;
  Subscriber subscriber_;
};

// A waitset over any number of conditions (e.g. Reader<T>::data_condition()) or entities.
class WaitSet {
 public:
  explicit WaitSet(const Participant& participant);

  // Attaches `condition`; Wait reports `token` when it triggers. The condition must outlive this
  // attachment (or be detached first).
  void Attach(dds_entity_t condition, dds_attach_t token);
  void Detach(dds_entity_t condition);
  // Blocks until at least one attached condition triggers or `timeout` passes; returns the tokens
  // of the triggered conditions (empty on timeout).
  std::vector<dds_attach_t> Wait(dds_duration_t timeout);
  dds_entity_t handle() const { return entity_.handle(); }

 private:
  Entity entity_;
  size_t attached_ = 0;
};

// "role@host:pid", at most kMaxNameLength characters: the key of the status topics, so that two
// incarnations of one role are told apart.
std::string ProcessId(const char* role);

}  // namespace uavmec::transport
