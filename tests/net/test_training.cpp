// Training of the banks: pairwise averaging for the recognizer, Kohonen SOM for the detector and tracker.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "headtrack/kernels/cpu.hpp"
#include "net/training.hpp"
#include "support/test_support.hpp"

namespace headtrack::net {
namespace {

// A training "recording": 512 vectors along a smooth path through a few random poses, each frame with
// a little noise, like the correlated vectors of thesis 5.2.2.
SomBank recording(int w, int h, size_t frames, uint64_t seed) {
  std::mt19937_64 rng(seed);
  SomBank set(w, h, frames);
  const size_t len = set.length();
  const int poses = 8;
  std::vector<std::vector<float>> pose(poses, std::vector<float>(len));
  for (auto& p : pose) {
    // Low-frequency content: a random walk along the vector, as neighbouring pixels of a face.
    float v = static_cast<float>(rng() % 256);
    for (auto& x : p) {
      v = std::clamp(v + static_cast<float>(static_cast<int>(rng() % 21) - 10), 0.f, 255.f);
      x = v;
    }
  }
  std::vector<uint8_t> frame(len);
  for (size_t f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) * (poses - 1) / static_cast<double>(frames - 1);
    const auto a = std::min(static_cast<size_t>(t), static_cast<size_t>(poses - 2));
    const auto u = static_cast<float>(t - static_cast<double>(a));
    for (size_t i = 0; i < len; ++i) {
      const float x =
          (1 - u) * pose[a][i] + u * pose[a + 1][i] + static_cast<float>(static_cast<int>(rng() % 11) - 5);
      frame[i] = static_cast<uint8_t>(std::clamp(x + 0.5f, 0.f, 255.f));
    }
    set.push_back(frame.data());
  }
  return set;
}

// FNV-1a of a bank's bytes.
uint64_t digest(const SomBank& bank) {
  uint64_t h = 1469598103934665603ull;
  for (uint8_t b : bank.data()) {
    h ^= b;
    h *= 1099511628211ull;
  }
  return h;
}

SomBank pick(const SomBank& set, const std::vector<size_t>& idx) {
  SomBank out(set.width(), set.height());
  for (size_t i : idx) out.push_back(set.vector(i));
  return out;
}

// The maps of a fixed set and seed, as the first implementation trained them (before the fused SIMD
// update, in-place rewrites and hoisted buffers): the speed-ups must not change a single byte.
TEST(TrainSom, SameMapsAsTheFirstImplementation) {
  const SomBank set = recording(20, 24, 512, 7);
  EXPECT_EQ(digest(train_som(set, 64, {}, 3)), 0x30f199c07dadce78ull);
  EXPECT_EQ(digest(train_som(set, 8, {}, 3)), 0xdf3c055a96bbf7d3ull);
  for (kernels::CpuLevel level : kernels::kAllLevels) {
    // table_for clamps a level to the hardware; every level's som_update and bank_winner run here.
    EXPECT_EQ(digest(train_som(set, 8, {}, 3, kernels::table_for(level))), 0xdf3c055a96bbf7d3ull)
        << kernels::level_name(level);
  }
}

// The update step train_som runs (kernels::Table::som_update; its variants are checked bit for bit
// in tests/kernels) is eq. 6.6 with the weights rounded half up to bytes.
TEST(TrainSom, UpdateStepIsTheKohonenRule) {
  float w[3] = {10.f, 200.f, 100.f};
  const uint8_t x[3] = {20, 100, 100};
  uint8_t b[3];
  const uint32_t s = kernels::table_for(kernels::CpuLevel::kScalar).som_update(w, x, 0.25f, 3, b);
  EXPECT_FLOAT_EQ(w[0], 12.5f);
  EXPECT_FLOAT_EQ(w[1], 175.f);
  EXPECT_FLOAT_EQ(w[2], 100.f);
  EXPECT_EQ(b[0], 13);  // 12.5 rounds half up
  EXPECT_EQ(b[1], 175);
  EXPECT_EQ(s, 13u + 175u + 100u);
}

TEST(TrainRecognizer, AveragesConsecutivePairsRoundingHalfUp) {
  SomBank set(6, 8);
  const size_t len = set.length();
  std::vector<uint8_t> a(len), b(len), c(len);
  for (size_t i = 0; i < len; ++i) {
    a[i] = static_cast<uint8_t>(i);
    b[i] = static_cast<uint8_t>(i % 2 == 0 ? i + 1 : i);  // odd sums round up
    c[i] = 255;
  }
  set.push_back(a.data());
  set.push_back(b.data());
  set.push_back(c.data());
  set.push_back(a.data());
  set.push_back(c.data());  // odd one out: kept as it is
  const SomBank r = train_recognizer(set);
  ASSERT_EQ(r.count(), 3u);
  for (size_t i = 0; i < len; ++i) {
    EXPECT_EQ(r.vector(0)[i], (a[i] + b[i] + 1) / 2);
    EXPECT_EQ(r.vector(1)[i], (255 + a[i] + 1) / 2);
    EXPECT_EQ(r.vector(2)[i], 255);
  }
  EXPECT_EQ(r.sum(1), kernels::byte_sum(r.vector(1), len));
}

TEST(TrainRecognizer, Makes256From512) {
  const SomBank set = recording(24, 30, 512, test::seed());
  const SomBank r = train_recognizer(set);
  ASSERT_EQ(r.count(), 256u);
  for (size_t k : {size_t{0}, size_t{100}, size_t{255}}) {
    for (size_t i = 0; i < r.length(); ++i) {
      ASSERT_EQ(r.vector(k)[i], (set.vector(2 * k)[i] + set.vector(2 * k + 1)[i] + 1) / 2);
    }
  }
  // Every training vector is close to its pair's average: the recognizer still represents all of them.
  EXPECT_LT(quantization_error(r, set), 2.0);
}

TEST(TrainSom, ReducesQuantizationError) {
  const SomBank set = recording(30, 36, 512, test::seed());
  for (size_t k : {size_t{64}, size_t{8}}) {
    std::vector<size_t> even, random;
    std::mt19937_64 rng(test::seed() + k);
    for (size_t j = 0; j < k; ++j) {
      even.push_back(j * set.count() / k);
      random.push_back(rng() % set.count());
    }
    const double qe_even = quantization_error(pick(set, even), set);
    const double qe_random = quantization_error(pick(set, random), set);
    const SomBank som = train_som(set, k, {}, test::seed());
    ASSERT_EQ(som.count(), k);
    ASSERT_EQ(som.length(), set.length());
    const double qe = quantization_error(som, set);
    RecordProperty("qe_k" + std::to_string(k), std::to_string(qe));
    std::printf("k=%zu: quantization error %.3f %% (evenly spaced samples %.3f %%, random samples %.3f %%)\n",
                k, qe, qe_even, qe_random);
    EXPECT_LT(qe, qe_even * 0.95);
    EXPECT_LT(qe, qe_random * 0.95);
    // Against the map training starts from (same seed, learning rate 0, no convergence phase).
    SomParams frozen;
    frozen.epochs = 1;
    frozen.alpha_start = frozen.alpha_end = 1e-12;
    frozen.centroid_passes = 0;
    const double qe_start = quantization_error(train_som(set, k, frozen, test::seed()), set);
    EXPECT_LT(qe, qe_start * 0.95) << "start " << qe_start;
  }
}

TEST(TrainSom, DeterministicForASeedAtEveryLevel) {
  const SomBank set = recording(20, 24, 256, test::seed());
  const SomBank a = train_som(set, 16, {}, 42);
  EXPECT_EQ(a, train_som(set, 16, {}, 42));
  for (kernels::CpuLevel level : kernels::kAllLevels) {
    EXPECT_EQ(a, train_som(set, 16, {}, 42, kernels::table_for(level))) << kernels::level_name(level);
  }
  EXPECT_FALSE(a == train_som(set, 16, {}, 43));
}

TEST(TrainSom, MapIsOrdered) {
  // The 1-D map keeps the recording's order: neighbouring map vectors are closer to each other than
  // vectors far apart on the map (the Gaussian hat's point).
  const SomBank set = recording(20, 24, 512, test::seed());
  const SomBank som = train_som(set, 16, {}, test::seed());
  const auto& sad = kernels::active().sad;
  double near = 0, far = 0;
  for (size_t j = 0; j + 1 < som.count(); ++j) near += sad(som.vector(j), som.vector(j + 1), som.length());
  for (size_t j = 0; j + 8 < som.count(); ++j) far += sad(som.vector(j), som.vector(j + 8), som.length());
  EXPECT_LT(near / 15, far / 8);
}

TEST(TrainSom, RejectsBadArguments) {
  const SomBank set = recording(10, 12, 20, 1);
  EXPECT_THROW(train_som(SomBank(10, 12), 8, {}, 1), std::invalid_argument);
  EXPECT_THROW(train_som(set, 0, {}, 1), std::invalid_argument);
  SomParams p;
  p.epochs = 0;
  EXPECT_THROW(train_som(set, 8, p, 1), std::invalid_argument);
  EXPECT_THROW(quantization_error(SomBank(11, 12), set), std::invalid_argument);
}

// Thesis 5.3.3: one detector network trained on person after person without re-initializing. Continuing
// on a second set keeps the map's size, is deterministic for a seed, fits the second set far better than
// the first map did, and is not the map a fresh training on the second set gives (it started elsewhere).
TEST(ContinueSom, LearnsTheNextSetFromTheCurrentMap) {
  const uint64_t seed = test::seed();
  const SomBank a = recording(20, 24, 256, seed), b = recording(20, 24, 256, seed + 1000);
  const SomBank first = train_som(a, 16, {}, 5);
  const SomBank both = continue_som(first, b, {}, 6);
  EXPECT_EQ(both.count(), 16u);
  EXPECT_EQ(digest(both), digest(continue_som(first, b, {}, 6)));
  EXPECT_NE(digest(both), digest(continue_som(first, b, {}, 7)));
  EXPECT_LT(quantization_error(both, b), 0.5 * quantization_error(first, b));
  EXPECT_NE(digest(both), digest(train_som(b, 16, {}, 6)));
  EXPECT_THROW(continue_som(first, SomBank(20, 24), {}, 1), std::invalid_argument);
  EXPECT_THROW(continue_som(SomBank(20, 24), b, {}, 1), std::invalid_argument);
  EXPECT_THROW(continue_som(first, recording(22, 24, 16, 1), {}, 1), std::invalid_argument);
}

}  // namespace
}  // namespace headtrack::net
