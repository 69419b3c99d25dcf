// One call per kind of input, whatever the file format: what tools use.
//
// Formats are detected from content (pickle PROTO/`(dp`/`(c` opening, MATLAB v5 "MATLAB 5.0 MAT-file"
// header, CSV header line), not only from the extension.
#ifndef ORIENTRACK_IO_LOAD_H_
#define ORIENTRACK_IO_LOAD_H_

#include <string>

#include "core/calibration.h"
#include "core/recordings.h"

namespace orientrack {

enum class FileFormat { kUnknown, kPickle, kMatlab, kCsv };
const char* FileFormatName(FileFormat format);

// Reads the first bytes of the file. kUnknown (with *error naming the file) when it is none of these
// or cannot be opened.
FileFormat DetectFileFormat(const std::string& path, std::string* error);

// IMU recording from imuRawN.p / imuRawN.mat (raw counts, calibrated with `sensor_name`),
// a BROAD trial .mat (imu_gyr rad/s, imu_acc m/s^2, t = index / sampling_rate) or a CSV
// (t,gx,gy,gz,ax,ay,az in s, rad/s, m/s^2). sensor_name: "auto" picks "ece276a" for raw uint
// counts and "si" otherwise. In every case the static period is detected and the mean gyro over it
// is removed (reported in *report); accelerometer is returned in g.
[[nodiscard]] bool LoadImu(const std::string& path, const std::string& sensor_name,
                           const StaticDetectorOptions& static_options, ImuRecording* imu,
                           CalibrationReport* report, std::string* error);

// Raw counts only (pickle or .mat with `vals` (6, N) and `ts` (1, N)).
[[nodiscard]] bool LoadRawImu(const std::string& path, RawImuRecording* raw, std::string* error);

// Ground truth from viconRotN.p / .mat (`rots` (3, 3, N) R_world_body, `ts` (1, N)) or a BROAD
// trial .mat (`opt_quat` (N, 4) w,x,y,z, `movement` mask, t = index / sampling_rate). Invalid
// samples (NaN, zero or non-rotation matrices, NaN quaternions) are kept with valid = 0.
[[nodiscard]] bool LoadGroundTruth(const std::string& path, GroundTruth* truth, std::string* error);

// A trajectory from a CSV (t,qw,qx,qy,qz) or from any ground-truth file (valid samples only).
[[nodiscard]] bool LoadTrajectory(const std::string& path, Trajectory* trajectory, std::string* error);

// Course camera file camN.p: `cam` uint8 (rows, cols, 3, K), `ts` (1, K) (or (K,)).
[[nodiscard]] bool LoadCameraPickle(const std::string& path, CameraRecording* camera,
                                    std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_IO_LOAD_H_
