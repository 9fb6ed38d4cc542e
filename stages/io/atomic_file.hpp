// Writing output so that a reader never sees half of it and nothing is lost, shared by every writer of
// stages, engine and apps.
//
// Files (OutputFile): a regular file (or a new name) is written under a unique temporary name beside it
// (".NAME.tmp.PID.RANDOM", created exclusively) and renamed over it on commit(), so it is replaced whole
// or not at all; an existing file's permissions are kept. A symbolic link is followed: the file it names
// is what is written (the link stays). A FIFO or a character device (/dev/null, a terminal) is what a
// user means to write into: it is opened and written in place, never replaced. A folder, a block device
// or a socket is refused.
//
// Folders (StagingFolder): written under ".NAME.partial.PID.RANDOM" beside the target; commit() puts it
// in place in one atomic step: a rename where there is no target, renameat2(RENAME_EXCHANGE) where there
// is (the old folder then sits under the staging name and is removed). On a file system without
// RENAME_EXCHANGE the old folder is first moved to ".NAME.old.PID.RANDOM".
//
// Recovery: a run that was killed leaves those names behind. Before a target is written (and before a
// profile, background or shading calibration is read), recover_interrupted(target) removes what a dead
// process left beside it and, where a replace was interrupted between its two renames (no target, an
// ".old" copy beside it), restores the old copy; each thing done is said through notice().
#pragma once

#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace headtrack::io {

// Where notes about recovered or removed leftovers go; by default stderr, "headtrack: note: ...".
void set_notice_handler(std::function<void(const std::string&)> handler);
void notice(const std::string& message);

// Cleans and restores what killed runs left beside `target` (see above). Never throws.
void recover_interrupted(const std::filesystem::path& target);

class OutputFile {
 public:
  // `what` names the output in messages ("--poses", "latency log"). Throws InputError on a refused
  // path, a missing folder, or a temporary file that cannot be created.
  OutputFile(std::filesystem::path path, std::string what);
  ~OutputFile();  // without commit(): the temporary file is removed, the target left as it was
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  std::FILE* stream() { return file_; }
  void write(std::string_view text);
  // Flushes, syncs and renames into place (in place: flushes). Throws InputError (disk full, ...).
  void commit();
  bool in_place() const { return in_place_; }
  const std::filesystem::path& path() const { return path_; }
  // The file written until commit(): the temporary, or the target itself when written in place.
  const std::filesystem::path& writing() const { return tmp_.empty() ? target_ : tmp_; }

 private:
  std::filesystem::path path_;    // as given
  std::filesystem::path target_;  // symbolic links followed
  std::filesystem::path tmp_;     // empty when written in place
  std::string what_;
  std::FILE* file_ = nullptr;
  bool in_place_ = false;
  bool committed_ = false;
};

// Writes `content` to `path` through OutputFile. Throws InputError naming the file on failure.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

// Refuses two outputs of one command that are one file (e.g. --poses X --latency-log X): InputError
// "--poses and --latency-log both name X". Outputs written in place (/dev/null, a FIFO) may repeat.
void check_distinct_outputs(const std::vector<std::pair<std::string, std::filesystem::path>>& outputs);

// A folder being written under a temporary name beside `target`; commit() puts it in place (replacing
// an existing `target` only if `overwrite`), the destructor removes it if not committed. `replaceable`,
// when given, is called on an existing target before it is replaced and throws to refuse it.
class StagingFolder {
 public:
  StagingFolder(std::filesystem::path target, bool overwrite,
                std::function<void(const std::filesystem::path&)> replaceable = {});
  ~StagingFolder();
  StagingFolder(const StagingFolder&) = delete;
  StagingFolder& operator=(const StagingFolder&) = delete;

  const std::filesystem::path& path() const { return staging_; }
  const std::filesystem::path& target() const { return target_; }
  void commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path staging_;
  bool overwrite_;
  std::function<void(const std::filesystem::path&)> replaceable_;
  bool committed_ = false;
};

}  // namespace headtrack::io
