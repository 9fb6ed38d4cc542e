#include "io/atomic_file.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <optional>
#include <random>

#include "io/frame_source.hpp"

namespace headtrack::io {
namespace {

namespace fs = std::filesystem;

std::function<void(const std::string&)>& notice_handler() {
  static std::function<void(const std::string&)> handler;
  return handler;
}

fs::path parent_of(const fs::path& p) {
  return p.has_parent_path() ? p.parent_path() : fs::path(".");
}

// The path made absolute, without "." and ".." and without a trailing separator, so that its parent is
// the folder that really holds it.
fs::path normalized(const fs::path& p) {
  fs::path n = fs::absolute(p).lexically_normal();
  if (n.filename().empty() && n.has_parent_path()) n = n.parent_path();
  return n;
}

std::string random_hex() {
  static std::mt19937_64 rng(std::random_device{}());
  return fmt::format("{:08x}", static_cast<uint32_t>(rng()));
}

// ".NAME.KIND.PID.RANDOM": hidden, beside the target, unique per process and call.
fs::path hidden_sibling(const fs::path& target, const char* kind) {
  return parent_of(target) /
         fmt::format(".{}.{}.{}.{}", target.filename().string(), kind, ::getpid(), random_hex());
}

bool process_alive(long pid) {
  if (pid <= 0) return false;
  if (pid == ::getpid()) return true;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

// A leftover beside a target: what kind of name it has and which process made it. The names of this
// file ("tmp", "partial", "old" + ".PID.RANDOM") and those of earlier headtrack versions (".tmp.PID",
// ".tmp-PID-N").
struct Leftover {
  fs::path path;
  std::string kind;  // "tmp", "partial", "old"
  long pid = 0;
};

std::optional<Leftover> parse_leftover(const fs::path& entry, const std::string& name) {
  const std::string file = entry.filename().string();
  const std::string prefix = "." + name + ".";
  if (file.size() <= prefix.size() || file.compare(0, prefix.size(), prefix) != 0) return std::nullopt;
  const std::string rest = file.substr(prefix.size());
  for (const char* kind : {"tmp", "partial", "old"}) {
    const std::string k = kind;
    if (rest.size() <= k.size() + 1 || rest.compare(0, k.size(), k) != 0) continue;
    const char sep = rest[k.size()];
    if (sep != '.' && sep != '-') continue;
    const std::string tail = rest.substr(k.size() + 1);
    size_t digits = 0;
    while (digits < tail.size() && digits < 10 && std::isdigit(static_cast<unsigned char>(tail[digits])))
      ++digits;
    if (digits == 0) return std::nullopt;
    // What follows the process id: nothing, or ".RANDOM" / "-N".
    if (digits < tail.size() && tail[digits] != '.' && tail[digits] != '-') return std::nullopt;
    return Leftover{entry, k == "tmp" && sep == '-' ? "partial" : k, std::stol(tail.substr(0, digits))};
  }
  return std::nullopt;
}

void remove_leftover(const Leftover& l, const char* why) {
  std::error_code ec;
  fs::remove_all(l.path, ec);
  if (ec) {
    notice(fmt::format("cannot remove {} ({}): {}", l.path.string(), why, ec.message()));
  } else {
    notice(fmt::format("removed {} ({})", l.path.string(), why));
  }
}

[[noreturn]] void fail_errno(const std::string& text) {
  throw InputError(fmt::format("{}: {}", text, std::strerror(errno)));
}

void sync_folder(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

void set_notice_handler(std::function<void(const std::string&)> handler) {
  notice_handler() = std::move(handler);
}

void notice(const std::string& message) {
  if (const auto& h = notice_handler()) {
    h(message);
  } else {
    std::fprintf(stderr, "headtrack: note: %s\n", message.c_str());
  }
}

void recover_interrupted(const fs::path& target_in) {
  try {
    const fs::path target = normalized(target_in);
    const std::string name = target.filename().string();
    if (name.empty()) return;
    std::error_code ec;
    std::vector<Leftover> dead;
    for (const auto& entry : fs::directory_iterator(parent_of(target), ec)) {
      if (auto l = parse_leftover(entry.path(), name); l && !process_alive(l->pid)) dead.push_back(*l);
    }
    if (dead.empty()) return;
    const bool target_exists = fs::exists(fs::symlink_status(target, ec));
    if (!target_exists) {
      // A replace that moved the old folder aside and was killed before the new one went in: the old
      // one is the last whole copy. (Staging folders of such a run may be incomplete: never promoted.)
      std::optional<Leftover> newest;
      fs::file_time_type newest_time{};
      for (const Leftover& l : dead) {
        if (l.kind != "old") continue;
        const auto t = fs::last_write_time(l.path, ec);
        if (!newest || t > newest_time) {
          newest = l;
          newest_time = t;
        }
      }
      if (newest) {
        fs::rename(newest->path, target, ec);
        if (ec) {
          notice(fmt::format("{} is missing and {} holds its last copy, but it cannot be restored: {}",
                             target.string(), newest->path.string(), ec.message()));
          return;
        }
        notice(fmt::format("restored {} from {} (a replace by process {} was interrupted)", target.string(),
                           newest->path.filename().string(), newest->pid));
        std::erase_if(dead, [&](const Leftover& l) { return l.path == newest->path; });
      }
    }
    for (const Leftover& l : dead) {
      const std::string why = l.kind == "old"
                                  ? fmt::format("an old copy left by process {}, which was killed", l.pid)
                                  : fmt::format("left unfinished by process {}, which was killed", l.pid);
      remove_leftover(l, why.c_str());
    }
  } catch (const std::exception& e) {
    notice(fmt::format("cannot check {} for leftovers of killed runs: {}", target_in.string(), e.what()));
  }
}

// ---------------------------------------------------------------------------------------------------
// OutputFile

OutputFile::OutputFile(fs::path path, std::string what) : path_(std::move(path)), what_(std::move(what)) {
  const std::string shown = fmt::format("{} {}", what_, path_.string());
  if (path_.empty()) throw InputError(fmt::format("{}: empty file name", what_));
  std::error_code ec;
  target_ = path_;
  const fs::file_status link = fs::symlink_status(path_, ec);
  if (fs::is_symlink(link)) {
    target_ = fs::canonical(path_, ec);
    if (ec) {
      throw InputError(fmt::format("{}: a symbolic link to a file that does not exist ({}); not writing it",
                                   shown, ec.message()));
    }
  }
  struct stat st {};
  const bool exists = ::stat(target_.c_str(), &st) == 0;
  if (!exists && errno != ENOENT) fail_errno(fmt::format("cannot write {}", shown));
  if (exists && (S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode))) {
    // Written in place: a FIFO is opened without blocking, so a FIFO nobody reads is an error, not a
    // hang; then writes block as usual.
    in_place_ = true;
    const int fd = ::open(target_.c_str(), O_WRONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
    if (fd < 0) {
      if (errno == ENXIO)
        throw InputError(
            fmt::format("cannot write {}: a FIFO that nobody reads (start its reader first)", shown));
      fail_errno(fmt::format("cannot write {}", shown));
    }
    const int flags = ::fcntl(fd, F_GETFL);
    if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
    file_ = ::fdopen(fd, "w");
    if (file_ == nullptr) {
      ::close(fd);
      fail_errno(fmt::format("cannot write {}", shown));
    }
    return;
  }
  if (exists && !S_ISREG(st.st_mode)) {
    const char* kind = S_ISDIR(st.st_mode)    ? "a folder"
                       : S_ISBLK(st.st_mode)  ? "a block device"
                       : S_ISSOCK(st.st_mode) ? "a socket"
                                              : "not a regular file";
    throw InputError(fmt::format("cannot write {}: it is {}; not replacing it", shown, kind));
  }
  const fs::path dir = parent_of(target_);
  if (!fs::is_directory(dir, ec))
    throw InputError(fmt::format("cannot write {}: folder {} does not exist", shown, dir.string()));
  recover_interrupted(target_);
  for (int attempt = 0;; ++attempt) {
    tmp_ = hidden_sibling(target_, "tmp");
    const int fd = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      if (exists) ::fchmod(fd, st.st_mode & 07777);  // the replaced file's permissions
      file_ = ::fdopen(fd, "w");
      if (file_ == nullptr) {
        ::close(fd);
        ::unlink(tmp_.c_str());
        fail_errno(fmt::format("cannot write {}", shown));
      }
      return;
    }
    if (errno != EEXIST || attempt > 100) {
      const std::string why = std::strerror(errno);
      tmp_.clear();
      throw InputError(
          fmt::format("cannot write {}: cannot create a file in {}: {}", shown, dir.string(), why));
    }
  }
}

OutputFile::~OutputFile() {
  if (file_ != nullptr) std::fclose(file_);
  if (!committed_ && !tmp_.empty()) ::unlink(tmp_.c_str());
}

void OutputFile::write(std::string_view text) {
  if (file_ != nullptr && !text.empty()) std::fwrite(text.data(), 1, text.size(), file_);
}

void OutputFile::commit() {
  if (committed_ || file_ == nullptr) throw std::logic_error("OutputFile::commit called twice");
  const std::string shown = fmt::format("{} {}", what_, path_.string());
  bool ok = std::fflush(file_) == 0 && std::ferror(file_) == 0;
  int err = ok ? 0 : errno;
  if (ok && !in_place_ && ::fsync(::fileno(file_)) != 0) {
    ok = false;
    err = errno;
  }
  if (std::fclose(file_) != 0 && ok) {
    ok = false;
    err = errno;
  }
  file_ = nullptr;
  if (!ok) throw InputError(fmt::format("cannot write {}: {}", shown, std::strerror(err != 0 ? err : EIO)));
  if (!in_place_) {
    if (::rename(tmp_.c_str(), target_.c_str()) != 0) {
      err = errno;
      throw InputError(
          fmt::format("cannot move {} into place as {}: {}", tmp_.string(), shown, std::strerror(err)));
    }
    sync_folder(parent_of(target_));
  }
  committed_ = true;
}

void write_file_atomically(const fs::path& path, std::string_view content) {
  OutputFile out(path, "file");
  out.write(content);
  out.commit();
}

void check_distinct_outputs(const std::vector<std::pair<std::string, fs::path>>& outputs) {
  struct Key {
    std::string flag;
    fs::path path;
    bool has_inode = false;
    dev_t dev = 0;
    ino_t ino = 0;
    fs::path canonical;
  };
  std::vector<Key> keys;
  for (const auto& [flag, path] : outputs) {
    if (path.empty()) continue;
    Key k;
    k.flag = flag;
    k.path = path;
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0) {
      if (S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode)) continue;  // written in place: may repeat
      k.has_inode = true;
      k.dev = st.st_dev;
      k.ino = st.st_ino;
    }
    std::error_code ec;
    k.canonical = fs::weakly_canonical(fs::absolute(path), ec);
    for (const Key& o : keys) {
      const bool same = (k.has_inode && o.has_inode) ? (k.dev == o.dev && k.ino == o.ino)
                                                     : (!k.canonical.empty() && k.canonical == o.canonical);
      if (same) {
        throw InputError(fmt::format("{} and {} both name {}: give each output its own file", o.flag, k.flag,
                                     path.string()));
      }
    }
    keys.push_back(std::move(k));
  }
}

// ---------------------------------------------------------------------------------------------------
// StagingFolder

StagingFolder::StagingFolder(fs::path target, bool overwrite,
                             std::function<void(const fs::path&)> replaceable)
    : target_(normalized(target)), overwrite_(overwrite), replaceable_(std::move(replaceable)) {
  std::error_code ec;
  const fs::path dir = parent_of(target_);
  if (!fs::is_directory(dir, ec)) {
    throw InputError(
        fmt::format("cannot write {}: folder {} does not exist", target_.string(), dir.string()));
  }
  recover_interrupted(target_);
  const fs::file_status st = fs::symlink_status(target_, ec);
  if (fs::exists(st)) {
    if (!overwrite_) throw InputError(fmt::format("{} already exists", target_.string()));
    if (fs::is_symlink(st))
      throw InputError(
          fmt::format("cannot write {}: it is a symbolic link; not replacing it", target_.string()));
    if (!fs::is_directory(st))
      throw InputError(fmt::format("cannot write {}: it exists and is not a folder", target_.string()));
    if (replaceable_) replaceable_(target_);
  }
  for (int attempt = 0;; ++attempt) {
    staging_ = hidden_sibling(target_, "partial");
    if (::mkdir(staging_.c_str(), 0777) == 0) return;
    if (errno != EEXIST || attempt > 100) {
      const std::string why = std::strerror(errno);
      staging_.clear();
      throw InputError(fmt::format("cannot write {}: cannot create a folder in {}: {}", target_.string(),
                                   dir.string(), why));
    }
  }
}

StagingFolder::~StagingFolder() {
  if (committed_ || staging_.empty()) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void StagingFolder::commit() {
  if (committed_) throw std::logic_error("StagingFolder::commit called twice");
  std::error_code ec;
  sync_folder(staging_);
  if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_NOREPLACE) == 0) {
    committed_ = true;
    sync_folder(parent_of(target_));
    return;
  }
  const int err = errno;
  if (err == EINVAL || err == ENOSYS) {
    // No renameat2 flags on this file system: fall through to the plain renames below.
  } else if (err != EEXIST && err != ENOTEMPTY) {
    throw InputError(fmt::format("cannot move {} into place as {}: {}", staging_.string(), target_.string(),
                                 std::strerror(err)));
  }
  const bool exists = fs::exists(fs::symlink_status(target_, ec));
  if (!exists) {
    fs::rename(staging_, target_, ec);
    if (ec) throw InputError(fmt::format("cannot write {}: {}", target_.string(), ec.message()));
    committed_ = true;
    return;
  }
  if (!overwrite_) throw InputError(fmt::format("{} already exists", target_.string()));
  if (fs::is_symlink(fs::symlink_status(target_, ec)) || !fs::is_directory(target_, ec))
    throw InputError(fmt::format("cannot write {}: it exists and is not a folder", target_.string()));
  if (replaceable_) replaceable_(target_);
  if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) == 0) {
    // One step: the new folder is in place, the old one under the staging name.
    committed_ = true;
    sync_folder(parent_of(target_));
    fs::remove_all(staging_, ec);
    if (ec) notice(fmt::format("cannot remove the replaced copy {}: {}", staging_.string(), ec.message()));
    return;
  }
  if (errno != EINVAL && errno != ENOSYS) {
    throw InputError(fmt::format("cannot replace {} with {}: {}", target_.string(), staging_.string(),
                                 std::strerror(errno)));
  }
  // No atomic exchange here: the old folder moves aside first (a kill in between leaves it there, and
  // recover_interrupted puts it back), the new one in, and the old one goes.
  const fs::path old = hidden_sibling(target_, "old");
  fs::rename(target_, old, ec);
  if (ec) throw InputError(fmt::format("cannot replace {}: {}", target_.string(), ec.message()));
  fs::rename(staging_, target_, ec);
  if (ec) {
    std::error_code ignored;
    fs::rename(old, target_, ignored);
    throw InputError(fmt::format("cannot write {}: {}", target_.string(), ec.message()));
  }
  committed_ = true;
  fs::remove_all(old, ec);
}

}  // namespace headtrack::io
