#include "rl/flop_model.h"

#include <stdexcept>

#include "rl/actor.h"

namespace uavmec::rl {
namespace {

double Figure(const UpdateStats& s, const char* name) {
  if (!s.Has(name)) {
    throw std::invalid_argument(std::string("FLOP count: the update did not report ") + name);
  }
  return s.Get(name);
}

}  // namespace

double ForwardFlop(const std::vector<int>& sizes) {
  double f = 0;
  for (std::size_t l = 0; l + 1 < sizes.size(); ++l) f += 2.0 * sizes[l] * sizes[l + 1];
  return f;
}

double ForwardBackwardFlop(const std::vector<int>& sizes) {
  return 3.0 * ForwardFlop(sizes) - 2.0 * sizes[0] * sizes[1];
}

double BackwardToInputFlop(const std::vector<int>& sizes, int rows) {
  return ForwardFlop(sizes) - 2.0 * (sizes[0] - rows) * sizes[1];
}

double RoundFlop(const config::RunConfig& config, const AgentLayout& layout,
                 const std::vector<UpdateStats>& stats) {
  const config::Network& net = config.network();
  const int od = layout.obs_dim, n = layout.num_uavs;
  const auto flight = LayerSizes(od, net.hidden(), net.layers(), kFlightDim);
  const auto alloc = LayerSizes(od, net.hidden(), net.layers(), layout.alloc_dim);
  const config::Run::Algorithm kind = config.run().algorithm();
  double flop = 0;
  if (kind == config::Run::DDPG || kind == config::Run::MADDPG) {
    const int ad = kFlightDim + layout.alloc_dim;
    const bool joint = kind == config::Run::MADDPG;
    const auto critic =
        LayerSizes(joint ? n * (od + ad) : od + ad, config.ddpg().hidden(), net.layers(), 1);
    const double per_sample = ForwardBackwardFlop(critic) + 2 * ForwardFlop(critic) +
                              BackwardToInputFlop(critic, ad) + ForwardBackwardFlop(flight) +
                              ForwardBackwardFlop(alloc) + ForwardFlop(flight) + ForwardFlop(alloc);
    const int minibatch = joint ? config.ddpg().maddpg_minibatch() : config.ddpg().minibatch();
    for (const UpdateStats& s : stats) {
      flop += Figure(s, "gradient_steps") * minibatch * per_sample;
    }
    return flop;
  }
  const int epochs = config.ppo().epochs();
  const auto critic = LayerSizes(od, net.hidden(), net.layers(), 1);
  const auto disc = LayerSizes(od + kFlightDim + layout.alloc_dim, net.hidden(), net.layers(), 1);
  double samples = 0;
  for (const UpdateStats& s : stats) {
    double per_sample = Figure(s, "flight_epochs") * ForwardBackwardFlop(flight) +
                        Figure(s, "alloc_epochs") * ForwardBackwardFlop(alloc);
    if (kind != config::Run::MAPPO) {
      per_sample += epochs * ForwardBackwardFlop(critic) + ForwardFlop(critic);
    }
    if (kind == config::Run::DPPOIL) {
      const double penalty = config.gail().gradient_penalty() > 0 ? 5 * ForwardFlop(disc) : 0;
      per_sample += Figure(s, "disc_epochs") * (2 * ForwardBackwardFlop(disc) + penalty);
      if (Figure(s, "disc_skip_checked") > 0) per_sample += 2 * ForwardFlop(disc);
      if (Figure(s, "alpha") > 0) per_sample += ForwardFlop(disc);
    }
    flop += s.samples * per_sample;
    samples += s.samples;
  }
  if (kind == config::Run::MAPPO) {
    const auto joint = LayerSizes(n * od, config.mappo().critic_hidden(), net.layers(), n);
    flop += samples / n * (epochs * ForwardBackwardFlop(joint) + ForwardFlop(joint));
  }
  return flop;
}

}  // namespace uavmec::rl
