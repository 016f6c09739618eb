// The arithmetic an update does, in FLOP: the numerator of the floor fraction that
// uavmec_bench_learner and every training run report (docs/throughput.md). The floor of a piece
// of work is its FLOP over the 64-wide GEMM rate (nn/gemm_rate.h) times the threads it ran on.
//
// Convention: only the dense layers' products count, 2 FLOP per multiply-add. A layer of `in`
// inputs and `out` outputs on B columns costs 2 B in out forward; its backward costs as much
// again for the weight gradient dW and as much for the delta dX to the layer below, except the
// first layer's dX (no gradient is wanted for the input). Biases, activations, losses, the
// distributions' special functions, gradient clipping and Adam are left out: they are what the
// floor fraction shows the update losing to everything that is not a product.
#pragma once

#include <vector>

#include "config.pb.h"
#include "rl/algorithm.h"

namespace uavmec::rl {

// Per sample (one column), for a network of layer sizes {input, hidden..., output}.
double ForwardFlop(const std::vector<int>& sizes);
// Forward, dW of every layer and dX of every layer but the first.
double ForwardBackwardFlop(const std::vector<int>& sizes);
// Backpropagation to `rows` of the input alone, no weight gradients (Mlp::BackwardToInput): the
// dX of every layer above the first and the first layer's dX for those rows.
double BackwardToInputFlop(const std::vector<int>& sizes, int rows);

// The FLOP of one update round of `config`'s algorithm, from what its agents reported in
// `stats` (one UpdateStats per agent updated, as Algorithm::Update returns them): the epochs
// target-KL early stopping left each policy, the discriminator's epochs, the gradient steps.
//   PPO    per sample: flight_epochs x FB(flight) + alloc_epochs x FB(alloc)
//                      + ppo.epochs x FB(critic) + F(critic) (the value pre-pass)
//   MAPPO  the policies as PPO; the centralised critic on one joint column per num_uavs agent
//          samples: ppo.epochs x FB(joint) + F(joint)
//   DPPOIL PPO, and per sample disc_epochs x (2 FB(disc) for the expert and agent pairs
//          + 5 F(disc) for the gradient penalty's input gradient and double backprop on one
//          interpolate) + 2 F(disc) when the skip check ran + F(disc) for the reward when
//          alpha > 0
//   DDPG, MADDPG  per gradient step and minibatch sample: FB(critic) + 2 F(critic) (target and
//          the actor step's forward) + BackwardToInput(critic, action rows) + FB(flight)
//          + FB(alloc) + F(flight) + F(alloc) (the target actor); MADDPG's critic reads the
//          joint observations and actions
// Throws std::invalid_argument naming the figure an agent's stats lack.
double RoundFlop(const config::RunConfig& config, const AgentLayout& layout,
                 const std::vector<UpdateStats>& stats);

}  // namespace uavmec::rl
