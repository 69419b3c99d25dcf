#include "io/load.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "core/quaternion.h"
#include "io/csv.h"
#include "io/mat_file.h"
#include "io/pickle.h"
#include "tests/test_data.h"

namespace orientrack {
namespace {

using ::orientrack::testing::SharedDataPath;
using ::orientrack::testing::TempPath;
using ::orientrack::testing::WriteBytes;
using ::testing::HasSubstr;

// A C-order array from doubles converted to `dtype`.
NdArray MakeArray(DType dtype, std::vector<int64_t> shape, const std::vector<double>& values) {
  NdArray array;
  array.dtype = dtype;
  array.shape = std::move(shape);
  array.bytes.resize(values.size() * DTypeSize(dtype));
  for (size_t i = 0; i < values.size(); ++i) {
    uint8_t* out = array.bytes.data() + i * DTypeSize(dtype);
    switch (dtype) {
      case DType::kUint8:
        *out = static_cast<uint8_t>(values[i]);
        break;
      case DType::kUint16: {
        const uint16_t v = static_cast<uint16_t>(values[i]);
        std::memcpy(out, &v, sizeof(v));
        break;
      }
      case DType::kFloat64:
        std::memcpy(out, &values[i], sizeof(double));
        break;
      default:
        ADD_FAILURE() << "unsupported dtype in test helper";
    }
  }
  return array;
}

// A raw IMU pickle: `rows` x n counts (static: constant plus a little pattern), ts at 100 Hz.
std::string WriteRawPickle(const std::string& name, int rows, int n, DType dtype,
                           const std::vector<double>& ts_override = {}) {
  std::vector<double> vals(static_cast<size_t>(rows) * n);
  for (int r = 0; r < rows; ++r) {
    for (int k = 0; k < n; ++k) vals[static_cast<size_t>(r) * n + k] = 500 + r + (k % 5 == 0);
  }
  std::vector<double> ts = ts_override;
  if (ts.empty()) {
    for (int k = 0; k < n; ++k) ts.push_back(100.0 + 0.01 * k);
  }
  ArrayDict arrays;
  arrays["vals"] = MakeArray(dtype, {rows, n}, vals);
  arrays["ts"] = MakeArray(DType::kFloat64, {1, static_cast<int64_t>(ts.size())}, ts);
  const std::string path = TempPath(name);
  std::string error;
  EXPECT_TRUE(WritePickleProtocol0(path, arrays, &error)) << error;
  return path;
}

TEST(DetectFileFormat, RecognisesPickleMatlabAndCsvByContent) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  std::string error;
  EXPECT_EQ(DetectFileFormat(SharedDataPath("ece276a/imuRaw1.p"), &error), FileFormat::kPickle);
  EXPECT_EQ(DetectFileFormat(SharedDataPath("pickle_variants/imuRaw1_protocol4.p"), &error),
            FileFormat::kPickle);
  EXPECT_EQ(DetectFileFormat(SharedDataPath("ese650/imuRaw1.mat"), &error), FileFormat::kMatlab);
  EXPECT_EQ(DetectFileFormat(SharedDataPath("broad/25_disturbed_tapping_B.mat"), &error),
            FileFormat::kMatlab);
  const std::string csv = TempPath("looks_like.dat");  // the extension does not matter
  WriteBytes(csv, "# comment\nt,qw,qx,qy,qz\n0,1,0,0,0\n");
  EXPECT_EQ(DetectFileFormat(csv, &error), FileFormat::kCsv);
  EXPECT_STREQ(FileFormatName(FileFormat::kMatlab), "MATLAB");
}

TEST(DetectFileFormat, UnknownContentGetsOneClearLine) {
  const std::string path = TempPath("x.bin");
  WriteBytes(path, std::string("\x01\x02\x03\x00garbage", 11));
  std::string error;
  EXPECT_EQ(DetectFileFormat(path, &error), FileFormat::kUnknown);
  EXPECT_EQ(error, path + ": unrecognised format (not a pickle, MATLAB v5 or CSV file)");
  ImuRecording imu;
  CalibrationReport report;
  EXPECT_FALSE(LoadImu(path, "auto", StaticDetectorOptions(), &imu, &report, &error));
  EXPECT_EQ(error, path + ": unrecognised format (not a pickle, MATLAB v5 or CSV file)");
  const std::string empty = TempPath("empty.p");
  WriteBytes(empty, "");
  EXPECT_EQ(DetectFileFormat(empty, &error), FileFormat::kUnknown);
  EXPECT_EQ(error, empty + ": empty file");
}

TEST(LoadRawImu, PickleAndMatlabGiveTheSameCounts) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  RawImuRecording from_pickle, from_mat;
  std::string error;
  ASSERT_TRUE(LoadRawImu(SharedDataPath("ece276a/imuRaw1.p"), &from_pickle, &error)) << error;
  ASSERT_TRUE(LoadRawImu(SharedDataPath("ese650/imuRaw1.mat"), &from_mat, &error)) << error;
  ASSERT_EQ(from_pickle.counts.size(), 5645u);
  ASSERT_EQ(from_mat.counts.size(), from_pickle.counts.size());
  EXPECT_EQ(from_mat.timestamp_s, from_pickle.timestamp_s);
  for (size_t k = 0; k < from_mat.counts.size(); ++k) {
    ASSERT_EQ(from_mat.counts[k], from_pickle.counts[k]) << "sample " << k;
  }
}

