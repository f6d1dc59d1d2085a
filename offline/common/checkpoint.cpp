#include "common/checkpoint.hpp"

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "common/input.hpp"

#include <fcntl.h>
#include <unistd.h>

namespace ts::io {

namespace {
void sync_path(const std::string& path, int flags) {
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) throw std::runtime_error(path + ": cannot open to sync");
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) throw std::runtime_error(path + ": fsync failed");
}
}  // namespace

void durable_replace(const std::string& tmp, const std::string& path) {
  sync_path(tmp, O_RDONLY);
  std::filesystem::rename(tmp, path);
  std::string dir = std::filesystem::path(path).parent_path().string();
  sync_path(dir.empty() ? "." : dir, O_RDONLY | O_DIRECTORY);
}

void write_checkpoint(const std::string& dir, const char (&magic)[9], const std::string& fingerprint,
                      const std::function<void(std::ostream&)>& body) {
  const std::string tmp = dir + "/checkpoint.bin.tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f.write(magic, 8);
    const std::uint64_t n = fingerprint.size();
    f.write(reinterpret_cast<const char*>(&n), sizeof n);
    f.write(fingerprint.data(), static_cast<std::streamsize>(n));
    body(f);
    f.flush();
    if (!f) throw std::runtime_error(tmp + ": cannot write the checkpoint");
  }
  durable_replace(tmp, dir + "/checkpoint.bin");
}

bool read_checkpoint(const std::string& dir, const char (&magic)[9], const std::string& fingerprint,
                     const std::function<void(std::istream&)>& body) {
  const std::string path = dir + "/checkpoint.bin";
  std::ifstream f(path, std::ios::binary);
  if (!f) return false;
  char m[8];
  std::uint64_t n = 0;
  f.read(m, sizeof m);
  f.read(reinterpret_cast<char*>(&n), sizeof n);
  if (!f || std::memcmp(m, magic, 8) != 0 || n > 256) throw InputError(path + ": not a checkpoint of this kind of run");
  std::string fp(n, '\0');
  f.read(fp.data(), static_cast<std::streamsize>(n));
  if (fp != fingerprint)
    throw InputError(path + ": written for a different input file, history file or build (fingerprint " + fp +
                     ", this one " + fingerprint + "); use another --out or drop --resume");
  try {
    body(f);
  } catch (const std::runtime_error& e) {
    throw InputError(path + ": " + e.what());
  }
  return true;
}

}  // namespace ts::io
