// A simulated scene: the stereo rig, a background, people on their trajectories, the sensor model.
//
// clang-format off
// Scene file format (YAML read with cv::FileStorage; a missing "%YAML:1.0" first line is added on
// reading). Every key is optional; what is left out keeps the default shown. Lengths are in mm, in rig
// coordinates: the LEFT camera's optical centre is the origin, x to the right (towards the right
// camera), y down, z forward along the optical axes (OpenCV's camera frame). The sweet spot (thesis 3.4)
// is (baseline/2, 0, 1540). Paths: absolute, "$DATA/..." (the shared data folder: --data, or
// HEADTRACK_DATA), or relative to the scene file's folder. Quote values that contain ": ".
//
//   frames: 512             # number of stereo pairs
//   seed: 1                 # every random choice (sensor noise, gain maps, default people) derives from it
//   rig:
//     width: 320            # 320x240 (default) or 640x480, any size works
//     height: 240
//     baseline_mm: 300
//     hfov_deg: 34          # horizontal field of view; f = (width/2) / tan(hfov/2), principal point at
//                           #   the centre
//     fps: 30
//   background:             # one of:
//     type: uniform         #   a flat field:  gray: 60
//     type: plane           #   one image on a fronto-parallel plane:  image: FILE, z_mm: 3000,
//                           #   width_mm: (default: wide enough to fill both views), gain: 1
//     type: stereo          #   a real rectified stereo pair with its disparity, reprojected into the rig:
//                           #   left: FILE, right: FILE, disparity: FILE,
//                           #   disparity_scale: 4 (value / scale = px)
//     type: middlebury      #   the same, by name: name: cones|teddy|tsukuba|venus|aloe|adirondack
//                           #   (files and scale as in $DATA/SOURCES.md). For stereo/middlebury a crop of
//                           #   the source with the rig's aspect ratio (crop: [x, y, w, h], default the
//                           #   largest centred one) is scaled to the rig's image: the source rig is then
//                           #   the simulated rig with the source's disparity scaled by width/crop_w, so
//                           #   the depth there is baseline * f / (disparity * width / crop_w), exactly.
//                           #   People are always drawn in front of the background: keep them nearer than
//                           #   its nearest point (truth.csv's header gives it; cones and teddy: about 4 m).
//   people:                 # a list; person k (1, 2, ...) is label k in the label maps and truth.csv
//     - name: target
//       type: face          # a still face crop ("dummy head") in a soft elliptical mask:
//       image: FILE         #   8-bit image (colour is converted to gray)
//       rect: [x, y, w, h]  #   the face rectangle in the image (default: the whole image);
//                           #   its centre is the person's exact 3D face centre
//       face_width_mm: 140  #   physical width of rect (sets the scale of the whole image)
//       mask_scale: 1.35    #   ellipse semi-axes = mask_scale * (w/2, h/2), centred on rect
//       mask_soft: 0.15     #   soft edge, as a fraction of the ellipse radius
//       gain: 1             #   brightness factor of the layer
//       trajectory: {...}   #   see below
//     - type: orl           # an ORL face: subject: 1..40, view: 1..10, rect default [18, 28, 56, 64]
//     - type: video         # a person cut out of a blue-screen video by chroma key:
//       video: FILE         #   default $DATA/faces/video/franck.mp4
//       start_frame: 0      #   video frame shown at t = 0; then real time (video_rate: 1), held at the end
//       head_width_mm: 155  #   physical width of the head silhouette in the start frame (sets the scale)
//       key_low: 40         #   chroma key on k = B - max(G, R): alpha 1 below key_low, 0 above key_high
//       key_high: 80
//       ref_right: 0.105    #   the face centre: this many head widths right of the silhouette's centre ...
//       ref_below_top: 0.8  #   ... and below the top of the head (fitted to a face detector on franck.mp4)
//   trajectory (per person; position = where the face centre is; default: static at the sweet spot):
//     {type: static, at: [x, y, z]}
//     {type: ruler, axis: x|y|z|xyz, center: [x, y, z], step_mm: 100, range_mm: 400 (x, y) / 200 (z),
//      frames_per_step: N (default: frames / number of steps)}   thesis 5.3 static precision test
//     {type: sweep, from: [x, y, z], to: [x, y, z], period_s: 8}   smooth (cosine) back and forth
//     {type: exit, center: [x, y, z], axis: x|y, amplitude_mm: (default: out of both views), period_s: 8}
//                                                              leaves the view on both sides and comes back
//     {type: csv, file: FILE}    rows "frame,x_mm,y_mm,z_mm" (header optional); linear in between, held
//                                before the first and after the last row
//     {type: training, center: [x, y, z]}   thesis 5.2.1: slow sways near and slightly behind the sweet
//                                spot (default center: sweet spot + 80 mm in z)
//   sensor:                 # applied per camera to the rendered radiance (0..255):
//                           #   out = offset(x,y) + exposure * vignette(x,y) * gain(x,y) * radiance + noise
//     vignetting: 0         # fraction lost in the image corners (cos^4-like falloff)
//     gain_sigma: 0         # per-pixel relative gain spread (fixed pattern)
//     offset: 0             # mean dark offset (DN) ...
//     offset_sigma: 0       # ... and its per-pixel spread (fixed pattern)
//     noise_sigma: 0        # temporal noise per frame (DN, Gaussian)
//     exposure_left: 1      # exposure (gain) of each camera
//     exposure_right: 1
//     shutter_ms: 0         # motion blur: the frame averages the scene over [t - s/2, t + s/2]
//     left: {noise_sigma: 2}   # per camera: any of vignetting, gain_sigma, offset, offset_sigma,
//     right: {vignetting: 0.3} #   noise_sigma, exposure, overriding the common value for that camera
//   shading_target: none    # white|black: every frame is a flat field (white_level, or 0) through the
//   white_level: 200        # sensor model above: the calibration frames of thesis 4.2.3; no people
// clang-format on
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace headtrack::sim {

struct RigConfig {
  cv::Size size{320, 240};
  double baseline_mm = 300;
  double hfov_deg = 34;
  double fps = 30;
};

struct BackgroundConfig {
  enum class Kind { Uniform, Plane, Stereo };
  Kind kind = Kind::Uniform;
  double gray = 60;  // Uniform
  double gain = 1;   // Plane, Stereo: brightness factor
  // Plane
  std::filesystem::path image;
  double z_mm = 3000;
  double width_mm = 0;  // 0: wide enough to fill both views
  // Stereo
  std::filesystem::path left, right, disparity;
  double disparity_scale = 1;  // disparity px = value / scale
  std::optional<cv::Rect> crop;
  std::string describe;  // for meta.yml and logs
};

struct TrajectoryConfig {
  enum class Kind { Static, Ruler, Sweep, Exit, Csv, Training };
  Kind kind = Kind::Static;
  std::optional<cv::Vec3d> center;  // Static (at), Ruler, Exit, Training; default: see scene comment
  char axis = 'x';                  // Ruler: x, y, z or 'a' (x then y then z); Exit: x or y
  double step_mm = 100;
  double range_mm = 0;                   // 0: 400 for x/y, 200 for z
  int frames_per_step = 0;               // 0: frames / steps
  cv::Vec3d from{0, 0, 0}, to{0, 0, 0};  // Sweep
  double period_s = 8;                   // Sweep, Exit
  double amplitude_mm = 0;               // Exit; 0: far enough to leave both views
  std::filesystem::path csv;             // Csv
};

struct PersonConfig {
  enum class Kind { Face, Video };
  Kind kind = Kind::Face;
  std::string name;
  // Face
  std::filesystem::path image;
  std::optional<cv::Rect> rect;
  double face_width_mm = 140;
  double mask_scale = 1.35;
  double mask_soft = 0.15;
  double gain = 1;
  // Video
  std::filesystem::path video;
  int start_frame = 0;
  double video_rate = 1;
  double head_width_mm = 155;
  double key_low = 40, key_high = 80;
  // The face centre from the head silhouette, in head widths (fitted on franck.mp4, see appearance.hpp).
  double ref_right = 0.105, ref_below_top = 0.8;
  TrajectoryConfig trajectory;
};

struct SensorConfig {
  // Common to both cameras unless `per_camera` says otherwise.
  double vignetting = 0;
  double gain_sigma = 0;
  double offset = 0;
  double offset_sigma = 0;
  double noise_sigma = 0;
  std::array<double, 2> exposure{1, 1};  // left, right
  double shutter_ms = 0;
  struct Camera {  // where one camera differs from the common values
    std::optional<double> vignetting, gain_sigma, offset, offset_sigma, noise_sigma;
  };
  std::array<Camera, 2> per_camera;

  // The values camera `cam` (0 left, 1 right) uses.
  struct Effective {
    double vignetting, gain_sigma, offset, offset_sigma, noise_sigma, exposure;
  };
  Effective effective(int cam) const {
    const Camera& c = per_camera[static_cast<size_t>(cam)];
    return {c.vignetting.value_or(vignetting),   c.gain_sigma.value_or(gain_sigma),
            c.offset.value_or(offset),           c.offset_sigma.value_or(offset_sigma),
            c.noise_sigma.value_or(noise_sigma), exposure[static_cast<size_t>(cam)]};
  }
};

enum class ShadingTarget { None, White, Black };

struct Scene {
  RigConfig rig;
  BackgroundConfig background;
  std::vector<PersonConfig> people;
  SensorConfig sensor;
  int frames = 512;
  uint64_t seed = 1;
  ShadingTarget shading_target = ShadingTarget::None;
  double white_level = 200;
};

// The rig's sweet spot (thesis 3.4): centred between the cameras, 1540 mm away.
cv::Vec3d sweet_spot(const RigConfig& rig);

// Reads a scene file (format above). `data_dir` resolves "$DATA/..." paths (may be empty if the file
// uses none). Throws io::InputError naming the file and the key on anything malformed.
Scene load_scene(const std::filesystem::path& file, const std::filesystem::path& data_dir);

// Resolves a path as the scene file does: "$DATA/..." against data_dir, relative against base_dir.
std::filesystem::path resolve_path(const std::string& spelling, const std::filesystem::path& base_dir,
                                   const std::filesystem::path& data_dir);

// The Middlebury pairs of the shared data folder by name (cones, teddy, tsukuba, venus, aloe,
// adirondack). Throws io::InputError on an unknown name.
BackgroundConfig middlebury_background(const std::string& name, const std::filesystem::path& data_dir);

// An ORL face (subject 1..40, view 1..10) as a face person with the default rectangle.
PersonConfig orl_person(int subject, int view, const std::filesystem::path& data_dir);

// The blue-screen video person of the shared data (franck.mp4).
PersonConfig video_person(const std::filesystem::path& data_dir, int start_frame);

// `count` other people for a test recording: distinct ORL subjects, each on a smooth sweep across the
// view at its own depth (1100..far_mm, then +-200 mm along the way), some passing in front of the sweet
// spot; drawn from `seed`. Keep far_mm 200 mm or more in front of the background's nearest point
// (nearest_depth_mm) so that nobody goes behind it.
std::vector<PersonConfig> other_people(int count, uint64_t seed, const RigConfig& rig,
                                       const std::filesystem::path& data_dir, double far_mm = 2500);

// The same draws from face crops given by the caller (any face photographs, e.g. where ORL is not at
// hand): `count` distinct ones of `faces` (each with image and rect set; trajectory and gain are
// drawn). Throws io::InputError when there are fewer faces than `count`.
std::vector<PersonConfig> other_people_from_faces(int count, uint64_t seed, const RigConfig& rig,
                                                  std::vector<PersonConfig> faces, double far_mm = 2500);

// Checks ranges (size, fps, frames, mask parameters, ...); throws io::InputError naming `where`.
void validate(const Scene& scene, const std::string& where);

}  // namespace headtrack::sim