TEST(LoadImu, AutoPicksEce276aForRawCountsInEitherFormat) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  for (const char* file : {"ece276a/imuRaw3.p", "ese650/imuRaw3.mat"}) {
    ImuRecording imu;
    CalibrationReport report;
    std::string error;
    ASSERT_TRUE(
        LoadImu(SharedDataPath(file), "auto", StaticDetectorOptions(), &imu, &report, &error))
        << error;
    EXPECT_EQ(report.sensor, "ece276a") << file;
    EXPECT_EQ(imu.size(), 3404u) << file;
    // Level at rest: +1 g on body z at the start.
    EXPECT_NEAR(imu.accel_g[10].z(), 1.0, 0.05) << file;
    EXPECT_NEAR(imu.gyro_rad_s[10].norm(), 0.0, 0.05) << file;
  }
}

TEST(LoadImu, CourseRecordingTimestampsAreShiftedByThePresetLatency) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  const std::string path = SharedDataPath("ece276a/imuRaw1.p");
  std::string error;
  RawImuRecording raw;
  ASSERT_TRUE(LoadRawImu(path, &raw, &error)) << error;
  ImuRecording imu;
  CalibrationReport report;
  ASSERT_TRUE(LoadImu(path, "auto", StaticDetectorOptions(), &imu, &report, &error)) << error;
  EXPECT_EQ(report.sensor, "ece276a");
  SensorDescription ece;
  ASSERT_TRUE(SensorPreset("ece276a", &ece));
  EXPECT_LT(ece.latency_s, 0.0);  // the course IMU's samples lead their stamps against VICON
  ASSERT_EQ(imu.size(), raw.timestamp_s.size());  // recording 1 has no duplicated samples
  constexpr double kToleranceS = 1e-9;
  EXPECT_NEAR(imu.timestamp_s.front(), raw.timestamp_s.front() - ece.latency_s, kToleranceS);
  EXPECT_NEAR(imu.timestamp_s.back(), raw.timestamp_s.back() - ece.latency_s, kToleranceS);
}

TEST(LoadImu, BroadTrialUsesSamplingRateAndSiUnits) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  ImuRecording imu;
  CalibrationReport report;
  std::string error;
  ASSERT_TRUE(LoadImu(SharedDataPath("broad/02_undisturbed_slow_rotation_B.mat"), "auto",
                      StaticDetectorOptions(), &imu, &report, &error))
      << error;
  EXPECT_EQ(report.sensor, "broad");
  ASSERT_GT(imu.size(), 1000u);
  EXPECT_NEAR(1.0 / report.median_dt_s, 285.714, 0.01);
  // t = index / sampling_rate, less the BROAD IMU's latency.
  SensorDescription broad;
  ASSERT_TRUE(SensorPreset("broad", &broad));
  EXPECT_EQ(imu.timestamp_s[0], -broad.latency_s);
  EXPECT_NEAR(imu.timestamp_s[286], 286.0 / 285.7142857 - broad.latency_s, 1e-6);
  EXPECT_NEAR(report.gravity_imu_g.norm(), 1.0, 0.05);
  EXPECT_LT(report.gyro_zero_rate_level_rad_s.norm(), 0.05);
  EXPECT_GT(report.static_period.duration_s, 0.5);
  // ece276a on SI data is refused.
  EXPECT_FALSE(LoadImu(SharedDataPath("broad/02_undisturbed_slow_rotation_B.mat"), "ece276a",
                       StaticDetectorOptions(), &imu, &report, &error));
  EXPECT_THAT(error, HasSubstr("sensor 'ece276a' needs raw counts"));
}

