// Contested streams, tried as an outsider on the run's domain would: a participant built from the
// landed IDL, no credentials, writing valid-looking samples where the workers and the learner
// read them, speaking after the real writers and before them, and a RunInfo forged from the
// learner's. Under run.on_contested STOP the learner stops before the contested batch with exit 7
// and a checkpoint, naming both writers; under FLAG the run goes on and says it is not
// reproducible. The real processes over real DDS, on the loopback profile.
#include "transport/contest.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <deque>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "config/config.h"
#include "fixture.h"
#include "process/process.h"
#include "rl/checkpoint_io.h"
#include "rl/trajectory.h"
#include "transport/convert.h"
#include "transport/endpoint.h"
#include "transport/entity.h"
#include "transport/qos.h"
#include "transport/sequence.h"

namespace uavmec {
namespace {

using testing::Process;
using testing::WaitFor;

// The run's RunInfo as a stranger in the partition sees it.
std::unique_ptr<uavmec_RunInfo> ReadRunInfo(const transport::RunSession& session) {
  transport::Reader<uavmec_RunInfo> reader(session.subscriber());
  auto info = std::make_unique<uavmec_RunInfo>();
  bool got = false;
  WaitFor(
      [&] {
        reader.Take([&](const uavmec_RunInfo& s, const dds_sample_info_t&) {
          std::memcpy(info.get(), &s, sizeof s);
          got = true;
        });
        return got;
      },
      30s);
  return got ? std::move(info) : nullptr;
}

// A stranger who knows the protocol: trajectories where the learner reads them, each UAV's
// weights in its UAV's partition, the states in group 0's.
class Stranger {
 public:
  Stranger(const std::string& run, int domain, const sim::SimParams& p)
      : run_(run), p_(p), session_(run, domain), trajectories_(session_.publisher()) {
    for (int u = 0; u < p.num_uavs; ++u) {
      uav_publishers_.emplace_back(session_.participant(), transport::UavPartition(run, u));
      weights_.emplace_back(uav_publishers_.back());
    }
    group0_ = std::make_unique<transport::Publisher>(session_.participant(),
                                                     transport::GroupPartition(run, 0));
    states_ = std::make_unique<transport::Writer<uavmec_UavState>>(*group0_);
    // A trajectory that passes every content check (finite, simplex allocations, 0/1 done flags).
    static_cast<rl::StepDims&>(fake_) = {p.ObsDim(), rl::kFlightDim, p.AllocDim()};
    fake_.replicas = 4;
    fake_.slots = p.slots;
    fake_.Resize();
    std::fill(fake_.alloc.begin(), fake_.alloc.end(), 1.0f / static_cast<float>(p.AllocDim()));
    std::fill(fake_.reward.begin(), fake_.reward.end(), 1000.0f);
    for (int r = 0; r < fake_.replicas; ++r) fake_.done[(p.slots - 1) * fake_.replicas + r] = 1;
  }

  const transport::RunSession& session() const { return session_; }
  transport::Writer<uavmec_Trajectory>& trajectories() { return trajectories_; }

  // Group 0's trajectory of `batch` for every UAV, played (it says) with version `batch`.
  void WriteBatch(std::int64_t batch) {
    for (int u = 0; u < p_.num_uavs; ++u) {
      fake_.uav = u;
      fake_.group = 0;
      fake_.policy_version = batch;
      fake_.first_episode = rl::BatchFirstEpisode(batch, 1, 0, 0, 4);
      fake_.fragment_seq = seq_++;
      transport::TrajectoryScratch keep;
      uavmec_Trajectory s;
      transport::BindTrajectory(fake_, run_, &keep, &s);
      trajectories_.Write(s);
    }
  }

