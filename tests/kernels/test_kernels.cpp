// checkasm-style tests: every variant of every kernel against the scalar reference (and the reference
// against brute force), on random data and on the worst cases: all-255 against all-0, checkerboards, the
// lengths around every vector width, face sizes, every misalignment 0..63, odd strides, exact-size
// buffers (reads past the end are caught under ASan) and canary bytes around outputs.
// Levels: every level the CPU has, up to HEADTRACK_CPU when it is set. The seed is printed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "headtrack/kernels/ellipse.hpp"
#include "headtrack/kernels/variants.hpp"
#include "support/test_support.hpp"

namespace headtrack::kernels {
namespace {

// The levels to test: scalar always, then each level up to what the hardware and HEADTRACK_CPU allow.
std::vector<CpuLevel> levels() {
  std::vector<CpuLevel> out;
  const CpuLevel top = level_from_environment().level;
  for (CpuLevel l : kAllLevels) {
    if (l <= top) out.push_back(l);
  }
  return out;
}

std::string name(CpuLevel l) {
  return std::string(level_name(l));
}

enum class Fill { kRandom, kZero, kFull, kChecker, kInvChecker };

void fill(uint8_t* p, size_t n, Fill f, std::mt19937_64& rng) {
  for (size_t i = 0; i < n; ++i) {
    switch (f) {
      case Fill::kRandom:
        p[i] = static_cast<uint8_t>(rng());
        break;
      case Fill::kZero:
        p[i] = 0;
        break;
      case Fill::kFull:
        p[i] = 255;
        break;
      case Fill::kChecker:
        p[i] = (i & 1) ? 255 : 0;
        break;
      case Fill::kInvChecker:
        p[i] = (i & 1) ? 0 : 255;
        break;
    }
  }
}

uint32_t brute_sad(const uint8_t* a, const uint8_t* b, size_t n) {
  uint64_t s = 0;
  for (size_t i = 0; i < n; ++i) s += static_cast<uint64_t>(a[i] > b[i] ? a[i] - b[i] : b[i] - a[i]);
  return static_cast<uint32_t>(s);
}

const size_t kLengths[] = {0,  1,  2,   3,   7,   8,   9,   15,  16,  17,  31,  32,   33,  63,
                           64, 65, 127, 128, 129, 255, 256, 257, 511, 512, 513, 3016, 3840};

class Kernels : public ::testing::Test {
 protected:
  std::mt19937_64 rng{headtrack::test::seed()};
};

TEST_F(Kernels, SadMatchesReferenceOnEveryLengthAndMisalignment) {
  for (CpuLevel level : levels()) {
    const SadFn fn = variants_of(level).sad;
    ASSERT_NE(fn, nullptr) << name(level);
    for (size_t n : kLengths) {
      for (Fill fa : {Fill::kRandom, Fill::kFull, Fill::kChecker}) {
        const Fill fb = fa == Fill::kRandom ? Fill::kRandom
                        : fa == Fill::kFull ? Fill::kZero
                                            : Fill::kInvChecker;
        for (size_t mis = 0; mis < 64; mis += (n > 600 ? 7 : 1)) {
          std::vector<uint8_t> va(n + mis), vb(n + (mis * 5) % 64);
          uint8_t* a = va.data() + mis;
          uint8_t* b = vb.data() + (mis * 5) % 64;
          fill(a, n, fa, rng);
          fill(b, n, fb, rng);
          const uint32_t want = brute_sad(a, b, n);
          ASSERT_EQ(fn(a, b, n), want) << name(level) << " n=" << n << " misalign=" << mis;
        }
      }
    }
  }
}

TEST_F(Kernels, SadWorstCaseIsExact) {
  const size_t n = 1 << 16;  // 255 * 65536 needs 24 bits: any 16-bit accumulation would overflow
  std::vector<uint8_t> a(n, 255), b(n, 0);
  for (CpuLevel level : levels()) {
    EXPECT_EQ(variants_of(level).sad(a.data(), b.data(), n), 255u * n) << name(level);
    EXPECT_EQ(variants_of(level).sad(b.data(), a.data(), n), 255u * n) << name(level);
  }
}

// --- Bank winner ---------------------------------------------------------------------------------------

// The block sums of n bytes, by hand.
std::vector<uint16_t> brute_block_sums(const uint8_t* v, size_t n) {
  std::vector<uint16_t> out(sum_blocks(n), 0);
  for (size_t i = 0; i < n; ++i) out[i / kSumBlock] = static_cast<uint16_t>(out[i / kSumBlock] + v[i]);
  return out;
}

// The bounds a bank view carries: none, the byte sums, the block sums, or both.
enum class Bounds { kNone, kSums, kBlocks, kBoth };
constexpr Bounds kAllBounds[] = {Bounds::kNone, Bounds::kSums, Bounds::kBlocks, Bounds::kBoth};

struct Bank {
  std::vector<uint8_t> data;
  std::vector<uint32_t> sums;
  std::vector<uint16_t> block_sums;
  size_t count, len, stride;
  BankView view(bool with_sums) const {
    return {data.data(), count, len, stride, with_sums ? sums.data() : nullptr};
  }
  BankView view(Bounds b) const {
    BankView v = view(b == Bounds::kSums || b == Bounds::kBoth);
    if (b == Bounds::kBlocks || b == Bounds::kBoth) v.block_sums = block_sums.data();
    return v;
  }
  // Vector i changed: its sums again.
  void resum(size_t i) {
    sums[i] = byte_sum(data.data() + i * stride, len);
    const std::vector<uint16_t> b = brute_block_sums(data.data() + i * stride, len);
    std::copy(b.begin(), b.end(), block_sums.begin() + static_cast<ptrdiff_t>(i * sum_blocks(len)));
  }
};

Bank make_bank(size_t count, size_t len, size_t stride, std::mt19937_64& rng, Fill f = Fill::kRandom) {
  Bank b{std::vector<uint8_t>(count == 0 ? 0 : (count - 1) * stride + len), {}, {}, count, len, stride};
  for (size_t i = 0; i < count; ++i) fill(b.data.data() + i * stride, len, f, rng);
  b.sums.resize(count);
  b.block_sums.resize(count * sum_blocks(len));
  for (size_t i = 0; i < count; ++i) b.resum(i);
  return b;
}

TEST_F(Kernels, BlockSumsEqualBruteForce) {
  for (CpuLevel level : levels()) {
    const BlockSumsFn f = table_for(level).block_sums;
    ASSERT_NE(f, nullptr) << name(level);
    for (size_t n : {0, 1, 63, 64, 65, 127, 128, 1436, 5736}) {
      for (Fill fl : {Fill::kRandom, Fill::kFull}) {
        std::vector<uint8_t> v(n);
        fill(v.data(), n, fl, rng);
        const std::vector<uint16_t> want = brute_block_sums(v.data(), n);
        std::vector<uint16_t> got(want.size() + 1, 0xBEEF);  // a canary past the end
        f(v.data(), n, got.data());
        EXPECT_EQ(got.back(), 0xBEEF) << name(level) << " n=" << n;
        got.pop_back();
        EXPECT_EQ(got, want) << name(level) << " n=" << n;
      }
    }
  }
}

Winner brute_winner(const uint8_t* q, const Bank& b) {
  Winner w;
  for (size_t i = 0; i < b.count; ++i) {
    const uint32_t s = brute_sad(q, b.data.data() + i * b.stride, b.len);
    if (s < w.sad) w = {static_cast<uint32_t>(i), s};  // strict: the lowest index keeps a tie
  }
  return w;
}

TEST_F(Kernels, BankWinnerEqualsBruteForceTiesToLowestIndex) {
  for (CpuLevel level : levels()) {
    const auto& v = variants_of(level);
    ASSERT_NE(v.bank_winner, nullptr);
    for (size_t count : {1, 2, 3, 8, 64, 256}) {
      for (size_t len : {1, 15, 16, 17, 33, 64, 65, 513, 3016}) {
        for (size_t extra : {0, 1, 13}) {
          if (count == 256 && len > 600 && extra != 0) continue;
          Bank bank = make_bank(count, len, len + extra, rng);
          std::vector<uint8_t> q(len);
          // Query near a random vector, and duplicates of that vector further on: the tie must go to
          // the lowest index.
          const size_t target = rng() % count;
          for (size_t i = 0; i < len; ++i) {
            const int x = bank.data[target * bank.stride + i] + static_cast<int>(rng() % 7) - 3;
            q[i] = static_cast<uint8_t>(std::clamp(x, 0, 255));
          }
          for (size_t dup = target + 1; dup < count; dup += 3) {
            std::memcpy(bank.data.data() + dup * bank.stride, bank.data.data() + target * bank.stride, len);
            bank.resum(dup);
          }
          const Winner want = brute_winner(q.data(), bank);
          for (Bounds sums : kAllBounds) {
            ASSERT_EQ(v.bank_winner(q.data(), bank.view(sums), UINT32_MAX), want)
                << name(level) << " count=" << count << " len=" << len << " stride=" << bank.stride
                << " bounds=" << static_cast<int>(sums);
            ASSERT_EQ(table_for(level).bank_winner(q.data(), bank.view(sums), UINT32_MAX), want)
                << name(level);
            // Under a bound: the same winner when its SAD is under it, else {none, bound}; the
            // bound at the winner's SAD itself must miss (strictly under).
            for (uint32_t bound : {0u, want.sad / 2, want.sad, want.sad + 1, want.sad + 1000}) {
              const Winner expect = want.sad < bound ? want : Winner{UINT32_MAX, bound};
              ASSERT_EQ(v.bank_winner(q.data(), bank.view(sums), bound), expect)
                  << name(level) << " count=" << count << " len=" << len << " bound=" << bound
                  << " bounds=" << static_cast<int>(sums);
            }
          }
        }
      }
    }
  }
}

TEST_F(Kernels, BankWinnerAllEqualPicksFirstAndWorstCaseIsExact) {
  for (CpuLevel level : levels()) {
    const auto& v = variants_of(level);
    // Every vector the same: index 0 wins.
    Bank same = make_bank(64, 3016, 3016, rng, Fill::kZero);
    std::vector<uint8_t> q(3016, 255);
    for (Bounds sums : kAllBounds) {
      EXPECT_EQ(v.bank_winner(q.data(), same.view(sums), UINT32_MAX), (Winner{0, 255u * 3016}))
          << name(level) << " bounds=" << static_cast<int>(sums);
    }
    // Checkerboard against its inverse: maximal SAD everywhere except one planted exact match.
    Bank checker = make_bank(32, 3840, 3840, rng, Fill::kInvChecker);
    std::vector<uint8_t> cq(3840);
    fill(cq.data(), cq.size(), Fill::kChecker, rng);
    std::memcpy(checker.data.data() + 17 * 3840, cq.data(), 3840);
    checker.resum(17);
    for (Bounds b : {Bounds::kSums, Bounds::kBlocks}) {
      EXPECT_EQ(v.bank_winner(cq.data(), checker.view(b), UINT32_MAX), (Winner{17, 0})) << name(level);
      EXPECT_EQ(v.bank_winner(cq.data(), checker.view(b), 1), (Winner{17, 0})) << name(level);
    }
    // Empty bank.
    const BankView empty{nullptr, 0, 16, 16, nullptr};
    EXPECT_EQ(v.bank_winner(q.data(), empty, UINT32_MAX), Winner{}) << name(level);
    EXPECT_EQ(v.bank_winner(q.data(), empty, 7), (Winner{UINT32_MAX, 7})) << name(level);
  }
}

TEST_F(Kernels, BankSadsEqualsBruteForce) {
  for (CpuLevel level : levels()) {
    const auto& v = variants_of(level);
    for (size_t len : {1, 17, 64, 65, 3016}) {
      const Bank bank = make_bank(37, len, len + 3, rng);
      std::vector<uint8_t> q(len);
      fill(q.data(), len, Fill::kRandom, rng);
      std::vector<uint32_t> out(bank.count + 2, 0xdeadbeef);
      v.bank_sads(q.data(), bank.view(false), out.data() + 1);
      EXPECT_EQ(out.front(), 0xdeadbeef);
      EXPECT_EQ(out.back(), 0xdeadbeef);
      for (size_t i = 0; i < bank.count; ++i) {
        ASSERT_EQ(out[i + 1], brute_sad(q.data(), bank.data.data() + i * bank.stride, len))
            << name(level) << " len=" << len << " i=" << i;
      }
    }
  }
}

// --- Block SAD and the disparity run -------------------------------------------------------------------

uint32_t brute_block(const uint8_t* a, ptrdiff_t as, const uint8_t* b, ptrdiff_t bs, int w, int h) {
  uint32_t s = 0;
  for (int y = 0; y < h; ++y) s += brute_sad(a + y * as, b + y * bs, static_cast<size_t>(w));
  return s;
}

TEST_F(Kernels, BlockSadMatchesBruteForceWithOddStrides) {
  for (CpuLevel level : levels()) {
    const auto fn = variants_of(level).block_sad;
    ASSERT_NE(fn, nullptr);
    for (int w : {1, 2, 3, 7, 8, 9, 15, 16, 17, 31, 32, 33, 48, 63, 64, 65, 80, 129}) {
      for (int h : {1, 2, 7, 80}) {
        for (int extra : {0, 1, 13}) {
          const ptrdiff_t as = w + extra, bs = w + 2 * extra + 5;
          const size_t mis = rng() % 64;
          // Both blocks end exactly at the end of their allocation.
          std::vector<uint8_t> va(mis + (h - 1) * as + w), vb((h - 1) * bs + w);
          fill(va.data(), va.size(), Fill::kRandom, rng);
          fill(vb.data(), vb.size(), Fill::kRandom, rng);
          const uint8_t* a = va.data() + mis;
          ASSERT_EQ(fn(a, as, vb.data(), bs, w, h), brute_block(a, as, vb.data(), bs, w, h))
              << name(level) << " w=" << w << " h=" << h << " strides " << as << "," << bs;
        }
      }
    }
    // Worst case: all 255 against all 0 over a face window.
    std::vector<uint8_t> full(48 * 80, 255), zero(48 * 80, 0);
    EXPECT_EQ(fn(full.data(), 48, zero.data(), 48, 48, 80), 255u * 48 * 80) << name(level);
  }
}

TEST_F(Kernels, SadRunMatchesBruteForceAndReadsOnlyItsRange) {
  for (CpuLevel level : levels()) {
    const auto fn = variants_of(level).sad_run;
    if (fn == nullptr) continue;  // this level keeps the variant below
    for (int w : {1, 3, 4, 5, 8, 12, 15, 16, 17, 31, 32, 33, 48, 64, 65, 255, 256, 257}) {
      for (int h : {1, 5, 80}) {
        if (w > 64 && h > 5) continue;
        for (int n : {1, 4, 5, 15, 16, 17, 31, 32, 33, 64, 65}) {
          const ptrdiff_t rs = w + 3;
          const ptrdiff_t ts = w + n + 7;
          std::vector<uint8_t> ref((h - 1) * rs + w);
          // The target block run: rows of w + n - 1 bytes, the last row ending the allocation.
          std::vector<uint8_t> tgt((h - 1) * ts + w + n - 1);
          const bool worst = (w + n + h) % 5 == 0;
          fill(ref.data(), ref.size(), worst ? Fill::kFull : Fill::kRandom, rng);
          fill(tgt.data(), tgt.size(), worst ? Fill::kZero : Fill::kRandom, rng);
          std::vector<uint32_t> out(n + 2, 0xdeadbeef);
          fn(ref.data(), rs, tgt.data(), ts, w, h, n, out.data() + 1);
          ASSERT_EQ(out.front(), 0xdeadbeefu);
          ASSERT_EQ(out.back(), 0xdeadbeefu) << name(level) << " wrote past the run";
          for (int k = 0; k < n; ++k) {
            ASSERT_EQ(out[k + 1], brute_block(ref.data(), rs, tgt.data() + k, ts, w, h))
                << name(level) << " w=" << w << " h=" << h << " n=" << n << " k=" << k;
          }
        }
      }
    }
    // Widest 16-bit case: 256 columns of 255 against 0 over 80 rows.
    std::vector<uint8_t> full(256 * 80, 255), zero(80 * (256 + 31), 0);
    std::vector<uint32_t> out(32);
    fn(full.data(), 256, zero.data(), 256 + 31, 256, 80, 32, out.data());
    for (int k = 0; k < 32; ++k) EXPECT_EQ(out[k], 255u * 256 * 80) << name(level) << " k=" << k;
  }
}

// --- Gather and shading --------------------------------------------------------------------------------

TEST_F(Kernels, GatherCopiesSpansAndNothingElse) {
  for (CpuLevel level : levels()) {
    const auto fn = variants_of(level).gather;
    if (fn == nullptr) continue;  // this level keeps the variant below
    for (int trial = 0; trial < 200; ++trial) {
      std::vector<Span> spans;
      const int w = 1 + static_cast<int>(rng() % 140), h = 1 + static_cast<int>(rng() % 90);
      if (trial % 2 == 0) {
        spans = ellipse_spans(w, h);
      } else {
        for (int y = 0; y < h; ++y) {
          const int x = static_cast<int>(rng() % w);
          spans.push_back({y, x, static_cast<int>(rng() % (w - x + 1))});
        }
      }
      const ptrdiff_t stride = w + static_cast<ptrdiff_t>(rng() % 17);
      std::vector<uint8_t> img((h - 1) * stride + w);
      fill(img.data(), img.size(), Fill::kRandom, rng);
      const size_t n = span_pixels(spans);
      std::vector<uint8_t> want;
      for (const Span& s : spans) {
        for (int i = 0; i < s.len; ++i) want.push_back(img[s.y * stride + s.x + i]);
      }
      std::vector<uint8_t> out(n + 128, 0xa5);
      fn(img.data(), stride, spans.data(), spans.size(), out.data() + 64);
      for (int i = 0; i < 64; ++i) {
        ASSERT_EQ(out[i], 0xa5) << name(level) << " canary before";
        ASSERT_EQ(out[64 + n + i], 0xa5) << name(level) << " canary after, w=" << w << " h=" << h;
      }
      ASSERT_TRUE(std::equal(want.begin(), want.end(), out.begin() + 64))
          << name(level) << " w=" << w << " h=" << h;
    }
  }
}

TEST(Ellipse, SpansAreSymmetricAndInside) {
  for (auto [w, h] : {std::pair{48, 80}, std::pair{20, 24}, std::pair{1, 1}, std::pair{7, 3}}) {
    const auto spans = ellipse_spans(w, h);
    ASSERT_FALSE(spans.empty());
    for (const Span& s : spans) {
      EXPECT_GE(s.x, 0);
      EXPECT_LE(s.x + s.len, w);
      EXPECT_EQ(s.x, w - (s.x + s.len)) << "row " << s.y << " of " << w << "x" << h << " not symmetric";
      for (int x = s.x; x < s.x + s.len; ++x) {
        const double dx = (x + 0.5 - w / 2.0) / (w / 2.0), dy = (s.y + 0.5 - h / 2.0) / (h / 2.0);
        EXPECT_LE(dx * dx + dy * dy, 1.0 + 1e-9);
      }
    }
  }
  // About pi/4 of the window.
  const double frac = static_cast<double>(span_pixels(ellipse_spans(48, 80))) / (48 * 80);
  EXPECT_NEAR(frac, 3.14159 / 4, 0.02);
}

uint8_t brute_shade(uint8_t in, uint8_t black, uint16_t gain) {
  const uint64_t d = in > black ? in - black : 0;
  return static_cast<uint8_t>(std::min<uint64_t>(255, d * 256 * gain / 65536));
}

TEST_F(Kernels, ShadeRowMatchesBruteForceWithSaturation) {
  for (CpuLevel level : levels()) {
    const auto fn = variants_of(level).shade_row;
    ASSERT_NE(fn, nullptr);
    for (size_t n : {0, 1, 15, 16, 17, 31, 32, 33, 63, 64, 65, 320, 641}) {
      for (int mode = 0; mode < 3; ++mode) {
        std::vector<uint8_t> in(n), black(n);
        std::vector<uint16_t> gain(n);
        for (size_t i = 0; i < n; ++i) {
          in[i] = mode == 1 ? 255 : static_cast<uint8_t>(rng());
          black[i] = mode == 1 ? 0 : static_cast<uint8_t>(rng() % (mode == 2 ? 256 : 40));
          gain[i] = mode == 1 ? 65535 : static_cast<uint16_t>(rng() % (mode == 2 ? 65536 : 1024));
        }
        std::vector<uint8_t> out(n + 64, 0x5a);
        fn(in.data(), black.data(), gain.data(), out.data() + 32, n);
        for (size_t i = 0; i < 32; ++i) {
          ASSERT_EQ(out[i], 0x5a);
          ASSERT_EQ(out[32 + n + i], 0x5a) << name(level) << " wrote past the row, n=" << n;
        }
        for (size_t i = 0; i < n; ++i) {
          ASSERT_EQ(out[32 + i], brute_shade(in[i], black[i], gain[i]))
              << name(level) << " n=" << n << " i=" << i << " in=" << int{in[i]} << " black=" << int{black[i]}
              << " gain=" << gain[i];
        }
      }
    }
  }
}

// The SOM step must give the scalar reference's bits at every level (floats included: a seed trains the
// same map on any machine), write nothing past its vectors, and return the sum of the bytes written.
TEST_F(Kernels, SomUpdateGivesTheReferenceBitsAndTheByteSum) {
  const SomUpdateFn ref = variants_of(CpuLevel::kScalar).som_update;
  ASSERT_NE(ref, nullptr);
  for (CpuLevel level : levels()) {
    const SomUpdateFn fn = variants_of(level).som_update;
    if (fn == nullptr) continue;  // a level without its own variant uses the one below (test_cpu)
    for (size_t n : {0, 1, 7, 8, 9, 15, 16, 17, 31, 33, 64, 513, 3016}) {
      for (float rate : {0.f, 0.01f, 0.37f, 0.5f, 1.f}) {
        std::vector<float> w(n);
        std::vector<uint8_t> x(n);
        for (size_t i = 0; i < n; ++i) {
          w[i] = static_cast<float>(rng() % 25600) / 100.f - 0.4f;  // a little outside [0, 255] too
          x[i] = static_cast<uint8_t>(rng());
        }
        std::vector<float> w_ref = w, w_got = w;
        std::vector<uint8_t> b_ref(n + 64, 0x5a), b_got(n + 64, 0x5a);
        const uint32_t s_ref = ref(w_ref.data(), x.data(), rate, n, b_ref.data() + 32);
        const uint32_t s_got = fn(w_got.data(), x.data(), rate, n, b_got.data() + 32);
        uint32_t sum = 0;
        for (size_t i = 0; i < n; ++i) {
          ASSERT_EQ(std::memcmp(&w_ref[i], &w_got[i], sizeof(float)), 0)
              << name(level) << " n=" << n << " rate=" << rate << " i=" << i;
          ASSERT_EQ(b_got[32 + i], b_ref[32 + i]) << name(level) << " n=" << n << " i=" << i;
          ASSERT_EQ(b_ref[32 + i], weight_to_byte(w_ref[i]));
          sum += b_ref[32 + i];
        }
        for (size_t i = 0; i < 32; ++i) {
          ASSERT_EQ(b_got[i], 0x5a);
          ASSERT_EQ(b_got[32 + n + i], 0x5a) << name(level) << " wrote past the vector, n=" << n;
        }
        EXPECT_EQ(s_ref, sum);
        EXPECT_EQ(s_got, sum) << name(level) << " n=" << n;
      }
    }
  }
}

// --- Kohonen dot product (LAMSTAR modules) -------------------------------------------------------------

DotWinner brute_dot_max(const int16_t* q, const int16_t* bank, size_t count, size_t len, size_t stride) {
  DotWinner best;
  for (size_t i = 0; i < count; ++i) {
    int64_t d = 0;
    for (size_t j = 0; j < len; ++j) d += int64_t{q[j]} * int64_t{bank[i * stride + j]};
    if (best.index == UINT32_MAX || d > best.dot) best = {static_cast<uint32_t>(i), static_cast<int32_t>(d)};
  }
  return best;
}

// Random banks in the range LAMSTAR uses (queries +-255, weights +-16384), every length around the vector
// widths, 0-9 vectors, odd strides and element offsets (unaligned), exact-size buffers; ties by
// duplicated vectors go to the lowest index.
TEST_F(Kernels, BankDotMaxEqualsBruteForceTiesToLowestIndex) {
  for (CpuLevel level : levels()) {
    const BankDotMaxFn fn = variants_of(level).bank_dot_max;
    ASSERT_NE(fn, nullptr) << name(level);
    for (size_t len : kLengths) {
      for (size_t count : {0, 1, 3, 4, 5, 8, 9}) {
        for (size_t pad : {0, 1, 7}) {
          const size_t stride = len + pad;
          const size_t off = (len + count + pad) % 5;
          std::vector<int16_t> qv(off + len), bv(off + (count == 0 ? 0 : (count - 1) * stride + len));
          int16_t* q = qv.data() + off;
          int16_t* bank = bv.data() + off;
          for (size_t j = 0; j < len; ++j) q[j] = static_cast<int16_t>(static_cast<int>(rng() % 511) - 255);
          for (size_t i = 0; i < count; ++i)
            for (size_t j = 0; j < len; ++j)
              bank[i * stride + j] = static_cast<int16_t>(static_cast<int>(rng() % 32769) - 16384);
          if (count >= 3 && len > 0) {  // vector 2 repeats vector 1: a tie at the top if 1 wins
            std::copy(bank + stride, bank + stride + len, bank + 2 * stride);
          }
          const DotWinner want = brute_dot_max(q, bank, count, len, stride);
          ASSERT_EQ(fn(q, bank, count, len, stride), want)
              << name(level) << " len=" << len << " count=" << count << " stride=" << stride;
        }
      }
    }
  }
}

// Brute force of screen_row's contract, from the vectors in their plain order.
uint16_t brute_screen(const std::vector<const uint8_t*>& rows, size_t i, const uint8_t* mask,
                      const std::vector<uint8_t>& vectors, size_t count) {
  uint32_t best = UINT16_MAX;
  for (size_t k = 0; k < count; ++k) {
    uint32_t s = 0;
    for (size_t j = 0; j < 8; ++j) {
      for (size_t b = 0; b < 8; ++b) {
        const int q = rows[j][i + b] & mask[8 * j + b];
        s += static_cast<uint32_t>(std::abs(q - int{vectors[k * kScreenBytes + 8 * j + b]}));
      }
    }
    best = std::min(best, s);
  }
  return static_cast<uint16_t>(best);
}

// Every variant against brute force: row lengths 0..70 (the two-window passes and their tails), banks of
// 0..41 vectors (groups filled up with the last vector), every misalignment of the rows, random, all-255
// against all-0 (the largest sums) and checkerboards, masks random, all and none; nothing written past
// out[n - 1], nothing read past rows[j][n + 7] (exact-size rows: ASan).
TEST_F(Kernels, ScreenRowEqualsBruteForce) {
  for (CpuLevel level : levels()) {
    const ScreenRowFn fn = variants_of(level).screen_row;
    ASSERT_NE(fn, nullptr) << name(level);
    for (size_t count : {0, 1, 7, 8, 9, 16, 32, 41}) {
      for (Fill f : {Fill::kRandom, Fill::kFull, Fill::kChecker}) {
        std::vector<uint8_t> vectors(std::max<size_t>(count, 1) * kScreenBytes);
        fill(vectors.data(), vectors.size(),
             f == Fill::kFull      ? Fill::kZero
             : f == Fill::kChecker ? Fill::kInvChecker
                                   : f,
             rng);
        std::vector<uint8_t> bank(screen_groups(count) * kScreenGroupBytes);
        const size_t groups = count == 0 ? 0 : screen_layout(vectors.data(), count, bank.data());
        ASSERT_EQ(groups, screen_groups(count));
        for (int mask_kind = 0; mask_kind < 3; ++mask_kind) {
          uint8_t mask[64];
          for (uint8_t& m : mask) m = mask_kind == 0 ? 0xff : mask_kind == 1 ? 0 : (rng() & 1 ? 0xff : 0);
          for (size_t n : {0, 1, 2, 3, 5, 17, 64, 70}) {
            const size_t misalign = rng() % 64;
            std::vector<std::vector<uint8_t>> storage(8);
            std::vector<const uint8_t*> rows(8);
            for (size_t j = 0; j < 8; ++j) {
              storage[j].resize(misalign + n + 7);
              fill(storage[j].data() + misalign, n + 7, f, rng);
              rows[j] = storage[j].data() + misalign;
            }
            std::vector<uint16_t> out(n + 16, 0x5a5a);
            fn(rows.data(), n, mask, bank.data(), groups, out.data() + 8);
            for (size_t i = 0; i < n; ++i) {
              ASSERT_EQ(out[8 + i], brute_screen(rows, i, mask, vectors, count))
                  << name(level) << " count=" << count << " n=" << n << " i=" << i << " mask " << mask_kind;
            }
            for (size_t i = 0; i < 8; ++i) {
              ASSERT_EQ(out[i], 0x5a5a) << name(level);
              ASSERT_EQ(out[8 + n + i], 0x5a5a) << name(level) << " wrote past out, n=" << n;
            }
          }
        }
      }
    }
  }
}

// The largest sums the contract allows are exact (any 16-bit accumulation, or a pairwise sum of two
// -32768 products, would overflow), negative winners included, and equal vectors pick the first.
TEST_F(Kernels, BankDotMaxWorstCaseIsExact) {
  const size_t len = 513;  // 513 * 255 * 16384 = 2,143,272,960 < 2^31
  std::vector<int16_t> q(len, 255), bank(4 * len + 3, 16384);
  for (CpuLevel level : levels()) {
    const BankDotMaxFn fn = variants_of(level).bank_dot_max;
    EXPECT_EQ(fn(q.data(), bank.data(), 4, len, len), (DotWinner{0, 2143272960})) << name(level);
    std::vector<int16_t> neg(q.size(), -255);
    EXPECT_EQ(fn(neg.data(), bank.data(), 4, len, len), (DotWinner{0, -2143272960})) << name(level);
    const int16_t full[2] = {32767, 32767}, full_neg[2] = {-32767, -32767};
    EXPECT_EQ(fn(full, full_neg, 1, 2, 2), (DotWinner{0, -2 * 32767 * 32767})) << name(level);
    EXPECT_EQ(fn(q.data(), bank.data(), 0, len, len), DotWinner{}) << name(level);
  }
}

}  // namespace
}  // namespace headtrack::kernels
