// uavmec_checkpoint_hash CKPT...: prints the weights hash (rl::WeightsHash) of each checkpoint, one
// per line, so that shell tests can compare two runs bit for bit as integration_test.cc does.
#include <cstdio>
#include <exception>

#include "rl/checkpoint_io.h"
#include "rl/checkpoint_state.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: uavmec_checkpoint_hash CKPT...\n");
    return 2;
  }
  for (int i = 1; i < argc; ++i) {
    try {
      const auto hash = uavmec::rl::WeightsHash(uavmec::rl::ReadCheckpointFile(argv[i]));
      std::printf("%llu\n", static_cast<unsigned long long>(hash));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "uavmec_checkpoint_hash: %s: %s\n", argv[i], e.what());
      return 2;
    }
  }
  return 0;
}
