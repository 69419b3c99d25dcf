#include "core/calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/option_error.h"
#include "core/units.h"

namespace orientrack {
namespace {


std::string Number(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%g", value);
  return buffer;
}

std::string Seconds(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.3f s", value);
  return buffer;
}

// What the timestamp policy keeps.
struct TimestampCheck {
  std::vector<size_t> kept;  // indices into the input
  size_t duplicates = 0;
  size_t gaps = 0;
  double max_gap_s = 0.0;
  double median_dt_s = 0.0;
};

}  // namespace

std::string SampleIntervalTooLong(size_t sample, double interval_s) {
  return "sample " + std::to_string(sample) + " is " + Seconds(interval_s) +
         " after the one before it (more than a day: a clock jump, or two recordings)";
}

namespace {

bool CheckTimestamps(const std::vector<double>& t, const std::string& where, TimestampCheck* check,
                     std::string* error) {
  check->kept.clear();
  check->kept.reserve(t.size());
  if (t.empty()) {
    *error = where + ": no samples";
    return false;
  }
  for (size_t k = 0; k < t.size(); ++k) {
    if (!std::isfinite(t[k])) {
      *error = where + ": timestamp of sample " + std::to_string(k) + " is not finite (" +
               Number(t[k]) + ")";
      return false;
    }
    if (!check->kept.empty()) {
      const double previous = t[check->kept.back()];
      if (t[k] == previous) {
        ++check->duplicates;
        continue;
      }
      if (t[k] < previous) {
        *error = where + ": time goes backwards at sample " + std::to_string(k) + " (" +
                 Seconds(t[k] - t[0]) + " after " + Seconds(previous - t[0]) + ")";
        return false;
      }
      if (t[k] - previous > kMaxSampleIntervalS) {
        *error = where + ": " + SampleIntervalTooLong(k, t[k] - previous);
        return false;
      }
    }
    check->kept.push_back(k);
  }
  std::vector<double> dt;
  dt.reserve(check->kept.size());
  for (size_t i = 1; i < check->kept.size(); ++i) {
    dt.push_back(t[check->kept[i]] - t[check->kept[i - 1]]);
  }
  if (dt.empty()) {
    *error = where + ": only one distinct timestamp (" + std::to_string(t.size()) + " samples)";
    return false;
  }
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  check->median_dt_s = sorted[sorted.size() / 2];
  if (!(check->median_dt_s >= kMinMedianIntervalS && check->median_dt_s <= kMaxMedianIntervalS)) {
    const double median_s = check->median_dt_s;
    const char* guess = median_s > 1.0 && median_s <= 1000.0 ? " (milliseconds?)"
                        : median_s > 1000.0                  ? " (microseconds?)"
                                                             : "";
    *error = where + ": median interval " + Number(median_s) + " s is no IMU rate (expected " +
             Number(kMinMedianIntervalS) + " to " + Number(kMaxMedianIntervalS) +
             " s); timestamps must be in seconds" + guess;
    return false;
  }
  for (double interval : dt) {
    check->max_gap_s = std::max(check->max_gap_s, interval);
    if (interval > kGapFactor * check->median_dt_s) ++check->gaps;
  }
  return true;
}

// Rolling mean/std of one channel through prefix sums, relative to the first value to keep the
// squares small.
class RollingStats {
 public:
  explicit RollingStats(const std::vector<double>& x) : sum_(x.size() + 1), sum_sq_(x.size() + 1) {
    const double origin = x.empty() ? 0.0 : x[0];
    for (size_t i = 0; i < x.size(); ++i) {
      const double v = x[i] - origin;
      sum_[i + 1] = sum_[i] + v;
      sum_sq_[i + 1] = sum_sq_[i] + v * v;
    }
  }
  // Population standard deviation over [begin, end).
  double Std(size_t begin, size_t end) const {
    const double n = static_cast<double>(end - begin);
    const double mean = (sum_[end] - sum_[begin]) / n;
    const double var = (sum_sq_[end] - sum_sq_[begin]) / n - mean * mean;
    return std::sqrt(std::max(var, 0.0));
  }

