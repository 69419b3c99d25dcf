// libFuzzer target: the CSV readers must reject any input with an error, never crash, and what
// they accept must satisfy their documented guarantees.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "io/csv.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string error;

  orientrack::ImuRecording imu;
  if (orientrack::ParseImuCsv(text, "fuzz.csv", &imu, &error)) {
    if (imu.size() == 0 || imu.gyro_rad_s.size() != imu.size() ||
        imu.accel_g.size() != imu.size()) {
      std::abort();
    }
    for (size_t k = 0; k < imu.size(); ++k) {
      if (!std::isfinite(imu.timestamp_s[k]) || !imu.gyro_rad_s[k].allFinite() ||
          !imu.accel_g[k].allFinite()) {
        std::abort();
      }
    }
  } else if (error.empty()) {
    std::abort();
  }

  // The stream reader (a line at a time) accepts only what the whole-text reader accepts, with
  // the same samples.
  {
    orientrack::ImuCsvLineReader reader("fuzz.csv");
    orientrack::ImuRecording streamed;
    bool ok = true;
    size_t start = 0;
    while (ok && start < text.size()) {
      size_t end = text.find('\n', start);
      if (end == std::string::npos) end = text.size();
      bool sample = false;
      double t = 0.0;
      Eigen::Vector3d gyro, accel;
      std::string line_error;
      ok = reader.Read(text.substr(start, end - start), &sample, &t, &gyro, &accel, &line_error);
      if (!ok && line_error.empty()) std::abort();
      if (ok && sample) {
        streamed.timestamp_s.push_back(t);
        streamed.gyro_rad_s.push_back(gyro);
        streamed.accel_g.push_back(accel);
      }
      start = end + 1;
    }
    std::string finish_error;
    if (ok && reader.Finish(&finish_error)) {
      orientrack::ImuRecording whole;
      std::string whole_error;
      if (!orientrack::ParseImuCsv(text, "fuzz.csv", &whole, &whole_error) ||
          whole.size() != streamed.size()) {
        std::abort();
      }
      for (size_t k = 0; k < whole.size(); ++k) {
        if (whole.timestamp_s[k] != streamed.timestamp_s[k] ||
            whole.gyro_rad_s[k] != streamed.gyro_rad_s[k] ||
            whole.accel_g[k] != streamed.accel_g[k]) {
          std::abort();
        }
      }
    }
  }

  orientrack::Trajectory trajectory;
  error.clear();
  if (orientrack::ParseTrajectoryCsv(text, "fuzz.csv", &trajectory, &error)) {
    if (trajectory.size() == 0 || trajectory.q_world_body.size() != trajectory.size()) std::abort();
    for (size_t k = 0; k < trajectory.size(); ++k) {
      if (std::abs(trajectory.q_world_body[k].norm() - 1.0) > 1e-9) std::abort();
      if (k > 0 && !(trajectory.timestamp_s[k] > trajectory.timestamp_s[k - 1])) std::abort();
    }
  } else if (error.empty()) {
    std::abort();
  }
  return 0;
}
