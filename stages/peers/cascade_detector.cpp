// OpenCV's Haar and LBP cascades behind peers::FaceDetector.
#include <fmt/format.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "io/frame_source.hpp"
#include "peers/face_detector.hpp"

namespace headtrack::peers {
namespace {
namespace fs = std::filesystem;

class CascadeDetector final : public FaceDetector {
 public:
  CascadeDetector(PeerKind kind, fs::path file, const CascadeOptions& o)
      : kind_(kind), file_(std::move(file)), o_(o) {
    const std::string what = kind == PeerKind::kLbp ? "LBP face cascade" : "Haar face cascade";
    const std::string q = "'" + file_.string() + "'";
    if (!(o.scale_factor > 1.0)) throw std::invalid_argument("cascade: the scale factor must be above 1");
    if (!(o.upscale >= 1.0)) throw std::invalid_argument("cascade: the upscale factor must be at least 1");
    if (!fs::is_regular_file(file_)) {
      throw io::InputError(
          fmt::format("{}: missing (the {}; the Debian package opencv-data installs the stock "
                      "ones in /usr/share/opencv4)",
                      q, what));
    }
    bool loaded = false;
    try {
      loaded = cascade_.load(file_.string());
    } catch (const cv::Exception& e) {
      throw io::InputError(fmt::format("{}: not a {} OpenCV can load ({})", q, what, e.err));
    }
    if (!loaded || cascade_.empty())
      throw io::InputError(
          fmt::format("{}: not a {} OpenCV can load (truncated, or not a cascade XML)", q, what));
  }

  std::vector<Detection> detect(const cv::Mat& image) override {
    if (image.empty()) return {};
    if (image.channels() == 3) {
      cv::cvtColor(image, gray_, cv::COLOR_BGR2GRAY);
    } else if (image.type() == CV_8UC1) {
      image.copyTo(gray_);
    } else {
      throw std::invalid_argument("cascade detector: the image must be CV_8UC1 or CV_8UC3");
    }
    if (o_.upscale > 1.0) cv::resize(gray_, gray_, cv::Size(), o_.upscale, o_.upscale, cv::INTER_LINEAR);
    if (o_.equalize) cv::equalizeHist(gray_, gray_);
    std::vector<cv::Rect> boxes;
    std::vector<int> neighbours;
    cascade_.detectMultiScale(gray_, boxes, neighbours, o_.scale_factor, o_.min_neighbors, 0,
                              scaled(o_.min_size), scaled(o_.max_size));
    std::vector<Detection> out;
    out.reserve(boxes.size());
    for (size_t i = 0; i < boxes.size(); ++i) {
      const cv::Rect& b = boxes[i];
      const double s = 1.0 / o_.upscale;
      out.push_back({cv::Rect2d(b.x * s, b.y * s, b.width * s, b.height * s),
                     i < neighbours.size() ? static_cast<double>(neighbours[i]) : 0.0});
    }
    // Best first: more neighbours, then larger.
    std::stable_sort(out.begin(), out.end(), [](const Detection& a, const Detection& b) {
      return a.score != b.score ? a.score > b.score : a.box.area() > b.box.area();
    });
    return out;
  }

  std::string name() const override {
    std::string n = to_string(kind_);
    if (o_.upscale > 1.0) n += fmt::format(" x{:g}", o_.upscale);
    return n;
  }
  const fs::path& model() const override { return file_; }

 private:
  cv::Size scaled(cv::Size s) const {
    return {static_cast<int>(s.width * o_.upscale), static_cast<int>(s.height * o_.upscale)};
  }

  PeerKind kind_;
  fs::path file_;
  CascadeOptions o_;
  cv::CascadeClassifier cascade_;
  cv::Mat gray_;
};

}  // namespace

std::unique_ptr<FaceDetector> make_cascade(PeerKind kind, const fs::path& file,
                                           const CascadeOptions& options) {
  if (kind == PeerKind::kYuNet) throw std::invalid_argument("make_cascade: YuNet is not a cascade");
  return std::make_unique<CascadeDetector>(kind, file, options);
}

}  // namespace headtrack::peers
