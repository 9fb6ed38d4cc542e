#include "scan/recognition_scan.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace headtrack::scan {

namespace {

ScanResult make_result(bool found, cv::Point pos, kernels::Winner best, size_t len, uint64_t evaluations) {
  ScanResult r;
  r.evaluations = evaluations;
  if (best.index == UINT32_MAX) return r;
  r.position = pos;
  r.sad = best.sad;
  r.index = best.index;
  r.confidence = net::confidence_percent(best.sad, len);
  r.found = found;
  return r;
}

}  // namespace

RecognitionScan::RecognitionScan(int w, int h, cv::Size max_image, const kernels::Table& kernels)
    : scorer_(w, h, kernels), xo_(offset_x(w)), yo_(offset_y(h)) {
  prepare(max_image);
}

void RecognitionScan::prepare(cv::Size size) {
  const auto n = static_cast<size_t>(std::max(size.width, 0)) * static_cast<size_t>(std::max(size.height, 0));
  if (blurred_.cols < size.width || blurred_.rows < size.height) {
    blurred_.create(std::max(blurred_.rows, size.height), std::max(blurred_.cols, size.width), CV_8UC1);
  }
  if (cells_.size() < n) {
    cells_.assign(n, Cell{});
    generation_ = 0;
    // Every centre is pushed at most once, and is at most one grid seed, one climb's top and one local
    // maximum, so the image's centre count bounds them all.
    stack_.reserve(n);
    maxima_.reserve(n);
    seeds_.reserve(n);
    tops_.reserve(n);
  }
  cols_ = static_cast<size_t>(size.width);
  size_ = size;
  valid_ = scorer_.centres(size);
  if (++generation_ == 0) {  // wrapped after 2^32 scans: clear once and start again
    std::fill(cells_.begin(), cells_.end(), Cell{});
    generation_ = 1;
  }
}

bool RecognitionScan::tested(cv::Point centre) const {
  return valid_.contains(centre) && cell(centre).tested == generation_;
}

uint32_t RecognitionScan::sad_at(const cv::Mat& image, cv::Point p, const net::SomBank& bank,
                                 uint32_t bound) {
  Cell& c = cell(p);
  if (c.tested == generation_ && (c.exact || c.sad >= bound)) return c.sad;
  const kernels::Winner w = scorer_.score_below(image, p, bank, bound);
  c.tested = generation_;
  c.sad = w.sad;
  c.exact = w.index != UINT32_MAX;
  // A window left at a lower bound is at or over the best so far (the refinement's bound), so it
  // cannot be the best, nor change which of equal SADs was scored first.
  if (c.exact && w.sad < best_.sad) {
    best_ = w;
    best_pos_ = p;
  }
  return w.sad;
}

void RecognitionScan::refine_around(const cv::Mat& image, const net::SomBank& bank, cv::Point m) {
  for (int dy = -yo_; dy <= yo_; ++dy) {
    for (int dx = -xo_; dx <= xo_; ++dx) {
      const cv::Point q{m.x + dx, m.y + dy};
      if (valid_.contains(q)) sad_at(image, q, bank, bound(best_.sad));  // only a better window matters
    }
  }
}

ScanResult RecognitionScan::scan(const cv::Mat& image, const net::SomBank& recognizer,
                                 const RecognitionParams& params) {
  scorer_.check(image, recognizer, "recognition scan");
  prepare(image.size());
  stack_.clear();
  maxima_.clear();
  seeds_.clear();
  tops_.clear();
  best_ = {};
  best_pos_ = {-1, -1};
  stats_ = {};
  bounded_ = params.order == SeedOrder::kBestFirst && params.bounded;
  scorer_.reset_evaluations();
  if (valid_.empty() || recognizer.empty()) return {};

  const uint32_t threshold = net::sad_for_confidence(params.threshold_percent, scorer_.length());
  if (params.order == SeedOrder::kThesis) {
    scan_thesis(image, recognizer, threshold);
  } else {
    scan_best_first(image, recognizer, threshold, params);
  }
  const bool found = !maxima_.empty() && best_.sad <= threshold;
  return make_result(found, best_pos_, best_, scorer_.length(), scorer_.evaluations());
}

