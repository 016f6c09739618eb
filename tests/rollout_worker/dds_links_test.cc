// Who receives what (docs/architecture.md, "Who receives what"), counted at the reader over real
// DDS on loopback: a worker receives only its own world's UavState and only its own UAV's
// PolicyWeights. The partitions keep the rest from its process, so its reader never takes them.
#include "rollout_worker/dds_links.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <string>
#include <thread>
#include <vector>

#include "config/config.h"
#include "process/process.h"
#include "transport/convert.h"
#include "transport/qos.h"
#include "transport/sequence.h"

namespace uavmec::worker {
namespace {

using namespace std::chrono_literals;

class DdsLinks : public ::testing::Test {
 protected:
  void SetUp() override {
    setenv("CYCLONEDDS_URI",
           (std::string("file://") + UAVMEC_SOURCE_DIR + "/deploy/dds/loopback.xml").c_str(), 1);
    run_ = "links-" + std::to_string(getpid());
    domain_ = 10 + getpid() % 200;
    cfg_ = config::DefaultConfig();
    params_ = config::ToSimParams(cfg_);
    dims_.num_uavs = params_.num_uavs;
    dims_.obs_dim = params_.ObsDim();
    dims_.flight_dim = 2;
    dims_.alloc_dim = params_.AllocDim();
    dims_.slots = params_.slots;
    dims_.replicas = 1;
  }
  process::OnceLog logged_;
  transport::ContestLedger contests_;  // run.on_contested STOP
  std::string run_;
  int domain_ = 0;
  config::RunConfig cfg_;
  sim::SimParams params_;
  transport::RunDims dims_;
};

// A peer's state inside its sub-area (UAV u's cell centre).
std::vector<double> CentreOf(const sim::SimParams& p, int uav) {
  const sim::Bounds b = sim::SubAreaBounds(p, uav);
  return {(b.x0 + b.x1) / 2, (b.y0 + b.y1) / 2};
}

TEST_F(DdsLinks, AWorkerOfGroupOneReceivesNoStateOfGroupZero) {
  transport::RunSession a(run_, domain_), b(run_, domain_), c(run_, domain_);
  DdsStateLink g0u0(a, run_, params_, dims_, 0, 0, &logged_, &contests_);
  DdsStateLink g0u1(b, run_, params_, dims_, 0, 1, &logged_, &contests_);
  DdsStateLink g1u0(c, run_, params_, dims_, 1, 0, &logged_, &contests_);
  g0u0.WaitForPeers(1);
  g0u1.WaitForPeers(1);
  constexpr int kSent = 5;
  for (int slot = 0; slot < kSent; ++slot) {
    g0u1.Send(7, static_cast<std::uint32_t>(slot), CentreOf(params_, 1));
    std::this_thread::sleep_for(10ms);
  }
  int peer_states = 0;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (peer_states < kSent && std::chrono::steady_clock::now() < deadline) {
    g0u0.WaitForData(50'000'000);
    g0u0.Receive([&](const PeerState& s) {
      EXPECT_EQ(s.uav, 1);
      EXPECT_EQ(s.episode, 7u);
      ++peer_states;
    });
  }
  EXPECT_EQ(peer_states, kSent) << "the world's own peer receives every state";
  std::this_thread::sleep_for(200ms);
  g1u0.Receive([](const PeerState&) { ADD_FAILURE() << "a state of another world"; });
  EXPECT_EQ(g1u0.samples_taken(), 0) << "another world's states reached this worker's reader";
  EXPECT_EQ(g0u0.samples_taken(), kSent);
}

// A second writer of a peer's state while the peer's own is there: under STOP the link throws
// exit 7 naming both writers (the peer's first, with what each sent), under FLAG it records the
// stream and goes on with the peer's states alone.
TEST_F(DdsLinks, ASecondWriterOfAPeersStateIsAContest) {
  for (const bool stop : {true, false}) {
    transport::ContestLedger contests(stop);
    transport::RunSession a(run_, domain_), b(run_, domain_), c(run_, domain_);
    DdsStateLink g0u0(a, run_, params_, dims_, 0, 0, &logged_, &contests);
    DdsStateLink g0u1(b, run_, params_, dims_, 0, 1, &logged_, &contests_);
    const transport::Publisher group0(c.participant(), transport::GroupPartition(run_, 0));
    transport::Writer<uavmec_UavState> stranger(group0);
    g0u0.WaitForPeers(1);
    ASSERT_TRUE(stranger.WaitForMatch(DDS_SECS(10), 2));  // both workers' readers
    std::this_thread::sleep_for(300ms);
    g0u1.Send(7, 0, CentreOf(params_, 1));
    std::this_thread::sleep_for(100ms);
    uavmec_UavState forged;
    const std::vector<double> centre = CentreOf(params_, 1);  // bound, not copied
    transport::BindUavState(0, 1, 7, 1, centre, &forged);
    stranger.Write(forged);
    std::string stopped;
    int states = 0;
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (!contests.any() && std::chrono::steady_clock::now() < deadline) {
      g0u0.WaitForData(50'000'000);
      try {
        g0u0.Receive([&](const PeerState&) { ++states; });
      } catch (const process::ExitError& e) {
        EXPECT_EQ(e.code(), process::kExitContested);
        stopped = e.what();
      }
    }
    ASSERT_TRUE(contests.any()) << "the second writer was not seen";
    EXPECT_EQ(states, 1) << "only the peer's own state is used";
    EXPECT_EQ(contests.ContestedList(), "UavState group 0 uav 1");
    const auto writers = contests.WritersOf(transport::Stream{"UavState", 0, 1});
    ASSERT_EQ(writers.size(), 2u);
    EXPECT_EQ(writers[0].used, 1);
    EXPECT_EQ(writers[1].used, 0);
    EXPECT_NE(writers[0].name.participant, writers[1].name.participant);
    if (stop) {
      EXPECT_NE(stopped.find("contested: UavState group 0 uav 1 has 2 writers: "),
                std::string::npos)
          << stopped;
    } else {
      EXPECT_EQ(stopped, "") << "FLAG does not stop";
    }
  }
}

// UAV 1 at (100, 100), in UAV 0's cell: outside its own, so dropped as a bad sample when flights
// are clipped to the cell, and a peer's state like any other with scenario.free_flight.
TEST_F(DdsLinks, APeerOutsideItsCellIsAcceptedOnlyWithFreeFlight) {
  for (const bool free : {false, true}) {
    sim::SimParams p = params_;
    p.free_flight = free;
    const std::string run = run_ + (free ? "-free" : "-clip");
    transport::RunSession a(run, domain_), b(run, domain_);
    DdsStateLink u0(a, run, p, dims_, 0, 0, &logged_, &contests_);
    DdsStateLink u1(b, run, p, dims_, 0, 1, &logged_, &contests_);
    u0.WaitForPeers(1);
    u1.WaitForPeers(1);
    constexpr int kSent = 3;
    for (int slot = 0; slot < kSent; ++slot) {
      u1.Send(7, static_cast<std::uint32_t>(slot), {100.0, 100.0});
      std::this_thread::sleep_for(10ms);
    }
    int accepted = 0;
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (u0.samples_taken() < kSent && std::chrono::steady_clock::now() < deadline) {
      u0.WaitForData(50'000'000);
      u0.Receive([&](const PeerState& s) {
        EXPECT_DOUBLE_EQ(s.positions[0], 100.0);
        ++accepted;
      });
    }
    EXPECT_EQ(u0.samples_taken(), kSent) << "free_flight " << free;
    EXPECT_EQ(accepted, free ? kSent : 0) << "free_flight " << free;
  }
}

TEST_F(DdsLinks, AWorkerOfUavTwoReceivesNoWeightsOfUavZero) {
  transport::RunSession learner(run_, domain_), w0(run_, domain_), w2(run_, domain_);
  DdsLearnerLink uav0(w0, cfg_, dims_, run_, 0, 0, &logged_, &contests_);
  DdsLearnerLink uav2(w2, cfg_, dims_, run_, 0, 2, &logged_, &contests_);
  // The learner's side, as the DDS feed has it: one publisher per UAV partition.
  std::deque<transport::Publisher> publishers;
  std::vector<transport::Writer<uavmec_PolicyWeights>> writers;
  for (int u = 0; u < 4; ++u) {
    publishers.emplace_back(learner.participant(), transport::UavPartition(run_, u));
    writers.emplace_back(publishers.back());
  }
  std::vector<std::uint32_t> shape = {8, 8};
  std::vector<float> params(8, 0.5f);
  for (int u : {0, 2}) {
    for (std::uint32_t version = 0; version < 1; ++version) {
      uavmec_PolicyWeights w;
      std::memset(&w, 0, sizeof w);
      w.uav = static_cast<std::uint32_t>(u);
      w.version = version;
      w.incarnation = 0x11;
      transport::BindSequence(&w.flight_shape, shape, uavmec_kMaxLayerDims, "shape");
      transport::BindSequence(&w.flight_params, params, uavmec_kMaxActorParams, "params");
      writers[u].Write(w);
    }
  }
  // Transient-local: each link's reader gets its UAV's newest samples once matched.
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while ((uav0.weights_taken() == 0 || uav2.weights_taken() == 0) &&
         std::chrono::steady_clock::now() < deadline) {
    for (DdsLearnerLink* link : {&uav0, &uav2}) {
      link->WaitForWeights(50'000'000);
      link->TakeWeights(0x11, [](std::uint64_t, rl::ActorWeights) {});
    }
  }
  std::this_thread::sleep_for(300ms);
  for (DdsLearnerLink* link : {&uav0, &uav2}) {
    link->TakeWeights(0x11, [](std::uint64_t, rl::ActorWeights) {});
  }
  // One sample per UAV was written: each worker takes its own, and nothing of the other's.
  EXPECT_EQ(uav2.weights_taken(), 1) << "UAV 2's worker: its own weights only";
  EXPECT_EQ(uav0.weights_taken(), 1) << "UAV 0's worker: its own weights only";
}

}  // namespace
}  // namespace uavmec::worker
