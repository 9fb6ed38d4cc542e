// The recognition scans of one image (one pyramid level of one camera).
//
// RecognitionScan is the thesis's seeded hill-climbing scan (5.2 (4)), in SAD terms (a lower SAD is a
// higher confidence). x_offset = w/10, y_offset = h/10 (at least 1), x_step = 3 x_offset,
// y_step = 3 y_offset. Its parts:
//   - coarse grid: centres every x_step, y_step from (w/2, h/2), each row from x = w/2 (the text says
//     "x = face_width" for the rows after the first, which would drop a column; we read it as w/2);
//   - climb from a seed: push the seed with save = its SAD; until the stack is empty, pop a centre and
//     look at its 8 neighbours x_offset, y_offset away; a neighbour at or under `save` is pushed and
//     becomes `save` (always uphill); every tested centre is flagged so it is never scored twice;
//   - local maxima: +-x_offset, +-y_offset pixel by pixel around each; the best window wins.
// Two orders of these parts (SeedOrder):
//   kThesis: exactly the thesis's steps 2.1-3.3. Grid centres in raster order; one at or under the
//     threshold seeds a climb at once; a centre that beats the best so far is marked a local maximum
//     and its SAD becomes the seed threshold ("use this max_confidence value as a new recognition
//     threshold"); all marked local maxima are searched pixel by pixel. On textured scenes this misses
//     the face whenever a region earlier in the raster looks better than the face's coarse samples,
//     whose centres can be x_step/2, y_step/2 off the face: they then never seed a climb (measured in
//     tests/scan: about half the frames).
//   kBestFirst (default; our change, to meet the goal of finding the exhaustive scan's best): the whole
//     coarse grid first; then climbs from the best `seed_fraction` of the grid centres (those at or
//     under the threshold), best first, skipping seeds an earlier climb went through (the face's own coarse
//     samples are often not the best ones, nor even coarse local minima, because a face's
//     SAD basin is narrower than the grid step, so the climbs must start from many of them); each climb's top
//     is a local maximum, and the `refine` best of them are searched pixel by pixel. A climb steps onto a
//     neighbour already scored (by the grid or another climb) using its stored SAD, so flags save evaluations
//     without blocking the way uphill.
// "Better" is strictly lower SAD throughout: of equal windows the first one scored is kept. The pixel
// searches skip centres already scored (their SAD is known and was compared with the best), so they
// cost nothing where the searches of two maxima overlap.
// Bounds (kBestFirst; our change, for speed, the scan's path unchanged): where only "better than x"
// matters an evaluation is scored against x as a bound (WindowScorer::score_below), which lets the bank
// search drop vectors early: a refinement window only matters under the best so far, a coarse centre
// only under the worst of the best seed_fraction kept so far. The climbs score in full (a climb's
// neighbour bounded at its save + 1 had to be scored again by later climbs with a higher save: slower
// in all). The positions, SADs and winners found are those of the unbounded scan.
// Climb bank (kBestFirst; our change, for speed): the climbs score against an even subsample of the
// recognizer (RecognitionParams::climb_vectors, 32 of 256 by default) with their own stored SADs; the
// tops they reach are ranked by their whole-bank SAD and refined with the whole bank.
// Flags are generation stamps (no clearing per scan); every buffer is sized at construction for the
// largest image, so a scan allocates nothing of its own unless it is given a larger image than
// announced or a new bank (whose blurred copy is built once). OpenCV's GaussianBlur of the coarse pass
// may take its own row buffers.
//
// ExhaustiveScan scores every valid centre in raster order and keeps the lowest SAD (the first on
// ties): the reference the seeded scan is measured against.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "headtrack/kernels/kernels.hpp"
#include "net/som_bank.hpp"
#include "scan/window_scorer.hpp"

