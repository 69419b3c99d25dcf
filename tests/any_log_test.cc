// Logs that do not start at rest: a course recording (raw counts, pickle) and a BROAD trial (SI
// CSV) cut to start mid-motion must solve, and over the cut's span score within
// 1.5 x + 0.3 degrees of the full log's trajectory (issue 10's target).
#include <cmath>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "core/calibration.h"
#include "estimator/estimator.h"
#include "eval/metrics.h"
#include "io/csv.h"
#include "io/load.h"
#include "io/pickle.h"
#include "test_data.h"

namespace orientrack {
namespace {

using testing::SharedDataPath;
using testing::TempPath;

constexpr double kFactor = 1.5;
constexpr double kSlackDeg = 0.3;

// First sample index at or after `from_s` into the log whose gyro turns faster than `rate_rad_s`.
size_t FirstMovingSample(const ImuRecording& imu, double from_s, double rate_rad_s) {
  const double t0 = imu.timestamp_s.front();
  for (size_t k = 0; k < imu.size(); ++k) {
    if (imu.timestamp_s[k] - t0 >= from_s && imu.gyro_rad_s[k].norm() > rate_rad_s) return k;
  }
  return imu.size();
}

// The samples of `trajectory` at or after `t_s`.
Trajectory From(const Trajectory& trajectory, double t_s) {
  Trajectory out;
  for (size_t k = 0; k < trajectory.size(); ++k) {
    if (trajectory.timestamp_s[k] < t_s) continue;
    out.timestamp_s.push_back(trajectory.timestamp_s[k]);
    out.q_world_body.push_back(trajectory.q_world_body[k]);
  }
  return out;
}

// Columns [begin, end) of a (rows, N) array, as a C-order array of the same dtype.
NdArray Columns(const NdArray& array, int64_t begin, int64_t end) {
  NdArray out;
  out.dtype = array.dtype;
  out.shape = {array.shape[0], end - begin};
  const int size = DTypeSize(array.dtype);
  out.bytes.resize(static_cast<size_t>(out.NumElements() * size));
  for (int64_t row = 0; row < array.shape[0]; ++row) {
    for (int64_t col = begin; col < end; ++col) {
      const int64_t from = array.Offset({row, col});
      const int64_t to = row * (end - begin) + (col - begin);
      std::memcpy(&out.bytes[static_cast<size_t>(to * size)],
                  &array.bytes[static_cast<size_t>(from * size)], static_cast<size_t>(size));
    }
  }
  return out;
}

struct Solved {
  ImuRecording imu;
  CalibrationReport calibration;
  EstimatorResult result;
};

void Solve(const std::string& path, const std::string& sensor, Solved* solved) {
  std::string error;
  ASSERT_TRUE(LoadImu(path, sensor, StaticDetectorOptions(), &solved->imu, &solved->calibration,
                      &error))
      << error;
  const EstimatorOptions options = EstimatorOptions::ForSensor(
      solved->calibration.sensor, solved->calibration.static_period.found);
  ASSERT_TRUE(EstimateTrajectory(solved->imu, options, &solved->result, &error)) << error;
}

double TotalErrorDeg(const Trajectory& trajectory, const GroundTruth& truth) {
  ErrorFigures figures;
  std::string error;
  EXPECT_TRUE(EvaluateTrajectory(trajectory, truth, &figures, &error)) << error;
  return figures.total_deg;
}

TEST(AnyLog, CourseRecordingCutMidMotionSolvesAsWellAsTheFullLog) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  const std::string imu_path = SharedDataPath("ece276a/imuRaw1.p");
  Solved full;
  Solve(imu_path, "auto", &full);
  ASSERT_TRUE(full.calibration.static_period.found);
  EXPECT_LT(full.calibration.static_period.start_s, 2.0);

  ArrayDict arrays;
  std::string error;
  ASSERT_TRUE(ReadPickleFile(imu_path, &arrays, &error)) << error;
  const NdArray& vals = arrays.at("vals");
  const NdArray& ts = arrays.at("ts");
  // Cut 20 s in, at a sample where the board turns (no rest at the start of the cut).
  const size_t cut = FirstMovingSample(full.imu, 20.0, 0.5);
  ASSERT_LT(cut + 1000, full.imu.size());
  const int64_t n = vals.shape[1];
  const int64_t first = n - static_cast<int64_t>(full.imu.size() - cut);  // no duplicates in file 1
  ArrayDict cut_arrays;
  cut_arrays["vals"] = Columns(vals, first, n);
  cut_arrays["ts"] = Columns(ts, first, n);
  const std::string cut_path = TempPath("imuRaw1_cut.p");
  ASSERT_TRUE(WritePickleProtocol0(cut_path, cut_arrays, &error)) << error;

  Solved cut_solve;
  Solve(cut_path, "auto", &cut_solve);
  ASSERT_DOUBLE_EQ(cut_solve.imu.timestamp_s.front(), full.imu.timestamp_s[cut]);
  // Not at rest at the start: a rest later in the log, or none.
  EXPECT_TRUE(!cut_solve.calibration.static_period.found ||
              cut_solve.calibration.static_period.start_s > 0.5);

