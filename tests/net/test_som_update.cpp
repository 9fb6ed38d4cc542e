// The SOM update step (net/som_update.hpp): every instruction-set level gives the scalar reference's
// bits (weights, bytes and byte sum), on lengths with and without tails.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "headtrack/kernels/cpu.hpp"
#include "net/som_update.hpp"
#include "support/test_support.hpp"

namespace headtrack::net {
namespace {

TEST(SomUpdate, EveryLevelMatchesTheScalarReference) {
  std::mt19937_64 rng(test::seed());
  std::uniform_real_distribution<float> weight(0.f, 255.f), rate(0.f, 1.f);
  for (size_t len : {size_t{0}, size_t{1}, size_t{7}, size_t{8}, size_t{15}, size_t{16}, size_t{17},
                     size_t{33}, size_t{1508}}) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<float> w(len);
      std::vector<uint8_t> x(len);
      for (size_t i = 0; i < len; ++i) {
        w[i] = weight(rng);
        x[i] = static_cast<uint8_t>(rng());
      }
      // Weights on the rounding boundaries too.
      if (len > 2) {
        w[0] = 254.5f;
        w[1] = 0.5f;
      }
      const float r = trial == 0 ? 1.f : rate(rng);
      std::vector<float> w_ref = w;
      std::vector<uint8_t> b_ref(len + 1, 0xA5);
      const uint32_t s_ref =
          som_update(w_ref.data(), x.data(), r, len, b_ref.data(), kernels::CpuLevel::kScalar);
      uint32_t sum = 0;
      for (size_t i = 0; i < len; ++i) sum += b_ref[i];
      ASSERT_EQ(s_ref, sum);
      ASSERT_EQ(b_ref[len], 0xA5) << "wrote past the bytes";
      for (kernels::CpuLevel level : kernels::kAllLevels) {
        std::vector<float> wl = w;
        std::vector<uint8_t> bl(len + 1, 0xA5);
        const uint32_t s = som_update(wl.data(), x.data(), r, len, bl.data(), level);
        EXPECT_EQ(s, s_ref) << kernels::level_name(level) << " len " << len;
        EXPECT_EQ(std::memcmp(wl.data(), w_ref.data(), len * sizeof(float)), 0)
            << kernels::level_name(level) << " len " << len << ": weights differ";
        EXPECT_EQ(bl, b_ref) << kernels::level_name(level) << " len " << len;
      }
    }
  }
}

TEST(SomUpdate, ReferenceIsTheKohonenRule) {
  float w[3] = {10.f, 200.f, 100.f};
  const uint8_t x[3] = {20, 100, 100};
  uint8_t b[3];
  const uint32_t s = som_update(w, x, 0.25f, 3, b, kernels::CpuLevel::kScalar);
  EXPECT_FLOAT_EQ(w[0], 12.5f);
  EXPECT_FLOAT_EQ(w[1], 175.f);
  EXPECT_FLOAT_EQ(w[2], 100.f);
  EXPECT_EQ(b[0], 13);  // 12.5 rounds half up
  EXPECT_EQ(b[1], 175);
  EXPECT_EQ(s, 13u + 175u + 100u);
}

}  // namespace
}  // namespace headtrack::net
