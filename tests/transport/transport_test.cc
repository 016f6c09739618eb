// DDS transport tests on the loopback profile. Each test process uses its own domain id and each
// test its own run name (partition), so that parallel ctest runs and other DDS processes on the
// host cannot cross-talk.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "test_util.h"
#include "transport/check.h"
#include "transport/contest.h"
#include "transport/endpoint.h"
#include "transport/entity.h"
#include "transport/ownership.h"
#include "transport/qos.h"
#include "transport/run_member.h"
#include "transport/sequence.h"
#include "transport/validate.h"

extern char** environ;

namespace uavmec::transport {
namespace {

using testing::SmallDims;
using testing::ToVector;
using testing::TrajectoryData;
using testing::WeightsData;

constexpr dds_duration_t kMatchTimeout = DDS_SECS(3);
constexpr dds_duration_t kDataTimeout = DDS_SECS(3);
// How long to wait for something that must not happen.
constexpr dds_duration_t kAbsenceWait = DDS_MSECS(300);

std::string ProfileUri(const char* file) {
  return std::string("file://") + UAVMEC_SOURCE_DIR + "/deploy/dds/" + file;
}

// A domain id of this process, in [10, 210): away from the default domain 0 that running processes
// use; high ids with MaxAutoParticipantIndex 100 still map to valid ports.
dds_domainid_t TestDomain() { return 10 + static_cast<dds_domainid_t>(getpid() % 200); }

// A run name unique to this process and test.
std::string RunName(const std::string& suffix = "") {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return "t" + std::to_string(getpid()) + "_" + info->name() + suffix;
}

class TransportTest : public ::testing::Test {
 protected:
  // The domain reads CYCLONEDDS_URI when its first participant is created; no participant outlives
  // a test, so each test starts from this profile.
  void SetUp() override { setenv("CYCLONEDDS_URI", ProfileUri("loopback.xml").c_str(), 1); }
};

// Publishes `sent` from one participant and receives it on another; returns what was received.
// `check` runs on the loaned sample.
template <typename T, typename Check>
void RoundTrip(const std::string& run, const T& sent, Check check) {
  RunSession a(run, TestDomain());
  RunSession b(run, TestDomain());
  Writer<T> writer(a.publisher());
  Reader<T> reader(b.subscriber());
  ASSERT_TRUE(writer.WaitForMatch(kMatchTimeout));
  ASSERT_TRUE(reader.WaitForMatch(kMatchTimeout));
  writer.Write(sent);
  ASSERT_TRUE(reader.WaitForData(kDataTimeout));
  const size_t n = reader.Take([&](const T& got, const dds_sample_info_t& info) {
    EXPECT_EQ(info.instance_state, DDS_IST_ALIVE);
    check(got);
  });
  EXPECT_EQ(n, 1u);
}

TEST_F(TransportTest, TrajectoryRoundTrip) {
  const TrajectoryData data(SmallDims());
  RoundTrip(RunName(), data.sample, [&](const uavmec_Trajectory& got) {
    EXPECT_STREQ(got.run_id, "test_run");
    EXPECT_EQ(got.group, 7u);
    EXPECT_EQ(got.uav, 1u);
    EXPECT_EQ(got.replicas, 3u);
    EXPECT_EQ(got.episode, 96u);
    EXPECT_EQ(got.policy_version, 4u);
    EXPECT_EQ(got.fragment_seq, 2u);
    EXPECT_EQ(got.steps, 12u);
    EXPECT_EQ(got.obs_dim, 5u);
    EXPECT_EQ(got.flight_dim, 2u);
    EXPECT_EQ(got.alloc_dim, 3u);
    EXPECT_EQ(ToVector(got.obs), data.obs);
    EXPECT_EQ(ToVector(got.a1), data.a1);
    EXPECT_EQ(ToVector(got.a2), data.a2);
    EXPECT_EQ(ToVector(got.logp_flight), data.logp_flight);
    EXPECT_EQ(ToVector(got.logp_alloc), data.logp_alloc);
    EXPECT_EQ(ToVector(got.reward), data.reward);
    EXPECT_EQ(ToVector(got.reward_terms), data.reward_terms);
    EXPECT_EQ(ToVector(got.done), data.done);
    EXPECT_EQ(ToVector(got.offloads), data.offloads);
    EXPECT_EQ(ToVector(got.violations), data.violations);
    EXPECT_EQ(ToVector(got.f_total), data.f_total);
    EXPECT_EQ(ToVector(got.t_total), data.t_total);
    EXPECT_EQ(ToVector(got.e_move), data.e_move);
    EXPECT_EQ(ToVector(got.e_comp), data.e_comp);
    EXPECT_TRUE(CheckTrajectory(got, SmallDims()).ok());
  });
}

TEST_F(TransportTest, PolicyWeightsRoundTrip) {
  const WeightsData data(SmallDims(), 1, 9);
  RoundTrip(RunName(), data.sample, [&](const uavmec_PolicyWeights& got) {
    EXPECT_EQ(got.uav, 1u);
    EXPECT_EQ(got.version, 9u);
    EXPECT_EQ(ToVector(got.flight_shape), data.flight_shape);
    EXPECT_EQ(ToVector(got.alloc_shape), data.alloc_shape);
    EXPECT_EQ(ToVector(got.flight_params), data.flight_params);
    EXPECT_EQ(ToVector(got.alloc_params), data.alloc_params);
    EXPECT_EQ(ToVector(got.obs_mean), data.obs_mean);
    EXPECT_EQ(ToVector(got.obs_var), data.obs_var);
    EXPECT_TRUE(CheckPolicyWeights(got, SmallDims()).ok());
  });
}

TEST_F(TransportTest, ExpertSamplesRoundTrip) {
  const RunDims dims = SmallDims();
  const std::vector<float> obs = testing::Ramp(6 * dims.obs_dim, 2);
  const std::vector<float> a1(6 * dims.flight_dim, 0.25f);  // the expert acts inside [-1, 1]
  const std::vector<float> a2(6 * dims.alloc_dim, 1.0f / dims.alloc_dim);
  uavmec_ExpertSamples sent{};
  sent.uav = 0;
  sent.seq = 3;
  sent.count = 6;
  sent.obs_dim = dims.obs_dim;
  sent.flight_dim = dims.flight_dim;
  sent.alloc_dim = dims.alloc_dim;
  BindSequence(&sent.obs, obs, uavmec_kMaxObsFloats, "obs");
  BindSequence(&sent.a1, a1, uavmec_kMaxFlightFloats, "a1");
  BindSequence(&sent.a2, a2, uavmec_kMaxAllocFloats, "a2");
  RoundTrip(RunName(), sent, [&](const uavmec_ExpertSamples& got) {
    EXPECT_EQ(got.seq, 3u);
    EXPECT_EQ(got.count, 6u);
    EXPECT_EQ(ToVector(got.obs), obs);
    EXPECT_EQ(ToVector(got.a1), a1);
    EXPECT_EQ(ToVector(got.a2), a2);
    EXPECT_TRUE(CheckExpertSamples(got, dims).ok());
  });
}

TEST_F(TransportTest, UavStateRoundTrip) {
  const std::vector<double> positions = {10, 20, 30.5, 40, 250, 499.75};
  uavmec_UavState sent{};
  sent.group = 2;
  sent.uav = 1;
  sent.episode = 48;
  sent.slot = 4;
  sent.replicas = 3;
  BindSequence(&sent.positions, positions, uavmec_kMaxPositionFloats, "positions");
  RoundTrip(RunName(), sent, [&](const uavmec_UavState& got) {
    EXPECT_EQ(got.group, 2u);
    EXPECT_EQ(got.uav, 1u);
    EXPECT_EQ(got.episode, 48u);
    EXPECT_EQ(got.slot, 4u);
    EXPECT_EQ(ToVector(got.positions), positions);
    EXPECT_TRUE(CheckUavState(got, SmallDims()).ok());
  });
}

TEST_F(TransportTest, RunInfoRoundTripWithCopies) {
  auto sent = std::make_unique<uavmec_RunInfo>();  // 64 KiB of inline config text
  std::memset(sent.get(), 0, sizeof(*sent));
  std::snprintf(sent->run_id, sizeof(sent->run_id), "%s", "run42");
  sent->protocol_version = uavmec_kProtocolVersion;
  sent->config_hash = 0x0123456789abcdefULL;
  sent->num_uavs = 4;
  sent->obs_dim = 82;
  sent->flight_dim = 2;
  sent->alloc_dim = 5;
  sent->slots = 30;
  sent->replicas = 16;
  sent->groups = 1;
  sent->flight_params = 9794;
  sent->alloc_params = 9797;
  sent->incarnation = 0xfeedfacecafebeefULL;
  sent->resumed_version = -1;
  const std::string text = "scenario { num_uavs: 4 }\n" + std::string(40000, 'x');
  std::snprintf(sent->config_text, sizeof(sent->config_text), "%s", text.c_str());

  RunSession a(RunName(), TestDomain());
  RunSession b(RunName(), TestDomain());
  Writer<uavmec_RunInfo> writer(a.publisher());
  writer.Write(*sent);
  // Transient-local: a reader created after the write still gets it.
  Reader<uavmec_RunInfo> reader(b.subscriber());
  ASSERT_TRUE(reader.WaitForData(kDataTimeout));
  std::vector<Sample<uavmec_RunInfo>> got = reader.TakeCopies(4);
  ASSERT_EQ(got.size(), 1u);
  const uavmec_RunInfo& info = got[0].data();
  EXPECT_STREQ(info.run_id, "run42");
  EXPECT_EQ(info.config_hash, 0x0123456789abcdefULL);
  EXPECT_EQ(info.obs_dim, 82u);
  EXPECT_EQ(info.replicas, 16u);
  EXPECT_EQ(info.incarnation, 0xfeedfacecafebeefULL);
  EXPECT_EQ(info.resumed_version, -1);
  EXPECT_EQ(std::string(info.config_text), text);
  EXPECT_TRUE(CheckRunInfo(info).ok()) << CheckRunInfo(info).message();
  EXPECT_EQ(RunDims::FromRunInfo(info).steps(), 480u);
  // The copy owns its data: moving it keeps the content and leaves nothing to double-free.
  Sample<uavmec_RunInfo> moved = std::move(got[0]);
  EXPECT_EQ(moved.data().alloc_dim, 5u);
}

// A stranger's RunInfo that the waiter refuses does not end the wait at once: the real
// learner's, arriving within the grace (2 s; here 1 s after the stranger's), is taken.
TEST_F(TransportTest, ARefusedRunInfoLeavesTheGraceForTheRealLearners) {
  auto info = std::make_unique<uavmec_RunInfo>(testing::ValidRunInfo());
  const std::string run = RunName("_grace");
  std::snprintf(info->run_id, sizeof(info->run_id), "%s", run.c_str());
  RunSession stranger(run, TestDomain()), learner(run, TestDomain()), worker(run, TestDomain());
  Writer<uavmec_RunInfo> stranger_writer(stranger.publisher()), writer(learner.publisher());
  // Another incarnation: a stranger's RunInfo of the same one would be a contest (below).
  auto strangers = std::make_unique<uavmec_RunInfo>(*info);
  std::snprintf(strangers->learner_id, sizeof(strangers->learner_id), "%s", "stranger");
  strangers->incarnation = info->incarnation + 1;
  stranger_writer.Write(*strangers);
  std::thread later([&] {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    auto real = std::make_unique<uavmec_RunInfo>(*info);
    std::snprintf(real->learner_id, sizeof(real->learner_id), "%s", "real");
    writer.Write(*real);
  });
  std::unique_ptr<uavmec_RunInfo> got;
  try {
    got = WaitForRunInfo(worker, run, TestDomain(), 10.0, [](const uavmec_RunInfo& i) {
      return std::string(i.learner_id) == "real" ? "" : "not this run's learner";
    });
  } catch (const std::exception& e) {
    ADD_FAILURE() << "the wait ended on the stranger's RunInfo: " << e.what();
  }
  later.join();
  ASSERT_NE(got, nullptr);
  EXPECT_STREQ(got->learner_id, "real");
}

// Two RunInfo samples that claim one learner incarnation with other contents (a stranger copied
// the learner's and changed its config hash): the wait names the contest instead of refusing a
// "config mismatch"; under FLAG it goes on and the filter chooses.
TEST_F(TransportTest, AForgedRunInfoOfTheSameIncarnationIsAContest) {
  auto info = std::make_unique<uavmec_RunInfo>(testing::ValidRunInfo());
  const std::string run = RunName("_forged");
  std::snprintf(info->run_id, sizeof(info->run_id), "%s", run.c_str());
  RunSession stranger(run, TestDomain()), learner(run, TestDomain()), worker(run, TestDomain());
  Writer<uavmec_RunInfo> forger(stranger.publisher()), writer(learner.publisher());
  auto forged = std::make_unique<uavmec_RunInfo>(*info);
  forged->config_hash ^= 1;
  forger.Write(*forged);
  writer.Write(*info);
  const auto real_only = [&](const uavmec_RunInfo& i) {
    return i.config_hash == info->config_hash ? "" : "config mismatch";
  };
  try {
    WaitForRunInfo(worker, run, TestDomain(), 10.0, real_only, true);
    ADD_FAILURE() << "the wait took a RunInfo of a contested incarnation";
  } catch (const process::ExitError& e) {
    EXPECT_EQ(e.code(), process::kExitContested);
    const std::string what = e.what();
    EXPECT_NE(what.find("RunInfo has 2 writers"), std::string::npos) << what;
    EXPECT_NE(what.find(ThisProcessName()), std::string::npos) << what;
  }
  const auto got = WaitForRunInfo(worker, run, TestDomain(), 10.0, real_only, false);
  ASSERT_NE(got, nullptr);
  EXPECT_EQ(got->config_hash, info->config_hash);
}

// The ledger's words, by hand: writers in the order first heard, what each sent and what was
// used; the policy decides whether it is a reason to stop.
TEST(ContestLedgerTest, NamesBothWritersWithWhatEachSentAndWhatWasUsed) {
  const Stream traj{"Trajectory", 0, 2}, state{"UavState", 1, 0};
  ContestLedger stop(true), flag(false);
  for (ContestLedger* l : {&stop, &flag}) {
    // Reader 0 matches nothing: the writers are unknown, as a writer gone before it was named.
    l->Count(traj, 0, 7, true);
    l->Count(traj, 0, 7, true);
    l->Count(traj, 0, 3, false);
    l->Count(state, 0, 3, true);
    EXPECT_FALSE(l->any());
    EXPECT_EQ(l->StopBecause(), "");
    EXPECT_TRUE(l->MarkContested(traj));
    EXPECT_FALSE(l->MarkContested(traj));
  }
  const std::string described =
      "Trajectory group 0 uav 2 has 2 writers: an unknown writer (sent 2, used 2) and an unknown "
      "writer (sent 1, used 0)";
  EXPECT_EQ(stop.Describe(traj), described);
  EXPECT_EQ(stop.StopBecause(), "contested: " + described);
  EXPECT_EQ(flag.StopBecause(), "");
  EXPECT_EQ(flag.DescribeAll(), "contested: " + described);
  EXPECT_EQ(stop.ContestedList(), "Trajectory group 0 uav 2");
  EXPECT_TRUE(stop.MarkContested(Stream{"PolicyWeights"}, "a second learner"));
  EXPECT_EQ(stop.ContestedList(), "Trajectory group 0 uav 2, PolicyWeights");
  EXPECT_EQ(stop.Describe(Stream{"PolicyWeights"}), "PolicyWeights: a second learner");
  const auto writers = stop.WritersOf(traj);
  ASSERT_EQ(writers.size(), 2u);
  EXPECT_EQ(writers[0].sent, 2);  // handle 7, heard first although 3 < 7
  EXPECT_EQ(writers[1].used, 0);
}

// A writer of this project is named by its participant's GUID and the process it announces.
TEST_F(TransportTest, AReaderNamesEachWriterByParticipantAndProcess) {
  const std::string run = RunName();
  RunSession a(run, TestDomain()), b(run, TestDomain()), reader_side(run, TestDomain());
  Writer<uavmec_LearnerStatus> wa(a.publisher()), wb(b.publisher());
  Reader<uavmec_LearnerStatus> reader(reader_side.subscriber());
  ASSERT_TRUE(reader.WaitForMatch(kMatchTimeout, 2));
  const WriterName na = NameWriter(reader.handle(), wa.instance_handle());
  const WriterName nb = NameWriter(reader.handle(), wb.instance_handle());
  EXPECT_EQ(na.participant.size(), 32u);
  EXPECT_NE(na.participant, nb.participant);
  EXPECT_EQ(na.process, ThisProcessName());
  EXPECT_EQ(na.Text(), ThisProcessName() + " (participant " + na.participant + ")");
  EXPECT_EQ(NameWriter(reader.handle(), 12345).Text(), "an unknown writer");
}

TEST_F(TransportTest, StatusRoundTrips) {
  uavmec_LearnerStatus learner{};
  std::snprintf(learner.process_id, sizeof(learner.process_id), "%s", "learner@host:1");
  learner.version = 12;
  learner.episodes = 3000;
  learner.env_steps = 1ULL << 40;
  learner.expert_samples = 1920;
  learner.expert_capacity = 1920;
  learner.expert_full = true;
  learner.dropped_non_finite = 2;
  learner.fragment_gaps = 1;
  RoundTrip(RunName("_l"), learner, [](const uavmec_LearnerStatus& got) {
    EXPECT_STREQ(got.process_id, "learner@host:1");
    EXPECT_EQ(got.version, 12u);
    EXPECT_EQ(got.env_steps, 1ULL << 40);
    EXPECT_TRUE(got.expert_full);
    EXPECT_EQ(got.dropped_non_finite, 2u);
    EXPECT_EQ(got.fragment_gaps, 1u);
  });

  uavmec_WorkerStatus worker{};
  std::snprintf(worker.process_id, sizeof(worker.process_id), "%s", "worker@host:2");
  worker.group = 3;
  worker.uav = 2;
  worker.episode = 160;
  worker.version = 11;
  worker.timeouts = 5;
  RoundTrip(RunName("_w"), worker, [](const uavmec_WorkerStatus& got) {
    EXPECT_STREQ(got.process_id, "worker@host:2");
    EXPECT_EQ(got.group, 3u);
    EXPECT_EQ(got.uav, 2u);
    EXPECT_EQ(got.episode, 160u);
    EXPECT_EQ(got.version, 11u);
    EXPECT_EQ(got.timeouts, 5u);
  });
}

TEST_F(TransportTest, LateJoinerGetsLatestWeightsPerUav) {
  RunSession learner(RunName(), TestDomain());
  Writer<uavmec_PolicyWeights> writer(learner.publisher());
  for (uint32_t version = 1; version <= 3; ++version) {
    writer.Write(WeightsData(SmallDims(), 0, version).sample);
  }
  writer.Write(WeightsData(SmallDims(), 1, 7).sample);

  RunSession worker(RunName(), TestDomain());
  Reader<uavmec_PolicyWeights> reader(worker.subscriber());
  ASSERT_TRUE(reader.WaitForData(kDataTimeout));
  // Historical data may arrive in more than one batch; collect until nothing more comes.
  std::vector<std::pair<uint32_t, uint32_t>> got;  // (uav, version)
  do {
    reader.Take([&](const uavmec_PolicyWeights& w, const dds_sample_info_t&) {
      got.emplace_back(w.uav, w.version);
      EXPECT_EQ(ToVector(w.flight_params), WeightsData(SmallDims(), w.uav, 0).flight_params);
    });
  } while (reader.WaitForData(kAbsenceWait));
  std::sort(got.begin(), got.end());
  const std::vector<std::pair<uint32_t, uint32_t>> expected = {{0, 3}, {1, 7}};
  EXPECT_EQ(got, expected);
}

TEST_F(TransportTest, DeadLearnersWeightsStayUndisposed) {
  RunSession worker(RunName(), TestDomain());
  Reader<uavmec_PolicyWeights> reader(worker.subscriber());
  {
    RunSession learner(RunName(), TestDomain());
    Writer<uavmec_PolicyWeights> writer(learner.publisher());
    ASSERT_TRUE(writer.WaitForMatch(kMatchTimeout));
    writer.Write(WeightsData(SmallDims(), 0, 5).sample);
    ASSERT_TRUE(reader.WaitForData(kDataTimeout));
  }
  ASSERT_TRUE(internal::PollUntil([&] { return reader.MatchedWriters() == 0 ? 1u : 0u; }, 1,
                                  kMatchTimeout));
  const size_t n = reader.Take([](const uavmec_PolicyWeights& w, const dds_sample_info_t& info) {
    EXPECT_EQ(w.version, 5u);
    // writer_data_lifecycle(autodispose = false): no writers left, but not disposed.
    EXPECT_EQ(info.instance_state, DDS_IST_NOT_ALIVE_NO_WRITERS);
  });
  EXPECT_EQ(n, 1u);
}

TEST_F(TransportTest, PartitionsIsolateRuns) {
  RunSession run_a(RunName("_a"), TestDomain());
  RunSession run_a_peer(RunName("_a"), TestDomain());
  RunSession run_b(RunName("_b"), TestDomain());
  Writer<uavmec_UavState> writer(run_a.publisher());
  Reader<uavmec_UavState> same_run(run_a_peer.subscriber());
  Reader<uavmec_UavState> other_run(run_b.subscriber());
  ASSERT_TRUE(same_run.WaitForMatch(kMatchTimeout));
  EXPECT_FALSE(other_run.WaitForMatch(kAbsenceWait));
  EXPECT_EQ(writer.MatchedReaders(), 1u);

  const std::vector<double> positions = {1, 2};
  uavmec_UavState state{};
  state.replicas = 1;
  BindSequence(&state.positions, positions, uavmec_kMaxPositionFloats, "positions");
  writer.Write(state);
  EXPECT_TRUE(same_run.WaitForData(kDataTimeout));
  EXPECT_EQ(same_run.Take([](const uavmec_UavState&, const dds_sample_info_t&) {}), 1u);
  EXPECT_FALSE(other_run.WaitForData(kAbsenceWait));
  EXPECT_EQ(other_run.Take([](const uavmec_UavState&, const dds_sample_info_t&) {}), 0u);
}

TEST_F(TransportTest, WildcardRunNamesAreRefused) {
  Participant participant(TestDomain());
  EXPECT_THROW(Publisher(participant, "run*"), std::invalid_argument);
  EXPECT_THROW(Subscriber(participant, "r?n"), std::invalid_argument);
  EXPECT_THROW(Publisher(participant, ""), std::invalid_argument);
  EXPECT_NO_THROW(Publisher(participant, "run-42_a.b"));
}

TEST_F(TransportTest, OverBoundSequenceFailsWithErrorAndWriterStillWorks) {
  RunSession a(RunName(), TestDomain());
  RunSession b(RunName(), TestDomain());
  Writer<uavmec_UavState> writer(a.publisher());
  Reader<uavmec_UavState> reader(b.subscriber());
  ASSERT_TRUE(writer.WaitForMatch(kMatchTimeout));

  // Bypasses BindSequence (which would refuse) to reach the DDS serialiser's own bound check.
  std::vector<double> too_many(uavmec_kMaxPositionFloats + 1, 1.0);
  uavmec_UavState state{};
  state.replicas = 1;
  state.positions._buffer = too_many.data();
  state.positions._length = state.positions._maximum = static_cast<uint32_t>(too_many.size());
  try {
    writer.Write(state);
    FAIL() << "over-bound write succeeded";
  } catch (const DdsError& e) {
    EXPECT_EQ(e.code(), DDS_RETCODE_BAD_PARAMETER);
    EXPECT_NE(std::string(e.what()).find("dds_write(UavState)"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(reader.WaitForData(kAbsenceWait));

  state.positions._length = state.positions._maximum = uavmec_kMaxPositionFloats;  // at the bound
  writer.Write(state);
  ASSERT_TRUE(reader.WaitForData(kDataTimeout));
  EXPECT_EQ(reader.Take([](const uavmec_UavState& s, const dds_sample_info_t&) {
    EXPECT_EQ(s.positions._length, uavmec_kMaxPositionFloats);
  }),
            1u);
}

TEST(SequenceTest, BindRefusesNullWithLength) {
  dds_sequence_float seq{};
  EXPECT_THROW(BindSequence(&seq, static_cast<const float*>(nullptr), 3, 10, "obs"),
               std::invalid_argument);
  EXPECT_EQ(seq._length, 0u);  // left unchanged
  EXPECT_EQ(seq._buffer, nullptr);
  try {
    BindSequence(&seq, static_cast<const float*>(nullptr), 3, 10, "obs");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("obs"), std::string::npos);
  }
}

TEST(SequenceTest, BindRefusesOverBound) {
  const std::vector<float> v(11, 0.0f);
  dds_sequence_float seq{};
  EXPECT_THROW(BindSequence(&seq, v, 10, "a2"), std::invalid_argument);
  EXPECT_EQ(seq._buffer, nullptr);
  EXPECT_NO_THROW(BindSequence(&seq, v, 11, "a2"));
  EXPECT_EQ(seq._length, 11u);
}

TEST(SequenceTest, BindPointsAtVectorWithoutOwnership) {
  const std::vector<float> v = {1, 2, 3};
  dds_sequence_float seq{};
  BindSequence(&seq, v, 10, "x");
  EXPECT_EQ(seq._buffer, v.data());
  EXPECT_EQ(seq._length, 3u);
  EXPECT_EQ(seq._maximum, 3u);
  EXPECT_FALSE(seq._release);

  const std::vector<float> empty;
  BindSequence(&seq, empty, 10, "x");
  EXPECT_EQ(seq._length, 0u);
  EXPECT_EQ(seq._buffer, nullptr);
  EXPECT_TRUE(View(seq).empty());
}

TEST(CheckTest, NegativeCodesThrowWithTheirName) {
  EXPECT_EQ(Check(5, "x"), 5);
  EXPECT_EQ(Check(DDS_RETCODE_OK, "x"), DDS_RETCODE_OK);
  try {
    Check(DDS_RETCODE_TIMEOUT, "dds_write(Trajectory)");
    FAIL();
  } catch (const DdsError& e) {
    EXPECT_EQ(e.code(), DDS_RETCODE_TIMEOUT);
    EXPECT_EQ(std::string(e.what()),
              std::string("dds_write(Trajectory): ") + dds_strretcode(DDS_RETCODE_TIMEOUT));
  }
}

TEST(QosTest, ProfilesCarryTheDesignedPolicies) {
  dds_durability_kind_t durability;
  dds_history_kind_t history;
  int32_t depth;
  dds_reliability_kind_t reliability;
  dds_duration_t blocking;
  bool autodispose = true;

  const Qos weights = WeightsWriterQos();
  ASSERT_TRUE(dds_qget_durability(weights.get(), &durability));
  EXPECT_EQ(durability, DDS_DURABILITY_TRANSIENT_LOCAL);
  ASSERT_TRUE(dds_qget_writer_data_lifecycle(weights.get(), &autodispose));
  EXPECT_FALSE(autodispose);
  dds_duration_t cleanup;
  int32_t max_samples, max_instances, max_per_instance;
  ASSERT_TRUE(dds_qget_durability_service(weights.get(), &cleanup, &history, &depth, &max_samples,
                                          &max_instances, &max_per_instance));
  EXPECT_EQ(history, DDS_HISTORY_KEEP_LAST);
  EXPECT_EQ(depth, 1);  // a late joiner gets the latest weights only
  // ...but the writer keeps two versions, so a sync worker can take exactly the one it needs, and
  // the reader keeps eight, so that a stranger writing the same uav's instance cannot push the
  // learner's newest weights out of the cache before the worker takes them.
  ASSERT_TRUE(dds_qget_history(WeightsWriterQos().get(), &history, &depth));
  EXPECT_EQ(history, DDS_HISTORY_KEEP_LAST);
  EXPECT_EQ(depth, 2);
  ASSERT_TRUE(dds_qget_history(WeightsReaderQos().get(), &history, &depth));
  EXPECT_EQ(history, DDS_HISTORY_KEEP_LAST);
  EXPECT_EQ(depth, 8);
  // The same for the peers' positions.
  ASSERT_TRUE(dds_qget_history(UavStateWriterQos().get(), &history, &depth));
  EXPECT_EQ(depth, 2);
  ASSERT_TRUE(dds_qget_history(UavStateReaderQos().get(), &history, &depth));
  EXPECT_EQ(depth, 8);

  const Qos trajectory = TrajectoryWriterQos();
  ASSERT_TRUE(dds_qget_history(trajectory.get(), &history, &depth));
  EXPECT_EQ(history, DDS_HISTORY_KEEP_LAST);
  EXPECT_GE(depth, 8);
  dds_liveliness_kind_t liveliness;
  dds_duration_t lease;
  ASSERT_TRUE(dds_qget_liveliness(trajectory.get(), &liveliness, &lease));
  EXPECT_EQ(liveliness, DDS_LIVELINESS_AUTOMATIC);
  EXPECT_EQ(lease, DDS_SECS(1));

  const Qos expert = ExpertWriterQos();
  ASSERT_TRUE(dds_qget_history(expert.get(), &history, &depth));
  EXPECT_EQ(history, DDS_HISTORY_KEEP_ALL);
  ASSERT_TRUE(
      dds_qget_resource_limits(expert.get(), &max_samples, &max_instances, &max_per_instance));
  EXPECT_GT(max_samples, 0);

  const Qos status = StatusWriterQos();
  ASSERT_TRUE(dds_qget_reliability(status.get(), &reliability, &blocking));
  EXPECT_EQ(reliability, DDS_RELIABILITY_BEST_EFFORT);
}

// Every profile, policy by policy, as docs/architecture.md's QoS table gives them (and the data
// representation of docs/interop.md); a policy a
// profile leaves unset must stay unset (the DDS default), so that a reader and a writer of one
// topic keep matching. -1 in the table: not set.
TEST(QosTest, EveryProfileSetsExactlyItsPolicies) {
  constexpr dds_duration_t kNone = -1;
  constexpr dds_duration_t kDeadline = DDS_MSECS(700);
  struct Profile {
    const char* name;
    Qos qos;
    dds_reliability_kind_t reliability;
    int durability;  // dds_durability_kind_t, or -1
    dds_history_kind_t history;
    int32_t depth;  // keep-last depth; ignored for keep-all
    dds_duration_t lease, deadline;
    int32_t max_samples, max_per_instance;  // resource limits, or -1
  };
  const auto R = DDS_RELIABILITY_RELIABLE, BE = DDS_RELIABILITY_BEST_EFFORT;
  const int TL = DDS_DURABILITY_TRANSIENT_LOCAL;
  const auto LAST = DDS_HISTORY_KEEP_LAST, ALL = DDS_HISTORY_KEEP_ALL;
  const Profile profiles[] = {
      {"trajectory writer", TrajectoryWriterQos(), R, -1, LAST, 8, DDS_SECS(1), kNone, -1, -1},
      {"trajectory reader", TrajectoryReaderQos(), R, -1, ALL, 0, DDS_SECS(1), kNone, 256, 32},
      {"weights writer", WeightsWriterQos(), R, TL, LAST, 2, kNone, kNone, -1, -1},
      {"weights reader", WeightsReaderQos(), R, TL, LAST, 8, kNone, kNone, -1, -1},
      {"expert writer", ExpertWriterQos(), R, -1, ALL, 0, kNone, kNone, 16, 16},
      {"expert reader", ExpertReaderQos(), R, -1, ALL, 0, kNone, kNone, 64, 64},
      {"uav state writer", UavStateWriterQos(kDeadline), R, -1, LAST, 2, DDS_SECS(1), kDeadline, -1,
       -1},
      {"uav state reader", UavStateReaderQos(kDeadline), R, -1, LAST, 8, DDS_SECS(1), kDeadline, -1,
       -1},
      {"run info writer", RunInfoWriterQos(), R, TL, LAST, 1, kNone, kNone, -1, -1},
      {"run info reader", RunInfoReaderQos(), R, TL, LAST, kRunInfoReaderDepth, kNone, kNone, -1,
       -1},
      {"status writer", StatusWriterQos(), BE, -1, LAST, 1, DDS_SECS(1), kNone, -1, -1},
      {"status reader", StatusReaderQos(), BE, -1, LAST, 1, DDS_SECS(1), kNone, -1, -1},
  };
  for (const Profile& p : profiles) {
    SCOPED_TRACE(p.name);
    dds_reliability_kind_t reliability;
    dds_duration_t blocking;
    ASSERT_TRUE(dds_qget_reliability(p.qos.get(), &reliability, &blocking));
    EXPECT_EQ(reliability, p.reliability);
    if (p.reliability == R) {
      EXPECT_EQ(blocking, DDS_SECS(1));
    }
    dds_durability_kind_t durability;
    const bool has_durability = dds_qget_durability(p.qos.get(), &durability);
    EXPECT_EQ(has_durability, p.durability >= 0);
    if (has_durability) {
      EXPECT_EQ(static_cast<int>(durability), p.durability);
    }
    dds_history_kind_t history;
    int32_t depth;
    ASSERT_TRUE(dds_qget_history(p.qos.get(), &history, &depth));
    EXPECT_EQ(history, p.history);
    if (history == DDS_HISTORY_KEEP_LAST) {
      EXPECT_EQ(depth, p.depth);
    }
    dds_liveliness_kind_t liveliness;
    dds_duration_t lease;
    const bool has_lease = dds_qget_liveliness(p.qos.get(), &liveliness, &lease);
    EXPECT_EQ(has_lease, p.lease != kNone);
    if (has_lease) {
      EXPECT_EQ(liveliness, DDS_LIVELINESS_AUTOMATIC);
      EXPECT_EQ(lease, p.lease);
    }
    dds_duration_t deadline;
    const bool has_deadline = dds_qget_deadline(p.qos.get(), &deadline);
    EXPECT_EQ(has_deadline, p.deadline != kNone);
    if (has_deadline) {
      EXPECT_EQ(deadline, p.deadline);
    }
    int32_t max_samples, max_instances, max_per_instance;
    const bool has_limits =
        dds_qget_resource_limits(p.qos.get(), &max_samples, &max_instances, &max_per_instance);
    EXPECT_EQ(has_limits, p.max_samples >= 0);
    if (has_limits) {
      EXPECT_EQ(max_samples, p.max_samples);
      EXPECT_EQ(max_instances, DDS_LENGTH_UNLIMITED);
      EXPECT_EQ(max_per_instance, p.max_per_instance);
    }
    // XCDR1 alone, on both ends (docs/interop.md, "The settings that matter").
    uint32_t representations = 0;
    dds_data_representation_id_t* ids = nullptr;
    ASSERT_TRUE(dds_qget_data_representation(p.qos.get(), &representations, &ids));
    ASSERT_EQ(representations, 1u);
    EXPECT_EQ(ids[0], DDS_DATA_REPRESENTATION_XCDR1);
    dds_free(ids);
  }
}

// ---- Across processes: the loopback profile's discovery, transient-local and liveliness over
// RTPS.

constexpr char kChildEnv[] = "UAVMEC_TRANSPORT_CHILD";

// The child half of CrossProcess below (kept out of ctest by its FILTER; it fails on its own):
// publishes weights for uav 3 and holds a Trajectory writer, then waits to be killed.
TEST(CrossProcessChild, PublishWeightsAndWait) {
  const char* spec = std::getenv(kChildEnv);
  ASSERT_NE(spec, nullptr) << "only run as the child of CrossProcess tests";
  char run[128];
  int domain = 0;
  ASSERT_EQ(std::sscanf(spec, "%127s %d", run, &domain), 2);
  RunSession session(run, domain);
  Writer<uavmec_PolicyWeights> weights(session.publisher());
  weights.Write(WeightsData(SmallDims(), 1, 42).sample);
  // Created after the write: the parent takes its match as "the weights are out".
  Writer<uavmec_Trajectory> trajectories(session.publisher());
  std::this_thread::sleep_for(std::chrono::seconds(20));  // the parent kills it well before
}

TEST_F(TransportTest, CrossProcessLateJoinerAndLiveliness) {
  const std::string run = RunName();
  const std::string spec = std::string(kChildEnv) + "=" + run + " " + std::to_string(TestDomain());
  std::vector<std::string> env_storage = {spec};
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::strncmp(*e, kChildEnv, std::strlen(kChildEnv)) != 0) env_storage.emplace_back(*e);
  }
  std::vector<char*> env;
  for (auto& s : env_storage) env.push_back(s.data());
  env.push_back(nullptr);
  std::string self = "/proc/self/exe";
  std::string filter = "--gtest_filter=CrossProcessChild.PublishWeightsAndWait";
  char* argv[] = {self.data(), filter.data(), nullptr};
  pid_t child = 0;
  ASSERT_EQ(posix_spawn(&child, "/proc/self/exe", nullptr, nullptr, argv, env.data()), 0);

  {
    RunSession session(run, TestDomain());
    Reader<uavmec_Trajectory> trajectories(session.subscriber());
    // The child's trajectory writer matching means it has also written its weights by now (it
    // writes them first), so the weights reader below joins late.
    ASSERT_TRUE(trajectories.WaitForMatch(DDS_SECS(10)));
    Reader<uavmec_PolicyWeights> weights(session.subscriber());
    ASSERT_TRUE(weights.WaitForData(DDS_SECS(5)));
    EXPECT_EQ(weights.Take([](const uavmec_PolicyWeights& w, const dds_sample_info_t&) {
      EXPECT_EQ(w.uav, 1u);
      EXPECT_EQ(w.version, 42u);
      EXPECT_TRUE(CheckPolicyWeights(w, SmallDims()).ok());
    }),
              1u);
    ASSERT_TRUE(internal::PollUntil(
        [&] { return static_cast<uint32_t>(trajectories.LivelinessChanged().alive_count); }, 1,
        DDS_SECS(5)));

    // kill -9: no clean unregister, so only the 1 s automatic liveliness lease can reveal it.
    const dds_time_t killed_at = dds_time();
    ASSERT_EQ(kill(child, SIGKILL), 0);
    ASSERT_TRUE(internal::PollUntil(
        [&] { return trajectories.LivelinessChanged().alive_count == 0 ? 1u : 0u; }, 1,
        DDS_SECS(3)));
    const double seen_after_s = static_cast<double>(dds_time() - killed_at) / DDS_NSECS_IN_SEC;
    EXPECT_LT(seen_after_s, 2.0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFSIGNALED(status));
}

TEST_F(TransportTest, LanProfileNeedsTheInterfaceVariable) {
  setenv("CYCLONEDDS_URI", ProfileUri("lan.xml").c_str(), 1);
  unsetenv("UAVMEC_DDS_INTERFACE");
  // ${UAVMEC_DDS_INTERFACE:?...}: unset is an error at participant creation, not a silent default.
  EXPECT_THROW(Participant participant(TestDomain()), DdsError);

  // With the variable set the profile loads. Only on lo: multicast discovery on a real interface
  // would send packets off this machine, which tests here must never do (a two-host check needs
  // network namespaces of the test's own).
  setenv("UAVMEC_DDS_INTERFACE", "lo", 1);
  EXPECT_NO_THROW(Participant participant(TestDomain()));
  unsetenv("UAVMEC_DDS_INTERFACE");
}

TEST_F(TransportTest, UnicastPeersProfileTakesItsPeersFromTheEnvironment) {
  // What a user does: name the interface and list the run's hosts (here: this host, twice, as a
  // comma-separated list, which Cyclone splits); the profile file itself is not edited.
  setenv("CYCLONEDDS_URI",
         ("file://" + std::string(UAVMEC_SOURCE_DIR) + "/deploy/dds/unicast_peers.xml").c_str(), 1);
  setenv("UAVMEC_DDS_INTERFACE", "lo", 1);
  setenv("UAVMEC_DDS_PEERS", "127.0.0.1,127.0.0.1", 1);
  {
    RunSession a(RunName(), TestDomain());
    RunSession b(RunName(), TestDomain());
    Writer<uavmec_WorkerStatus> writer(a.publisher());
    Reader<uavmec_WorkerStatus> reader(b.subscriber());
    EXPECT_TRUE(writer.WaitForMatch(kMatchTimeout));
  }
  // Without the peer list the profile refuses to start, rather than discovering nothing.
  unsetenv("UAVMEC_DDS_PEERS");
  EXPECT_THROW(Participant participant(TestDomain()), std::exception);
  unsetenv("UAVMEC_DDS_INTERFACE");
}

// Writes a UavState of (group 0, uav 1) tagged by `slot` and takes it on `reader`; returns the
// writer's handle as the sample info names it (0 if nothing came).
dds_instance_handle_t HeardFrom(Writer<uavmec_UavState>& writer, Reader<uavmec_UavState>& reader,
                                uint32_t slot) {
  const std::vector<double> positions = {1, 2};
  uavmec_UavState state{};
  state.uav = 1;
  state.slot = slot;
  state.replicas = 1;
  BindSequence(&state.positions, positions, uavmec_kMaxPositionFloats, "positions");
  writer.Write(state);
  dds_instance_handle_t handle = 0;
  if (!reader.WaitForData(kDataTimeout)) return 0;
  reader.Take([&](const uavmec_UavState& s, const dds_sample_info_t& info) {
    EXPECT_EQ(s.slot, slot);
    handle = info.publication_handle;
  });
  return handle;
}

TEST_F(TransportTest, WriterOwnershipPassesOnlyWhenTheOwnerIsUnmatched) {
  const std::string run = RunName();
  RunSession reading(run, TestDomain()), a_side(run, TestDomain()), b_side(run, TestDomain());
  Reader<uavmec_UavState> reader(reading.subscriber());
  auto a = std::make_unique<Writer<uavmec_UavState>>(a_side.publisher());
  Writer<uavmec_UavState> b(b_side.publisher());
  ASSERT_TRUE(reader.WaitForMatch(kMatchTimeout, 2));
  ASSERT_TRUE(a->WaitForMatch(kMatchTimeout));
  ASSERT_TRUE(b.WaitForMatch(kMatchTimeout));

  using Key = std::pair<uint32_t, uint32_t>;
  const Key key{0, 1};
  WriterOwnership<Key> owners;
  const dds_instance_handle_t ha = HeardFrom(*a, reader, 1);
  ASSERT_NE(ha, 0u);
  EXPECT_TRUE(MatchedTo(reader.handle(), ha));
  EXPECT_EQ(owners.Check(key, ha, reader.handle()), Ownership::kOwner);  // the first heard
  EXPECT_EQ(owners.Check(key, ha, reader.handle()), Ownership::kOwner);
  const dds_instance_handle_t hb = HeardFrom(b, reader, 2);
  ASSERT_NE(hb, 0u);
  ASSERT_NE(hb, ha);
  EXPECT_EQ(owners.Check(key, hb, reader.handle()), Ownership::kImpostor);
  EXPECT_EQ(owners.Check(key, hb, reader.handle()), Ownership::kImpostor);
  EXPECT_EQ(owners.Check(key, ha, reader.handle()), Ownership::kOwner);  // A keeps it
  // Keys are owned one by one: B is the first writer heard for another one.
  EXPECT_EQ(owners.Check(Key{0, 2}, hb, reader.handle()), Ownership::kOwner);

  a.reset();  // a clean delete unmatches at once, no lease to wait for
  ASSERT_TRUE(internal::PollUntil([&] { return MatchedTo(reader.handle(), ha) ? 0u : 1u; }, 1,
                                  kMatchTimeout));
  EXPECT_TRUE(MatchedTo(reader.handle(), hb));
  EXPECT_EQ(owners.Check(key, hb, reader.handle()), Ownership::kTakeover);
  EXPECT_EQ(owners.Check(key, hb, reader.handle()), Ownership::kOwner);

  // B owns the key now: a newcomer is the impostor while B is matched.
  RunSession c_side(run, TestDomain());
  Writer<uavmec_UavState> c(c_side.publisher());
  ASSERT_TRUE(c.WaitForMatch(kMatchTimeout));
  const dds_instance_handle_t hc = HeardFrom(c, reader, 3);
  ASSERT_NE(hc, 0u);
  EXPECT_EQ(owners.Check(key, hc, reader.handle()), Ownership::kImpostor);
  EXPECT_EQ(owners.Check(key, hb, reader.handle()), Ownership::kOwner);
}

// MatchedTo asks again with more room when more writers are matched than its first 16 slots.
TEST_F(TransportTest, MatchedToSeesEveryOneOfManyWriters) {
  const std::string run = RunName();
  RunSession reading(run, TestDomain()), writing(run, TestDomain());
  Reader<uavmec_UavState> reader(reading.subscriber());
  std::vector<Writer<uavmec_UavState>> writers;
  writers.reserve(20);
  for (int i = 0; i < 20; ++i) writers.emplace_back(writing.publisher());
  ASSERT_TRUE(reader.WaitForMatch(kMatchTimeout, 20));
  for (const auto& w : writers) {
    dds_instance_handle_t h = 0;
    ASSERT_EQ(dds_get_instance_handle(w.handle(), &h), DDS_RETCODE_OK);
    EXPECT_TRUE(MatchedTo(reader.handle(), h));
  }
  EXPECT_FALSE(MatchedTo(reader.handle(), 12345));
}

uavmec_LearnerStatus StatusOf(const char* process_id, uint64_t incarnation, bool finished,
                              int64_t waiting_batch, const std::vector<uint32_t>& missing) {
  uavmec_LearnerStatus s{};
  std::snprintf(s.process_id, sizeof(s.process_id), "%s", process_id);
  s.incarnation = incarnation;
  s.finished = finished;
  s.waiting_batch = waiting_batch;
  BindSequence(&s.missing, missing, uavmec_kMaxSenders, "missing");
  return s;
}

// Status is best-effort: writes `status` every 20 ms and polls `watches` until `done`.
template <typename Done>
bool WriteUntil(Writer<uavmec_LearnerStatus>& writer, const uavmec_LearnerStatus& status,
                const std::vector<LearnerWatch*>& watches, Done done) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (std::chrono::steady_clock::now() < deadline) {
    writer.Write(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    for (LearnerWatch* w : watches) w->Poll();
    if (done()) return true;
  }
  return false;
}

TEST_F(TransportTest, LearnerWatchCountsOnlyTheFollowedIncarnation) {
  const std::string run = RunName();
  RunSession watching(run, TestDomain()), old_side(run, TestDomain()), new_side(run, TestDomain());
  LearnerWatch watch(watching), everyone(watching);  // `everyone` never follows one
  Writer<uavmec_LearnerStatus> old_learner(old_side.publisher()), new_learner(new_side.publisher());
  ASSERT_TRUE(old_learner.WaitForMatch(kMatchTimeout, 2));
  ASSERT_TRUE(new_learner.WaitForMatch(kMatchTimeout, 2));
  watch.Follow(7);
  EXPECT_EQ(watch.followed(), 7u);

  // Incarnation 9 says it finished and waits for sender 6 of batch 3: not the followed one's word.
  const std::vector<uint32_t> nine_missing = {6};
  const uavmec_LearnerStatus nine = StatusOf("learner@a:9", 9, true, 3, nine_missing);
  ASSERT_TRUE(WriteUntil(old_learner, nine, {&watch, &everyone},
                         [&] { return watch.Alive(9) && everyone.Alive(9); }));
  EXPECT_FALSE(watch.finished());
  EXPECT_EQ(watch.waiting_batch(), -1);
  EXPECT_FALSE(watch.Missing(1, 2, 4));
  EXPECT_FALSE(watch.Alive(7));      // not heard yet
  EXPECT_FALSE(watch.Alive(12345));  // never heard
  // Before any Follow, every learner's status counts.
  EXPECT_TRUE(everyone.finished());
  EXPECT_EQ(everyone.waiting_batch(), 3);
  EXPECT_TRUE(everyone.Missing(1, 2, 4));

  // Senders are group * num_uavs + uav: 6 = (1, 2) of 4 UAVs = (3, 0) of 2; 3 = (0, 3) of 4.
  const std::vector<uint32_t> seven_missing = {6, 3};
  uavmec_LearnerStatus seven = StatusOf("learner@b:7", 7, false, 2, seven_missing);
  ASSERT_TRUE(WriteUntil(new_learner, seven, {&watch}, [&] { return watch.waiting_batch() == 2; }));
  EXPECT_TRUE(watch.Alive(7));
  EXPECT_TRUE(watch.Alive(9));
  EXPECT_FALSE(watch.finished());
  EXPECT_TRUE(watch.Missing(1, 2, 4));
  EXPECT_TRUE(watch.Missing(0, 3, 4));
  EXPECT_TRUE(watch.Missing(3, 0, 2));
  EXPECT_FALSE(watch.Missing(2, 1, 4));  // 9
  EXPECT_FALSE(watch.Missing(0, 2, 4));  // 2
  EXPECT_FALSE(watch.Missing(1, 3, 4));  // 7
  EXPECT_FALSE(watch.Missing(0, 1, 2));  // 1

  // More of 9's statuses while 7 is followed still say nothing about 7's run.
  ASSERT_TRUE(WriteUntil(old_learner, nine, {&watch}, [&] { return true; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  watch.Poll();
  EXPECT_FALSE(watch.finished());
  EXPECT_EQ(watch.waiting_batch(), 2);

  seven.finished = true;
  ASSERT_TRUE(WriteUntil(new_learner, seven, {&watch}, [&] { return watch.finished(); }));

  // Following another incarnation forgets the first one's word until the new one speaks.
  watch.Follow(9);
  EXPECT_FALSE(watch.finished());
  EXPECT_EQ(watch.waiting_batch(), -1);
  EXPECT_FALSE(watch.Missing(1, 2, 4));
  ASSERT_TRUE(WriteUntil(old_learner, nine, {&watch}, [&] { return watch.finished(); }));
  EXPECT_EQ(watch.waiting_batch(), 3);
  EXPECT_TRUE(watch.Missing(3, 0, 2));
  EXPECT_FALSE(watch.Missing(0, 3, 4));
}

}  // namespace
}  // namespace uavmec::transport
