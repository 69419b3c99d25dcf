#include "core/option_error.h"

#include <string>

#include <gtest/gtest.h>

namespace orientrack {
namespace {

TEST(OptionError, NamesTypeFieldValueAndRule) {
  EXPECT_EQ(OptionError("EstimatorOptions", "gyro_noise_rad_s_sqrt_hz", -1.0, "must be > 0"),
            "EstimatorOptions::gyro_noise_rad_s_sqrt_hz = -1: must be > 0");
}

TEST(OptionError, PrintsValuesAsPercentG) {
  EXPECT_EQ(OptionError("T", "f", 0.25, "r"), "T::f = 0.25: r");
  EXPECT_EQ(OptionError("T", "f", 100000, "r"), "T::f = 100000: r");
  EXPECT_EQ(OptionError("T", "f", 1e-9, "r"), "T::f = 1e-09: r");
}

TEST(OptionError, FailOptionSetsErrorAndReturnsFalse) {
  std::string error;
  EXPECT_FALSE(FailOption("StitchOptions", "width_px", 7, "must be even", &error));
  EXPECT_EQ(error, "StitchOptions::width_px = 7: must be even");
  EXPECT_FALSE(FailOption("StitchOptions", "width_px", 7, "must be even", nullptr));
}

}  // namespace
}  // namespace orientrack
