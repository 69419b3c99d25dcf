// The estimator's Ceres problem, shared by EstimateTrajectory, EstimateTrajectoryWithCamera
// (estimator/estimator.cc) and the joint device calibration (estimator/device_calibration.cc):
// the recording prepared for it (Prepare), its initial trajectory (InitialNodes) and the problem
// itself (TrajectoryProblem, the terms listed in estimator/estimator.h).
//
// Several recordings of one device go into one ceres::Problem by giving each TrajectoryProblem
// the same SensorErrorBlocks: the gyro error parameters theta and the accelerometer errors are
// then one pair of blocks (with one prior) that every recording's motion and velocity terms use,
// while trajectories, velocities, biases and heading gauges stay per recording.
#ifndef ORIENTRACK_ESTIMATOR_TRAJECTORY_PROBLEM_H_
#define ORIENTRACK_ESTIMATOR_TRAJECTORY_PROBLEM_H_

#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ceres/ceres.h>

#include "core/recordings.h"
#include "estimator/estimator_options.h"
#include "estimator/preintegration.h"
#include "manifold/so3_manifold.h"

namespace orientrack {
namespace detail {

// The IMU must have strictly increasing timestamps, finite samples and at least two samples.
[[nodiscard]] bool CheckImu(const ImuRecording& imu, std::string* error);

// Forward complementary filter over the nodes: gyro prediction, then a small tilt correction
// towards the accelerometer direction. Cheap, and close enough that Levenberg-Marquardt needs
// few iterations.
std::vector<Eigen::Quaterniond> InitialNodes(const std::vector<NodeSegment>& nodes,
                                             bool use_accelerometer);

// The IMU as the problem sees it: gyro dropouts zeroed, nodes preintegrated, rests found.
struct PreparedImu {
  const ImuRecording* data = nullptr;  // the input, or `repaired` when there were dropouts
  ImuRecording repaired;
  std::vector<NodeSegment> nodes;
  std::vector<RestPeriod> rests;
  int num_knots = 1;
  size_t num_dropouts = 0;
  std::vector<std::pair<double, double>> blind_intervals_s;  // EstimatorResult's
};

// node_samples: samples that must be nodes (the camera's capture instants), may be empty.
// `prepared` must not move afterwards when it holds a repaired copy (data points into it).
void Prepare(const ImuRecording& imu, const EstimatorOptions& options, PreparedImu* prepared,
             const std::vector<size_t>& node_samples = {});

// The terms' square-root weights, one rule for the batch and the online smoother: the motion
// term of a segment (gyro noise over its duration, relaxed across a gap or dropout), the velocity
// change over it, and a node's velocity prior (its segment's duration; tight at rest).
double MotionSqrtInfo(const ModelOptions& options, const NodeSegment& node);
double VelocityChangeSqrtInfo(const ModelOptions& options, const NodeSegment& node);
double VelocityPriorSqrtInfo(const ModelOptions& options, bool at_rest, double duration_s);
// The weight of the heading gauge (HeadingGaugeResidual on the first node): stiff.
constexpr double kHeadingGaugeSqrtInfo = 1e4;

// The terms, one at a time, as the batch (TrajectoryProblem, every node at once) and the online
// window (OnlineEstimator, the nodes it holds) add them to their problems: blocks are the
// problem's (q xyzw 4, v 3, bias 3, theta 9, accelerometer errors 6). `analytic`: the
// hand-written Jacobians (SolverControls::analytic_jacobians) instead of autodiff.
void AddMotionTerm(ceres::Problem* problem, const NodeSegment& segment, double sqrt_info,
                   bool analytic, double* q, double* q_next, double* bias, double* theta);
void AddVelocityTerm(ceres::Problem* problem, const NodeSegment& segment, double sqrt_info,
                     bool analytic, double* q, double* q_next, double* v, double* v_next,
                     double* accel_errors);
void AddDirectionTerm(ceres::Problem* problem, const NodeSegment& segment, double sqrt_info,
                      double* q);
// A prior of square-root weight sqrt_info (1 / sigma) per entry around `mean` on a 3-vector
// block (velocity, bias).
void AddPrior3(ceres::Problem* problem, const Eigen::Vector3d& mean, double sqrt_info,
               double* block);
// The bias random walk from one knot to the next (bias_random_walk_rad_s_sqrt_s over
// `intervals` times bias_knot_spacing_s: knots between them that no term touches left out, as
// across a long gap).
void AddBiasRandomWalk(ceres::Problem* problem, const ModelOptions& options, double* bias,
                       double* bias_next, int intervals = 1);
void AddHeadingGauge(ceres::Problem* problem, const Eigen::Quaterniond& q_world_ref, double* q);

// Ceres problem options for the estimator's problems: manifolds owned by their holders, no
// safety checks (the blocks are built here, not from user input).
ceres::Problem::Options EstimatorProblemOptions();

// The sensor error parameters of one device in a problem: the gyro error parameters theta
// (GyroErrorBasis) and, with the velocity model, the accelerometer errors (biases [g], then
// scale-factor errors [1]), each entry with the prior of ModelOptions: mean
// gyro_error_prior_mean / accel_error_prior_mean (zero when empty), sigma the per-entry
// gyro_error_prior_sigma / accel_error_prior_sigma or else the group sigmas; an entry with sigma
// 0 is held at its mean, and a block with every entry held is constant (it leaves the solve).
class SensorErrorBlocks {
 public:
  // report_cost: the course report's cost (no sensor errors: theta held at its mean).
  // with_accel: add the accelerometer block (the velocity model uses it).
  SensorErrorBlocks(const ModelOptions& options, bool report_cost, bool with_accel,
                    ceres::Problem* problem);
  SensorErrorBlocks(const SensorErrorBlocks&) = delete;
  SensorErrorBlocks& operator=(const SensorErrorBlocks&) = delete;

