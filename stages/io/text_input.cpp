#include "io/text_input.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "io/frame_source.hpp"

namespace headtrack::io {

namespace fs = std::filesystem;

namespace {

std::string kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

std::string size_text(std::size_t bytes) {
  if (bytes >= (1u << 20) && bytes % (1u << 20) == 0) return fmt::format("{} MiB", bytes >> 20);
  if (bytes >= (1u << 10) && bytes % (1u << 10) == 0) return fmt::format("{} KiB", bytes >> 10);
  return fmt::format("{} bytes", bytes);
}

}  // namespace

void check_input_file(const fs::path& file, std::size_t max_bytes, const std::string& what) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) {
    const int err = errno;
    if (err == ENOENT) throw InputError(fmt::format("{}: no such file (the {})", file.string(), what));
    throw InputError(fmt::format("{}: cannot read the {}: {}", file.string(), what, std::strerror(err)));
  }
  if (!S_ISREG(st.st_mode)) {
    throw InputError(fmt::format("{}: is {}, not a {} (only regular files are read)", file.string(),
                                 kind_of(st.st_mode), what));
  }
  if (static_cast<uint64_t>(st.st_size) > max_bytes) {
    throw InputError(fmt::format("{}: {} bytes, more than a {} may have ({})", file.string(), st.st_size,
                                 what, size_text(max_bytes)));
  }
  if (::access(file.c_str(), R_OK) != 0) {
    throw InputError(fmt::format("{}: cannot read the {}: {}", file.string(), what, std::strerror(errno)));
  }
}

void read_input_bytes(const fs::path& file, std::size_t max_bytes, const std::string& what,
                      std::vector<unsigned char>& bytes) {
  check_input_file(file, max_bytes, what);
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(fmt::format("{}: cannot open: {}", file.string(), std::strerror(errno)));
  struct stat st {};
  // The file is checked again through the descriptor: it may have been replaced in between.
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || static_cast<uint64_t>(st.st_size) > max_bytes) {
    ::close(fd);
    throw InputError(fmt::format("{}: changed while it was opened", file.string()));
  }
  bytes.resize(static_cast<std::size_t>(st.st_size));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::read(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : 0;
      ::close(fd);
      throw InputError(fmt::format("{}: cannot read: {}", file.string(),
                                   err != 0 ? std::strerror(err) : "shorter than its size (changed?)"));
    }
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
}

std::string read_input_text(const fs::path& file, std::size_t max_bytes, const std::string& what) {
  std::vector<unsigned char> bytes;
  read_input_bytes(file, max_bytes, what, bytes);
  return {bytes.begin(), bytes.end()};
}

TextLines::TextLines(const fs::path& file, const std::string& what, std::size_t max_bytes,
                     std::size_t max_line)
    : in_(nullptr), name_(file.string()), max_bytes_(max_bytes), max_line_(max_line) {
  check_input_file(file, max_bytes, what);
  file_ = std::make_unique<std::ifstream>(file, std::ios::binary);
  if (!*file_) throw InputError(fmt::format("{}: cannot open: {}", file.string(), std::strerror(errno)));
  in_ = file_.get();
}

TextLines::TextLines(std::istream& in, std::string name, std::size_t max_bytes, std::size_t max_line)
    : in_(&in), name_(std::move(name)), max_bytes_(max_bytes), max_line_(max_line) {}

std::string TextLines::where() const {
  return fmt::format("{} line {}", name_, line_);
}

bool TextLines::next(std::string& line) {
  line.clear();
  if (!*in_) return false;
  // istream::getline stores at most size - 1 characters and sets failbit on a longer line.
  buffer_.resize(max_line_ + 2);
  in_->getline(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  const auto got = static_cast<std::size_t>(in_->gcount());
  if (got == 0 && in_->eof()) return false;
  ++line_;
  const bool delimited = !in_->eof() && !in_->fail();
  std::size_t length = delimited ? got - 1 : got;  // gcount counts the '\n' it extracted
  if (in_->fail() && !in_->eof()) {
    throw InputError(
        fmt::format("{}: longer than {} bytes (not a text file of this kind?)", where(), max_line_));
  }
  total_ += got;
  if (total_ > max_bytes_) {
    throw InputError(fmt::format("{}: the file is longer than {}", where(), size_text(max_bytes_)));
  }
  if (length > max_line_) {
    throw InputError(
        fmt::format("{}: longer than {} bytes (not a text file of this kind?)", where(), max_line_));
  }
  if (length > 0 && buffer_[length - 1] == '\r') --length;
  line.assign(buffer_.data(), length);
  if (line.find('\0') != std::string::npos) {
    throw InputError(fmt::format("{}: holds a NUL byte (a binary file, not text)", where()));
  }
  return true;
}

}  // namespace headtrack::io