 private:
  std::vector<double> sum_, sum_sq_;
};

double MedianInterval(const std::vector<double>& t) {
  std::vector<double> dt;
  for (size_t i = 1; i < t.size(); ++i) dt.push_back(t[i] - t[i - 1]);
  if (dt.empty()) return 0.0;
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  return dt[dt.size() / 2];
}

void FillTimestampReport(const TimestampCheck& check, size_t samples_in,
                         CalibrationReport* report) {
  report->samples_in = samples_in;
  report->duplicates_dropped = check.duplicates;
  report->gaps = check.gaps;
  report->max_gap_s = check.max_gap_s;
  report->median_dt_s = check.median_dt_s;
}

}  // namespace

double SensorDescription::AccelScaleGPerCount() const {
  return vref_mv / (std::ldexp(1.0, adc_bits) - 1.0) / accel_sensitivity_mv_per_g;
}

double SensorDescription::GyroScaleRadSPerCount() const {
  return vref_mv / (std::ldexp(1.0, adc_bits) - 1.0) / gyro_sensitivity_mv_per_deg_s * kDegToRad;
}

bool SensorDescription::IsValid(std::string* error) const {
  const std::string type = "SensorDescription(" + name + ")";
  const std::string prefix = type + "::";
  bool used[6] = {false, false, false, false, false, false};
  for (int axis = 0; axis < 3; ++axis) {
    for (const int row : {accel_row[axis], gyro_row[axis]}) {
      if (row < 0 || row > 5 || used[row]) {
        *error =
            prefix + "rows: row " + std::to_string(row) +
            " is out of [0, 5] or used twice (accel and gyro rows must be a permutation of 0..5)";
        return false;
      }
      used[row] = true;
    }
    for (const double sign : {accel_sign[axis], gyro_sign[axis]}) {
      if (sign != 1.0 && sign != -1.0) {
        *error = prefix + "sign " + Number(sign) + " on axis " + std::to_string(axis) +
                 ": must be +1 or -1";
        return false;
      }
    }
  }
  if (si_units) return true;
  if (adc_bits < 1 || adc_bits > 31) {
    return FailOption(type, "adc_bits", adc_bits, "must be in [1, 31]", error);
  }
  if (!(vref_mv > 0.0) || !std::isfinite(vref_mv)) {
    return FailOption(type, "vref_mv", vref_mv, "must be > 0", error);
  }
  if (!(accel_sensitivity_mv_per_g > 0.0) || !std::isfinite(accel_sensitivity_mv_per_g)) {
    return FailOption(type, "accel_sensitivity_mv_per_g", accel_sensitivity_mv_per_g, "must be > 0",
                      error);
  }
  if (!(gyro_sensitivity_mv_per_deg_s > 0.0) || !std::isfinite(gyro_sensitivity_mv_per_deg_s)) {
    return FailOption(type, "gyro_sensitivity_mv_per_deg_s", gyro_sensitivity_mv_per_deg_s,
                      "must be > 0", error);
  }
  return true;
}

bool SensorPreset(const std::string& name, SensorDescription* sensor) {
  SensorDescription preset;
  preset.name = name;
  if (name == "ece276a") {
    // vals rows [Ax, Ay, Az, Wz, Wx, Wy]; Ax and Ay read with the opposite sign to the body frame.
    const int accel_row[3] = {0, 1, 2};
    const int gyro_row[3] = {4, 5, 3};
    const double accel_sign[3] = {-1, -1, 1};
    std::copy(accel_row, accel_row + 3, preset.accel_row);
    std::copy(gyro_row, gyro_row + 3, preset.gyro_row);
    std::copy(accel_sign, accel_sign + 3, preset.accel_sign);
    preset.vref_mv = 3300.0;
    preset.adc_bits = 10;
    // The ADXL335 is ratiometric: its datasheet's 300 mV/g holds at a 3 V supply, and the
    // board runs it at 3.3 V (the ADC reference), hence 330 mV/g. With 300 mV/g the estimator
    // found the x and y accelerometer scale factors 6-12% high on every VICON recording, and
    // the ECE error figures (total / inclination, deg) improve from 4.51 / 1.98 to 3.81 / 1.45
    // at 330 (recordings 1-3: 4.88 / 2.89 -> 3.14 / 1.53; 4-9: 4.32 / 1.52 -> 4.15 / 1.41).
    preset.accel_sensitivity_mv_per_g = 330.0;
    preset.gyro_sensitivity_mv_per_deg_s = 3.33;
    // Levels for a log without a rest: the means of the static starts of the 12 shared course
    // recordings (calibrate_imu), which agree within 0.2 counts for the gyros (0.003 rad/s) and
    // 1.2 counts for the accelerometer. The datasheets' nominal levels (gyro 1.23 V = 381
    // counts, accelerometer mid-supply = 511.5) are up to 11 counts (0.19 rad/s) off here.
    const double nominal_zero_counts[6] = {510.9, 501.0, 503.5, 369.6, 373.6, 375.4};
    std::copy(nominal_zero_counts, nominal_zero_counts + 6, preset.nominal_zero_counts);
    // Leave-one-recording-out over the 9 VICON recordings, 0 to -60 ms in 2.5-10 ms steps (total /
    // inclination, deg): 0 ms 3.814 / 1.451; -10 ms 3.704 / 1.302 in sample, 3.714 / 1.313
    // leave-one-out (-10 ms in 7 folds, -12.5 ms in 2), and better than 0 ms on all 9
    // recordings. The per-recording optimum ranges from -10 ms (4-8) to -27 ms (1, 2).
    preset.latency_s = -0.010;
  } else if (name == "si") {
    preset.si_units = true;  // rows [ax, ay, az, gx, gy, gz] in m/s^2 and rad/s
  } else if (name == "broad") {
    preset.si_units = true;
    preset.latency_s = 0.0025;
  } else {
    return false;
  }
  *sensor = preset;
  return true;
}

bool IsSensorChoice(const std::string& name) {
  SensorDescription unused;
  return name == "auto" || SensorPreset(name, &unused);
}

bool StaticDetectorOptions::IsValid(std::string* error) const {
  auto positive = [&](const char* field, double value) {
    if (value > 0.0 && std::isfinite(value)) return true;
    return FailOption("StaticDetectorOptions", field, value, "must be > 0", error);
  };
  if (!positive("window_s", window_s) || !positive("max_gyro_std_rad_s", max_gyro_std_rad_s) ||
      !positive("max_accel_std_g", max_accel_std_g) || !positive("min_static_s", min_static_s)) {
    return false;
  }
  if (!(max_start_s >= 0.0) || !std::isfinite(max_start_s)) {
    return FailOption("StaticDetectorOptions", "max_start_s", max_start_s, "must be >= 0", error);
  }
  return true;
}

namespace {

// The longest run of static windows that starts within max_start_s of the first sample (any
// length; *found false when there is none). False with *error only for unusable input.
bool LongestStaticRun(const ImuRecording& imu, const StaticDetectorOptions& options,
                      double max_start_s, StaticPeriod* best, bool* found, std::string* error) {
  const size_t n = imu.size();
  if (imu.gyro_rad_s.size() != n || imu.accel_g.size() != n) {
    *error = imu.source + ": IMU recording has inconsistent sizes";
    return false;
  }
  const double median_dt_s = MedianInterval(imu.timestamp_s);
  if (n < 2 || !(median_dt_s > 0.0)) {
    *error = imu.source + ": too few samples (" + std::to_string(n) + ") to detect a static period";
    return false;
  }
  const size_t window =
      std::max<size_t>(2, static_cast<size_t>(std::lround(options.window_s / median_dt_s)));
  if (n < window) {
    *error = imu.source + ": only " + std::to_string(n) + " samples; the static detector's " +
             Number(options.window_s) + " s window needs " + std::to_string(window);
    return false;
  }
  std::vector<RollingStats> stats;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> gyro(n), accel(n);
    for (size_t k = 0; k < n; ++k) {
      gyro[k] = imu.gyro_rad_s[k][axis];
      accel[k] = imu.accel_g[k][axis];
    }
    stats.emplace_back(gyro);
    stats.emplace_back(accel);
  }
  auto is_static = [&](size_t begin) {
    for (int axis = 0; axis < 3; ++axis) {
      if (!(stats[2 * axis].Std(begin, begin + window) < options.max_gyro_std_rad_s)) return false;
      if (!(stats[2 * axis + 1].Std(begin, begin + window) < options.max_accel_std_g)) return false;
    }
    return true;
  };
  const double t0 = imu.timestamp_s.front();
  *found = false;
  for (size_t start = 0; start + window <= n && imu.timestamp_s[start] - t0 <= max_start_s;) {
    if (!is_static(start)) {
      ++start;
      continue;
    }
    size_t last = start;  // last static window start of this run
    while (last + 1 + window <= n && is_static(last + 1)) ++last;
    StaticPeriod run;
    run.begin = start;
    run.end = last + window;
    run.duration_s = imu.timestamp_s[run.end - 1] - imu.timestamp_s[run.begin] + median_dt_s;
    run.found = true;
    run.start_s = imu.timestamp_s[run.begin] - t0;
    if (!*found || run.duration_s > best->duration_s) *best = run;
    *found = true;
    start = last + 1;
  }
  return true;
}

std::string Thresholds(const StaticDetectorOptions& options) {
  return "gyro std < " + Number(options.max_gyro_std_rad_s) + " rad/s and accel std < " +
         Number(options.max_accel_std_g) + " g over " + Number(options.window_s) + " s windows";
}

}  // namespace