  Eigen::Matrix<double, 9, 1>& gyro_theta() { return gyro_theta_; }
  Eigen::Matrix<double, 6, 1>& accel() { return accel_; }
  const Eigen::Matrix<double, 9, 1>& gyro_theta() const { return gyro_theta_; }
  const Eigen::Matrix<double, 6, 1>& accel() const { return accel_; }
  bool has_accel() const { return has_accel_; }
  // Prior sigma per entry (0 = held at its mean).
  const Eigen::Matrix<double, 9, 1>& gyro_sigma() const { return gyro_sigma_; }
  const Eigen::Matrix<double, 6, 1>& accel_sigma() const { return accel_sigma_; }

 private:
  template <int kSize>
  void Add(const Eigen::Matrix<double, kSize, 1>& mean, const Eigen::Matrix<double, kSize, 1>& sigma,
           Eigen::Matrix<double, kSize, 1>* block,
           std::unique_ptr<ceres::SubsetManifold>* manifold);

  ceres::Problem* problem_;
  Eigen::Matrix<double, 9, 1> gyro_theta_ = Eigen::Matrix<double, 9, 1>::Zero();
  Eigen::Matrix<double, 9, 1> gyro_sigma_ = Eigen::Matrix<double, 9, 1>::Zero();
  std::unique_ptr<ceres::SubsetManifold> gyro_manifold_;
  Eigen::Matrix<double, 6, 1> accel_ = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> accel_sigma_ = Eigen::Matrix<double, 6, 1>::Zero();
  std::unique_ptr<ceres::SubsetManifold> accel_manifold_;
  bool has_accel_ = false;
};

// The Ceres problem of one recording for one set of options. Owns its parameter blocks. With
// `shared` given, its terms go into `shared_problem` and use shared's sensor error blocks (which
// must outlive it, as must shared_problem); otherwise it owns its problem and its blocks.
class TrajectoryProblem {
 public:
  TrajectoryProblem(const EstimatorOptions& options, const std::vector<NodeSegment>& nodes,
                    const std::vector<RestPeriod>& rests, const ImuRecording& imu, int num_knots,
                    const std::vector<Eigen::Quaterniond>& q_init, bool use_manifold,
                    ceres::Problem* shared_problem = nullptr, SensorErrorBlocks* shared = nullptr);
  TrajectoryProblem(const TrajectoryProblem&) = delete;
  TrajectoryProblem& operator=(const TrajectoryProblem&) = delete;

  ceres::Problem& problem() { return *problem_; }
  std::vector<Eigen::Quaterniond> Nodes() const;
  std::vector<double*> NodeBlocks();
  const std::vector<Eigen::Vector3d>& bias() const { return bias_; }
  Eigen::Matrix3d GyroErrorMatrix() const;
  const Eigen::Matrix<double, 6, 1>& AccelError() const { return errors_->accel(); }
  const Eigen::Matrix<double, 9, 1>& GyroErrorTheta() const { return errors_->gyro_theta(); }
  SensorErrorBlocks& errors() { return *errors_; }

  // Starts the solve from given bias knots and gyro error parameters (the node orientations come
  // with the constructor).
  void WarmStart(const std::vector<Eigen::Vector3d>& bias,
                 const Eigen::Matrix<double, 9, 1>& gyro_error_theta);

  // 1/2 sum |r|^2 over the whole problem (with a shared problem: every recording's terms).
  double Cost();

 private:
  void AddDirectionTerms(const ModelOptions& options, const std::vector<NodeSegment>& nodes,
                         bool report_cost);
  void AddVelocityTerms(const std::vector<NodeSegment>& nodes, const std::vector<double>& change,
                        const std::vector<double>& prior,
                        const std::vector<Eigen::Vector3d>& v_init, bool analytic_jacobians);
  void AddBiasTerms(const ModelOptions& options, const std::vector<RestPeriod>& rests,
                    const ImuRecording& imu, int num_knots, bool report_cost);

  RightQuaternionManifold manifold_;
  std::vector<std::array<double, 4>> q_;  // xyzw
  std::vector<Eigen::Vector3d> bias_;
  std::vector<Eigen::Vector3d> v_;  // velocity per node in its body frame [m/s] (kVelocity only)
  std::unique_ptr<SensorErrorBlocks> owned_errors_;  // null with shared sensor errors
  SensorErrorBlocks* errors_ = nullptr;
  // Declared last: destroyed first, before the blocks it points to.
  std::unique_ptr<ceres::Problem> owned_problem_;  // null with a shared problem
  ceres::Problem* problem_ = nullptr;
};

}  // namespace detail
}  // namespace orientrack

#endif  // ORIENTRACK_ESTIMATOR_TRAJECTORY_PROBLEM_H_
