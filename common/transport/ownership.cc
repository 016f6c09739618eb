#include "transport/ownership.h"

#include <vector>

#include "transport/check.h"

namespace uavmec::transport {

bool MatchedTo(dds_entity_t reader, dds_instance_handle_t writer) {
  std::vector<dds_instance_handle_t> handles(16);
  for (;;) {
    // Returns the number matched, which may exceed the room given: then ask again with more.
    const dds_return_t n =
        Check(dds_get_matched_publications(reader, handles.data(), handles.size()),
              "dds_get_matched_publications");
    if (static_cast<size_t>(n) <= handles.size()) {
      for (dds_return_t i = 0; i < n; ++i) {
        if (handles[i] == writer) return true;
      }
      return false;
    }
    handles.resize(static_cast<size_t>(n) + 16);
  }
}

}  // namespace uavmec::transport
