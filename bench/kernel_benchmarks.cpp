#include "kernel_benchmarks.hpp"

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <cstring>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "ceiling.hpp"
#include "headtrack/kernels/ellipse.hpp"
#include "headtrack/kernels/variants.hpp"

namespace headtrack::bench {
namespace {

namespace k = headtrack::kernels;

// The face window of the thesis-sized rig: 48 x 80, its inscribed ellipse gathered into a vector.
constexpr int kFaceW = 48;
constexpr int kFaceH = 80;
constexpr int kBankSize = 256;  // the recognizer bank
constexpr int kImageW = 320;
constexpr int kImageH = 240;
constexpr int kDisparities = 64;

// Smooth face-like images with per-vector variation, so that SADs and pruning behave as on real banks.
struct Data {
  std::vector<k::Span> spans = k::ellipse_spans(kFaceW, kFaceH);
  size_t len = k::span_pixels(spans);
  std::vector<uint8_t> bank;  // kBankSize vectors of len bytes
  std::vector<uint32_t> sums;
  std::vector<uint16_t> block_sums;  // k::sum_blocks(len) per vector
  std::vector<uint8_t> query;
  std::vector<uint8_t>
      moved;            // the target's vector 40 bytes on: a window off the face, as on the detector's grid
  cv::Mat left, right;  // 320 x 240 with texture
  cv::Mat black, corrected;  // shading
  cv::Mat gain;              // CV_16U, Q8.8

  Data() {
    std::mt19937 rng(12345);
    std::uniform_int_distribution<int> noise(-12, 12);
    std::vector<int> base(len);
    for (size_t i = 0; i < len; ++i)
      base[i] = 128 + static_cast<int>(60 * std::sin(0.013 * static_cast<double>(i)));
    bank.resize(len * kBankSize);
    for (int v = 0; v < kBankSize; ++v) {
      for (size_t i = 0; i < len; ++i)
        bank[v * len + i] = static_cast<uint8_t>(std::clamp(base[i] + 2 * noise(rng), 0, 255));
    }
    for (int v = 0; v < kBankSize; ++v) sums.push_back(k::byte_sum(bank.data() + v * len, len));
    block_sums.resize(k::sum_blocks(len) * kBankSize);
    for (int v = 0; v < kBankSize; ++v) {
      k::variants_of(k::CpuLevel::kScalar)
          .block_sums(bank.data() + v * len, len, block_sums.data() + v * k::sum_blocks(len));
    }
    query.resize(len);
    const int target = 3 * kBankSize / 4;
    for (size_t i = 0; i < len; ++i)
      query[i] = static_cast<uint8_t>(std::clamp(bank[target * len + i] + noise(rng) / 4, 0, 255));
    moved.resize(len);
    for (size_t i = 0; i < len; ++i) moved[i] = bank[target * len + std::min(len - 1, i + 40)];
    left.create(kImageH, kImageW, CV_8U);
    cv::randu(left, 0, 256);
    cv::GaussianBlur(left, left, cv::Size(5, 5), 1.5);
    right.create(kImageH, kImageW, CV_8U);
    left(cv::Rect(20, 0, kImageW - 20, kImageH)).copyTo(right(cv::Rect(0, 0, kImageW - 20, kImageH)));
    right(cv::Rect(kImageW - 20, 0, 20, kImageH)).setTo(90);
    black.create(kImageH, kImageW, CV_8U);
    cv::randu(black, 0, 20);
    gain.create(kImageH, kImageW, CV_16U);
    cv::randu(gain, 200, 600);
  }

  k::BankView view(bool with_sums) const {
    return {bank.data(), kBankSize, len, len, with_sums ? sums.data() : nullptr};
  }
  k::BankView view_blocks() const {
    k::BankView v = view(true);
    v.block_sums = block_sums.data();
    return v;
  }
};

const Data& data() {
  static const Data d;
  return d;
}

const char* variant_name(k::CpuLevel level) {
  return k::level_name(level).data();
}

// --- SAD of two vectors -------------------------------------------------------------------------------

void register_sad(k::CpuLevel level) {
  const auto fn = k::variants_of(level).sad;
  if (fn == nullptr) return;
  benchmark::RegisterBenchmark(
      (std::string("sad/") + variant_name(level)).c_str(), [fn](benchmark::State& st) {
        const Data& d = data();
        const uint8_t* a = d.bank.data();
        const uint8_t* b = d.query.data();
        if (fn(a, b, d.len) != k::variants_of(k::CpuLevel::kScalar).sad(a, b, d.len)) {
          st.SkipWithError("result differs from the scalar reference");
          return;
        }
        for (auto _ : st) {
          benchmark::DoNotOptimize(a);
          benchmark::DoNotOptimize(fn(a, b, d.len));
        }
        st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * d.len));
      });
}

