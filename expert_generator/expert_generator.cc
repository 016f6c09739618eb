#include "expert_generator/expert_generator.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "base/clock.h"
#include "base/rng.h"
#include "config/config.h"
#include "process/wait_policy.h"
#include "rl/rollout.h"
#include "sim/layout.h"
#include "transport/convert.h"

namespace uavmec::expert {
namespace {

// After the learner's buffer worth of samples, how long the learner gets to report full before
// more episodes are sent, and the pace of those.
constexpr std::int64_t kRefillWaitNs = 3'000'000'000;
constexpr std::int64_t kRefillIntervalNs = 200'000'000;
constexpr dds_duration_t kPollSlice = DDS_MSECS(20);
// How long the last status ("done") gets on the wire before the writer goes: the writer's and the
// participant's deletion travel on the reliable discovery path, and a reader that processes them
// first drops the best-effort sample still on its way.
constexpr dds_duration_t kLastStatusLinger = DDS_MSECS(200);

// Samples [begin, begin + count) of `all` as one message's worth.
rl::ExpertSamples Slice(const rl::ExpertSamples& all, int begin, int count) {
  rl::ExpertSamples s;
  s.uav = all.uav;
  s.count = count;
  s.obs_dim = all.obs_dim;
  s.flight_dim = all.flight_dim;
  s.alloc_dim = all.alloc_dim;
  s.obs.assign(all.obs.begin() + static_cast<size_t>(begin) * all.obs_dim,
               all.obs.begin() + static_cast<size_t>(begin + count) * all.obs_dim);
  s.flight.assign(all.flight.begin() + static_cast<size_t>(begin) * all.flight_dim,
                  all.flight.begin() + static_cast<size_t>(begin + count) * all.flight_dim);
  s.alloc.assign(all.alloc.begin() + static_cast<size_t>(begin) * all.alloc_dim,
                 all.alloc.begin() + static_cast<size_t>(begin + count) * all.alloc_dim);
  return s;
}

// The generator's loop once it has joined: the learner's buffer of episodes first, then more only
// while the learner is still not full.
class ExpertGenerator {
 public:
  ExpertGenerator(const ExpertOptions& o, const config::RunConfig& cfg, const uavmec_RunInfo& info,
                  const transport::RunSession& session)
      : o_(o),
        params_(config::ToSimParams(cfg)),
        layout_(sim::Layout::Generate(params_)),
        seed_(HashSeed({cfg.run().seed(), 0xe4e7u})),
        batch_(o.batch_episodes > 0 ? o.batch_episodes : static_cast<int>(info.replicas)),
        run_(info.run_id),
        process_id_(transport::ProcessId("expert")),
        writer_(session.publisher()),
        status_writer_(session.publisher()),
        watch_(session),
        wait_(transport::LearnerConfig(info).run().stall_timeout_s(),
              {[this] { PublishStatus(); }, [this] { return watch_.SilentFor(); }}),
        seq_(params_.num_uavs, 0),
        published_(params_.num_uavs, 0) {
    watch_.Follow(info.incarnation);
    Enter("matching");
  }

  // `buffer_episodes` is the learner's gail.expert_buffer_episodes.
  int Run(std::int64_t buffer_episodes) {
    // Samples written before the learner's reader matched would be lost (volatile topic).
    const std::int64_t match_since = MonotonicNs();
    while (!writer_.WaitForMatch(DDS_MSECS(100))) {
      watch_.Poll();
      wait_.Waiting(match_since, "the learner's ExpertSamples reader to match");
    }
    wait_.Done();
    Enter("filling");
    // Exactly the learner's buffer first, episodes 0..B-1 as --inprocess uses: a ring that keeps
    // the newest samples would otherwise hold whatever arrived last, and a sync run would not
    // repeat.
    Publish(rl::CollectExpertSamples(params_, layout_, batch_, seed_, 0, buffer_episodes));
    std::int64_t episode = episodes_ = buffer_episodes;
    Enter("refilling");
    std::int64_t next_refill = MonotonicNs() + kRefillWaitNs;
    const std::int64_t refill_since = MonotonicNs();
    while (!Done()) {
      wait_.Waiting(refill_since, "the learner to fill its expert buffer");
      if (MonotonicNs() >= next_refill) {
        Publish(rl::CollectExpertSamples(params_, layout_, batch_, seed_, episode, batch_));
        episode += batch_;
        episodes_ = episode;
        next_refill = MonotonicNs() + kRefillIntervalNs;
      }
      dds_sleepfor(kPollSlice);
    }
    wait_.Done();
    Enter("done");
    spdlog::info(
        "done after {} episodes ({} messages to uav 0): {}", episode, seq_[0],
        watch_.expert_full() ? "the learner's expert buffer is full" : "--max-samples reached");
    dds_sleepfor(kLastStatusLinger);
    return process::kExitOk;
  }

