// Monotonic time for timeouts, waits and rates (the steady clock: never jumps with the wall
// clock), in the two units the processes use.
#pragma once

#include <chrono>
#include <cstdint>

namespace uavmec {

inline std::int64_t MonotonicNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

inline double MonotonicS() { return MonotonicNs() * 1e-9; }

inline double SecondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace uavmec