bool DetectStaticPeriod(const ImuRecording& imu, const StaticDetectorOptions& options,
                        StaticPeriod* period, std::string* error) {
  if (!options.IsValid(error)) return false;
  StaticPeriod best;
  bool found = false;
  if (!LongestStaticRun(imu, options, options.max_start_s, &best, &found, error)) return false;
  if (!found) {
    *error = imu.source + ": no static period starting in the first " +
             Number(options.max_start_s) + " s (" + Thresholds(options) + ")";
    return false;
  }
  if (best.duration_s < options.min_static_s) {
    char buffer[96];
    std::snprintf(buffer, sizeof(buffer), "%.3f s at %.3f s", best.duration_s, best.start_s);
    *error = imu.source + ": no static period of at least " + Number(options.min_static_s) +
             " s starting in the first " + Number(options.max_start_s) + " s (longest: " + buffer +
             "; " + Thresholds(options) + ")";
    return false;
  }
  *period = best;
  return true;
}

bool DetectRest(const ImuRecording& imu, const StaticDetectorOptions& options,
                StaticPeriod* period, std::string* error) {
  if (!options.IsValid(error)) return false;
  StaticPeriod best;
  bool found = false;
  if (!LongestStaticRun(imu, options, options.max_start_s, &best, &found, error)) return false;
  if (found && best.duration_s >= options.min_static_s) {
    *period = best;
    return true;
  }
  if (!LongestStaticRun(imu, options, std::numeric_limits<double>::infinity(), &best, &found,
                        error)) {
    return false;
  }
  *period = found && best.duration_s >= options.min_static_s ? best : StaticPeriod();
  return true;
}