  // For every UAV: weights of the wrong size, and of the right size but garbage, claiming the
  // real learner's incarnation and `version`; and a UavState outside the area.
  void WriteWeightsAndStates(const uavmec_RunInfo& info, std::int64_t version, std::int64_t batch) {
    std::vector<float> wrong_size(17, 0.5f), garbage_flight(info.flight_params, 3.0f),
        garbage_alloc(info.alloc_params, -3.0f), mean(p_.ObsDim(), 0.0f), var(p_.ObsDim(), 1.0f);
    for (int u = 0; u < p_.num_uavs; ++u) {
      for (int kind = 0; kind < 2; ++kind) {
        uavmec_PolicyWeights w;
        std::memset(&w, 0, sizeof w);
        w.uav = static_cast<std::uint32_t>(u);
        w.incarnation = info.incarnation;
        w.version = static_cast<std::uint32_t>(version);
        w.actor_kind = info.actor_kind;
        std::vector<std::uint32_t> flight_shape = {info.obs_dim, 32, 32, info.flight_dim},
                                   alloc_shape = {info.obs_dim, 32, 32, info.alloc_dim};
        transport::BindSequence(&w.flight_shape, flight_shape, uavmec_kMaxLayerDims, "s");
        transport::BindSequence(&w.alloc_shape, alloc_shape, uavmec_kMaxLayerDims, "s");
        transport::BindSequence(&w.flight_params, kind == 0 ? wrong_size : garbage_flight,
                                uavmec_kMaxActorParams, "f");
        transport::BindSequence(&w.alloc_params, kind == 0 ? wrong_size : garbage_alloc,
                                uavmec_kMaxActorParams, "a");
        transport::BindSequence(&w.obs_mean, mean, uavmec_kMaxObsDim, "m");
        transport::BindSequence(&w.obs_var, var, uavmec_kMaxObsDim, "v");
        weights_[u].Write(w);
      }
      std::vector<double> far(8, 1e6);
      uavmec_UavState st;
      transport::BindUavState(
          0, u, static_cast<std::uint32_t>(rl::BatchFirstEpisode(batch, 1, 0, 0, 4)), 0, far, &st);
      states_->Write(st);
    }
  }

