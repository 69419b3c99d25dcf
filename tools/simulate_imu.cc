// simulate_imu --trajectory=PATH --out=imu.csv [--rate_hz=100] [--latency_s=0]
//   [--gyro_noise_rad_s_sqrt_hz=0] [--accel_noise_m_s2_sqrt_hz=0] [--gyro_bias_rad_s=0,0,0]
//   [--accel_bias_m_s2=0,0,0] [--gyro_bias_walk_rad_s2_sqrt_hz=0] [--accel_bias_walk_m_s3_sqrt_hz=0]
//   [--gyro_scale_error=0,0,0] [--accel_scale_error=0,0,0] [--seed=1]
// A 6-axis IMU on an orientation trajectory (core/imu_simulator.h), written as the IMU CSV
// (t,gx,gy,gz,ax,ay,az; s, rad/s, m/s^2) that solve_trajectory reads. The sensor frame is
// exactly the trajectory's body frame; the defaults are a perfect IMU.
#include <cstdio>
#include <string>

#include <gflags/gflags.h>

#include "core/calibration.h"
#include "core/imu_simulator.h"
#include "io/csv.h"
#include "io/load.h"
#include "tools/cli.h"
#include "tools/output_paths.h"
#include "tools/tool_flags.h"

namespace {
const orientrack::ImuSimulationOptions kDefaults;
}  // namespace

DEFINE_string(trajectory, "", "orientation trajectory: CSV t,qw,qx,qy,qz or any ground-truth file");
DEFINE_bool(repair_late_stamps, false,
            "put the trajectory's late stamps back on its period before simulating "
            "(a logger stamps late, never early: the course's viconRot1-6 have them)");
DEFINE_string(out, "", "output IMU CSV (t,gx,gy,gz,ax,ay,az), written atomically");
DEFINE_double(rate_hz, kDefaults.rate_hz, "sample rate [Hz], in (0, 100000]");
DEFINE_double(latency_s, kDefaults.latency_s,
              "the sample stamped t measures the motion at t - latency [s]");
DEFINE_double(gyro_noise_rad_s_sqrt_hz, kDefaults.gyro_noise_rad_s_sqrt_hz,
              "gyro white noise density [rad/s/sqrt(Hz)]");
DEFINE_double(accel_noise_m_s2_sqrt_hz, kDefaults.accel_noise_m_s2_sqrt_hz,
              "accelerometer white noise density [m/s^2/sqrt(Hz)]");
DEFINE_string(gyro_bias_rad_s, "0,0,0", "initial gyro bias x,y,z [rad/s]");
DEFINE_string(accel_bias_m_s2, "0,0,0", "initial accelerometer bias x,y,z [m/s^2]");
DEFINE_double(gyro_bias_walk_rad_s2_sqrt_hz, kDefaults.gyro_bias_walk_rad_s2_sqrt_hz,
              "gyro bias random walk [rad/s^2/sqrt(Hz)]");
DEFINE_double(accel_bias_walk_m_s3_sqrt_hz, kDefaults.accel_bias_walk_m_s3_sqrt_hz,
              "accelerometer bias random walk [m/s^3/sqrt(Hz)]");
DEFINE_string(gyro_scale_error, "0,0,0",
              "gyro scale errors x,y,z (the gyro reads (1 + s) times the true rate per axis)");
DEFINE_string(accel_scale_error, "0,0,0", "accelerometer scale errors x,y,z");
DEFINE_uint64(seed, kDefaults.seed, "noise and bias-walk seed");

namespace orientrack {
namespace {

constexpr char kTool[] = "simulate_imu";

int Run() {
  if (FLAGS_trajectory.empty()) return FailFlag(kTool, "trajectory", "", "is required");
  if (FLAGS_out.empty()) return FailFlag(kTool, "out", "", "is required");
  if (const int status = CheckOutputFileFlag(kTool, "out", FLAGS_out); status != 0) return status;
  if (const int status =
          CheckOutputsAreNotInputs(kTool, {{"trajectory", FLAGS_trajectory}}, {{"out", FLAGS_out}});
      status != 0) {
    return status;
  }
  ImuSimulationOptions options;
  options.rate_hz = FLAGS_rate_hz;
  options.latency_s = FLAGS_latency_s;
  options.gyro_noise_rad_s_sqrt_hz = FLAGS_gyro_noise_rad_s_sqrt_hz;
  options.accel_noise_m_s2_sqrt_hz = FLAGS_accel_noise_m_s2_sqrt_hz;
  options.gyro_bias_walk_rad_s2_sqrt_hz = FLAGS_gyro_bias_walk_rad_s2_sqrt_hz;
  options.accel_bias_walk_m_s3_sqrt_hz = FLAGS_accel_bias_walk_m_s3_sqrt_hz;
  options.seed = FLAGS_seed;
  Eigen::Vector3d gyro_scale, accel_scale;
  const struct {
    const char* flag;
    const std::string& text;
    Eigen::Vector3d* value;
  } vectors[] = {{"gyro_bias_rad_s", FLAGS_gyro_bias_rad_s, &options.gyro_bias_rad_s},
                 {"accel_bias_m_s2", FLAGS_accel_bias_m_s2, &options.accel_bias_m_s2},
                 {"gyro_scale_error", FLAGS_gyro_scale_error, &gyro_scale},
                 {"accel_scale_error", FLAGS_accel_scale_error, &accel_scale}};
  for (const auto& v : vectors) {
    if (!ParseVector3(v.text, v.value)) {
      return FailFlag(kTool, v.flag, v.text, "must be three finite numbers x,y,z");
    }
  }
  // The scale flags in their own words (the options hold a gyro error matrix).
  for (const auto* v : {&vectors[2], &vectors[3]}) {
    if (!(v->value->array().abs() < kMaxSensorError).all()) {
      return FailFlag(kTool, v->flag, v->text, "entries must be below 0.5 in magnitude");
    }
  }
  options.gyro_error_matrix = gyro_scale.asDiagonal();
  options.accel_scale_error = accel_scale;
  std::string error;
  if (!options.IsValid(&error)) return FailOptions(kTool, error);
  Trajectory trajectory;
  if (!LoadTrajectory(FLAGS_trajectory, &trajectory, &error)) return Fail(kTool, error);
  if (FLAGS_repair_late_stamps) {
    std::fprintf(stderr, "%s: %zu late stamp(s) of %s repaired\n", kTool,
                 RepairLateTimestamps(&trajectory), FLAGS_trajectory.c_str());
  }
  ImuRecording imu;
  if (!SimulateImu(trajectory, options, &imu, &error)) {
    return Fail(kTool, FLAGS_trajectory + ": " + error);
  }
  if (!WriteImuCsv(FLAGS_out, imu, &error)) return Fail(kTool, error);
  std::fprintf(stderr, "%s: %zu samples at %g Hz over %.1f s, wrote %s\n", kTool, imu.size(),
               options.rate_hz, imu.timestamp_s.back() - imu.timestamp_s.front(),
               FLAGS_out.c_str());
  return 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags(
      "simulate_imu",
      "simulate_imu --trajectory=PATH --out=imu.csv [--rate_hz=100] [--latency_s=0] "
      "[--gyro_noise_rad_s_sqrt_hz=0] [--gyro_bias_rad_s=0,0,0] [--gyro_scale_error=0,0,0] ...",
      "/tools/", &argc, &argv);
  return orientrack::RunTool("simulate_imu", [] { return orientrack::Run(); });
}
