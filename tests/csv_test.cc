#include "io/csv.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "core/quaternion.h"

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

// The stream reader, a line at a time: the whole-file reader's samples, and its refusals.
bool StreamImuCsv(const std::string& text, ImuRecording* imu, std::string* error) {
  ImuCsvLineReader reader("stdin");
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    bool sample = false;
    double t_s = 0.0;
    Eigen::Vector3d gyro, accel;
    if (!reader.Read(text.substr(start, end - start), &sample, &t_s, &gyro, &accel, error)) {
      return false;
    }
    if (sample) {
      imu->timestamp_s.push_back(t_s);
      imu->gyro_rad_s.push_back(gyro);
      imu->accel_g.push_back(accel);
    }
    start = end + 1;
  }
  return reader.Finish(error);
}

TEST(ImuCsvLineReader, ReadsWhatTheWholeFileReaderReads) {
  const std::string text =
      "\xEF\xBB\xBF# recorded 2024\r\nt,gx,gy,gz,ax,ay,az\r\n\r\n0,1,2,3,4,5,6\r\n# a pause\r\n1,1,2,3,4,5,6";
  ImuRecording whole, streamed;
  std::string error;
  ASSERT_TRUE(ParseImuCsv(text, "imu.csv", &whole, &error)) << error;
  ASSERT_TRUE(StreamImuCsv(text, &streamed, &error)) << error;
  EXPECT_EQ(streamed.timestamp_s, whole.timestamp_s);
  EXPECT_EQ(streamed.gyro_rad_s, whole.gyro_rad_s);
  EXPECT_EQ(streamed.accel_g, whole.accel_g);
  // A first line '#timestamp' makes the text an ASL CSV for the whole-file reader (here not an
  // IMU one); the stream does not skip it as a comment and read on (found by csv_fuzzer).
  const std::string asl_first =
      "#timestamp, p_RS_R_x [m]\nt,gx,gy,gz,ax,ay,az\n0.00,0.01,-0.02,0.003,0.1,0.2,9.81\n";
  EXPECT_FALSE(ParseImuCsv(asl_first, "imu.csv", &whole, &error));
  streamed = ImuRecording();
  EXPECT_FALSE(StreamImuCsv(asl_first, &streamed, &error));
  EXPECT_THAT(error, HasSubstr("stdin:1: an ASL CSV"));
  EXPECT_TRUE(streamed.timestamp_s.empty());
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

// A 90 degree turn about world z at t = 1 s: yaw 90, matrix columns = body axes in world.
Trajectory QuarterTurnTrajectory() {
  Trajectory trajectory;
  trajectory.timestamp_s = {0.0, 1.0};
  trajectory.q_world_body = {Eigen::Quaterniond::Identity(),
                             Eigen::Quaterniond(std::sqrt(0.5), 0.0, 0.0, std::sqrt(0.5))};
  return trajectory;
}

TEST(TrajectoryCsvFormat, NamesRoundTrip) {
  for (const TrajectoryCsvFormat format :
       {TrajectoryCsvFormat::kQuaternion, TrajectoryCsvFormat::kEulerZyxDeg,
        TrajectoryCsvFormat::kRotationMatrix}) {
    TrajectoryCsvFormat parsed = TrajectoryCsvFormat::kQuaternion;
    ASSERT_TRUE(ParseTrajectoryCsvFormat(TrajectoryCsvFormatName(format), &parsed));
    EXPECT_EQ(parsed, format);
  }
  TrajectoryCsvFormat unused;
  EXPECT_FALSE(ParseTrajectoryCsvFormat("euler", &unused));
}

TEST(TrajectoryCsvText, QuaternionLayoutReadsBack) {
  const std::string text =
      TrajectoryCsvText(QuarterTurnTrajectory(), TrajectoryCsvFormat::kQuaternion);
  EXPECT_EQ(text,
            "t,qw,qx,qy,qz\n"
            "0.000000000,1.000000000,0.000000000,0.000000000,0.000000000\n"
            "1.000000000,0.707106781,0.000000000,0.000000000,0.707106781\n");
  Trajectory read;
  std::string error;
  ASSERT_TRUE(ParseTrajectoryCsv(text, "traj.csv", &read, &error)) << error;
  ASSERT_EQ(read.size(), 2u);
  EXPECT_NEAR(read.q_world_body[1].angularDistance(QuarterTurnTrajectory().q_world_body[1]), 0.0,
              1e-8);
}

TEST(TrajectoryCsvText, EulerLayoutGivesRollPitchYawInDegrees) {
  const std::string text =
      TrajectoryCsvText(QuarterTurnTrajectory(), TrajectoryCsvFormat::kEulerZyxDeg);
  EXPECT_EQ(text.substr(0, text.find('\n')), "t,roll_deg,pitch_deg,yaw_deg");
  const size_t second_row = text.find("\n1.0");
  ASSERT_NE(second_row, std::string::npos);
  double t_s = 0, roll_deg = 1, pitch_deg = 1, yaw_deg = 0;
  ASSERT_EQ(std::sscanf(text.c_str() + second_row + 1, "%lf,%lf,%lf,%lf", &t_s, &roll_deg,
                        &pitch_deg, &yaw_deg),
            4);
  EXPECT_EQ(t_s, 1.0);
  EXPECT_NEAR(roll_deg, 0.0, 1e-9);
  EXPECT_NEAR(pitch_deg, 0.0, 1e-9);
  EXPECT_NEAR(yaw_deg, 90.0, 1e-7);
}

TEST(TrajectoryCsvText, RotationMatrixLayoutIsRowMajorWorldFromBody) {
  const std::string text =
      TrajectoryCsvText(QuarterTurnTrajectory(), TrajectoryCsvFormat::kRotationMatrix);
  const size_t second_row = text.find("\n1.0");
  ASSERT_NE(second_row, std::string::npos);
  // Body x maps to world y: R = [[0,-1,0],[1,0,0],[0,0,1]].
  double r[9];
  ASSERT_EQ(std::sscanf(text.c_str() + second_row + 1, "%*f,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf",
                        &r[0], &r[1], &r[2], &r[3], &r[4], &r[5], &r[6], &r[7], &r[8]),
            9);
  const double expected[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(r[i], expected[i], 1e-9) << "r" << i / 3 << i % 3;
  EXPECT_EQ(text.substr(0, text.find('\n')), "t,r00,r01,r02,r10,r11,r12,r20,r21,r22");
}

TEST(TrajectoryCsv, RefusesOtherLayoutsNamingTheFormat) {
  for (const TrajectoryCsvFormat format :
       {TrajectoryCsvFormat::kEulerZyxDeg, TrajectoryCsvFormat::kRotationMatrix}) {
    Trajectory read;
    std::string error;
    EXPECT_FALSE(ParseTrajectoryCsv(TrajectoryCsvText(QuarterTurnTrajectory(), format), "out.csv",
                                    &read, &error));
    EXPECT_THAT(error, HasSubstr(std::string("out.csv: a trajectory in the ") +
                                 TrajectoryCsvFormatName(format) + " layout"));
    EXPECT_THAT(error, HasSubstr("--format=quaternion"));
  }
}

}  // namespace
}  // namespace orientrack