void RecognitionScan::scan_thesis(const cv::Mat& image, const net::SomBank& bank, uint32_t threshold) {
  const int xs = 3 * xo_;
  const int ys = 3 * yo_;
  // max_confidence of the thesis: the best SAD among the pushed centres; UINT32_MAX before any. Until
  // the first local maximum the seed threshold is the recognition threshold, then max_confidence.
  uint32_t best_pushed = UINT32_MAX;
  const cv::Point neighbours[8] = {{-xo_, -yo_}, {0, -yo_},   {xo_, -yo_}, {-xo_, 0},
                                   {xo_, 0},     {-xo_, yo_}, {0, yo_},    {xo_, yo_}};
  for (int y = valid_.y; y < valid_.y + valid_.height; y += ys) {
    for (int x = valid_.x; x < valid_.x + valid_.width; x += xs) {
      const cv::Point seed{x, y};
      if (cell(seed).tested == generation_) continue;                              // 2.1
      uint32_t save = sad_at(image, seed, bank);                                   // 2.2-2.4
      if (save > (best_pushed == UINT32_MAX ? threshold : best_pushed)) continue;  // 2.5
      stack_.push_back(seed);                                                      // 2.6
      if (save < best_pushed) {                                                    // 2.7
        best_pushed = save;
        maxima_.push_back(seed);
      }
      while (!stack_.empty()) {  // 2.8
        const cv::Point p = stack_.back();
        stack_.pop_back();
        for (const cv::Point& d : neighbours) {
          const cv::Point q = p + d;
          if (!valid_.contains(q) || cell(q).tested == generation_) continue;  // 2.8.2.1
          const uint32_t sad = sad_at(image, q, bank);                         // 2.8.2.2
          if (sad > save) continue;                                            // 2.8.2.3
          stack_.push_back(q);                                                 // 2.8.2.4
          save = sad;                                                          // 2.8.2.5
          if (save < best_pushed) {                                            // 2.8.2.6
            best_pushed = save;
            maxima_.push_back(q);
          }
        }
      }
    }
  }
  for (const cv::Point& m : maxima_) refine_around(image, bank, m);  // 3
}

RecognitionScan::Scored RecognitionScan::climb(const cv::Mat& image, const net::SomBank& bank, Scored seed,
                                               bool sub) {
  const cv::Point neighbours[8] = {{-xo_, -yo_}, {0, -yo_},   {xo_, -yo_}, {-xo_, 0},
                                   {xo_, 0},     {-xo_, yo_}, {0, yo_},    {xo_, yo_}};
  cell(seed.p).pushed = generation_;
  stack_.push_back(seed.p);
  uint32_t save = seed.sad;
  Scored top = seed;
  while (!stack_.empty()) {
    const cv::Point p = stack_.back();
    stack_.pop_back();
    for (const cv::Point& d : neighbours) {
      const cv::Point q = p + d;
      if (!valid_.contains(q) || cell(q).pushed == generation_) continue;
      // Scored in full: bounding a neighbour at save + 1 left so many centres at a lower bound that
      // later climbs (with a higher save) had to score them again, and cost more than it saved
      // (bench_pipeline --scan-profile: 0.92x against 1.14x with the climbs unbounded).
      const uint32_t sad = sub ? climb_sad_at(image, q, bank) : sad_at(image, q, bank);
      if (sad > save) continue;
      cell(q).pushed = generation_;
      stack_.push_back(q);
      save = sad;
      top = {q, sad};
    }
  }
  return top;
}

uint32_t RecognitionScan::climb_sad_at(const cv::Mat& image, cv::Point p, const net::SomBank& climb_bank) {
  Cell& c = cell(p);
  if (c.climbed == generation_) return c.climb_sad;
  c.climbed = generation_;
  c.climb_sad = scorer_.score(image, p, climb_bank).sad;
  return c.climb_sad;
}

