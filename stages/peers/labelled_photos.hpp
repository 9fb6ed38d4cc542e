// Hand-labelled face photographs: dlib's imglab XML (the shared data's faces/dlib_pascal, PASCAL VOC
// images): <image file='F'> <box top='T' left='L' width='W' height='H'/> ... </image>.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

namespace headtrack::peers {

struct LabelledPhoto {
  std::filesystem::path file;  // beside the XML
  std::vector<cv::Rect> faces;
};

// The photos of one imglab file. io::InputError naming the file when it cannot be read.
std::vector<LabelledPhoto> read_imglab(const std::filesystem::path& xml);

}  // namespace headtrack::peers
