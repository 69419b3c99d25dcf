// CSV files: IMU in, trajectories in and out. A header line is required; '#' lines are comments.
#ifndef ORIENTRACK_IO_CSV_H_
#define ORIENTRACK_IO_CSV_H_

#include <memory>
#include <string>

#include <Eigen/Core>

#include "core/recordings.h"

namespace orientrack {

// IMU CSV with header `t,gx,gy,gz,ax,ay,az`: seconds, rad/s, m/s^2 (accel_g = accel / 9.80665).
// Rejects text in numeric fields, NaN, inf, wrong column counts. Messages give file:line (and
// :column, 1-based characters, for a bad field), e.g.
//   "imu.csv:7: expected 7 columns (t,gx,gy,gz,ax,ay,az), got 5"
//   "imu.csv:9:14: column 'gy': expected a finite number, got 'nan' (NaN and infinity are ...)"
// Blank lines and lines starting with '#' are skipped; CRLF line ends and a UTF-8 BOM are accepted;
// fields may carry spaces around them. An empty file or a header with no rows is an error
// ("no samples"). Timestamps are not checked here (calibration applies the timestamp policy).
[[nodiscard]] bool ReadImuCsv(const std::string& path, ImuRecording* imu, std::string* error);
[[nodiscard]] bool ParseImuCsv(const std::string& text, const std::string& name, ImuRecording* imu,
                               std::string* error);

// The IMU CSV (ReadImuCsv's layout, rules and messages) one line at a time, for a stream read
// as it arrives (solve_trajectory --online --imu=-). The ASL layout is not taken here.
class TableLineReader;
class ImuCsvLineReader {
 public:
  explicit ImuCsvLineReader(const std::string& name);
  ~ImuCsvLineReader();
  ImuCsvLineReader(const ImuCsvLineReader&) = delete;
  ImuCsvLineReader& operator=(const ImuCsvLineReader&) = delete;
  // The next line, without its '\n' ('\r' before it and a BOM on line 1 are dropped).
  // *sample: whether it held a sample (the header, blank and comment lines do not), then in
  // *t_s [s], *gyro_rad_s, *accel_g [g]. False with *error ("name:line: ...") on a bad line.
  [[nodiscard]] bool Read(std::string line, bool* sample, double* t_s,
                          Eigen::Vector3d* gyro_rad_s, Eigen::Vector3d* accel_g,
                          std::string* error);
  // End of input: false with *error for no header or no sample, as ReadImuCsv.
  [[nodiscard]] bool Finish(std::string* error) const;
  size_t line_number() const { return line_number_; }

 private:
  std::unique_ptr<TableLineReader> table_;
  std::string name_;
  size_t line_number_ = 0;
  bool content_seen_ = false;  // a line that is not blank so far
};

// Trajectory CSV with header `t,qw,qx,qy,qz` (world <- body, Hamilton, w first), or
// `t,qw,qx,qy,qz,tilt_sigma_deg,heading_sigma_deg` (solve_trajectory --uncertainty: the sigmas
// land in Trajectory::tilt_sigma_rad / heading_sigma_rad; negative ones are an error). Quaternions
// are normalised on read; a zero or non-finite quaternion or non-increasing time is an error.
// Writers append the two sigma columns to any layout when the trajectory has them.
[[nodiscard]] bool ReadTrajectoryCsv(const std::string& path, Trajectory* trajectory,
                                     std::string* error);
[[nodiscard]] bool ParseTrajectoryCsv(const std::string& text, const std::string& name,
                                      Trajectory* trajectory, std::string* error);
// Written atomically (temporary file + rename), %.9f time, %.9f components.
[[nodiscard]] bool WriteTrajectoryCsv(const std::string& path, const Trajectory& trajectory,
                                      std::string* error);

// Layouts of a written trajectory (each orientation is q_world_body, world <- body):
//   kQuaternion      t,qw,qx,qy,qz                   (what every reader here takes)
//   kEulerZyxDeg     t,roll_deg,pitch_deg,yaw_deg    (R = Rz(yaw) Ry(pitch) Rx(roll), RollPitchYaw)
//   kRotationMatrix  t,r00,r01,r02,r10,...,r22       (R_world_body, row-major)
enum class TrajectoryCsvFormat { kQuaternion, kEulerZyxDeg, kRotationMatrix };
// "quaternion", "euler_zyx_deg", "rotation_matrix".
const char* TrajectoryCsvFormatName(TrajectoryCsvFormat format);
// The name's format; false for anything else.
[[nodiscard]] bool ParseTrajectoryCsvFormat(const std::string& name, TrajectoryCsvFormat* format);
// The CSV text of `trajectory` in `format` (%.9f, locale-independent), header line first.
[[nodiscard]] std::string TrajectoryCsvText(const Trajectory& trajectory,
                                            TrajectoryCsvFormat format);
// TrajectoryCsvText written atomically. Only kQuaternion can be read back (ReadTrajectoryCsv
// names the format of the other headers in its error).
[[nodiscard]] bool WriteTrajectoryCsv(const std::string& path, const Trajectory& trajectory,
                                      TrajectoryCsvFormat format, std::string* error);

// IMU CSV in the layout ReadImuCsv takes (accel written back in m/s^2), atomically. For tests and
// for converting recordings.
[[nodiscard]] bool WriteImuCsv(const std::string& path, const ImuRecording& imu,
                               std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_IO_CSV_H_
