#include "lamstar/model.hpp"

#include <algorithm>
#include <chrono>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "net/rng.hpp"
#include "pyramid/pyramid.hpp"

namespace headtrack::lamstar {
namespace {

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int grid_step(int size) {
  return std::max(1, size / 10);
}

}  // namespace

Model::Model(cv::Size face, const LamstarParams& params) : face_(face) {
  if (face.width < 8 || face.height < 8)
    throw std::invalid_argument("LAMSTAR: the face window must be at least 8x8");
  layout_ = std::make_unique<WindowLayout>(params.window.width, params.window.height);
  network_ = std::make_unique<Network>(*layout_, params);
}

Model::Model(const Model& other)
    : face_(other.face_),
      layout_(std::make_unique<WindowLayout>(*other.layout_)),
      network_(std::make_unique<Network>(*other.network_)) {
  network_->set_layout(*layout_);
}

Model& Model::operator=(const Model& other) {
  if (this != &other) *this = Model(other);
  return *this;
}

cv::Size Model::scaled_size(cv::Size image) const {
  const LamstarParams& p = params();
  return {static_cast<int>(std::lround(static_cast<double>(image.width) * p.window.width / face_.width)),
          static_cast<int>(std::lround(static_cast<double>(image.height) * p.window.height / face_.height))};
}

cv::Point Model::top_left(cv::Point centre, cv::Size image) const {
  const cv::Size scaled = scaled_size(image);
  const double sx = static_cast<double>(scaled.width) / image.width;
  const double sy = static_cast<double>(scaled.height) / image.height;
  const cv::Size win = params().window;
  const int x = static_cast<int>(std::lround(static_cast<double>(centre.x - face_.width / 2) * sx));
  const int y = static_cast<int>(std::lround(static_cast<double>(centre.y - face_.height / 2) * sy));
  return {std::clamp(x, 0, std::max(0, scaled.width - win.width)),
          std::clamp(y, 0, std::max(0, scaled.height - win.height))};
}

cv::Rect Model::centres(cv::Size image) const {
  if (image.width < face_.width || image.height < face_.height) return {};
  return {face_.width / 2, face_.height / 2, image.width - face_.width + 1, image.height - face_.height + 1};
}

void Model::resize(const cv::Mat& image, cv::Mat& scaled) const {
  cv::resize(image, scaled, scaled_size(image.size()), 0, 0, cv::INTER_LINEAR);
}

// --- Training ------------------------------------------------------------------------------------------

Trainer::Trainer(cv::Size face, const LamstarParams& params, const kernels::Table& kernels)
    : shape_(face, params), kernels_(&kernels), pixels_(shape_.layout().pixels()) {}

void Trainer::gather_at(const cv::Mat& scaled, cv::Point tl, std::vector<uint8_t>& into) {
  const size_t at = into.size();
  into.resize(at + pixels_);
  const auto& spans = shape_.layout().spans();
  kernels_->gather(scaled.ptr<uint8_t>(tl.y, tl.x), static_cast<ptrdiff_t>(scaled.step[0]), spans.data(),
                   spans.size(), into.data() + at);
}

void Trainer::add_face(const cv::Mat& image, cv::Point centre) {
  if (image.type() != CV_8UC1)
    throw std::invalid_argument("LAMSTAR training: the image must be 8-bit grayscale");
  if (!shape_.centres(image.size()).contains(centre))
    throw std::invalid_argument("LAMSTAR training: the face window does not lie inside the image");
  shape_.resize(image, scaled_);
  gather_at(scaled_, shape_.top_left(centre, image.size()), faces_);
}

size_t Trainer::add_background(const cv::Mat& image, int levels) {
  if (image.type() != CV_8UC1)
    throw std::invalid_argument("LAMSTAR training: the image must be 8-bit grayscale");
  const pyramid::Pyramid pyr(pyramid::PyramidConfig{image.size(), 1.2, std::max(0, levels - 1)});
  std::vector<cv::Mat> reduced(static_cast<size_t>(pyr.levels() - 1));
  pyr.process(image, reduced);
  size_t added = 0;
  const int xo = grid_step(shape_.face().width), yo = grid_step(shape_.face().height);
  for (int l = 0; l < pyr.levels(); ++l) {
    const cv::Mat& img = l == 0 ? image : reduced[static_cast<size_t>(l - 1)];
    const cv::Rect c = shape_.centres(img.size());
    if (c.empty()) continue;
    shape_.resize(img, scaled_);
    for (int y = c.y; y < c.y + c.height; y += yo) {
      for (int x = c.x; x < c.x + c.width; x += xo) {
        gather_at(scaled_, shape_.top_left({x, y}, img.size()), backgrounds_);
        ++added;
      }
    }
  }
  return added;
}

Model Trainer::train(TrainingReport* report) const {
  const auto start = std::chrono::steady_clock::now();
  if (faces() == 0) throw std::invalid_argument("LAMSTAR training: no face windows");
  if (backgrounds() == 0) throw std::invalid_argument("LAMSTAR training: no background windows");
  Model model(shape_.face(), shape_.params());
  Network& net = model.network();
  Preprocessor pre(model.layout(), *kernels_);
  net::SplitMix64 rng(shape_.params().seed);
  std::vector<size_t> face_order(faces()), bg_order(backgrounds());
  for (size_t i = 0; i < face_order.size(); ++i) face_order[i] = i;
  for (size_t i = 0; i < bg_order.size(); ++i) bg_order[i] = i;
  rng.shuffle(face_order);
  rng.shuffle(bg_order);
  const auto window = [&](Class c, size_t i) {
    return (c == kFace ? faces_.data() : backgrounds_.data()) + i * pixels_;
  };
  // Storage (6.7): the user's face, then the background.
  for (size_t i : face_order) {
    pre.process_gathered(window(kFace, i));
    net.store(pre, *kernels_);
  }
  for (size_t i : bg_order) {
    pre.process_gathered(window(kNonFace, i));
    net.store(pre, *kernels_);
  }
  net.finish_storage();
  // C-links (eq. 6.8), in the same order. Each class's reward coefficient is beta times the smaller
  // class's count over its own, so that both classes weigh the same in total (the background has ten
  // times more windows than the user's training: with one beta for both, every link of a face neuron
  // that a few dozen background windows also matched saturated at C_max for both outputs).
  const double n_face = static_cast<double>(faces()), n_bg = static_cast<double>(backgrounds());
  const double beta = shape_.params().beta;
  const double beta_face = beta * std::min(1.0, n_bg / n_face), beta_bg = beta * std::min(1.0, n_face / n_bg);
  std::vector<ModuleWinner> win;
  for (size_t i : face_order) {
    pre.process_gathered(window(kFace, i));
    net.link(pre, kFace, beta_face, *kernels_, win);
  }
  for (size_t i : bg_order) {
    pre.process_gathered(window(kNonFace, i));
    net.link(pre, kNonFace, beta_bg, *kernels_, win);
  }
  // The threshold: above every background window's margin.
  double bg_max = -1;
  std::vector<double> bm;
  bm.reserve(backgrounds());
  for (size_t i = 0; i < backgrounds(); ++i) {
    pre.process_gathered(window(kNonFace, i));
    bm.push_back(net.evaluate(pre, *kernels_, win).margin);
    bg_max = std::max(bg_max, bm.back());
  }
  net.set_threshold(std::max(shape_.params().threshold, bg_max));
  if (report != nullptr) {
    TrainingReport& r = *report;
    r = {};
    r.faces = faces();
    r.backgrounds = backgrounds();
    for (size_t m = 0; m < net.modules().size() && m < kStrips; ++m) {
      r.neurons[m] = net.modules()[m].used;
      r.overflows[m] = net.modules()[m].overflow;
    }
    std::vector<double> fm;
    const double thr = net.params().threshold;
    for (size_t i = 0; i < faces(); ++i) {
      pre.process_gathered(window(kFace, i));
      const Output o = net.evaluate(pre, *kernels_, win);
      fm.push_back(o.margin);
      r.faces_missed += !o.is_face(thr);
    }
    for (double b : bm) r.backgrounds_taken += b > thr;
    r.face_margin_median = median_of(fm);
    r.face_margin_min = *std::min_element(fm.begin(), fm.end());
    r.background_margin_median = median_of(bm);
    r.background_margin_max = bg_max;
    r.threshold = thr;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return model;
}

}  // namespace headtrack::lamstar
