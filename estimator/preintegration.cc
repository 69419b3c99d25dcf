#include "estimator/preintegration.h"

#include <algorithm>
#include <cmath>

#include "core/quaternion.h"
#include "core/units.h"

namespace orientrack {
namespace {

double MedianInterval(const ImuRecording& imu) {
  std::vector<double> dt;
  dt.reserve(imu.size());
  for (size_t i = 1; i < imu.size(); ++i) dt.push_back(imu.timestamp_s[i] - imu.timestamp_s[i - 1]);
  if (dt.empty()) return 0.0;
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  return dt[dt.size() / 2];
}

// A gyro sample is the mean rate over the interval that ends at its timestamp (as sampled,
// integrating sensors deliver it, and as VQF integrates): [t_i, t_i+1] turns at gyro[i+1].
// Measured on BROAD: this rule halves the tilt error against the rule gyro[i] (which lags the
// truth by one sample).
const Eigen::Vector3d& IntervalRate(const ImuRecording& imu, size_t i) {
  return imu.gyro_rad_s[i + 1];
}

double AccelWeight(const Eigen::Vector3d& accel_g, double tolerance_g) {
  const double x = (accel_g.norm() - 1.0) / tolerance_g;
  return 1.0 / (1.0 + x * x);
}

}  // namespace

std::vector<NodeSegment> MakeNodeSegments(const ImuRecording& imu, const ModelOptions& options,
                                          const std::vector<SampleRange>& breaks) {
  std::vector<NodeSegment> nodes;
  const size_t n = imu.size();
  if (n == 0) return nodes;
  const double median_dt_s = MedianInterval(imu);
  size_t stride = 1;
  if (options.node_spacing_s > 0 && median_dt_s > 0) {
    stride =
        std::max<size_t>(1, static_cast<size_t>(std::lround(options.node_spacing_s / median_dt_s)));
  }
  size_t begin = 0;
  while (begin < n) {
    size_t end = std::min(n, begin + stride);
    // A gap ends the segment before it, and starts one of its own.
    for (size_t i = begin; i + 1 < end; ++i) {
      if (imu.timestamp_s[i + 1] - imu.timestamp_s[i] > options.max_gap_s) {
        end = i + 1;
        break;
      }
    }
    for (const SampleRange& range : breaks) {
      for (const size_t boundary : {range.begin, range.end}) {
        if (boundary > begin && boundary < end) end = boundary;
      }
    }
    if (end == n && begin + 1 < n) end = n - 1;  // the last sample is a node of its own
    NodeSegment node;
    node.begin = begin;
    node.end = end;
    nodes.push_back(node);
    begin = end;
  }
  const double t0 = imu.timestamp_s.front();
  for (NodeSegment& node : nodes) {
    node.bias_knot =
        options.bias_knot_spacing_s > 0
            ? static_cast<int>((imu.timestamp_s[node.begin] - t0) / options.bias_knot_spacing_s)
            : 0;
  }
  return nodes;
}

double GyroBlindIntervalS(const NodeSegment& node) {
  return node.in_gyro_dropout ? std::max(node.longest_interval_s, node.duration_s)
                              : node.longest_interval_s;
}

const Eigen::Matrix<double, 9, 9>& GyroErrorBasis() {
  static const Eigen::Matrix<double, 9, 9> basis = [] {
    Eigen::Matrix<double, 9, 9> b = Eigen::Matrix<double, 9, 9>::Zero();
    for (int a = 0; a < 3; ++a) b(4 * a, a) = 1.0;  // diagonal entry (a, a) is vec index 4a
    const int pairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
    const double h = std::sqrt(0.5);
    for (int k = 0; k < 3; ++k) {
      const int ab = 3 * pairs[k][0] + pairs[k][1];
      const int ba = 3 * pairs[k][1] + pairs[k][0];
      b(ab, 3 + k) = h;
      b(ba, 3 + k) = h;
      b(ab, 6 + k) = h;
      b(ba, 6 + k) = -h;
    }
    return b;
  }();
  return basis;
}

Eigen::Matrix3d GyroErrorMatrix(const Eigen::Matrix<double, 9, 1>& theta) {
  const Eigen::Matrix<double, 9, 1> m = GyroErrorBasis() * theta;
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(m.data());
}

void Preintegrate(const ImuRecording& imu, const ModelOptions& options,
                  const std::vector<Eigen::Vector3d>& bias_rad_s, std::vector<NodeSegment>* nodes) {
  const size_t n = imu.size();
  const double median_dt_s = MedianInterval(imu);
  for (size_t k = 0; k < nodes->size(); ++k) {
    NodeSegment& node = (*nodes)[k];
    const Eigen::Vector3d& bias =
        bias_rad_s[std::min<size_t>(node.bias_knot, bias_rad_s.size() - 1)];
    Eigen::Quaterniond delta_q = Eigen::Quaterniond::Identity();
    Eigen::Matrix3d j_bias = Eigen::Matrix3d::Zero();
    Eigen::Matrix<double, 3, 9> j_gyro = Eigen::Matrix<double, 3, 9>::Zero();
    Eigen::Vector3d direction_sum = Eigen::Vector3d::Zero();
    Eigen::Vector3d delta_v = Eigen::Vector3d::Zero();
    Eigen::Matrix<double, 3, 6> j_accel = Eigen::Matrix<double, 3, 6>::Zero();
    double weight_sum = 0.0;
    double longest = 0.0;
    const bool has_next = k + 1 < nodes->size();
    for (size_t i = node.begin; i < node.end; ++i) {
      // Accelerometer direction of sample i in the node's frame: R(dR_begin->i) u_i.
      const double dt_s = i + 1 < n ? imu.timestamp_s[i + 1] - imu.timestamp_s[i] : 0.0;
      // Each sample weighs by the time it stands for; across a gap, by a typical interval.
      const double represented_s = dt_s > 0 && dt_s <= options.max_gap_s ? dt_s : median_dt_s;
      const double weight_s =
          AccelWeight(imu.accel_g[i], options.accel_magnitude_tolerance_g) * represented_s;
      const double norm = imu.accel_g[i].norm();
      if (norm > 1e-6) {
        direction_sum += weight_s * (delta_q * (imu.accel_g[i] / norm));
        weight_sum += weight_s;
      }
      if (!has_next) break;
      const Eigen::Matrix3d to_node = delta_q.toRotationMatrix() * (kStandardGravityMS2 * dt_s);
      delta_v += to_node * imu.accel_g[i];
      j_accel.leftCols<3>() -= to_node;
      j_accel.rightCols<3>() -= to_node * imu.accel_g[i].asDiagonal();
      // dR' = dR Exp(w dt); J' = Exp(w dt)^T J - Jr(w dt) dt. The gyro
      // error matrix M changes the true rate by -M w: d rate_a / d M_ab = -w_b, hence
      // J_gyro' = D^T J_gyro - Jr dt W with W = d(M w)/d vec(M) (row a holds w^T at columns 3a..).
      const Eigen::Vector3d rate = IntervalRate(imu, i) - bias;
      const Eigen::Vector3d rotation = rate * dt_s;
      const Eigen::Quaterniond step = Exp<double>(rotation);
      const Eigen::Matrix3d step_transpose = step.conjugate().toRotationMatrix();
      const Eigen::Matrix3d jr_dt = RightJacobian(rotation) * dt_s;
      j_bias = step_transpose * j_bias - jr_dt;
      Eigen::Matrix<double, 3, 9> w = Eigen::Matrix<double, 3, 9>::Zero();
      for (int a = 0; a < 3; ++a) w.block<1, 3>(a, 3 * a) = rate.transpose();
      j_gyro = step_transpose * j_gyro - jr_dt * w;
      delta_q = (delta_q * step).normalized();
      longest = std::max(longest, dt_s);
    }
    if (node.begin == node.end) {  // the last node: its own sample
      const double norm = imu.accel_g[node.begin].norm();
      if (norm > 1e-6) {
        const double weight_s =
            AccelWeight(imu.accel_g[node.begin], options.accel_magnitude_tolerance_g) * median_dt_s;
        direction_sum = weight_s * imu.accel_g[node.begin] / norm;
        weight_sum = weight_s;
      }
    }
    node.delta_q = delta_q;
    node.j_bias = j_bias;
    node.j_gyro = j_gyro * GyroErrorBasis();
    node.duration_s =
        has_next ? imu.timestamp_s[(*nodes)[k + 1].begin] - imu.timestamp_s[node.begin] : 0.0;
    node.longest_interval_s = longest;
    node.accel_weight_s = weight_sum;
    node.delta_v_imu_m_s = delta_v;
    node.j_accel = j_accel;
    node.accel_direction_imu =
        weight_sum > 0 ? Eigen::Vector3d(direction_sum / weight_sum) : Eigen::Vector3d::UnitZ();
  }
}

bool GyroContradictsAccelerometer(const ImuRecording& imu, size_t begin, size_t end,
                                  double mismatch_rad) {
  const size_t k = std::max<size_t>(1, std::min<size_t>(10, (end - begin) / 4));
  Eigen::Vector3d up_begin = Eigen::Vector3d::Zero(), up_end = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < k; ++i) {
    up_begin += imu.accel_g[begin + i];
    up_end += imu.accel_g[end - 1 - i];
  }
  Eigen::Quaterniond turn = Eigen::Quaterniond::Identity();  // body at begin+k/2 -> end-1-k/2
  for (size_t i = begin + k / 2; i + 1 < end - k / 2; ++i) {
    turn = turn * Exp<double>(IntervalRate(imu, i) * (imu.timestamp_s[i + 1] - imu.timestamp_s[i]));
  }
  const Eigen::Vector3d predicted = turn.conjugate() * up_begin.normalized();
  return std::acos(std::clamp(predicted.dot(up_end.normalized()), -1.0, 1.0)) > mismatch_rad;
}

