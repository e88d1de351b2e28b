// Atomic file writes and whole-file reads (see fs.h).
#include "simslam/core/fs.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "simslam/core/error.h"

namespace simslam {

std::string TempPathFor(const std::string& path) {
  const std::filesystem::path p(path);
  // Built by appending: GCC 12 -O3 warns (-Wrestrict, falsely) on the chained operator+.
  std::string name = ".";
  name += p.stem().string();
  name += ".tmp";
  name += std::to_string(::getpid());
  name += p.extension().string();
  return (p.parent_path() / name).string();
}

void EnsureParentDirectory(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) throw InputError(parent.string() + ": cannot create directory: " + ec.message());
}

void CommitTempFile(const std::string& temp_path, const std::string& path) {
  std::error_code ec;
  std::filesystem::rename(temp_path, path, ec);
  if (ec) {
    const std::string reason = ec.message();
    std::filesystem::remove(temp_path, ec);
    throw InputError(path + ": cannot write: " + reason);
  }
}

void WriteFileAtomic(const std::string& path, std::string_view bytes) {
  EnsureParentDirectory(path);
  const std::string temp = TempPathFor(path);
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path + ": cannot write: " + std::strerror(errno));
    errno = 0;
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      const int error = errno;  // ENOSPC on a full disk
      std::error_code ec;
      std::filesystem::remove(temp, ec);
      throw InputError(path + ": write failed: " + (error != 0 ? std::strerror(error) : "disk full?"));
    }
  }
  CommitTempFile(temp, path);
}

std::string ReadFileBytes(const std::string& path) {
  if (std::filesystem::is_directory(path)) throw InputError(path + ": cannot read: is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InputError(path + ": cannot read: " +
                     (std::filesystem::exists(path) ? std::string(std::strerror(errno)) : "no such file"));
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

}  // namespace simslam
