// CSV files: IMU in, trajectories in and out. A header line is required; '#' lines are comments.
#ifndef ORIENTRACK_IO_CSV_H_
#define ORIENTRACK_IO_CSV_H_

#include <string>

#include "io/recordings.h"

namespace orientrack {

// IMU CSV with header `t,gx,gy,gz,ax,ay,az`: seconds, rad/s, m/s^2 (accel_g = accel / 9.80665).
// Rejects text in numeric fields, NaN, inf, wrong column counts ("imu.csv: line 7: expected 7
// columns, got 5"). Timestamps are not checked here (calibration applies the timestamp policy).
[[nodiscard]] bool ReadImuCsv(const std::string& path, ImuRecording* imu, std::string* error);
[[nodiscard]] bool ParseImuCsv(const std::string& text, const std::string& name, ImuRecording* imu,
                               std::string* error);

// Trajectory CSV with header `t,qw,qx,qy,qz` (world <- body, Hamilton, w first). Quaternions are
// normalised on read; a zero or non-finite quaternion or non-increasing time is an error.
[[nodiscard]] bool ReadTrajectoryCsv(const std::string& path, Trajectory* trajectory,
                                     std::string* error);
[[nodiscard]] bool ParseTrajectoryCsv(const std::string& text, const std::string& name,
                                      Trajectory* trajectory, std::string* error);
// Written atomically (temporary file + rename), %.9f time, %.9f components.
[[nodiscard]] bool WriteTrajectoryCsv(const std::string& path, const Trajectory& trajectory,
                                      std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_IO_CSV_H_
