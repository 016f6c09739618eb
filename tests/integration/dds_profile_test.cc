// A DDS profile that cannot be used on this host (a wrong or missing interface) stops each real
// process at start with an error naming the interface and the profile, not Cyclone's bare "Error".
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "process.h"

namespace uavmec {
namespace {

using namespace std::chrono_literals;
using testing::Process;

// The line of `log` that mentions dds_create_participant (the process's own error line; Cyclone's
// line above it names the setting in its own words).
std::string ParticipantErrorLine(const std::string& log) {
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);) {
    if (line.find("dds_create_participant") != std::string::npos) return line;
  }
  return "";
}

class ProfileError : public ::testing::TestWithParam<const char*> {
 protected:
  // Runs the process named by the test parameter on deploy/dds/lan.xml and returns its log.
  std::string RunWithLanProfile() {
    const std::string binary = GetParam();
    const std::string dir =
        ::testing::TempDir() + "/uavmec_profile_" + binary + "_" + std::to_string(getpid());
    std::filesystem::create_directories(dir);
    setenv("CYCLONEDDS_URI",
           ("file://" + std::string(UAVMEC_SOURCE_DIR) + "/deploy/dds/lan.xml").c_str(), 1);
    std::vector<std::string> argv = {std::string(UAVMEC_BIN_DIR) + "/" + binary,
                                     "--config",
                                     std::string(UAVMEC_SOURCE_DIR) + "/deploy/configs/paper.pbtxt",
                                     "--run",
                                     "profile-error",
                                     "--domain",
                                     "3"};
    if (binary == "uavmec_worker") {
      for (const char* a : {"--uav", "0", "--group", "0"}) argv.push_back(a);
    } else if (binary == "uavmec_learner") {
      argv.push_back("--out");
      argv.push_back(dir + "/run");
    }
    Process p(argv, dir + "/log");
    const auto rc = p.Wait(30s);
    const std::string log = p.Log();
    EXPECT_TRUE(rc.has_value()) << binary << " still runs after 30 s; log:\n" << log;
    if (rc) {
      EXPECT_NE(*rc, 0) << log;
    }
    std::filesystem::remove_all(dir);
    return log;
  }
};

TEST_P(ProfileError, NamesAMissingInterfaceAndTheProfile) {
  setenv("UAVMEC_DDS_INTERFACE", "nosuch0", 1);
  const std::string log = RunWithLanProfile();
  const std::string line = ParticipantErrorLine(log);
  ASSERT_FALSE(line.empty()) << log;
  EXPECT_NE(line.find("UAVMEC_DDS_INTERFACE=nosuch0"), std::string::npos) << line;
  EXPECT_NE(line.find("no such interface"), std::string::npos) << line;
  EXPECT_NE(line.find("deploy/dds/lan.xml"), std::string::npos) << line;
  unsetenv("UAVMEC_DDS_INTERFACE");
}

TEST_P(ProfileError, NamesAnUnsetInterfaceAndTheProfile) {
  unsetenv("UAVMEC_DDS_INTERFACE");
  const std::string line = ParticipantErrorLine(RunWithLanProfile());
  ASSERT_FALSE(line.empty());
  EXPECT_NE(line.find("UAVMEC_DDS_INTERFACE=(unset)"), std::string::npos) << line;
  EXPECT_NE(line.find("deploy/dds/lan.xml"), std::string::npos) << line;
}

INSTANTIATE_TEST_SUITE_P(Processes, ProfileError,
                         ::testing::Values("uavmec_worker", "uavmec_learner", "uavmec_expert"));

}  // namespace
}  // namespace uavmec