std::vector<SampleRange> DetectGyroDropouts(const ImuRecording& imu,
                                            const ModelOptions& options) {
  std::vector<SampleRange> dropouts;
  const size_t n = imu.size();
  size_t begin = 0;
  while (begin < n) {
    const Eigen::Vector3d& frozen = imu.gyro_rad_s[begin];
    Eigen::Vector3d accel_min = imu.accel_g[begin], accel_max = imu.accel_g[begin];
    size_t end = begin + 1;
    while (end < n && (imu.gyro_rad_s[end] - frozen).cwiseAbs().maxCoeff() <=
                          options.gyro_dropout_tolerance_rad_s) {
      accel_min = accel_min.cwiseMin(imu.accel_g[end]);
      accel_max = accel_max.cwiseMax(imu.accel_g[end]);
      ++end;
    }
    const double duration_s = imu.timestamp_s[end - 1] - imu.timestamp_s[begin];
    if (duration_s >= options.gyro_dropout_min_s &&
        frozen.norm() >= options.gyro_dropout_min_rate_rad_s &&
        (accel_max - accel_min).maxCoeff() > options.gyro_dropout_accel_g &&
        GyroContradictsAccelerometer(imu, begin, end, options.gyro_dropout_mismatch_rad)) {
      SampleRange dropout;
      dropout.begin = begin;
      dropout.end = end;
      dropouts.push_back(dropout);
    }
    begin = end;
  }
  return dropouts;
}

