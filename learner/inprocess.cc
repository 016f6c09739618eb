#include "learner/inprocess.h"

#include <exception>
#include <thread>
#include <vector>

#include "base/rng.h"
#include "config/config.h"
#include "learner/run_driver.h"
#include "rl/rollout.h"
#include "sim/world.h"

namespace uavmec::learner {
namespace {

// The worlds of every group stepped in this process, feeding the core batch by batch on the same
// schedule as sync workers over DDS: batch b with version max(0, b - sync_lag). With lag 1 the
// next batch is played on a second thread while the update runs (the actors hold a copy of the
// weights, so the two share nothing but the core's finished trajectories). After a resume the
// first batch is played with the resumed version: older weights are not kept.
class InProcessFeed : public LearnerFeed {
 public:
  explicit InProcessFeed(const config::RunConfig& cfg)
      : cfg_(cfg),
        params_(config::ToSimParams(cfg)),
        layout_(sim::Layout::Generate(params_)),
        replicas_(cfg.run().replicas()),
        groups_(cfg.run().groups()),
        seed_(cfg.run().seed()),
        pipelined_(cfg.run().sync() && cfg.run().sync_lag() > 0),
        world_(params_, layout_, replicas_),
        sampling_(params_.num_uavs),
        actor_versions_(params_.num_uavs) {}

  // The rollout thread is joined on every path out of the run, so an exception in the update
  // ends the run with an error, not std::terminate.
  ~InProcessFeed() override {
    if (rollout_.joinable()) rollout_.join();
  }

  void Start(rl::LearnerCore& core, std::int64_t /*resumed_version*/) override {
    if (!core.NeedsExpert()) return;
    // The expert buffer, from episodes of their own seed (not the training tasks).
    const auto samples =
        rl::CollectExpertSamples(params_, layout_, replicas_, HashSeed({seed_, 0xe4e7u}), 0,
                                 cfg_.gail().expert_buffer_episodes());
    for (const auto& s : samples) core.AddExpertSamples(s);
  }

  void Begin(rl::LearnerCore& core) override {
    for (int u = 0; u < params_.num_uavs; ++u) {
      actors_.emplace_back(params_.ObsDim(), params_.AllocDim(), cfg_.network().hidden(),
                           cfg_.network().layers(), core.algorithm().actor_kind());
      actors_.back().ImportWeights(core.Weights(u));
      actor_versions_[u] = core.version(u);
      recorders_.emplace_back(u, replicas_, params_.slots, params_.ObsDim(), params_.AllocDim());
    }
    next_batch_ = core.min_version();
    Play(next_batch_++, &ahead_);
    Hand(core);
  }

  void Gather(rl::LearnerCore& core) override {
    const std::int64_t episodes_per_batch = static_cast<std::int64_t>(groups_) * replicas_;
    if (!pipelined_ || core.episodes() + episodes_per_batch >= cfg_.run().episodes()) return;
    rollout_ = std::thread([this, batch = next_batch_++] {
      try {
        Play(batch, &ahead_);
      } catch (...) {
        rollout_error_ = std::current_exception();
      }
    });
  }

  bool ReadyToUpdate(const rl::LearnerCore&) const override { return true; }

  void Updated(rl::LearnerCore& core, bool) override {
    if (rollout_.joinable()) rollout_.join();
    if (rollout_error_) std::rethrow_exception(rollout_error_);
    for (int u = 0; u < params_.num_uavs; ++u) {
      actors_[u].ImportWeights(core.Weights(u));
      actor_versions_[u] = core.version(u);
    }
  }

  void AfterRound(rl::LearnerCore& core, double) override {
    if (!pipelined_ && core.episodes() < cfg_.run().episodes()) Play(next_batch_++, &ahead_);
    Hand(core);
  }

  bool CanIdle() const override { return false; }
  std::string WaitingFor(const rl::LearnerCore&) const override { return ""; }
  // Every slot sees every peer's true position and the schedule is fixed: always reproducible.
  std::string NotReproducibleBecause(const rl::LearnerCore&) const override { return ""; }

 private:
  // Plays batch `batch` of every group with the weights in actors_ into `played`.
  void Play(std::int64_t batch, std::vector<rl::Trajectory>* played) {
    for (int g = 0; g < groups_; ++g) {
      const std::int64_t first = rl::BatchFirstEpisode(batch, groups_, g, 0, replicas_);
      world_.Reset(seed_, first);
      for (int u = 0; u < params_.num_uavs; ++u) {
        recorders_[u].Begin(g, first, actor_versions_[u], fragment_);
        sampling_[u].Seed(rl::SamplingSeed(seed_, first, u));
        actors_[u].set_exploration(rl::ExplorationAt(cfg_, actor_versions_[u]));
      }
      rl::PlayRecorded(world_, actors_, sampling_.data(), recorders_.data());
      for (int u = 0; u < params_.num_uavs; ++u) {
        played->push_back(std::move(recorders_[u].trajectory()));
      }
    }
    ++fragment_;
  }

  void Hand(rl::LearnerCore& core) {
    for (auto& t : ahead_) core.AddTrajectory(std::move(t));
    ahead_.clear();
  }

  const config::RunConfig cfg_;
  const sim::SimParams params_;
  const sim::Layout layout_;
  const int replicas_, groups_;
  const std::uint64_t seed_;
  const bool pipelined_;
  sim::World world_;  // one world stepped for each group in turn: the work of G worker groups
  std::vector<rl::Actor> actors_;
  std::vector<rl::TrajectoryRecorder> recorders_;
  std::vector<Rng> sampling_;
  std::vector<std::int64_t> actor_versions_;
  std::vector<rl::Trajectory> ahead_;  // played, not yet handed to the core
  std::int64_t next_batch_ = 0;
  std::uint64_t fragment_ = 0;
  std::thread rollout_;
  std::exception_ptr rollout_error_;
};

}  // namespace

int RunInProcess(const LearnerOptions& o, const DriverHooks& hooks) {
  RunDriver driver(o, hooks);
  InProcessFeed feed(o.config);
  return driver.Run(feed);
}

}  // namespace uavmec::learner
