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
