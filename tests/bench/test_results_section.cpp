// bench/results_section.hpp: the one writer of bench/RESULTS.md's marked sections (bench_pipeline,
// bench_training, `headtrack bench-kernels`): a section is replaced in place, everything else kept.
#include "results_section.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

#include "support/test_support.hpp"

namespace headtrack::bench {
namespace {

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void write(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

TEST(ResultsSection, AppendsANewSectionAndReplacesItInPlaceKeepingTheRest) {
  test::TempDir dir;
  const auto file = dir.path() / "RESULTS.md";
  write(file, "# Results\n\nintro\n<!-- a:begin -->\nold a\n<!-- a:end -->\n\nnotes after a\n");
  write_results_section(file, "b", "table b\n");
  write_results_section(file, "a", "new a\n");
  EXPECT_EQ(read(file),
            "# Results\n\nintro\n<!-- a:begin -->\nnew a\n<!-- a:end -->\n\nnotes after a\n\n"
            "<!-- b:begin -->\ntable b\n<!-- b:end -->\n");
}

TEST(ResultsSection, CreatesTheFile) {
  test::TempDir dir;
  const auto file = dir.path() / "RESULTS.md";
  write_results_section(file, "k", "x\n");
  EXPECT_EQ(read(file), "<!-- k:begin -->\nx\n<!-- k:end -->\n");
}

TEST(ResultsSection, OneMarkerAloneIsAnErrorAndTheFileIsLeftAsItWas) {
  test::TempDir dir;
  const auto file = dir.path() / "RESULTS.md";
  const std::string before = "text\n<!-- a:begin -->\nhalf a section\n";
  write(file, before);
  try {
    write_results_section(file, "a", "new\n");
    FAIL() << "no error for a lone begin marker";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("RESULTS.md: has only one of the markers"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(read(file), before);
}

}  // namespace
}  // namespace headtrack::bench
