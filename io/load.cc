#include "io/load.h"

#include <Eigen/Dense>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "core/nearest_rotation.h"
#include "core/units.h"
#include "io/csv.h"
#include "io/mat_file.h"
#include "io/pickle.h"

namespace orientrack {
namespace {

std::string KeyList(const ArrayDict& arrays) {
  if (arrays.empty()) return "none";
  std::string keys;
  for (const auto& entry : arrays) {
    if (!keys.empty()) keys += ", ";
    keys += entry.first.empty() ? "<bare array>" : entry.first;
  }
  return keys;
}

// Reads a pickle or MATLAB file into arrays (CSV is handled by the callers).
bool ReadArrays(const std::string& path, ArrayDict* arrays, std::string* error) {
  const FileFormat format = DetectFileFormat(path, error);
  switch (format) {
    case FileFormat::kPickle:
      return ReadPickleFile(path, arrays, error);
    case FileFormat::kMatlab:
      return ReadMatFile(path, arrays, error);
    case FileFormat::kCsv:
      *error = path + ": is a CSV file; expected a pickle or MATLAB file here";
      return false;
    case FileFormat::kUnknown:
      return false;
  }
  return false;
}

const NdArray* FindKey(const std::string& path, const ArrayDict& arrays, const std::string& key,
                       std::string* error) {
  const auto it = arrays.find(key);
  if (it == arrays.end()) {
    *error = path + ": no key '" + key + "' (keys: " + KeyList(arrays) + ")";
    return nullptr;
  }
  return &it->second;
}

// A vector of `expected` entries stored as (1, N), (N, 1) or (N,); expected < 0: any N >= 1.
bool ReadVector(const std::string& path, const NdArray& array, const std::string& key,
                int64_t expected, const std::string& expected_why, std::vector<double>* values,
                std::string* error) {
  const bool vector_shape =
      (array.Rank() == 1) || (array.Rank() == 2 && (array.shape[0] == 1 || array.shape[1] == 1));
  const int64_t n = array.NumElements();
  if (!vector_shape || (expected >= 0 && n != expected) || n < 1) {
    *error = path + ": key '" + key + "': expected a vector (1, N) or (N,)" +
             (expected >= 0 ? " with N = " + std::to_string(expected) + expected_why : "") +
             ", got shape " + array.ShapeString();
    return false;
  }
  values->resize(static_cast<size_t>(n));
  for (int64_t k = 0; k < n; ++k) {
    (*values)[static_cast<size_t>(k)] = array.Rank() == 1     ? array.At({k})
                                        : array.shape[0] == 1 ? array.At2(0, k)
                                                              : array.At2(k, 0);
  }
  return true;
}

bool ReadScalar(const std::string& path, const ArrayDict& arrays, const std::string& key,
                double* value, std::string* error) {
  const NdArray* array = FindKey(path, arrays, key, error);
  if (array == nullptr) return false;
  if (array->NumElements() != 1) {
    *error = path + ": key '" + key + "': expected a scalar, got shape " + array->ShapeString();
    return false;
  }
  *value = array->At(std::vector<int64_t>(static_cast<size_t>(array->Rank()), 0));
  return true;
}

// (N, columns) matrix, N >= 1.
bool CheckColumns(const std::string& path, const NdArray& array, const std::string& key,
                  int64_t columns, int64_t expected_rows, std::string* error) {
  if (array.Rank() != 2 || array.shape[1] != columns || array.shape[0] < 1 ||
      (expected_rows >= 0 && array.shape[0] != expected_rows)) {
    *error = path + ": key '" + key + "': expected a 2-D array (N, " + std::to_string(columns) +
             ")" + (expected_rows >= 0 ? " with N = " + std::to_string(expected_rows) : "") +
             ", got shape " + array.ShapeString();
    return false;
  }
  return true;
}

bool ReadSamplingRate(const std::string& path, const ArrayDict& arrays, double* rate_hz,
                      std::string* error) {
  if (!ReadScalar(path, arrays, "sampling_rate", rate_hz, error)) return false;
  if (!(*rate_hz > 0.0) || !std::isfinite(*rate_hz)) {
    *error = path + ": key 'sampling_rate': " + std::to_string(*rate_hz) + " Hz: must be > 0";
    return false;
  }
  return true;
}

// Raw counts: an unsigned integer array, or (MATLAB stores the course's counts as double) every
// value a non-negative integer below 2^16.
bool LooksLikeRawCounts(const NdArray& vals) {
  if (vals.dtype == DType::kUint8 || vals.dtype == DType::kUint16) return true;
  if (vals.dtype != DType::kFloat64 && vals.dtype != DType::kFloat32) return false;
  for (int64_t i = 0; i < vals.shape[0]; ++i) {
    for (int64_t j = 0; j < vals.shape[1]; ++j) {
      const double v = vals.At2(i, j);
      if (!(v >= 0.0 && v < 65536.0 && v == std::floor(v))) return false;
    }
  }
  return true;
}

bool RawFromArrays(const std::string& path, const ArrayDict& arrays, RawImuRecording* raw,
                   const NdArray** vals_out, std::string* error) {
  const NdArray* vals = FindKey(path, arrays, "vals", error);
  if (vals == nullptr) return false;
  if (vals->Rank() != 2 || vals->shape[0] != 6 || vals->shape[1] < 1) {
    *error =
        path + ": key 'vals': expected a 2-D array with 6 rows, got shape " + vals->ShapeString();
    return false;
  }
  const NdArray* ts = FindKey(path, arrays, "ts", error);
  if (ts == nullptr) return false;
  const int64_t n = vals->shape[1];
  RawImuRecording result;
  result.source = path;
  if (!ReadVector(path, *ts, "ts", n, " (one per column of 'vals')", &result.timestamp_s, error)) {
    return false;
  }
  result.counts.resize(static_cast<size_t>(n));
  for (int64_t k = 0; k < n; ++k) {
    for (int64_t row = 0; row < 6; ++row) {
      result.counts[static_cast<size_t>(k)][row] = vals->At2(row, k);  // double: no uint16 wrap
    }
  }
  *raw = std::move(result);
  if (vals_out != nullptr) *vals_out = vals;
  return true;
}

bool BroadImuFromArrays(const std::string& path, const ArrayDict& arrays, ImuRecording* imu,
                        std::string* error) {
  const NdArray* gyr = FindKey(path, arrays, "imu_gyr", error);
  if (gyr == nullptr || !CheckColumns(path, *gyr, "imu_gyr", 3, -1, error)) return false;
  const NdArray* acc = FindKey(path, arrays, "imu_acc", error);
  if (acc == nullptr || !CheckColumns(path, *acc, "imu_acc", 3, gyr->shape[0], error)) return false;
  double rate_hz = 0.0;
  if (!ReadSamplingRate(path, arrays, &rate_hz, error)) return false;
  ImuRecording result;
  result.source = path;
  const int64_t n = gyr->shape[0];
  for (int64_t k = 0; k < n; ++k) {
    const Eigen::Vector3d w(gyr->At2(k, 0), gyr->At2(k, 1), gyr->At2(k, 2));
    const Eigen::Vector3d a(acc->At2(k, 0), acc->At2(k, 1), acc->At2(k, 2));
    if (!w.allFinite() || !a.allFinite()) {
      *error = path + ": key '" + (w.allFinite() ? "imu_acc" : "imu_gyr") + "': sample " +
               std::to_string(k) + " is not finite (NaN/inf IMU samples are an error, not skipped)";
      return false;
    }
    result.timestamp_s.push_back(static_cast<double>(k) / rate_hz);
    result.gyro_rad_s.push_back(w);
    result.accel_g.push_back(a / kStandardGravityMS2);
  }
  *imu = std::move(result);
  return true;
}

// Timestamps of ground truth: finite and non-decreasing (repeats are kept).
bool CheckTruthTimestamps(const std::string& path, const std::vector<double>& t,
                          std::string* error) {
  for (size_t k = 0; k < t.size(); ++k) {
    if (!std::isfinite(t[k])) {
      *error = path + ": key 'ts': timestamp of sample " + std::to_string(k) + " is not finite";
      return false;
    }
    if (k > 0 && t[k] < t[k - 1]) {
      char buffer[160];
      std::snprintf(buffer, sizeof(buffer),
                    ": key 'ts': time goes backwards at sample %zu (%.3f s after %.3f s)", k,
                    t[k] - t[0], t[k - 1] - t[0]);
      *error = path + buffer;
      return false;
    }
  }
  return true;
}

bool ViconFromArrays(const std::string& path, const ArrayDict& arrays, GroundTruth* truth,
                     std::string* error) {
  const NdArray* rots = FindKey(path, arrays, "rots", error);
  if (rots == nullptr) return false;
  if (rots->Rank() != 3 || rots->shape[0] != 3 || rots->shape[1] != 3 || rots->shape[2] < 1) {
    *error =
        path + ": key 'rots': expected a 3-D array (3, 3, N), got shape " + rots->ShapeString();
    return false;
  }
  const NdArray* ts = FindKey(path, arrays, "ts", error);
  if (ts == nullptr) return false;
  const int64_t n = rots->shape[2];
  GroundTruth result;
  result.source = path;
  if (!ReadVector(path, *ts, "ts", n, " (one per matrix of 'rots')", &result.timestamp_s, error) ||
      !CheckTruthTimestamps(path, result.timestamp_s, error)) {
    return false;
  }
  for (int64_t k = 0; k < n; ++k) {
    Eigen::Matrix3d R;
    for (int64_t i = 0; i < 3; ++i) {
      for (int64_t j = 0; j < 3; ++j) R(i, j) = rots->At({i, j, k});
    }
    bool valid = R.allFinite() && std::abs(R.determinant() - 1.0) < 0.1 &&
                 (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 0.1;
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    if (valid) {
      // Nearest rotation (the recorded matrices are orthonormal only to a few decimals).
      q = Eigen::Quaterniond(NearestRotation(R)).normalized();
      valid = q.coeffs().allFinite();
      if (!valid) q = Eigen::Quaterniond::Identity();
    }
    result.q_world_body.push_back(q);
    result.valid.push_back(valid ? 1 : 0);
  }
  result.scored = result.valid;
  *truth = std::move(result);
  return true;
}

bool BroadTruthFromArrays(const std::string& path, const ArrayDict& arrays, GroundTruth* truth,
                          std::string* error) {
  const NdArray* quat = FindKey(path, arrays, "opt_quat", error);
  if (quat == nullptr || !CheckColumns(path, *quat, "opt_quat", 4, -1, error)) return false;
  const int64_t n = quat->shape[0];
  double rate_hz = 0.0;
  if (!ReadSamplingRate(path, arrays, &rate_hz, error)) return false;
  std::vector<double> movement;
  const bool has_movement = arrays.count("movement") > 0;
  if (has_movement && !ReadVector(path, arrays.at("movement"), "movement", n,
                                  " (one per row of 'opt_quat')", &movement, error)) {
    return false;
  }
  for (size_t k = 0; k < movement.size(); ++k) {
    if (!std::isfinite(movement[k])) {
      *error = path + ": key 'movement': element " + std::to_string(k) +
               " is not finite (the mask is 0 or 1 per sample)";
      return false;
    }
  }
  GroundTruth result;
  result.source = path;
  for (int64_t k = 0; k < n; ++k) {
    const Eigen::Quaterniond q(quat->At2(k, 0), quat->At2(k, 1), quat->At2(k, 2),
                               quat->At2(k, 3));  // w, x, y, z in the file
    const bool valid = q.coeffs().allFinite() && q.norm() > 0.5;
    result.timestamp_s.push_back(static_cast<double>(k) / rate_hz);
    result.q_world_body.push_back(valid ? q.normalized() : Eigen::Quaterniond::Identity());
    result.valid.push_back(valid ? 1 : 0);
    const bool moving = !has_movement || movement[static_cast<size_t>(k)] != 0.0;
    result.scored.push_back(valid && moving ? 1 : 0);
  }
  *truth = std::move(result);
  return true;
}

bool IsPrintableLine(const std::string& line) {
  for (unsigned char c : line) {
    if (!(std::isprint(c) || c == '\t' || c == '\r')) return false;
  }
  return true;
}

// A protocol 0 pickle that opens with GLOBAL: "c<module>\n<name>\n" (a bare array starts with
// "cnumpy..."; anything else, e.g. "cos\nsystem\n", goes to the unpickler, which names the global
// it refuses).
bool StartsWithProtocol0Global(const std::string& head) {
  if (head.empty() || head[0] != 'c') return false;
  size_t pos = 1;
  for (int line = 0; line < 2; ++line) {
    const size_t begin = pos;
    while (pos < head.size() && (std::isalnum(static_cast<unsigned char>(head[pos])) ||
                                 head[pos] == '_' || head[pos] == '.')) {
      ++pos;
    }
    if (pos == begin || pos >= head.size() || head[pos] != '\n') return false;
    ++pos;
  }
  return true;
}

}  // namespace

const char* FileFormatName(FileFormat format) {
  switch (format) {
    case FileFormat::kPickle:
      return "pickle";
    case FileFormat::kMatlab:
      return "MATLAB";
    case FileFormat::kCsv:
      return "CSV";
    case FileFormat::kUnknown:
      return "unknown";
  }
  return "unknown";
}

FileFormat DetectFileFormat(const std::string& path, std::string* error) {
  errno = 0;
  FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) {
    *error = path + ": cannot open: " + std::strerror(errno);
    return FileFormat::kUnknown;
  }
  std::string head(4096, '\0');
  head.resize(std::fread(&head[0], 1, head.size(), file));
  const bool read_failed = std::ferror(file) != 0;
  std::fclose(file);
  if (read_failed) {
    *error = path + ": read failed";
    return FileFormat::kUnknown;
  }
  if (head.empty()) {
    *error = path + ": empty file";
    return FileFormat::kUnknown;
  }
  auto starts_with = [&](const char* prefix) {
    return head.compare(0, std::strlen(prefix), prefix) == 0;
  };
  // Protocol 0 and 1 openings: a dict (MARK DICT, with or without its memo PUT), EMPTY_DICT, a
  // global.
  if (static_cast<unsigned char>(head[0]) == 0x80 || starts_with("(d") || starts_with("}") ||
      starts_with("(c") ||
      starts_with("cnumpy") || StartsWithProtocol0Global(head)) {
    return FileFormat::kPickle;
  }
  // v5 (and v7.3, which ReadMatFile rejects with its own message) MAT-file text header. A file
  // shorter than the 128-byte header still goes to ReadMatFile, which names the problem.
  if (starts_with("MATLAB ") && head.substr(0, 116).find("MAT-file") != std::string::npos) {
    return FileFormat::kMatlab;
  }
  // CSV: the first line that is not blank or a '#' comment is printable and has a comma.
  size_t start = head.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  while (start < head.size()) {
    size_t newline = head.find('\n', start);
    const bool complete = newline != std::string::npos;
    if (!complete) newline = head.size();
    const std::string line = head.substr(start, newline - start);
    start = newline + 1;
    if (!IsPrintableLine(line)) break;
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    if (line.find(',') != std::string::npos) return FileFormat::kCsv;
    break;
  }
  *error = path + ": unrecognised format (not a pickle, MATLAB v5 or CSV file)";
  return FileFormat::kUnknown;
}

bool LoadRawImu(const std::string& path, RawImuRecording* raw, std::string* error) {
  ArrayDict arrays;
  if (!ReadArrays(path, &arrays, error)) return false;
  return RawFromArrays(path, arrays, raw, nullptr, error);
}

bool LoadImu(const std::string& path, const std::string& sensor_name,
             const StaticDetectorOptions& static_options, ImuRecording* imu,
             CalibrationReport* report, std::string* error) {
  if (!IsSensorChoice(sensor_name)) {
    *error = "unknown sensor '" + sensor_name + "' (expected " + kSensorChoices + ")";
    return false;
  }
  if (!static_options.IsValid(error)) return false;
  const FileFormat format = DetectFileFormat(path, error);
  if (format == FileFormat::kUnknown) return false;
  auto require_si = [&](const char* what) {
    if (sensor_name != "ece276a") return true;
    *error = path + ": sensor 'ece276a' needs raw counts ('vals'), but the file holds " + what +
             " in SI units; use --sensor=si or auto";
    return false;
  };
  // An SI recording read as the preset asked for (`automatic` for "auto"): its name in the
  // report and its latency (SensorDescription::latency_s) taken off the timestamps.
  auto apply_si_preset = [&](const char* automatic) {
    SensorDescription sensor;
    const std::string preset = sensor_name == "auto" ? automatic : sensor_name;
    if (!SensorPreset(preset, &sensor)) {
      *error = "unknown sensor '" + preset + "'";
      return false;
    }
    report->sensor = sensor.name;
    for (double& t : imu->timestamp_s) t -= sensor.latency_s;
    return true;
  };
  if (format == FileFormat::kCsv) {
    if (!require_si("a CSV IMU recording")) return false;
    ImuRecording si;
    return ReadImuCsv(path, &si, error) &&
           CalibrateSiImu(si, static_options, "column 't'", imu, report, error) &&
           apply_si_preset("si");
  }
  ArrayDict arrays;
  if (!ReadArrays(path, &arrays, error)) return false;
  if (arrays.count("vals") > 0) {
    RawImuRecording raw;
    const NdArray* vals = nullptr;
    if (!RawFromArrays(path, arrays, &raw, &vals, error)) return false;
    const std::string preset =
        sensor_name != "auto" ? sensor_name : (LooksLikeRawCounts(*vals) ? "ece276a" : "si");
    SensorDescription sensor;
    if (!SensorPreset(preset, &sensor)) {
      *error = "unknown sensor '" + preset + "'";
      return false;
    }
    if (!CalibrateRawImu(raw, sensor, static_options, imu, report, error)) return false;
    for (double& t : imu->timestamp_s) t -= sensor.latency_s;  // SensorDescription::latency_s
    return true;
  }
  if (arrays.count("imu_gyr") > 0 || arrays.count("imu_acc") > 0) {
    if (!require_si("a BROAD trial")) return false;
    ImuRecording si;
    if (!BroadImuFromArrays(path, arrays, &si, error) ||
        !CalibrateSiImu(si, static_options, "key 'sampling_rate'", imu, report, error)) {
      return false;
    }
    // A BROAD trial's IMU: "auto" takes its latency (see SensorDescription::latency_s).
    return apply_si_preset("broad");
  }
  *error = path +
           ": no IMU data: expected key 'vals' (raw counts) or keys 'imu_gyr' and "
           "'imu_acc' (BROAD trial); keys: " +
           KeyList(arrays);
  return false;
}

bool LoadGroundTruth(const std::string& path, GroundTruth* truth, std::string* error) {
  const FileFormat format = DetectFileFormat(path, error);
  if (format == FileFormat::kUnknown) return false;
  if (format == FileFormat::kCsv) {
    Trajectory trajectory;
    if (!ReadTrajectoryCsv(path, &trajectory, error)) return false;
    *truth = GroundTruthFromTrajectory(trajectory, path);
    return true;
  }
  ArrayDict arrays;
  if (!ReadArrays(path, &arrays, error)) return false;
  if (arrays.count("rots") > 0) return ViconFromArrays(path, arrays, truth, error);
  if (arrays.count("opt_quat") > 0) return BroadTruthFromArrays(path, arrays, truth, error);
  *error = path +
           ": no ground truth: expected key 'rots' (VICON) or 'opt_quat' (BROAD trial); "
           "keys: " +
           KeyList(arrays);
  return false;
}

bool LoadTrajectory(const std::string& path, Trajectory* trajectory, std::string* error) {
  const FileFormat format = DetectFileFormat(path, error);
  if (format == FileFormat::kUnknown) return false;
  if (format == FileFormat::kCsv) return ReadTrajectoryCsv(path, trajectory, error);
  GroundTruth truth;
  if (!LoadGroundTruth(path, &truth, error)) return false;
  return TrajectoryFromGroundTruth(truth, trajectory, error);
}

bool LoadCameraPickle(const std::string& path, CameraRecording* camera, std::string* error) {
  ArrayDict arrays;
  if (!ReadArrays(path, &arrays, error)) return false;
  const NdArray* cam = FindKey(path, arrays, "cam", error);
  if (cam == nullptr) return false;
  if (cam->dtype != DType::kUint8 || cam->Rank() != 4 || cam->shape[2] != 3 || cam->shape[0] < 1 ||
      cam->shape[1] < 1 || cam->shape[3] < 1) {
    *error = path + ": key 'cam': expected a u1 array (rows, cols, 3, K), got " +
             DTypeName(cam->dtype) + " shape " + cam->ShapeString();
    return false;
  }
  const NdArray* ts = FindKey(path, arrays, "ts", error);
  if (ts == nullptr) return false;
  CameraRecording result;
  result.source = path;
  if (!ReadVector(path, *ts, "ts", cam->shape[3], " (one per frame of 'cam')", &result.timestamp_s,
                  error)) {
    return false;
  }
  for (size_t k = 0; k < result.timestamp_s.size(); ++k) {
    if (!std::isfinite(result.timestamp_s[k])) {
      *error = path + ": key 'ts': timestamp of frame " + std::to_string(k) + " is not finite";
      return false;
    }
  }
  result.frames = std::move(arrays.at("cam"));
  *camera = std::move(result);
  return true;
}

}  // namespace orientrack
