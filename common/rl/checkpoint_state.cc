#include "rl/checkpoint_state.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace uavmec::rl {

void SaveStats(const nn::RunningMeanStd& s, checkpoint::RunningStats* out) {
  out->set_count(s.count());
  for (int d = 0; d < s.dim(); ++d) {
    out->add_mean(s.mean()[d]);
    out->add_m2(s.m2()[d]);
  }
}

void LoadStats(const checkpoint::RunningStats& in, nn::RunningMeanStd* s, const std::string& what) {
  if (in.mean_size() != s->dim() || in.m2_size() != s->dim()) {
    throw std::invalid_argument("checkpoint: " + what + " has " + std::to_string(in.mean_size()) +
                                " dimensions, expected " + std::to_string(s->dim()));
  }
  s->SetState(in.count(), {in.mean().data(), static_cast<std::size_t>(in.mean_size())},
              {in.m2().data(), static_cast<std::size_t>(in.m2_size())});
}

void SaveAdam(const nn::Adam<float>& adam, checkpoint::AdamState* out) {
  out->set_step(adam.step_count());
  const auto m = adam.first_moment(), v = adam.second_moment();
  out->mutable_m()->Add(m.begin(), m.end());
  out->mutable_v()->Add(v.begin(), v.end());
}

void LoadAdam(const checkpoint::AdamState& in, nn::Adam<float>* adam, const std::string& what) {
  if (static_cast<std::size_t>(in.m_size()) != adam->num_params() ||
      static_cast<std::size_t>(in.v_size()) != adam->num_params()) {
    throw std::invalid_argument("checkpoint: " + what + " optimiser state has " +
                                std::to_string(in.m_size()) + " values, expected " +
                                std::to_string(adam->num_params()));
  }
  std::copy(in.m().begin(), in.m().end(), adam->first_moment().begin());
  std::copy(in.v().begin(), in.v().end(), adam->second_moment().begin());
  adam->set_step_count(in.step());
}

void SaveRng(const Rng& rng, google::protobuf::RepeatedField<std::uint64_t>* out) {
  for (auto w : rng.state()) out->Add(w);
}

void LoadRng(const google::protobuf::RepeatedField<std::uint64_t>& in, Rng* rng,
             const std::string& what) {
  Rng::State s;
  if (in.size() != static_cast<int>(s.size())) {
    throw std::invalid_argument("checkpoint: " + what + " RNG state has " +
                                std::to_string(in.size()) + " words, expected 4");
  }
  std::copy(in.begin(), in.end(), s.begin());
  rng->set_state(s);
}

void SaveNetworks(const std::vector<NetworkState>& nets,
                  google::protobuf::RepeatedPtrField<checkpoint::Network>* out) {
  for (const NetworkState& net : nets) {
    checkpoint::Network* n = out->Add();
    n->set_name(net.name);
    for (int s : net.mlp->sizes()) n->add_layer_sizes(s);
    const auto p = net.mlp->params();
    n->mutable_params()->Add(p.begin(), p.end());
    n->mutable_params()->Add(net.extra, net.extra + net.extra_size);
    if (net.adam) SaveAdam(*net.adam, n->mutable_adam());
  }
}

void LoadNetworks(const google::protobuf::RepeatedPtrField<checkpoint::Network>& in,
                  const std::vector<NetworkState>& nets, const std::string& who) {
  if (in.size() != static_cast<int>(nets.size())) {
    throw std::invalid_argument("checkpoint: " + who + " has " + std::to_string(in.size()) +
                                " networks, expected " + std::to_string(nets.size()));
  }
  // Everything is checked before anything is copied.
  for (std::size_t k = 0; k < nets.size(); ++k) {
    const checkpoint::Network& n = in[static_cast<int>(k)];
    const NetworkState& net = nets[k];
    const std::string what = who + " " + net.name;
    if (n.name() != net.name) {
      throw std::invalid_argument("checkpoint: " + who + " network " + std::to_string(k) + " is '" +
                                  n.name() + "', expected '" + net.name + "'");
    }
    const std::vector<int> sizes(n.layer_sizes().begin(), n.layer_sizes().end());
    if (sizes != net.mlp->sizes()) {
      throw std::invalid_argument("checkpoint: " + what + " layer sizes differ from the config's");
    }
    const std::size_t expect = net.mlp->num_params() + static_cast<std::size_t>(net.extra_size);
    if (static_cast<std::size_t>(n.params_size()) != expect) {
      throw std::invalid_argument("checkpoint: " + what + " has " +
                                  std::to_string(n.params_size()) + " parameters, expected " +
                                  std::to_string(expect));
    }
  }
  for (std::size_t k = 0; k < nets.size(); ++k) {
    const checkpoint::Network& n = in[static_cast<int>(k)];
    const NetworkState& net = nets[k];
    const auto mlp_end = n.params().begin() + static_cast<long>(net.mlp->num_params());
    std::copy(n.params().begin(), mlp_end, net.mlp->params().begin());
    std::copy(mlp_end, n.params().end(), net.extra);
    if (net.adam) LoadAdam(n.adam(), net.adam, who + " " + net.name);
  }
}

std::uint64_t HashFloatBits(std::uint64_t h, const float* p, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t bits;
    std::memcpy(&bits, &p[i], sizeof bits);
    h = (h ^ bits) * 1099511628211ULL;
  }
  return h;
}

std::uint64_t WeightsHash(const checkpoint::Checkpoint& ckpt) {
  std::uint64_t h = kFnvOffsetBasis;
  auto add = [&h](const checkpoint::Network& net) {
    h = HashFloatBits(h, net.params().data(), static_cast<std::size_t>(net.params_size()));
  };
  for (const auto& agent : ckpt.agents()) {
    for (const auto& net : agent.networks()) add(net);
  }
  for (const auto& net : ckpt.algorithm_state().networks()) add(net);
  return h;
}

}  // namespace uavmec::rl
