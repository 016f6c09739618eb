// A learner's incarnation (a random 64-bit id drawn at each start, never 0) as every process and
// log prints it: 16 hex digits.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

namespace uavmec {

inline std::string IncarnationText(std::uint64_t incarnation) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(incarnation));
  return buf;
}

}  // namespace uavmec