void register_sad_opencv() {
  benchmark::RegisterBenchmark("sad/opencv", [](benchmark::State& st) {
    const Data& d = data();
    const cv::Mat a(1, static_cast<int>(d.len), CV_8U, const_cast<uint8_t*>(d.bank.data()));
    const cv::Mat b(1, static_cast<int>(d.len), CV_8U, const_cast<uint8_t*>(d.query.data()));
    if (static_cast<uint32_t>(cv::norm(a, b, cv::NORM_L1)) !=
        k::variants_of(k::CpuLevel::kScalar).sad(d.bank.data(), d.query.data(), d.len)) {
      st.SkipWithError("result differs from the scalar reference");
      return;
    }
    for (auto _ : st) benchmark::DoNotOptimize(cv::norm(a, b, cv::NORM_L1));
    st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * d.len));
  });
}

// --- The bank winner (pruned) and every SAD of a bank (exhaustive) -----------------------------------

void register_bank(k::CpuLevel level) {
  const auto& v = k::variants_of(level);
  if (v.bank_winner != nullptr) {
    benchmark::RegisterBenchmark(
        (std::string("bank_winner/") + variant_name(level)).c_str(),
        [fn = v.bank_winner](benchmark::State& st) {
          const Data& d = data();
          const k::BankView bank = d.view(true);
          const k::Winner want =
              k::variants_of(k::CpuLevel::kScalar).bank_winner(d.query.data(), bank, UINT32_MAX);
          if (!(fn(d.query.data(), bank, UINT32_MAX) == want)) {
            st.SkipWithError("winner differs from the scalar reference");
            return;
          }
          for (auto _ : st) benchmark::DoNotOptimize(fn(d.query.data(), bank, UINT32_MAX));
          // Nominal bytes: the whole bank, though pruning skips most of it.
          st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * d.bank.size()));
        });
  }
  // The same banks with block sums (the SOM banks' view since issue 19), against the byte sums alone in
  // the same run: the query near a vector (a face found), and the moved window under the near query's
  // winner SAD as its bound (a grid centre off the face, where nothing wins: the detector's usual call).
  if (v.bank_winner != nullptr) {
    for (const bool blocks : {false, true}) {
      for (const bool moved : {false, true}) {
        const std::string name = std::string("bank_winner/") + (moved ? "moved/" : "near/") +
                                 (blocks ? "block_sums/" : "sums/") + variant_name(level);
        benchmark::RegisterBenchmark(name.c_str(), [fn = v.bank_winner, blocks, moved](benchmark::State& st) {
          const Data& d = data();
          const k::BankView bank = blocks ? d.view_blocks() : d.view(true);
          const auto& ref = k::variants_of(k::CpuLevel::kScalar);
          const uint32_t bound =
              moved ? ref.bank_winner(d.query.data(), d.view(false), UINT32_MAX).sad : UINT32_MAX;
          const uint8_t* q = moved ? d.moved.data() : d.query.data();
          if (!(fn(q, bank, bound) == ref.bank_winner(q, d.view(false), bound))) {
            st.SkipWithError("winner differs from the scalar reference");
            return;
          }
          for (auto _ : st) benchmark::DoNotOptimize(fn(q, bank, bound));
          st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * d.bank.size()));
        });
      }
    }
  }
  if (v.bank_sads != nullptr) {
    benchmark::RegisterBenchmark(
        (std::string("bank_sads/") + variant_name(level)).c_str(), [fn = v.bank_sads](benchmark::State& st) {
          const Data& d = data();
          const k::BankView bank = d.view(false);
          std::vector<uint32_t> got(kBankSize), want(kBankSize);
          k::variants_of(k::CpuLevel::kScalar).bank_sads(d.query.data(), bank, want.data());
          fn(d.query.data(), bank, got.data());
          if (got != want) {
            st.SkipWithError("SADs differ from the scalar reference");
            return;
          }
          for (auto _ : st) {
            fn(d.query.data(), bank, got.data());
            benchmark::ClobberMemory();
          }
          st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * d.bank.size()));
        });
  }
}