bool CheckSiUnits(const ImuRecording& imu, std::string* error) {
  const size_t n = imu.size();
  if (n < 2) return true;
  const std::string& name = imu.source.empty() ? std::string("IMU recording") : imu.source;
  std::vector<double> accel_norm_g(n);
  double peak_gyro_rad_s = 0.0;
  for (size_t k = 0; k < n; ++k) {
    accel_norm_g[k] = imu.accel_g[k].norm();
    peak_gyro_rad_s = std::max(peak_gyro_rad_s, imu.gyro_rad_s[k].cwiseAbs().maxCoeff());
  }
  std::vector<double> sorted = accel_norm_g;
  std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
  const double median_accel_m_s2 = sorted[n / 2] * kStandardGravityMS2;
  if (!(median_accel_m_s2 >= 0.3 * kStandardGravityMS2 &&
        median_accel_m_s2 <= 3.0 * kStandardGravityMS2)) {
    const char* guess = median_accel_m_s2 > 100.0 ? " (raw ADC counts? use --sensor=ece276a or auto)"
                        : median_accel_m_s2 < 2.0 ? " (accelerometer in g?)"
                                                  : "";
    *error = name + ": accelerometer: median |accel| " + Number(median_accel_m_s2) +
             " m/s^2 is far from gravity (9.81 m/s^2); expected m/s^2" + guess;
    return false;
  }
  for (size_t k = 0; k < n; ++k) {
    const double peak_accel_g = imu.accel_g[k].cwiseAbs().maxCoeff();
    if (!(peak_accel_g <= kMaxPlausibleAccelG)) {
      *error = name + ": accelerometer: sample " + std::to_string(k) + " (t = " +
               Number(imu.timestamp_s[k]) + " s): " + Number(peak_accel_g * kStandardGravityMS2) +
               " m/s^2 is beyond any accelerometer's range (" +
               Number(kMaxPlausibleAccelG * kStandardGravityMS2) + " m/s^2): a corrupt sample?";
      return false;
    }
  }
  if (peak_gyro_rad_s > kMaxPlausibleGyroRadS) {
    *error = name + ": gyro: peak |rate| " + Number(peak_gyro_rad_s) +
             " rad/s is beyond any gyro's range (" + Number(kMaxPlausibleGyroRadS) +
             " rad/s); expected rad/s (gyro in deg/s?)";
    return false;
  }
  // Windows of 0.5 s: how well does the gyro, as given or times pi/180, carry the accelerometer
  // direction at the start of the window to the one at its end?
  constexpr double kWindowS = 0.5;
  constexpr double kMinTurnRad = 10.0 * kDegToRad;
  constexpr double kAccelNearOneG = 0.1;
  const double t0 = imu.timestamp_s.front();
  const double t1 = imu.timestamp_s.back();
  size_t windows = 0, prefer_degrees = 0;
  size_t begin = 0;
  auto quiet = [&](size_t k) { return std::abs(accel_norm_g[k] - 1.0) < kAccelNearOneG; };
  for (double start_s = t0; start_s + kWindowS <= t1; start_s += kWindowS) {
    while (begin < n && imu.timestamp_s[begin] < start_s) ++begin;
    size_t end = begin;
    while (end + 1 < n && imu.timestamp_s[end + 1] <= start_s + kWindowS) ++end;
    if (end <= begin || !quiet(begin) || !quiet(end)) continue;
    const Eigen::Vector3d a0 = imu.accel_g[begin].normalized();
    const Eigen::Vector3d a1 = imu.accel_g[end].normalized();
    const double measured_turn_rad = std::acos(std::clamp(a0.dot(a1), -1.0, 1.0));
    if (measured_turn_rad < kMinTurnRad) continue;
    // Gravity is fixed in the world: in the body it turns opposite to the body.
    Eigen::Quaterniond as_given = Eigen::Quaterniond::Identity();
    Eigen::Quaterniond as_degrees = Eigen::Quaterniond::Identity();
    for (size_t k = begin; k < end; ++k) {
      const double dt_s = imu.timestamp_s[k + 1] - imu.timestamp_s[k];
      const Eigen::Vector3d turn = imu.gyro_rad_s[k] * dt_s;
      const Eigen::Vector3d turn_deg = turn * kDegToRad;
      if (turn.norm() > 0) as_given = as_given * Eigen::Quaterniond(Eigen::AngleAxisd(turn.norm(), turn.normalized()));
      if (turn_deg.norm() > 0) {
        as_degrees = as_degrees * Eigen::Quaterniond(Eigen::AngleAxisd(turn_deg.norm(), turn_deg.normalized()));
      }
    }
    const auto miss_rad = [&](const Eigen::Quaterniond& q_begin_end) {
      const Eigen::Vector3d predicted = q_begin_end.conjugate() * a0;
      return std::acos(std::clamp(predicted.dot(a1), -1.0, 1.0));
    };
    ++windows;
    if (miss_rad(as_degrees) < 0.5 * miss_rad(as_given)) ++prefer_degrees;
  }
  constexpr size_t kMinWindows = 5;
  if (windows >= kMinWindows && prefer_degrees > 0.8 * static_cast<double>(windows)) {
    *error = name + ": gyro: the rates match the accelerometer's turns only when read as deg/s (" +
             std::to_string(prefer_degrees) + " of " + std::to_string(windows) +
             " turning windows); expected rad/s";
    return false;
  }
  return true;
}

