#include "io/csv.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

namespace orientrack {
namespace {

using ::testing::HasSubstr;

constexpr double kTolerance = 1e-12;

bool Exists(const std::string& path) {
  struct stat info;
  return stat(path.c_str(), &info) == 0;
}

TEST(ImuCsv, ParsesSamplesAndConvertsAccelToG) {
  ImuRecording imu;
  std::string error;
  ASSERT_TRUE(
      ParseImuCsv("t,gx,gy,gz,ax,ay,az\n"
                  "0.00,0.1,-0.2,0.3,0,0,9.80665\n"
                  "0.01, 1e-3 ,2E-3,-3.5e+0,9.80665,-19.6133,0\n",
                  "imu.csv", &imu, &error))
      << error;
  ASSERT_EQ(imu.size(), 2u);
  EXPECT_EQ(imu.source, "imu.csv");
  EXPECT_NEAR(imu.timestamp_s[1], 0.01, kTolerance);
  EXPECT_NEAR(imu.gyro_rad_s[0].y(), -0.2, kTolerance);
  EXPECT_NEAR(imu.gyro_rad_s[1].x(), 1e-3, kTolerance);
  EXPECT_NEAR(imu.gyro_rad_s[1].z(), -3.5, kTolerance);
  EXPECT_NEAR(imu.accel_g[0].z(), 1.0, kTolerance);
  EXPECT_NEAR(imu.accel_g[1].x(), 1.0, kTolerance);
  EXPECT_NEAR(imu.accel_g[1].y(), -2.0, kTolerance);
}

TEST(ImuCsv, ToleratesCrlfCommentsBlankLinesAndBom) {
  ImuRecording imu;
  std::string error;
  ASSERT_TRUE(
      ParseImuCsv("\xEF\xBB\xBF# recorded 2024\r\n"
                  "T, GX, GY, GZ, AX, AY, AZ\r\n"
                  "\r\n"
                  "0,1,2,3,4,5,6\r\n"
                  "# a pause\r\n"
                  "1,1,2,3,4,5,6",
                  "imu.csv", &imu, &error))
      << error;
  ASSERT_EQ(imu.size(), 2u);
  EXPECT_EQ(imu.timestamp_s[1], 1.0);
  EXPECT_EQ(imu.gyro_rad_s[1].z(), 3.0);
}

TEST(ImuCsv, RejectsNanWithLineAndColumn) {
  ImuRecording imu;
  std::string error;
  EXPECT_FALSE(ParseImuCsv("t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,1\n0.01,0.1,nan,0,0,0,1\n", "imu.csv",
                           &imu, &error));
  EXPECT_EQ(error,
            "imu.csv:3:10: column 'gy': expected a finite number, got 'nan' (NaN and infinity are "
            "not allowed)");
}

TEST(ImuCsv, RejectsTextInfinityHexAndEmptyFields) {
  const std::string header = "t,gx,gy,gz,ax,ay,az\n";
  struct Case {
    std::string row;
    std::string message;
  };
  const Case cases[] = {
      {"0,abc,0,0,0,0,1", "imu.csv:2:3: column 'gx': expected a finite number, got 'abc'"},
      {"0,0,0,-inf,0,0,1", "imu.csv:2:7: column 'gz': expected a finite number, got '-inf' (NaN"},
      {"0,0,0,0,0,0,1e999", "imu.csv:2:13: column 'az': number out of range: '1e999'"},
      {"0,0x10,0,0,0,0,1", "imu.csv:2:3: column 'gx': expected a finite number, got '0x10'"},
      {"0,1.2.3,0,0,0,0,1", "imu.csv:2:3: column 'gx': expected a number, got '1.2.3'"},
      {"0,,0,0,0,0,1", "imu.csv:2:3: column 'gx': empty field"},
      {"0,0,0,0,0", "imu.csv:2: expected 7 columns (t,gx,gy,gz,ax,ay,az), got 5"},
      {"0,0,0,0,0,0,1,2", "imu.csv:2: expected 7 columns (t,gx,gy,gz,ax,ay,az), got 8"},
  };
  for (const Case& c : cases) {
    ImuRecording imu;
    std::string error;
    EXPECT_FALSE(ParseImuCsv(header + c.row + "\n", "imu.csv", &imu, &error)) << c.row;
    EXPECT_THAT(error, HasSubstr(c.message)) << c.row;
  }
}

TEST(ImuCsv, EmptyFileOrHeaderOnlyIsNoSamples) {
  ImuRecording imu;
  std::string error;
  EXPECT_FALSE(ParseImuCsv("", "empty.csv", &imu, &error));
  EXPECT_THAT(error, HasSubstr("empty.csv: no samples"));
  EXPECT_FALSE(ParseImuCsv("t,gx,gy,gz,ax,ay,az\r\n\r\n", "header.csv", &imu, &error));
  EXPECT_EQ(error, "header.csv: no samples (only the header line)");
}

TEST(ImuCsv, RequiresTheHeader) {
  ImuRecording imu;
  std::string error;
  EXPECT_FALSE(ParseImuCsv("0,0,0,0,0,0,1\n", "imu.csv", &imu, &error));
  EXPECT_THAT(error, HasSubstr("imu.csv:1: expected the header line 't,gx,gy,gz,ax,ay,az'"));
  EXPECT_FALSE(ParseImuCsv("t,qw,qx,qy,qz\n0,1,0,0,0\n", "imu.csv", &imu, &error));
  EXPECT_THAT(error, HasSubstr("got 't,qw,qx,qy,qz'"));
}

TEST(ImuCsv, ReadImuCsvNamesAMissingFile) {
  ImuRecording imu;
  std::string error;
  const std::string path = ::testing::TempDir() + "/no_such_imu.csv";
  EXPECT_FALSE(ReadImuCsv(path, &imu, &error));
  EXPECT_EQ(error, path + ": cannot open: No such file or directory");
}

TEST(TrajectoryCsv, NormalisesQuaternionsWFirst) {
  Trajectory trajectory;
  std::string error;
  ASSERT_TRUE(ParseTrajectoryCsv("t,qw,qx,qy,qz\n0,2,0,0,0\n0.5,0,0,0,3\n", "traj.csv", &trajectory,
                                 &error))
      << error;
  ASSERT_EQ(trajectory.size(), 2u);
  EXPECT_NEAR(trajectory.q_world_body[0].w(), 1.0, kTolerance);
  EXPECT_NEAR(trajectory.q_world_body[1].z(), 1.0, kTolerance);
  EXPECT_NEAR(trajectory.q_world_body[1].w(), 0.0, kTolerance);
}

TEST(TrajectoryCsv, RejectsZeroQuaternionAndNonIncreasingTime) {
  Trajectory trajectory;
  std::string error;
  EXPECT_FALSE(
      ParseTrajectoryCsv("t,qw,qx,qy,qz\n0,1,0,0,0\n1,0,0,0,0\n", "traj.csv", &trajectory, &error));
  EXPECT_THAT(error, HasSubstr("traj.csv:3: quaternion"));
  EXPECT_THAT(error, HasSubstr("zero norm"));
  EXPECT_FALSE(
      ParseTrajectoryCsv("t,qw,qx,qy,qz\n1,1,0,0,0\n1,1,0,0,0\n", "traj.csv", &trajectory, &error));
  EXPECT_THAT(error, HasSubstr("traj.csv:3: column 't': time 1.000000000 s is not after"));
}

TEST(TrajectoryCsv, WriteThenReadRoundTrips) {
  Trajectory trajectory;
  for (int k = 0; k < 5; ++k) {
    trajectory.timestamp_s.push_back(1296636784.0 + 0.01 * k);
    trajectory.q_world_body.push_back(
        Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * k, Eigen::Vector3d(1, 2, 3).normalized())));
  }
  const std::string path = ::testing::TempDir() + "/round_trip.csv";
  std::string error;
  ASSERT_TRUE(WriteTrajectoryCsv(path, trajectory, &error)) << error;
  Trajectory read;
  ASSERT_TRUE(ReadTrajectoryCsv(path, &read, &error)) << error;
  ASSERT_EQ(read.size(), trajectory.size());
  for (size_t k = 0; k < read.size(); ++k) {
    EXPECT_NEAR(read.timestamp_s[k], trajectory.timestamp_s[k], 1e-6);
    EXPECT_NEAR(read.q_world_body[k].angularDistance(trajectory.q_world_body[k]), 0.0, 1e-8);
  }
  EXPECT_FALSE(Exists(path + ".tmp." + std::to_string(getpid())));
}