std::vector<RestPeriod> DetectRestPeriods(const ImuRecording& imu,
                                          const ModelOptions& options) {
  // Grow a window while every gyro sample stays small (the static-period bias is already removed,
  // so a body turning slowly at a constant rate is not mistaken for a rest) and the accelerometer
  // stays near its running mean: a linear-time scan with no rolling window length to tune.
  std::vector<RestPeriod> rests;
  const size_t n = imu.size();
  size_t begin = 0;
  while (begin < n) {
    Eigen::Vector3d accel_ref = imu.accel_g[begin];
    Eigen::Vector3d gyro_sum = Eigen::Vector3d::Zero();
    Eigen::Vector3d accel_sum = Eigen::Vector3d::Zero();
    size_t end = begin;
    while (end < n) {
      const size_t count = end - begin;
      if (count >= 8) {  // compare against the running mean once it is meaningful
        accel_ref = accel_sum / static_cast<double>(count);
      }
      if (imu.gyro_rad_s[end].cwiseAbs().maxCoeff() > options.rest_max_gyro_rad_s ||
          (imu.accel_g[end] - accel_ref).cwiseAbs().maxCoeff() > options.rest_max_accel_g) {
        break;
      }
      if (end > begin && imu.timestamp_s[end] - imu.timestamp_s[end - 1] > options.max_gap_s) break;
      gyro_sum += imu.gyro_rad_s[end];
      accel_sum += imu.accel_g[end];
      ++end;
    }
    if (end > begin + 1 &&
        imu.timestamp_s[end - 1] - imu.timestamp_s[begin] >= options.rest_min_duration_s) {
      RestPeriod rest;
      rest.begin = begin;
      rest.end = end;
      rest.mean_gyro_rad_s = gyro_sum / static_cast<double>(end - begin);
      rests.push_back(rest);
      begin = end;
    } else {
      ++begin;
    }
  }
  return rests;
}

Trajectory InterpolateSamples(const ImuRecording& imu, const std::vector<NodeSegment>& nodes,
                              const std::vector<Eigen::Quaterniond>& q_world_imu_nodes,
                              const std::vector<Eigen::Vector3d>& bias_rad_s,
                              const Eigen::Matrix3d& gyro_error_matrix) {
  Trajectory trajectory;
  trajectory.timestamp_s = imu.timestamp_s;
  trajectory.q_world_body.resize(imu.size());
  std::vector<Eigen::Quaterniond> forward;
  for (size_t k = 0; k < nodes.size(); ++k) {
    const NodeSegment& node = nodes[k];
    const Eigen::Vector3d& bias =
        bias_rad_s[std::min<size_t>(node.bias_knot, bias_rad_s.size() - 1)];
    Eigen::Quaterniond q = q_world_imu_nodes[k];
    if (k + 1 == nodes.size()) {
      trajectory.q_world_body[node.begin] = q;
      break;
    }
    forward.clear();
    for (size_t i = node.begin; i < node.end; ++i) {
      forward.push_back(q);
      const double dt_s = imu.timestamp_s[i + 1] - imu.timestamp_s[i];
      const Eigen::Vector3d rate = IntervalRate(imu, i) - bias;
      q = (q * Exp<double>((rate - gyro_error_matrix * rate) * dt_s)).normalized();
    }
    // Spread the mismatch at the next node linearly in time over the segment.
    const Eigen::Vector3d mismatch = Log<double>(q.conjugate() * q_world_imu_nodes[k + 1]);
    const double t_begin = imu.timestamp_s[node.begin];
    const double duration_s = imu.timestamp_s[node.end] - t_begin;
    for (size_t i = node.begin; i < node.end; ++i) {
      const double f = duration_s > 0 ? (imu.timestamp_s[i] - t_begin) / duration_s : 0.0;
      trajectory.q_world_body[i] =
          (forward[i - node.begin] * Exp<double>(f * mismatch)).normalized();
    }
  }
  return trajectory;
}

}  // namespace orientrack
