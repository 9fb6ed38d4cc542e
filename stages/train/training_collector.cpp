#include "train/training_collector.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace headtrack::train {

TrainingCollector::TrainingCollector(cv::Point first_centre, cv::Size face, size_t frames,
                                     const kernels::Table& kernels, int first_search,
                                     const CollectorParams& params)
    : face_(face),
      capacity_(frames),
      scorer_(face.width, face.height, kernels),
      ellipse_(face.width, face.height),
      training_(face.width, face.height, frames),
      window_(scorer_.length()),
      centre_(first_centre),
      first_search_(first_search),
      params_(params) {
  if (face.width < 8 || face.height < 8)
    throw std::invalid_argument("training: the face must be at least 8x8");
  if (frames == 0) throw std::invalid_argument("training: no frames to train from");
  if (params.anchor_frames == 0) throw std::invalid_argument("training: the anchor needs at least one frame");
  steps_.reserve(frames);
}

cv::Point TrainingCollector::clamp_to_image(cv::Point c, cv::Size size) const {
  const cv::Rect valid = scorer_.centres(size);
  if (valid.empty()) {
    throw std::invalid_argument("training: a " + std::to_string(face_.width) + "x" +
                                std::to_string(face_.height) + " face does not fit in a " +
                                std::to_string(size.width) + "x" + std::to_string(size.height) + " frame");
  }
  return {std::clamp(c.x, valid.x, valid.x + valid.width - 1),
          std::clamp(c.y, valid.y, valid.y + valid.height - 1)};
}

int TrainingCollector::smoothed_elliptical_x(int x) {
  recent_x_.push_back(x);
  if (recent_x_.size() > 4) recent_x_.erase(recent_x_.begin());
  std::vector<int> v = recent_x_;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  // Median of up to four: the middle one, or the rounded mean of the middle two.
  return n % 2 == 1 ? v[n / 2] : static_cast<int>(std::lround((v[n / 2 - 1] + v[n / 2]) / 2.0));
}

const TrainingStep& TrainingCollector::add(const cv::Mat& frame) {
  if (full()) throw std::invalid_argument("training: more frames than the training net holds");
  if (frame.type() != CV_8UC1) throw std::invalid_argument("training: frames must be 8-bit grayscale");
  ellipse_.set_frame(frame);
  const int rx = face_.width / 2;
  TrainingStep step;
  if (training_.empty()) {
    // Step 1.3, with the user's centre kept as the reference: the head tracker's refined centre only
    // measures how far its outline sits from that reference (offset_), and every later elliptical
    // estimate is shifted back by it.
    centre_ = clamp_to_image(centre_, frame.size());
    const int sx = face_.width * first_search_ / 10, sy = face_.height * first_search_ / 10;
    const cv::Point refined = clamp_to_image(ellipse_.search(centre_, sx, sy), frame.size());
    offset_ = centre_ - refined;
    recent_x_.assign(1, refined.x);
    step.centre = step.incremental = step.elliptical = centre_;
  } else {
    const cv::Rect valid = scorer_.centres(frame.size());
    auto best_along = [&](cv::Point from, cv::Point dir, int lo, int hi) {
      kernels::Winner best;
      cv::Point best_p = from;
      for (int k = lo; k <= hi; ++k) {
        const cv::Point p = from + k * dir;
        if (!valid.contains(p)) continue;
        const kernels::Winner w = scorer_.score(frame, p, anchor_);
        if (w.sad < best.sad || (w.sad == best.sad && std::abs(k) < std::abs((best_p - from).dot(dir)))) {
          best = w;
          best_p = p;
        }
      }
      return std::pair{best_p, best};
    };
    const auto [px, wx] = best_along(centre_, {1, 0}, -rx, rx);
    const int ry = face_.height / 10;
    const auto [pxy, wxy] = best_along(px, {0, 1}, -ry, ry);
    step.incremental = pxy;
    step.confidence = training_.confidence(wxy.sad);
    const cv::Point e =
        clamp_to_image(ellipse_.search({centre_.x - offset_.x, pxy.y - offset_.y}, rx, 0), frame.size());
    step.elliptical = {smoothed_elliptical_x(e.x) + offset_.x, pxy.y};
    // The head tracker overrides the net only when the net has lost the face (its match is poor): on a
    // textured background its outline locks onto background edges while the net's match is still good.
    step.corrected = step.confidence > params_.correction_confidence &&
                     std::abs(step.incremental.x - step.elliptical.x) > face_.width / 10;
    step.centre = clamp_to_image(step.corrected ? step.elliptical : step.incremental, frame.size());
    centre_ = step.centre;
  }
  scorer_.gather(frame, centre_, window_.data());
  training_.push_back(window_.data());
  if (anchor_.count() < params_.anchor_frames) anchor_.push_back(window_.data());
  steps_.push_back(step);
  return steps_.back();
}

}  // namespace headtrack::train
