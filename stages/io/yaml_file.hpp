// Strict reading of the YAML files headtrack reads (meta.yml, calib.yml, profile.yml, background.yml,
// shading.yml, tracker configs, scene files) through OpenCV's FileStorage: the file is a regular file of
// at most kMaxYamlBytes, read into memory first; a key given twice in one map (at any depth) is refused;
// numbers are read strictly: an integer field takes an integer (2.5 is not 2), a real field a finite
// number, a flag 0, 1, true or false, a text field text (a number where text belongs is refused, and
// text where a number belongs is never read as INT_MAX). Matrices are checked (rows, columns, element
// count) before anything is allocated for them. Every refusal is an InputError "FILE: KEY ...".
#pragma once

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>

namespace headtrack::io {

class YamlFile {
 public:
  // `what` names the kind of file in messages ("calibration file").
  YamlFile(const std::filesystem::path& file, const std::string& what);
  // YAML text already in memory (at most kMaxYamlBytes); `name` is used in messages.
  static YamlFile from_text(const std::string& text, const std::string& name);

  const std::string& name() const { return name_; }
  // The top-level map.
  const cv::FileNode& root() const { return root_; }

  // A field of `map`. `where` is the map's path for messages ("banks"); empty at the top.
  bool has(const cv::FileNode& map, std::string_view key) const;
  cv::FileNode required(const cv::FileNode& map, std::string_view key, std::string_view where = {}) const;
  int64_t integer(const cv::FileNode& map, std::string_view key, int64_t lo, int64_t hi,
                  std::string_view where = {}) const;
  double real(const cv::FileNode& map, std::string_view key, double lo, double hi,
              std::string_view where = {}) const;
  bool flag(const cv::FileNode& map, std::string_view key, std::string_view where = {}) const;
  std::string text(const cv::FileNode& map, std::string_view key, std::string_view where = {}) const;
  // A matrix (!!opencv-matrix) of at most max_rows x max_cols with one channel, as CV_64F.
  cv::Mat matrix(const cv::FileNode& map, std::string_view key, int max_rows, int max_cols,
                 std::string_view where = {}) const;
  // A frame size written by FileStorage ([width, height]), within the frame limits (io/limits.hpp).
  cv::Size frame_size(const cv::FileNode& map, std::string_view key) const;
  // A point written by FileStorage (a sequence of two integers).
  cv::Point point(const cv::FileNode& map, std::string_view key, int lo, int hi,
                  std::string_view where = {}) const;

  // The node's own value, for items of a sequence (`label` names it in messages: "views[3]").
  int64_t integer_value(const cv::FileNode& n, const std::string& label, int64_t lo, int64_t hi) const;
  double real_value(const cv::FileNode& n, const std::string& label, double lo, double hi) const;
  std::string text_value(const cv::FileNode& n, const std::string& label) const;

  // Refuses a key of `map` that is not in `keys` ("unknown field 'X'").
  void only(const cv::FileNode& map, std::initializer_list<std::string_view> keys,
            std::string_view where = {}) const;

  // An InputError "FILE: MESSAGE".
  [[noreturn]] void fail(const std::string& message) const;

 private:
  YamlFile(const std::string& text, std::string name);
  std::string label(std::string_view where, std::string_view key) const;

  std::string name_;
  cv::FileStorage storage_;
  cv::FileNode root_;
};

}  // namespace headtrack::io
