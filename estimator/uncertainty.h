// The solve's own uncertainty: marginal covariances of the node orientations (and of the gyro
// error parameters) at the solution, from ceres::Covariance over the whole problem (motion,
// accelerometer, bias and sensor-error terms with their weights), turned into a tilt and a
// heading standard deviation per IMU sample.
//
// Node covariances are in the node's tangent space (RightQuaternionManifold: a body-frame
// rotation vector), rotated into the world frame (z up): heading is the world z component, tilt
// the horizontal two. The heading gauge fixes the first node's heading, so heading sigmas are
// relative to the first sample's heading.
#ifndef ORIENTRACK_ESTIMATOR_UNCERTAINTY_H_
#define ORIENTRACK_ESTIMATOR_UNCERTAINTY_H_

#include <ceres/problem.h>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/recordings.h"
#include "estimator/preintegration.h"
#include "estimator/trajectory_problem.h"

namespace orientrack {
namespace detail {

struct NodeUncertainty {
  std::vector<Eigen::Matrix3d> covariance_world;  // per node [rad^2], world frame
  // Of the gyro error parameters theta (GyroErrorBasis); zero where held, or for a constant block.
  Eigen::Matrix<double, 9, 9> gyro_error_covariance = Eigen::Matrix<double, 9, 9>::Zero();
};

// At the solution `problem` holds. held_theta_sigma (9 or empty): when theta is held (a constant
// block), it enters the covariance as uncertain with these prior sigmas (entries with 0 stay
// exact), its Jacobian evaluated at the held value. False with *error when the problem is rank
// deficient.
[[nodiscard]] bool ComputeNodeUncertainty(TrajectoryProblem* problem, NodeUncertainty* out,
                                          std::string* error,
                                          const std::vector<double>& held_theta_sigma = {});

// Only the gyro error parameters' covariance (zero where held), by the Schur complement of the
// rest: one sparse factorisation, about a solver iteration's cost.
[[nodiscard]] bool ComputeGyroErrorCovariance(TrajectoryProblem* problem,
                                              Eigen::Matrix<double, 9, 9>* covariance,
                                              std::string* error);

// Per IMU sample: sqrt of the world-frame horizontal variance (tilt, the RMS of the tilt angle)
// and of the vertical one (heading) [rad], the nodes' covariances interpolated linearly in time.
// The marginal covariance of `blocks` (tangent coordinates, stacked in the order given) at the
// problem's current values: their part of (J^T J)^-1 over all free parameter blocks, the loss
// functions' weights included. False (with a message) when the problem is rank deficient.
[[nodiscard]] bool ComputeBlockCovariance(ceres::Problem* problem,
                                          const std::vector<const double*>& blocks,
                                          Eigen::MatrixXd* covariance, std::string* error);

void SampleSigmas(const ImuRecording& imu, const std::vector<NodeSegment>& nodes,
                  const NodeUncertainty& uncertainty, std::vector<double>* tilt_sigma_rad,
                  std::vector<double>* heading_sigma_rad);

}  // namespace detail
}  // namespace orientrack

#endif  // ORIENTRACK_ESTIMATOR_UNCERTAINTY_H_