namespace headtrack::scan {

class BackgroundTest;

// x_offset, y_offset of the thesis: w/10, h/10, at least 1.
inline int offset_x(int w) {
  return w / 10 > 0 ? w / 10 : 1;
}
inline int offset_y(int h) {
  return h / 10 > 0 ? h / 10 : 1;
}

enum class SeedOrder { kThesis, kBestFirst, kScreened };

// Where a kBestFirst scan's evaluations went (all zero for kThesis): the coarse grid, the climbs
// (their seeds included) and the pixel-by-pixel refinement.
struct ScanStats {
  uint64_t coarse = 0;
  uint64_t climb = 0;
  uint64_t refine = 0;
};

struct RecognitionParams {
  // The recognition threshold in the thesis's units (0 % perfect, 100 % accepts every window): only
  // windows at or under it can be found.
  double threshold_percent = 100.0;
  SeedOrder order = SeedOrder::kScreened;
  // kBestFirst: the share of the coarse grid's centres that seed climbs, best first (at least one).
  // Measured on the face scenes of tests/scan (320x240, 36x48 faces, a grid of 544 centres): 0.25
  // finds the exhaustive best in about 97 % of frames at about 30x fewer evaluations than the
  // exhaustive scan; 16 seeds (0.03) in about 75 %.
  double seed_fraction = 0.2;
  int refine = 4;  // kBestFirst: local maxima (climb tops) searched pixel by pixel, best first
  // kBestFirst: the coarse grid that ranks the seeds is scored on the image and the bank blurred by a
  // Gaussian of sigma coarse_blur * (x_offset, y_offset), which widens the face's basin to the grid
  // step; 0 ranks the seeds by their own SAD (then only seeds at or under the threshold climb).
  double coarse_blur = 1.0;
  // kBestFirst with coarse_blur > 0: the coarse grid ranks its centres against every k-th vector of
  // the blurred bank, about this many (0: all of them): ranking needs no exact winner, and the grid
  // is then 8x cheaper with a 256-vector bank. Measured in tests/scan (120 real-face frames): the same
  // hit rate as all 256 (100 %, seed 232358919).
  int coarse_vectors = 32;
  // kBestFirst: the climbs score against every k-th vector of the recognizer, about this many (0: all
  // of them); the climbs' tops are then scored against the whole bank, ranked, and the best `refine`
  // searched pixel by pixel with the whole bank, so the result is a whole-bank window. A climb only
  // needs the way uphill, which a subsample of a SOM map (its neighbours are alike) shows as well.
  // Measured in tests/scan (120 real-face frames, four seeds, same frames): 97.5-99.2 % hit rate
  // against 98.3-100 % with all 256, the same share on the target face within 0.8 points; the scans
  // of a recognition frame (bench_pipeline --scan-profile=320) about 1.9x cheaper.
  int climb_vectors = 32;
  // kBestFirst: score the yes/no evaluations against bounds (see above). false: every evaluation
  // scores the whole bank (the same result, more work: for tests and benchmarks to compare).
  bool bounded = true;
  // kScreened: the screening bank holds every k-th recognizer vector, about this many (0: all).
  int screen_vectors = 32;
  // kScreened: the screening grid's step in cells (a cell is w/8 x h/8 pixels): 0.5 screens every half
  // cell across and down.
  double screen_step = 0.5;
  // kScreened: the screening map's best local minima that go on to the descent on the screening
  // function, and of those the best that go on to the full-resolution descent.
  int screen_minima = 32;
  int screen_candidates = 4;
  // kScreened: the minima are ranked again by the climb bank's SAD at full resolution before the best
  // `screen_candidates` go on (false: by their screening score).
  bool screen_rank_full = true;
  // kScreened: each refined top first scores every centre within this share of x_offset, y_offset around
  // it (0: none), then descends pixel by pixel from the best.
  double refine_reach = 0;
  // kScreened: the refinement's descent starts with steps of this share of x_offset, y_offset (at least
  // a pixel), halved down to one pixel: the whole bank's SAD has local minima a pixel or two apart.
  double refine_step = 0.5;
  // kScreened: the tops refined with the whole bank, best first.
  int screen_refine = 1;
  // kScreened: a window centre to descend from as well, at full resolution (the tracker's last known
  // face: a user lost for a moment is usually still near it); (-1, -1) for none.
  cv::Point hint{-1, -1};
  // kScreened: the background test of this image (thesis 5.2 (6); the snapshot at this image's size), or
  // null. With it, a screening minimum or a climb's top that the test refuses (no recognizer vector
  // closer to the window than the snapshot's window at the same place) is dropped before it can take a
  // candidate's place: a background window that matches the recognizer better than the user's face
  // would otherwise be the scan's one answer, refused by the tracker, and the face never found.
  BackgroundTest* background = nullptr;
};

class RecognitionScan {
 public:
  // `max_image`: the largest image this scan will be given (the level-0 size).
  RecognitionScan(int w, int h, cv::Size max_image, const kernels::Table& kernels = kernels::active());

