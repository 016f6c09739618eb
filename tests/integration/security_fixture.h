// The DDS Security tests' fixture (docs/security.md): the integration fixture plus a PKI made by
// deploy/security/make_pki.sh for each test, and the environment that makes the next process
// plain or secure as one identity (loopback.xml + secure.xml, UAVMEC_DDS_PKI, UAVMEC_DDS_IDENTITY).
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "fixture.h"

namespace uavmec {

using testing::Process;
using testing::WaitFor;

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// The number on the peer's line "PREFIX N ..." (-1 when the line is missing).
inline long PeerCount(const std::string& log, const std::string& prefix) {
  const size_t at = log.find(prefix + " ");
  if (at == std::string::npos) return -1;
  return std::atol(log.c_str() + at + prefix.size() + 1);
}

class Security : public Integration {
 protected:
  void SetUp() override {
    Integration::SetUp();
    pki_ = dir() + "/pki";
    Shell("bash " + Source("deploy/security/make_pki.sh") + " init " + pki_ + " --hosts local");
    secure_uri_ = "file://" + Source("deploy/dds/loopback.xml") + ",file://" +
                  Source("deploy/dds/secure.xml");
    plain_uri_ = "file://" + Source("deploy/dds/loopback.xml");
  }
  void TearDown() override {
    for (const char* v : {"UAVMEC_DDS_PKI", "UAVMEC_DDS_IDENTITY", "UAVMEC_DDS_GOVERNANCE"})
      unsetenv(v);
    Integration::TearDown();
  }

  static std::string Source(const std::string& path) {
    return std::string(UAVMEC_SOURCE_DIR) + "/" + path;
  }
  void Shell(const std::string& command) {
    const std::string log = dir() + "/shell.log";
    ASSERT_EQ(std::system(("(" + command + ") > " + log + " 2>&1").c_str()), 0) << command << ":\n"
                                                                                << ReadFile(log);
  }
  // The environment the next process starts with: plain, or secure as identity `name` of `pki`.
  void Plain() {
    setenv("CYCLONEDDS_URI", plain_uri_.c_str(), 1);
    unsetenv("UAVMEC_DDS_PKI");
    unsetenv("UAVMEC_DDS_IDENTITY");
  }
  void As(const std::string& identity_dir, const std::string& pki = "") {
    setenv("CYCLONEDDS_URI", secure_uri_.c_str(), 1);
    setenv("UAVMEC_DDS_PKI", (pki.empty() ? pki_ : pki).c_str(), 1);
    setenv("UAVMEC_DDS_IDENTITY", identity_dir.c_str(), 1);
  }
  std::string Identity(const std::string& name) const { return pki_ + "/identities/" + name; }

  // A sync PPO run of 80 episodes (20 versions) as the learner and worker-local identities.
  struct SecureRun {
    std::unique_ptr<Process> learner;
    std::vector<std::unique_ptr<Process>> workers;
  };
  SecureRun StartSecureRun(const std::string& cfg, const std::string& out = "") {
    SecureRun r;
    As(Identity("learner"));
    r.learner = Learner(cfg, "ppo", {}, out);
    As(Identity("worker-local"));
    r.workers = Workers(cfg);
    return r;
  }
  void ExpectFinished(SecureRun& r) {
    ExpectExit(*r.learner, 0, 90s, "secure learner");
    for (auto& w : r.workers) ExpectExit(*w, 0, 30s, "secure worker");
  }
  std::unique_ptr<Process> Peer(const std::string& tag, double seconds,
                                const std::string& marker = "uavmec-peer-marker", int domain = -1) {
    return std::make_unique<Process>(
        std::vector<std::string>{Bin("uavmec_security_peer"), "--run", run_, "--domain",
                                 std::to_string(domain < 0 ? domain_ : domain), "--seconds",
                                 std::to_string(seconds), "--marker", marker},
        dir() + "/peer_" + tag + ".log");
  }
  // A worker started on its own with the current environment: it must stop at participant
  // creation, exit 2, naming the security refusal and Cyclone's cause.
  void ExpectWorkerRefused(const std::string& tag, const std::string& cause) {
    const std::string cfg = Config("episodes: 8", "", "refused.pbtxt");
    Process worker({Bin("uavmec_worker"), "--uav", "0", "--group", "0", "--config", cfg, "--run",
                    run_, "--domain", std::to_string(domain_)},
                   dir() + "/refused_" + tag + ".log");
    ExpectExit(worker, 2, 20s, tag.c_str());
    const std::string log = worker.Log();
    EXPECT_TRUE(Contains(log, "DDS security refused this participant: check UAVMEC_DDS_IDENTITY="))
        << tag << ":\n"
        << log;
    EXPECT_TRUE(Contains(log, "(Cyclone: ")) << tag << ":\n" << log;
    EXPECT_TRUE(Contains(log, cause)) << tag << ": expected '" << cause << "' in\n" << log;
  }

  std::string pki_, secure_uri_, plain_uri_;
};

}  // namespace uavmec
