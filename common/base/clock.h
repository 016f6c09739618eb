// The one clock of the process layer: monotonic nanoseconds as a plain int64 (the steady clock,
// which never jumps with the wall clock). DDS durations (dds_duration_t) are int64 nanoseconds
// too, so a deadline or a wait slice passes to Cyclone without a conversion; everything that
// times a wait, a rate or a timeout in a process uses the functions below and nothing else.
#pragma once

#include <chrono>
#include <cstdint>

namespace uavmec {

inline std::int64_t MonotonicNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

inline constexpr std::int64_t NsFromSeconds(double s) { return static_cast<std::int64_t>(s * 1e9); }

// Seconds from `since_ns` (a MonotonicNs reading) to now.
inline double SecondsSince(std::int64_t since_ns) { return (MonotonicNs() - since_ns) * 1e-9; }

inline double MonotonicS() { return MonotonicNs() * 1e-9; }

}  // namespace uavmec