namespace orientrack {
namespace {

TEST(TrajectoryCsv, SigmaColumnsRoundTripAndAreChecked) {
  Trajectory trajectory;
  trajectory.timestamp_s = {0.0, 0.01};
  trajectory.q_world_body = {Eigen::Quaterniond::Identity(),
                             Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()))};
  trajectory.tilt_sigma_rad = {0.001, 0.002};
  trajectory.heading_sigma_rad = {0.0, 0.01};
  const std::string text = TrajectoryCsvText(trajectory, TrajectoryCsvFormat::kQuaternion);
  EXPECT_EQ(text.substr(0, text.find('\n')), "t,qw,qx,qy,qz,tilt_sigma_deg,heading_sigma_deg");
  Trajectory read;
  std::string error;
  ASSERT_TRUE(ParseTrajectoryCsv(text, "traj.csv", &read, &error)) << error;
  ASSERT_TRUE(read.HasSigmas());
  EXPECT_NEAR(read.tilt_sigma_rad[1], 0.002, 1e-9);
  EXPECT_NEAR(read.heading_sigma_rad[1], 0.01, 1e-9);
  EXPECT_NEAR(AngleBetween(read.q_world_body[1], trajectory.q_world_body[1]), 0.0, 1e-8);
  // Without sigmas the layout is the plain one.
  trajectory.tilt_sigma_rad.clear();
  EXPECT_EQ(TrajectoryCsvText(trajectory, TrajectoryCsvFormat::kQuaternion).substr(0, 14),
            "t,qw,qx,qy,qz\n");
  EXPECT_FALSE(ParseTrajectoryCsv(
      "t,qw,qx,qy,qz,tilt_sigma_deg,heading_sigma_deg\n0,1,0,0,0,-1,0\n", "bad.csv", &read, &error));
  EXPECT_NE(error.find("bad.csv:2"), std::string::npos) << error;
  EXPECT_NE(error.find("must be >= 0"), std::string::npos) << error;
  EXPECT_FALSE(ParseTrajectoryCsv("t,qw,qx,qy,qz,tilt_sigma_deg,heading_sigma_deg\n0,1,0,0,0,1\n",
                                  "short.csv", &read, &error));
}

}  // namespace
}  // namespace orientrack
