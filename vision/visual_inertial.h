// vision::SolveVisualInertial: the IMU and the camera in one problem.
//   1. the IMU-only solve (EstimateTrajectory);
//   2. each frame's predicted camera orientation from it (at the prior time offset 0 and the prior
//      R_body_camera), which guides the front end (BuildFeatureTracks);
//   3. the camera orientations averaged over the verified pairs (AverageRotations), onto which
//      the IMU-only trajectory is turned to start the joint solve;
//   4. the tracks as bearing residuals in the same Ceres problem (EstimateTrajectoryWithCamera),
//      with R_body_camera and the camera's time offset estimated.
// Where vision cannot help (no time overlap, no texture, no verified frame pair, a solution that
// contradicts its own priors), the IMU-only result stands and the report says why.
#ifndef ORIENTRACK_VISION_VISUAL_INERTIAL_H_
#define ORIENTRACK_VISION_VISUAL_INERTIAL_H_

#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "camera/camera_calibration.h"
#include "camera/camera_model.h"
#include "core/cancellation.h"
#include "core/recordings.h"
#include "estimator/estimator.h"
#include "estimator/visual_inertial_problem.h"
#include "vision/frame_consistency.h"
#include "vision/front_end_options.h"

namespace orientrack::vision {

struct VisualInertialOptions {
  FrontEndOptions front_end;
  CameraRigOptions rig;
  // Standard deviation of a feature's position [px], > 0; times the camera's pixel angle it is
  // the bearing sigma. Default 0.7.
  double feature_sigma_px = 0.7;
  // Tracks join the solve longest first while a frame they are seen in has fewer observations
  // than this (the solve's cost grows with the observations; a frame needs a few dozen). >= 1.
  // Default 80: chosen by leave-one-recording-out among 40, 80, 160 (vision_bench
  // --observations_per_frame=40,80,160; docs/vision.md), 160 being slightly more accurate and
  // slower.
  int observations_per_frame = 80;
  // Fewer verified frame pairs than this: vision is not used. >= 1. Default 3.
  int min_frame_pairs = 3;
  // The solution is refused (IMU-only kept) when R_body_camera or the time offset ends further
  // from its prior than this many prior sigmas, or the bearing RMS exceeds this many feature
  // sigmas. Default 4.
  double max_prior_sigmas = 4.0;
  // The joint solve starts from the frames' own geometry: camera orientations averaged over the
  // verified pairs and the gyro's turn between consecutive frames (AverageRotations), the
  // IMU-only trajectory turned onto them between frames. Off: from the IMU-only trajectory,
  // several degrees off (tens inside a gyro dropout), so that most bearings start in the robust
  // loss's tail. Default true.
  bool initialise_from_pairs = true;
  // Frames whose content contradicts the gyro (repeated, mis-stamped, from another view) are
  // dropped before the time offset and the rig are estimated, and left out of the camera
  // trajectory (vision/frame_consistency.h). Default true.
  bool check_consistency = true;
  FrameConsistencyOptions consistency;
  // The frames' exposure time [s], in [0, 1): the photometric alignments model each frame's
  // motion blur as the camera's turn over it (the IMU-only trajectory at the capture, through
  // the rig's prior; AlignmentPyramid::exposure_path). 0: not modelled. Default 0.
  double exposure_s = 0.0;
  [[nodiscard]] bool IsValid(std::string* error) const;
};

struct VisualInertialReport {
  bool vision_used = false;
  std::string vision_skipped_reason;  // empty when used
  int frames = 0;
  int frames_used = 0;
  std::vector<std::pair<int, std::string>> frames_dropped;  // (frame, reason)
  double features_per_frame = 0.0;  // mean over the frames inside the IMU recording
  int frame_pairs = 0;
  int loop_pairs = 0;
  int photometric_pairs = 0;  // of frame_pairs: aligned from the frames' pixels
  // Photometric pairs aligned again at the pairs' time offset, before the consistency check
  // (FrontEndOptions::photometric_pairs_at_offset).
  int photometric_pairs_at_offset = 0;
  // Of photometric_pairs, the loop pairs aligned after the consistency check
  // (FrontEndOptions::photometric_loop_pairs_per_frame).
  int photometric_loop_pairs = 0;
  // Photometric pairs across short runs of frames the check found inconsistent with the gyro
  // (FrameConsistencyOptions::max_bridged_run_frames), before its second run.
  int bridging_pairs = 0;
  // Photometric pairs across gyro dropouts (FrontEndOptions::segment_bridge_start_step_deg),
  // after the consistency check.
  int dropout_pairs = 0;
  double inlier_ratio = 0.0;
  int tracks = 0;
  size_t observations_used = 0;
  size_t observations_rejected = 0;
  double reprojection_rms_px = 0.0;
  Eigen::Vector3d camera_body_rotation_deg = Eigen::Vector3d::Zero();  // rotation vector
  double camera_time_offset_s = 0.0;
  // 1-sigma of both from the joint solve's marginal covariance (CameraSolution's; camera axes
  // for the rotation); NaN when vision is not used or it could not be computed.
  Eigen::Vector3d camera_body_rotation_sigma_deg = Eigen::Vector3d::Constant(NAN);
  double camera_time_offset_sigma_s = NAN;
  // Where the joint solve started it (SearchTimeOffset on the pairs' turn angles; the prior's
  // mean without initialise_from_pairs) [s].
  double time_offset_search_s = 0.0;
  double imu_only_solve_time_s = 0.0;
  double vision_features_s = 0.0;
  double vision_matching_s = 0.0;
  // CheckFrameConsistency with the offset search it starts from (reused by the start of the
  // joint solve).
  double consistency_check_s = 0.0;
  double solve_time_s = 0.0;  // the joint solve, rotation averaging included
};

// The summary keys: vision_used, vision_skipped_reason, camera_body_rotation_deg,
// camera_body_rotation_sigma_deg, camera_time_offset_s, camera_time_offset_sigma_s,
// camera_time_offset_search_s, frames, frames_used, frames_dropped
// ([{frame, reason}, ...]), frames_dropped_by_reason ({reason: count}, "repeats frame N" under
// "repeats frame"), features_per_frame, frame_pairs, loop_pairs, photometric_pairs,
// inlier_ratio, tracks,
// observations_used, observations_rejected, reprojection_rms_px and the stage times.
nlohmann::ordered_json ToJson(const VisualInertialReport& report);

// A vision-aided solve's summary.json (solve_trajectory --cam --summary, the Python package's
// Solution.summary): the IMU solve's keys (ToJson of the SolveSummary), then "cam" (the camera
// file) and "camera_calibration" (the calibration YAML read, "" for none), then ToJson(report)
// with its solve_time_s named vision_solve_time_s.
void AddToSolveSummary(const VisualInertialReport& report, const std::string& camera_source,
                       const std::string& calibration_file, nlohmann::ordered_json* summary);

// A calibration file's extrinsic and time shift become the rig's priors (R_body_camera's mean,
// the time offset's mean), each unless the caller's own was given explicitly.
void ApplyCalibrationPriors(const camera::CameraCalibration& calibration, bool rotation_given,
                            bool time_offset_given, CameraRigOptions* rig);

// camera: frames validated against `model`; its timestamps on the camera clock. On success
// *result is the body trajectory (vision-aided where report->vision_used), *camera the rig and
// camera trajectory (with vision off: the IMU-only trajectory at the frames, prior rig). False
// with *error only for invalid options or input, a solver failure, or cancellation.
[[nodiscard]] bool SolveVisualInertial(const ImuRecording& imu, const CameraRecording& camera,
                                       const camera::CameraModel& model,
                                       const EstimatorOptions& options,
                                       const VisualInertialOptions& vio, EstimatorResult* result,
                                       CameraSolution* camera_solution,
                                       VisualInertialReport* report, std::string* error,
                                       const ProgressCallback& on_iteration = {});

}  // namespace orientrack::vision

#endif  // ORIENTRACK_VISION_VISUAL_INERTIAL_H_