namespace {

// CheckSiSamples' checks, keeping what the timestamp policy keeps (duplicates dropped).
bool CheckSiSamplesKept(const ImuRecording& input, const std::string& timestamp_field,
                        TimestampCheck* check, ImuRecording* kept, std::string* error) {
  const size_t n = input.size();
  if (input.gyro_rad_s.size() != n || input.accel_g.size() != n) {
    *error = input.source + ": IMU recording has inconsistent sizes";
    return false;
  }
  for (size_t k = 0; k < n; ++k) {
    if (!input.gyro_rad_s[k].allFinite() || !input.accel_g[k].allFinite()) {
      *error = input.source + ": sample " + std::to_string(k) + ": " +
               (input.gyro_rad_s[k].allFinite() ? "accel" : "gyro") +
               " is not finite (NaN/inf samples are an error, not skipped)";
      return false;
    }
  }
  if (!CheckTimestamps(input.timestamp_s, input.source + ": " + timestamp_field, check, error)) {
    return false;
  }
  kept->source = input.source;
  for (size_t k : check->kept) {
    kept->timestamp_s.push_back(input.timestamp_s[k]);
    kept->gyro_rad_s.push_back(input.gyro_rad_s[k]);
    kept->accel_g.push_back(input.accel_g[k]);
  }
  return CheckSiUnits(*kept, error);
}

}  // namespace

