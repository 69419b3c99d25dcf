// gyro_check_bench (prototype): statistics a log has, without truth, for whether its own gyro
// error fit can be trusted over the device calibration (fitted on the other recordings).
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/shared_data.h"
#include "estimator/device_calibration.h"
#include "estimator/estimator.h"
#include "eval/metrics.h"
#include "tools/cli.h"
#include "tools/tool_flags.h"

DEFINE_string(datasets, "broad", "ece, broad");
DEFINE_string(ece_recordings, "1,2,3,4,5,6,7,8,9", "ECE recordings with VICON.");
DEFINE_string(data_dir, ORIENTRACK_SHARED_DATA_DIR, "Shared data folder.");

namespace orientrack {
namespace {

ImuRecording Slice(const ImuRecording& imu, size_t begin, size_t end) {
  ImuRecording out;
  out.source = imu.source;
  out.timestamp_s.assign(imu.timestamp_s.begin() + begin, imu.timestamp_s.begin() + end);
  out.gyro_rad_s.assign(imu.gyro_rad_s.begin() + begin, imu.gyro_rad_s.begin() + end);
  out.accel_g.assign(imu.accel_g.begin() + begin, imu.accel_g.begin() + end);
  return out;
}

EstimatorOptions Preset(const BenchRecording& r) {
  return EstimatorOptions::ForSensor(r.calibration.sensor, r.calibration.static_period.found);
}

int Run() {
  std::string error;
  std::vector<BenchRecording> recs;
  if (!LoadBenchRecordings(FLAGS_data_dir, FLAGS_datasets, FLAGS_ece_recordings, &recs, &error))
    return Fail("gyro_check_bench", error);
  std::printf("%-36s %6s %6s %6s | %8s %8s %8s %8s %8s %8s\n", "recording", "perlog", "device",
              "off", "lr_full", "mahal", "split", "predA", "predB", "dof");
  std::printf("(then: centred total, mahal_centred)\n");
  for (size_t h = 0; h < recs.size(); ++h) {
    const BenchRecording& r = recs[h];
    std::vector<DeviceRecording> device;
    for (size_t o = 0; o < recs.size(); ++o) {
      if (o != h && recs[o].dataset == r.dataset) device.push_back({recs[o].path, &recs[o].imu, Preset(recs[o])});
    }
    DeviceCalibration cal;
    DeviceCalibrationOptions copt;
    copt.estimate_spread = false;
    if (!CalibrateDevice(device, r.calibration.sensor, copt, &cal, nullptr, &error))
      return Fail("gyro_check_bench", error);
    EstimatorOptions per_log = Preset(r);
    per_log.gyro_error_prior_mean.clear();
    per_log.gyro_error_prior_sigma.clear();
    per_log.compute_uncertainty = true;
    EstimatorOptions fixed = per_log;
    fixed.compute_uncertainty = false;
    ApplyDeviceCalibration(cal, DeviceCalibrationMode::kFixed, &fixed);
    EstimatorOptions centred = per_log;
    centred.compute_uncertainty = true;
    centred.gyro_error_prior_mean.assign(9, 0.0);
    for (int k = 0; k < 9; ++k) if (cal.gyro_error_estimated[k]) centred.gyro_error_prior_mean[k] = cal.gyro_error_theta[k];
    EstimatorResult rc;
    ErrorFigures fc;
    if (!EstimateTrajectory(r.imu, centred, &rc, &error) || !EvaluateTrajectory(rc.trajectory, r.truth, &fc, &error))
      return Fail("gyro_check_bench", error);
    EstimatorOptions off = fixed;
    off.gyro_error_prior_mean.assign(9, 0.0);
    EstimatorResult rp, rf, ro;
    ErrorFigures fp, ff, fo;
    if (!EstimateTrajectory(r.imu, per_log, &rp, &error) || !EstimateTrajectory(r.imu, fixed, &rf, &error) ||
        !EstimateTrajectory(r.imu, off, &ro, &error) ||
        !EvaluateTrajectory(rp.trajectory, r.truth, &fp, &error) ||
        !EvaluateTrajectory(rf.trajectory, r.truth, &ff, &error) ||
        !EvaluateTrajectory(ro.trajectory, r.truth, &fo, &error))
      return Fail("gyro_check_bench", r.name + ": " + error);
    // Free entries.
    std::vector<int> e;
    for (int k = 0; k < 9; ++k) if (rp.gyro_error_covariance(k, k) > 0) e.push_back(k);
    const int n = static_cast<int>(e.size());
    Eigen::MatrixXd c(n, n);
    Eigen::VectorXd d(n);
    Eigen::Matrix<double, 9, 1> mu = Eigen::Matrix<double, 9, 1>::Zero();
    for (int k = 0; k < 9; ++k) if (cal.gyro_error_estimated[k]) mu[k] = cal.gyro_error_theta[k];
    for (int a = 0; a < n; ++a) {
      d[a] = rp.gyro_error_theta[e[a]] - mu[e[a]];
      for (int b = 0; b < n; ++b) c(a, b) = rp.gyro_error_covariance(e[a], e[b]);
    }
    const double mahal = d.dot(c.ldlt().solve(d));
    for (int a = 0; a < n; ++a) {
      d[a] = rc.gyro_error_theta[e[a]] - mu[e[a]];
      for (int b = 0; b < n; ++b) c(a, b) = rc.gyro_error_covariance(e[a], e[b]);
    }
    const double mahal_c = d.dot(c.ldlt().solve(d));
    // Split halves.
    const size_t half = r.imu.size() / 2;
    const ImuRecording a = Slice(r.imu, 0, half), b = Slice(r.imu, half, r.imu.size());
    EstimatorResult ra, rb;
    EstimatorOptions half_options = per_log;
    if (!EstimateTrajectory(a, half_options, &ra, &error) || !EstimateTrajectory(b, half_options, &rb, &error))
      return Fail("gyro_check_bench", error);
    Eigen::VectorXd dab(n);
    Eigen::MatrixXd cab(n, n);
    for (int x = 0; x < n; ++x) {
      dab[x] = ra.gyro_error_theta[e[x]] - rb.gyro_error_theta[e[x]];
      for (int y = 0; y < n; ++y) cab(x, y) = ra.gyro_error_covariance(e[x], e[y]) + rb.gyro_error_covariance(e[x], e[y]);
    }
    const double split = dab.dot(cab.ldlt().solve(dab));
    // Predictive: half B solved with theta fixed at A's fit vs at the device; and vice versa.
    auto fixed_at = [&](const Eigen::Matrix<double, 9, 1>& theta) {
      EstimatorOptions o = fixed;
      o.gyro_error_prior_mean.assign(theta.data(), theta.data() + 9);
      o.gyro_error_prior_sigma.assign(9, 0.0);
      return o;
    };
    EstimatorResult b_a, b_dev, a_b, a_dev;
    if (!EstimateTrajectory(b, fixed_at(ra.gyro_error_theta), &b_a, &error) ||
        !EstimateTrajectory(b, fixed_at(mu), &b_dev, &error) ||
        !EstimateTrajectory(a, fixed_at(rb.gyro_error_theta), &a_b, &error) ||
        !EstimateTrajectory(a, fixed_at(mu), &a_dev, &error))
      return Fail("gyro_check_bench", error);
    std::printf("%-36.36s %6.2f %6.2f %6.2f | %8.2f %8.2f %8.2f %8.2f %8.2f %8d\n", r.name.c_str(),
                fp.total_deg, ff.total_deg, fo.total_deg, rf.final_cost - rp.final_cost, mahal, split,
                b_dev.final_cost - b_a.final_cost, a_dev.final_cost - a_b.final_cost, n);
    std::printf("   centred %6.2f  mahal_c %8.2f\n", fc.total_deg, mahal_c);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags("gyro_check_bench", "gyro_check_bench", "/bench/", &argc, &argv);
  return orientrack::RunTool("gyro_check_bench", [] { return orientrack::Run(); });
}