  // Scans `image` (CV_8UC1) with `recognizer` (of the scan's face size). Images smaller than the
  // window give found = false and 0 evaluations.
  ScanResult scan(const cv::Mat& image, const net::SomBank& recognizer, const RecognitionParams& params = {});

  // What the last scan did, for tests and for drawing the thesis's Figure 5.3: whether it scored the
  // window at `centre` (against the whole bank or the climb bank; screening windows do not count).
  bool tested(cv::Point centre) const;
  const std::vector<cv::Point>& local_maxima() const { return maxima_; }
  // kScreened: the screening's local minima after their descent, best first (centres and scores).
  std::vector<std::pair<cv::Point, uint32_t>> screen_minima() const {
    std::vector<std::pair<cv::Point, uint32_t>> out;
    for (const Scored& m : minima_) out.emplace_back(m.p, m.sad);
    return out;
  }
  const ScanStats& stats() const { return stats_; }

  int width() const { return scorer_.width(); }
  int height() const { return scorer_.height(); }

 private:
  struct Cell {
    uint32_t tested = 0;  // generation of the scan that scored this centre
    uint32_t pushed = 0;  // generation of the scan that pushed it on a climb's stack
    uint32_t sad = 0;     // the SAD when `exact`, else a lower bound on it
    bool exact = false;
    uint32_t climbed = 0;    // generation of the scan that scored it against the climb bank
    uint32_t climb_sad = 0;  // that SAD when `climb_exact`, else a lower bound on it
    bool climb_exact = false;
  };
  struct Scored {
    cv::Point p;
    uint32_t sad = 0;
  };

