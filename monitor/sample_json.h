// What `uavmec_monitor echo TOPIC` prints: each sample as a JSON object. RunInfo and the status
// topics are printed whole (RunInfo's config_text as a string); the bulky topics are summarised:
// who sent it, which version, the sizes, and the L2 norm of each float array, which is what an
// operator checks (did the weights move, is anything NaN) without a megabyte per line.
#pragma once

#include <nlohmann/json.hpp>

#include "uavmec.h"

namespace uavmec::monitor {

nlohmann::ordered_json ToJson(const uavmec_RunInfo& s);
nlohmann::ordered_json ToJson(const uavmec_LearnerStatus& s);
nlohmann::ordered_json ToJson(const uavmec_WorkerStatus& s);
nlohmann::ordered_json ToJson(const uavmec_ExpertStatus& s);
nlohmann::ordered_json ToJson(
    const uavmec_UavState& s);  // whole: positions are 2 x replicas doubles
nlohmann::ordered_json Summary(const uavmec_Trajectory& s);
nlohmann::ordered_json Summary(const uavmec_PolicyWeights& s);
nlohmann::ordered_json Summary(const uavmec_ExpertSamples& s);

// Euclidean norm of a float sequence; NaN if any element is NaN or infinite (then so is the
// norm of what the learner would compute from it).
double L2Norm(const float* values, unsigned length);

}  // namespace uavmec::monitor