// OpenCV: cv::norm(NORM_L1) per stored vector, keeping the first smallest.
void register_bank_opencv() {
  benchmark::RegisterBenchmark("bank_winner/opencv", [](benchmark::State& st) {
    const Data& d = data();
    const int len = static_cast<int>(d.len);
    const cv::Mat q(1, len, CV_8U, const_cast<uint8_t*>(d.query.data()));
    std::vector<cv::Mat> rows;
    rows.reserve(kBankSize);
    for (int i = 0; i < kBankSize; ++i)
      rows.emplace_back(1, len, CV_8U, const_cast<uint8_t*>(d.bank.data() + i * d.len));
    auto run = [&] {
      k::Winner best;
      for (int i = 0; i < kBankSize; ++i) {
        const auto s = static_cast<uint32_t>(cv::norm(q, rows[i], cv::NORM_L1));
        if (s < best.sad) best = {static_cast<uint32_t>(i), s};
      }
      return best;
    };
    if (!(run() ==
          k::variants_of(k::CpuLevel::kScalar).bank_winner(d.query.data(), d.view(false), UINT32_MAX))) {
      st.SkipWithError("winner differs from the scalar reference");
      return;
    }
    for (auto _ : st) benchmark::DoNotOptimize(run());
    st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * d.bank.size()));
  });
}

// --- Block SAD and the disparity run --------------------------------------------------------------------

void register_block(k::CpuLevel level) {
  const auto& v = k::variants_of(level);
  const k::Table& ref = k::variants_of(k::CpuLevel::kScalar);
  if (v.block_sad != nullptr) {
    benchmark::RegisterBenchmark(
        (std::string("block_sad/") + variant_name(level)).c_str(),
        [fn = v.block_sad, &ref](benchmark::State& st) {
          const Data& d = data();
          const uint8_t* a = d.left.ptr(80, 100);
          const uint8_t* b = d.right.ptr(80, 83);
          const auto s = static_cast<ptrdiff_t>(d.left.step);
          if (fn(a, s, b, s, kFaceW, kFaceH) != ref.block_sad(a, s, b, s, kFaceW, kFaceH)) {
            st.SkipWithError("result differs from the scalar reference");
            return;
          }
          for (auto _ : st) benchmark::DoNotOptimize(fn(a, s, b, s, kFaceW, kFaceH));
          st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * kFaceW * kFaceH));
        });
  }
  if (v.sad_run != nullptr) {
    benchmark::RegisterBenchmark(
        (std::string("sad_run/") + variant_name(level)).c_str(),
        [fn = v.sad_run, &ref](benchmark::State& st) {
          const Data& d = data();
          const uint8_t* a = d.left.ptr(80, 150);
          const uint8_t* b = d.right.ptr(80, 150 - kDisparities);
          const auto s = static_cast<ptrdiff_t>(d.left.step);
          std::vector<uint32_t> got(kDisparities), want(kDisparities);
          ref.sad_run(a, s, b, s, kFaceW, kFaceH, kDisparities, want.data());
          fn(a, s, b, s, kFaceW, kFaceH, kDisparities, got.data());
          if (got != want) {
            st.SkipWithError("result differs from the scalar reference");
            return;
          }
          for (auto _ : st) {
            fn(a, s, b, s, kFaceW, kFaceH, kDisparities, got.data());
            benchmark::ClobberMemory();
          }
          st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * kFaceW * kFaceH * kDisparities));
        });
  }
}

