// The monitor's rules without DDS: endpoint matching, the status board's states and rates, the
// JSON summaries.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "monitor/discovery.h"
#include "monitor/sample_json.h"
#include "monitor/status_board.h"

namespace uavmec::monitor {
namespace {

std::vector<std::string> Words(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream in(line);
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

Endpoint MakeEndpoint(bool writer, const std::string& partition = "run-a") {
  Endpoint e;
  e.writer = writer;
  e.topic = "Trajectory";
  e.type = "uavmec::Trajectory";
  e.partitions = {partition};
  e.qos.reliable = true;
  return e;
}

TEST(Discovery, RolesComeFromTheExecutableName) {
  EXPECT_EQ(RoleOf("/usr/local/bin/uavmec_learner"), "learner");
  EXPECT_EQ(RoleOf("uavmec_worker"), "worker");
  EXPECT_EQ(RoleOf("uavmec_expert"), "expert");
  EXPECT_EQ(RoleOf("uavmec_monitor"), "monitor");
  EXPECT_EQ(RoleOf("ddsperf"), "other");
  EXPECT_EQ(RoleOf("uavmec_workerx"), "other");
}

TEST(Discovery, PartitionsMatchExactlyOrByWildcardOnEitherSide) {
  EXPECT_TRUE(PartitionsMatch({"run-a"}, {"run-a"}));
  EXPECT_FALSE(PartitionsMatch({"run-a"}, {"run-b"}));
  EXPECT_TRUE(PartitionsMatch({"*"}, {"run-b"}));
  EXPECT_TRUE(PartitionsMatch({"run-b"}, {"run-?"}));
  EXPECT_FALSE(PartitionsMatch({"run-a"}, {}));  // {} is the default partition ""
  EXPECT_TRUE(PartitionsMatch({}, {""}));
  EXPECT_TRUE(PartitionsMatch({"x", "run-a"}, {"run-a"}));
}

TEST(Discovery, RequestedOfferedRules) {
  const Endpoint w = MakeEndpoint(true), r = MakeEndpoint(false);
  EXPECT_EQ(WhyIncompatible(w, r), "");
  {
    Endpoint be = w;
    be.qos.reliable = false;
    EXPECT_NE(WhyIncompatible(be, r).find("reliability"), std::string::npos);
    Endpoint be_reader = r;
    be_reader.qos.reliable = false;
    EXPECT_EQ(WhyIncompatible(w, be_reader), "");  // a best-effort reader takes a reliable writer
  }
  {
    Endpoint tl = r;
    tl.qos.durability = DDS_DURABILITY_TRANSIENT_LOCAL;
    EXPECT_NE(WhyIncompatible(w, tl).find("durability: volatile offered, transient-local"),
              std::string::npos);
    Endpoint tlw = w;
    tlw.qos.durability = DDS_DURABILITY_TRANSIENT_LOCAL;
    EXPECT_EQ(WhyIncompatible(tlw, r), "");
  }
  {
    Endpoint dr = r;
    dr.qos.deadline_s = 1;
    EXPECT_NE(WhyIncompatible(w, dr).find("deadline"), std::string::npos);  // infinite offered
    Endpoint dw = w;
    dw.qos.deadline_s = 0.5;
    EXPECT_EQ(WhyIncompatible(dw, dr), "");
    dw.qos.deadline_s = 2;
    EXPECT_NE(WhyIncompatible(dw, dr).find("deadline"), std::string::npos);
  }
  {
    Endpoint lr = r;
    lr.qos.lease_s = 1;
    Endpoint lw = w;
    lw.qos.lease_s = 1;
    EXPECT_EQ(WhyIncompatible(lw, lr), "");
    lw.qos.lease_s = 10;
    EXPECT_NE(WhyIncompatible(lw, lr).find("lease"), std::string::npos);
  }
  {
    Endpoint other = r;
    other.type = "uavmec::Other";
    EXPECT_NE(WhyIncompatible(w, other).find("type"), std::string::npos);
  }
}

TEST(Discovery, MismatchesArePairsOfOneTopicInACommonPartition) {
  ParticipantInfo learner{"aa", "h1", "uavmec_learner", 10, "learner", {}};
  ParticipantInfo worker{"bb", "h2", "uavmec_worker", 20, "worker", {}};
  Endpoint reader = MakeEndpoint(false);
  Endpoint writer = MakeEndpoint(true);
  writer.qos.reliable = false;  // a best-effort writer for a reliable reader: mismatch
  learner.endpoints = {reader};
  worker.endpoints = {writer};
  auto m = FindMismatches({learner, worker});
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].writer_guid, "bb");
  EXPECT_EQ(m[0].reader_guid, "aa");
  EXPECT_EQ(m[0].topic, "Trajectory");
  worker.endpoints[0].partitions = {"run-b"};  // another run: the two never meet
  EXPECT_TRUE(FindMismatches({learner, worker}).empty());
  worker.endpoints[0].partitions = {"run-a"};
  worker.endpoints[0].topic = "UavState";  // another topic
  EXPECT_TRUE(FindMismatches({learner, worker}).empty());
  const std::string text = FormatListing({learner, worker}, m);
  EXPECT_NE(text.find("learner  uavmec_learner  host h1  pid 10"), std::string::npos) << text;
  EXPECT_NE(text.find("QoS mismatch on Trajectory: writer of worker 20@h2, reader of learner "
                      "10@h1: reliability"),
            std::string::npos)
      << text;
}

TEST(Discovery, ListingAsJson) {
  ParticipantInfo w{"bb", "h2", "uavmec_worker", 20, "worker", {MakeEndpoint(true)}};
  w.endpoints[0].qos.durability = DDS_DURABILITY_TRANSIENT_LOCAL;
  w.endpoints[0].qos.depth = 2;
  const auto j = nlohmann::json::parse(ListingJson({w}, {{"Trajectory", "bb", "aa", "why"}}));
  ASSERT_EQ(j["participants"].size(), 1u);
  const auto& p = j["participants"][0];
  EXPECT_EQ(p["pid"], 20);
  EXPECT_EQ(p["role"], "worker");
  const auto& e = p["endpoints"][0];
  EXPECT_EQ(e["kind"], "writer");
  EXPECT_EQ(e["partitions"], nlohmann::json::array({"run-a"}));
  EXPECT_EQ(e["reliability"], "reliable");
  EXPECT_EQ(e["durability"], "transient-local");
  EXPECT_EQ(e["history"], "keep-last");
  EXPECT_EQ(e["depth"], 2);
  EXPECT_EQ(e["deadline_s"], -1);
  EXPECT_EQ(j["mismatches"][0]["reader"], "aa");
}

TEST(Discovery, OfRunKeepsOnlyThatRunsEndpoints) {
  ParticipantInfo a{"aa", "h", "uavmec_worker", 1, "worker", {MakeEndpoint(true, "run-a")}};
  ParticipantInfo b{"bb", "h", "uavmec_worker", 2, "worker", {MakeEndpoint(true, "run-b")}};
  a.endpoints.push_back(MakeEndpoint(false, "run-b"));
  const auto of_a = OfRun({a, b}, "run-a");
  ASSERT_EQ(of_a.size(), 1u);
  EXPECT_EQ(of_a[0].guid, "aa");
  EXPECT_EQ(of_a[0].endpoints.size(), 1u);
  EXPECT_EQ(OfRun({a, b}, "").size(), 2u);
  EXPECT_EQ(OfRun({a, b}, "run-b").size(), 2u);
}

uavmec_WorkerStatus Worker(const char* id, unsigned group, unsigned uav) {
  uavmec_WorkerStatus w;
  std::memset(&w, 0, sizeof w);
  std::strcpy(w.process_id, id);
  std::strcpy(w.run_id, "run-a");
  w.group = group;
  w.uav = uav;
  w.version = 7;
  w.batches = 8;
  w.timeouts = 3;
  return w;
}

uavmec_LearnerStatus Learner(unsigned episodes) {
  uavmec_LearnerStatus s;
  std::memset(&s, 0, sizeof s);
  std::strcpy(s.process_id, "learner@h1:10");
  std::strcpy(s.run_id, "run-a");
  s.episodes = episodes;
  s.version = 5;
  s.expert_samples = 48;
  s.expert_capacity = 480;
  s.dropped_stale = 2;
  s.dropped_expert_overflow = 9;
  s.policy_lag_mean = 0.5f;
  s.policy_lag_max = 1;
  s.reproducible = true;
  return s;
}

TEST(StatusBoard, WorkersAreLiveThenQuietThenLostAndBackOnANewSample) {
  StatusBoard board;
  board.OnWorker(Worker("worker@h2:20", 0, 1), 100.0);
  EXPECT_EQ(board.StateOf("worker@h2:20", 100.0 + kQuietS - 0.1), "live");
  EXPECT_EQ(board.StateOf("worker@h2:20", 100.0 + kQuietS + 0.1), "quiet");
  board.OnLost("worker@h2:20");
  EXPECT_EQ(board.StateOf("worker@h2:20", 101.0), "LOST");
  EXPECT_EQ(board.StateOf("nobody", 101.0), "");
  board.OnWorker(Worker("worker@h2:20", 0, 1), 102.0);
  EXPECT_EQ(board.StateOf("worker@h2:20", 102.0), "live");
}

TEST(StatusBoard, EpisodesPerSecondOverTheWindow) {
  StatusBoard board;
  board.OnLearner(Learner(100), 10.0);
  EXPECT_EQ(board.EpisodesPerSecond("learner@h1:10"), 0.0);
  board.OnLearner(Learner(150), 10.0 + kRateWindowS / 2);  // window not passed yet
  EXPECT_EQ(board.EpisodesPerSecond("learner@h1:10"), 0.0);
  board.OnLearner(Learner(300), 10.0 + 2 * kRateWindowS);  // 200 episodes in 2 windows
  EXPECT_DOUBLE_EQ(board.EpisodesPerSecond("learner@h1:10"), 200 / (2 * kRateWindowS));
  // The next window starts where that one ended, at 300 episodes.
  board.OnLearner(Learner(400), 10.0 + 3 * kRateWindowS);
  EXPECT_DOUBLE_EQ(board.EpisodesPerSecond("learner@h1:10"), 100 / kRateWindowS);
}

// A learner that restarts from an older checkpoint reports fewer episodes than the window
// began with: the window starts again (rate 0 until it has passed), instead of a negative rate.
TEST(StatusBoard, ALearnerGoingBackInEpisodesRestartsTheWindow) {
  StatusBoard board;
  board.OnLearner(Learner(300), 10.0);
  board.OnLearner(Learner(500), 10.0 + 2 * kRateWindowS);
  EXPECT_DOUBLE_EQ(board.EpisodesPerSecond("learner@h1:10"), 100 / kRateWindowS);
  board.OnLearner(Learner(50), 10.0 + 2.5 * kRateWindowS);  // resumed from an older checkpoint
  EXPECT_EQ(board.EpisodesPerSecond("learner@h1:10"), 0.0);
  board.OnLearner(Learner(250), 10.0 + 4.5 * kRateWindowS);
  EXPECT_DOUBLE_EQ(board.EpisodesPerSecond("learner@h1:10"), 100 / kRateWindowS);
}

TEST(StatusBoard, RenderShowsEveryProcessWithItsFigures) {
  StatusBoard board;
  board.OnLearner(Learner(480), 10.0);
  board.OnWorker(Worker("worker@h3:31", 1, 0), 10.0);
  board.OnWorker(Worker("worker@h2:20", 0, 1), 10.0);
  board.OnLost("worker@h3:31");
  const std::string t = board.Render(11.0);
  EXPECT_NE(t.find("learners: 1"), std::string::npos) << t;
  EXPECT_NE(t.find("episodes 480"), std::string::npos) << t;
  EXPECT_NE(t.find("lag 0.50/1"), std::string::npos) << t;
  EXPECT_NE(t.find("expert 48/480"), std::string::npos) << t;
  EXPECT_NE(t.find("drops: stale 2, expert_overflow 9"), std::string::npos) << t;
  EXPECT_NE(t.find("workers: 2"), std::string::npos) << t;
  // Sorted by run, group, uav: group 0 first although it arrived last.
  const auto g0 = t.find("h2"), g1 = t.find("h3");
  ASSERT_NE(g0, std::string::npos);
  ASSERT_NE(g1, std::string::npos);
  EXPECT_LT(g0, g1);
  EXPECT_NE(t.find("LOST"), std::string::npos) << t;
}

// The board keeps a count, not the loaned sequence: a learner waiting on three senders says so,
// and one that names none says only what it waits for.
TEST(StatusBoard, AWaitingLearnerShowsHowManySendersAreMissing) {
  uavmec_LearnerStatus s = Learner(480);
  std::strcpy(s.waiting_for, "batch 3");
  std::uint32_t missing[] = {0, 2, 5};
  s.missing._buffer = missing;
  s.missing._length = s.missing._maximum = 3;
  StatusBoard board;
  board.OnLearner(s, 10.0);
  std::string t = board.Render(10.5);
  EXPECT_NE(t.find("waiting for batch 3 (3 senders missing)"), std::string::npos) << t;
  s.missing._length = 0;
  board.OnLearner(s, 11.0);
  t = board.Render(11.5);
  EXPECT_NE(t.find("waiting for batch 3\n"), std::string::npos) << t;
}

// A stream with two writers shows under the process that reads it, and only there.
TEST(StatusBoard, AContestedStreamShowsUnderTheProcessThatReadsIt) {
  uavmec_LearnerStatus s = Learner(480);
  std::strcpy(s.contested, "Trajectory group 0 uav 2");
  uavmec_WorkerStatus w = Worker("worker@h2:20", 0, 1);
  std::strcpy(w.contested, "UavState group 0 uav 3");
  StatusBoard board;
  board.OnLearner(s, 10.0);
  board.OnWorker(w, 10.0);
  board.OnWorker(Worker("worker@h3:31", 0, 2), 10.0);
  const std::string t = board.Render(10.5);
  EXPECT_NE(t.find("CONTESTED: Trajectory group 0 uav 2\n"), std::string::npos) << t;
  // Right under its worker's row (h2, uav 1), before the next worker's (h3, uav 2), which has none.
  const auto h2 = t.find(" h2 "), h3 = t.find(" h3 ");
  const auto contested = t.find("CONTESTED: UavState group 0 uav 3\n");
  ASSERT_NE(contested, std::string::npos) << t;
  EXPECT_LT(h2, contested) << t;
  EXPECT_LT(contested, h3) << t;
  EXPECT_NE(h3, std::string::npos) << t;
  EXPECT_EQ(t.find("CONTESTED", contested + 1), std::string::npos) << t;
  EXPECT_EQ(ToJson(s)["contested"], "Trajectory group 0 uav 2");
  EXPECT_EQ(ToJson(w)["contested"], "UavState group 0 uav 3");
}

uavmec_ExpertStatus Expert(const char* id, const char* run) {
  uavmec_ExpertStatus e;
  std::memset(&e, 0, sizeof e);
  std::strcpy(e.process_id, id);
  std::strcpy(e.run_id, run);
  e.learner_samples = 320;
  e.learner_capacity = 640;
  e.episodes = 32;
  e.batches = 17;
  e.samples = 5000000000ull;  // past 32 bits: the column is 64-bit
  std::strcpy(e.state, "refilling");
  std::strcpy(e.waiting_for, "the learner to fill its expert buffer");
  return e;
}

// The expert section: one row per expert with its own figures, sorted by run, and the same
// live / quiet / LOST life as a worker's (the liveliness of its status writer).
TEST(StatusBoard, ExpertsShowTheirFiguresAndTurnLost) {
  StatusBoard board;
  EXPECT_NE(board.Render(0).find("experts: 0\n"), std::string::npos);
  board.OnExpert(Expert("expert@h5:50", "run-b"), 10.0);
  uavmec_ExpertStatus full = Expert("expert@h4:40", "run-a");
  full.learner_samples = 640;
  full.learner_full = true;
  full.batches = 3;
  full.samples = 1234;
  std::strcpy(full.state, "done");
  full.waiting_for[0] = '\0';
  board.OnExpert(full, 10.0);
  const std::string t = board.Render(11.5);
  EXPECT_NE(t.find("experts: 2"), std::string::npos) << t;
  const auto a = t.find("run-a"), b = t.find("run-b");
  ASSERT_NE(a, std::string::npos) << t;
  ASSERT_NE(b, std::string::npos) << t;
  EXPECT_LT(a, b) << "sorted by run:\n" << t;
  const std::string row_a = t.substr(t.rfind('\n', a) + 1, t.find('\n', a) - t.rfind('\n', a) - 1);
  const std::string row_b = t.substr(t.rfind('\n', b) + 1, t.find('\n', b) - t.rfind('\n', b) - 1);
  EXPECT_EQ(Words(row_a), (std::vector<std::string>{"live", "run-a", "h4", "done", "3", "1234",
                                                    "32", "640/640", "full", "1.5", "-"}))
      << row_a;
  EXPECT_EQ(Words(row_b),
            (std::vector<std::string>{"live", "run-b", "h5", "refilling", "17", "5000000000", "32",
                                      "320/640", "1.5", "the", "learner", "to", "fill", "its",
                                      "expert", "buffer"}))
      << row_b;
  EXPECT_EQ(board.StateOf("expert@h5:50", 10.0 + kQuietS + 0.1), "quiet");
  board.OnLost("expert@h5:50");
  EXPECT_EQ(board.StateOf("expert@h5:50", 11.0), "LOST");
  EXPECT_EQ(board.StateOf("expert@h4:40", 11.0), "live");
  const std::string lost = board.Render(12.0);
  EXPECT_EQ(Words(lost.substr(lost.rfind('\n', lost.find("run-b")) + 1))[0], "LOST") << lost;
  board.OnExpert(Expert("expert@h5:50", "run-b"), 12.0);
  EXPECT_EQ(board.StateOf("expert@h5:50", 12.0), "live");
}

TEST(StatusBoard, HostOfProcessId) {
  EXPECT_EQ(HostOf("worker@vm-3:1234"), "vm-3");
  EXPECT_EQ(HostOf("learner@a:b:1"), "a:b");
  EXPECT_EQ(HostOf("nohost"), "?");
}

TEST(SampleJson, NormsAndNonFiniteValues) {
  const float v[] = {3, 4};
  EXPECT_DOUBLE_EQ(L2Norm(v, 2), 5.0);
  float bad[] = {1, std::numeric_limits<float>::infinity()};
  EXPECT_TRUE(std::isnan(L2Norm(bad, 2)));
  float params[] = {1, 2, 2};
  uint32_t shape[] = {2, 1};
  uavmec_PolicyWeights w;
  std::memset(&w, 0, sizeof w);
  w.uav = 3;
  w.version = 9;
  w.incarnation = 0xabcull;
  w.flight_params._buffer = params;
  w.flight_params._length = 3;
  w.flight_shape._buffer = shape;
  w.flight_shape._length = 2;
  w.alloc_params._buffer = bad;
  w.alloc_params._length = 2;
  const nlohmann::ordered_json j = Summary(w);
  EXPECT_EQ(j["uav"], 3);
  EXPECT_EQ(j["version"], 9);
  EXPECT_EQ(j["incarnation"], "0000000000000abc");
  EXPECT_EQ(j["flight_params"], 3);
  EXPECT_DOUBLE_EQ(j["flight_norm"].get<double>(), 3.0);
  EXPECT_TRUE(j["alloc_norm"].is_null());  // JSON has no NaN
  EXPECT_EQ(j["flight_shape"], nlohmann::ordered_json::array({2, 1}));
}

TEST(SampleJson, StatusIsWhole) {
  uavmec_LearnerStatus s = Learner(12);
  uint32_t missing[] = {2, 5};
  s.missing._buffer = missing;
  s.missing._length = 2;
  std::strcpy(s.waiting_for, "batch 3");
  const nlohmann::ordered_json j = ToJson(s);
  EXPECT_EQ(j["episodes"], 12);
  EXPECT_EQ(j["dropped_expert_overflow"], 9);
  EXPECT_EQ(j["missing"], nlohmann::ordered_json::array({2, 5}));
  EXPECT_EQ(j["waiting_for"], "batch 3");
  EXPECT_FLOAT_EQ(j["policy_lag_mean"].get<float>(), 0.5f);
}

// echo prints the status topics and RunInfo whole: each key holds its own field (every numeric
// field set to a distinct value), the booleans, strings and the incarnation as text.
TEST(SampleJson, EachKeyHoldsItsOwnField) {
  uavmec_LearnerStatus s;
  std::memset(&s, 0, sizeof s);
  s.version = 101;
  s.episodes = 102;
  s.env_steps = 103;
  s.trajectories = 104;
  s.expert_samples = 105;
  s.expert_capacity = 106;
  s.dropped_stale = 107;
  s.dropped_future = 108;
  s.dropped_dims = 109;
  s.dropped_range = 110;
  s.dropped_non_finite = 111;
  s.dropped_run = 112;
  s.dropped_incomplete_world = 113;
  s.fragment_gaps = 114;
  s.dropped_duplicate = 115;
  s.dropped_impostor = 116;
  s.dropped_expert = 117;
  s.dropped_expert_overflow = 118;
  s.policy_lag_max = 119;
  s.fallback_slots = 120;
  s.waiting_batch = 121;
  s.policy_lag_mean = 0.25f;
  s.expert_full = true;
  s.finished = true;
  s.incarnation = 0x12ull;
  std::strcpy(s.process_id, "learner@h:1");
  std::strcpy(s.run_id, "r");
  {
    const nlohmann::ordered_json j = ToJson(s);
    EXPECT_EQ(j["version"], 101) << "version";
    EXPECT_EQ(j["episodes"], 102) << "episodes";
    EXPECT_EQ(j["env_steps"], 103) << "env_steps";
    EXPECT_EQ(j["trajectories"], 104) << "trajectories";
    EXPECT_EQ(j["expert_samples"], 105) << "expert_samples";
    EXPECT_EQ(j["expert_capacity"], 106) << "expert_capacity";
    EXPECT_EQ(j["dropped_stale"], 107) << "dropped_stale";
    EXPECT_EQ(j["dropped_future"], 108) << "dropped_future";
    EXPECT_EQ(j["dropped_dims"], 109) << "dropped_dims";
    EXPECT_EQ(j["dropped_range"], 110) << "dropped_range";
    EXPECT_EQ(j["dropped_non_finite"], 111) << "dropped_non_finite";
    EXPECT_EQ(j["dropped_run"], 112) << "dropped_run";
    EXPECT_EQ(j["dropped_incomplete_world"], 113) << "dropped_incomplete_world";
    EXPECT_EQ(j["fragment_gaps"], 114) << "fragment_gaps";
    EXPECT_EQ(j["dropped_duplicate"], 115) << "dropped_duplicate";
    EXPECT_EQ(j["dropped_impostor"], 116) << "dropped_impostor";
    EXPECT_EQ(j["dropped_expert"], 117) << "dropped_expert";
    EXPECT_EQ(j["dropped_expert_overflow"], 118) << "dropped_expert_overflow";
    EXPECT_EQ(j["policy_lag_max"], 119) << "policy_lag_max";
    EXPECT_EQ(j["fallback_slots"], 120) << "fallback_slots";
    EXPECT_EQ(j["waiting_batch"], 121) << "waiting_batch";
    EXPECT_EQ(j["policy_lag_mean"], 0.25);
    EXPECT_EQ(j["expert_full"], true);
    EXPECT_EQ(j["reproducible"], false);
    EXPECT_EQ(j["finished"], true);
    EXPECT_EQ(j["incarnation"], "0000000000000012");
    EXPECT_EQ(j["process_id"], "learner@h:1");
    EXPECT_EQ(j["run_id"], "r");
  }
  uavmec_WorkerStatus w;
  std::memset(&w, 0, sizeof w);
  w.group = 201;
  w.uav = 202;
  w.episode = 203;
  w.version = 204;
  w.timeouts = 205;
  w.batches = 206;
  std::strcpy(w.waiting_for, "weights v3");
  {
    const nlohmann::ordered_json j = ToJson(w);
    EXPECT_EQ(j["group"], 201) << "group";
    EXPECT_EQ(j["uav"], 202) << "uav";
    EXPECT_EQ(j["episode"], 203) << "episode";
    EXPECT_EQ(j["version"], 204) << "version";
    EXPECT_EQ(j["timeouts"], 205) << "timeouts";
    EXPECT_EQ(j["batches"], 206) << "batches";
    EXPECT_EQ(j["waiting_for"], "weights v3");
  }
  uavmec_ExpertStatus e;
  std::memset(&e, 0, sizeof e);
  e.learner_samples = 401;
  e.learner_capacity = 402;
  e.episodes = 403;
  e.batches = 404;
  e.samples = 405;
  e.incarnation = 0x34ull;
  e.learner_full = true;
  std::strcpy(e.process_id, "expert@h:3");
  std::strcpy(e.run_id, "r");
  std::strcpy(e.state, "filling");
  std::strcpy(e.waiting_for, "the learner");
  {
    const nlohmann::ordered_json j = ToJson(e);
    EXPECT_EQ(j["learner_samples"], 401) << "learner_samples";
    EXPECT_EQ(j["learner_capacity"], 402) << "learner_capacity";
    EXPECT_EQ(j["episodes"], 403) << "episodes";
    EXPECT_EQ(j["batches"], 404) << "batches";
    EXPECT_EQ(j["samples"], 405) << "samples";
    EXPECT_EQ(j["incarnation"], "0000000000000034");
    EXPECT_EQ(j["learner_full"], true);
    EXPECT_EQ(j["process_id"], "expert@h:3");
    EXPECT_EQ(j["run_id"], "r");
    EXPECT_EQ(j["state"], "filling");
    EXPECT_EQ(j["waiting_for"], "the learner");
    EXPECT_EQ(j.size(), 11u) << j.dump();
  }
  uavmec_RunInfo r;
  std::memset(&r, 0, sizeof r);
  r.protocol_version = 301;
  r.config_hash = 302;
  r.num_uavs = 303;
  r.obs_dim = 304;
  r.flight_dim = 305;
  r.alloc_dim = 306;
  r.slots = 307;
  r.replicas = 308;
  r.groups = 309;
  r.sync_lag = 310;
  r.actor_kind = 311;
  r.flight_params = 312;
  r.alloc_params = 313;
  r.resumed_version = 314;
  r.sync_mode = true;
  std::strcpy(r.learner_id, "learner@h:2");
  std::strcpy(r.config_text, "run { }");
  {
    const nlohmann::ordered_json j = ToJson(r);
    EXPECT_EQ(j["protocol_version"], 301) << "protocol_version";
    EXPECT_EQ(j["config_hash"], 302) << "config_hash";
    EXPECT_EQ(j["num_uavs"], 303) << "num_uavs";
    EXPECT_EQ(j["obs_dim"], 304) << "obs_dim";
    EXPECT_EQ(j["flight_dim"], 305) << "flight_dim";
    EXPECT_EQ(j["alloc_dim"], 306) << "alloc_dim";
    EXPECT_EQ(j["slots"], 307) << "slots";
    EXPECT_EQ(j["replicas"], 308) << "replicas";
    EXPECT_EQ(j["groups"], 309) << "groups";
    EXPECT_EQ(j["sync_lag"], 310) << "sync_lag";
    EXPECT_EQ(j["actor_kind"], 311) << "actor_kind";
    EXPECT_EQ(j["flight_params"], 312) << "flight_params";
    EXPECT_EQ(j["alloc_params"], 313) << "alloc_params";
    EXPECT_EQ(j["resumed_version"], 314) << "resumed_version";
    EXPECT_EQ(j["sync_mode"], true);
    EXPECT_EQ(j["learner_id"], "learner@h:2");
    EXPECT_EQ(j["config_text"], "run { }");
  }
  double positions[] = {1.5, -2.5, 3.5, 4.5};
  uavmec_UavState u;
  std::memset(&u, 0, sizeof u);
  u.group = 1;
  u.uav = 2;
  u.episode = 3;
  u.slot = 4;
  u.replicas = 2;
  u.positions._buffer = positions;
  u.positions._length = 4;
  const nlohmann::ordered_json j = ToJson(u);
  EXPECT_EQ(j["group"], 1);
  EXPECT_EQ(j["uav"], 2);
  EXPECT_EQ(j["episode"], 3);
  EXPECT_EQ(j["slot"], 4);
  EXPECT_EQ(j["replicas"], 2);
  EXPECT_EQ(j["positions"], nlohmann::ordered_json::array({1.5, -2.5, 3.5, 4.5}));
}

}  // namespace
}  // namespace uavmec::monitor
