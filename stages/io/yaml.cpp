#include "io/yaml.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "io/frame_source.hpp"

namespace headtrack::io {

std::string with_yaml_directive(std::string text) {
  std::size_t i = text.rfind("\xEF\xBB\xBF", 0) == 0 ? 3 : 0;  // a UTF-8 byte-order mark
  while (i < text.size() && (text[i] == ' ' || text[i] == '\t' || text[i] == '\r' || text[i] == '\n')) ++i;
  const std::string_view rest(text.data() + i, text.size() - i);
  if (rest.starts_with("%YAML") || rest.starts_with("<") || rest.starts_with("{")) return text;
  return "%YAML:1.0\n" + text.substr(i);
}

cv::FileStorage open_yaml(const std::filesystem::path& file, const std::string& what) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec))
    throw InputError(fmt::format("{}: no such {} file", file.string(), what));
  if (std::filesystem::is_directory(file, ec))
    throw InputError(fmt::format("{}: is a folder, not a {} file", file.string(), what));
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot read: {}", file.string(), std::strerror(errno)));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = with_yaml_directive(ss.str());
  cv::FileStorage store;
  try {
    store.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_AUTO);
  } catch (const cv::Exception& e) {
    throw InputError(fmt::format("{}: not a readable {} file (YAML): {}", file.string(), what, e.err));
  }
  if (!store.isOpened())
    throw InputError(fmt::format("{}: not a readable {} file (YAML)", file.string(), what));
  return store;
}

}  // namespace headtrack::io