void register_block_opencv() {
  benchmark::RegisterBenchmark("block_sad/opencv", [](benchmark::State& st) {
    const Data& d = data();
    const cv::Mat a = d.left(cv::Rect(100, 80, kFaceW, kFaceH));
    const cv::Mat b = d.right(cv::Rect(83, 80, kFaceW, kFaceH));
    for (auto _ : st) benchmark::DoNotOptimize(cv::norm(a, b, cv::NORM_L1));
    st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * kFaceW * kFaceH));
  });
  benchmark::RegisterBenchmark("sad_run/opencv", [](benchmark::State& st) {
    const Data& d = data();
    const cv::Mat a = d.left(cv::Rect(150, 80, kFaceW, kFaceH));
    std::vector<uint32_t> got(kDisparities), want(kDisparities);
    const auto s = static_cast<ptrdiff_t>(d.left.step);
    k::variants_of(k::CpuLevel::kScalar)
        .sad_run(d.left.ptr(80, 150), s, d.right.ptr(80, 150 - kDisparities), s, kFaceW, kFaceH, kDisparities,
                 want.data());
    auto run = [&] {
      for (int i = 0; i < kDisparities; ++i) {
        got[i] = static_cast<uint32_t>(
            cv::norm(a, d.right(cv::Rect(150 - kDisparities + i, 80, kFaceW, kFaceH)), cv::NORM_L1));
      }
    };
    run();
    if (got != want) {
      st.SkipWithError("result differs from the scalar reference");
      return;
    }
    for (auto _ : st) {
      run();
      benchmark::ClobberMemory();
    }
    st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * kFaceW * kFaceH * kDisparities));
  });
  // Not the same computation (a dense disparity map with running sums), given for scale: the whole
  // 320 x 240 image, 64 disparities, 15 x 15 blocks. Bytes: pixels x disparities.
  benchmark::RegisterBenchmark("stereo_bm_dense/opencv", [](benchmark::State& st) {
    const Data& d = data();
    auto bm = cv::StereoBM::create(kDisparities, 15);
    cv::Mat disp;
    for (auto _ : st) {
      bm->compute(d.left, d.right, disp);
      benchmark::ClobberMemory();
    }
    st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * kImageW * kImageH * kDisparities));
  });
}

// --- Gathering the ellipse, shading correction -----------------------------------------------------------

void register_gather(k::CpuLevel level) {
  const auto fn = k::variants_of(level).gather;
  if (fn == nullptr) return;
  benchmark::RegisterBenchmark(
      (std::string("gather/") + variant_name(level)).c_str(), [fn](benchmark::State& st) {
        const Data& d = data();
        std::vector<uint8_t> got(d.len), want(d.len);
        const uint8_t* win = d.left.ptr(60, 101);
        const auto s = static_cast<ptrdiff_t>(d.left.step);
        k::variants_of(k::CpuLevel::kScalar).gather(win, s, d.spans.data(), d.spans.size(), want.data());
        fn(win, s, d.spans.data(), d.spans.size(), got.data());
        if (got != want) {
          st.SkipWithError("result differs from the scalar reference");
          return;
        }
        for (auto _ : st) {
          fn(win, s, d.spans.data(), d.spans.size(), got.data());
          benchmark::ClobberMemory();
        }
        st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * d.len));
      });
}

void shade_image(k::ShadeRowFn fn, const cv::Mat& in, const cv::Mat& black, const cv::Mat& gain,
                 cv::Mat& out) {
  for (int y = 0; y < in.rows; ++y) {
    fn(in.ptr(y), black.ptr(y), gain.ptr<uint16_t>(y), out.ptr(y), static_cast<size_t>(in.cols));
  }
}

void register_shade(k::CpuLevel level) {
  const auto fn = k::variants_of(level).shade_row;
  if (fn == nullptr) return;
  benchmark::RegisterBenchmark(
      (std::string("shade/") + variant_name(level)).c_str(), [fn](benchmark::State& st) {
        const Data& d = data();
        cv::Mat got(d.left.size(), CV_8U), want(d.left.size(), CV_8U);
        shade_image(k::variants_of(k::CpuLevel::kScalar).shade_row, d.left, d.black, d.gain, want);
        shade_image(fn, d.left, d.black, d.gain, got);
        if (cv::norm(got, want, cv::NORM_INF) != 0) {
          st.SkipWithError("result differs from the scalar reference");
          return;
        }
        for (auto _ : st) {
          shade_image(fn, d.left, d.black, d.gain, got);
          benchmark::ClobberMemory();
        }
        st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * kImageW * kImageH));
      });
}

