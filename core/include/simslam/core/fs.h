// File helpers: atomic writes (temporary name, then rename) so an interrupted
// run never leaves a file that looks complete.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

namespace simslam {

// A temporary path beside `path` that keeps its extension (OpenImageIO picks
// the format from it): "dir/name.png" -> "dir/.name.tmp<pid>.png".
std::string TempPathFor(const std::string& path);
// Renames `temp_path` onto `path` (atomic on POSIX); throws InputError.
void CommitTempFile(const std::string& temp_path, const std::string& path);
// Writes `bytes` to `path` atomically; creates parent directories.
void WriteFileAtomic(const std::string& path, std::string_view bytes);

// The same, for a file written in pieces (one too large to hold in memory):
// pieces go to the temporary name, Commit renames it onto `path`; a writer
// destroyed uncommitted (an exception on the way) removes the temporary file.
// Throws InputError "path: cannot write: ..." or "path: write failed: ..."
// (ENOSPC on a full disk).
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(const std::string& path);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  void Write(std::string_view bytes);
  void Commit();

 private:
  [[noreturn]] void Fail(int error);
  std::string path_, temp_;
  std::FILE* file_ = nullptr;
};
// Whole file as bytes; throws InputError "path: cannot read: reason".
std::string ReadFileBytes(const std::string& path);
// Creates the parent directory of `path` if needed.
void EnsureParentDirectory(const std::string& path);

}  // namespace simslam