bool CheckSiSamples(const ImuRecording& input, const std::string& timestamp_field,
                    std::string* error) {
  TimestampCheck check;
  ImuRecording kept;
  return CheckSiSamplesKept(input, timestamp_field, &check, &kept, error);
}

bool CalibrateSiImu(const ImuRecording& input, const StaticDetectorOptions& options,
                    const std::string& timestamp_field, ImuRecording* imu,
                    CalibrationReport* report, std::string* error) {
  if (!options.IsValid(error)) return false;
  const size_t n = input.size();
  TimestampCheck check;
  ImuRecording kept;
  if (!CheckSiSamplesKept(input, timestamp_field, &check, &kept, error)) return false;
  CalibrationReport result;
  result.sensor = "si";
  FillTimestampReport(check, n, &result);
  if (!DetectRest(kept, options, &result.static_period, error)) return false;
  const StaticPeriod& rest = result.static_period;
  if (rest.found) {
    Eigen::Vector3d gyro_sum = Eigen::Vector3d::Zero(), accel_sum = Eigen::Vector3d::Zero();
    for (size_t k = rest.begin; k < rest.end; ++k) {
      gyro_sum += kept.gyro_rad_s[k];
      accel_sum += kept.accel_g[k];
    }
    const double count = static_cast<double>(rest.end - rest.begin);
    result.gyro_zero_rate_level_rad_s = gyro_sum / count;
    result.gravity_imu_g = accel_sum / count;
  } else {
    // No rest: an SI sensor is taken to be calibrated (zero offset); the estimator finds the
    // residual bias. gravity_imu_g: the mean over the log.
    Eigen::Vector3d accel_sum = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& accel : kept.accel_g) accel_sum += accel;
    result.gravity_imu_g = accel_sum / static_cast<double>(kept.size());
  }
  for (Eigen::Vector3d& gyro : kept.gyro_rad_s) gyro -= result.gyro_zero_rate_level_rad_s;
  *imu = std::move(kept);
  *report = result;
  return true;
}

