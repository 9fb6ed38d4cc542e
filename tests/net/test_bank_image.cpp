// Banks saved as images a person can look at, and loaded back bit-exact; bad files are refused by name.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "io/frame_source.hpp"
#include "net/bank_image.hpp"
#include "support/test_support.hpp"

namespace headtrack::net {
namespace {

SomBank random_bank(int w, int h, size_t count, uint64_t seed) {
  std::mt19937_64 rng(seed);
  SomBank bank(w, h);
  std::vector<uint8_t> v(bank.length());
  for (size_t i = 0; i < count; ++i) {
    for (auto& b : v) b = static_cast<uint8_t>(rng());
    bank.push_back(v.data());
  }
  return bank;
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(BankImage, RoundTripIsBitExact) {
  test::TempDir dir;
  for (const auto& [w, h, count] :
       {std::tuple{48, 80, 256}, std::tuple{36, 48, 64}, std::tuple{36, 48, 8}, std::tuple{9, 11, 19}}) {
    const SomBank bank = random_bank(w, h, count, test::seed() + count);
    const auto file = dir.path() / ("bank_" + std::to_string(count) + ".png");
    save_bank_image(file, bank);
    const cv::Mat img = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(img.type(), CV_8UC1);
    const int cols = std::min<int>(static_cast<int>(count), kBankImageColumns);
    EXPECT_EQ(img.cols, cols * w);
    EXPECT_EQ(img.rows, (static_cast<int>(count) + cols - 1) / cols * h);
    EXPECT_EQ(img.at<uint8_t>(0, 0), kOutsideGray);  // a corner is outside the ellipse
    EXPECT_EQ(load_bank_image(file, w, h, count), bank);
  }
  // Nothing but the files themselves: no temporaries left behind.
  size_t files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 4u);
}

TEST(BankImage, OverwritesAnExistingFile) {
  test::TempDir dir;
  const auto file = dir.path() / "tracker.png";
  save_bank_image(file, random_bank(20, 24, 8, 1));
  const SomBank b = random_bank(20, 24, 8, 2);
  save_bank_image(file, b);
  EXPECT_EQ(load_bank_image(file, 20, 24, 8), b);
}

TEST(BankImage, RefusesWrongFilesByName) {
  test::TempDir dir;
  const auto file = dir.path() / "detector.png";
  save_bank_image(file, random_bank(36, 48, 64, 3));

  EXPECT_NE(error_of([&] { load_bank_image(dir.path() / "missing.png", 36, 48, 64); }).find("missing.png"),
            std::string::npos);
  const std::string wrong_size = error_of([&] { load_bank_image(file, 40, 48, 64); });
  EXPECT_NE(wrong_size.find("detector.png"), std::string::npos) << wrong_size;
  EXPECT_NE(wrong_size.find("40x48"), std::string::npos) << wrong_size;
  EXPECT_NE(error_of([&] { load_bank_image(file, 36, 48, 8); }).find("detector.png"), std::string::npos);
  // Fewer faces than tiles in a full row count: the unused tiles are not gray.
  EXPECT_NE(error_of([&] { load_bank_image(file, 36, 48, 60); }).find("not gray"), std::string::npos);

  // A scribble outside the ellipses (or a grid of another face size that happens to fit).
  cv::Mat img = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  img.at<uint8_t>(0, 0) = 0;
  const auto scribbled = dir.path() / "scribbled.png";
  cv::imwrite(scribbled.string(), img);
  EXPECT_NE(error_of([&] { load_bank_image(scribbled, 36, 48, 64); }).find("scribbled.png"),
            std::string::npos);

  cv::Mat colour;
  cv::cvtColor(cv::imread(file.string(), cv::IMREAD_UNCHANGED), colour, cv::COLOR_GRAY2BGR);
  const auto coloured = dir.path() / "colour.png";
  cv::imwrite(coloured.string(), colour);
  EXPECT_NE(error_of([&] { load_bank_image(coloured, 36, 48, 64); }).find("grayscale"), std::string::npos);

  const auto junk = dir.path() / "junk.png";
  std::ofstream(junk) << "not an image";
  EXPECT_NE(error_of([&] { load_bank_image(junk, 36, 48, 64); }).find("junk.png"), std::string::npos);
}

TEST(BankImage, SaveFailureNamesTheFileAndLeavesNothing) {
  test::TempDir dir;
  const auto file = dir.path() / "no_such_folder" / "bank.png";
  EXPECT_NE(error_of([&] { save_bank_image(file, random_bank(10, 12, 4, 5)); }).find("bank.png"),
            std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(file));
}

}  // namespace
}  // namespace headtrack::net
