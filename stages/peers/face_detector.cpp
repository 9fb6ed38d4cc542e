#include "peers/face_detector.hpp"

#include <algorithm>
#include <stdexcept>

namespace headtrack::peers {
namespace fs = std::filesystem;

const char* to_string(PeerKind kind) {
  switch (kind) {
    case PeerKind::kHaar:
      return "haar";
    case PeerKind::kLbp:
      return "lbp";
    case PeerKind::kYuNet:
      return "yunet";
  }
  return "?";
}

PeerKind parse_peer_kind(const std::string& name) {
  for (PeerKind k : {PeerKind::kHaar, PeerKind::kLbp, PeerKind::kYuNet}) {
    if (name == to_string(k)) return k;
  }
  throw std::invalid_argument("'" + name + "' is not a peer detector (haar, lbp or yunet)");
}

fs::path default_model(PeerKind kind, const fs::path& data_dir) {
  switch (kind) {
    case PeerKind::kHaar:
      return "/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml";
    case PeerKind::kLbp:
      return "/usr/share/opencv4/lbpcascades/lbpcascade_frontalface_improved.xml";
    case PeerKind::kYuNet:
      return data_dir / "detectors" / "yunet" / "yunet_n_640_640.onnx";
  }
  return {};
}

double intersection_over_union(const cv::Rect2d& a, const cv::Rect2d& b) {
  const double inter = (a & b).area();
  const double uni = a.area() + b.area() - inter;
  return uni > 0 ? inter / uni : 0.0;
}

std::vector<Detection> non_maximum_suppression(std::vector<Detection> d, double iou) {
  // Stable: of equal scores the earlier detection is kept.
  std::stable_sort(d.begin(), d.end(),
                   [](const Detection& a, const Detection& b) { return a.score > b.score; });
  std::vector<Detection> kept;
  for (const Detection& c : d) {
    const bool overlaps = std::any_of(kept.begin(), kept.end(), [&](const Detection& k) {
      return intersection_over_union(k.box, c.box) > iou;
    });
    if (!overlaps) kept.push_back(c);
  }
  return kept;
}

}  // namespace headtrack::peers
