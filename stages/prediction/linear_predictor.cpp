#include "prediction/linear_predictor.hpp"

#include <cmath>

namespace headtrack::prediction {

cv::Rect predicted_window(const cv::Point2d& centre, cv::Size face, cv::Size image) {
  const int x = static_cast<int>(std::lround(centre.x - face.width));
  const int y = static_cast<int>(std::lround(centre.y - face.height));
  const cv::Rect r =
      cv::Rect(x, y, 2 * face.width, 2 * face.height) & cv::Rect(0, 0, image.width, image.height);
  return r.area() > 0 ? r : cv::Rect();
}

}  // namespace headtrack::prediction
