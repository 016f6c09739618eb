#include "monitor/sample_json.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "transport/run_member.h"

namespace uavmec::monitor {
namespace {

template <typename Seq>
nlohmann::ordered_json Array(const Seq& seq) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (unsigned i = 0; i < seq._length; ++i) a.push_back(seq._buffer[i]);
  return a;
}

template <typename Seq>
double Sum(const Seq& seq) {
  double s = 0;
  for (unsigned i = 0; i < seq._length; ++i) s += seq._buffer[i];
  return s;
}

// JSON has no NaN: a non-finite norm is printed as null, with a flag beside it.
nlohmann::ordered_json Norm(const float* values, unsigned length) {
  const double n = L2Norm(values, length);
  return std::isfinite(n) ? nlohmann::ordered_json(n) : nlohmann::ordered_json(nullptr);
}

}  // namespace

double L2Norm(const float* values, unsigned length) {
  double sum = 0;
  for (unsigned i = 0; i < length; ++i) {
    if (!std::isfinite(values[i])) return std::numeric_limits<double>::quiet_NaN();
    sum += static_cast<double>(values[i]) * values[i];
  }
  return std::sqrt(sum);
}

nlohmann::ordered_json ToJson(const uavmec_RunInfo& s) {
  return {{"run_id", s.run_id},
          {"protocol_version", s.protocol_version},
          {"config_hash", s.config_hash},
          {"num_uavs", s.num_uavs},
          {"obs_dim", s.obs_dim},
          {"flight_dim", s.flight_dim},
          {"alloc_dim", s.alloc_dim},
          {"slots", s.slots},
          {"replicas", s.replicas},
          {"groups", s.groups},
          {"sync_mode", s.sync_mode},
          {"sync_lag", s.sync_lag},
          {"actor_kind", s.actor_kind},
          {"flight_params", s.flight_params},
          {"alloc_params", s.alloc_params},
          {"incarnation", transport::IncarnationText(s.incarnation)},
          {"learner_id", s.learner_id},
          {"resumed_version", s.resumed_version},
          {"config_text", s.config_text}};
}

nlohmann::ordered_json ToJson(const uavmec_LearnerStatus& s) {
  return {{"process_id", s.process_id},
          {"run_id", s.run_id},
          {"incarnation", transport::IncarnationText(s.incarnation)},
          {"version", s.version},
          {"episodes", s.episodes},
          {"env_steps", s.env_steps},
          {"trajectories", s.trajectories},
          {"expert_samples", s.expert_samples},
          {"expert_capacity", s.expert_capacity},
          {"expert_full", s.expert_full},
          {"dropped_stale", s.dropped_stale},
          {"dropped_future", s.dropped_future},
          {"dropped_dims", s.dropped_dims},
          {"dropped_range", s.dropped_range},
          {"dropped_non_finite", s.dropped_non_finite},
          {"dropped_run", s.dropped_run},
          {"dropped_incomplete_world", s.dropped_incomplete_world},
          {"fragment_gaps", s.fragment_gaps},
          {"dropped_duplicate", s.dropped_duplicate},
          {"dropped_impostor", s.dropped_impostor},
          {"dropped_expert", s.dropped_expert},
          {"dropped_expert_overflow", s.dropped_expert_overflow},
          {"policy_lag_mean", s.policy_lag_mean},
          {"policy_lag_max", s.policy_lag_max},
          {"fallback_slots", s.fallback_slots},
          {"reproducible", s.reproducible},
          {"finished", s.finished},
          {"waiting_batch", s.waiting_batch},
          {"missing", Array(s.missing)},
          {"waiting_for", s.waiting_for},
          {"contested", s.contested}};
}

nlohmann::ordered_json ToJson(const uavmec_WorkerStatus& s) {
  return {{"process_id", s.process_id},
          {"run_id", s.run_id},
          {"group", s.group},
          {"uav", s.uav},
          {"episode", s.episode},
          {"version", s.version},
          {"timeouts", s.timeouts},
          {"batches", s.batches},
          {"incarnation", transport::IncarnationText(s.incarnation)},
          {"waiting_for", s.waiting_for},
          {"contested", s.contested}};
}

nlohmann::ordered_json ToJson(const uavmec_ExpertStatus& s) {
  return {{"process_id", s.process_id},
          {"run_id", s.run_id},
          {"incarnation", transport::IncarnationText(s.incarnation)},
          {"learner_samples", s.learner_samples},
          {"learner_capacity", s.learner_capacity},
          {"learner_full", s.learner_full},
          {"episodes", s.episodes},
          {"batches", s.batches},
          {"samples", s.samples},
          {"state", s.state},
          {"waiting_for", s.waiting_for}};
}

nlohmann::ordered_json ToJson(const uavmec_UavState& s) {
  return {{"group", s.group}, {"uav", s.uav},           {"episode", s.episode},
          {"slot", s.slot},   {"replicas", s.replicas}, {"positions", Array(s.positions)}};
}

nlohmann::ordered_json Summary(const uavmec_Trajectory& s) {
  return {{"run_id", s.run_id},
          {"group", s.group},
          {"uav", s.uav},
          {"episode", s.episode},
          {"replicas", s.replicas},
          {"policy_version", s.policy_version},
          {"fragment_seq", s.fragment_seq},
          {"fallback_slots", s.fallback_slots},
          {"steps", s.steps},
          {"obs_dim", s.obs_dim},
          {"flight_dim", s.flight_dim},
          {"alloc_dim", s.alloc_dim},
          {"obs_norm", Norm(s.obs._buffer, s.obs._length)},
          {"a1_norm", Norm(s.a1._buffer, s.a1._length)},
          {"a2_norm", Norm(s.a2._buffer, s.a2._length)},
          {"reward_sum", Sum(s.reward)},
          {"offloads", Sum(s.offloads)}};
}

nlohmann::ordered_json Summary(const uavmec_PolicyWeights& s) {
  return {{"uav", s.uav},
          {"incarnation", transport::IncarnationText(s.incarnation)},
          {"version", s.version},
          {"actor_kind", s.actor_kind},
          {"flight_shape", Array(s.flight_shape)},
          {"flight_params", s.flight_params._length},
          {"flight_norm", Norm(s.flight_params._buffer, s.flight_params._length)},
          {"alloc_shape", Array(s.alloc_shape)},
          {"alloc_params", s.alloc_params._length},
          {"alloc_norm", Norm(s.alloc_params._buffer, s.alloc_params._length)},
          {"obs_mean_norm", Norm(s.obs_mean._buffer, s.obs_mean._length)},
          {"obs_var_norm", Norm(s.obs_var._buffer, s.obs_var._length)}};
}

nlohmann::ordered_json Summary(const uavmec_ExpertSamples& s) {
  return {{"uav", s.uav},
          {"seq", s.seq},
          {"count", s.count},
          {"obs_dim", s.obs_dim},
          {"flight_dim", s.flight_dim},
          {"alloc_dim", s.alloc_dim},
          {"obs_norm", Norm(s.obs._buffer, s.obs._length)},
          {"a1_norm", Norm(s.a1._buffer, s.a1._length)},
          {"a2_norm", Norm(s.a2._buffer, s.a2._length)}};
}

}  // namespace uavmec::monitor
