// A warning logged once per key: for a drop or a refusal that would otherwise repeat with every
// sample of the same cause (docs/operations.md, "Logs and stopping").
#pragma once

#include <spdlog/spdlog.h>

#include <set>
#include <string>

namespace uavmec::process {

class OnceLog {
 public:
  // Logs "<message> (logged once)" the first time `key` is seen; true if it logged.
  bool Warn(const std::string& key, const std::string& message) {
    if (!seen_.insert(key).second) return false;
    spdlog::warn("{} (logged once)", message);
    return true;
  }

 private:
  std::set<std::string> seen_;
};

}  // namespace uavmec::process