 private:
  const std::string run_;
  const sim::SimParams p_;
  transport::RunSession session_;
  transport::Writer<uavmec_Trajectory> trajectories_;
  std::deque<transport::Publisher> uav_publishers_;
  std::vector<transport::Writer<uavmec_PolicyWeights>> weights_;
  std::unique_ptr<transport::Publisher> group0_;
  std::unique_ptr<transport::Writer<uavmec_UavState>> states_;
  rl::Trajectory fake_;
  std::uint32_t seq_ = 0;
};

bool StartsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

// The summary's record of a contested Trajectory stream: its writers, the first heard first.
nlohmann::json ContestedTrajectoryWriters(const nlohmann::json& summary) {
  for (const auto& c : summary["contested"]) {
    if (StartsWith(c["stream"].get<std::string>(), "Trajectory group 0 uav ")) return c["writers"];
  }
  return nlohmann::json::array();
}

class Contest : public Integration {
 protected:
  void SetUp() override {
    Integration::SetUp();
    stranger_name_ = transport::ThisProcessName();
  }
  // The stranger speaks after the real workers: it joins once the run is under way and writes,
  // over and over, trajectories for the batches the learner needs next, weights and states.
  // `to_workers`: the weights and states too, not only the trajectories.
  void StrangerSpeaksSecond(const sim::SimParams& p, Process& learner, bool to_workers) {
    Stranger stranger(run_, domain_, p);
    const auto info = ReadRunInfo(stranger.session());
    ASSERT_NE(info, nullptr);
    for (int rounds = 0; !learner.Wait(0ms).has_value() && rounds < 400; ++rounds) {
      const std::int64_t batch = std::max(0, MetricsRows());
      stranger.WriteBatch(batch);
      stranger.WriteBatch(batch + 1);
      if (to_workers) stranger.WriteWeightsAndStates(*info, batch + 1, batch);
      std::this_thread::sleep_for(100ms);
    }
  }
  std::string stranger_name_;  // this test process, as its writers announce it
};

// FLAG: the stranger's samples are dropped as impostors, the run ends on the weights of the
// clean run of the seed (the in-process driver's), and it says the result may not stand.
TEST_F(Contest, AStrangerSpeakingSecondIsFlaggedAndTheRunEndsClean) {
  // 200 versions: a shorter run could finish, on a loaded machine, before the stranger's first
  // weights had matched any worker, and prove nothing about them.
  const std::string cfg_path =
      Config("episodes: 800 seed: 11 on_contested: FLAG contest_grace_s: 1");
  const sim::SimParams p = config::ToSimParams(config::LoadConfigFile(cfg_path));
  auto learner = Learner(cfg_path, "ppo");
  auto workers = Workers(cfg_path);
  ASSERT_TRUE(WaitFor([&] { return MetricsRows() >= 2; }, 60s)) << learner->Log();
  StrangerSpeaksSecond(p, *learner, true);
  ExpectExit(*learner, 0, 90s, "learner");
  for (auto& w : workers) ExpectExit(*w, 0, 20s, "worker");
  const auto s = Summary();
  EXPECT_GT(s["drops"].value("impostor", 0), 0) << s.dump();
  EXPECT_FALSE(s["reproducible"].get<bool>()) << s.dump();
  EXPECT_TRUE(StartsWith(s["not_reproducible_because"], "contested stream(s): ")) << s.dump();
  EXPECT_EQ(s["on_contested"], "FLAG");
  const auto writers = ContestedTrajectoryWriters(s);
  ASSERT_EQ(writers.size(), 2u) << s.dump();
  EXPECT_TRUE(StartsWith(writers[0]["process"], "uavmec_worker@")) << s.dump();
  EXPECT_GT(writers[0]["used"].get<int>(), 0) << s.dump();
  EXPECT_EQ(writers[1]["process"], stranger_name_) << s.dump();
  EXPECT_EQ(writers[1]["used"].get<int>(), 0) << s.dump();
  EXPECT_NE(writers[0]["participant"], writers[1]["participant"]);
  for (auto& w : workers) {
    EXPECT_TRUE(Contains(w->Log(), "dropped PolicyWeights")) << w->Log();
    EXPECT_TRUE(Contains(w->Log(), "contested stream PolicyWeights uav ")) << w->Log();
  }
  Process inprocess({Bin("uavmec_learner"), "--inprocess", "--quiet", "--config", cfg_path,
                     "--algo", "ppo", "--out", dir() + "/inprocess"},
                    dir() + "/inprocess.log");
  ExpectExit(inprocess, 0, 60s, "in-process learner");
  EXPECT_EQ(WeightsHash(dir() + "/run/latest.ckpt"), WeightsHash(dir() + "/inprocess/latest.ckpt"));
}

// STOP (the default): the learner stops before the batch in which the second writer appeared,
// exit 7, with the checkpoint of the state before it and a summary naming both writers. (The
// stranger writes trajectories only: a worker stopped by contested weights would unmatch its
// stream, which the stranger would then take over as a restarted worker may.)
TEST_F(Contest, AStrangerSpeakingSecondStopsTheRunBeforeTheContestedBatch) {
  const std::string cfg_path = Config("episodes: 800 seed: 11 contest_grace_s: 1");
  const sim::SimParams p = config::ToSimParams(config::LoadConfigFile(cfg_path));
  auto learner = Learner(cfg_path, "ppo");
  auto workers = Workers(cfg_path);
  ASSERT_TRUE(WaitFor([&] { return MetricsRows() >= 2; }, 60s)) << learner->Log();
  StrangerSpeaksSecond(p, *learner, false);
  ExpectExit(*learner, process::kExitContested, 30s, "learner");
  EXPECT_TRUE(Contains(learner->Log(), "run.on_contested STOP")) << learner->Log();
  const auto s = Summary();
  EXPECT_FALSE(s["finished"].get<bool>());
  const std::string why = s["stopped_because"];
  EXPECT_TRUE(StartsWith(why, "contested: ")) << why;
  EXPECT_TRUE(Contains(why, "uavmec_worker@")) << why;
  EXPECT_TRUE(Contains(why, stranger_name_)) << why;
  const auto writers = ContestedTrajectoryWriters(s);
  ASSERT_EQ(writers.size(), 2u) << s.dump();
  EXPECT_EQ(writers[1]["process"], stranger_name_);
  EXPECT_EQ(writers[1]["used"].get<int>(), 0) << s.dump();
  // The checkpoint is the state the summary reports, before any of the stranger's batches.
  EXPECT_EQ(rl::ReadCheckpointFile(dir() + "/run/latest.ckpt").version(),
            s["version"].get<std::int64_t>())
      << s.dump();
  EXPECT_EQ(MetricsRows(), s["updates"].get<int>()) << "an update after the contest";
}

// A worker's streams contested: the stranger's weights claim the learner's incarnation in every
// UAV's partition; under STOP every worker exits 7 naming the learner's writer and the stranger's.
TEST_F(Contest, ContestedWeightsStopEveryWorker) {
  const std::string cfg_path = Config("episodes: 800 seed: 11 contest_grace_s: 1");
  const sim::SimParams p = config::ToSimParams(config::LoadConfigFile(cfg_path));
  auto learner = Learner(cfg_path, "ppo");
  auto workers = Workers(cfg_path);
  ASSERT_TRUE(WaitFor([&] { return MetricsRows() >= 2; }, 60s)) << learner->Log();
  Stranger stranger(run_, domain_, p);
  const auto info = ReadRunInfo(stranger.session());
  ASSERT_NE(info, nullptr);
  for (int rounds = 0; rounds < 100; ++rounds) {
    stranger.WriteWeightsAndStates(*info, MetricsRows() + 1, MetricsRows());
    if (std::all_of(workers.begin(), workers.end(),
                    [](const auto& w) { return w->Wait(0ms).has_value(); }))
      break;
    std::this_thread::sleep_for(100ms);
  }
  for (auto& w : workers) {
    ExpectExit(*w, process::kExitContested, 30s, "worker");
    EXPECT_TRUE(Contains(w->Log(), "contested: PolicyWeights uav ")) << w->Log();
    EXPECT_TRUE(Contains(w->Log(), "uavmec_learner@")) << w->Log();
    EXPECT_TRUE(Contains(w->Log(), stranger_name_)) << w->Log();
  }
}

// A stranger that speaks first owns the streams until the real workers appear beside it; the
// learner cannot tell which is real, but it stops then, and names the first writer as the one
// whose samples were used.
TEST_F(Contest, AStrangerSpeakingFirstIsNamedWhenTheWorkersArrive) {
  const std::string cfg_path = Config("episodes: 800 seed: 11 contest_grace_s: 1");
  const sim::SimParams p = config::ToSimParams(config::LoadConfigFile(cfg_path));
  auto learner = Learner(cfg_path, "ppo");
  Stranger stranger(run_, domain_, p);
  ASSERT_NE(ReadRunInfo(stranger.session()), nullptr);
  ASSERT_TRUE(stranger.trajectories().WaitForMatch(DDS_SECS(30)));
  // Batches 0 and 1 before any worker exists: the learner trains on them.
  stranger.WriteBatch(0);
  ASSERT_TRUE(WaitFor([&] { return MetricsRows() >= 1; }, 30s)) << learner->Log();
  stranger.WriteBatch(1);
  ASSERT_TRUE(WaitFor([&] { return MetricsRows() >= 2; }, 30s)) << learner->Log();
  auto workers = Workers(cfg_path);
  ExpectExit(*learner, process::kExitContested, 60s, "learner");
  const auto s = Summary();
  const auto writers = ContestedTrajectoryWriters(s);
  ASSERT_EQ(writers.size(), 2u) << s.dump();
  EXPECT_EQ(writers[0]["process"], stranger_name_) << s.dump();
  EXPECT_EQ(writers[0]["used"].get<int>(), 2) << s.dump();
  EXPECT_TRUE(StartsWith(writers[1]["process"], "uavmec_worker@")) << s.dump();
  EXPECT_EQ(writers[1]["used"].get<int>(), 0) << s.dump();
  EXPECT_EQ(s["version"].get<int>(), 2) << s.dump();
  // The workers, left waiting by the stopped learner, are stopped by their Process's end.
}

// A RunInfo copied from the learner's, its incarnation included, with another config hash: the
// learner, which reads its own RunInfo back, sees a second writer claim its incarnation and
// stops, instead of the expert refusing a "config mismatch" and the learner waiting forever.
TEST_F(Contest, AForgedRunInfoStopsTheLearnerNamingTheForger) {
  const std::string cfg_path = Config("episodes: 800 seed: 11 contest_grace_s: 1");
  auto learner = Learner(cfg_path, "ppo");
  transport::RunSession forger(run_, domain_);
  const auto info = ReadRunInfo(forger);
  ASSERT_NE(info, nullptr);
  transport::Writer<uavmec_RunInfo> writer(forger.publisher());
  info->config_hash ^= 1;
  writer.Write(*info);
  ExpectExit(*learner, process::kExitContested, 30s, "learner");
  const std::string why = Summary()["stopped_because"];
  EXPECT_TRUE(StartsWith(why, "contested: RunInfo has 2 writers: uavmec_learner@")) << why;
  EXPECT_TRUE(Contains(why, stranger_name_)) << why;
}

}  // namespace
}  // namespace uavmec
