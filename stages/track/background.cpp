#include "track/background.hpp"

#include <ctime>
#include <opencv2/imgproc.hpp>

namespace headtrack::track {

Background take_background(io::FrameSource& source, Rig& rig, int frames,
                           const std::function<void(int done, int total)>& progress) {
  cv::Mat raw_l, raw_r, sum_l, sum_r;
  io::FrameInfo info;
  ImagePyramid l, r;
  int n = 0;
  for (; n < frames && source.read(raw_l, raw_r, info); ++n) {
    rig.left->process(raw_l, l);
    rig.right->process(raw_r, r);
    if (n == 0) {
      sum_l = cv::Mat::zeros(l.level[0].size(), CV_32F);
      sum_r = cv::Mat::zeros(r.level[0].size(), CV_32F);
    }
    cv::accumulate(l.level[0], sum_l);
    cv::accumulate(r.level[0], sum_r);
    if (progress) progress(n + 1, frames);
  }
  if (n == 0) throw io::InputError(source.describe() + ": no frames for the background snapshot");
  Background bg;
  sum_l.convertTo(bg.left, CV_8U, 1.0 / n);
  sum_r.convertTo(bg.right, CV_8U, 1.0 / n);
  bg.frames = n;
  bg.taken_from = source.describe();
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  bg.taken_at = buf;
  return bg;
}

}  // namespace headtrack::track
