// Checkpoint files: the protobuf Checkpoint inside an envelope
//   "UAVMECK1" | payload length (u64, little-endian) | CRC-32 of the payload (u32) | payload
// so truncation and corruption are detected before parsing (protobuf alone accepts a file cut at a
// field boundary). Writes are atomic: temp file, fsync, rename, fsync of the directory, so a crash
// mid-write leaves the previous checkpoint intact.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "checkpoint.pb.h"

namespace uavmec::rl {

class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

void WriteCheckpointFile(const std::string& path, const checkpoint::Checkpoint& ckpt);

// Throws CheckpointError naming the path and what is wrong (missing, truncated, corrupted, not a
// checkpoint, invalid config inside).
checkpoint::Checkpoint ReadCheckpointFile(const std::string& path);

// Removes the temp files ("<path>.tmp.<pid>") that writers of `path` killed mid-write left, those
// of a process that is no longer running; returns the names removed. A live writer's is kept.
std::vector<std::string> RemoveStaleCheckpointTemps(const std::string& path);

}  // namespace uavmec::rl