TEST(LoadImu, CsvInSiUnits) {
  std::string text = "t,gx,gy,gz,ax,ay,az\n";
  for (int k = 0; k < 200; ++k) {
    // Moving in the second half: ax ramps through 10-20 m/s^2 (a plausible 1-2 g; CheckSiUnits
    // refuses a median |accel| far from gravity).
    text += std::to_string(0.01 * k) + ",0.01,0,0," + (k < 100 ? "0" : std::to_string(0.1 * k)) +
            ",0,9.80665\n";
  }
  const std::string path = TempPath("imu_si.csv");
  WriteBytes(path, text);
  ImuRecording imu;
  CalibrationReport report;
  std::string error;
  ASSERT_TRUE(LoadImu(path, "auto", StaticDetectorOptions(), &imu, &report, &error)) << error;
  EXPECT_EQ(report.sensor, "si");
  EXPECT_NEAR(report.gyro_zero_rate_level_rad_s.x(), 0.01, 1e-12);
  EXPECT_NEAR(imu.gyro_rad_s[50].x(), 0.0, 1e-12);
  EXPECT_NEAR(imu.accel_g[50].z(), 1.0, 1e-12);
  EXPECT_FALSE(LoadImu(path, "bosch", StaticDetectorOptions(), &imu, &report, &error));
  EXPECT_EQ(error, "unknown sensor 'bosch' (expected auto, ece276a, si or broad)");
}

TEST(LoadImu, WrongShapesAreNamed) {
  std::string error;
  RawImuRecording raw;
  const std::string seven = WriteRawPickle("imuRaw_seven.p", 7, 30, DType::kUint16);
  EXPECT_FALSE(LoadRawImu(seven, &raw, &error));
  EXPECT_EQ(error, seven + ": key 'vals': expected a 2-D array with 6 rows, got shape (7, 30)");

  std::vector<double> short_ts(29);
  for (int k = 0; k < 29; ++k) short_ts[k] = 0.01 * k;
  const std::string mismatch = WriteRawPickle("imuRaw_short_ts.p", 6, 30, DType::kUint16, short_ts);
  EXPECT_FALSE(LoadRawImu(mismatch, &raw, &error));
  EXPECT_THAT(error,
              HasSubstr(mismatch + ": key 'ts': expected a vector (1, N) or (N,) with N = 30"));
  EXPECT_THAT(error, HasSubstr("got shape (1, 29)"));
}

TEST(LoadImu, TimeGoingBackwardsNamesTheSample) {
  std::vector<double> ts(200);
  for (int k = 0; k < 200; ++k) ts[k] = 50.0 + 0.01 * k;
  ts[120] = 50.0 + 1.15;
  const std::string path = WriteRawPickle("imuRaw_backwards.p", 6, 200, DType::kUint16, ts);
  ImuRecording imu;
  CalibrationReport report;
  std::string error;
  EXPECT_FALSE(LoadImu(path, "auto", StaticDetectorOptions(), &imu, &report, &error));
  EXPECT_EQ(error, path + ": key 'ts': time goes backwards at sample 120 (1.150 s after 1.190 s)");
}

TEST(LoadImu, NanSampleIsAnErrorNamingTheSample) {
  const std::string path = TempPath("imuRaw_nan.p");
  std::vector<double> vals(6 * 200, 1.0), ts(200);
  for (int k = 0; k < 200; ++k) ts[k] = 0.01 * k;
  vals[2 * 200 + 77] = std::nan("");  // row 2, sample 77 (C order)
  ArrayDict arrays;
  arrays["vals"] = MakeArray(DType::kFloat64, {6, 200}, vals);
  arrays["ts"] = MakeArray(DType::kFloat64, {200}, ts);
  std::string error;
  ASSERT_TRUE(WritePickleProtocol0(path, arrays, &error)) << error;
  ImuRecording imu;
  CalibrationReport report;
  EXPECT_FALSE(LoadImu(path, "auto", StaticDetectorOptions(), &imu, &report, &error));
  EXPECT_THAT(error, HasSubstr(path + ": key 'vals': sample 77, row 2 is not finite"));
}

