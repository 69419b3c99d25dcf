// Raw ADC counts -> SI, with biases estimated from the recording's own static period.
//
// Conversion: value = (raw - bias) * vref_mv / (2^adc_bits - 1) / sensitivity, times the axis
// sign; gyro deg/s -> rad/s. The arithmetic is done in double (the course's `vals` are uint16:
// negating them in 16 bits would wrap).
//
// Policy for bad samples and timestamps (applied by CalibrateRawImu and CalibrateSiImu):
// - a non-finite sample (NaN/inf in any channel) or timestamp is an error naming the sample index:
//   dropping it would open a silent gap in the gyro integration, and a logger that writes NaN is
//   broken rather than noisy;
// - samples with a timestamp equal to the previous one are dropped and counted
//   (CalibrationReport::duplicates_dropped);
// - time going backwards is an error, e.g.
//   "imuRaw1.p: key 'ts': time goes backwards at sample 120 (1.234 s after 1.240 s)"
//   (sample index in the file, times relative to the first sample);
// - intervals longer than kGapFactor x the median interval are counted as gaps
//   (CalibrationReport::gaps); the recording is kept whole;
// - fewer samples than the static detector's window needs is an error.
// Static period: the detector (DetectStaticPeriod) runs on bias-free data, so raw counts are first
// scaled with the nominal sensitivities (a standard deviation does not depend on the bias).
// A log need not start at rest (DetectRest): the rest at the start is taken when there is one,
// else the longest rest anywhere, else none; without a rest the zero-rate and zero-g levels are
// the preset's nominal ones (SensorDescription::nominal_zero_counts; zero gyro offset for SI
// data) and the estimator is left to find the residual bias with a wide prior
// (EstimatorOptions::ForSensor(name, /*rest_found=*/false)).
// Units that look wrong are refused with one line (CheckSiUnits, and the median interval of the
// timestamps): time in ms or us, gyro in deg/s, raw counts or g read as m/s^2.
#ifndef ORIENTRACK_CORE_CALIBRATION_H_
#define ORIENTRACK_CORE_CALIBRATION_H_

#include <Eigen/Core>
#include <string>

#include "core/recordings.h"

namespace orientrack {

// How a 6-axis logger's channels map to the body frame and to physical units.
struct SensorDescription {
  std::string name;  // "ece276a", "si", "broad" (si with the BROAD IMU's latency)
  // File row of each body axis: accel x, y, z, then gyro x, y, z. ece276a: {0, 1, 2, 4, 5, 3}.
  int accel_row[3] = {0, 1, 2};
  int gyro_row[3] = {3, 4, 5};
  double accel_sign[3] = {1, 1, 1};  // ece276a: Ax, Ay read with the opposite sign: {-1, -1, 1}
  double gyro_sign[3] = {1, 1, 1};
  double vref_mv = 3300.0;  // ADC reference voltage [mV]
  int adc_bits = 10;
  double accel_sensitivity_mv_per_g = 300.0;
  double gyro_sensitivity_mv_per_deg_s = 3.33;
  // The reading at zero rate / zero g per file row [counts], used when the log has no rest to
  // measure it. Default mid-scale, (2^adc_bits - 1) / 2 (511.5 at 10 bits). "ece276a": the mean
  // of the 12 shared course recordings' static starts (the gyros' datasheet level, 1.23 V =
  // 381 counts, is 6-11 counts, 0.1-0.2 rad/s, off on this board).
  double nominal_zero_counts[6] = {511.5, 511.5, 511.5, 511.5, 511.5, 511.5};
  // True for "si": the accel rows are already m/s^2 and the gyro rows rad/s; no ADC scaling and
  // no count biases (only the static-mean gyro is removed).
  bool si_units = false;
  // How long the samples lag their timestamps on the ground truth's clock (a filter delay, or a
  // logger that stamps late) [s]; negative when the samples lead them. Loading subtracts it from
  // every timestamp. Chosen by leave-one-recording-out (bench/loo_defaults, latency_s candidates):
  // "broad" 2.5 ms (the best mean in all 14 folds); "ece276a" -10 ms (the course logger's stamps
  // are 10 ms early against VICON; the best mean in 7 of 9 folds, -12.5 ms in the other 2);
  // 0 for "si".
  double latency_s = 0.0;

