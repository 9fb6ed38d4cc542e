#include "sim/appearance.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "io/frame_source.hpp"
#include "io/image_input.hpp"

namespace headtrack::sim {

namespace {

// The face box in head widths.
constexpr double kFaceBoxWidth = 0.8;
constexpr double kFaceBoxHeight = 1.0;

cv::Mat read_gray(const std::filesystem::path& file) {
  return io::read_image(file, cv::IMREAD_GRAYSCALE, "image");
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  return v[m];
}

}  // namespace

FaceCrop::FaceCrop(const PersonConfig& c) : FaceCrop(read_gray(c.image), c) {}

FaceCrop::FaceCrop(const cv::Mat& img, const PersonConfig& c) {
  CV_Assert(img.type() == CV_8UC1);
  const cv::Rect rect = c.rect.value_or(cv::Rect(0, 0, img.cols, img.rows));
  if ((rect & cv::Rect(0, 0, img.cols, img.rows)) != rect || rect.empty()) {
    throw io::InputError(fmt::format("{}: face rectangle [{}, {}, {}, {}] is not inside the {}x{} image",
                                     c.image.empty() ? c.name : c.image.string(), rect.x, rect.y, rect.width,
                                     rect.height, img.cols, img.rows));
  }
  face_ = img(rect).clone();
  // Integer coordinates are pixel centres: the rectangle [x, x+w) has its centre at x + (w-1)/2.
  sprite_.ref = {rect.x + (rect.width - 1) / 2.0, rect.y + (rect.height - 1) / 2.0};
  sprite_.mm_per_px = c.face_width_mm / rect.width;
  sprite_.face_px = {static_cast<double>(rect.width), static_cast<double>(rect.height)};
  // The soft elliptical mask: 1 inside (1 - soft) of the radius, a smoothstep down to 0 at the ellipse.
  sprite_.alpha.create(img.size(), CV_32F);
  const double ax = c.mask_scale * rect.width / 2.0, ay = c.mask_scale * rect.height / 2.0;
  const double inner = 1.0 - c.mask_soft;
  for (int y = 0; y < img.rows; ++y) {
    float* a = sprite_.alpha.ptr<float>(y);
    for (int x = 0; x < img.cols; ++x) {
      const double dx = (x - sprite_.ref.x) / ax, dy = (y - sprite_.ref.y) / ay;
      const double r = std::sqrt(dx * dx + dy * dy);
      double v = 0;
      if (r <= inner) {
        v = 1;
      } else if (r < 1.0) {
        const double s = (1.0 - r) / (1.0 - inner);
        v = s * s * (3 - 2 * s);
      }
      a[x] = static_cast<float>(v);
    }
  }
  cv::Mat gray;
  img.convertTo(gray, CV_32F, c.gain);
  sprite_.premul = gray.mul(sprite_.alpha);
  // Keep only the mask's bounding box (plus a pixel): a face in a large photo then costs what the face does.
  const cv::Rect used = (cv::boundingRect(sprite_.alpha > 0) + cv::Size(2, 2) - cv::Point(1, 1)) &
                        cv::Rect(0, 0, img.cols, img.rows);
  if (!used.empty()) {
    sprite_.premul = sprite_.premul(used).clone();
    sprite_.alpha = sprite_.alpha(used).clone();
    sprite_.ref -= cv::Point2d(used.tl());
  }
}

std::string FaceCrop::reference_note() const {
  return "still face crop: x, y is the centre of the face rectangle, exact (the renderer maps that point "
         "to it)";
}

HeadReference head_reference(const cv::Mat& mask, cv::Point2d offset) {
  HeadReference h;
  std::vector<int> left(static_cast<size_t>(mask.rows), -1), right(static_cast<size_t>(mask.rows), -1);
  int top = -1;
  for (int y = 0; y < mask.rows; ++y) {
    const uchar* m = mask.ptr<uchar>(y);
    int n = 0;
    for (int x = 0; x < mask.cols; ++x) {
      if (m[x] != 0) {
        if (left[y] < 0) left[y] = x;
        right[y] = x;
        ++n;
      }
    }
    if (top < 0 && n >= 4) top = y;
  }
  if (top < 0) return h;
  // The widest part of a head is between 0.3 and 0.9 head widths below its top; iterate from a guess.
  double w = 0;
  for (int y = top; y < std::min(mask.rows, top + 10); ++y) w = std::max(w, double(right[y] - left[y] + 1));
  double cx = 0;
  for (int iter = 0; iter < 4; ++iter) {
    std::vector<double> widths, centres;
    const int y0 = top + static_cast<int>(0.3 * w),
              y1 = std::min(mask.rows - 1, top + static_cast<int>(0.9 * w));
    for (int y = y0; y <= y1; ++y) {
      if (left[y] < 0) continue;
      widths.push_back(right[y] - left[y] + 1);
      centres.push_back((left[y] + right[y]) / 2.0);
    }
    if (widths.empty()) return h;
    w = median(widths);
    cx = median(centres);
  }
  h.head_width = w;
  h.centre = {cx + offset.x * w, top + offset.y * w};
  h.found = true;
  return h;
}

VideoPerson::VideoPerson(const PersonConfig& c) : c_(c) {
  open();
  if (c_.start_frame >= frame_count_) {
    throw io::InputError(fmt::format("{}: start_frame {} is past the video's {} frames", c_.video.string(),
                                     c_.start_frame, frame_count_));
  }
  decode(c_.start_frame);
  anchor_ = sprite_.ref;
  // The scale is fixed by the head width of the start frame; the person keeps one distance to the camera
  // of the video.
  sprite_.mm_per_px = c_.head_width_mm / (sprite_.face_px.width / kFaceBoxWidth);
}

void VideoPerson::open() {
  cap_.release();
  if (!std::filesystem::is_regular_file(c_.video) || !cap_.open(c_.video.string())) {
    throw io::InputError(fmt::format("{}: cannot open the video", c_.video.string()));
  }
  video_fps_ = cap_.get(cv::CAP_PROP_FPS);
  if (!(video_fps_ > 0)) video_fps_ = 25;
  frame_count_ = static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_COUNT));
  if (frame_count_ <= 0) throw io::InputError(fmt::format("{}: the video has no frames", c_.video.string()));
  next_index_ = 0;
}

