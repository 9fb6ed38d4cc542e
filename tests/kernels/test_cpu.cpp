#include <gtest/gtest.h>

#include "headtrack/kernels/cpu.hpp"
#include "headtrack/kernels/variants.hpp"
#include "support/test_support.hpp"

#include <cstdlib>

namespace headtrack::kernels {
namespace {

TEST(Cpu, LevelNamesRoundTrip) {
  for (CpuLevel l : kAllLevels) EXPECT_EQ(parse_level(level_name(l)), l);
  EXPECT_EQ(parse_level("native"), hardware_level());
  EXPECT_FALSE(parse_level("avx3").has_value());
  EXPECT_FALSE(parse_level("").has_value());
}

TEST(Cpu, FeaturesAreConsistent) {
  const CpuFeatures& f = detect_cpu();
  EXPECT_TRUE(f.sse2) << "every x86-64 CPU has SSE2";
  if (f.avx2) {
    EXPECT_TRUE(f.os_ymm) << "AVX2 counts only with YMM state enabled";
  }
  if (f.avx512bw) {
    EXPECT_TRUE(f.os_zmm);
  }
  EXPECT_GE(hardware_level(), CpuLevel::kSse2);
}

TEST(Cpu, TablesAreCompleteAndClampedToHardware) {
  for (CpuLevel l : kAllLevels) {
    const Table& t = table_for(l);
    EXPECT_NE(t.sad, nullptr);
    EXPECT_NE(t.bank_winner, nullptr);
    EXPECT_NE(t.bank_sads, nullptr);
    EXPECT_NE(t.block_sad, nullptr);
    EXPECT_NE(t.sad_run, nullptr);
    EXPECT_NE(t.gather, nullptr);
    EXPECT_NE(t.shade_row, nullptr);
    EXPECT_NE(t.som_update, nullptr);
    EXPECT_NE(t.screen_row, nullptr);
    EXPECT_NE(t.block_sums, nullptr);
    if (l > hardware_level()) {
      EXPECT_EQ(&t, &table_for(hardware_level()));
    }
  }
  EXPECT_STREQ(table_for(CpuLevel::kScalar).names.sad, "scalar");
  EXPECT_EQ(table_for(CpuLevel::kScalar).sad, variants_of(CpuLevel::kScalar).sad);
}

TEST(Cpu, ALevelWithoutItsOwnVariantKeepsTheOneBelow) {
  if (hardware_level() < CpuLevel::kAvx512) GTEST_SKIP() << "no AVX-512 on this CPU";
  EXPECT_EQ(variants_of(CpuLevel::kAvx512).sad_run, nullptr);
  EXPECT_EQ(table_for(CpuLevel::kAvx512).sad_run, variants_of(CpuLevel::kAvx2).sad_run);
  EXPECT_STREQ(table_for(CpuLevel::kAvx512).names.sad_run, "avx2");
}

// HEADTRACK_CPU=avx512 on a CPU without AVX-512 used to run the avx2 kernels in silence, and CI's
// "every level forced" passed a level that never ran. Now the clamp is said, and under
// HEADTRACK_REQUIRE_DATA=1 (CI) this test fails on it.
TEST(Cpu, TheLevelHeadtrackCpuAsksForIsTheOneThatRuns) {
  const EnvLevel env = level_from_environment();
  ASSERT_TRUE(env.error.empty()) << env.error;
  if (!env.warning.empty()) HEADTRACK_MISSING() << env.warning;
  if (const char* asked = std::getenv("HEADTRACK_CPU"); asked != nullptr && *asked != '\0') {
    EXPECT_EQ(env.level, *parse_level(asked));
  }
}

TEST(Cpu, SelectLevelForcesAndClamps) {
  const CpuLevel before = active_level();
  EXPECT_EQ(select_level(CpuLevel::kScalar), CpuLevel::kScalar);
  EXPECT_EQ(active_level(), CpuLevel::kScalar);
  EXPECT_EQ(&active(), &table_for(CpuLevel::kScalar));
  EXPECT_EQ(select_level(CpuLevel::kAvx512), hardware_level());
  select_level(before);
}

}  // namespace
}  // namespace headtrack::kernels
