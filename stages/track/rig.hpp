// Everything a run needs to know about the cameras: the stereo calibration (from --calib or the
// recording's calib.yml), its rectification, the optional shading calibration, and one front end per
// camera. Shared by training, the background snapshot, tracking, the engine and the demo.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "calib/stereo_calibration.hpp"
#include "headtrack/kernels/kernels.hpp"
#include "track/front_end.hpp"
#include "track/profile.hpp"

namespace headtrack::track {

struct Rig {
  calib::StereoCalibration calibration;
  calib::Rectification rectification;
  RigId id;
  std::unique_ptr<CameraFrontEnd> left, right;
};

// The calibration file of a source: `explicit_calib` when given (headtrack's calib.yml, or OpenCV's
// pair "intrinsics.yml,extrinsics.yml", whose missing image size is the frames'), else calib.yml inside
// a recording folder (DIR or recording:DIR). Empty when there is neither.
std::optional<std::filesystem::path> find_calibration(
    const std::string& source_spec, const std::optional<std::filesystem::path>& explicit_calib);

// Builds the rig for frames of `size`. Throws io::InputError naming the file when there is no
// calibration ("pass --calib"), when it is corrupt, or when it or the shading calibration is of another
// image size than the frames.
Rig open_rig(const std::string& source_spec, cv::Size size,
             const std::optional<std::filesystem::path>& calib_file,
             const std::optional<std::filesystem::path>& shading_dir,
             const kernels::Table& kernels = kernels::active());

}  // namespace headtrack::track
