// Peer face detectors, one small interface for everyone who compares against them (the detector-only
// evaluation of thesis 5.3.3, recognition timings): OpenCV's Haar and LBP cascades (Debian package
// opencv-data, /usr/share/opencv4) and the YuNet CNN (ONNX, through OpenCV's dnn module; the model is
// in the shared data folder, detectors/yunet). Each returns face boxes in the pixels of the image it is
// given, best first.
//
// A model file that is missing, unreadable, truncated or of the wrong kind is refused at construction
// with io::InputError naming the file (and, where it comes from a package, the package).
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace headtrack::peers {

struct Detection {
  cv::Rect2d box;    // in the pixels of the image given to detect()
  double score = 0;  // larger is more certain; comparable only within one detector
};

class FaceDetector {
 public:
  virtual ~FaceDetector() = default;
  FaceDetector() = default;
  FaceDetector(const FaceDetector&) = delete;
  FaceDetector& operator=(const FaceDetector&) = delete;

  // The faces of `image` (CV_8UC1 or CV_8UC3 BGR), best first. Not thread-safe: one detector per
  // thread.
  virtual std::vector<Detection> detect(const cv::Mat& image) = 0;
  // "haar", "lbp", "yunet" (with a suffix for non-default options, e.g. "lbp x2").
  virtual std::string name() const = 0;
  // The model file it was built from.
  virtual const std::filesystem::path& model() const = 0;
};

// OpenCV's cascade detectors (cv::CascadeClassifier::detectMultiScale). The stock cascades' defaults of
// OpenCV's own face-detection sample: the image equalized (equalizeHist) first, scale 1.1, 3 neighbours.
struct CascadeOptions {
  double scale_factor = 1.1;
  int min_neighbors = 3;
  cv::Size min_size{0, 0};  // 0: the cascade's own window
  cv::Size max_size{0, 0};  // 0: no limit
  bool equalize = true;
  // The image is enlarged by this factor before detection (boxes are mapped back): the LBP cascade's
  // smallest window is 45 px, so faces under that are found only in an enlarged image.
  double upscale = 1.0;
};

// YuNet (libfacedetection's yunet_n_640_640.onnx): a fixed 640x640 input, so the image is letterboxed
// (scaled to fit, padded right and bottom with black); outputs cls/obj/bbox at strides 8, 16 and 32
// decoded by hand as OpenCV 4.8's FaceDetectorYN does (OpenCV 4.6's cannot run this model): score
// sqrt(cls * obj), centre (col + dx, row + dy) * stride, size exp(dw, dh) * stride, then NMS.
struct YuNetOptions {
  double score_threshold = 0.6;  // FaceDetectorYN's default in OpenCV's samples
  double nms_threshold = 0.3;
  int top_k = 5000;
};

enum class PeerKind { kHaar, kLbp, kYuNet };
const char* to_string(PeerKind kind);
// "haar", "lbp" or "yunet"; std::invalid_argument otherwise.
PeerKind parse_peer_kind(const std::string& name);

// Where each model is by default: Haar haarcascade_frontalface_default.xml and LBP
// lbpcascade_frontalface_improved.xml under /usr/share/opencv4 (opencv-data); YuNet
// detectors/yunet/yunet_n_640_640.onnx under `data_dir` (the shared data folder).
std::filesystem::path default_model(PeerKind kind, const std::filesystem::path& data_dir = {});

std::unique_ptr<FaceDetector> make_cascade(PeerKind kind, const std::filesystem::path& file,
                                           const CascadeOptions& options = {});
std::unique_ptr<FaceDetector> make_yunet(const std::filesystem::path& file, const YuNetOptions& options = {});

// Greedy non-maximum suppression: detections sorted by score, each kept unless it overlaps a kept one
// by more than `iou` (intersection over union). Returns the kept ones, best first.
std::vector<Detection> non_maximum_suppression(std::vector<Detection> detections, double iou);
double intersection_over_union(const cv::Rect2d& a, const cv::Rect2d& b);

}  // namespace headtrack::peers
