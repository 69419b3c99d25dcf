// Recordings as plain types, independent of the file they came from.
#ifndef ORIENTRACK_CORE_RECORDINGS_H_
#define ORIENTRACK_CORE_RECORDINGS_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/StdVector>

#include "core/nd_array.h"

namespace orientrack {

using QuaternionVector = std::vector<Eigen::Quaterniond, Eigen::aligned_allocator<Eigen::Quaterniond>>;
using Vector3Vector = std::vector<Eigen::Vector3d>;

// Raw ADC counts as a logger wrote them, before calibration. counts[k] holds the six channels of
// sample k in the file's row order (for ece276a: [Ax, Ay, Az, Wz, Wx, Wy]).
struct RawImuRecording {
  std::vector<double> timestamp_s;
  std::vector<Eigen::Matrix<double, 6, 1>> counts;
  std::string source;  // file path, for messages
};

// A calibrated IMU recording in the body frame (x forward, y left, z up).
struct ImuRecording {
  std::vector<double> timestamp_s;  // strictly increasing
  Vector3Vector gyro_rad_s;         // angular rate, body frame [rad/s]
  Vector3Vector accel_g;            // specific force, body frame [g]; +1 g on z when level at rest
  std::string source;
  size_t size() const { return timestamp_s.size(); }
};

// Orientation ground truth (VICON or optical motion capture).
struct GroundTruth {
  std::vector<double> timestamp_s;
  QuaternionVector q_world_body;  // unit; meaningless where !valid
  std::vector<uint8_t> valid;     // 0 where the sample is NaN, zero, or not a rotation
  std::vector<uint8_t> scored;    // 1 where the sample counts for error figures (BROAD's movement mask; else = valid)
  std::string source;
  size_t size() const { return timestamp_s.size(); }
  size_t NumValid() const;
};

// An orientation trajectory (the estimators' output).
struct Trajectory {
  std::vector<double> timestamp_s;  // strictly increasing
  QuaternionVector q_world_body;
  // Optional, one per sample or empty: the solve's 1-sigma tilt (RMS tilt angle) and heading
  // (relative to the first sample's) [rad] (SolverControls::compute_uncertainty); written as
  // the CSV columns tilt_sigma_deg,heading_sigma_deg.
  std::vector<double> tilt_sigma_rad;
  std::vector<double> heading_sigma_rad;
  bool HasSigmas() const {
    return !tilt_sigma_rad.empty() && tilt_sigma_rad.size() == timestamp_s.size() &&
           heading_sigma_rad.size() == timestamp_s.size();
  }
  size_t size() const { return timestamp_s.size(); }
  // Slerp at time t; false when t is outside [front, back].
  bool Interpolate(double t_s, Eigen::Quaterniond* q_world_body_at_t) const;
};

// A ground truth as a trajectory: its valid samples; of samples with the same timestamp the first
// (interpolation needs strictly increasing time). False with *error = "SOURCE: no valid samples
// (all N are invalid)" when none is valid. What LoadTrajectory gives for a ground-truth file.
[[nodiscard]] bool TrajectoryFromGroundTruth(const GroundTruth& truth, Trajectory* trajectory,
                                             std::string* error);
// A trajectory as ground truth: every sample valid and scored (what LoadGroundTruth gives for a
// trajectory CSV). `source` names it in messages.
GroundTruth GroundTruthFromTrajectory(const Trajectory& trajectory, const std::string& source);

// Undoes late timestamps: a logger that stamps each sample when it receives it stamps late (by
// up to 27 ms on the course's VICON logs 1-6, 5-42 % of their samples by more than 2 ms), never
// early. With the period T (the median over spans of 20 intervals without a gap, a gap being
// over 3 median intervals), each stamp is moved to at most each of the next 8 stamps (of its
// run) minus their distance in periods: the lower envelope of the stamps, which a dropped sample
// does not move; a stamp less than a hundredth of a period late stays. The motion a simulated
// camera or IMU is given (render_camera_frames, simulate_imu, stitch_panorama:
// --repair_late_stamps) is then the one the orientations describe: on viconRot5 a stamp 17 ms
// late puts a rendered frame 2.8 deg from the motion the IMU measured, and the rate from one
// interval to the next changes by up to 3,300 rad/s (p99 1,330; repaired 12 and 3.1). Returns
// how many stamps moved; 20 samples or fewer: none.
size_t RepairLateTimestamps(Trajectory* trajectory);

// Camera frames as the course stores them: uint8 (rows, cols, 3, K), RGB.
class FrameDecoder;  // core/camera_frames.h

struct CameraRecording {
  // dtype u1, shape (rows, cols, 3, K). With a decoder (a video) it holds the shape only, no
  // bytes: the pixels are decoded from the file when read (ReadFrames, core/camera_frames.h).
  NdArray frames;
  std::shared_ptr<FrameDecoder> decoder;
  std::vector<double> timestamp_s;  // K entries
  std::string source;
  int64_t NumFrames() const { return frames.Rank() == 4 ? frames.shape[3] : 0; }
};

}  // namespace orientrack

#endif  // ORIENTRACK_CORE_RECORDINGS_H_
