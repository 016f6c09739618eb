// deploy/reproduce.sh end to end on tiny budgets: every output file, a results row per method, a
// claims row per claim, a second run that trains nothing again, and cells trained two at a time
// equal to cells trained one at a time, bit for bit.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "process.h"

namespace uavmec {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

class Reproduce : public ::testing::Test {
 protected:
  void SetUp() override {
    // deploy/setup.sh installs it; a machine without it fails here rather than skipping.
    ASSERT_EQ(std::system("command -v rsvg-convert > /dev/null"), 0)
        << "rsvg-convert missing (librsvg2-bin, installed by deploy/setup.sh)";
    dir_ = ::testing::TempDir() + "/uavmec_reproduce_" + std::to_string(getpid());
    fs::remove_all(dir_);
    setenv("UAVMEC_BIN", UAVMEC_BIN_DIR, 1);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  // Runs the script to the end and returns its log.
  std::string Run(const std::string& log, const std::string& jobs = "2",
                  const std::string& methods = "ppo,mappo,random,expert",
                  const std::string& out = "out") {
    testing::Process p(
        {"/bin/bash", std::string(UAVMEC_SOURCE_DIR) + "/deploy/reproduce.sh", "--episodes", "64",
         "--seeds", "2", "--methods", methods, "--jobs", jobs, "--out", dir_ + "/" + out},
        dir_ + "/" + log);
    // Generous: under the sanitizers on a 2-core machine without AVX-512 one run of the script
    // takes ~60 s alone and more beside the rest of the suite.
    const auto rc = p.Wait(300s);
    EXPECT_TRUE(rc.has_value()) << "reproduce.sh did not finish; log:\n" << p.Log();
    EXPECT_EQ(rc.value_or(-1), 0) << p.Log();
    return p.Log();
  }
  static std::string Slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    EXPECT_TRUE(in.good()) << path;
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  std::string dir_;
};

TEST_F(Reproduce, TinyBudgetWritesEveryOutputAndResumes) {
  fs::create_directories(dir_);
  Run("first.log");
  const std::string out = dir_ + "/out";
  for (const char* f : {"fig3a.svg", "fig3a.png", "fig3b.svg", "fig3b.png", "fig3c.svg",
                        "fig3c.png", "results.md", "results.json", "claims.md"}) {
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
    if (fs::exists(out + "/" + f)) {
      EXPECT_GT(fs::file_size(out + "/" + f), 100u) << f;
    }
  }
  std::ifstream in(out + "/results.json");
  const nlohmann::json results = nlohmann::json::parse(in);
  std::set<std::string> rows;
  for (const auto& m : results["methods"]) {
    rows.insert(m["method"].get<std::string>());
    EXPECT_TRUE(m["figures"].contains("offloads")) << m["method"];
  }
  EXPECT_EQ(rows, (std::set<std::string>{"ppo", "mappo", "random", "expert"}));
  for (const auto& m : results["methods"]) {
    if (m["kind"] == "learned") {
      EXPECT_EQ(m["figures"]["offloads"]["values"].size(), 2u);
    }
  }
  EXPECT_EQ(results["claims"].size(), 9u);
  std::ifstream claims_in(out + "/claims.md");
  const std::string claims((std::istreambuf_iterator<char>(claims_in)),
                           std::istreambuf_iterator<char>());
  for (int i = 1; i <= 9; ++i) {
    EXPECT_NE(claims.find("| C" + std::to_string(i) + " |"), std::string::npos) << i;
  }
  EXPECT_NE(claims.find("not tested: not run (dppoil)"), std::string::npos);  // C6, C7, C9
  EXPECT_NE(claims.find("## Sensitivity to the reading"), std::string::npos);
  // The default config lies in the repository: the tables name it by that path, not this
  // machine's.
  EXPECT_NE(claims.find("config `deploy/configs/paper.pbtxt`"), std::string::npos) << claims;
  EXPECT_EQ(results["config"], "deploy/configs/paper.pbtxt");
  // Each cell's floor figures from its learner_summary.json, and the job's: its FLOP over the
  // rate times the cores, against the training phase's wall time.
  const auto& floor = results["floor"];
  EXPECT_EQ(floor["cells"], 4) << floor.dump();
  EXPECT_EQ(floor["cells_without"], 0) << floor.dump();
  EXPECT_GT(floor["cores"].get<int>(), 0) << floor.dump();
  EXPECT_GT(floor["train_wall_s"].get<double>(), 0) << floor.dump();
  ASSERT_TRUE(floor["fraction"].is_number()) << floor.dump();
  double flop = 0;
  for (const auto& cell : floor["per_cell"]) flop += cell["flop"].get<double>();
  EXPECT_GT(flop, 0);
  EXPECT_DOUBLE_EQ(floor["flop"].get<double>(), flop);
  EXPECT_DOUBLE_EQ(floor["fraction"].get<double>(),
                   flop / (floor["gemm_gflops"].get<double>() * 1e9 * floor["cores"].get<int>()) /
                       floor["train_wall_s"].get<double>());
  EXPECT_NE(Slurp(out + "/results.md").find(" of the floor**"), std::string::npos);

  // Finished cells are not trained again.
  const auto stamp = fs::last_write_time(out + "/cells/ppo_s1/latest.ckpt");
  const std::string again = Run("second.log");
  EXPECT_EQ(fs::last_write_time(out + "/cells/ppo_s1/latest.ckpt"), stamp);
  EXPECT_EQ(again.find("training"), std::string::npos) << again;

  // The learner's result does not depend on its thread count, so two cells at once on one thread
  // each (above) end exactly where one cell at a time on two threads does.
  Run("serial.log", "1", "ppo,mappo", "serial");
  for (const char* cell : {"ppo_s1", "ppo_s2", "mappo_s1", "mappo_s2"}) {
    EXPECT_EQ(Slurp(out + "/cells/" + cell + "/latest.ckpt"),
              Slurp(dir_ + "/serial/cells/" + cell + "/latest.ckpt"))
        << cell;
  }
}

}  // namespace
}  // namespace uavmec
