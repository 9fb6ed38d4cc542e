// Internal to stages/io: the file-based FrameSource implementations behind open_source().
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "io/frame_source.hpp"

namespace headtrack::io::detail {

// video:LEFT,RIGHT. fps > 0 overrides the videos' frame rate.
std::unique_ptr<FrameSource> open_video_pair(const std::filesystem::path& left,
                                             const std::filesystem::path& right, double fps);
// sbs:FILE
std::unique_ptr<FrameSource> open_side_by_side(const std::filesystem::path& file, double fps);
// images:LEFT,RIGHT (folders or printf patterns)
std::unique_ptr<FrameSource> open_image_pair(const std::string& left, const std::string& right, double fps);

}  // namespace headtrack::io::detail
