#include "eval/plots.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace orientrack {
namespace {

constexpr double kToleranceDeg = 1e-9;

TEST(UnwrapAnglesDeg, CrossingPlusMinus180StaysContinuous) {
  const std::vector<double> unwrapped = UnwrapAnglesDeg({170.0, 179.0, -179.0, -170.0, 175.0});
  const std::vector<double> expected = {170.0, 179.0, 181.0, 190.0, 175.0};
  ASSERT_EQ(unwrapped.size(), expected.size());
  for (size_t k = 0; k < expected.size(); ++k) {
    EXPECT_NEAR(unwrapped[k], expected[k], kToleranceDeg) << k;
  }
}

TEST(UnwrapAnglesDeg, KeepsFullTurnsAndSkipsNonFinite) {
  // Yaw turning steadily by 100 deg per sample: two full turns come out as 0..720.
  std::vector<double> wrapped;
  for (int k = 0; k <= 7; ++k) wrapped.push_back(std::remainder(100.0 * k, 360.0));
  wrapped.insert(wrapped.begin() + 3, std::nan(""));
  const std::vector<double> unwrapped = UnwrapAnglesDeg(wrapped);
  EXPECT_TRUE(std::isnan(unwrapped[3]));
  EXPECT_NEAR(unwrapped.back(), 700.0, kToleranceDeg);
  EXPECT_NEAR(unwrapped[0], 0.0, kToleranceDeg);
}

TEST(PlotCostPerIteration, DrawsBackEndsWithDifferentCostScales) {
  if (!GnuplotAvailable()) GTEST_SKIP() << "gnuplot is not installed";
  char pattern[] = "/tmp/plots_test.XXXXXX";
  ASSERT_NE(mkdtemp(pattern), nullptr);
  const std::string png = std::string(pattern) + "/cost.png";
  CostSeries weighted{"ceres_lm (cost weighted)", {4.0e6, 1.0e5, 9.0e4}};
  CostSeries report{"pgd (cost report)", {12.0, 3.0, 2.5, 2.4}};
  PlotOptions options;
  options.title = "imuRaw1.p: cost per iteration";
  std::string error;
  EXPECT_TRUE(PlotCostPerIteration({weighted, report}, options, png, &error)) << error;
  struct stat info;
  EXPECT_EQ(stat(png.c_str(), &info), 0);
  EXPECT_GT(info.st_size, 1000);
  std::system(("rm -rf '" + std::string(pattern) + "'").c_str());
}

}  // namespace
}  // namespace orientrack
