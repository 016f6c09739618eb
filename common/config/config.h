// Loading, validating and printing the run configuration (idl/config.proto).
//
// Contract: every function that returns a RunConfig returns it complete (every default
// materialised) and valid; anything wrong throws ConfigError whose message names the field.
// Nothing is silently clamped.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "config.pb.h"
#include "sim/params.h"

namespace uavmec::config {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The defaults of docs/model.md, all fields present.
RunConfig DefaultConfig();

// Parses protobuf text format; `source` names the input in error messages.
RunConfig ParseConfig(const std::string& text, const std::string& source = "config");
RunConfig LoadConfigFile(const std::string& path);

// Throws ConfigError naming the first offending field (e.g. "scenario.slot_s must be > 0").
void ValidateConfig(const RunConfig& config);

// Sets every unset field (recursively) to its declared default, so printed configs are complete.
void MaterializeDefaults(google::protobuf::Message* message);

std::string ConfigToText(const RunConfig& config);
std::string ConfigToJson(const RunConfig& config);
// Stable across processes and machines for the same effective config (FNV-1a of the text form).
std::uint64_t ConfigHash(const RunConfig& config);

// What a rollout worker must agree on with the learner: the config without the learner-only parts
// (ppo, gail, run.episodes, run.name, run.checkpoint_every_updates), so a learner started with
// --episodes N still matches workers started from the same config file.
RunConfig RolloutPart(const RunConfig& config);
std::uint64_t RolloutConfigHash(const RunConfig& config);

// The first field (in declaration order, depth first) whose value differs, as
// "scenario.num_sds is 50 here, 100 at the learner"; empty if none does.
std::string ConfigDifference(const RunConfig& mine, const RunConfig& learners);

// Why a process whose config is `mine` may not roll out for a learner that announced
// `learners_hash` (its RolloutConfigHash) and the config `learners` (nullptr when its text did not
// parse, `unreadable` saying why): "" when the hashes agree, else the first rollout field that
// differs (ConfigDifference of the two RolloutParts).
std::string RolloutMismatch(const RunConfig& mine, std::uint64_t learners_hash,
                            const RunConfig* learners, const std::string& unreadable = "");

// q = -1 resolves to min(3, N - 1) here.
sim::SimParams ToSimParams(const RunConfig& config);

}  // namespace uavmec::config
