// Hard recognition scenes (issue 13): one stereo pair of a trained user among other people, and that
// user's training, drawn from a seed over the face sets of one split (face_sets.hpp):
//   - the rig: 320x240 or 640x480 (baseline 300 mm, 34 degrees), a Middlebury scene of the split behind;
//   - the user: a test view of one identity; the trained face window 36 to 72 px tall at 320x240, 40 to
//     100 at 640x480 (at most 2.5 times the source's face height), of the identity's aspect times
//     0.75-1.05; shown 1 to 1.44 times the trained size (half the scenes about 1: the three pyramid levels
//     cover the rest), rolled in the image plane by up to +-15 degrees, at a sub-pixel place drawn over the
//     whole view where both cameras see the face whole; the right image at the face's disparity;
//   - 0 to 3 other people of the split (other identities, 0.8-1.4x the user's size, any roll), never over
//     the user's face box in the left image, drawn back to front by depth;
//   - the sensor (sensor.hpp), per scene: noise 0.5-3 DN, vignetting 0-30 %, per-pixel gain spread 0-2 %,
//     dark offset 0-6 DN with 0-1 DN spread, left exposure 0.8-1.15 and the right camera's 0.85-1.15 times
//     it; no shading correction;
//   - the empty rig through the same sensors (another noise draw): the background snapshot;
//   - the training: `training_frames` face vectors per camera, in recording order, of the same user on the
//     same rig near the sweet spot: the identity's training views in turn, a slow sway of +-15 % of the
//     window across and +-10 % up and down, +-3 % in size, in-plane roll swinging +-training_roll_deg,
//     through the same sensors with fresh noise, each window taken at the rounded face centre (an exact
//     training collector).
// Nothing is read at make(): the face sets are loaded before, the backgrounds once per size.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sim/background.hpp"
#include "sim/face_sets.hpp"
#include "sim/scene.hpp"

namespace headtrack::sim {

struct HardSceneOptions {
  double vga_share = 0.4;  // share of scenes at 640x480, the rest at 320x240
  int min_window_h = 36;
  int max_window_h_qvga = 72;
  int max_window_h_vga = 100;
  double max_upscale = 2.5;  // window height / the source's face height
  double max_scale = 1.44;   // the user's size in the test frame over the trained size
  double max_roll_deg = 15;
  double training_roll_deg = 12;
  int max_others = 3;
  int training_frames = 512;
};

// What a caller fixes of a scene (the rest is drawn).
struct HardSceneRequest {
  int identity = -1;      // the user: an index into the face sets' people; -1: drawn from the seed
  int min_others = 0;     // other people in view: drawn in [min_others, max_others]
  int max_others = -1;    // -1: the options' max_others
  double vga_share = -1;  // -1: the options'
  bool training = true;   // false: no training vectors (a run's later frames share its first's)
  // A static or scripted user (the lock trials, trials/lock_grid.hpp): the user's face centre in the rig's
  // frame (mm, the left camera's: x right, y down, z forward) instead of a drawn place; the user's size
  // follows from the depth (the trained size at HardScene::train_depth_mm). The face may lie partly or
  // wholly out of view.
  std::optional<cv::Vec3d> user_mm;
  // >= 0: the view, roll and other people are those of frame `layout` of the run whatever the frame (a
  // static scene: the frames differ in their sensor noise, and in the user's place with user_mm); -1:
  // each frame's own.
  int64_t layout = -1;
  // Other people never on the rows of the user's face box (a user walking across the view is never
  // hidden by them).
  bool others_off_rows = false;
};

struct HardScene {
  uint64_t seed = 0;
  uint64_t frame_index = 0;
  std::string set, identity, background;
  cv::Size image;
  cv::Size window;      // the trained face window w x h (level-0 pixels)
  double scale = 1;     // the user's face in the frame over the trained window
  double roll_deg = 0;  // the user's in-plane roll in the frame
  int others = 0;       // other people in view
  SensorConfig sensor;
  std::array<cv::Mat, 2> frame;      // left, right (CV_8UC1)
  std::array<cv::Mat, 2> empty;      // the empty rig, same sensors
  std::array<cv::Point2d, 2> truth;  // the user's face centre in each image (integer = pixel centre)
  bool user_whole = true;     // the user's face box (rolled: its bounding box) lies whole in both images
  double train_depth_mm = 0;  // the depth at which the user's face is the trained window's size
  cv::Vec3d home_mm;          // where the training recording's user stood (the rig's sweet spot)
  std::array<std::vector<uint8_t>, 2> training;  // per camera: the training vectors, end to end
};

class HardSceneMaker {
 public:
  // `sets` must outlive the maker. Throws io::InputError when it holds no people or backgrounds, or a
  // background cannot be read from `data`.
  HardSceneMaker(const FaceSets& sets, std::filesystem::path data, HardSceneOptions options = {});

  // The scene of `seed`: everything but where the people are (and the sensor noise) depends on the seed
  // alone, so the frames 0, 1, 2, ... of one seed are one run: the same user, rig, sensors and training,
  // with the user and the others elsewhere in each (a run's training is the same whatever the frame).
  // Throws io::InputError on an identity outside the face sets.
  HardScene make(uint64_t seed, uint64_t frame = 0, const HardSceneRequest& request = {});

  // The training vectors' length for a window: the pixels of its inscribed ellipse.
  static size_t vector_length(cv::Size window);

 private:
  const Background& background(const std::string& name, cv::Size size);

  const FaceSets& sets_;
  std::filesystem::path data_;
  HardSceneOptions o_;
  std::map<std::pair<std::string, int>, Background> backgrounds_;
};

}  // namespace headtrack::sim