  void prepare(cv::Size size);
  Cell& cell(cv::Point p) { return cells_[static_cast<size_t>(p.y) * cols_ + static_cast<size_t>(p.x)]; }
  const Cell& cell(cv::Point p) const {
    return cells_[static_cast<size_t>(p.y) * cols_ + static_cast<size_t>(p.x)];
  }
  // The SAD at p when it is under `bound`, else a value at or over `bound` (a lower bound): scored
  // (and flagged) the first time, read back after unless only a lower bound under `bound` is known.
  uint32_t sad_at(const cv::Mat& image, cv::Point p, const net::SomBank& bank, uint32_t bound = UINT32_MAX);
  void scan_thesis(const cv::Mat& image, const net::SomBank& bank, uint32_t threshold);
  // Every k-th vector of `bank` (about `vectors`), blurred by (sx, sy) when sx > 0; built once per bank.
  struct SubBank {
    std::unique_ptr<net::SomBank> bank;
    uint64_t fingerprint = 0;
    double sx = 0, sy = 0;
    int vectors = 0;
  };
  const net::SomBank& sub_bank(SubBank& cache, const net::SomBank& bank, double sx, double sy, int vectors);
  // The climb bank's SAD at p under `bound` (else a lower bound at or over it), as sad_at().
  uint32_t climb_sad_at(const cv::Mat& image, cv::Point p, const net::SomBank& climb_bank,
                        uint32_t bound = UINT32_MAX);
  void scan_best_first(const cv::Mat& image, const net::SomBank& bank, uint32_t threshold,
                       const RecognitionParams& p);
  void scan_screened(const cv::Mat& image, const net::SomBank& bank, const RecognitionParams& p);
  cv::Mat bg_box_;                      // the box means of the background snapshot last given
  const uint8_t* bg_box_of_ = nullptr;  // that snapshot's pixels
  // The screening bank (cell means of every k-th vector, in the screen layout), built once per bank.
  struct ScreenBank {
    std::vector<uint8_t> layout;
    size_t groups = 0;
    uint64_t fingerprint = 0;
    int vectors = -1;
  };
  const ScreenBank& screen_bank(const net::SomBank& bank, int vectors);
  // The screening score of the window whose top-left pixel is tl (inside the image), from the phase
  // images of the current scan.
  uint16_t screen_at(cv::Point tl);
  // The screening score of the window at tl against the background snapshot's cell means at the same
  // place (bg_box_, of params.background's snapshot): the background test at the screen's resolution.
  uint32_t background_screen_at(cv::Point tl) const;
  // Moves from `p` to the best 8-neighbour `step` pixels away while one is better, the step halved down
  // to 1 pixel; `score(q, bound)` is the function descended (screening or a bank's SAD), exact under
  // `bound` (the value to beat) and at or over it otherwise. Returns where it stops.
  template <class Score>
  Scored descend(Scored p, cv::Point step, Score&& score);
  // Climbs from `seed` (already scored); returns the climb's top.
  Scored climb(const cv::Mat& image, const net::SomBank& bank, Scored seed, bool sub);
  void refine_around(const cv::Mat& image, const net::SomBank& bank, cv::Point m);
  // `bound`, or no bound when the scan is unbounded.
  uint32_t bound(uint32_t b) const { return bounded_ ? b : UINT32_MAX; }

  WindowScorer scorer_;
  std::vector<Cell> cells_;
  uint32_t generation_ = 0;
  size_t cols_ = 0;
  cv::Size size_;
  cv::Rect valid_;
  int xo_ = 1, yo_ = 1;
  std::vector<cv::Point> stack_;
  std::vector<cv::Point> maxima_;
  std::vector<Scored> seeds_;
  std::vector<Scored> tops_;
  // The blurred image and bank of the coarse grid (kBestFirst with coarse_blur > 0).
  cv::Mat blurred_;
  SubBank coarse_bank_, climb_bank_;
  // kScreened: the 8 x 8 cell grid of the window (cell size, offset of the grid in the window, the cells
  // wholly inside the ellipse as a 0xFF/0 mask), the box-mean image and its phase images: phase a (0 <=
  // a < cell width) holds the box means of the columns a, a + cx, a + 2 cx, ... of every row.
  cv::Size cell_;
  cv::Point cell_origin_;
  std::array<uint8_t, kernels::kScreenBytes> cell_mask_{};
  ScreenBank screen_bank_;
  cv::Mat box_;
  std::vector<cv::Mat> phase_;
  std::vector<uint16_t> screen_;  // the screening map, grid rows x grid columns
  std::vector<uint16_t> run_;     // one kernel run's scores
  std::vector<Scored> minima_;
  std::vector<uint32_t> kept_;
  ScanStats stats_;
  bool bounded_ = false;  // this scan's RecognitionParams::bounded (kBestFirst)
  // The best of the current scan.
  cv::Point best_pos_;
  kernels::Winner best_;
};

class ExhaustiveScan {
 public:
  ExhaustiveScan(int w, int h, const kernels::Table& kernels = kernels::active());
  ScanResult scan(const cv::Mat& image, const net::SomBank& recognizer, double threshold_percent = 100.0);

 private:
  WindowScorer scorer_;
};

}  // namespace headtrack::scan
