#include "eval/evaluator.h"

#include <algorithm>
#include <stdexcept>

#include "eval/trace.h"
#include "sim/heuristic_policies.h"
#include "sim/world.h"

namespace uavmec::eval {

PolicyFactory HeuristicPolicyFactory(const std::string& name, const sim::SimParams& params) {
  if (name == "random") {
    return [params](const sim::SubAreaBatch& sub) -> std::unique_ptr<sim::Policy> {
      return std::make_unique<sim::RandomPolicy>(params, sub.uav(), sub.replicas());
    };
  }
  if (name == "expert") {
    return [params](const sim::SubAreaBatch& sub) -> std::unique_ptr<sim::Policy> {
      return std::make_unique<sim::ExpertPolicy>(params, sub);
    };
  }
  throw std::invalid_argument("unknown policy '" + name + "' (expected random or expert)");
}

EvalResult Evaluate(const config::RunConfig& config, const PolicyFactory& make_policy,
                    const EvalOptions& options, TraceWriter* trace) {
  const sim::SimParams params = config::ToSimParams(config);
  const sim::Layout layout = sim::Layout::Generate(params);
  const int replicas =
      trace ? 1 : static_cast<int>(std::min<std::int64_t>(options.replicas, options.episodes));
  sim::World world(params, layout, replicas);
  std::vector<std::unique_ptr<sim::Policy>> policies;
  for (int u = 0; u < params.num_uavs; ++u) policies.push_back(make_policy(world.sub(u)));

  EvalResult result;
  result.num_uavs = params.num_uavs;
  result.paths.assign(params.num_uavs, {});
  result.sd_serves.assign(params.num_sds, 0.0);
  result.sd_serves_first.assign(params.num_sds, 0.0);
  std::vector<std::int64_t> ids(replicas);
  for (std::int64_t first = 0; first < options.episodes; first += replicas) {
    world.Reset(options.seed, first);
    for (int r = 0; r < replicas; ++r) ids[r] = first + r;
    for (int u = 0; u < params.num_uavs; ++u) policies[u]->BeginEpisodes(options.seed, ids.data());
    if (trace && first == 0) trace->WriteLayout(config, params, layout, world);
    const int live = static_cast<int>(std::min<std::int64_t>(replicas, options.episodes - first));
    if (first == 0) {
      for (int u = 0; u < params.num_uavs; ++u) result.paths[u].push_back(world.sub(u).position(0));
    }
    sim::PlayEpisodes(
        world,
        [&](int u, int) { policies[u]->Act(world.sub(u), world.obs(u), world.a1(u), world.a2(u)); },
        [&](int u, int slot) {
          for (int r = 0; r < live; ++r) {
            const sim::SlotRecord& rec = world.sub(u).record(r);
            for (int k = 0; k < rec.num_connected; ++k) {
              if (!rec.connected[k].served) continue;
              result.sd_serves[rec.connected[k].sd] += 1.0;
              if (first == 0 && r == 0) result.sd_serves_first[rec.connected[k].sd] += 1.0;
            }
          }
          if (first == 0) result.paths[u].push_back(world.sub(u).position(0));
          // The slot's trace line once every UAV has stepped.
          if (trace && u == world.num_uavs() - 1) trace->WriteSlot(first, slot, world, 0);
        });
    for (int r = 0; r < live; ++r) {
      std::vector<sim::EpisodeStats> per_uav;
      for (int u = 0; u < params.num_uavs; ++u) per_uav.push_back(world.sub(u).stats(r));
      if (trace) trace->WriteEpisode(first + r, per_uav);
      result.episodes.push_back(std::move(per_uav));
    }
  }
  return result;
}

}  // namespace uavmec::eval
