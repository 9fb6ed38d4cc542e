#include "scan/recognition_scan.hpp"

#include "scan/background_test.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "headtrack/kernels/ellipse.hpp"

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
  scorer_.use_block_sums(false);  // the recognizer's climbs: the byte sums pay, the block sums do not
  prepare(max_image);
  // The screening cells: an 8 x 8 grid of w/8 x h/8 cells centred in the window; a cell counts only
  // when every one of its pixels is inside the ellipse (so its mean compares like with like).
  cell_ = {std::max(1, w / 8), std::max(1, h / 8)};
  cell_origin_ = {(w - 8 * cell_.width) / 2, (h - 8 * cell_.height) / 2};
  cv::Mat inside(h, w, CV_8UC1, cv::Scalar(0));
  for (const kernels::Span& sp : kernels::ellipse_spans(w, h))
    inside(cv::Rect(sp.x, sp.y, sp.len, 1)).setTo(1);
  for (int j = 0; j < 8; ++j) {
    for (int i = 0; i < 8; ++i) {
      const cv::Rect c(cell_origin_.x + i * cell_.width, cell_origin_.y + j * cell_.height, cell_.width,
                       cell_.height);
      const int k = 8 * j + i;
      cell_mask_[static_cast<size_t>(k)] = cv::countNonZero(inside(c)) == c.area() ? 0xff : 0;
    }
  }
  phase_.resize(static_cast<size_t>(cell_.width));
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
    minima_.reserve(n);
    screen_.reserve(n);
    run_.reserve(static_cast<size_t>(size.width));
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
  return valid_.contains(centre) &&
         (cell(centre).tested == generation_ || cell(centre).climbed == generation_);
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
  bounded_ = params.order != SeedOrder::kThesis && params.bounded;
  scorer_.reset_evaluations();
  if (valid_.empty() || recognizer.empty()) return {};

  const uint32_t threshold = net::sad_for_confidence(params.threshold_percent, scorer_.length());
  if (params.order == SeedOrder::kThesis) {
    scan_thesis(image, recognizer, threshold);
  } else if (params.order == SeedOrder::kScreened) {
    scan_screened(image, recognizer, params);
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

uint32_t RecognitionScan::climb_sad_at(const cv::Mat& image, cv::Point p, const net::SomBank& climb_bank,
                                       uint32_t bound) {
  Cell& c = cell(p);
  if (c.climbed == generation_ && (c.climb_exact || c.climb_sad >= bound)) return c.climb_sad;
  const kernels::Winner w = scorer_.score_below(image, p, climb_bank, bound);
  c.climbed = generation_;
  c.climb_sad = w.sad;
  c.climb_exact = w.index != UINT32_MAX;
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

const RecognitionScan::ScreenBank& RecognitionScan::screen_bank(const net::SomBank& bank, int vectors) {
  uint64_t fp = reinterpret_cast<uintptr_t>(bank.data().data()) ^ (bank.count() << 48);
  for (size_t i = 0; i < bank.count(); ++i) fp = fp * 0x100000001B3ull ^ bank.sum(i);
  if (screen_bank_.fingerprint == fp && screen_bank_.vectors == vectors && !screen_bank_.layout.empty())
    return screen_bank_;
  const size_t step = vectors > 0 ? std::max<size_t>(1, (bank.count() + static_cast<size_t>(vectors) - 1) /
                                                            static_cast<size_t>(vectors))
                                  : 1;
  const int w = bank.width(), h = bank.height();
  std::vector<uint8_t> cells;
  cv::Mat tile(h, w, CV_8UC1, cv::Scalar(0));
  for (size_t k = 0; k < bank.count(); k += step) {
    const uint8_t* src = bank.vector(k);
    for (const kernels::Span& sp : bank.spans()) {
      std::copy(src, src + sp.len, tile.ptr(sp.y) + sp.x);
      src += sp.len;
    }
    for (int j = 0; j < 8; ++j) {
      for (int i = 0; i < 8; ++i) {
        const int cell_index = 8 * j + i;
        const auto c = static_cast<size_t>(cell_index);
        if (cell_mask_[c] == 0) {
          cells.push_back(0);
          continue;
        }
        uint32_t sum = 0;
        for (int y = 0; y < cell_.height; ++y) {
          const uint8_t* row =
              tile.ptr(cell_origin_.y + j * cell_.height + y) + cell_origin_.x + i * cell_.width;
          for (int x = 0; x < cell_.width; ++x) sum += row[x];
        }
        const auto n = static_cast<uint32_t>(cell_.area());
        cells.push_back(static_cast<uint8_t>((sum + n / 2) / n));
      }
    }
  }
  const size_t count = cells.size() / kernels::kScreenBytes;
  screen_bank_.layout.assign(kernels::screen_groups(count) * kernels::kScreenGroupBytes, 0);
  screen_bank_.groups =
      count == 0 ? 0 : kernels::screen_layout(cells.data(), count, screen_bank_.layout.data());
  screen_bank_.fingerprint = fp;
  screen_bank_.vectors = vectors;
  return screen_bank_;
}

uint16_t RecognitionScan::screen_at(cv::Point tl) {
  // The window's 8 x 8 cell means straight from the box-mean image (the phase images hold only the
  // grid's phases).
  uint8_t cells[kernels::kScreenBytes];
  const uint8_t* rows[8];
  for (int j = 0; j < 8; ++j) {
    const uint8_t* src = box_.ptr(tl.y + cell_origin_.y + j * cell_.height) + tl.x + cell_origin_.x;
    for (int i = 0; i < 8; ++i) cells[8 * j + i] = src[i * cell_.width];
    rows[j] = cells + 8 * j;
  }
  uint16_t out = 0;
  scorer_.kernels().screen_row(rows, 1, cell_mask_.data(), screen_bank_.layout.data(), screen_bank_.groups,
                               &out);
  return out;
}

uint32_t RecognitionScan::background_screen_at(cv::Point tl) const {
  uint32_t s = 0;
  for (int j = 0; j < 8; ++j) {
    const int y = tl.y + cell_origin_.y + j * cell_.height, x = tl.x + cell_origin_.x;
    const uint8_t* a = box_.ptr(y) + x;
    const uint8_t* b = bg_box_.ptr(y) + x;
    for (int i = 0; i < 8; ++i) {
      if (cell_mask_[static_cast<size_t>(8 * j + i)] == 0) continue;
      s += static_cast<uint32_t>(std::abs(int{a[i * cell_.width]} - int{b[i * cell_.width]}));
    }
  }
  return s;
}

template <class Score>
RecognitionScan::Scored RecognitionScan::descend(Scored p, cv::Point step, Score&& score) {
  for (;;) {
    for (;;) {
      Scored best = p;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (dx == 0 && dy == 0) continue;
          const cv::Point q{p.p.x + dx * step.x, p.p.y + dy * step.y};
          if (!valid_.contains(q)) continue;
          const uint32_t v = score(q, best.sad);
          if (v < best.sad) best = {q, v};
        }
      }
      if (best.p == p.p) break;
      p = best;
    }
    if (step.x == 1 && step.y == 1) return p;
    step = {std::max(1, step.x / 2), std::max(1, step.y / 2)};
  }
}

