#include "lamstar/scan.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace headtrack::lamstar {

LevelScan::LevelScan(const Model& model, const kernels::Table& kernels)
    : model_(&model), kernels_(&kernels), pre_(model.layout(), kernels) {}

Output LevelScan::at(cv::Point centre, cv::Size image) {
  pre_.process(scaled_, model_->top_left(centre, image));
  ++evaluations_;
  return model_->network().evaluate(pre_, *kernels_, winners_);
}

Output LevelScan::evaluate(const cv::Mat& image, cv::Point centre) {
  if (!model_->centres(image.size()).contains(centre))
    throw std::invalid_argument("LAMSTAR: the window does not lie inside the image");
  model_->resize(image, scaled_);
  return at(centre, image.size());
}

const std::vector<Hit>& LevelScan::scan(const cv::Mat& image, const ScanParams& p) {
  hits_.clear();
  if (image.type() != CV_8UC1) throw std::invalid_argument("LAMSTAR: the image must be 8-bit grayscale");
  const cv::Rect c = model_->centres(image.size());
  if (c.empty()) return hits_;
  model_->resize(image, scaled_);
  const double threshold = p.threshold.value_or(model_->params().threshold);
  const cv::Size face = model_->face();
  const int xo = std::max(1, face.width / 10), yo = std::max(1, face.height / 10);
  const int nx = (c.width - 1) / xo + 1, ny = (c.height - 1) / yo + 1;
  grid_.assign(static_cast<size_t>(nx) * static_cast<size_t>(ny), -2.0);
  candidates_.clear();
  std::vector<Output> outs(grid_.size());
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const size_t at_ij = static_cast<size_t>(j) * nx + i;
      outs[at_ij] = at({c.x + i * xo, c.y + j * yo}, image.size());
      grid_[at_ij] = outs[at_ij].margin;
    }
  }
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const size_t at_ij = static_cast<size_t>(j) * nx + i;
      const double m = grid_[at_ij];
      if (!outs[at_ij].is_face(threshold)) continue;
      bool top = true;
      for (int dj = -1; dj <= 1 && top; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          const int ii = i + di, jj = j + dj;
          if ((di == 0 && dj == 0) || ii < 0 || jj < 0 || ii >= nx || jj >= ny) continue;
          if (grid_[static_cast<size_t>(jj) * nx + ii] > m) {
            top = false;
            break;
          }
        }
      }
      if (top) candidates_.push_back({{c.x + i * xo, c.y + j * yo}, outs[at_ij]});
    }
  }
  std::stable_sort(candidates_.begin(), candidates_.end(),
                   [](const Hit& a, const Hit& b) { return a.output.margin > b.output.margin; });
  if (p.refine >= 0 && candidates_.size() > static_cast<size_t>(p.refine))
    candidates_.resize(static_cast<size_t>(p.refine));
  std::vector<Hit> refined;
  for (const Hit& seed : candidates_) {
    Hit best = seed;
    for (int y = std::max(c.y, seed.centre.y - yo); y <= std::min(c.y + c.height - 1, seed.centre.y + yo);
         ++y) {
      for (int x = std::max(c.x, seed.centre.x - xo); x <= std::min(c.x + c.width - 1, seed.centre.x + xo);
           ++x) {
        if (x == seed.centre.x && y == seed.centre.y) continue;
        const Output o = at({x, y}, image.size());
        if (o.margin > best.output.margin) best = {{x, y}, o};
      }
    }
    refined.push_back(best);
  }
  std::stable_sort(refined.begin(), refined.end(),
                   [](const Hit& a, const Hit& b) { return a.output.margin > b.output.margin; });
  for (const Hit& h : refined) {
    const bool near_better = std::any_of(hits_.begin(), hits_.end(), [&](const Hit& k) {
      return std::abs(k.centre.x - h.centre.x) * 2 < face.width &&
             std::abs(k.centre.y - h.centre.y) * 2 < face.height;
    });
    if (!near_better) hits_.push_back(h);
  }
  return hits_;
}

}  // namespace headtrack::lamstar