TEST(LoadImu, MissingKeysAreListed) {
  const std::string path = TempPath("no_imu.p");
  ArrayDict arrays;
  arrays["foo"] = MakeArray(DType::kFloat64, {2}, {1, 2});
  std::string error;
  ASSERT_TRUE(WritePickleProtocol0(path, arrays, &error)) << error;
  ImuRecording imu;
  CalibrationReport report;
  EXPECT_FALSE(LoadImu(path, "auto", StaticDetectorOptions(), &imu, &report, &error));
  EXPECT_THAT(error, HasSubstr("no IMU data"));
  EXPECT_THAT(error, HasSubstr("keys: foo"));
}

TEST(LoadGroundTruth, ViconRotationsBecomeUnitQuaternions) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  GroundTruth truth;
  std::string error;
  ASSERT_TRUE(LoadGroundTruth(SharedDataPath("ece276a/viconRot1.p"), &truth, &error)) << error;
  ASSERT_EQ(truth.size(), 5561u);
  EXPECT_EQ(truth.NumValid(), truth.size());
  EXPECT_EQ(truth.scored, truth.valid);
  ArrayDict arrays;
  ASSERT_TRUE(ReadPickleFile(SharedDataPath("ece276a/viconRot1.p"), &arrays, &error)) << error;
  for (int64_t k : {0, 1000, 5560}) {
    Eigen::Matrix3d R;
    for (int64_t i = 0; i < 3; ++i) {
      for (int64_t j = 0; j < 3; ++j) R(i, j) = arrays.at("rots").At({i, j, k});
    }
    const Eigen::Quaterniond& q = truth.q_world_body[static_cast<size_t>(k)];
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
    EXPECT_LT((q.toRotationMatrix() - R).cwiseAbs().maxCoeff(), 1e-3) << k;
  }
  GroundTruth from_mat;
  ASSERT_TRUE(LoadGroundTruth(SharedDataPath("ese650/viconRot1.mat"), &from_mat, &error)) << error;
  ASSERT_EQ(from_mat.size(), truth.size());
  for (size_t k = 0; k < truth.size(); k += 97) {
    EXPECT_LT(AngleBetween(from_mat.q_world_body[k], truth.q_world_body[k]), 1e-12);
  }
}

TEST(RepairLateTimestamps, LateStampsReturnToThePeriodAndGapsDropsAndRegularStampsStay) {
  // 100 Hz: samples 0-59, a gap of 0.3 s, samples 90-149; sample 120 dropped.
  Trajectory trajectory;
  for (int k = 0; k < 150; ++k) {
    if ((k >= 60 && k < 90) || k == 120) continue;
    trajectory.timestamp_s.push_back(100.0 + 0.01 * k);
    trajectory.q_world_body.push_back(Eigen::Quaterniond::Identity());
  }
  const std::vector<double> truth_s = trajectory.timestamp_s;
  Trajectory regular = trajectory;
  EXPECT_EQ(RepairLateTimestamps(&regular), 0u);
  EXPECT_EQ(regular.timestamp_s, truth_s);
  // Late stamps: a burst of three (one after its successor's true time), one before the gap, one
  // just before the dropped sample and the last sample before the gap, which nothing bounds.
  const std::vector<std::pair<size_t, double>> late = {
      {20, 0.0135}, {21, 0.0045}, {22, 0.009}, {45, 0.022}, {59, 0.007}, {88, 0.006}};
  for (const auto& [index, delay_s] : late) trajectory.timestamp_s[index] += delay_s;
  EXPECT_EQ(RepairLateTimestamps(&trajectory), 5u);
  for (size_t k = 0; k < truth_s.size(); ++k) {
    const double expected_s = k == 59 ? truth_s[k] + 0.007 : truth_s[k];
    EXPECT_NEAR(trajectory.timestamp_s[k], expected_s, 1e-9) << k;
  }
}

