// The visual-inertial problem, in one place: what the camera adds to the orientation problem
// (feature tracks as unit bearings, no image types here), the rig's unknowns, the camera terms'
// builders and the joint solve. The pipeline around it, in the order it runs:
//   1. vision/feature_tracks.h: corners, IMU-guided matching, rotation RANSAC, tracks; frames
//      without a verified pair aligned from their pixels (vision/photometric_alignment.h);
//   2. vision/frame_consistency.h: frames whose content contradicts the gyro leave;
//   3. estimator/rotation_averaging.h: R_body_camera from the verified pairs (the start);
//   4. estimator/time_offset_search.h: the camera clock's offset from the pairs (the start);
//   5. here: the tracks as bearing residuals in the IMU's Ceres problem, solved with the rig;
// vision/visual_inertial.h (SolveVisualInertial) runs them; camera/ holds the camera models.
//
// Model (residuals/camera_bearing_residual.h): each track is a world direction l (unit,
// ceres::SphereManifold<3>); an observation of it at frame j is a bearing residual against
//   R_world_camera(j) = R_world_body(t_j - dt) * R_body_camera,
// with R_world_body at any instant from the nodes and the preintegrated gyro
// (estimator/camera_anchor.h), dt the camera clock minus the IMU clock, and R_body_camera the
// camera's mounting. Both are estimated in the same solve, each with a prior.
#ifndef ORIENTRACK_ESTIMATOR_VISUAL_INERTIAL_PROBLEM_H_
#define ORIENTRACK_ESTIMATOR_VISUAL_INERTIAL_PROBLEM_H_

#include <array>
#include <cstdint>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ceres/ceres.h>

#include "core/recordings.h"
#include "estimator/camera_anchor.h"
#include "estimator/estimator.h"

