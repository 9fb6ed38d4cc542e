// A SOM bank (thesis 5.2 (5), (8), (9)): `count` weight vectors of the pixels inside the ellipse
// inscribed in the trained face window w x h (kernels::ellipse_spans order). The recognizer has 256 of
// them, the detector 64, the tracker 8; a training set (thesis 5.2.2, the "training NN" of 512) is held
// in the same type. Winner-take-all by SAD through kernels::Table::bank_winner, with each vector's byte
// sum and block sums kept for the kernel's exact lower bounds.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "headtrack/kernels/ellipse.hpp"
#include "headtrack/kernels/kernels.hpp"

namespace headtrack::net {

// The thesis's confidence (5.2 (3) and the SAD paragraph of 5.2 (11)): SAD / (pixels * 255) * 100 %,
// 0 % a perfect match, 100 % the worst possible.
double confidence_percent(uint32_t sad, size_t pixels);

// The largest SAD whose confidence is at most `percent` (clamped to [0, 100]): the threshold in the
// units the scans compare.
uint32_t sad_for_confidence(double percent, size_t pixels);

class SomBank {
 public:
  // An empty bank for a w x h face window (w, h >= 1); `reserve` vectors of room.
  SomBank(int w, int h, size_t reserve = 0);

  // A bank of `data.size() / length()` vectors laid end to end; data.size() must be a multiple of the
  // ellipse length of w x h (std::invalid_argument otherwise).
  SomBank(int w, int h, std::vector<uint8_t> data);

  int width() const { return w_; }
  int height() const { return h_; }
  // Pixels inside the ellipse: the length of every vector.
  size_t length() const { return len_; }
  size_t count() const { return sums_.size(); }
  bool empty() const { return sums_.empty(); }
  const std::vector<kernels::Span>& spans() const { return spans_; }

  const uint8_t* vector(size_t i) const { return data_.data() + i * len_; }
  uint32_t sum(size_t i) const { return sums_[i]; }
  const std::vector<uint8_t>& data() const { return data_; }

  // Appends a copy of `v` (length() bytes). Allocates when the reserved room is used up: for building
  // banks and training sets, not for the per-frame path.
  void push_back(const uint8_t* v);
  // Replaces vector i with `v` (length() bytes) and updates its sum.
  void set(size_t i, const uint8_t* v);
  // Rewrites vector i in place: write(uint8_t* out) fills its length() bytes and returns their sum
  // (for training loops that produce the bytes and their sum in one pass, without set()'s copy).
  template <class Write>
  void rewrite(size_t i, Write&& write) {
    sums_[i] = write(data_.data() + i * len_);
    update_blocks(i);
  }

  // The view the kernels take, with the byte sums and block sums. Valid until the bank is next modified.
  kernels::BankView view() const {
    return {data_.data(), count(), len_, len_, sums_.data(), block_sums_.data()};
  }

  // The closest vector by SAD (lowest index on ties); {UINT32_MAX, UINT32_MAX} for an empty bank.
  kernels::Winner winner(const uint8_t* query, const kernels::Table& k = kernels::active()) const {
    return k.bank_winner(query, view(), UINT32_MAX);
  }

  double confidence(uint32_t sad) const { return confidence_percent(sad, len_); }

  friend bool operator==(const SomBank& a, const SomBank& b) {
    return a.w_ == b.w_ && a.h_ == b.h_ && a.data_ == b.data_;
  }

 private:
  int w_;
  int h_;
  std::vector<kernels::Span> spans_;
  size_t len_;
  std::vector<uint8_t> data_;
  std::vector<uint32_t> sums_;
  // kernels::sum_blocks(len_) block sums per vector (kernels::BankView::block_sums).
  size_t blocks_ = kernels::sum_blocks(len_);
  std::vector<uint16_t> block_sums_;

  void update_blocks(size_t i);
};

}  // namespace headtrack::net
