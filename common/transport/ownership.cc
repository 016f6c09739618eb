#include "transport/ownership.h"

#include "transport/check.h"

namespace uavmec::transport {

LiveWriters::LiveWriters(dds_entity_t reader)
    : reader_(reader), listener_(dds_create_listener(this)) {
  dds_lset_liveliness_changed(listener_, &LiveWriters::OnLivelinessChanged);
  Check(dds_set_listener(reader_, listener_), "dds_set_listener(liveliness_changed)");
}

LiveWriters::~LiveWriters() {
  // Detach first: after this returns no callback runs (Cyclone waits for one in progress).
  dds_set_listener(reader_, nullptr);
  dds_delete_listener(listener_);
}

bool LiveWriters::alive(dds_instance_handle_t writer) const {
  std::lock_guard<std::mutex> lock(mu_);
  return alive_.count(writer) > 0;
}

void LiveWriters::OnLivelinessChanged(dds_entity_t, dds_liveliness_changed_status_t status,
                                      void* self) {
  // One call per change of one writer (last_publication_handle): it became alive (alive +1), or
  // lost its liveliness or its match (alive -1), or a not-alive writer was matched or removed.
  auto* live = static_cast<LiveWriters*>(self);
  std::lock_guard<std::mutex> lock(live->mu_);
  if (status.alive_count_change > 0) {
    live->alive_.insert(status.last_publication_handle);
  } else {
    live->alive_.erase(status.last_publication_handle);
  }
}

}  // namespace uavmec::transport