const net::SomBank& RecognitionScan::sub_bank(SubBank& cache, const net::SomBank& bank, double sx, double sy,
                                              int vectors) {
  // A fingerprint of the bank: its address, size and vector sums (cheap, and a retrained bank has other
  // sums); the copy is rebuilt only when it changes.
  uint64_t fp = reinterpret_cast<uintptr_t>(bank.data().data()) ^ (bank.count() << 48);
  for (size_t i = 0; i < bank.count(); ++i) fp = fp * 0x100000001B3ull ^ bank.sum(i);
  if (cache.bank && cache.fingerprint == fp && cache.sx == sx && cache.sy == sy && cache.vectors == vectors)
    return *cache.bank;
  // Every step-th vector: a SOM bank is in map order, so neighbours are alike and an even subsample
  // spans the map.
  const size_t step = vectors > 0 ? std::max<size_t>(1, (bank.count() + static_cast<size_t>(vectors) - 1) /
                                                            static_cast<size_t>(vectors))
                                  : 1;
  const int w = bank.width();
  const int h = bank.height();
  cache.bank = std::make_unique<net::SomBank>(w, h, bank.count());
  cv::Mat tile(h, w, CV_8UC1), blurred;
  std::vector<uint8_t> v(bank.length());
  for (size_t i = 0; i < bank.count(); i += step) {
    if (sx <= 0) {
      cache.bank->push_back(bank.vector(i));
      continue;
    }
    // Outside the ellipse the tile takes the vector's mean, so the blur does not pull its rim to black.
    tile.setTo(cv::Scalar(static_cast<double>(bank.sum(i)) / static_cast<double>(bank.length())));
    const uint8_t* src = bank.vector(i);
    for (const kernels::Span& sp : bank.spans()) {
      std::copy(src, src + sp.len, tile.ptr(sp.y) + sp.x);
      src += sp.len;
    }
    cv::GaussianBlur(tile, blurred, cv::Size(), sx, sy, cv::BORDER_REPLICATE);
    scorer_.gather(blurred, {w / 2, h / 2}, v.data());
    cache.bank->push_back(v.data());
  }
  cache.fingerprint = fp;
  cache.sx = sx;
  cache.sy = sy;
  cache.vectors = vectors;
  return *cache.bank;
}

