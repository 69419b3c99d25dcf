#include "estimator/solve_summary.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "io/json.h"

namespace orientrack {
namespace {

using nlohmann::ordered_json;
using ::testing::HasSubstr;

// Every field different from its default and from the others.
SolveSummary SampleSummary() {
  SolveSummary s;
  s.imu = "data/imuRaw1.p";
  s.sensor = "ece276a";
  s.backend = "ceres_lm";
  s.cost_model = "weighted";
  s.samples = 5645;
  s.nodes = 270;
  s.iterations = 7;
  s.initial_cost = 12391.347113454254;
  s.final_cost = 0.1 + 0.2;
  s.converged = true;
  s.termination = "CONVERGENCE (no node turned by more than 0.001 rad in the last step)";
  s.solve_time_s = 0.0071234;
  s.gyro_zero_rate_level_rad_s = Eigen::Vector3d(6.316239060001612, 6.346550148871378, 6.25);
  s.gyro_bias_knots_rad_s = {Eigen::Vector3d(1e-3, -2e-4, 3e-5),
                             Eigen::Vector3d(-1.0 / 3.0, 0, 1e-300)};
  s.bias_knot_spacing_s = 10.0;
  for (int k = 0; k < 9; ++k) s.gyro_error_matrix(k / 3, k % 3) = 0.001 * (k + 1);
  s.accel_bias_g = Eigen::Vector3d(0.01, -0.02, 0.03);
  s.accel_scale_error = Eigen::Vector3d(-0.04, 0.05, -0.06);
  s.static_period_s = 7.773403882980347;
  s.rest_periods = 3;
  s.gyro_dropouts = 2;
  s.duplicates_dropped = 1;
  s.gaps = 4;
  s.iteration_costs = {12391.347113454254, 100.5, 0.3};
  s.iteration_time_s = {0.0, 0.001, 0.002};
  return s;
}

void ExpectSameSummary(const SolveSummary& a, const SolveSummary& b) {
  EXPECT_EQ(a.imu, b.imu);
  EXPECT_EQ(a.sensor, b.sensor);
  EXPECT_EQ(a.backend, b.backend);
  EXPECT_EQ(a.cost_model, b.cost_model);
  EXPECT_EQ(a.samples, b.samples);
  EXPECT_EQ(a.nodes, b.nodes);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.initial_cost, b.initial_cost);
  EXPECT_EQ(a.final_cost, b.final_cost);
  EXPECT_EQ(a.converged, b.converged);
  EXPECT_EQ(a.termination, b.termination);
  EXPECT_EQ(a.solve_time_s, b.solve_time_s);
  EXPECT_EQ(a.gyro_zero_rate_level_rad_s, b.gyro_zero_rate_level_rad_s);
  EXPECT_EQ(a.gyro_bias_knots_rad_s, b.gyro_bias_knots_rad_s);
  EXPECT_EQ(a.bias_knot_spacing_s, b.bias_knot_spacing_s);
  EXPECT_EQ(a.gyro_error_matrix, b.gyro_error_matrix);
  EXPECT_EQ(a.accel_bias_g, b.accel_bias_g);
  EXPECT_EQ(a.accel_scale_error, b.accel_scale_error);
  EXPECT_EQ(a.static_period_s, b.static_period_s);
  EXPECT_EQ(a.rest_periods, b.rest_periods);
  EXPECT_EQ(a.gyro_dropouts, b.gyro_dropouts);
  EXPECT_EQ(a.duplicates_dropped, b.duplicates_dropped);
  EXPECT_EQ(a.gaps, b.gaps);
  EXPECT_EQ(a.iteration_costs, b.iteration_costs);
  EXPECT_EQ(a.iteration_time_s, b.iteration_time_s);
}

// The summary written as solve_trajectory writes it and parsed back.
ordered_json WrittenAndParsed(const SolveSummary& summary, bool one_line) {
  ordered_json json;
  std::string error;
  EXPECT_TRUE(ParseJsonObject(JsonToText(ToJson(summary), one_line), "summary.json", &json, &error))
      << error;
  return json;
}

TEST(SolveSummary, EveryFieldSurvivesToJsonAndFromJson) {
  const SolveSummary original = SampleSummary();
  for (const bool one_line : {true, false}) {
    SolveSummary back;
    std::string error;
    ASSERT_TRUE(FromJson(WrittenAndParsed(original, one_line), &back, &error)) << error;
    ExpectSameSummary(original, back);
  }
}

TEST(SolveSummary, WritesDerivedValuesAndNestedArrays) {
  const SolveSummary summary = SampleSummary();
  const ordered_json json = ToJson(summary);
  EXPECT_EQ(json.begin().key(), "imu");
  EXPECT_EQ(json["us_per_sample"].get<double>(), 1e6 * 0.0071234 / 5645);
  EXPECT_EQ(json["gyro_bias_rad_s"][0].get<double>(), (1e-3 - 1.0 / 3.0) / 2);
  EXPECT_EQ(json["gyro_zero_rate_level_rad_s"][2].get<double>(), 6.25);
  EXPECT_EQ(json["gyro_bias_knots_rad_s"][1][0].get<double>(), -1.0 / 3.0);
  EXPECT_EQ(json["gyro_error_matrix"][0][1].get<double>(), 0.002);  // row-major: M_xy
  EXPECT_EQ(json["gyro_error_matrix"][1][0].get<double>(), 0.004);  // M_yx
  EXPECT_EQ(json["converged"], true);
}

TEST(SolveSummary, NonFiniteCostsComeBackAsNaN) {
  SolveSummary summary = SampleSummary();
  summary.final_cost = std::numeric_limits<double>::quiet_NaN();
  summary.iteration_costs = {1.0, std::numeric_limits<double>::infinity()};
  const ordered_json json = WrittenAndParsed(summary, true);
  EXPECT_TRUE(json["final_cost"].is_null());
  SolveSummary back;
  std::string error;
  ASSERT_TRUE(FromJson(json, &back, &error)) << error;
  EXPECT_TRUE(std::isnan(back.final_cost));
  ASSERT_EQ(back.iteration_costs.size(), 2u);
  EXPECT_TRUE(std::isnan(back.iteration_costs[1]));
}

TEST(SolveSummary, EveryMissingKeyIsNamed) {
  const ordered_json full = ToJson(SampleSummary());
  for (auto it = full.begin(); it != full.end(); ++it) {
    const std::string key = it.key();
    // Derived or reported, not read back.
    if (key == "us_per_sample" || key == "gyro_bias_rad_s" || key == "gyro_error_model") continue;
    ordered_json json = full;
    json.erase(key);
    SolveSummary summary = SampleSummary();
    summary.imu = "untouched";
    std::string error;
    EXPECT_FALSE(FromJson(json, &summary, &error)) << key;
    EXPECT_EQ(error, "key '" + key + "': missing");
    EXPECT_EQ(summary.imu, "untouched") << key;
  }
}

TEST(SolveSummary, ReportsTheGyroErrorModelAndTheUncertaintyOnlyWhenComputed) {
  SolveSummary summary = SampleSummary();
  summary.gyro_error_model.model = "device";
  summary.gyro_error_model.checked = true;
  summary.gyro_error_model.deviation_chi2 = 19.5;
  summary.gyro_error_model.threshold_chi2 = 4.0;
  summary.gyro_error_model.reason = "because";
  ordered_json json = ToJson(summary);
  ASSERT_TRUE(json.contains("gyro_error_model"));
  EXPECT_EQ(json["gyro_error_model"]["model"], "device");
  EXPECT_EQ(json["gyro_error_model"]["deviation_chi2"], 19.5);
  EXPECT_EQ(json["gyro_error_model"]["threshold_chi2"], 4.0);
  EXPECT_FALSE(json.contains("final_heading_sigma_deg"));
  summary.has_uncertainty = true;
  summary.final_heading_sigma_deg = 2.5;
  json = ToJson(summary);
  EXPECT_EQ(json["final_heading_sigma_deg"], 2.5);
  EXPECT_TRUE(json.contains("final_tilt_sigma_deg"));
  EXPECT_TRUE(json.contains("uncertainty_time_s"));
  SolveSummary read;
  std::string error;
  EXPECT_TRUE(FromJson(json, &read, &error)) << error;
}

TEST(SolveSummary, WrongTypesAreNamed) {
  const ordered_json full = ToJson(SampleSummary());
  const struct {
    const char* key;
    ordered_json value;
    const char* message;
  } cases[] = {
      {"backend", 3, "key 'backend': expected a string, got a number"},
      {"samples", -1, "key 'samples': -1 is out of range (at least 0)"},
      {"samples", 2.5, "key 'samples': expected an unsigned integer, got a number"},
      {"iterations", "7", "key 'iterations': expected an integer, got a string"},
      {"converged", 1, "key 'converged': expected a boolean, got a number"},
      {"final_cost", "low", "key 'final_cost': expected a number, got a string"},
      {"iteration_costs",
       {1, "x"},
       "key 'iteration_costs': element 1: expected a number, got a string"},
      {"iteration_costs", 3, "key 'iteration_costs': expected an array of numbers, got a number"},
      {"accel_bias_g", {1, 2}, "key 'accel_bias_g': expected 3 numbers, got 2"},
      {"gyro_bias_knots_rad_s",
       {{1, 2, 3}, {1, 2}},
       "key 'gyro_bias_knots_rad_s': element 1: expected 3 numbers, got 2"},
      {"gyro_error_matrix",
       {{1, 2, 3}, {4, 5, 6}},
       "key 'gyro_error_matrix': expected 3 rows, got 2"},
      {"gyro_error_matrix",
       {{1, 2, 3}, {4, 5, 6}, {7, 8, "9"}},
       "key 'gyro_error_matrix': row 2: element 2: expected a number, got a string"},
      {"gyro_error_matrix", "identity",
       "key 'gyro_error_matrix': expected an array of [x, y, z], got a string"},
  };
  for (const auto& c : cases) {
    ordered_json json = full;
    json[c.key] = c.value;
    SolveSummary summary;
    std::string error;
    EXPECT_FALSE(FromJson(json, &summary, &error)) << c.key;
    EXPECT_EQ(error, c.message);
  }
  SolveSummary summary;
  std::string error;
  EXPECT_FALSE(FromJson(ordered_json::array(), &summary, &error));
  EXPECT_THAT(error, HasSubstr("expected an object, got an array"));
}

TEST(SolveSummary, UnknownKeysAreIgnored) {
  ordered_json json = ToJson(SampleSummary());
  json["written_by_a_newer_tool"] = {1, 2, 3};
  SolveSummary back;
  std::string error;
  ASSERT_TRUE(FromJson(json, &back, &error)) << error;
  ExpectSameSummary(SampleSummary(), back);
}

TEST(IsConverged, NeedsNoIterationCapAndACostThatDidNotRise) {
  EstimatorResult result;
  result.initial_cost = 10.0;
  result.final_cost = 1.0;
  EXPECT_TRUE(IsConverged(result));
  result.final_cost = 10.0;
  EXPECT_TRUE(IsConverged(result));  // not above
  result.final_cost = 10.5;
  EXPECT_FALSE(IsConverged(result));
  result.final_cost = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(IsConverged(result));
  result.final_cost = 1.0;
  result.hit_iteration_limit = true;
  EXPECT_FALSE(IsConverged(result));
}

TEST(MakeSolveSummary, TakesTheZeroRateLevelFromCalibrationAndTheBiasFromTheEstimator) {
  ImuRecording imu;
  imu.source = "imu.csv";
  imu.timestamp_s = {0.0, 0.01, 0.02, 0.03};
  imu.gyro_rad_s.assign(4, Eigen::Vector3d::Zero());
  imu.accel_g.assign(4, Eigen::Vector3d::UnitZ());
  CalibrationReport calibration;
  calibration.sensor = "si";
  calibration.gyro_zero_rate_level_rad_s = Eigen::Vector3d(6.3, 6.3, 6.2);
  calibration.static_period.duration_s = 2.5;
  calibration.duplicates_dropped = 1;
  calibration.gaps = 2;
  EstimatorResult result;
  result.backend = "pgd";
  result.cost_model = "weighted";
  result.initial_cost = 1.0;
  result.final_cost = 2.0;  // rose
  result.gyro_bias_knots_rad_s = {Eigen::Vector3d(0.001, 0, 0), Eigen::Vector3d(0.003, 0, 0)};
  result.iteration_costs = {1.0, 2.0};
  const SolveSummary summary = MakeSolveSummary(imu, calibration, result);
  EXPECT_EQ(summary.imu, "imu.csv");
  EXPECT_EQ(summary.samples, 4u);
  EXPECT_EQ(summary.sensor, "si");
  EXPECT_EQ(summary.gyro_zero_rate_level_rad_s, calibration.gyro_zero_rate_level_rad_s);
  EXPECT_EQ(summary.gyro_bias_knots_rad_s, result.gyro_bias_knots_rad_s);
  EXPECT_NEAR(summary.MeanGyroBiasRadS().x(), 0.002, 1e-15);
  EXPECT_FALSE(summary.converged);
  EXPECT_EQ(summary.static_period_s, 2.5);
  EXPECT_EQ(summary.duplicates_dropped, 1u);
  EXPECT_EQ(summary.gaps, 2u);
  EXPECT_EQ(summary.iteration_costs, result.iteration_costs);
}

}  // namespace
}  // namespace orientrack
