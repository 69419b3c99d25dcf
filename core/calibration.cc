#include "core/calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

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

bool DetectStaticPeriod(const ImuRecording& imu, const StaticDetectorOptions& options,
                        StaticPeriod* period, std::string* error) {
  if (!options.IsValid(error)) return false;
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
  StaticPeriod best;
  bool found = false;
  for (size_t start = 0;
       start + window <= n && imu.timestamp_s[start] - t0 <= options.max_start_s;) {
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
    if (!found || run.duration_s > best.duration_s) best = run;
    found = true;
    start = last + 1;
  }
  const std::string thresholds = "gyro std < " + Number(options.max_gyro_std_rad_s) +
                                 " rad/s and accel std < " + Number(options.max_accel_std_g) +
                                 " g over " + Number(options.window_s) + " s windows";
  if (!found) {
    *error = imu.source + ": no static period starting in the first " +
             Number(options.max_start_s) + " s (" + thresholds + ")";
    return false;
  }
  if (best.duration_s < options.min_static_s) {
    char buffer[96];
    std::snprintf(buffer, sizeof(buffer), "%.3f s at %.3f s", best.duration_s,
                  imu.timestamp_s[best.begin] - t0);
    *error = imu.source + ": no static period of at least " + Number(options.min_static_s) +
             " s starting in the first " + Number(options.max_start_s) + " s (longest: " + buffer +
             "; " + thresholds + ")";
    return false;
  }
  *period = best;
  return true;
}

bool CalibrateSiImu(const ImuRecording& input, const StaticDetectorOptions& options,
                    const std::string& timestamp_field, ImuRecording* imu,
                    CalibrationReport* report, std::string* error) {
  if (!options.IsValid(error)) return false;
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
  TimestampCheck check;
  if (!CheckTimestamps(input.timestamp_s, input.source + ": " + timestamp_field, &check, error)) {
    return false;
  }
  ImuRecording kept;
  kept.source = input.source;
  for (size_t k : check.kept) {
    kept.timestamp_s.push_back(input.timestamp_s[k]);
    kept.gyro_rad_s.push_back(input.gyro_rad_s[k]);
    kept.accel_g.push_back(input.accel_g[k]);
  }
  CalibrationReport result;
  result.sensor = "si";
  FillTimestampReport(check, n, &result);
  if (!DetectStaticPeriod(kept, options, &result.static_period, error)) return false;
  Eigen::Vector3d gyro_sum = Eigen::Vector3d::Zero(), accel_sum = Eigen::Vector3d::Zero();
  for (size_t k = result.static_period.begin; k < result.static_period.end; ++k) {
    gyro_sum += kept.gyro_rad_s[k];
    accel_sum += kept.accel_g[k];
  }
  const double count = static_cast<double>(result.static_period.end - result.static_period.begin);
  result.gyro_zero_rate_level_rad_s = gyro_sum / count;
  result.gravity_imu_g = accel_sum / count;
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
  if (!DetectStaticPeriod(nominal, options, &result.static_period, error)) return false;

  Eigen::Matrix<double, 6, 1> mean = Eigen::Matrix<double, 6, 1>::Zero();
  for (size_t i = result.static_period.begin; i < result.static_period.end; ++i) {
    mean += raw.counts[check.kept[i]];
  }
  mean /= static_cast<double>(result.static_period.end - result.static_period.begin);
  Eigen::Matrix<double, 6, 1> bias = mean;
  // Gravity axis (body z): the static reading is +1 g, i.e.
  // accel_sign_z * (mean_z - bias_z) * scale = 1  =>  bias_z = mean_z - accel_sign_z / scale.
  bias[sensor.accel_row[2]] = mean[sensor.accel_row[2]] - sensor.accel_sign[2] / accel_scale;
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
    if (i >= result.static_period.begin && i < result.static_period.end) accel_sum += accel;
  }
  result.gravity_imu_g =
      accel_sum / static_cast<double>(result.static_period.end - result.static_period.begin);
  *imu = std::move(calibrated);
  *report = result;
  return true;
}

}  // namespace orientrack
