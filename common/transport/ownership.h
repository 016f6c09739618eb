// Who may speak for a stream. Plain DDS lets any participant in the run's partition write any
// topic; without DDS Security (which authenticates participants) a process can still refuse to
// let a second writer take over a stream while the writer it follows is there: WriterOwnership
// gives each key (a Trajectory's (group, uav), a peer's UavState, a learner incarnation's
// weights) to the first writer heard for it; another writer's samples for that key are
// impostors while the owner is still matched to the reader, and once it is not (a clean exit
// unmatches at once, a killed process at the participant lease, a few seconds), the next writer
// heard takes the key over. A restarted worker is thus accepted once its predecessor is gone,
// and a stranger that joins a running run is refused. A stranger that speaks first is not told
// apart: that is what authentication is for (docs/operations.md, "What a plain run defends
// against").
//
// Why matching and not liveliness: a liveliness lease short enough to be useful (1 s) lapses
// under load on a busy 2-core host, and one lapse would hand the stream to whoever writes next;
// and Cyclone 0.10.2 did not finish deleting a reader with a liveliness listener while a
// stranger kept writing to it (the learner hung at exit).
#pragma once

#include <dds/dds.h>

#include <map>

namespace uavmec::transport {

// Whether `writer` is currently matched to `reader` (dds_get_matched_publications).
bool MatchedTo(dds_entity_t reader, dds_instance_handle_t writer);

enum class Ownership {
  kOwner,     // the key's owner wrote it (or a first writer just became the owner)
  kTakeover,  // the owner is gone: this writer owns the key from now on
  kImpostor,  // another writer while the owner is matched: drop the sample
};

template <typename Key>
class WriterOwnership {
 public:
  // `reader` is the one the samples were taken from.
  Ownership Check(const Key& key, dds_instance_handle_t writer, dds_entity_t reader) {
    const auto [it, first] = owner_.try_emplace(key, writer);
    if (first || it->second == writer) return Ownership::kOwner;
    if (MatchedTo(reader, it->second)) return Ownership::kImpostor;
    it->second = writer;
    return Ownership::kTakeover;
  }

 private:
  std::map<Key, dds_instance_handle_t> owner_;
};

}  // namespace uavmec::transport
