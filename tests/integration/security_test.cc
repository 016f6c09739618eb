// DDS Security with the real processes (docs/security.md), each test with a PKI of its own made
// by deploy/security/make_pki.sh, the processes on loopback.xml + secure.xml:
//   (a) a secure sync run ends with the plain run's weights;
//   (b) outsiders (no credentials, another CA's complete PKI, a revoked certificate) see nothing
//       of a secure run and reach nobody;
//   (c) a worker's identity cannot write PolicyWeights, RunInfo, LearnerStatus or ExpertStatus;
//   (e) a capture of a secure run on lo has no topic name, type name or payload in clear.
//   (f) the expert's identity publishes ExpertStatus and the monitor's reads it;
// (d), bad certificates at start, is security_refusal_test.cc.
#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "security_fixture.h"

namespace uavmec {
namespace {

// (a) Security changes how the bytes travel, not what the processes compute: a secure sync run
// ends with the weights of the plain run of the same seed.
TEST_F(Security, SecureSyncRunEndsWithThePlainRunsWeights) {
  const std::string cfg = Config("episodes: 80 seed: 11");
  SecureRun secure = StartSecureRun(cfg, dir() + "/secure");
  ExpectFinished(secure);
  const auto s = Summary(dir() + "/secure");
  EXPECT_TRUE(s["finished"].get<bool>()) << s.dump();
  EXPECT_TRUE(s["reproducible"].get<bool>()) << s.dump();
  Plain();
  auto learner = Learner(cfg, "ppo", {}, dir() + "/plain");
  auto workers = Workers(cfg);
  ExpectExit(*learner, 0, 90s, "plain learner");
  for (auto& w : workers) ExpectExit(*w, 0, 30s, "plain worker");
  EXPECT_EQ(WeightsHash(dir() + "/secure/latest.ckpt"), WeightsHash(dir() + "/plain/latest.ckpt"));
}

// (b) Three outsiders stay through a whole secure run, reading every topic and writing forged
// weights, RunInfo, a "finished" LearnerStatus and trajectories for every uav: one without
// credentials (the plain profile), one with a complete PKI of its own (another CA), one whose
// certificate the run's CRL revokes (it kept the CRL from before the revocation). None discovers
// a participant or a publication or takes a sample, nothing they wrote arrives (the learner
// counts no drop and knows only the four workers; no worker logs a dropped weight), and the run's
// processes log the refused certificates by subject.
TEST_F(Security, OutsidersSeeNothingOfASecureRunAndReachNobody) {
  Shell("bash " + Source("deploy/security/make_pki.sh") + " init " + dir() +
        "/other --hosts local");
  std::filesystem::copy(pki_, dir() + "/old_crl", std::filesystem::copy_options::recursive);
  Shell("bash " + Source("deploy/security/make_pki.sh") + " revoke " + pki_ + " monitor");
  const std::string cfg = Config("episodes: 80 seed: 11");
  SecureRun run = StartSecureRun(cfg);
  Plain();
  auto plain = Peer("plain", 10);
  As(dir() + "/other/identities/worker-local", dir() + "/other");
  auto other_ca = Peer("other_ca", 10);
  As(dir() + "/old_crl/identities/monitor", dir() + "/old_crl");
  auto revoked = Peer("revoked", 10);
  ExpectFinished(run);
  for (auto* p : {plain.get(), other_ca.get(), revoked.get()}) {
    ExpectExit(*p, 0, 30s, "outsider");
    const std::string log = p->Log();
    EXPECT_TRUE(Contains(log, "participant: created")) << log;
    // Participants may be seen (SPDP is in clear by the specification); their endpoints not.
    EXPECT_EQ(PeerCount(log, "publications"), 0) << log;
    for (const char* topic : {"RunInfo", "PolicyWeights", "LearnerStatus", "WorkerStatus",
                              "ExpertStatus", "Trajectory", "UavState"}) {
      const long heard = PeerCount(log, std::string("heard ") + topic);
      EXPECT_LE(heard, 0) << topic << ":\n" << log;
    }
  }
  // The plain outsider could write (its own DDS accepted every sample); no reader matched them.
  EXPECT_GT(PeerCount(plain->Log(), "wrote PolicyWeights"), 0) << plain->Log();
  const auto s = Summary();
  for (const auto& [cause, n] : s["drops"].items()) EXPECT_EQ(n, 0) << cause << ": " << s.dump();
  EXPECT_EQ(s["senders"].size(), 4u) << s.dump();
  EXPECT_TRUE(s["reproducible"].get<bool>()) << s.dump();
  std::string logs = run.learner->Log();
  for (auto& w : run.workers) {
    EXPECT_FALSE(Contains(w->Log(), "dropped PolicyWeights")) << w->Log();
    logs += w->Log();
  }
  // Cyclone's refusals, logged by whichever side answered the handshake (the outsider or a
  // process of the run: which side starts it depends on the participants' GUIDs).
  logs += other_ca->Log() + revoked->Log();
  EXPECT_TRUE(Contains(logs, "unable to get local issuer certificate")) << logs;
  EXPECT_TRUE(Contains(logs, "certificate revoked")) << logs;
}

// (c) A valid identity with a worker's permissions: DDS Security refuses to create its writers of
// the learner's topics (DDS_RETCODE_NOT_ALLOWED_BY_SECURITY, before anything is sent), so the
// workers never see, let alone play, weights from it. It still reads what a worker may read.
TEST_F(Security, WorkerIdentityCannotWriteTheLearnersTopics) {
  const std::string cfg = Config("episodes: 80 seed: 11");
  SecureRun run = StartSecureRun(cfg);
  ASSERT_TRUE(WaitFor([&] { return MetricsRows() >= 1; }, 60s)) << run.learner->Log();
  As(Identity("worker-local"));
  auto peer = Peer("worker_identity", 4);
  ExpectExit(*peer, 0, 30s, "worker-identity peer");
  ExpectFinished(run);
  const std::string log = peer->Log();
  for (const char* topic : {"PolicyWeights", "RunInfo", "LearnerStatus"}) {
    EXPECT_TRUE(Contains(log, std::string("writer ") + topic + ": refused: dds_create_writer(" +
                                  topic +
                                  "): not allowed by security: this identity's permissions do "
                                  "not grant writing " +
                                  topic))
        << log;
  }
  // A topic the identity may neither read nor write is refused at the topic already.
  EXPECT_TRUE(Contains(log,
                       "writer ExpertStatus: refused: dds_create_topic(ExpertStatus): not allowed "
                       "by security: this identity's permissions do not grant using ExpertStatus"))
      << log;
  EXPECT_TRUE(Contains(log, "writer Trajectory: created")) << log;
  EXPECT_GT(PeerCount(log, "heard PolicyWeights"), 0) << log;
  EXPECT_TRUE(Contains(log,
                       "reader WorkerStatus: refused: dds_create_reader(WorkerStatus): not "
                       "allowed by security: this identity's permissions do not grant "
                       "reading WorkerStatus"))
      << log;
  for (auto& w : run.workers) EXPECT_FALSE(Contains(w->Log(), "dropped PolicyWeights")) << w->Log();
  Plain();
  Process inprocess({Bin("uavmec_learner"), "--inprocess", "--quiet", "--config", cfg, "--algo",
                     "ppo", "--out", dir() + "/inprocess"},
                    dir() + "/inprocess.log");
  ExpectExit(inprocess, 0, 60s, "in-process learner");
  EXPECT_EQ(WeightsHash(dir() + "/run/latest.ckpt"), WeightsHash(dir() + "/inprocess/latest.ckpt"));
}

// (f) ExpertStatus is the expert's to write and the monitor's to read: in a secure DPPOIL run the
// real expert, as the expert identity, publishes its status (a refused writer would end it with
// exit 2), and `uavmec_monitor echo ExpertStatus` as the monitor identity prints it.
TEST_F(Security, TheMonitorIdentityReadsTheExpertsStatus) {
  // A buffer of 400 episodes keeps the expert at it for a while (the monitor must hear it).
  const std::string cfg = dir() + "/expert.pbtxt";
  std::ofstream(cfg) << "network { hidden: 32 } gail { expert_buffer_episodes: 400 } "
                        "run { replicas: 4 checkpoint_every_updates: 2 peer_timeout_s: 0.5 "
                        "episodes: 40 seed: 11 } scenario { slots: 10 }\n";
  As(Identity("monitor"));
  Process monitor({Bin("uavmec_monitor"), "echo", "ExpertStatus", "--json", "--count", "1", "--run",
                   run_, "--domain", std::to_string(domain_)},
                  dir() + "/monitor.log");
  As(Identity("learner"));
  auto learner = Learner(cfg, "dppoil");
  As(Identity("expert"));
  Process expert(
      {Bin("uavmec_expert"), "--config", cfg, "--run", run_, "--domain", std::to_string(domain_)},
      dir() + "/expert.log");
  As(Identity("worker-local"));
  auto workers = Workers(cfg);
  ExpectExit(monitor, 0, 60s, "monitor identity");
  ExpectExit(expert, 0, 60s, "secure expert");
  ExpectExit(*learner, 0, 90s, "secure learner");
  for (auto& w : workers) ExpectExit(*w, 0, 30s, "secure worker");
  const std::string out = monitor.Log();
  const auto brace = out.find('{');
  ASSERT_NE(brace, std::string::npos) << out;
  const auto j = nlohmann::json::parse(out.substr(brace, out.find('\n', brace) - brace));
  EXPECT_EQ(j["run_id"], run_) << out;
  EXPECT_EQ(j["process_id"].get<std::string>().rfind("expert@", 0), 0u) << out;
}

// (e) tshark on lo while a secure run (domain D) and, as a control that the capture and the
// search work, two plain peers (domain D + 1) exchange samples. The plain part shows topic
// names, type names and the peers' marker in clear; the secure part has RTPS traffic but no
// topic, type or partition parameter that tshark can dissect, and none of the run's names or
// payload strings in its bytes. A topic name does appear in one place the DDS Security handshake
// sends in clear by design: the permissions documents (<topic>NAME</topic>), so the count of
// each topic name must equal its count inside <topic> elements. Needs root to capture (CI runs
// as root); fails, not skips, without it.
TEST_F(Security, CaptureOfASecureRunHasNoTopicTypeOrPayloadInClear) {
  ASSERT_EQ(geteuid(), 0u) << "capturing on lo needs root (CAP_NET_RAW); run as root, as CI does";
  ASSERT_EQ(std::system("command -v tshark > /dev/null"), 0)
      << "tshark missing: apt-get install tshark (deploy/setup.sh installs it)";
  // Domains 220-229 are used by no other test (the others draw 10-219), so tests running
  // beside this one never add their plain traffic to the capture. Every datagram of domains D and
  // D + 1 goes to a port in [7400 + 250 D, 7400 + 250 D + 499].
  domain_ = 220 + getpid() % 10;
  const int low = 7400 + 250 * domain_, high = low + 499, split = low + 249;
  const std::string pcap = dir() + "/capture.pcap";
  Process tshark({"/usr/bin/tshark", "-i", "lo", "-q", "-w", pcap, "-f",
                  "udp dst portrange " + std::to_string(low) + "-" + std::to_string(high)},
                 dir() + "/tshark.log");
  ASSERT_TRUE(WaitFor([&] { return Contains(tshark.Log(), "Capturing on"); }, 20s)) << tshark.Log();
  const std::string cfg = Config("episodes: 40 seed: 3");
  SecureRun run = StartSecureRun(cfg);
  Plain();
  auto control_a = Peer("control_a", 4, "plain-control-marker", domain_ + 1);
  auto control_b = Peer("control_b", 4, "plain-control-marker", domain_ + 1);
  ExpectFinished(run);
  ExpectExit(*control_a, 0, 30s, "control peer");
  ExpectExit(*control_b, 0, 30s, "control peer");
  std::this_thread::sleep_for(1s);
  tshark.Signal(SIGINT);
  ASSERT_TRUE(tshark.Wait(10s).has_value());
  const auto part = [&](const std::string& name, const std::string& filter) {
    const std::string out = dir() + "/" + name + ".pcap";
    Shell("tshark -r " + pcap + " -Y '" + filter + "' -w " + out + " 2>/dev/null");
    return out;
  };
  const std::string secure = part("secure", "udp.dstport <= " + std::to_string(split));
  const std::string plain = part("plain", "udp.dstport > " + std::to_string(split));
  const auto fields = [&](const std::string& file) {
    const std::string out = file + ".fields";
    Shell("tshark -r " + file +
          " -T fields -e rtps.param.topicName -e rtps.param.typeName -e rtps.param.partition "
          "2>/dev/null | tr -d '\\t\\n' > " +
          out);
    return ReadFile(out);
  };
  const std::string secure_bytes = ReadFile(secure), plain_bytes = ReadFile(plain);
  // The control: what a plain capture shows.
  EXPECT_TRUE(Contains(fields(plain), "PolicyWeights")) << "the plain control shows no topic";
  EXPECT_TRUE(Contains(plain_bytes, "uavmec::PolicyWeights"));
  EXPECT_TRUE(Contains(plain_bytes, "plain-control-marker"));
  // The secure run: traffic, nothing dissectable, nothing of its names or payload.
  EXPECT_GT(secure_bytes.size(), 100000u) << "too little captured from the secure run";
  EXPECT_EQ(fields(secure), "");
  for (const std::string& clear : {std::string("uavmec::"), run_, std::string("learner@"),
                                   std::string("worker@"), std::string("hidden: 32")}) {
    EXPECT_EQ(Count(secure_bytes, clear), 0u) << "'" << clear << "' in clear in the secure run";
  }
  for (const char* topic : {"Trajectory", "PolicyWeights", "ExpertSamples", "UavState", "RunInfo",
                            "LearnerStatus", "WorkerStatus", "ExpertStatus"}) {
    EXPECT_EQ(Count(secure_bytes, topic),
              Count(secure_bytes, std::string("<topic>") + topic + "</topic>"))
        << topic << " in clear outside a permissions document";
  }
}

}  // namespace
}  // namespace uavmec
