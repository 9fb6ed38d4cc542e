// Prediction (thesis 5.2 (10)): next = current + (current - previous), a constant-velocity step from
// the last two positions; with only one position the prediction is that position. The search area of
// the next frame is fixed at 2w x 2h around the prediction (predicted_window()).
#pragma once

#include <opencv2/core.hpp>

namespace headtrack::prediction {

// T: anything with + and - (cv::Point2d for the face centre, double for the disparity).
template <typename T>
class LinearPredictor {
 public:
  // Records the position found in this frame.
  void update(const T& current) {
    previous_ = current_;
    current_ = current;
    count_ = count_ < 2 ? count_ + 1 : 2;
  }
  // Where to look in the next frame; requires has_value().
  T next() const { return count_ >= 2 ? current_ + (current_ - previous_) : current_; }
  bool has_value() const { return count_ > 0; }
  // Forgets both positions (back to recognition).
  void reset() { count_ = 0; }

 private:
  T current_{};
  T previous_{};
  int count_ = 0;
};

// The 2w x 2h search window centred on the predicted face centre (sub-pixel; the rectangle is
// rounded to the nearest pixel), clipped to the image. Empty when nothing of it is in the image.
cv::Rect predicted_window(const cv::Point2d& centre, cv::Size face, cv::Size image);

}  // namespace headtrack::prediction