TEST(RepairLateTimestamps, CourseViconRatesBecomeSmooth) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  Trajectory vicon;
  std::string error;
  ASSERT_TRUE(LoadTrajectory(SharedDataPath("ece276a/viconRot5.p"), &vicon, &error)) << error;
  // The largest change of the angular rate from one interval to the next, over the intervals
  // within a run (under 30 ms).
  const auto largest_rate_change = [](const Trajectory& t) {
    double largest = 0.0;
    Eigen::Vector3d previous = Eigen::Vector3d::Zero();
    bool have_previous = false;
    for (size_t k = 0; k + 1 < t.size(); ++k) {
      const double dt_s = t.timestamp_s[k + 1] - t.timestamp_s[k];
      if (dt_s > 0.03) {
        have_previous = false;
        continue;
      }
      const Eigen::Quaterniond step = t.q_world_body[k].conjugate() * t.q_world_body[k + 1];
      const Eigen::Vector3d rate = Log<double>(step) / dt_s;
      if (have_previous) largest = std::max(largest, (rate - previous).norm());
      previous = rate;
      have_previous = true;
    }
    return largest;
  };
  const double before = largest_rate_change(vicon);
  const std::vector<double> stamps_s = vicon.timestamp_s;
  const size_t moved = RepairLateTimestamps(&vicon);
  EXPECT_GT(moved, 100u);
  for (size_t k = 0; k < stamps_s.size(); ++k) {
    ASSERT_LE(vicon.timestamp_s[k], stamps_s[k]) << k;          // only ever earlier
    ASSERT_GT(vicon.timestamp_s[k], stamps_s[k] - 0.03) << k;   // by at most 3 periods
    if (k > 0) {
      ASSERT_GT(vicon.timestamp_s[k], vicon.timestamp_s[k - 1]) << k;
    }
  }
  EXPECT_GT(before, 100.0);                    // rad/s: stamps 0.1 ms apart
  EXPECT_LT(largest_rate_change(vicon), 20.0);  // a hand's motion
}

TEST(LoadGroundTruth, Recordings6And7LoadWithInvalidSamplesCounted) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  for (int n : {6, 7}) {
    GroundTruth truth;
    std::string error;
    ASSERT_TRUE(LoadGroundTruth(SharedDataPath("ece276a/viconRot" + std::to_string(n) + ".p"),
                                &truth, &error))
        << error;
    EXPECT_GT(truth.size(), 1000u) << n;
    EXPECT_LT(truth.NumValid(), truth.size()) << n << ": has invalid samples";
    EXPECT_GT(truth.NumValid(), truth.size() / 2) << n;
    for (size_t k = 0; k < truth.size(); ++k) {
      ASSERT_TRUE(truth.q_world_body[k].coeffs().allFinite()) << n << " sample " << k;
      if (!truth.valid[k]) {
        ASSERT_EQ(truth.scored[k], 0) << n << " sample " << k;
      }
    }
    Trajectory trajectory;
    ASSERT_TRUE(LoadTrajectory(SharedDataPath("ece276a/viconRot" + std::to_string(n) + ".p"),
                               &trajectory, &error))
        << error;
    EXPECT_LE(trajectory.size(), truth.NumValid()) << n;
    EXPECT_GT(trajectory.size(), truth.NumValid() - 10) << n;
  }
}

TEST(LoadGroundTruth, BroadNanRowsAreInvalidAndMovementMasksScoring) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  const std::string path = SharedDataPath("broad/02_undisturbed_slow_rotation_B.mat");
  GroundTruth truth;
  std::string error;
  ASSERT_TRUE(LoadGroundTruth(path, &truth, &error)) << error;
  ArrayDict arrays;
  ASSERT_TRUE(ReadMatFile(path, &arrays, &error)) << error;
  const NdArray& quat = arrays.at("opt_quat");
  const NdArray& movement = arrays.at("movement");
  ASSERT_EQ(truth.size(), static_cast<size_t>(quat.shape[0]));
  EXPECT_EQ(truth.valid[0], 0);  // NaN row
  size_t nan_rows = 0, scored = 0;
  for (size_t k = 0; k < truth.size(); ++k) {
    const bool nan_row = std::isnan(quat.At2(static_cast<int64_t>(k), 0));
    nan_rows += nan_row;
    ASSERT_EQ(truth.valid[k], nan_row ? 0 : 1) << k;
    ASSERT_EQ(truth.scored[k], truth.valid[k] && movement.At2(static_cast<int64_t>(k), 0) != 0)
        << k;
    scored += truth.scored[k];
  }
  EXPECT_GT(nan_rows, 0u);
  EXPECT_GT(scored, truth.size() / 2);
  EXPECT_NEAR(truth.timestamp_s[2857], 10.0, 0.01);
}

