#include "rl/checkpoint_io.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "config/config.h"

namespace uavmec::rl {
namespace {

constexpr char kMagic[8] = {'U', 'A', 'V', 'M', 'E', 'C', 'K', '1'};
constexpr std::size_t kHeader = sizeof(kMagic) + 8 + 4;

std::uint32_t Crc32(const std::string& s) {
  return static_cast<std::uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(s.data()), static_cast<uInt>(s.size())));
}

void PutLe(std::string* out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

std::uint64_t GetLe(const std::string& s, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i)
    v |= static_cast<std::uint64_t>(static_cast<unsigned char>(s[at + i])) << (8 * i);
  return v;
}

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw CheckpointError("checkpoint " + path + ": " + what);
}

void WriteAll(int fd, const std::string& data, const std::string& path) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      Fail(path, std::string("write failed: ") + std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

void WriteCheckpointFile(const std::string& path, const checkpoint::Checkpoint& ckpt) {
  std::string payload;
  if (!ckpt.SerializeToString(&payload)) Fail(path, "cannot serialise");
  std::string data(kMagic, sizeof(kMagic));
  PutLe(&data, payload.size(), 8);
  PutLe(&data, Crc32(payload), 4);
  data += payload;

  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) Fail(tmp, std::string("cannot create: ") + std::strerror(errno));
  try {
    WriteAll(fd, data, tmp);
    if (::fsync(fd) != 0) Fail(tmp, std::string("fsync failed: ") + std::strerror(errno));
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  ::close(fd);
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    Fail(path, std::string("rename failed: ") + std::strerror(err));
  }
  // The rename itself is durable only once the directory is synced.
  const std::size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
  const int dfd = ::open(dir.empty() ? "/" : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

checkpoint::Checkpoint ReadCheckpointFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, "cannot open");
  std::ostringstream os;
  os << in.rdbuf();
  const std::string data = os.str();
  if (data.size() < kHeader) {
    Fail(path, "truncated (" + std::to_string(data.size()) + " bytes, header needs " +
                   std::to_string(kHeader) + ")");
  }
  if (std::memcmp(data.data(), kMagic, sizeof(kMagic)) != 0) {
    Fail(path, "not a uavmec checkpoint (bad magic)");
  }
  const std::uint64_t length = GetLe(data, sizeof(kMagic), 8);
  const std::uint32_t crc = static_cast<std::uint32_t>(GetLe(data, sizeof(kMagic) + 8, 4));
  if (data.size() - kHeader < length) {
    Fail(path, "truncated (payload has " + std::to_string(data.size() - kHeader) + " of " +
                   std::to_string(length) + " bytes)");
  }
  if (data.size() - kHeader > length) Fail(path, "trailing bytes after the payload");
  const std::string payload = data.substr(kHeader);
  if (Crc32(payload) != crc) Fail(path, "corrupted (CRC-32 mismatch)");
  checkpoint::Checkpoint ckpt;
  if (!ckpt.ParseFromString(payload)) Fail(path, "corrupted (payload does not parse)");
  if (!ckpt.has_config()) Fail(path, "holds no config");
  try {
    config::RunConfig c = ckpt.config();
    config::MaterializeDefaults(&c);
    config::ValidateConfig(c);
    *ckpt.mutable_config() = c;
  } catch (const config::ConfigError& e) {
    Fail(path, std::string("invalid config inside: ") + e.what());
  }
  return ckpt;
}

std::vector<std::string> RemoveStaleCheckpointTemps(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  const std::string prefix = target.filename().string() + ".tmp.";
  std::vector<std::string> removed;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string pid_text = name.substr(prefix.size());
    char* end = nullptr;
    const long pid = std::strtol(pid_text.c_str(), &end, 10);
    if (pid_text.empty() || *end != '\0' || pid <= 0) continue;  // not one of ours
    // ESRCH: no such process. EPERM means one runs under another user: keep its file.
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    if (fs::remove(entry.path(), ec)) removed.push_back(entry.path().string());
  }
  return removed;
}

}  // namespace uavmec::rl