namespace orientrack {

struct TrackObservation {
  int frame = 0;  // index into CameraTracks::frame_timestamp_s
  int track = 0;  // 0 .. num_tracks - 1
  Eigen::Vector3d bearing_camera = Eigen::Vector3d::UnitX();  // unit ray, camera frame
};

struct CameraTracks {
  std::vector<double> frame_timestamp_s;  // camera clock, as in the camera file [s]
  std::vector<TrackObservation> observations;
  int num_tracks = 0;
  // Standard deviation of one bearing [rad]: feature noise in pixels times the pixel angle.
  double bearing_sigma_rad = 1e-3;
};

struct CameraRigOptions {
  // Prior mean of R_body_camera as a rotation vector [rad]. Default 0 (camera axes = body axes).
  Eigen::Vector3d camera_rotation_prior_rad = Eigen::Vector3d::Zero();
  // Its sigma per axis [rad], > 0. Default 0.1 rad (5.7 deg).
  double camera_rotation_sigma_rad = 0.1;
  // Mean of the time offset's prior [s], finite, |mean| <= 10 (e.g. a calibration file's time
  // shift). Default 0.
  double time_offset_prior_s = 0.0;
  // Sigma of the time offset's prior [s], > 0. Default 0.1 s.
  double time_offset_sigma_s = 0.1;
  // Where the first solve starts R_body_camera, as a rotation vector [rad] (e.g. the rotation
  // averaging's hand-eye estimate); empty: at the prior's mean. The prior stays where it is.
  std::optional<Eigen::Vector3d> initial_camera_rotation_rad;
  // Where the first solve starts the time offset [s], finite (e.g. SearchTimeOffset's answer);
  // empty: at the prior's mean. The prior stays where it is.
  std::optional<double> initial_time_offset_s;
  // The start: initial_time_offset_s, else the prior's mean.
  double StartTimeOffsetS() const { return initial_time_offset_s.value_or(time_offset_prior_s); }
  // Cauchy loss scale in bearing sigmas: an observation this far off weighs half. Default 3.
  double robust_loss_sigmas = 3.0;
  // Between solves, observations further off than this many sigmas are dropped (outliers the
  // robust loss only down-weights). Default 5.
  double outlier_sigmas = 5.0;
  // Solves with the camera terms at most, each re-anchored at the last solve's time offset,
  // biases and gyro errors, with outliers dropped in between. In [1, 10]. Default 6.
  int relinearisations = 6;
  // ... stopping after the second or a later solve that moved the time offset by less than this
  // from where its anchors were made [s], > 0: each solve's time offset model is linear about its
  // anchors, so the offset converges over solves. Default 5e-4.
  double time_offset_convergence_s = 5e-4;
  // Initial Levenberg-Marquardt trust region of the solves after the first, > 0 (Ceres' scaled
  // units): they start near the solution, where the first solve's radius (1e8, nearly Gauss-
  // Newton) has its steps rejected several times in a row. Default 1e4.
  double refine_initial_trust_region_radius = 1e4;
  // The start handed in (the body trajectory, initial_time_offset_s) is already near the solution
  // (vision::SolveVisualInertial's rotation averaging): the first solve, too, starts with the
  // refine radius, which takes fewer iterations for the same answer. Default false.
  bool start_near_solution = false;
  // Conjugate-gradient iterations per Levenberg-Marquardt step at most, in [1, 10000]: the
  // last steps of a solve, with the trust region wide open, took 140-230 iterations each on
  // the fastest course motions (recordings 5 and 7) for a cost change of 1e-5. By
  // vision_bench over the nine recordings (25 / 50 / 100 / 500): camera error mean 0.0859 /
  // 0.0869 / 0.0867 / 0.0864 deg, no recording moved by more than 0.003 deg except
  // recording 4 at 25 (0.110 -> 0.095), end to end 1.84 / 1.76 / 1.80 / 1.91 s. By accuracy
  // alone leave-one-recording-out takes 25 in eight folds and 500 in recording 4's: 0.0876 deg
  // (worst recording 5, 0.267), no better than 50's 0.0869: within one run's noise, and 50 is
  // the fastest there. Default 50.
  int max_cg_iterations = 50;
  [[nodiscard]] bool IsValid(std::string* error) const;
};

struct CameraSolution {
  Eigen::Quaterniond q_body_camera = Eigen::Quaterniond::Identity();  // R_body_camera
  double time_offset_s = 0.0;  // camera file timestamp minus the capture instant on the IMU clock
  // Their 1-sigma uncertainties from the last solve's marginal covariance (the whole problem:
  // nodes, biases, gyro errors, landmarks, the robust loss's weights): R_body_camera per axis of
  // its right perturbation q_body_camera * Exp(delta), i.e. in camera axes [rad]; the time offset
  // [s]. NaN when the covariance could not be computed (rank deficient).
  Eigen::Vector3d camera_rotation_sigma_rad = Eigen::Vector3d::Constant(NAN);
  double time_offset_sigma_s = NAN;
  // One row per frame used: t = the frame's file timestamp, q = world <- camera.
  Trajectory camera_trajectory;
  std::vector<int> frames_used;                // indices into CameraTracks::frame_timestamp_s
  std::vector<int> frames_outside_imu;         // capture instant outside the IMU recording
  size_t observations_used = 0;
  size_t observations_rejected = 0;            // dropped as outliers
  size_t tracks_used = 0;
  double bearing_rms_rad = 0.0;                // over the observations used
  // Per relinearisation: time offset [s] and the cost at its end (for progress and tests).
  std::vector<double> time_offset_history_s;
};

// The IMU's problem with the camera's feature tracks added: one solve over the trajectory, the
// track directions, R_body_camera and the camera's time offset. `imu_only` is EstimateTrajectory's
// result for the same imu and options (the front end's predictions came from it; the solve starts
// there). Needs a Ceres back-end and the weighted cost. *result is the body trajectory as from
// EstimateTrajectory (iterations and costs summed over the relinearisations), *camera the rig and
// the camera trajectory. False with *error on invalid tracks or options, a solver failure, or
// cancellation ("interrupted").
[[nodiscard]] bool EstimateTrajectoryWithCamera(const ImuRecording& imu, const CameraTracks& tracks,
                                                const CameraRigOptions& rig,
                                                const EstimatorOptions& options,
                                                const EstimatorResult& imu_only,
                                                EstimatorResult* result, CameraSolution* camera,
                                                std::string* error,
                                                const ProgressCallback& on_iteration = {});

namespace detail {

class TrajectoryProblem;

// The camera's unknowns between relinearisations; Ceres blocks point into it.
struct CameraState {
  std::array<double, 4> q_body_camera{0, 0, 0, 1};  // xyzw
  double time_offset_s = 0.0;
  std::vector<std::array<double, 3>> landmarks;      // one unit direction per track
  std::vector<uint8_t> observation_active;           // one per observation: 0 once an outlier
};

// Each frame's anchor (estimator/camera_anchor.h) at a time offset; node -1 where the capture
// instant is outside the node span.
struct FrameAnchors {
  std::vector<long> node;
  std::vector<CameraFrameAnchor> anchor;
};

// The camera terms, built like the IMU's (estimator/trajectory_problem.h): the rig's priors on
// R_body_camera and the time offset;
void AddCameraRigPriors(const CameraRigOptions& rig, CameraState* state,
                        TrajectoryProblem* problem);
// and the bearing residuals of the active observations whose frames anchor in node segments
// [node_begin, node_end) and whose tracks have at least two such observations, under `loss`
// (owned by the caller until one residual takes it: returns whether any did); each track
// direction used joins `ordering`'s group 0 (eliminated first).
bool AddCameraBearingTerms(const CameraTracks& tracks, const FrameAnchors& anchors,
                           size_t node_begin, size_t node_end, ceres::LossFunction* loss,
                           CameraState* state, TrajectoryProblem* problem,
                           ceres::ParameterBlockOrdering* ordering);

}  // namespace detail

}  // namespace orientrack

#endif  // ORIENTRACK_ESTIMATOR_VISUAL_INERTIAL_PROBLEM_H_
