#include "io/atomic_file.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>
#include <stdexcept>

namespace headtrack::io {
namespace {

namespace fs = std::filesystem;

fs::path parent_of(const fs::path& p) {
  return p.has_parent_path() ? p.parent_path() : fs::path(".");
}

std::string unique_suffix() {
  static std::mt19937_64 rng(std::random_device{}());
  return fmt::format("{}.{:08x}", ::getpid(), static_cast<uint32_t>(rng()));
}

// ".NAME.KIND.PID.RANDOM": hidden, beside the target, unique per process and call. (Built with fmt, not
// "." + std::string, which GCC 12 warns about wrongly, -Wrestrict.)
std::string hidden_name(const fs::path& target, const char* kind) {
  return fmt::format(".{}.{}.{}", target.filename().string(), kind, unique_suffix());
}

}  // namespace

void write_file_atomically(const fs::path& path, std::string_view content) {
  const fs::path dir = parent_of(path);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw std::runtime_error(
        fmt::format("cannot write {}: folder {} does not exist", path.string(), dir.string()));
  }
  if (fs::is_directory(path, ec))
    throw std::runtime_error(fmt::format("cannot write {}: it is a folder", path.string()));
  const fs::path tmp = dir / hidden_name(path, "tmp");
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out)
      throw std::runtime_error(fmt::format("cannot write {}: {}", path.string(), std::strerror(errno)));
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) {
      const int err = errno;
      out.close();
      fs::remove(tmp, ec);
      throw std::runtime_error(fmt::format("cannot write {}: {}", path.string(), std::strerror(err)));
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw std::runtime_error(fmt::format("cannot replace {}: {}", path.string(), ec.message()));
  }
}

StagingFolder::StagingFolder(fs::path target, bool overwrite)
    : target_(std::move(target)), overwrite_(overwrite) {
  std::error_code ec;
  const fs::path dir = parent_of(target_);
  if (!fs::is_directory(dir, ec)) {
    throw std::runtime_error(
        fmt::format("cannot write {}: folder {} does not exist", target_.string(), dir.string()));
  }
  if (fs::exists(target_, ec) && !overwrite_) {
    throw std::runtime_error(fmt::format("{} already exists", target_.string()));
  }
  if (fs::exists(target_, ec) && !fs::is_directory(target_, ec)) {
    throw std::runtime_error(fmt::format("cannot write {}: it exists and is not a folder", target_.string()));
  }
  staging_ = dir / hidden_name(target_, "partial");
  if (!fs::create_directory(staging_, ec) || ec) {
    throw std::runtime_error(
        fmt::format("cannot create {}: {}", staging_.string(), ec ? ec.message() : "exists"));
  }
}

StagingFolder::~StagingFolder() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void StagingFolder::commit() {
  std::error_code ec;
  fs::path old;
  if (fs::exists(target_, ec)) {
    if (!overwrite_) throw std::runtime_error(fmt::format("{} already exists", target_.string()));
    // Move the old folder aside first: rename cannot replace a non-empty folder, and the old one must
    // stay whole until the new one is in place.
    old = parent_of(target_) / hidden_name(target_, "old");
    fs::rename(target_, old, ec);
    if (ec) throw std::runtime_error(fmt::format("cannot replace {}: {}", target_.string(), ec.message()));
  }
  fs::rename(staging_, target_, ec);
  if (ec) {
    std::error_code ignored;
    if (!old.empty()) fs::rename(old, target_, ignored);
    throw std::runtime_error(fmt::format("cannot write {}: {}", target_.string(), ec.message()));
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace headtrack::io