TEST(LoadTrajectory, FromCsvAndFromGroundTruth) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  Trajectory trajectory;
  std::string error;
  ASSERT_TRUE(LoadTrajectory(SharedDataPath("ese650/viconRot1.mat"), &trajectory, &error)) << error;
  EXPECT_EQ(trajectory.size(), 5561u);
  const std::string csv = TempPath("traj_load.csv");
  ASSERT_TRUE(WriteTrajectoryCsv(csv, trajectory, &error)) << error;
  Trajectory read;
  ASSERT_TRUE(LoadTrajectory(csv, &read, &error)) << error;
  ASSERT_EQ(read.size(), trajectory.size());
  EXPECT_LT(AngleBetween(read.q_world_body[2000], trajectory.q_world_body[2000]), 1e-8);
}

TEST(LoadCameraPickle, ReadsFramesAndTimestamps) {
  std::vector<double> pixels(4 * 5 * 3 * 2);
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<double>(i % 256);
  ArrayDict arrays;
  arrays["cam"] = MakeArray(DType::kUint8, {4, 5, 3, 2}, pixels);
  arrays["ts"] = MakeArray(DType::kFloat64, {1, 2}, {10.0, 10.1});
  const std::string path = TempPath("cam_small.p");
  std::string error;
  ASSERT_TRUE(WritePickleProtocol0(path, arrays, &error)) << error;
  CameraRecording camera;
  ASSERT_TRUE(LoadCameraPickle(path, &camera, &error)) << error;
  EXPECT_EQ(camera.NumFrames(), 2);
  EXPECT_EQ(camera.timestamp_s, (std::vector<double>{10.0, 10.1}));
  EXPECT_EQ(camera.frames.At({1, 2, 0, 1}), pixels[((1 * 5 + 2) * 3 + 0) * 2 + 1]);

  arrays["ts"] = MakeArray(DType::kFloat64, {1, 3}, {10.0, 10.1, 10.2});
  ASSERT_TRUE(WritePickleProtocol0(path, arrays, &error)) << error;
  EXPECT_FALSE(LoadCameraPickle(path, &camera, &error));
  EXPECT_THAT(error, HasSubstr("key 'ts': expected a vector (1, N) or (N,) with N = 2"));

  arrays["cam"] = MakeArray(DType::kFloat64, {4, 5, 3, 3}, std::vector<double>(180, 0.0));
  ASSERT_TRUE(WritePickleProtocol0(path, arrays, &error)) << error;
  EXPECT_FALSE(LoadCameraPickle(path, &camera, &error));
  EXPECT_THAT(error, HasSubstr("key 'cam': expected a u1 array (rows, cols, 3, K), got f8 shape "
                               "(4, 5, 3, 3)"));
}

TEST(Trajectory, InterpolateSlerpsInsideAndRefusesOutside) {
  Trajectory trajectory;
  trajectory.timestamp_s = {0.0, 1.0, 2.0};
  trajectory.q_world_body = {Eigen::Quaterniond::Identity(),
                             Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ())),
                             Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()))};
  Eigen::Quaterniond q;
  ASSERT_TRUE(trajectory.Interpolate(0.25, &q));
  EXPECT_NEAR(
      AngleBetween(q, Eigen::Quaterniond(Eigen::AngleAxisd(0.25, Eigen::Vector3d::UnitZ()))), 0.0,
      1e-12);
  ASSERT_TRUE(trajectory.Interpolate(2.0, &q));
  EXPECT_NEAR(AngleBetween(q, trajectory.q_world_body[2]), 0.0, 1e-12);
  ASSERT_TRUE(trajectory.Interpolate(0.0, &q));
  EXPECT_NEAR(AngleBetween(q, trajectory.q_world_body[0]), 0.0, 1e-12);
  EXPECT_FALSE(trajectory.Interpolate(-0.01, &q));
  EXPECT_FALSE(trajectory.Interpolate(2.01, &q));
  EXPECT_FALSE(trajectory.Interpolate(std::nan(""), &q));
}

}  // namespace
}  // namespace orientrack