void VideoPerson::decode(int index) {
  if (index == sprite_index_) return;
  if (index < next_index_) open();
  while (next_index_ <= index) {
    if (!cap_.read(bgr_) || bgr_.empty()) {
      // Frame counts of compressed videos are estimates: the last decodable frame is the end.
      frame_count_ = next_index_;
      if (sprite_index_ >= 0 && next_index_ > 0) return;
      throw io::InputError(fmt::format("{}: cannot decode frame {}", c_.video.string(), next_index_));
    }
    ++next_index_;
  }
  if (bgr_.channels() != 3)
    throw io::InputError(fmt::format("{}: expected a colour video", c_.video.string()));
  // Chroma key on k = B - max(G, R): alpha 1 below key_low, 0 above key_high, linear between.
  std::vector<cv::Mat> ch;
  cv::split(bgr_, ch);
  cv::Mat b, g, r, key;
  ch[0].convertTo(b, CV_32F);
  cv::max(ch[1], ch[2], g);
  g.convertTo(r, CV_32F);
  key = b - r;
  cv::Mat alpha = (c_.key_high - key) / (c_.key_high - c_.key_low);
  cv::min(cv::max(alpha, 0.0), 1.0, alpha);
  // Keep the largest connected part (the person): other non-blue objects in the studio are dropped.
  cv::Mat fg = alpha > 0.5f, labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(fg, labels, stats, centroids, 8, CV_32S);
  int best = 0, best_area = 0;
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) > best_area) {
      best_area = stats.at<int>(i, cv::CC_STAT_AREA);
      best = i;
    }
  }
  cv::Mat person = labels == best;
  if (best == 0) person.setTo(0);
  cv::Mat near;
  cv::dilate(person, near, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  alpha.setTo(0, near == 0);
  // The video ends at the chest; fade the last rows out so the bust has no hard lower edge.
  const int fade = std::min(16, alpha.rows / 4);
  for (int y = alpha.rows - fade; y < alpha.rows; ++y) {
    alpha.row(y) *= static_cast<double>(alpha.rows - y) / (fade + 1);
  }
  const HeadReference h = head_reference(person, {c_.ref_right, c_.ref_below_top});
  if (!h.found)
    throw io::InputError(
        fmt::format("{}: frame {}: no person found by the chroma key", c_.video.string(), index));
  cv::Mat gray;
  cv::cvtColor(bgr_, gray, cv::COLOR_BGR2GRAY);
  gray.convertTo(gray, CV_32F, c_.gain);
  sprite_.alpha = alpha;
  sprite_.premul = gray.mul(alpha);
  sprite_.ref = h.centre;
  sprite_.face_px = {kFaceBoxWidth * h.head_width, kFaceBoxHeight * h.head_width};
  sprite_index_ = index;
}

const Sprite& VideoPerson::sample(double t) {
  const int index = c_.start_frame + static_cast<int>(std::floor(t * c_.video_rate * video_fps_ + 1e-6));
  decode(std::min(index, frame_count_ - 1));
  return sprite_;
}

std::string VideoPerson::reference_note() const {
  return fmt::format(
      "chroma-keyed video {}: z and disparity exact (the person is a plane); x, y is a point fixed to the "
      "head "
      "silhouette of each video frame: the median centre of its rows 0.3-0.9 head widths W below the top of "
      "the head, plus {} W to the right and {} W below the top; the trajectory places this point of "
      "start_frame, later frames add the video's own head motion. For franck.mp4 the offsets were fitted to "
      "OpenCV's Haar frontal-face detector (every 8th frame, 600 detections); the detector's face centre "
      "scatters around the point by 6.7 px (x) and 5.6 px (y) rms in video pixels, about 6 and 5 mm at the "
      "default head width",
      c_.video.filename().string(), c_.ref_right, c_.ref_below_top);
}

std::unique_ptr<Appearance> make_appearance(const PersonConfig& c) {
  if (c.kind == PersonConfig::Kind::Video) return std::make_unique<VideoPerson>(c);
  return std::make_unique<FaceCrop>(c);
}

}  // namespace headtrack::sim
