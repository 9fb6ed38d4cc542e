#include <gtest/gtest.h>

#include <random>

#include "smoothing/median_filter.hpp"
#include "support/test_support.hpp"

namespace headtrack::smoothing {
namespace {

void expect_point(const cv::Point3d& a, const cv::Point3d& b) {
  EXPECT_DOUBLE_EQ(a.x, b.x);
  EXPECT_DOUBLE_EQ(a.y, b.y);
  EXPECT_DOUBLE_EQ(a.z, b.z);
}

TEST(MedianFilter, FewerThanFourUseWhatThereIs) {
  MedianFilter f;
  expect_point(f.push({1, 10, 100}), {1, 10, 100});    // one: itself
  expect_point(f.push({3, 30, 300}), {2, 20, 200});    // two: their mean
  expect_point(f.push({2, 50, 200}), {2, 30, 200});    // three: the middle one per coordinate
  expect_point(f.push({10, 0, 250}), {2.5, 20, 225});  // four: mean of the two middle values
  EXPECT_EQ(f.count(), 4);
}

TEST(MedianFilter, UsesOnlyTheLastFour) {
  MedianFilter f;
  for (double v : {100.0, 100.0, 100.0, 100.0}) f.push({v, -v, v});
  // Four new positions push the old ones out; a single outlier among them does not move the median far.
  f.push({1, -1, 1});
  f.push({2, -2, 2});
  f.push({1000, -1000, 1000});
  expect_point(f.push({3, -3, 3}), {2.5, -2.5, 2.5});
  expect_point(f.push({4, -4, 4}), {3.5, -3.5, 3.5});  // {2, 1000, 3, 4}
}

TEST(MedianFilter, RejectsSingleOutliersAndResets) {
  MedianFilter f;
  for (int i = 0; i < 10; ++i) f.push({5, 5, 1500});
  const cv::Point3d jump = f.push({500, -500, 3000});
  expect_point(jump, {5, 5, 1500});
  f.reset();
  EXPECT_EQ(f.count(), 0);
  expect_point(f.push({7, 8, 9}), {7, 8, 9});
}

TEST(MedianFilter, MatchesASortedReferenceOnRandomInput) {
  std::mt19937_64 rng(test::seed());
  std::normal_distribution<double> n(0, 10);
  MedianFilter f(4);
  std::vector<double> xs;
  for (int i = 0; i < 200; ++i) {
    const cv::Point3d p(n(rng), n(rng), 1000 + n(rng));
    xs.push_back(p.x);
    const cv::Point3d m = f.push(p);
    std::vector<double> last(xs.end() - std::min<ptrdiff_t>(4, static_cast<ptrdiff_t>(xs.size())), xs.end());
    std::sort(last.begin(), last.end());
    const size_t k = last.size();
    const double want = k % 2 == 1 ? last[k / 2] : 0.5 * (last[k / 2 - 1] + last[k / 2]);
    ASSERT_DOUBLE_EQ(m.x, want) << "at sample " << i;
  }
}

TEST(MedianFilter, WindowIsChecked) {
  EXPECT_THROW(MedianFilter(0), std::invalid_argument);
  EXPECT_THROW(MedianFilter(17), std::invalid_argument);
  MedianFilter one(1);
  one.push({1, 1, 1});
  expect_point(one.push({2, 2, 2}), {2, 2, 2});
}

}  // namespace
}  // namespace headtrack::smoothing
