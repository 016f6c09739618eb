#include "process/wait_policy.h"

#include <spdlog/spdlog.h>

#include "base/clock.h"
#include "process/process.h"

namespace uavmec::process {

WaitPolicy::WaitPolicy(double stall_timeout_s, Hooks hooks)
    : stall_ns_(NsFromSeconds(stall_timeout_s)), hooks_(std::move(hooks)) {}

void WaitPolicy::PublishStatus() {
  if (hooks_.publish_status) hooks_.publish_status();
  next_status_ns_ = MonotonicNs() + NsFromSeconds(kWaitStatusS);
}

void WaitPolicy::Waiting(std::int64_t since_ns, const std::string& what) {
  ThrowIfStopped();
  waiting_for_ = what;
  const std::int64_t now = MonotonicNs();
  if (now >= next_status_ns_) PublishStatus();
  const double waited = (now - since_ns) * 1e-9;
  if (waited >= kWaitReportS && now >= next_log_ns_) {
    const double silent = hooks_.learner_silent_s ? hooks_.learner_silent_s() : 0.0;
    spdlog::info("waiting {:.0f} s for {} (learner last heard {:.0f} s ago)", waited, what, silent);
    next_log_ns_ = now + NsFromSeconds(kWaitReportS);
  }
  if (stall_ns_ > 0 && now - since_ns >= stall_ns_) {
    throw ExitError(kExitStalled, "stalled: waited " + std::to_string(static_cast<int>(waited)) +
                                      " s (run.stall_timeout_s) for " + what);
  }
}

}  // namespace uavmec::process
