// From IMU samples to trajectory nodes: which samples each node stands for, the gyro integrated
// between nodes, and the accelerometer directions gathered into each node's body frame.
#ifndef ORIENTRACK_ESTIMATOR_PREINTEGRATION_H_
#define ORIENTRACK_ESTIMATOR_PREINTEGRATION_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/recordings.h"
#include "core/units.h"
#include "estimator/estimator_options.h"

namespace orientrack {

// Node k sits at sample begin; it stands for samples [begin, end) (end = next node's begin; the
// last node stands for its own sample only).
struct NodeSegment {
  size_t begin = 0;
  size_t end = 0;
  int bias_knot = 0;
  // Gyro integrated from this node to the next, with bias_lin removed: dR = prod Exp(w dt).
  Eigen::Quaterniond delta_q = Eigen::Quaterniond::Identity();
  Eigen::Matrix3d j_bias = Eigen::Matrix3d::Zero();  // d dR / d bias, right perturbation [s]
  // d dR / d theta, theta the gyro error parameters (GyroErrorBasis) [rad].
  Eigen::Matrix<double, 3, 9> j_gyro = Eigen::Matrix<double, 3, 9>::Zero();
  double duration_s = 0.0;  // to the next node
  double longest_interval_s = 0.0;  // longest interval between its samples [s]
  // Inside a gyro dropout (its frozen rates replaced by zero): how the body turned to the next
  // node is unknown over the whole segment (GyroBlindIntervalS).
  bool in_gyro_dropout = false;
  // Accelerometer: weighted mean unit direction in this node's body frame, and the summed weight
  // sum_k w_k dt_k [s] (w_k from the |a| - 1 g fall-off).
  Eigen::Vector3d accel_direction_imu = Eigen::Vector3d::UnitZ();
  double accel_weight_s = 0.0;
  // Specific force integrated to the next node in this node's body frame [m/s].
  Eigen::Vector3d delta_v_imu_m_s = Eigen::Vector3d::Zero();
  // d delta_v / d [accelerometer biases (3) [g], scale-factor errors (3) [1]]: the
  // accelerometer reports (I + diag(s)) a + b, so to first order a = a_meas - b - diag(a_meas) s
  // [m/s per g, m/s].
  Eigen::Matrix<double, 3, 6> j_accel = Eigen::Matrix<double, 3, 6>::Zero();
  bool at_rest = false;  // inside a detected rest period
};

// How long the gyro did not see the body turn between this node and the next [s]: the whole
// segment in a gyro dropout, else the longest sample interval. Above max_gap_s it is a gap and
// the motion and velocity terms across it are relaxed.
double GyroBlindIntervalS(const NodeSegment& node);

// The gyro error matrix M (the gyro reports (I + M) times the true rate) in parameters theta
// whose priors mean something physical: vec(M) = GyroErrorBasis() * theta, M row-major,
//   theta[0..2]  scale-factor errors M_xx, M_yy, M_zz                                     [1]
//   theta[3..5]  axis non-orthogonality (M_ab + M_ba) / sqrt(2) for ab = xy, xz, yz:
//                sqrt(2) times the common value of M_ab and M_ba                          [rad]
//   theta[6..8]  rotation of the gyro triad against the accelerometer's frame,
//                (M_ab - M_ba) / sqrt(2) for ab = xy, xz, yz: sqrt(2) times the angle about
//                the third axis, sign as M_ab                                              [rad]
// The basis is orthonormal: equal priors on theta[3..8] are the same as that prior on every
// off-diagonal entry of M.
const Eigen::Matrix<double, 9, 9>& GyroErrorBasis();
Eigen::Matrix3d GyroErrorMatrix(const Eigen::Matrix<double, 9, 1>& theta);

struct RestPeriod {
  size_t begin = 0;
  size_t end = 0;
  Eigen::Vector3d mean_gyro_rad_s = Eigen::Vector3d::Zero();
};

// Samples [begin, end).
struct SampleRange {
  size_t begin = 0;
  size_t end = 0;
};

// Node boundaries: every max(1, round(node_spacing_s / median dt)) samples, at both ends of every
// gap (interval > max_gap_s) and at both ends of every range in `breaks` (gyro dropouts).
// node_spacing_s = 0 puts a node at every sample.
std::vector<NodeSegment> MakeNodeSegments(const ImuRecording& imu, const ModelOptions& options,
                                          const std::vector<SampleRange>& breaks = {});

// Gyro dropouts: at least gyro_dropout_min_s where every gyro axis stays within
// gyro_dropout_tolerance_rad_s of the window's first reading, at a rate of at least
// gyro_dropout_min_rate_rad_s (a gyro frozen at a non-zero value; a rest reads ~0 after the
// static bias is removed), while the accelerometer moves by more than gyro_dropout_accel_g and the
// frozen rate turns gravity more than gyro_dropout_mismatch_rad away from where the accelerometer
// finds it (a correct but steady gyro agrees with the accelerometer).
// Seen on the course board: its gyro sticks at about (0.14, 0.13, 0.21) rad/s for 1-3 s in 7 of
// the 9 recordings with VICON, while the accelerometer and VICON show motion.
// Whether the gyro's rotation over [begin, end) turns the accelerometer's gravity direction at
// `begin` somewhere else than where the accelerometer finds it at `end` (directions averaged over
// a few samples at each end) by more than `mismatch_rad`. A gyro that is right, however steady its
// rate, agrees (up to linear acceleration). Used by the dropout detectors.
bool GyroContradictsAccelerometer(const ImuRecording& imu, size_t begin, size_t end,
                                  double mismatch_rad);

std::vector<SampleRange> DetectGyroDropouts(const ImuRecording& imu,
                                            const ModelOptions& options);

// Fills delta_q, j_bias, durations and accelerometer terms for the bias `bias_rad_s` (one per
// knot). The sample interval [t_i, t_i+1] turns at gyro_rad_s[i+1]: a gyro sample is the mean
// rate over the interval ending at its timestamp.
void Preintegrate(const ImuRecording& imu, const ModelOptions& options,
                  const std::vector<Eigen::Vector3d>& bias_rad_s, std::vector<NodeSegment>* nodes);

// Windows of at least rest_min_duration_s where gyro and accel stay within their rest bounds.
std::vector<RestPeriod> DetectRestPeriods(const ImuRecording& imu, const ModelOptions& options);

// The per-sample trajectory from solved node orientations: each node's orientation integrated
// forward with the bias-corrected gyro, the mismatch at the next node spread linearly over time.
Trajectory InterpolateSamples(const ImuRecording& imu, const std::vector<NodeSegment>& nodes,
                              const std::vector<Eigen::Quaterniond>& q_world_imu_nodes,
                              const std::vector<Eigen::Vector3d>& bias_rad_s,
                              const Eigen::Matrix3d& gyro_error_matrix);

}  // namespace orientrack

#endif  // ORIENTRACK_ESTIMATOR_PREINTEGRATION_H_
