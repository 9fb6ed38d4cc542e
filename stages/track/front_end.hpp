// The per-camera part of a frame, before the tracker (DESIGN.md, "The graph"): shading correction
// (thesis 4.2.3), rectification (4.3) and the 1.2 pyramid (5.2 (3)). Left and right run it
// independently, so the engine runs the two cameras in parallel.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <optional>

#include "pyramid/pyramid.hpp"
#include "rectify/rectifier.hpp"
#include "shading/shading_correction.hpp"

namespace headtrack::track {

inline constexpr int kLevels = 3;  // the image and two reductions by 1.2

class CameraFrontEnd;

// The part of each level of one camera's images that a frame's tracker will read (issue 19: while the
// tracker is locked, the front end computes only these, and what they are reduced from). An empty
// rectangle: nothing of that level.
struct LevelAreas {
  std::array<cv::Rect, kLevels> level{};
};

// One camera's images of one frame: level 0 (rectified, corrected) and its two reductions.
//
// A window-only frame (CameraFrontEnd::shade_areas ... attach) holds computed pixels only inside
// computed(level); the rest of its buffers is stale. Whatever reads such a frame says first what it
// will read with require(): the missing part is computed then, from the frame's raw image, with the
// same values the full front end gives, so a window the prediction missed costs time, never a
// different pose. A full frame (process, or shade/rectify/reduce) needs no require; it is a no-op.
struct ImagePyramid {
  std::array<cv::Mat, kLevels> level;

  // Makes the pixels r of `level` (clipped to the level) valid. Const: a frame's pixels are a cache
  // of its raw image, filled on demand; call it from one thread at a time.
  void require(int level, const cv::Rect& r) const;
  // Every pixel of every level (recognition reads them all).
  void require_all() const;
  bool partial() const { return lazy_.front_end != nullptr; }
  // The computed part of a level (the whole level on a full frame).
  cv::Rect computed(int level) const;

 private:
  friend class CameraFrontEnd;
  struct Lazy {
    const CameraFrontEnd* front_end = nullptr;  // null: a full frame
    cv::Mat raw;                                // the frame as captured (a header, not a copy)
    cv::Mat* shaded = nullptr;                  // the shading scratch of the frame
    std::array<cv::Rect, kLevels> valid{};
  };
  mutable Lazy lazy_;
};

class CameraFrontEnd {
 public:
  // Rectification is skipped when the maps are the identity (the simulator's ideal rig): a copy
  // with no change costs 0.13 ms a frame for nothing.
  CameraFrontEnd(cv::Size size, std::optional<shading::ShadingCorrection> shading,
                 std::optional<rectify::Rectifier> rectifier);

  cv::Size size() const { return size_; }
  const pyramid::Pyramid& pyramid() const { return pyramid_; }
  bool rectifies() const { return rectifier_.has_value(); }
  bool corrects_shading() const { return shading_.has_value(); }

  // raw: CV_8UC1 of size(). Fills out.level[0..2]; buffers already of the right size are written in
  // place. When neither shading nor rectification applies, level 0 is raw itself (no copy).
  // The same as shade(), then rectify(), then reduce(): the engine calls the three itself to stamp
  // each stage's latency.
  void process(const cv::Mat& raw, ImagePyramid& out);

  // Shading correction into `scratch` (returned), or raw itself without a shading calibration.
  const cv::Mat& shade(const cv::Mat& raw, cv::Mat& scratch) const;
  // Rectification of `in` into out.level[0], or out.level[0] = in (a header) when none applies.
  void rectify(const cv::Mat& in, ImagePyramid& out) const;
  // Levels 1 and 2 from level 0.
  void reduce(ImagePyramid& out) const;

  // The window-only front end (issue 19), in the same three steps as the full one, for the latency
  // stamps: areas_for() says what each step computes (what `areas` are reduced and rectified from),
  // then shade_areas(), rectify_areas(), reduce_areas(), and attach() makes `out` a window-only frame
  // whose require() computes more from raw and scratch, which must stay alive and unchanged until
  // the frame's tracker is done with it. The pixels computed are those of the full front end.
  struct WindowWork {
    std::array<cv::Rect, kLevels> level{};  // the pixels of each level to compute
    cv::Rect raw;                           // the raw (shaded) pixels level 0 is rectified from
  };
  WindowWork areas_for(const LevelAreas& areas) const;
  const cv::Mat& shade_areas(const cv::Mat& raw, cv::Mat& scratch, const WindowWork& work) const;
  void rectify_areas(const cv::Mat& in, ImagePyramid& out, const WindowWork& work) const;
  void reduce_areas(ImagePyramid& out, const WindowWork& work) const;
  void attach(ImagePyramid& out, const cv::Mat& raw, cv::Mat& scratch, const WindowWork& work) const;
  // The three steps and attach() in one call.
  void process_areas(const cv::Mat& raw, cv::Mat& scratch, ImagePyramid& out, const LevelAreas& areas) const;

 private:
  cv::Size size_;
  std::optional<shading::ShadingCorrection> shading_;
  std::optional<rectify::Rectifier> rectifier_;
  pyramid::Pyramid pyramid_;
  cv::Mat scratch_;

  friend struct ImagePyramid;
  void ensure(const ImagePyramid& p, int level, const cv::Rect& r) const;
  cv::Rect full(int level) const { return {cv::Point(0, 0), pyramid_.size(level)}; }
};

// The smallest rectangle holding both (an empty one holds nothing).
cv::Rect unite(const cv::Rect& a, const cv::Rect& b);

// True when the fixed-point maps (CV_16SC2 + CV_16UC1) send every pixel to itself.
bool is_identity_remap(const cv::Mat& map_xy, const cv::Mat& map_frac);

}  // namespace headtrack::track
