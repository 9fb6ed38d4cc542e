// One network evaluation at one place of an image (thesis 5.2 (4) steps 2.2-2.3): gather the pixels of
// the ellipse inscribed in the w x h window at that place (kernels gather + ellipse_spans) and find the
// bank's winner by SAD. Positions are window centres: the window of centre (cx, cy) has its top-left
// pixel at (cx - w/2, cy - h/2), integer division, as the thesis places windows "around this centre
// pixel". The scorer counts its evaluations so scans can be compared by the work they do.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "headtrack/kernels/kernels.hpp"
#include "net/som_bank.hpp"

namespace headtrack::scan {

class WindowScorer {
 public:
  explicit WindowScorer(int w, int h, const kernels::Table& kernels = kernels::active());

  int width() const { return w_; }
  int height() const { return h_; }
  size_t length() const { return len_; }
  const kernels::Table& kernels() const { return *kernels_; }

  // The centres whose window lies inside an image of `size`: x in [w/2, cols - w + w/2], y likewise.
  // Empty when the image is smaller than the window.
  cv::Rect centres(cv::Size size) const;
  bool valid(cv::Size size, cv::Point centre) const { return centres(size).contains(centre); }

  // Copies the ellipse pixels of the window at `centre` (which must be valid) into out (length() bytes).
  void gather(const cv::Mat& image, cv::Point centre, uint8_t* out) const;

  // Gathers the window at `centre` (valid) and returns the bank's winner; counts one evaluation. The
  // gathered pixels stay in last_window() until the next call.
  kernels::Winner score(const cv::Mat& image, cv::Point centre, const net::SomBank& bank) {
    gather(image, centre, window_.data());
    ++evaluations_;
    return kernels_->bank_winner(window_.data(), view(bank), UINT32_MAX);
  }
  const uint8_t* last_window() const { return window_.data(); }

  // score() for a caller that only needs the winner when its SAD is under `bound` (the refinement asks
  // whether a window beats the best so far, the coarse grid whether it beats the worst seed kept, the
  // detector whether it beats the best centre). The same winner as score() (ties to the lowest index)
  // when that winner's SAD is under `bound`; otherwise {UINT32_MAX, bound}: a lower bound on the
  // winner's SAD. The kernel prunes against the bound from the first vector on (byte-sum bound, then
  // partial SADs chunk by chunk), so a window far worse than the bound reads a fraction of the bank.
  // Counts one evaluation.
  kernels::Winner score_below(const cv::Mat& image, cv::Point centre, const net::SomBank& bank,
                              uint32_t bound) {
    gather(image, centre, window_.data());
    ++evaluations_;
    return winner_below(window_.data(), bank, bound);
  }
  kernels::Winner winner_below(const uint8_t* query, const net::SomBank& bank, uint32_t bound) const;

  // The bank's view for the kernels: with its block sums (the default) or with its byte sums only.
  // The block bound pays where windows lie off the face (the detector's grid, whose windows mostly
  // miss the best so far); where windows are near the face in a bank of alike vectors (recognition's
  // climbs in the recognizer), checking it costs more than it saves (bench/RESULTS.md, issue 19).
  void use_block_sums(bool on) { block_sums_ = on; }
  kernels::BankView view(const net::SomBank& bank) const {
    kernels::BankView v = bank.view();
    if (!block_sums_) v.block_sums = nullptr;
    return v;
  }

  uint64_t evaluations() const { return evaluations_; }
  void reset_evaluations() { evaluations_ = 0; }

  // Throws std::invalid_argument unless `bank` holds vectors of this scorer's face size, and unless
  // `image` is 8-bit grayscale. Scans call it once per call, not per window.
  void check(const cv::Mat& image, const net::SomBank& bank, const char* who) const;

 private:
  int w_;
  int h_;
  std::vector<kernels::Span> spans_;
  size_t len_;
  const kernels::Table* kernels_;
  std::vector<uint8_t> window_;
  uint64_t evaluations_ = 0;
  bool block_sums_ = true;
};

// The outcome of a scan: the best window centre, its winner and confidence, and the evaluations spent.
struct ScanResult {
  bool found = false;           // the best window is at or under the threshold
  cv::Point position{-1, -1};   // window centre of the best window (when any window was evaluated)
  uint32_t sad = UINT32_MAX;    // its winner's SAD
  uint32_t index = UINT32_MAX;  // its winner's index in the bank
  double confidence = 100.0;    // the thesis's percentage, 0 % perfect
  uint64_t evaluations = 0;     // windows scored by this scan
};

}  // namespace headtrack::scan
