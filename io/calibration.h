// Raw ADC counts -> SI, with biases estimated from the recording's own static period.
#ifndef ORIENTRACK_IO_CALIBRATION_H_
#define ORIENTRACK_IO_CALIBRATION_H_

#include <string>

#include <Eigen/Core>

#include "io/recordings.h"

namespace orientrack {

// How a 6-axis logger's channels map to the body frame and to physical units.
struct SensorDescription {
  std::string name;  // "ece276a", "si"
  // File row of each body axis: accel x, y, z, then gyro x, y, z. ece276a: {0, 1, 2, 4, 5, 3}.
  int accel_row[3] = {0, 1, 2};
  int gyro_row[3] = {3, 4, 5};
  double accel_sign[3] = {1, 1, 1};  // ece276a: Ax, Ay read with the opposite sign: {-1, -1, 1}
  double gyro_sign[3] = {1, 1, 1};
  double vref_mv = 3300.0;           // ADC reference voltage [mV]
  int adc_bits = 10;
  double accel_sensitivity_mv_per_g = 300.0;
  double gyro_sensitivity_mv_per_deg_s = 3.33;
};

// Built-in presets: "ece276a" (the course's board) and "si" (already rad/s and m/s^2).
// Returns false for an unknown name.
[[nodiscard]] bool SensorPreset(const std::string& name, SensorDescription* sensor);

struct StaticDetectorOptions {
  // Window length for the rolling statistics. Default 0.25 s.
  double window_s = 0.25;
  // A window is static when every gyro channel's standard deviation stays below this.
  // Default 0.01 rad/s (raw: converted with the sensor's scale).
  double max_gyro_std_rad_s = 0.01;
  // And every accelerometer channel's standard deviation stays below this. Default 0.01 g.
  double max_accel_std_g = 0.01;
  // Shortest acceptable static period. Default 0.5 s.
  double min_static_s = 0.5;
  bool IsValid(std::string* error) const;
};

// The static period found at the start of a recording: samples [begin, end).
struct StaticPeriod {
  size_t begin = 0;
  size_t end = 0;
  double duration_s = 0.0;
};

struct CalibrationReport {
  std::string sensor;                      // preset used
  StaticPeriod static_period;
  Eigen::Matrix<double, 6, 1> bias_counts; // file row order; for "si": zeros
  Eigen::Vector3d gyro_bias_rad_s = Eigen::Vector3d::Zero();  // mean gyro over the static period
  Eigen::Vector3d gravity_imu_g = Eigen::Vector3d::UnitZ();   // mean accel over the static period
  size_t duplicates_dropped = 0;
  size_t gaps = 0;                         // intervals > 5x the median interval
  double max_gap_s = 0.0;
  double median_dt_s = 0.0;
};

// Finds the longest low-motion window starting within the first seconds of the recording.
// Works on calibrated data (rad/s, g). False with *error when there is none.
[[nodiscard]] bool DetectStaticPeriod(const ImuRecording& imu, const StaticDetectorOptions& options,
                                      StaticPeriod* period, std::string* error);

// Converts counts to SI and removes the biases estimated over the static period: the gyro bias is
// the static mean; the accelerometer x, y biases are the static means, and the gravity-axis bias is
// chosen so that the static reading is +1 g. Timestamps: duplicates are dropped (counted), time
// going backwards is an error, gaps are counted.
[[nodiscard]] bool CalibrateRawImu(const RawImuRecording& raw, const SensorDescription& sensor,
                                   const StaticDetectorOptions& options, ImuRecording* imu,
                                   CalibrationReport* report, std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_IO_CALIBRATION_H_
