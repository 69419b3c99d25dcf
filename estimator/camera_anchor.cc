#include "estimator/camera_anchor.h"

#include <algorithm>

#include "core/quaternion.h"

namespace orientrack {
namespace {

// The rate over the sample interval [t_i, t_i+1] (Preintegrate's convention), bias and gyro
// error removed.
Eigen::Vector3d CorrectedRate(const ImuRecording& imu, size_t i, const Eigen::Vector3d& bias,
                              const Eigen::Matrix3d& gyro_error_matrix) {
  const Eigen::Vector3d rate = imu.gyro_rad_s[i + 1] - bias;
  return rate - gyro_error_matrix * rate;
}

}  // namespace

bool AnchorAt(const ImuRecording& imu, const std::vector<NodeSegment>& nodes,
              const std::vector<Eigen::Vector3d>& bias_rad_s,
              const Eigen::Matrix3d& gyro_error_matrix, double t_s, size_t* node_index,
              CameraFrameAnchor* anchor) {
  if (nodes.size() < 2 || bias_rad_s.empty()) return false;
  const auto& t = imu.timestamp_s;
  if (!(t_s >= t[nodes.front().begin]) || !(t_s < t[nodes.back().begin])) return false;
  // The last segment whose node time is <= t_s.
  const auto after = std::upper_bound(
      nodes.begin(), nodes.end() - 1, t_s,
      [&t](double value, const NodeSegment& node) { return value < t[node.begin]; });
  const size_t k = static_cast<size_t>(after - nodes.begin()) - 1;
  const NodeSegment& node = nodes[k];
  const Eigen::Vector3d& bias = bias_rad_s[std::min<size_t>(node.bias_knot, bias_rad_s.size() - 1)];
  Eigen::Quaterniond partial = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond segment = Eigen::Quaterniond::Identity();
  Eigen::Vector3d rate_at = CorrectedRate(imu, node.begin, bias, gyro_error_matrix);
  for (size_t i = node.begin; i < node.end; ++i) {
    const Eigen::Vector3d rate = CorrectedRate(imu, i, bias, gyro_error_matrix);
    const double dt_s = t[i + 1] - t[i];
    segment = (segment * Exp<double>(rate * dt_s)).normalized();
    if (t[i + 1] <= t_s) {
      partial = segment;
    } else if (t[i] <= t_s) {
      partial = (partial * Exp<double>(rate * (t_s - t[i]))).normalized();
      rate_at = rate;
    }
  }
  const double duration_s = t[node.end] - t[node.begin];
  anchor->delta_q_partial = partial;
  anchor->delta_q_segment = segment;
  anchor->rate_body_rad_s = rate_at;
  anchor->duration_s = std::max(duration_s, 1e-9);
  anchor->fraction = std::clamp((t_s - t[node.begin]) / anchor->duration_s, 0.0, 1.0);
  *node_index = k;
  return true;
}

Eigen::Quaterniond BodyOrientationAt(const CameraFrameAnchor& anchor, const Eigen::Quaterniond& q_k,
                                     const Eigen::Quaterniond& q_k1) {
  const Eigen::Vector3d mismatch =
      Log<double>(anchor.delta_q_segment.conjugate() * q_k.conjugate() * q_k1);
  return (q_k * anchor.delta_q_partial * Exp<double>(anchor.fraction * mismatch)).normalized();
}

}  // namespace orientrack
