// A checkpoint write never touches the file at the final path: it writes a temp file and renames
// it over. These tests fail if the final path is opened for writing (in place), if the temp file
// survives a failed write, or if a failed write damages the previous checkpoint.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "rl/checkpoint_io.h"
#include "rl/learner_core.h"
#include "rl_test_util.h"

namespace uavmec::rl {
namespace {

using testing::Round;
using testing::SmallConfig;

class CheckpointAtomicity : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "/uavmec_atomic_" + std::to_string(getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    path_ = dir_ + "/latest.ckpt";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  static std::string Slurp(std::ifstream& in) {
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  std::string Bytes() const {
    std::ifstream in(path_, std::ios::binary);
    return Slurp(in);
  }
  int Entries() const {
    int n = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir_)) ++n;
    return n;
  }
  std::string dir_, path_;
};

// A reader that opened the old checkpoint reads it whole after a new one is written, and the
// path names a new file: an in-place write would truncate what that reader sees.
TEST_F(CheckpointAtomicity, AnOpenReaderKeepsTheOldFileWhole) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "ppo"));
  WriteCheckpointFile(path_, core.ToCheckpoint());
  const std::string old_bytes = Bytes();
  struct stat before {};
  ASSERT_EQ(::stat(path_.c_str(), &before), 0);
  std::ifstream reader(path_, std::ios::binary);
  ASSERT_TRUE(reader.good());

  Round(core, 0);
  WriteCheckpointFile(path_, core.ToCheckpoint());
  struct stat after {};
  ASSERT_EQ(::stat(path_.c_str(), &after), 0);
  EXPECT_NE(after.st_ino, before.st_ino);
  EXPECT_EQ(Slurp(reader), old_bytes);
  EXPECT_NE(Bytes(), old_bytes);
  EXPECT_EQ(ReadCheckpointFile(path_).version(), 1);
  EXPECT_EQ(Entries(), 1);  // no temp file left behind
}

// A write that fails part-way (here: the file size limit hit after 4 KiB) throws, leaves the
// previous checkpoint's bytes, and removes its temp file. Run in a child process, whose limit
// cannot leak into the test runner.
TEST_F(CheckpointAtomicity, AWriteThatFailsPartWayLeavesTheOldBytesAndNoTempFile) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "ppo"));
  WriteCheckpointFile(path_, core.ToCheckpoint());
  const std::string old_bytes = Bytes();
  Round(core, 0);
  const checkpoint::Checkpoint next = core.ToCheckpoint();
  ASSERT_GT(next.ByteSizeLong(), 4096u);

  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::signal(SIGXFSZ, SIG_IGN);  // write() then fails with EFBIG instead of killing the process
    const struct rlimit limit = {4096, 4096};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    try {
      WriteCheckpointFile(path_, next);
    } catch (const CheckpointError&) {
      ::_exit(0);
    }
    ::_exit(1);  // the write claimed success
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "the failed write did not throw CheckpointError";
  EXPECT_EQ(Bytes(), old_bytes);
  EXPECT_EQ(ReadCheckpointFile(path_).version(), 0);
  EXPECT_EQ(Entries(), 1) << "a temp file survived the failed write";
}

}  // namespace
}  // namespace uavmec::rl
