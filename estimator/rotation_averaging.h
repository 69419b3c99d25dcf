// Rotation averaging: orientations that agree with measured relative rotations (verified frame
// pairs, the gyro's turn between frames) and stay near their priors. The vision-aided solve uses
// it to start from the frames' own geometry instead of the IMU-only guess, which is several
// degrees off, and tens of degrees inside a gyro dropout.
//
//   minimise  sum_j |Log(q_prior_j^-1 q_j)|^2 / prior_sigma^2
//           + sum_m rho_m(|Log(q_a_b^-1 q_a^-1 q_b)|^2 / sigma_m^2)
// over unit quaternions q_j (world <- frame); rho_m = Cauchy with scale robust_sigmas where the
// measurement is marked robust (RANSAC pairs can still be wrong), else the square. Measurements
// marked through_rig are between q_a q_rig and q_b q_rig (frame pairs of a camera on a rig whose
// bodies are the q_j); q_rig, with its own prior, is then estimated with them (rotation-only
// hand-eye calibration), so that the rig does not turn the bodies.
#ifndef ORIENTRACK_ESTIMATOR_ROTATION_AVERAGING_H_
#define ORIENTRACK_ESTIMATOR_ROTATION_AVERAGING_H_

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/recordings.h"

namespace orientrack {

struct RelativeRotation {
  int a = 0;  // indices into the orientations, a != b
  int b = 0;
  Eigen::Quaterniond q_a_b = Eigen::Quaterniond::Identity();  // q_b = q_a * q_a_b
  double sigma_rad = 1e-3;                                    // per axis, > 0
  bool robust = true;
  bool through_rig = false;  // between q_a * q_rig and q_b * q_rig
};

struct RotationAveragingOptions {
  // Sigma of each orientation's prior per axis [rad], > 0. Default 0.2 rad (11 deg): the priors
  // only fix the gauge and what no measurement reaches.
  double prior_sigma_rad = 0.2;
  // Cauchy scale of the robust measurements [sigmas], > 0. Default 3.
  double robust_sigmas = 3.0;
  // Sigma of q_rig's prior per axis [rad], > 0. Default 0.1 rad.
  double rig_prior_sigma_rad = 0.1;
  int max_num_iterations = 30;  // > 0
  int num_threads = 1;          // > 0
  [[nodiscard]] bool IsValid(std::string* error) const;
};

// *q_world_frame (resized) gets the averaged orientations; *q_rig (needed when a measurement is
// through_rig, else may be null) holds the rig's prior on entry and its estimate on return.
// Errors (false, *error): invalid options, an index out of range or a == b, a non-finite or
// non-positive sigma, a non-finite prior, a through_rig measurement without q_rig, a failed solve.
[[nodiscard]] bool AverageRotations(const QuaternionVector& q_world_frame_prior,
                                    const std::vector<RelativeRotation>& relative,
                                    const RotationAveragingOptions& options,
                                    QuaternionVector* q_world_frame, std::string* error,
                                    Eigen::Quaterniond* q_rig = nullptr);

}  // namespace orientrack

#endif  // ORIENTRACK_ESTIMATOR_ROTATION_AVERAGING_H_