bool CalibrateRawImu(const RawImuRecording& raw, const SensorDescription& sensor,
                     const StaticDetectorOptions& options, ImuRecording* imu,
                     CalibrationReport* report, std::string* error) {
  if (!sensor.IsValid(error) || !options.IsValid(error)) return false;
  const size_t n = raw.timestamp_s.size();
  if (raw.counts.size() != n) {
    *error = raw.source + ": " + std::to_string(n) + " timestamps but " +
             std::to_string(raw.counts.size()) + " samples";
    return false;
  }
  for (size_t k = 0; k < n; ++k) {
    for (int row = 0; row < 6; ++row) {
      if (!std::isfinite(raw.counts[k][row])) {
        *error = raw.source + ": key 'vals': sample " + std::to_string(k) + ", row " +
                 std::to_string(row) + " is not finite (" + Number(raw.counts[k][row]) +
                 "; NaN/inf samples are an error, not skipped)";
        return false;
      }
    }
  }
  if (sensor.si_units) {
    ImuRecording si;
    si.source = raw.source;
    si.timestamp_s = raw.timestamp_s;
    for (const auto& c : raw.counts) {
      Eigen::Vector3d gyro, accel;
      for (int axis = 0; axis < 3; ++axis) {
        gyro[axis] = sensor.gyro_sign[axis] * c[sensor.gyro_row[axis]];
        accel[axis] = sensor.accel_sign[axis] * c[sensor.accel_row[axis]] / kStandardGravityMS2;
      }
      si.gyro_rad_s.push_back(gyro);
      si.accel_g.push_back(accel);
    }
    if (!CalibrateSiImu(si, options, "key 'ts'", imu, report, error)) return false;
    report->sensor = sensor.name;
    return true;
  }

  TimestampCheck check;
  if (!CheckTimestamps(raw.timestamp_s, raw.source + ": key 'ts'", &check, error)) return false;
  const double max_count = std::ldexp(1.0, sensor.adc_bits) - 1.0;
  for (size_t k = 0; k < n; ++k) {
    for (int row = 0; row < 6; ++row) {
      if (!(raw.counts[k][row] >= 0.0 && raw.counts[k][row] <= max_count)) {
        *error = raw.source + ": key 'vals': sample " + std::to_string(k) + ", row " +
                 std::to_string(row) + ": " + Number(raw.counts[k][row]) +
                 " counts is outside the " + std::to_string(sensor.adc_bits) +
                 "-bit ADC's range 0-" + Number(max_count) +
                 " (counts negated in uint16 wrap to 65536 - x)";
        return false;
      }
    }
  }
  const double accel_scale = sensor.AccelScaleGPerCount();
  const double gyro_scale = sensor.GyroScaleRadSPerCount();
  // Body-frame values for given biases (in counts, file row order).
  auto convert = [&](const Eigen::Matrix<double, 6, 1>& c, const Eigen::Matrix<double, 6, 1>& bias,
                     Eigen::Vector3d* gyro, Eigen::Vector3d* accel) {
    for (int axis = 0; axis < 3; ++axis) {
      const int a = sensor.accel_row[axis];
      const int g = sensor.gyro_row[axis];
      (*accel)[axis] = sensor.accel_sign[axis] * (c[a] - bias[a]) * accel_scale;
      (*gyro)[axis] = sensor.gyro_sign[axis] * (c[g] - bias[g]) * gyro_scale;
    }
  };

  // Bias-free nominal scaling for the detector.
  ImuRecording nominal;
  nominal.source = raw.source;
  const Eigen::Matrix<double, 6, 1> zero = Eigen::Matrix<double, 6, 1>::Zero();
  for (size_t k : check.kept) {
    Eigen::Vector3d gyro, accel;
    convert(raw.counts[k], zero, &gyro, &accel);
    nominal.timestamp_s.push_back(raw.timestamp_s[k]);
    nominal.gyro_rad_s.push_back(gyro);
    nominal.accel_g.push_back(accel);
  }
  CalibrationReport result;
  result.sensor = sensor.name;
  FillTimestampReport(check, n, &result);
  if (!DetectRest(nominal, options, &result.static_period, error)) return false;
  const StaticPeriod& rest = result.static_period;

  Eigen::Matrix<double, 6, 1> bias;
  for (int row = 0; row < 6; ++row) bias[row] = sensor.nominal_zero_counts[row];
  if (rest.found) {
    Eigen::Matrix<double, 6, 1> mean = Eigen::Matrix<double, 6, 1>::Zero();
    for (size_t i = rest.begin; i < rest.end; ++i) mean += raw.counts[check.kept[i]];
    mean /= static_cast<double>(rest.end - rest.begin);
    for (int axis = 0; axis < 3; ++axis) bias[sensor.gyro_row[axis]] = mean[sensor.gyro_row[axis]];
    // The accelerometer levels from the rest only when it is level: the x, y readings are then
    // their zero-g levels and z reads +1 g. The nominal zero-g levels tell the tilt.
    Eigen::Vector3d accel_nominal_g;
    for (int axis = 0; axis < 3; ++axis) {
      const int a = sensor.accel_row[axis];
      accel_nominal_g[axis] = sensor.accel_sign[axis] * (mean[a] - bias[a]) * accel_scale;
    }
    constexpr double kMaxLevelTiltRad = 10.0 * kDegToRad;
    if (accel_nominal_g.normalized().z() > std::cos(kMaxLevelTiltRad)) {
      for (int axis = 0; axis < 2; ++axis) bias[sensor.accel_row[axis]] = mean[sensor.accel_row[axis]];
      // Gravity axis (body z): the static reading is +1 g, i.e.
      // accel_sign_z * (mean_z - bias_z) * scale = 1  =>  bias_z = mean_z - accel_sign_z / scale.
      bias[sensor.accel_row[2]] = mean[sensor.accel_row[2]] - sensor.accel_sign[2] / accel_scale;
    }
  }
  result.bias_counts = bias;
  for (int axis = 0; axis < 3; ++axis) {
    result.gyro_zero_rate_level_rad_s[axis] =
        sensor.gyro_sign[axis] * bias[sensor.gyro_row[axis]] * gyro_scale;
  }

  ImuRecording calibrated;
  calibrated.source = raw.source;
  calibrated.timestamp_s = nominal.timestamp_s;
  Eigen::Vector3d accel_sum = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < check.kept.size(); ++i) {
    Eigen::Vector3d gyro, accel;
    convert(raw.counts[check.kept[i]], bias, &gyro, &accel);
    calibrated.gyro_rad_s.push_back(gyro);
    calibrated.accel_g.push_back(accel);
    if (!rest.found || (i >= rest.begin && i < rest.end)) accel_sum += accel;
  }
  // Counts that are not this sensor's (all zero, another board's): gravity far from 1 g.
  std::vector<double> accel_norm_g;
  accel_norm_g.reserve(calibrated.accel_g.size());
  for (const Eigen::Vector3d& accel : calibrated.accel_g) accel_norm_g.push_back(accel.norm());
  std::nth_element(accel_norm_g.begin(), accel_norm_g.begin() + accel_norm_g.size() / 2,
                   accel_norm_g.end());
  const double median_accel_g = accel_norm_g[accel_norm_g.size() / 2];
  if (!(median_accel_g >= 0.3 && median_accel_g <= 3.0)) {
    *error = raw.source + ": key 'vals': median |accel| " + Number(median_accel_g) +
             " g with the " + sensor.name +
             " preset's conversion is far from 1 g: not that sensor's counts";
    return false;
  }
  // Mean over the rest; without one, over the log.
  result.gravity_imu_g =
      accel_sum / static_cast<double>(rest.found ? rest.end - rest.begin : check.kept.size());
  *imu = std::move(calibrated);
  *report = result;
  return true;
}

}  // namespace orientrack