// OpenCV's nearest equivalent: saturating subtract, then multiply by the gain in 16 bits with scale 1/256
// (OpenCV rounds where the kernel truncates: results agree within 1).
void register_shade_opencv() {
  benchmark::RegisterBenchmark("shade/opencv", [](benchmark::State& st) {
    const Data& d = data();
    cv::Mat diff, diff16, out;
    cv::Mat want(d.left.size(), CV_8U);
    shade_image(k::variants_of(k::CpuLevel::kScalar).shade_row, d.left, d.black, d.gain, want);
    auto run = [&] {
      cv::subtract(d.left, d.black, diff);
      diff.convertTo(diff16, CV_16U);
      cv::multiply(diff16, d.gain, out, 1.0 / 256.0, CV_8U);
    };
    run();
    if (cv::norm(out, want, cv::NORM_INF) > 1) {
      st.SkipWithError("result differs from the scalar reference by more than 1");
      return;
    }
    for (auto _ : st) {
      run();
      benchmark::ClobberMemory();
    }
    st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * kImageW * kImageH));
  });
}

// --- Kernels left to OpenCV: the 1/1.2 pyramid and the 3x3 median --------------------------------------

void register_opencv_only() {
  for (auto [name, interp] : {std::pair{"pyramid_1.2x2/opencv_linear", cv::INTER_LINEAR},
                              std::pair{"pyramid_1.2x2/opencv_area", cv::INTER_AREA}}) {
    benchmark::RegisterBenchmark(name, [interp = interp](benchmark::State& st) {
      const Data& d = data();
      cv::Mat l1, l2;
      for (auto _ : st) {
        cv::resize(d.left, l1, cv::Size(), 1 / 1.2, 1 / 1.2, interp);
        cv::resize(l1, l2, cv::Size(), 1 / 1.2, 1 / 1.2, interp);
        benchmark::ClobberMemory();
      }
      st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * kImageW * kImageH));
    });
  }
  benchmark::RegisterBenchmark("median3x3/opencv", [](benchmark::State& st) {
    const Data& d = data();
    cv::Mat out;
    for (auto _ : st) {
      cv::medianBlur(d.left, out, 3);
      benchmark::ClobberMemory();
    }
    st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * kImageW * kImageH));
  });
}

// --- The streaming ceiling -------------------------------------------------------------------------------

struct Buffers {
  static constexpr size_t kBytes = 8192;  // two 8 KiB buffers: L1-resident
  alignas(64) uint8_t a[kBytes];
  alignas(64) uint8_t b[kBytes];
};

void register_ceiling(k::CpuLevel hw) {
  static auto buffers = [] {
    auto p = std::make_unique<Buffers>();
    for (size_t i = 0; i < Buffers::kBytes; ++i) {
      p->a[i] = static_cast<uint8_t>(i * 7);
      p->b[i] = static_cast<uint8_t>(i * 13 + 5);
    }
    return p;
  }();
  auto add = [](const char* name, uint64_t (*fn)(const uint8_t*, const uint8_t*, size_t)) {
    benchmark::RegisterBenchmark(name, [fn](benchmark::State& st) {
      const Buffers& b = *buffers;
      if (fn(b.a, b.b, Buffers::kBytes) !=
          k::variants_of(k::CpuLevel::kScalar).sad(b.a, b.b, Buffers::kBytes)) {
        st.SkipWithError("result differs from the scalar reference");
        return;
      }
      for (auto _ : st) {
        const uint8_t* pa = b.a;
        benchmark::DoNotOptimize(pa);
        benchmark::DoNotOptimize(fn(pa, b.b, Buffers::kBytes));
      }
      st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * Buffers::kBytes));
    });
  };
  if (hw >= k::CpuLevel::kAvx2) add("ceiling/avx2", ceiling_sad_avx2);
  if (hw >= k::CpuLevel::kAvx512) add("ceiling/avx512", ceiling_sad_avx512);
}

// --- Kohonen dot product (LAMSTAR modules) -------------------------------------------------------------

