// YuNet (libfacedetection) through OpenCV's dnn module behind peers::FaceDetector.
#include <fmt/format.h>

#include <array>
#include <cmath>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "io/frame_source.hpp"
#include "peers/face_detector.hpp"

namespace headtrack::peers {
namespace {
namespace fs = std::filesystem;

constexpr int kInput = 640;  // yunet_n_640_640.onnx: a fixed 640x640 input
constexpr std::array<int, 3> kStrides = {8, 16, 32};

// The outputs in the order decode() reads them: cls, obj, bbox for each stride.
std::vector<std::string> output_names() {
  std::vector<std::string> names;
  for (const char* kind : {"cls", "obj", "bbox"}) {
    for (int s : kStrides) names.push_back(fmt::format("{}_{}", kind, s));
  }
  return names;
}

class YuNetDetector final : public FaceDetector {
 public:
  YuNetDetector(fs::path file, const YuNetOptions& o)
      : file_(std::move(file)), o_(o), names_(output_names()) {
    const std::string q = "'" + file_.string() + "'";
    if (!fs::is_regular_file(file_)) {
      throw io::InputError(q +
                           ": missing (the YuNet face detector, yunet_n_640_640.onnx, is in the shared data "
                           "folder under detectors/yunet)");
    }
    try {
      net_ = cv::dnn::readNet(file_.string());
    } catch (const cv::Exception& e) {
      throw io::InputError(fmt::format("{}: not an ONNX model OpenCV's dnn module can read ({})", q, e.err));
    }
    if (net_.empty()) throw io::InputError(q + ": not an ONNX model OpenCV's dnn module can read");
    const std::vector<std::string> have = net_.getUnconnectedOutLayersNames();
    for (const std::string& n : names_) {
      if (std::find(have.begin(), have.end(), n) == have.end())
        throw io::InputError(
            fmt::format("{}: not the YuNet model expected here (it has no output '{}')", q, n));
    }
    // One run on a black input: a model that loads but cannot run (another YuNet version) is refused
    // here, naming the file, rather than on the first frame.
    try {
      letterboxed_ = cv::Mat::zeros(kInput, kInput, CV_8UC3);
      run();
      for (size_t i = 0; i < kStrides.size(); ++i) {
        const size_t cells =
            static_cast<size_t>(kInput / kStrides[i]) * static_cast<size_t>(kInput / kStrides[i]);
        if (outs_[i].total() != cells || outs_[3 + i].total() != cells || outs_[6 + i].total() != 4 * cells)
          throw io::InputError(fmt::format(
              "{}: not the YuNet model expected here (output sizes for a {}x{} input)", q, kInput, kInput));
      }
    } catch (const cv::Exception& e) {
      throw io::InputError(fmt::format("{}: OpenCV's dnn module cannot run this model ({})", q, e.err));
    }
  }

  std::vector<Detection> detect(const cv::Mat& image) override {
    if (image.empty()) return {};
    if (image.type() != CV_8UC1 && image.type() != CV_8UC3)
      throw std::invalid_argument("YuNet: the image must be CV_8UC1 or CV_8UC3");
    // Letterbox: scaled to fit 640x640, padded right and bottom.
    const double s =
        std::min(static_cast<double>(kInput) / image.cols, static_cast<double>(kInput) / image.rows);
    const cv::Size fit(std::min(kInput, static_cast<int>(std::lround(image.cols * s))),
                       std::min(kInput, static_cast<int>(std::lround(image.rows * s))));
    letterboxed_.create(kInput, kInput, CV_8UC3);
    letterboxed_.setTo(cv::Scalar::all(0));
    cv::Mat roi = letterboxed_(cv::Rect(cv::Point(0, 0), fit));
    if (image.channels() == 1) {
      cv::resize(image, resized_, fit, 0, 0, cv::INTER_LINEAR);
      cv::cvtColor(resized_, roi, cv::COLOR_GRAY2BGR);
    } else {
      cv::resize(image, roi, fit, 0, 0, cv::INTER_LINEAR);
    }
    run();
    std::vector<Detection> found;
    for (size_t i = 0; i < kStrides.size(); ++i) {
      const int stride = kStrides[i];
      const int cols = kInput / stride;
      const auto* cls = outs_[i].ptr<float>();
      const auto* obj = outs_[3 + i].ptr<float>();
      const auto* box = outs_[6 + i].ptr<float>();
      const int cells = cols * cols;
      for (int idx = 0; idx < cells; ++idx) {
        const float c = std::clamp(cls[idx], 0.f, 1.f);
        const float o = std::clamp(obj[idx], 0.f, 1.f);
        const double score = std::sqrt(static_cast<double>(c) * static_cast<double>(o));
        if (score < o_.score_threshold) continue;
        const int r = idx / cols, col = idx % cols;
        const float* b = box + static_cast<ptrdiff_t>(idx) * 4;
        const double cx = (col + static_cast<double>(b[0])) * stride,
                     cy = (r + static_cast<double>(b[1])) * stride;
        const double w = std::exp(static_cast<double>(b[2])) * stride,
                     h = std::exp(static_cast<double>(b[3])) * stride;
        found.push_back({cv::Rect2d((cx - w / 2) / s, (cy - h / 2) / s, w / s, h / s), score});
      }
    }
    std::vector<Detection> kept = non_maximum_suppression(std::move(found), o_.nms_threshold);
    if (o_.top_k > 0 && kept.size() > static_cast<size_t>(o_.top_k))
      kept.resize(static_cast<size_t>(o_.top_k));
    return kept;
  }

  std::string name() const override { return "yunet"; }
  const fs::path& model() const override { return file_; }

 private:
  void run() {
    blob_ = cv::dnn::blobFromImage(letterboxed_);  // BGR, 0..255, no mean: what YuNet was trained on
    net_.setInput(blob_);
    net_.forward(outs_, names_);
  }

  fs::path file_;
  YuNetOptions o_;
  std::vector<std::string> names_;
  cv::dnn::Net net_;
  cv::Mat letterboxed_, resized_, blob_;
  std::vector<cv::Mat> outs_;
};

}  // namespace

std::unique_ptr<FaceDetector> make_yunet(const fs::path& file, const YuNetOptions& options) {
  return std::make_unique<YuNetDetector>(file, options);
}

}  // namespace headtrack::peers