  double AccelScaleGPerCount() const;    // vref / (2^bits - 1) / accel sensitivity
  double GyroScaleRadSPerCount() const;  // vref / (2^bits - 1) / gyro sensitivity, in rad/s
  // Rows are a permutation of 0..5, signs +-1, positive scales. E.g.
  // "SensorDescription::adc_bits = 0: must be in [1, 31]".
  bool IsValid(std::string* error) const;
};

// Intervals longer than this many median intervals count as gaps.
constexpr double kGapFactor = 5.0;

// Built-in presets: "ece276a" (the course's board) and "si" (already rad/s and m/s^2).
// Returns false for an unknown name.
[[nodiscard]] bool SensorPreset(const std::string& name, SensorDescription* sensor);

// What --sensor accepts: "auto" (chosen from the file's content) or a preset name.
constexpr char kSensorChoices[] = "auto, ece276a, si or broad";
bool IsSensorChoice(const std::string& name);

struct StaticDetectorOptions {
  // Window length for the rolling statistics. Default 0.25 s.
  double window_s = 0.25;
  // A window is static when every gyro channel's standard deviation stays below this.
  // Default 0.02 rad/s (raw: converted with the sensor's scale). One ece276a gyro count is
  // 0.0169 rad/s, so a threshold under one count (0.01) rejects the course's static periods for
  // quantisation noise alone; 0.02 finds 2.9-8.2 s at the start of all 12 recordings.
  double max_gyro_std_rad_s = 0.02;
  // And every accelerometer channel's standard deviation stays below this. Default 0.015 g
  // (ece276a: one count is 0.0108 g).
  double max_accel_std_g = 0.015;
  // Shortest acceptable static period. Default 0.5 s.
  double min_static_s = 0.5;
  // DetectStaticPeriod: the static period must begin within this many seconds of the first
  // sample. Default 2 s. DetectRest prefers such a period and otherwise looks everywhere.
  double max_start_s = 2.0;
  bool IsValid(std::string* error) const;
};

// The static period found at the start of a recording: samples [begin, end).
// Indices refer to the samples of the ImuRecording (after duplicates were dropped).
// duration_s = t[end - 1] - t[begin] + median interval.
struct StaticPeriod {
  size_t begin = 0;
  size_t end = 0;
  double duration_s = 0.0;
  bool found = false;    // false: the log has no rest (begin = end = 0)
  double start_s = 0.0;  // t[begin] - t[0]: where the rest is
};

struct CalibrationReport {
  std::string sensor;  // preset used
  StaticPeriod static_period;
  size_t samples_in = 0;  // samples in the file
  // Biases in counts, file row order (ece276a: Ax Ay Az Wz Wx Wy); for "si": zeros.
  Eigen::Matrix<double, 6, 1> bias_counts = Eigen::Matrix<double, 6, 1>::Zero();
  // The gyro's zero-rate level, removed from every sample, body frame: for raw sensors the bias
  // counts times the nominal scale (the ADC's reading at zero rate: about 6.3 rad/s on the course
  // board); for "si" the static-period mean. Not a bias estimate: the estimator's residual gyro
  // bias (EstimatorResult::gyro_bias_knots_rad_s) is what is left after it.
  Eigen::Vector3d gyro_zero_rate_level_rad_s = Eigen::Vector3d::Zero();
  // Mean calibrated accel over the static period (raw sensors: (0, 0, 1) up to the x/y residual).
  Eigen::Vector3d gravity_imu_g = Eigen::Vector3d::UnitZ();
  size_t duplicates_dropped = 0;
  size_t gaps = 0;         // intervals > 5x the median interval
  double max_gap_s = 0.0;  // longest interval between kept samples
  double median_dt_s = 0.0;
};

// Finds the longest low-motion window starting within the first seconds of the recording.
// Works on calibrated data (rad/s, g; biases do not matter). A window of window_s is static when
// every gyro and accel channel's standard deviation is below the thresholds; the static period is
// the union of a run of consecutive static windows that starts within max_start_s, the longest
// such run. False with *error when there is none of at least min_static_s, or when the recording
// is shorter than one window.
[[nodiscard]] bool DetectStaticPeriod(const ImuRecording& imu, const StaticDetectorOptions& options,
                                      StaticPeriod* period, std::string* error);

// The rest a log's biases are measured on: the static period at the start (DetectStaticPeriod)
// when there is one, else the longest run of static windows anywhere of at least min_static_s,
// else none (period->found = false, still true). False with *error only for a recording shorter
// than one window or with inconsistent sizes.
[[nodiscard]] bool DetectRest(const ImuRecording& imu, const StaticDetectorOptions& options,
                              StaticPeriod* period, std::string* error);

// Refuses SI data whose units look wrong, with one line naming the file and what looks wrong:
// - raw counts, or accel in g, read as m/s^2: the median |accel| is not within 0.3-3 g;
// - a specific force above kMaxPlausibleAccelG (1000 g, beyond high-g parts' 400 g) on any
//   axis, once the median has passed;
// - gyro in deg/s: a peak |gyro| above 50 rad/s (2900 deg/s, beyond the range of common MEMS
//   gyros), or the gyro integrated over 0.5 s windows predicts the accelerometer's change of
//   direction far better when scaled by pi/180 than as given (checked on windows where the
//   accelerometer turns by more than 10 degrees at near 1 g).
// `imu` has accel in g (converted from m/s^2 with standard gravity) and strictly increasing time.
[[nodiscard]] bool CheckSiUnits(const ImuRecording& imu, std::string* error);

// Beyond any common MEMS sensor's range: a gyro rate above this [rad/s] (2900 deg/s) is taken
// to be in deg/s, a specific force above this [g] to be in other units or corrupt.
constexpr double kMaxPlausibleGyroRadS = 50.0;
constexpr double kMaxPlausibleAccelG = 1000.0;
// Two samples more than this apart [s] (a day) are not one recording: a clock jump, a corrupt
// stamp or two logs joined. Refused by every reader and by the estimators.
constexpr double kMaxSampleIntervalS = 86400.0;
// "sample N is X s after the one before it (more than a day: ...)": the one wording of that
// refusal (readers, EstimateTrajectory, the online estimator each prefix their source).
std::string SampleIntervalTooLong(size_t sample, double interval_s);
// A scale-factor or cross-axis error of this fraction of the reading or more is no sensor's
// (I + M turns singular at -1): device calibrations and simulated IMUs stay below it.
constexpr double kMaxSensorError = 0.5;

// The plausible median interval of an IMU's timestamps [s]: 1e-4 (10 kHz) to 1 (1 Hz). Outside
// that, the timestamps are taken to be in other units (ms, us) and refused.
constexpr double kMinMedianIntervalS = 1e-4;
constexpr double kMaxMedianIntervalS = 1.0;

// Converts counts to SI and removes the biases estimated over the static period: the gyro bias is
// the static mean; the accelerometer x, y biases are the static means, and the gravity-axis bias is
// chosen so that the static reading is +1 g. A rest found later than the start (DetectRest) gives
// the gyro levels; its accelerometer levels are used the same way only when the rest is within
// 10 degrees of level (z up), the nominal zero-g levels otherwise. No rest: nominal levels for all
// six rows. Timestamps: duplicates are dropped (counted), time
// going backwards is an error, gaps are counted.
[[nodiscard]] bool CalibrateRawImu(const RawImuRecording& raw, const SensorDescription& sensor,
                                   const StaticDetectorOptions& options, ImuRecording* imu,
                                   CalibrationReport* report, std::string* error);

// CalibrateSiImu's checks alone (the timestamp policy, finite samples, CheckSiUnits), e.g. on the
// first samples of a stream.
[[nodiscard]] bool CheckSiSamples(const ImuRecording& input, const std::string& timestamp_field,
                                  std::string* error);

// The same for an IMU already in SI units (BROAD, CSV; accel in g): timestamp policy, static
// period, static-mean gyro removed. `timestamp_field` names the timestamps in messages
// ("column 't'", "key 'ts'").
[[nodiscard]] bool CalibrateSiImu(const ImuRecording& input, const StaticDetectorOptions& options,
                                  const std::string& timestamp_field, ImuRecording* imu,
                                  CalibrationReport* report, std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_CORE_CALIBRATION_H_