// A LAMSTAR module of the thesis's size: 30 neurons of a strip of the 64 x 85 window (512 pixels), int16
// weights (unit vectors x 16384) against a query of 2e - 255.
struct DotData {
  static constexpr size_t kNeurons = 30, kLen = 512;
  std::vector<int16_t> bank, query;
  DotData() : bank(kNeurons * kLen), query(kLen) {
    std::mt19937 rng(4321);
    std::uniform_int_distribution<int> w(-700, 700), q(-255, 255);
    for (auto& v : bank) v = static_cast<int16_t>(w(rng));
    for (auto& v : query) v = static_cast<int16_t>(q(rng));
  }
};

const DotData& dot_data() {
  static const DotData d;
  return d;
}

void register_dot(k::CpuLevel level) {
  const auto fn = k::variants_of(level).bank_dot_max;
  if (fn == nullptr) return;
  benchmark::RegisterBenchmark(
      (std::string("bank_dot_max/") + variant_name(level)).c_str(), [fn](benchmark::State& st) {
        const DotData& d = dot_data();
        const auto ref = k::variants_of(k::CpuLevel::kScalar).bank_dot_max;
        if (!(fn(d.query.data(), d.bank.data(), d.kNeurons, d.kLen, d.kLen) ==
              ref(d.query.data(), d.bank.data(), d.kNeurons, d.kLen, d.kLen))) {
          st.SkipWithError("result differs from the scalar reference");
          return;
        }
        const int16_t* q = d.query.data();
        for (auto _ : st) {
          benchmark::DoNotOptimize(q);
          benchmark::DoNotOptimize(fn(q, d.bank.data(), d.kNeurons, d.kLen, d.kLen));
        }
        st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * d.kNeurons * d.kLen * 2));
      });
}

// OpenCV's baseline: cv::Mat::dot per neuron (it sums in double), the largest kept.
void register_dot_opencv() {
  benchmark::RegisterBenchmark("bank_dot_max/opencv", [](benchmark::State& st) {
    const DotData& d = dot_data();
    const cv::Mat q(1, static_cast<int>(d.kLen), CV_16S, const_cast<int16_t*>(d.query.data()));
    std::vector<cv::Mat> rows;
    for (size_t i = 0; i < d.kNeurons; ++i)
      rows.emplace_back(1, static_cast<int>(d.kLen), CV_16S,
                        const_cast<int16_t*>(d.bank.data() + i * d.kLen));
    const auto run = [&] {
      size_t best = 0;
      double top = -1e300;
      for (size_t i = 0; i < rows.size(); ++i) {
        const double v = q.dot(rows[i]);
        if (v > top) {
          top = v;
          best = i;
        }
      }
      return std::make_pair(best, top);
    };
    const auto want = k::variants_of(k::CpuLevel::kScalar)
                          .bank_dot_max(d.query.data(), d.bank.data(), d.kNeurons, d.kLen, d.kLen);
    if (run() != std::make_pair(static_cast<size_t>(want.index), static_cast<double>(want.dot))) {
      st.SkipWithError("result differs from the scalar reference");
      return;
    }
    for (auto _ : st) benchmark::DoNotOptimize(run());
    st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * d.kNeurons * d.kLen * 2));
  });
}

}  // namespace

void register_kernel_benchmarks() {
  const k::CpuLevel hw = k::hardware_level();
  for (k::CpuLevel level : k::kAllLevels) {
    if (level > hw) break;
    register_sad(level);
  }
  register_sad_opencv();
  for (k::CpuLevel level : k::kAllLevels) {
    if (level > hw) break;
    register_bank(level);
  }
  register_bank_opencv();
  for (k::CpuLevel level : k::kAllLevels) {
    if (level > hw) break;
    register_block(level);
  }
  register_block_opencv();
  for (k::CpuLevel level : k::kAllLevels) {
    if (level > hw) break;
    register_gather(level);
  }
  for (k::CpuLevel level : k::kAllLevels) {
    if (level > hw) break;
    register_shade(level);
  }
  register_shade_opencv();
  for (k::CpuLevel level : k::kAllLevels) {
    if (level > hw) break;
    register_dot(level);
  }
  register_dot_opencv();
  register_opencv_only();
  register_ceiling(hw);
}

}  // namespace headtrack::bench
