// Taking samples with their infos, valid or not: the built-in topics and the status topics'
// liveliness need what transport::Reader::Take hides (invalid samples, instance states).
#pragma once

#include <dds/dds.h>

#include "transport/check.h"

namespace uavmec::monitor {

// Takes every sample `reader` holds and calls fn(sample, info) for each, where sample is null
// for a sample without data (a dispose or unregister notice, or a writer's lost liveliness).
template <typename T, typename Fn>
void TakeEach(dds_entity_t reader, Fn&& fn) {
  constexpr int kBatch = 32;
  for (;;) {
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const dds_return_t n =
        transport::Check(dds_take(reader, samples, infos, kBatch, kBatch), "dds_take");
    if (n <= 0) break;
    for (dds_return_t i = 0; i < n; ++i) {
      fn(infos[i].valid_data ? static_cast<const T*>(samples[i]) : nullptr, infos[i]);
    }
    dds_return_loan(reader, samples, n);
    if (n < kBatch) break;
  }
}

}  // namespace uavmec::monitor
