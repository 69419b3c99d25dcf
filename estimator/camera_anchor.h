// The body orientation at any instant from the solved nodes: node k's orientation, the gyro
// integrated from it to the instant, and the mismatch at node k+1 spread linearly in time (what
// InterpolateSamples does at the samples). The camera residuals and the camera trajectory use it.
#ifndef ORIENTRACK_ESTIMATOR_CAMERA_ANCHOR_H_
#define ORIENTRACK_ESTIMATOR_CAMERA_ANCHOR_H_

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/recordings.h"
#include "estimator/preintegration.h"
#include "residuals/camera_bearing_residual.h"

namespace orientrack {

// Fills *anchor for the instant t_s (on the IMU clock) with the node segment k that holds it
// (t_node_k <= t_s < t_node_k+1), the gyro corrected by the knot bias and (I - M); anchor->dt0_s
// is left to the caller. False when t_s is outside [first node, last node).
[[nodiscard]] bool AnchorAt(const ImuRecording& imu, const std::vector<NodeSegment>& nodes,
                            const std::vector<Eigen::Vector3d>& bias_rad_s,
                            const Eigen::Matrix3d& gyro_error_matrix, double t_s,
                            size_t* node_index, CameraFrameAnchor* anchor);

// q_world_body at the anchor's instant (shift 0) for node orientations q_k, q_k+1.
Eigen::Quaterniond BodyOrientationAt(const CameraFrameAnchor& anchor, const Eigen::Quaterniond& q_k,
                                     const Eigen::Quaterniond& q_k1);

}  // namespace orientrack

#endif  // ORIENTRACK_ESTIMATOR_CAMERA_ANCHOR_H_
