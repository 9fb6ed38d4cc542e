// Writing output so that a reader never sees half of it: a temporary name beside the target, then a
// rename (atomic within one file system). Shared by every writer of stages and apps.
#pragma once

#include <filesystem>
#include <string_view>

namespace headtrack::io {

// Writes `content` to `path` through a temporary file in the same folder; an existing file is replaced
// whole or left as it was. Throws std::runtime_error naming the file on failure (nothing is left behind).
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

// A folder being written under a temporary name beside `target`; commit() renames it into place
// (replacing an existing `target` only if `overwrite`), the destructor removes it if not committed.
class StagingFolder {
 public:
  StagingFolder(std::filesystem::path target, bool overwrite);
  ~StagingFolder();
  StagingFolder(const StagingFolder&) = delete;
  StagingFolder& operator=(const StagingFolder&) = delete;

  const std::filesystem::path& path() const { return staging_; }
  void commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path staging_;
  bool overwrite_;
  bool committed_ = false;
};

}  // namespace headtrack::io
