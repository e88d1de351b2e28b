// File helpers: atomic writes (temporary name, then rename) so an interrupted
// run never leaves a file that looks complete.
#pragma once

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
// Whole file as bytes; throws InputError "path: cannot read: reason".
std::string ReadFileBytes(const std::string& path);
// Creates the parent directory of `path` if needed.
void EnsureParentDirectory(const std::string& path);

}  // namespace simslam
