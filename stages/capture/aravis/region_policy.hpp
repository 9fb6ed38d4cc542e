// The Aravis backend's region and frame-rate policy as plain logic (no camera, no Aravis; tested in
// tests/capture/test_aravis_unit.cpp like timestamp_pairer): how a wanted region is rounded to a camera's
// increments, whether a new region is a move of the present one (same size, new offsets: written while
// the camera streams) or needs a restart, the rate both cameras run at while a region is held, and the
// book of rates and regions by which each pair counts at the rate it was read with.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "capture/capture_types.hpp"

namespace headtrack::capture {

// The steps a camera takes its region in (GenICam OffsetX/OffsetY and Width/Height increments).
struct RegionIncrements {
  cv::Size offset{1, 1};
  cv::Size size{1, 1};
};

// `wanted` widened to the increments: offsets rounded down, sizes rounded up to cover it, cut at the
// frame's edge.
cv::Rect round_region(const cv::Rect& wanted, const RegionIncrements& inc, cv::Size full);

// Where the camera's `present` region would move to hold `wanted` with the same width and height: the
// offsets rounded down to the increments, the size what round_region would take for `wanted` (whose
// rounding depends on the offsets' phase: up to one offset and one size step wider). nullopt: another
// size is needed (or one of them is empty, or the moved region would leave the frame).
std::optional<cv::Point> move_target(const cv::Rect& present, const cv::Rect& wanted,
                                     const RegionIncrements& inc, cv::Size full);

// The rate both cameras should be set to: `fps` while both read the full frame (`windowed` false);
// while either reads a smaller region, `roi_fps` capped by each camera's upper bound at its region (a
// camera that gave none, e.g. not connected, is left out).
double region_rate(bool windowed, double fps, double roi_fps,
                   const std::array<std::optional<double>, 2>& bounds);

// The rates both cameras were set to and the regions read at each (CaptureStats::rates), so that a pair
// counts at the rate its halves were read with: a pair's rate is that of the newest setting whose
// regions its two halves were read through.
class RateBook {
 public:
  // The start: `fps` asked, `taken` what each camera said, both reading `left` / `right`.
  RateBook(double fps, std::array<double, 2> taken, const cv::Rect& left, const cv::Rect& right);

  // Both cameras were set to `asked` and run at `taken` (a camera that is not connected, `connected`
  // false, keeps the value the entry had). A new rate gets an entry; a change of rate is counted.
  void set_rate(double asked, std::array<double, 2> taken, std::array<bool, 2> connected);
  // From now on the cameras read these regions at the present rate (a change of regions applied).
  void note_regions(const cv::Rect& left, const cv::Rect& right);
  // A pair read through these regions: counted at the rate of the newest setting each half matches
  // (its region, else a setting whose region has its size: a frame filled between a camera's OffsetX
  // and OffsetY writes), or as unknown when the two halves' settings have different rates.
  void count_pair(const cv::Rect& left, const cv::Rect& right);
  // A pair whose rate is known to be the present one (a side-by-side camera: one camera, no regions).
  void count_present();

  double present_rate() const { return rates_[present_].asked; }
  // Into CaptureStats::rates, rate_changes and rate_unknown.
  void fill(CaptureStats& stats) const;

 private:
  struct Setting {
    cv::Rect left, right;
    size_t rate = 0;  // index into rates_
  };
  std::vector<CaptureStats::RateSetting> rates_;
  size_t present_ = 0;
  std::deque<Setting> settings_;  // recent settings, newest last (at most 16)
  int64_t changes_ = 0;
  int64_t unknown_ = 0;
};

}  // namespace headtrack::capture
