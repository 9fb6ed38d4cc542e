// Reading text inputs within limits (io/limits.hpp): a file must be a regular file (a folder, a device
// such as /dev/zero, a FIFO or a socket is refused before anything is read), no larger than a limit, and
// no line longer than one; every refusal is an InputError naming the file (and the line).
#pragma once

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <istream>
#include <memory>
#include <string>
#include <vector>

#include "io/limits.hpp"

namespace headtrack::io {

// Throws InputError "FILE: ..." unless `file` (symbolic links followed) is a readable regular file of at
// most `max_bytes`. `what` names the kind of file for the message ("calibration file", "poses file").
void check_input_file(const std::filesystem::path& file, std::size_t max_bytes, const std::string& what);

// The whole file, after check_input_file. InputError on a read failure.
std::string read_input_text(const std::filesystem::path& file, std::size_t max_bytes,
                            const std::string& what);
void read_input_bytes(const std::filesystem::path& file, std::size_t max_bytes, const std::string& what,
                      std::vector<unsigned char>& bytes);

// Lines of a text input, each without its '\n' (and a '\r' before it). A line longer than max_line
// bytes, or more than max_bytes in all, is an InputError "NAME line N: ...".
class TextLines {
 public:
  // A file, checked by check_input_file first.
  TextLines(const std::filesystem::path& file, const std::string& what, std::size_t max_bytes = kMaxCsvBytes,
            std::size_t max_line = kMaxLineBytes);
  // A stream someone else opened (tests, in-memory text); `name` is used in messages.
  TextLines(std::istream& in, std::string name, std::size_t max_bytes = kMaxCsvBytes,
            std::size_t max_line = kMaxLineBytes);

  // The next line; false at the end.
  bool next(std::string& line);
  // The number of the line next() returned last (1 for the first).
  int line_number() const { return line_; }
  const std::string& name() const { return name_; }
  // "NAME line N"
  std::string where() const;

 private:
  std::unique_ptr<std::ifstream> file_;
  std::istream* in_;
  std::string name_;
  std::size_t max_bytes_, max_line_;
  std::size_t total_ = 0;
  int line_ = 0;
  std::vector<char> buffer_;
};

}  // namespace headtrack::io