void RecognitionScan::scan_best_first(const cv::Mat& image, const net::SomBank& bank, uint32_t threshold,
                                      const RecognitionParams& params) {
  const int xs = 3 * xo_;
  const int ys = 3 * yo_;
  // Best first; equal SADs in raster order, so the result does not depend on the sort's algorithm.
  const auto better = [](const Scored& a, const Scored& b) {
    if (a.sad != b.sad) return a.sad < b.sad;
    return a.p.y != b.p.y ? a.p.y < b.p.y : a.p.x < b.p.x;
  };
  // The seed count scales with the grid, so every pyramid level gets the same share of climbs.
  const size_t grid =
      static_cast<size_t>((valid_.width + xs - 1) / xs) * static_cast<size_t>((valid_.height + ys - 1) / ys);
  const auto wanted =
      static_cast<size_t>(std::ceil(std::clamp(params.seed_fraction, 0.0, 1.0) * static_cast<double>(grid)));
  const size_t nseeds_wanted = std::max<size_t>(wanted, 1);
  if (params.coarse_blur > 0) {
    const double sx = params.coarse_blur * xo_;
    const double sy = params.coarse_blur * yo_;
    const net::SomBank& coarse = sub_bank(coarse_bank_, bank, sx, sy, params.coarse_vectors);
    // Into a view of the buffer sized for the largest image: no reallocation from level to level.
    if (blurred_.cols < image.cols || blurred_.rows < image.rows) {
      blurred_.create(std::max(blurred_.rows, image.rows), std::max(blurred_.cols, image.cols), CV_8UC1);
    }
    cv::Mat blurred = blurred_(cv::Rect(0, 0, image.cols, image.rows));
    cv::GaussianBlur(image, blurred, cv::Size(), sx, sy, cv::BORDER_REPLICATE);
    // Only the best nseeds_wanted centres climb: seeds_ is a heap of the best so far, its worst on
    // top, and a centre (later in raster order, so it loses ties) enters only strictly under that
    // worst SAD, so it is scored against it as a bound. The same seeds as sorting the whole grid.
    for (int y = valid_.y; y < valid_.y + valid_.height; y += ys) {
      for (int x = valid_.x; x < valid_.x + valid_.width; x += xs) {
        const bool full = seeds_.size() == nseeds_wanted;
        const kernels::Winner w =
            scorer_.score_below(blurred, {x, y}, coarse, bound(full ? seeds_.front().sad : UINT32_MAX));
        if (w.index == UINT32_MAX || (full && w.sad >= seeds_.front().sad)) continue;
        if (full) {
          std::pop_heap(seeds_.begin(), seeds_.end(), better);
          seeds_.back() = {{x, y}, w.sad};
        } else {
          seeds_.push_back({{x, y}, w.sad});
        }
        std::push_heap(seeds_.begin(), seeds_.end(), better);
      }
    }
  } else {
    for (int y = valid_.y; y < valid_.y + valid_.height; y += ys) {
      for (int x = valid_.x; x < valid_.x + valid_.width; x += xs) {
        const uint32_t sad = sad_at(image, {x, y}, bank);
        if (sad <= threshold) seeds_.push_back({{x, y}, sad});
      }
    }
  }
  const size_t nseeds = std::min(seeds_.size(), nseeds_wanted);
  stats_.coarse = scorer_.evaluations();
  std::partial_sort(seeds_.begin(), seeds_.begin() + static_cast<ptrdiff_t>(nseeds), seeds_.end(), better);
  const bool sub = params.climb_vectors > 0;
  const net::SomBank& climb_bank = sub ? sub_bank(climb_bank_, bank, 0, 0, params.climb_vectors) : bank;
  for (size_t i = 0; i < nseeds; ++i) {
    if (cell(seeds_[i].p).pushed == generation_) continue;  // an earlier climb went through it
    // With the blurred grid (or a climb bank) the seed's own SAD is still to be scored (and climbs
    // start from any seed: the threshold applies to what they find).
    const cv::Point p = seeds_[i].p;
    const Scored seed = sub                      ? Scored{p, climb_sad_at(image, p, climb_bank)}
                        : params.coarse_blur > 0 ? Scored{p, sad_at(image, p, bank)}
                                                 : seeds_[i];
    tops_.push_back(climb(image, climb_bank, seed, sub));
  }
  // Tops found on the climb bank are ranked by their whole-bank SAD.
  if (sub)
    for (Scored& t : tops_) t.sad = sad_at(image, t.p, bank);
  stats_.climb = scorer_.evaluations() - stats_.coarse;
  const auto nrefine = std::min(tops_.size(), static_cast<size_t>(std::max(params.refine, 0)));
  std::partial_sort(tops_.begin(), tops_.begin() + static_cast<ptrdiff_t>(nrefine), tops_.end(), better);
  for (size_t i = 0; i < nrefine; ++i) {
    maxima_.push_back(tops_[i].p);
    refine_around(image, bank, tops_[i].p);
  }
  stats_.refine = scorer_.evaluations() - stats_.coarse - stats_.climb;
}

ExhaustiveScan::ExhaustiveScan(int w, int h, const kernels::Table& kernels) : scorer_(w, h, kernels) {}

ScanResult ExhaustiveScan::scan(const cv::Mat& image, const net::SomBank& recognizer,
                                double threshold_percent) {
  scorer_.check(image, recognizer, "exhaustive scan");
  scorer_.reset_evaluations();
  const cv::Rect valid = scorer_.centres(image.size());
  kernels::Winner best;
  cv::Point best_pos{-1, -1};
  if (!recognizer.empty()) {
    for (int y = valid.y; y < valid.y + valid.height; ++y) {
      for (int x = valid.x; x < valid.x + valid.width; ++x) {
        const kernels::Winner w = scorer_.score(image, {x, y}, recognizer);
        if (w.sad < best.sad) {
          best = w;
          best_pos = {x, y};
        }
      }
    }
  }
  const bool found = best.sad <= net::sad_for_confidence(threshold_percent, scorer_.length());
  return make_result(found, best_pos, best, scorer_.length(), scorer_.evaluations());
}

}  // namespace headtrack::scan