void RecognitionScan::scan_screened(const cv::Mat& image, const net::SomBank& bank,
                                    const RecognitionParams& params) {
  const int w = scorer_.width(), h = scorer_.height();
  const ScreenBank& sb = screen_bank(bank, params.screen_vectors);
  // The box means (cell-sized boxes anchored at their top-left pixel).
  cv::blur(image, box_, cell_, cv::Point(0, 0), cv::BORDER_REPLICATE);
  if (params.background != nullptr) {
    const cv::Mat& snap = params.background->snapshot();
    if (snap.size() != image.size())
      throw std::invalid_argument("recognition scan: the background snapshot is not of the image's size");
    if (bg_box_of_ != snap.data || bg_box_.size() != snap.size()) {
      cv::blur(snap, bg_box_, cell_, cv::Point(0, 0), cv::BORDER_REPLICATE);
      bg_box_of_ = snap.data;
    }
  }
  const int cw = cell_.width;
  // The screening grid: window top-lefts every step cells, as phases of the cell width across (so each
  // row of one phase is one run of the kernel) and every step cells down.
  const int phases =
      std::clamp(static_cast<int>(std::lround(1.0 / std::max(params.screen_step, 1e-3))), 1, cw);
  const int gy = std::max(1, static_cast<int>(std::lround(params.screen_step * cell_.height)));
  const int last_x = image.cols - w, last_y = image.rows - h;
  const int ox = cell_origin_.x;
  // Grid columns in x order: column c = i * phases + p is the window of phase p and cell index i.
  std::array<int, 64> phase_of{};
  for (int p = 0; p < phases; ++p)
    phase_of[static_cast<size_t>(p)] = static_cast<int>(std::lround(p * cw / double(phases)));
  // The phase images of the grid: phase a holds the box means of the columns a, a + cw, a + 2 cw, ...
  for (int p = 0; p < phases; ++p) {
    const int a = phase_of[static_cast<size_t>(p)];
    cv::Mat& ph = phase_[static_cast<size_t>(a)];
    const int cols = (image.cols - a + cw - 1) / cw;
    ph.create(image.rows, cols, CV_8UC1);
    for (int y = 0; y < image.rows; ++y) {
      const uint8_t* src = box_.ptr(y) + a;
      uint8_t* dst = ph.ptr(y);
      for (int i = 0; i < cols; ++i) dst[i] = src[i * cw];
    }
  }
  const int cells_across = (last_x + ox) / cw + 1;
  const int ncols = cells_across * phases, nrows = last_y / gy + 1;
  screen_.assign(static_cast<size_t>(ncols) * static_cast<size_t>(nrows), UINT16_MAX);
  const auto tl_x = [&](int col) {
    return (col / phases) * cw + phase_of[static_cast<size_t>(col % phases)] - ox;
  };
  if (run_.size() < static_cast<size_t>(cells_across)) run_.resize(static_cast<size_t>(cells_across));
  for (int r = 0; r < nrows; ++r) {
    const int y = r * gy;
    for (int p = 0; p < phases; ++p) {
      const int a = phase_of[static_cast<size_t>(p)];
      // Cell index i is the window at x = i * cw + a - ox: valid for 0 <= x <= last_x.
      const int i0 = std::max(0, (ox - a + cw - 1) / cw);
      const int i1 = (last_x + ox - a) / cw;
      if (i1 < i0) continue;
      const cv::Mat& ph = phase_[static_cast<size_t>(a)];
      const uint8_t* rows[8];
      for (int j = 0; j < 8; ++j) rows[j] = ph.ptr(y + cell_origin_.y + j * cell_.height) + i0;
      const int n = i1 - i0 + 1;
      scorer_.kernels().screen_row(rows, static_cast<size_t>(n), cell_mask_.data(), sb.layout.data(),
                                   sb.groups, run_.data());
      for (int i = i0; i <= i1; ++i)
        screen_[static_cast<size_t>(r) * ncols + static_cast<size_t>(i * phases + p)] =
            run_[static_cast<size_t>(i - i0)];
    }
  }
  stats_.coarse = static_cast<uint64_t>(ncols) * static_cast<uint64_t>(nrows);
  // Its local minima (8 neighbours; of equal ones the first in raster order), best first.
  minima_.clear();
  const auto at = [&](int r, int c) {
    return screen_[static_cast<size_t>(r) * ncols + static_cast<size_t>(c)];
  };
  for (int r = 0; r < nrows; ++r) {
    for (int c = 0; c < ncols; ++c) {
      const uint16_t v = at(r, c);
      if (v == UINT16_MAX || tl_x(c) < 0 || tl_x(c) > last_x) continue;
      bool minimum = true;
      for (int dr = -1; dr <= 1 && minimum; ++dr) {
        for (int dc = -1; dc <= 1; ++dc) {
          const int rr = r + dr, cc = c + dc;
          if ((dr == 0 && dc == 0) || rr < 0 || cc < 0 || rr >= nrows || cc >= ncols) continue;
          const uint16_t u = at(rr, cc);
          const bool before = dr < 0 || (dr == 0 && dc < 0);
          if (u < v || (u == v && before)) {
            minimum = false;
            break;
          }
        }
      }
      // With a background snapshot, a minimum no closer to the screening bank than to the snapshot at
      // the same place is background: it does not take a place among the best minima.
      if (minimum && params.background != nullptr && background_screen_at({tl_x(c), r * gy}) <= v)
        minimum = false;
      if (minimum) minima_.push_back({{tl_x(c) + w / 2, r * gy + h / 2}, v});
    }
  }
  const auto better = [](const Scored& a, const Scored& b) {
    if (a.sad != b.sad) return a.sad < b.sad;
    return a.p.y != b.p.y ? a.p.y < b.p.y : a.p.x < b.p.x;
  };
  const size_t nmin = std::min(minima_.size(), static_cast<size_t>(std::max(1, params.screen_minima)));
  std::partial_sort(minima_.begin(), minima_.begin() + static_cast<ptrdiff_t>(nmin), minima_.end(), better);
  minima_.resize(nmin);
  // Each down to the screening function's own local minimum, pixel by pixel.
  const cv::Point half(w / 2, h / 2);
  const cv::Point grid_step(std::max(1, cw / phases), gy);
  for (Scored& m : minima_) {
    m = descend(m, {std::max(1, grid_step.x / 2), std::max(1, grid_step.y / 2)},
                [&](cv::Point q, uint32_t) { return uint32_t{screen_at(q - half)}; });
  }
  std::sort(minima_.begin(), minima_.end(), better);
  minima_.erase(std::unique(minima_.begin(), minima_.end(),
                            [](const Scored& a, const Scored& b) { return a.p == b.p; }),
                minima_.end());
  // The best few at full resolution: a descent on the climb bank from steps of w/10, h/10, its end
  // scored with the whole bank; the best `refine` of those descend again on the whole bank.
  const bool sub = params.climb_vectors > 0;
  const net::SomBank& climb_bank = sub ? sub_bank(climb_bank_, bank, 0, 0, params.climb_vectors) : bank;
  const uint64_t before_climbs = scorer_.evaluations();
  size_t ncand = std::min(minima_.size(), static_cast<size_t>(std::max(1, params.screen_candidates)));
  const auto climb_score = [&](cv::Point q, uint32_t b) {
    return sub ? climb_sad_at(image, q, climb_bank, bound(b)) : sad_at(image, q, bank, bound(b));
  };
  const auto exact = [&](cv::Point q) { return sub ? cell(q).climb_exact : cell(q).exact; };
  // The background test on a window whose climb-bank SAD is `climb` (the climb bank is a subset of the
  // bank, so the bank's SAD is at most that): refused when no vector is closer than the snapshot.
  const auto background = [&](cv::Point q, uint32_t climb) {
    if (params.background == nullptr) return false;
    const uint32_t bg = params.background->background_sad(image, q);
    return climb >= bg && scorer_.score_below(image, q, bank, bg).index == UINT32_MAX;
  };
  if (params.screen_rank_full) {
    // Ranked again at full resolution by the climb bank's SAD at each minimum. Only the best ncand
    // matter: each is scored against the ncand-th best so far (+ 1, so that ties come out exact and go
    // by place); one left at a lower bound is out.
    std::vector<uint32_t>& kept = kept_;
    kept.clear();
    for (Scored& m : minima_) {
      const uint32_t b = kept.size() < ncand ? UINT32_MAX : kept.back() + 1;
      m.sad = climb_score(m.p, b);
      if (!exact(m.p) || background(m.p, m.sad)) {
        m.sad = UINT32_MAX;
        continue;
      }
      kept.insert(std::upper_bound(kept.begin(), kept.end(), m.sad), m.sad);
      if (kept.size() > ncand) kept.pop_back();
    }
    std::sort(minima_.begin(), minima_.end(), better);
    if (params.background != nullptr) {  // the refused ones (and those out) are last
      const auto out =
          std::find_if(minima_.begin(), minima_.end(), [](const Scored& m) { return m.sad == UINT32_MAX; });
      ncand = std::min(ncand, static_cast<size_t>(out - minima_.begin()));
    }
  }
  if (valid_.contains(params.hint)) {
    minima_.insert(minima_.begin() + static_cast<ptrdiff_t>(ncand), Scored{params.hint, 0});
    ++ncand;
  }
  for (size_t i = 0; i < ncand; ++i) {
    // A descent only asks whether a neighbour beats the current window: scored against it as a bound.
    tops_.push_back(descend({minima_[i].p, climb_score(minima_[i].p, UINT32_MAX)}, {xo_, yo_}, climb_score));
  }
  if (params.background != nullptr) {
    tops_.erase(
        std::remove_if(tops_.begin(), tops_.end(), [&](const Scored& t) { return background(t.p, t.sad); }),
        tops_.end());
  }
  // The tops by the climb bank's SAD; each scored with the whole bank only as far as it could beat the
  // best so far (a top that cannot is left at a lower bound and not refined).
  std::sort(tops_.begin(), tops_.end(), better);
  for (Scored& t : tops_) {
    t.sad = sad_at(image, t.p, bank, bound(best_.sad));
    if (!cell(t.p).exact) t.sad = UINT32_MAX;  // no better than the best: refined last, if at all
  }
  stats_.climb = scorer_.evaluations() - before_climbs;
  const auto nrefine = std::min(tops_.size(), static_cast<size_t>(std::max(params.screen_refine, 0)));
  std::partial_sort(tops_.begin(), tops_.begin() + static_cast<ptrdiff_t>(nrefine), tops_.end(), better);
  const cv::Point reach(
      params.refine_reach > 0 ? std::max(1, static_cast<int>(std::lround(params.refine_reach * xo_))) : 0,
      params.refine_reach > 0 ? std::max(1, static_cast<int>(std::lround(params.refine_reach * yo_))) : 0);
  for (size_t i = 0; i < nrefine; ++i) {
    maxima_.push_back(tops_[i].p);
    // Every centre within `reach` (the whole bank's best need not be where the climb bank's is), then a
    // descent from the best of them; only a window better than the best so far matters: scored against
    // it as a bound.
    Scored from = tops_[i];
    for (int dy = -reach.y; dy <= reach.y; ++dy) {
      for (int dx = -reach.x; dx <= reach.x; ++dx) {
        const cv::Point q{tops_[i].p.x + dx, tops_[i].p.y + dy};
        if (!valid_.contains(q)) continue;
        const uint32_t v = sad_at(image, q, bank, bound(from.sad));
        if (v < from.sad) from = {q, v};
      }
    }
    const cv::Point step(std::max(1, static_cast<int>(std::lround(params.refine_step * xo_))),
                         std::max(1, static_cast<int>(std::lround(params.refine_step * yo_))));
    descend(from, step, [&](cv::Point q, uint32_t b) { return sad_at(image, q, bank, bound(b)); });
  }
  stats_.refine = scorer_.evaluations() - before_climbs - stats_.climb;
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
        // Only a window strictly under the best so far matters (the first in raster order wins ties):
        // the kernel prunes against it, and gives the same winner as scoring the whole bank.
        const kernels::Winner w = scorer_.score_below(image, {x, y}, recognizer, best.sad);
        if (w.index != UINT32_MAX) {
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
