// Atomic file writes and whole-file reads (see fs.h).
#include "simslam/core/fs.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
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
  AtomicFileWriter out(path);
  out.Write(bytes);
  out.Commit();
}

AtomicFileWriter::AtomicFileWriter(const std::string& path) : path_(path), temp_(TempPathFor(path)) {
  EnsureParentDirectory(path);
  file_ = std::fopen(temp_.c_str(), "wb");
  if (file_ == nullptr) throw InputError(path_ + ": cannot write: " + std::strerror(errno));
}

AtomicFileWriter::~AtomicFileWriter() {
  if (file_ == nullptr) return;
  std::fclose(file_);
  std::remove(temp_.c_str());
}

void AtomicFileWriter::Write(std::string_view bytes) {
  errno = 0;
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) Fail(errno);
}

void AtomicFileWriter::Commit() {
  errno = 0;
  const bool flushed = std::fflush(file_) == 0;
  const int error = errno;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!flushed || !closed) {
    std::remove(temp_.c_str());
    Fail(error != 0 ? error : errno);
  }
  CommitTempFile(temp_, path_);
}

void AtomicFileWriter::Fail(int error) {
  // ENOSPC on a full disk; the destructor removes the temporary file.
  throw InputError(path_ + ": write failed: " + (error != 0 ? std::strerror(error) : "disk full?"));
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