 private:
  // A new phase of the loop, logged and published at once (the monitor shows it).
  void Enter(const char* state) {
    state_ = state;
    spdlog::info("{}: {} episodes, {} messages, {} samples sent", state_, episodes_, batches_,
                 samples_);
    wait_.PublishStatus();
  }

  void PublishStatus() {
    uavmec_ExpertStatus s;
    std::memset(&s, 0, sizeof s);
    transport::CopyString(s.process_id, sizeof s.process_id, process_id_);
    transport::CopyString(s.run_id, sizeof s.run_id, run_);
    s.incarnation = watch_.followed();
    s.learner_samples = watch_.expert_samples();
    s.learner_capacity = watch_.expert_capacity();
    s.learner_full = watch_.expert_full();
    s.episodes = static_cast<std::uint32_t>(episodes_);
    s.batches = static_cast<std::uint32_t>(batches_);
    s.samples = static_cast<std::uint64_t>(samples_);
    transport::CopyString(s.state, sizeof s.state, state_);
    transport::CopyString(s.waiting_for, sizeof s.waiting_for, wait_.waiting_for());
    status_writer_.Write(s);
  }

  // True once the learner is full or every uav has its --max-samples.
  bool Done() {
    watch_.Poll();
    if (watch_.expert_full()) return true;
    if (o_.max_samples <= 0) return false;
    return std::all_of(published_.begin(), published_.end(),
                       [&](std::int64_t p) { return p >= o_.max_samples; });
  }

  // Uav by uav, in messages of at most kMaxSteps samples: the order in which the in-process
  // driver fills the buffers.
  void Publish(const std::vector<rl::ExpertSamples>& samples) {
    for (int u = 0; u < params_.num_uavs; ++u) {
      const auto& all = samples[u];
      for (int begin = 0; begin < all.count;) {
        std::int64_t count = std::min<std::int64_t>(all.count - begin, uavmec_kMaxSteps);
        if (o_.max_samples > 0) count = std::min(count, o_.max_samples - published_[u]);
        if (count <= 0) break;
        const auto slice = Slice(all, begin, static_cast<int>(count));
        uavmec_ExpertSamples s;
        transport::BindExpertSamples(slice, seq_[u], &s);
        // Keep-all with limits: a full learner reader blocks the write (back-pressure); retry
        // until it drains, unless the learner is full or gone meanwhile.
        const std::int64_t since = MonotonicNs();
        while (!writer_.TryWrite(s)) {
          if (Done()) return;
          wait_.Waiting(since, "the learner to fill its expert buffer");
        }
        wait_.Done();
        ++seq_[u];
        published_[u] += count;
        begin += static_cast<int>(count);
        ++batches_;
        samples_ += count;
        // Every message, so that the status never lags what the learner may have received.
        PublishStatus();
      }
    }
  }

  const ExpertOptions& o_;
  const sim::SimParams params_;
  const sim::Layout layout_;
  const std::uint64_t seed_;
  const int batch_;
  const std::string run_, process_id_;
  transport::Writer<uavmec_ExpertSamples> writer_;
  transport::Writer<uavmec_ExpertStatus> status_writer_;
  transport::LearnerWatch watch_;
  process::WaitPolicy wait_;
  std::vector<std::uint32_t> seq_;
  std::vector<std::int64_t> published_;
  std::int64_t episodes_ = 0, batches_ = 0, samples_ = 0;
  std::string state_;
};

}  // namespace

int RunExpertGenerator(const ExpertOptions& o) {
  config::RunConfig cfg = transport::LoadJoinConfig(o.join);
  transport::RunSession session(o.join.run, o.join.domain);
  spdlog::info("uavmec_expert: run '{}' domain {}", o.join.run, o.join.domain);
  // The learner's E, groups and sync mode and lag: the expert's episodes do not depend on them (a
  // batch size only groups the same episodes), so they are not this process's to disagree with.
  const auto info = transport::WaitForRunInfo(
      session, o.join.run, o.join.domain, o.join.learner_timeout_s,
      [&](const uavmec_RunInfo& i) {
        return transport::ConfigMismatch(transport::WithLearnersChoices(cfg, i), i);
      },
      cfg.run().on_contested() == config::Run::STOP);
  cfg = transport::WithLearnersChoices(cfg, *info);
  // The buffer size is the learner's (gail is not part of the rollout config hash).
  const std::int64_t buffer_episodes =
      transport::LearnerConfig(*info).gail().expert_buffer_episodes();
  ExpertGenerator generator(o, cfg, *info, session);
  return generator.Run(buffer_episodes);
}

}  // namespace uavmec::expert
