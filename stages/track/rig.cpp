#include "track/rig.hpp"

#include "io/frame_source.hpp"
#include "rectify/rectifier.hpp"
#include "shading/shading_calibration.hpp"

namespace headtrack::track {
namespace fs = std::filesystem;

std::optional<fs::path> find_calibration(const std::string& spec,
                                         const std::optional<fs::path>& explicit_calib) {
  if (explicit_calib) return explicit_calib;
  std::string dir = spec;
  if (dir.rfind("recording:", 0) == 0) dir = dir.substr(10);
  if (dir.find(':') != std::string::npos) return std::nullopt;
  const fs::path file = fs::path(dir) / "calib.yml";
  if (fs::is_regular_file(file)) return file;
  return std::nullopt;
}

Rig open_rig(const std::string& spec, cv::Size size, const std::optional<fs::path>& calib_file,
             const std::optional<fs::path>& shading_dir, const kernels::Table& kernels) {
  const auto file = find_calibration(spec, calib_file);
  if (!file) {
    throw io::InputError("no stereo calibration for '" + spec +
                         "': pass --calib calib.yml (headtrack calibrate stereo makes one)");
  }
  Rig rig;
  rig.calibration = calib::load_calibration_spec(file->string(), size);
  if (rig.calibration.image_size != size) {
    throw io::InputError("'" + file->string() + "': calibration of " +
                         std::to_string(rig.calibration.image_size.width) + "x" +
                         std::to_string(rig.calibration.image_size.height) + ", the frames are " +
                         std::to_string(size.width) + "x" + std::to_string(size.height));
  }
  try {
    rig.rectification = calib::rectify(rig.calibration);
  } catch (const io::InputError& e) {
    throw io::InputError("'" + file->string() + "': " + e.what());
  }
  rig.id = {size, rig.rectification.focal_px, rig.rectification.baseline};
  std::optional<shading::ShadingCorrection> shade_l, shade_r;
  if (shading_dir) {
    const shading::ShadingCalibration sc = shading::load_shading(*shading_dir);
    if (sc.size != size) {
      throw io::InputError("'" + shading_dir->string() +
                           "': shading calibration of another image size than the frames");
    }
    shade_l = sc.correction(shading::Camera::kLeft, kernels);
    shade_r = sc.correction(shading::Camera::kRight, kernels);
  }
  const auto& r = rig.rectification;
  std::optional<rectify::Rectifier> rect_l, rect_r;
  if (!is_identity_remap(r.map1x, r.map1y)) rect_l = rectify::Rectifier::left(r);
  if (!is_identity_remap(r.map2x, r.map2y)) rect_r = rectify::Rectifier::right(r);
  rig.left = std::make_unique<CameraFrontEnd>(size, std::move(shade_l), std::move(rect_l));
  rig.right = std::make_unique<CameraFrontEnd>(size, std::move(shade_r), std::move(rect_r));
  return rig;
}

}  // namespace headtrack::track
