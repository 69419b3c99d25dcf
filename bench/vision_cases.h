// What the vision benches share: camera frames rendered along a VICON recording (cached between
// runs when asked), the spans of VICON that can be trusted as what a camera saw, the true camera
// trajectory of a rig, and RMS orientation errors after the best constant world rotation.
#ifndef ORIENTRACK_BENCH_VISION_CASES_H_
#define ORIENTRACK_BENCH_VISION_CASES_H_

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "camera/simulator.h"
#include "core/recordings.h"

namespace orientrack::bench {

bool Exists(const std::string& path);

// RMS angle of estimate against truth, raw and after the best constant world rotation A
// (R_est ~ A R_true): A is the chordal mean of the world-frame errors R_est R_true^T, the
// rotation nearest (Frobenius) to their sum.
struct AlignedError {
  double raw_rms_deg = NAN;
  double aligned_rms_deg = NAN;
  Eigen::Quaterniond q_alignment = Eigen::Quaterniond::Identity();  // A
  size_t samples = 0;
};
AlignedError ScoreAligned(const QuaternionVector& estimate, const QuaternionVector& truth);
// Estimate slerped at each truth sample inside its span.
AlignedError ScoreTrajectory(const Trajectory& estimate, const Trajectory& truth);

// The motion the simulated camera and IMU are given: the VICON file's valid samples
// (LoadTrajectory), its late stamps repaired when asked (RepairLateTimestamps): the course's
// VICON logs 1-6 stamp 5-42 % of their samples more than 2 ms late (up to 27 ms), which,
// rendered as they are, puts a frame up to 2.8 deg from the motion the IMU measured.
// *late_stamps: how many stamps moved.
bool LoadViconMotion(const std::string& path, bool repair_late_stamps, Trajectory* vicon,
                     size_t* late_stamps, std::string* error);
// Frames rendered from `world` along `vicon`, or read from cache_dir (when not empty) where an
// earlier run with the same photo, recording, stamps and render options left them. *render_s:
// the render's time (0 when read).
bool RenderOrLoad(const cv::Mat& world, const std::string& photo, const std::string& recording,
                  bool late_stamps_repaired, const Trajectory& vicon,
                  const camera::RenderOptions& render, const std::string& cache_dir,
                  CameraRecording* camera, double* render_s, std::string* error);

// A world without corners made from a photograph: blurred (Gaussian, sigma blur_deg of azimuth;
// 0 = none) and its grey levels scaled about their mean by contrast (1 = unchanged). *name: what
// a frame cache knows it by, `photo` with the two figures appended when either applies. False
// with *error naming the flag for a blur outside [0, 90] deg or a contrast outside (0, 1].
bool LowerTexture(const std::string& photo, double blur_deg, double contrast, cv::Mat* world_rgb,
                  std::string* name, std::string* error);

// The spans of the VICON trajectory (valid samples only) that can be trusted as what a camera
// saw: split where samples are missing (an interval over 30 ms: invalid samples were skipped) or
// where one sample turns more than 8 deg (800 deg/s, twice the course gyro's range: a marker
// flip), and without the pieces shorter than 1 s (the flipped stretch between two jumps).
// Frames rendered from a slerp across a gap or from a flipped pose show motion that no camera
// and no IMU saw; the benches neither render nor score them.
std::vector<std::pair<double, double>> TrustedTruthSpans(const Trajectory& vicon);

// The frames whose exposure (capture instant t_file - offset, back by the exposure) lies inside
// a trusted span, as a new recording.
CameraRecording TrustedFrames(const CameraRecording& camera,
                              const std::vector<std::pair<double, double>>& spans,
                              const camera::RenderOptions& render);

// The true camera trajectory at the frames' file timestamps: R_world_body(t_file - offset)
// R_body_camera for the rendered rig (frames outside VICON skipped).
Trajectory CameraTruth(const Trajectory& vicon, const std::vector<double>& frame_timestamp_s,
                       const camera::RenderOptions& render);

}  // namespace orientrack::bench

#endif  // ORIENTRACK_BENCH_VISION_CASES_H_
