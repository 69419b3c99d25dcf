#include "io/parse_number.h"

#include <clocale>
#include <string>

#include <gtest/gtest.h>

#include "io/csv.h"

namespace orientrack {
namespace {

TEST(ParseDouble, ReadsDecimalAndExponentForms) {
  double value = 0.0;
  ASSERT_EQ(ParseDouble("1.5", &value), NumberParse::kOk);
  EXPECT_EQ(value, 1.5);
  ASSERT_EQ(ParseDouble("1e-3", &value), NumberParse::kOk);
  EXPECT_EQ(value, 1e-3);
  ASSERT_EQ(ParseDouble("-2.25E+2", &value), NumberParse::kOk);
  EXPECT_EQ(value, -225.0);
  ASSERT_EQ(ParseDouble("+3", &value), NumberParse::kOk);
  EXPECT_EQ(value, 3.0);
  ASSERT_EQ(ParseDouble(".5", &value), NumberParse::kOk);
  EXPECT_EQ(value, 0.5);
}

TEST(ParseDouble, RejectsDecimalCommaAndPartialNumbers) {
  double value = 7.0;
  EXPECT_EQ(ParseDouble("1,5", &value), NumberParse::kNotANumber);
  EXPECT_EQ(ParseDouble("1.5x", &value), NumberParse::kNotANumber);
  EXPECT_EQ(ParseDouble(" 1.5", &value), NumberParse::kNotANumber);
  EXPECT_EQ(ParseDouble("", &value), NumberParse::kNotANumber);
  EXPECT_EQ(ParseDouble("+", &value), NumberParse::kNotANumber);
  EXPECT_EQ(ParseDouble("+-1", &value), NumberParse::kNotANumber);
  EXPECT_EQ(ParseDouble("0x10", &value), NumberParse::kNotANumber);
  EXPECT_EQ(value, 7.0);  // untouched on failure
}

TEST(ParseDouble, RejectsNonFiniteAndOutOfRange) {
  double value = 0.0;
  EXPECT_EQ(ParseDouble("nan", &value), NumberParse::kNotFinite);
  EXPECT_EQ(ParseDouble("-inf", &value), NumberParse::kNotFinite);
  EXPECT_EQ(ParseDouble("1e999", &value), NumberParse::kOutOfRange);
}

// Under a locale with a decimal comma, strtod would read "1.5" as 1; from_chars does not care.
TEST(ParseDouble, DecimalCommaLocaleDoesNotChangeResults) {
  const char* previous = std::setlocale(LC_NUMERIC, nullptr);
  const std::string saved = previous != nullptr ? previous : "C";
  const char* installed = nullptr;
  for (const char* name :
       {"de_DE.UTF-8", "de_DE.utf8", "de_DE", "fr_FR.UTF-8", "fr_FR.utf8", "fr_FR"}) {
    if (std::setlocale(LC_NUMERIC, name) != nullptr) {
      installed = name;
      break;
    }
  }
  if (installed == nullptr) {
    GTEST_SKIP() << "no de_DE or fr_FR locale installed (ParseDouble's other tests still ran)";
  }
  double value = 0.0;
  const NumberParse dot = ParseDouble("1.5", &value);
  const double dot_value = value;
  const NumberParse comma = ParseDouble("1,5", &value);
  Trajectory trajectory;
  std::string error;
  const bool parsed = ParseTrajectoryCsv("t,qw,qx,qy,qz\n0.25,1,0,0,0\n1.5,0.5,0.5,0.5,0.5\n",
                                         "traj.csv", &trajectory, &error);
  const std::string written = TrajectoryCsvText(trajectory, TrajectoryCsvFormat::kQuaternion);
  std::setlocale(LC_NUMERIC, saved.c_str());

  EXPECT_EQ(dot, NumberParse::kOk) << installed;
  EXPECT_EQ(dot_value, 1.5) << installed;
  EXPECT_EQ(comma, NumberParse::kNotANumber) << installed;
  ASSERT_TRUE(parsed) << error;
  ASSERT_EQ(trajectory.size(), 2u);
  EXPECT_EQ(trajectory.timestamp_s[1], 1.5);
  EXPECT_EQ(written.substr(0, 28), "t,qw,qx,qy,qz\n0.250000000,1.") << installed;
}

}  // namespace
}  // namespace orientrack
