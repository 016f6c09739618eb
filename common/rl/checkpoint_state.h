// Moving the learner's state in and out of the checkpoint messages (idl/checkpoint.proto): one
// function per kind of state, used by the core and by every algorithm's checkpoint section. Each
// Load* checks the stored sizes against the live object and throws std::invalid_argument naming
// `what` on a mismatch, so a checkpoint of another config is refused, never half-loaded into
// memory it does not fit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "base/rng.h"
#include "checkpoint.pb.h"
#include "nn/mlp.h"
#include "nn/normalizer.h"
#include "nn/optimizer.h"

namespace uavmec::rl {

void SaveStats(const nn::RunningMeanStd& s, checkpoint::RunningStats* out);
void LoadStats(const checkpoint::RunningStats& in, nn::RunningMeanStd* s, const std::string& what);

void SaveAdam(const nn::Adam<float>& adam, checkpoint::AdamState* out);
void LoadAdam(const checkpoint::AdamState& in, nn::Adam<float>* adam, const std::string& what);

void SaveRng(const Rng& rng, google::protobuf::RepeatedField<std::uint64_t>* out);
void LoadRng(const google::protobuf::RepeatedField<std::uint64_t>& in, Rng* rng,
             const std::string& what);

// A network with its optimiser, and parameters stored after the Mlp's own (the flight policy's
// log-std): what one checkpoint::Network holds.
struct NetworkState {
  const char* name;
  nn::Mlp<float>* mlp;
  nn::Adam<float>* adam;   // null for a network without an optimiser (a target network)
  float* extra = nullptr;  // extra_size parameters stored after the Mlp's
  int extra_size = 0;
};

void SaveNetworks(const std::vector<NetworkState>& nets,
                  google::protobuf::RepeatedPtrField<checkpoint::Network>* out);
// Names, layer sizes and parameter counts must match, in order.
void LoadNetworks(const google::protobuf::RepeatedPtrField<checkpoint::Network>& in,
                  const std::vector<NetworkState>& nets, const std::string& who);

// FNV-1a over the bits of every network parameter the checkpoint holds (the agents' networks in
// order, then the algorithm's own): equal hashes mean bit-identical weights.
std::uint64_t WeightsHash(const checkpoint::Checkpoint& ckpt);

// The step of WeightsHash: FNV-1a 64 over the bits of n floats, continuing from h (start from
// kFnvOffsetBasis). Also what a reader of PolicyWeights computes over flight_params then
// alloc_params (docs/interop.md), to compare the weights on the wire with a checkpoint's.
inline constexpr std::uint64_t kFnvOffsetBasis = 1469598103934665603ULL;
std::uint64_t HashFloatBits(std::uint64_t h, const float* p, std::size_t n);

}  // namespace uavmec::rl