TEST(TrajectoryCsv, WriteIntoMissingFolderFailsAndLeavesNothing) {
  Trajectory trajectory;
  trajectory.timestamp_s = {0.0};
  trajectory.q_world_body = {Eigen::Quaterniond::Identity()};
  const std::string path = ::testing::TempDir() + "/no_such_dir/out.csv";
  std::string error;
  EXPECT_FALSE(WriteTrajectoryCsv(path, trajectory, &error));
  EXPECT_THAT(error, HasSubstr(path));
  EXPECT_THAT(error, HasSubstr("No such file or directory"));
  EXPECT_FALSE(Exists(path));
}

TEST(ImuCsv, WriteThenReadRoundTrips) {
  ImuRecording imu;
  for (int k = 0; k < 4; ++k) {
    imu.timestamp_s.push_back(0.01 * k);
    imu.gyro_rad_s.emplace_back(0.1 * k, -0.2, 0.3);
    imu.accel_g.emplace_back(0.0, 0.01 * k, 1.0);
  }
  const std::string path = ::testing::TempDir() + "/imu_round_trip.csv";
  std::string error;
  ASSERT_TRUE(WriteImuCsv(path, imu, &error)) << error;
  ImuRecording read;
  ASSERT_TRUE(ReadImuCsv(path, &read, &error)) << error;
  ASSERT_EQ(read.size(), imu.size());
  for (size_t k = 0; k < read.size(); ++k) {
    EXPECT_NEAR((read.gyro_rad_s[k] - imu.gyro_rad_s[k]).norm(), 0.0, 1e-10);
    EXPECT_NEAR((read.accel_g[k] - imu.accel_g[k]).norm(), 0.0, 1e-10);
  }
}

}  // namespace
}  // namespace orientrack
