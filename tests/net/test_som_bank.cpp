// SomBank: the winner through every kernel level equals a brute-force search, and the confidence formula.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "headtrack/kernels/cpu.hpp"
#include "net/som_bank.hpp"
#include "support/test_support.hpp"

namespace headtrack::net {
namespace {

kernels::Winner brute_force(const SomBank& bank, const uint8_t* q) {
  kernels::Winner best;
  for (size_t i = 0; i < bank.count(); ++i) {
    uint32_t s = 0;
    for (size_t j = 0; j < bank.length(); ++j)
      s += static_cast<uint32_t>(std::abs(int{q[j]} - int{bank.vector(i)[j]}));
    if (s < best.sad) best = {static_cast<uint32_t>(i), s};
  }
  return best;
}

TEST(SomBank, LengthIsTheEllipsePixels) {
  SomBank bank(48, 80);
  EXPECT_EQ(bank.length(), kernels::span_pixels(kernels::ellipse_spans(48, 80)));
  EXPECT_GT(bank.length(), 48u * 80u * 3 / 4);  // pi/4 of the window, about
  EXPECT_LT(bank.length(), 48u * 80u * 4 / 5);
  EXPECT_THROW(SomBank(0, 10), std::invalid_argument);
  EXPECT_THROW(SomBank(10, 10, std::vector<uint8_t>(bank.length() + 1)), std::invalid_argument);
}

TEST(SomBank, SumsFollowTheVectors) {
  std::mt19937_64 rng(test::seed());
  SomBank bank(20, 24);
  std::vector<uint8_t> v(bank.length());
  for (int k = 0; k < 5; ++k) {
    for (auto& b : v) b = static_cast<uint8_t>(rng());
    bank.push_back(v.data());
  }
  for (auto& b : v) b = 7;
  bank.set(2, v.data());
  for (size_t i = 0; i < bank.count(); ++i)
    EXPECT_EQ(bank.sum(i), kernels::byte_sum(bank.vector(i), bank.length()));
  EXPECT_EQ(bank.sum(2), 7u * bank.length());
  bank.rewrite(4, [&](uint8_t* bytes) {
    uint32_t s = 0;
    for (size_t j = 0; j < bank.length(); ++j) s += bytes[j] = static_cast<uint8_t>(j);
    return s;
  });
  SomBank copy(20, 24, bank.data());
  EXPECT_EQ(copy, bank);
  // The block sums the kernels bound SADs with follow every kind of change, and a bank built from bytes.
  const size_t nb = kernels::sum_blocks(bank.length());
  std::vector<uint16_t> want(nb);
  for (const SomBank* b : {&bank, &copy}) {
    const kernels::BankView view = b->view();
    ASSERT_NE(view.block_sums, nullptr);
    for (size_t i = 0; i < b->count(); ++i) {
      std::fill(want.begin(), want.end(), uint16_t{0});
      for (size_t j = 0; j < b->length(); ++j)
        want[j / kernels::kSumBlock] = static_cast<uint16_t>(want[j / kernels::kSumBlock] + b->vector(i)[j]);
      EXPECT_TRUE(std::equal(want.begin(), want.end(), view.block_sums + i * nb)) << "vector " << i;
    }
  }
}

// Banks built like real ones: vectors near each other (a smooth family), queries near some of them,
// duplicates to exercise the tie rule, the extreme vectors for overflow.
TEST(SomBank, WinnerEqualsBruteForceAtEveryLevel) {
  std::mt19937_64 rng(test::seed());
  for (const auto& [w, h, count] : {std::tuple{48, 80, 256}, std::tuple{36, 48, 64}, std::tuple{7, 9, 8}}) {
    SomBank bank(w, h);
    const size_t len = bank.length();
    std::vector<uint8_t> base(len), v(len), q(len);
    for (auto& b : base) b = static_cast<uint8_t>(rng());
    for (int i = 0; i < count; ++i) {
      if (i % 17 == 5 && i > 0) {
        bank.push_back(bank.vector(static_cast<size_t>(i) - 1));  // an exact duplicate: ties
        continue;
      }
      const int spread = 1 + static_cast<int>(rng() % 60);
      for (size_t j = 0; j < len; ++j) {
        const int d = static_cast<int>(rng() % (2 * spread + 1)) - spread;
        v[j] = static_cast<uint8_t>(std::clamp(int{base[j]} + d, 0, 255));
      }
      if (i == 3) std::fill(v.begin(), v.end(), 255);
      if (i == 4) std::fill(v.begin(), v.end(), 0);
      bank.push_back(v.data());
    }
    for (int t = 0; t < 200; ++t) {
      const size_t near = rng() % bank.count();
      const int noise = static_cast<int>(rng() % 40);
      for (size_t j = 0; j < len; ++j) {
        const int d = noise == 0 ? 0 : static_cast<int>(rng() % (2 * noise + 1)) - noise;
        q[j] = static_cast<uint8_t>(std::clamp(int{bank.vector(near)[j]} + d, 0, 255));
      }
      if (t == 0) std::fill(q.begin(), q.end(), 0);
      const kernels::Winner want = brute_force(bank, q.data());
      for (kernels::CpuLevel level : kernels::kAllLevels) {
        const kernels::Winner got = bank.winner(q.data(), kernels::table_for(level));
        ASSERT_EQ(got, want) << "level " << kernels::level_name(level) << " bank " << w << "x" << h << "x"
                             << count << " query " << t;
      }
    }
  }
}

TEST(SomBank, EmptyBankHasNoWinner) {
  SomBank bank(10, 12);
  std::vector<uint8_t> q(bank.length(), 3);
  EXPECT_EQ(bank.winner(q.data()).index, UINT32_MAX);
}

TEST(Confidence, IsSadOverPixelsTimes255InPercent) {
  EXPECT_DOUBLE_EQ(confidence_percent(0, 1000), 0.0);
  EXPECT_DOUBLE_EQ(confidence_percent(255000, 1000), 100.0);
  EXPECT_DOUBLE_EQ(confidence_percent(127500, 1000), 50.0);
  EXPECT_DOUBLE_EQ(confidence_percent(2550, 1000), 1.0);
  SomBank bank(48, 80);
  EXPECT_DOUBLE_EQ(bank.confidence(static_cast<uint32_t>(bank.length()) * 51), 20.0);
  // A perfect match of a real vector is 0 %, the worst (all 0 against all 255) 100 %.
  std::vector<uint8_t> zeros(bank.length(), 0), full(bank.length(), 255);
  bank.push_back(full.data());
  EXPECT_DOUBLE_EQ(bank.confidence(bank.winner(full.data()).sad), 0.0);
  EXPECT_DOUBLE_EQ(bank.confidence(bank.winner(zeros.data()).sad), 100.0);
}

TEST(Confidence, ThresholdInSadUnits) {
  const size_t n = 3000;
  EXPECT_EQ(sad_for_confidence(0.0, n), 0u);
  EXPECT_EQ(sad_for_confidence(100.0, n), 255u * n);
  EXPECT_EQ(sad_for_confidence(150.0, n), 255u * n);
  EXPECT_EQ(sad_for_confidence(-3.0, n), 0u);
  for (uint32_t s = 0; s < 255u * n; s += 997) {
    EXPECT_EQ(sad_for_confidence(confidence_percent(s, n), n), s);  // a printed confidence admits its SAD
    EXPECT_LE(confidence_percent(sad_for_confidence(12.5, n), n), 12.5);
  }
}

}  // namespace
}  // namespace headtrack::net
