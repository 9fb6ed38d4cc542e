// Reading YAML (and OpenCV's XML/JSON) files with cv::FileStorage whether or not they start with the
// "%YAML:1.0" line OpenCV writes: plain YAML, as a person writes it, has none, and FileStorage refuses
// YAML without it. One helper for every loader of user-edited files (tracker config, scenes,
// calibrations); what the fields must hold is each loader's business.
#pragma once

#include <filesystem>
#include <opencv2/core/persistence.hpp>
#include <string>

namespace headtrack::io {

// The text as FileStorage reads it: YAML without a directive gets OpenCV's "%YAML:1.0" line in front;
// XML, JSON and YAML that has one are left as they are.
std::string with_yaml_directive(std::string text);

// Opens `file` for reading. Throws io::InputError naming the file when it is missing, unreadable or
// not YAML, XML or JSON that FileStorage can parse (`what` names the kind of file in the message, e.g.
// "tracker config").
cv::FileStorage open_yaml(const std::filesystem::path& file, const std::string& what);

}  // namespace headtrack::io