  GroundTruth truth;
  ASSERT_TRUE(LoadGroundTruth(SharedDataPath("ece276a/viconRot1.p"), &truth, &error)) << error;
  const double t_cut = full.imu.timestamp_s[cut];
  const double full_deg = TotalErrorDeg(From(full.result.trajectory, t_cut), truth);
  const double cut_deg = TotalErrorDeg(cut_solve.result.trajectory, truth);
  RecordProperty("full_total_deg", std::to_string(full_deg));
  RecordProperty("cut_total_deg", std::to_string(cut_deg));
  RecordProperty("cut_rest_start_s", cut_solve.calibration.static_period.found
                                         ? std::to_string(cut_solve.calibration.static_period.start_s)
                                         : "none");
  EXPECT_LE(cut_deg, kFactor * full_deg + kSlackDeg) << "full " << full_deg << ", cut " << cut_deg;

  // The same cut with the rest detector made blind (no rest anywhere): nominal zero-rate levels,
  // wide bias prior.
  StaticDetectorOptions blind;
  blind.max_gyro_std_rad_s = 1e-9;
  Solved no_rest;
  ASSERT_TRUE(LoadImu(cut_path, "auto", blind, &no_rest.imu, &no_rest.calibration, &error))
      << error;
  EXPECT_FALSE(no_rest.calibration.static_period.found);
  EstimatorOptions options = EstimatorOptions::ForSensor("ece276a", /*rest_found=*/false);
  ASSERT_TRUE(EstimateTrajectory(no_rest.imu, options, &no_rest.result, &error)) << error;
  const double no_rest_deg = TotalErrorDeg(no_rest.result.trajectory, truth);
  RecordProperty("no_rest_total_deg", std::to_string(no_rest_deg));
  EXPECT_LE(no_rest_deg, kFactor * full_deg + kSlackDeg)
      << "full " << full_deg << ", cut without rest " << no_rest_deg;
}

TEST(AnyLog, BroadTrialCutMidMotionAsCsvSolvesAsWellAsTheFullLog) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  const std::string trial = SharedDataPath("broad/07_undisturbed_fast_rotation_B.mat");
  Solved full;
  Solve(trial, "auto", &full);
  // The file's own values (the static-mean gyro added back), from a moving sample a third in;
  // timestamps already shifted by the BROAD latency.
  const size_t cut = FirstMovingSample(full.imu, 0.3 * (full.imu.timestamp_s.back() -
                                                        full.imu.timestamp_s.front()),
                                       1.0);
  ASSERT_LT(cut + 5000, full.imu.size());
  ImuRecording cut_imu;
  for (size_t k = cut; k < full.imu.size(); ++k) {
    cut_imu.timestamp_s.push_back(full.imu.timestamp_s[k]);
    cut_imu.gyro_rad_s.push_back(full.imu.gyro_rad_s[k] +
                                 full.calibration.gyro_zero_rate_level_rad_s);
    cut_imu.accel_g.push_back(full.imu.accel_g[k]);
  }
  const std::string cut_path = TempPath("broad_cut.csv");
  std::string error;
  ASSERT_TRUE(WriteImuCsv(cut_path, cut_imu, &error)) << error;
  Solved cut_solve;
  Solve(cut_path, "si", &cut_solve);
  EXPECT_TRUE(!cut_solve.calibration.static_period.found ||
              cut_solve.calibration.static_period.start_s > 0.5);

  GroundTruth truth;
  ASSERT_TRUE(LoadGroundTruth(trial, &truth, &error)) << error;
  const double t_cut = full.imu.timestamp_s[cut];
  const double full_deg = TotalErrorDeg(From(full.result.trajectory, t_cut), truth);
  const double cut_deg = TotalErrorDeg(cut_solve.result.trajectory, truth);
  RecordProperty("full_total_deg", std::to_string(full_deg));
  RecordProperty("cut_total_deg", std::to_string(cut_deg));
  RecordProperty("cut_rest_start_s", cut_solve.calibration.static_period.found
                                         ? std::to_string(cut_solve.calibration.static_period.start_s)
                                         : "none");
  EXPECT_LE(cut_deg, kFactor * full_deg + kSlackDeg) << "full " << full_deg << ", cut " << cut_deg;

  // Without any rest: zero gyro offset assumed, bias from the batch with the wide prior.
  StaticDetectorOptions blind;
  blind.max_gyro_std_rad_s = 1e-9;
  Solved no_rest;
  ASSERT_TRUE(LoadImu(cut_path, "si", blind, &no_rest.imu, &no_rest.calibration, &error)) << error;
  EXPECT_FALSE(no_rest.calibration.static_period.found);
  const EstimatorOptions options = EstimatorOptions::ForSensor("si", /*rest_found=*/false);
  ASSERT_TRUE(EstimateTrajectory(no_rest.imu, options, &no_rest.result, &error)) << error;
  const double no_rest_deg = TotalErrorDeg(no_rest.result.trajectory, truth);
  RecordProperty("no_rest_total_deg", std::to_string(no_rest_deg));
  EXPECT_LE(no_rest_deg, kFactor * full_deg + kSlackDeg)
      << "full " << full_deg << ", cut without rest " << no_rest_deg;
}

}  // namespace
}  // namespace orientrack
