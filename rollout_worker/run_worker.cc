#include "rollout_worker/run_worker.h"

#include <spdlog/spdlog.h>

#include "config/config.h"
#include "process/once_log.h"
#include "rollout_worker/dds_links.h"
#include "rollout_worker/worker.h"
#include "transport/run_member.h"

namespace uavmec::worker {

using process::ExitError;
using process::kExitConfigMismatch;

int RunWorker(const WorkerOptions& o) {
  config::RunConfig cfg = transport::LoadJoinConfig(o.join);
  transport::RunSession session(o.join.run, o.join.domain);
  spdlog::info("uavmec_worker: uav {} group {} run '{}' domain {}", o.uav, o.group, o.join.run,
               o.join.domain);
  const auto info = transport::WaitForRunInfo(
      session, o.join.run, o.join.domain, o.join.learner_timeout_s,
      [&](const uavmec_RunInfo& i) {
        return transport::ConfigMismatch(transport::WithLearnersChoices(cfg, i), i);
      },
      cfg.run().on_contested() == config::Run::STOP);
  cfg = transport::WithLearnersChoices(cfg, *info);
  if (o.uav < 0 || static_cast<std::uint32_t>(o.uav) >= info->num_uavs) {
    throw ExitError(kExitConfigMismatch, "--uav " + std::to_string(o.uav) + " is not below the " +
                                             std::to_string(info->num_uavs) + " UAVs of the run");
  }
  if (o.group < 0 || static_cast<std::uint32_t>(o.group) >= info->groups) {
    throw ExitError(kExitConfigMismatch, "--group " + std::to_string(o.group) +
                                             " is not below the run's " +
                                             std::to_string(info->groups) + " groups");
  }
  if (o.replicas > 0 && static_cast<std::uint32_t>(o.replicas) != info->replicas) {
    throw ExitError(kExitConfigMismatch,
                    "--replicas " + std::to_string(o.replicas) + " differs from the learner's " +
                        std::to_string(info->replicas) +
                        " (the learner chooses E; leave --replicas out to take it)");
  }
  spdlog::info("joined learner {}: {} replicas x {} groups", std::string(info->learner_id),
               info->replicas, info->groups);

  process::OnceLog logged;
  const config::RunConfig learners = transport::LearnerConfig(*info);
  transport::ContestLedger contests(learners.run().on_contested() == config::Run::STOP,
                                    learners.run().contest_grace_s());
  const sim::SimParams params = config::ToSimParams(cfg);
  const transport::RunDims dims = transport::RunDims::FromRunInfo(*info);
  DdsLearnerLink learner(session, cfg, dims, o.join.run, o.group, o.uav, &logged, &contests);
  DdsStateLink peers(session, o.join.run, params, dims, o.group, o.uav, &logged, &contests);

  WorkerSetup setup;
  setup.uav = o.uav;
  setup.group = o.group;
  setup.actor_kind = static_cast<rl::ActorKind>(info->actor_kind);
  setup.learner_incarnation = info->incarnation;
  setup.learner = DdsLearnerLink::LearnerOf(*info);
  setup.stall_timeout_s = learners.run().stall_timeout_s();
  setup.max_batches = o.max_batches;
  setup.quiet = o.quiet;
  Worker worker(setup, cfg, &learner, &peers);
  return worker.Run();
}

}  // namespace uavmec::worker
