// Who may speak for a stream. Plain DDS lets any participant in the run's partition write any
// topic; without DDS Security (which authenticates participants) a process can still refuse to
// let a second writer take over a stream while the writer it follows is alive:
// - LiveWriters tracks which matched writers of one reader are alive (automatic liveliness,
//   kLivelinessLease: a killed process is seen as not alive within about a second);
// - WriterOwnership gives each key (a Trajectory's (group, uav), a worker's weights stream) to
//   the first writer heard for it; another writer's samples for that key are impostors until the
//   owner's liveliness is lost, and then the next writer heard takes the key over. A restarted
//   worker (a new writer) is thus accepted once its predecessor is seen dead, and a stranger that
//   joins a running run is refused. A stranger that speaks first is not told apart: that is what
//   authentication is for (docs/operations.md, "What a plain run defends against").
#pragma once

#include <dds/dds.h>

#include <map>
#include <mutex>
#include <set>

namespace uavmec::transport {

class LiveWriters {
 public:
  // Installs a liveliness listener on `reader`; create it before any writer can match (right
  // after the reader), or writers matched earlier count as not alive.
  explicit LiveWriters(dds_entity_t reader);
  ~LiveWriters();
  LiveWriters(const LiveWriters&) = delete;
  LiveWriters& operator=(const LiveWriters&) = delete;

  bool alive(dds_instance_handle_t writer) const;

 private:
  static void OnLivelinessChanged(dds_entity_t reader, dds_liveliness_changed_status_t status,
                                  void* self);
  dds_entity_t reader_;
  dds_listener_t* listener_;
  mutable std::mutex mu_;
  std::set<dds_instance_handle_t> alive_;
};

enum class Ownership {
  kOwner,     // the key's owner wrote it (or a first writer just became the owner)
  kTakeover,  // the owner was not alive: this writer owns the key from now on
  kImpostor,  // another writer while the owner is alive: drop the sample
};

template <typename Key>
class WriterOwnership {
 public:
  Ownership Check(const Key& key, dds_instance_handle_t writer, const LiveWriters& live) {
    const auto [it, first] = owner_.try_emplace(key, writer);
    if (first || it->second == writer) return Ownership::kOwner;
    if (live.alive(it->second)) return Ownership::kImpostor;
    it->second = writer;
    return Ownership::kTakeover;
  }
  // Forgets every owner (a new learner incarnation starts the streams anew).
  void Clear() { owner_.clear(); }

 private:
  std::map<Key, dds_instance_handle_t> owner_;
};

}  // namespace uavmec::transport
