#include "shading/shading_calibration.hpp"

#include <fmt/format.h>

#include <chrono>
#include <ctime>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "io/frame_source.hpp"
#include "io/image_input.hpp"
#include "io/limits.hpp"
#include "io/yaml_file.hpp"

namespace headtrack::shading {
namespace {

namespace fs = std::filesystem;

constexpr const char* kWhat = "headtrack shading calibration (thesis 4.2.3)";

std::string utc_now() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string median_name(const MedianOptions& m) {
  if (m.threshold < 0) return "none";
  if (m.threshold == 0) return "3x3";
  return fmt::format("3x3 where a pixel differs from it by more than {}", m.threshold);
}

int count_dead(const cv::Mat& black, const cv::Mat& white) {
  cv::Mat dead;
  cv::compare(white, black, dead, cv::CMP_LE);
  return cv::countNonZero(dead);
}

// Reads up to `limit` frames of `source` into one averager per camera.
void average_source(io::FrameSource& source, const char* which, const CalibrateOptions& o,
                    FrameAverager& left, FrameAverager& right, const Progress& progress) {
  const int64_t known = source.frame_count();
  const int total = known >= 0 ? static_cast<int>(std::min<int64_t>(known, o.max_frames)) : o.max_frames;
  cv::Mat l, r;
  io::FrameInfo info;
  while (left.count() < o.max_frames && source.read(l, r, info)) {
    left.add(l);
    right.add(r);
    if (progress) progress(which, left.count(), total);
  }
  if (left.count() == 0)
    throw io::InputError(fmt::format("{} recording {} has no frames", which, source.describe()));
}

cv::Mat read_image(const fs::path& file, cv::Size size) {
  const cv::Mat img = io::read_image(file, cv::IMREAD_UNCHANGED, "shading image");
  if (img.type() != CV_8UC1)
    throw io::InputError(fmt::format("{}: not an 8-bit grayscale image", file.string()));
  if (img.size() != size) {
    throw io::InputError(fmt::format("{}: is {}x{}, but shading.yml says {}x{}", file.string(), img.cols,
                                     img.rows, size.width, size.height));
  }
  return img;
}

}  // namespace

void median_filter(const cv::Mat& frame, const MedianOptions& median, cv::Mat& out) {
  if (median.threshold < 0) {
    frame.copyTo(out);
    return;
  }
  cv::medianBlur(frame, out, 3);
  if (median.threshold == 0) return;
  // Keep the pixel itself unless it is an impulse, far from its neighbourhood's median.
  cv::Mat diff, keep;
  cv::absdiff(frame, out, diff);
  cv::compare(diff, median.threshold, keep, cv::CMP_LE);
  frame.copyTo(out, keep);
}

FrameAverager::FrameAverager(cv::Size size, MedianOptions median) : median_(median) {
  if (size.empty()) throw std::invalid_argument("shading: calibration frames must not be empty");
  sum_ = cv::Mat::zeros(size, CV_32SC1);
}

void FrameAverager::add(const cv::Mat& frame) {
  if (frame.type() != CV_8UC1 || frame.size() != sum_.size()) {
    throw std::invalid_argument(
        "shading: a calibration frame is not an 8-bit image of the first frame's size");
  }
  median_filter(frame, median_, filtered_);
  cv::add(sum_, filtered_, sum_, cv::noArray(), CV_32S);
  ++count_;
}

cv::Mat FrameAverager::average() const {
  if (count_ == 0) throw std::logic_error("shading: average of no frames");
  cv::Mat out;
  sum_.convertTo(out, CV_8U, 1.0 / count_);  // rounds to nearest, saturates
  return out;
}

ShadingCorrection ShadingCalibration::correction(Camera c, const kernels::Table& kernels) const {
  return ShadingCorrection(black(c), white(c), info.constant, kernels);
}

ShadingCalibration calibrate(io::FrameSource& black, io::FrameSource& white, const CalibrateOptions& options,
                             const Progress& progress) {
  if (options.max_frames < 1) throw std::invalid_argument("shading: at least one frame must be averaged");
  if (black.size() != white.size()) {
    throw io::InputError(fmt::format("black recording {} is {}x{} but white recording {} is {}x{}",
                                     black.describe(), black.size().width, black.size().height,
                                     white.describe(), white.size().width, white.size().height));
  }
  const cv::Size size = black.size();
  FrameAverager bl(size, options.median), br(size, options.median), wl(size, options.median),
      wr(size, options.median);
  average_source(black, "black", options, bl, br, progress);
  average_source(white, "white", options, wl, wr, progress);

  ShadingCalibration c;
  c.size = size;
  c.left_black = bl.average();
  c.right_black = br.average();
  c.left_white = wl.average();
  c.right_white = wr.average();
  for (auto [name, b, w] :
       {std::tuple{"left", &c.left_black, &c.left_white}, {"right", &c.right_black, &c.right_white}}) {
    const int dead = count_dead(*b, *w);
    if (dead * 2 > size.area()) {
      throw io::InputError(
          fmt::format("white recording {} is not brighter than black recording {} on {} of {} {} "
                      "pixels (swapped, or the lens still covered?)",
                      white.describe(), black.describe(), dead, size.area(), name));
    }
  }
  c.info.created = utc_now();
  c.info.black_source = black.describe();
  c.info.white_source = white.describe();
  c.info.black_frames = bl.count();
  c.info.white_frames = wl.count();
  c.info.median = options.median;
  c.info.constant = options.constant;
  return c;
}

void save_shading(const ShadingCalibration& c, const fs::path& dir, bool overwrite) {
  for (const cv::Mat* m : {&c.left_black, &c.left_white, &c.right_black, &c.right_white}) {
    if (m->type() != CV_8UC1 || m->size() != c.size) {
      throw std::invalid_argument("save_shading: an image is not 8-bit grayscale of the calibration's size");
    }
  }
  io::StagingFolder staging(dir, overwrite);
  const std::vector<int> png = {cv::IMWRITE_PNG_COMPRESSION, 3};
  for (auto [name, m] : {std::pair{"left_black.png", &c.left_black},
                         {"left_white.png", &c.left_white},
                         {"right_black.png", &c.right_black},
                         {"right_white.png", &c.right_white}}) {
    std::vector<uchar> bytes;
    if (!cv::imencode(".png", *m, bytes, png))
      throw std::runtime_error(fmt::format("cannot encode {}", (dir / name).string()));
    io::write_file_atomically(staging.path() / name,
                              std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  }
  {
    cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
    fs << "what" << kWhat;
    fs << "created" << c.info.created;
    fs << "black_source" << c.info.black_source << "black_frames" << c.info.black_frames;
    fs << "white_source" << c.info.white_source << "white_frames" << c.info.white_frames;
    fs << "median" << median_name(c.info.median) << "median_threshold" << c.info.median.threshold;
    fs << "image_size" << c.size;
    fs << "constant" << c.info.constant;
    fs << "left_dead_pixels" << count_dead(c.left_black, c.left_white);
    fs << "right_dead_pixels" << count_dead(c.right_black, c.right_white);
    io::write_file_atomically(staging.path() / "shading.yml", fs.releaseAndGetString());
  }
  staging.commit();
}

ShadingCalibration load_shading(const fs::path& dir) {
  std::error_code ec;
  io::recover_interrupted(dir);
  if (!fs::is_directory(dir, ec))
    throw io::InputError(fmt::format("{}: no such shading calibration folder", dir.string()));
  const fs::path yml = dir / "shading.yml";
  if (!fs::exists(yml, ec)) throw io::InputError(fmt::format("{}: missing", yml.string()));
  const io::YamlFile y(yml, "shading calibration");
  const cv::FileNode& root = y.root();
  y.only(root, {"what", "created", "black_source", "black_frames", "white_source", "white_frames", "median",
                "median_threshold", "image_size", "constant", "left_dead_pixels", "right_dead_pixels"});
  ShadingCalibration c;
  c.size = y.frame_size(root, "image_size");
  c.info.constant = y.real(root, "constant", 1e-6, 255);
  auto text = [&](const char* key) { return y.has(root, key) ? y.text(root, key) : std::string(); };
  auto number = [&](const char* key, int64_t lo, int64_t hi) {
    return y.has(root, key) ? static_cast<int>(y.integer(root, key, lo, hi)) : 0;
  };
  c.info.created = text("created");
  c.info.black_source = text("black_source");
  c.info.white_source = text("white_source");
  c.info.black_frames = number("black_frames", 0, INT32_MAX);
  c.info.white_frames = number("white_frames", 0, INT32_MAX);
  c.info.median.threshold = number("median_threshold", -1, 255);
  c.left_black = read_image(dir / "left_black.png", c.size);
  c.left_white = read_image(dir / "left_white.png", c.size);
  c.right_black = read_image(dir / "right_black.png", c.size);
  c.right_white = read_image(dir / "right_white.png", c.size);
  return c;
}

}  // namespace headtrack::shading
