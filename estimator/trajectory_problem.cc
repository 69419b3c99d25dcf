#include "estimator/trajectory_problem.h"

#include <algorithm>
#include <cmath>

#include "core/calibration.h"
#include "core/quaternion.h"
#include "core/units.h"
#include "residuals/bias_random_walk_residual.h"
#include "residuals/diagonal_prior_residual.h"
#include "residuals/gravity_direction_residual.h"
#include "residuals/gyro_integration_cost.h"
#include "residuals/gyro_integration_residual.h"
#include "residuals/heading_gauge_residual.h"
#include "residuals/velocity_cost.h"
#include "residuals/velocity_residual.h"

namespace orientrack {
namespace detail {
namespace {

// Time constant of the forward complementary filter that initialises the solvers [s]. Long:
// the filter only has to keep the gyro's tilt drift bounded. At 1 s it read the linear
// acceleration of BROAD's translation trials as tilt and Levenberg-Marquardt needed twice the
// iterations (BROAD mean 9.1 -> 6.6 at 10 s).
constexpr double kInitTiltTimeConstantS = 10.0;

// Square-root weights of the velocity model: VelocityResidual from node k to k + 1 (`change`,
// one fewer than the nodes) and the velocity prior (DiagonalPriorResidual<3>) at node k (`prior`).
struct VelocityWeights {
  std::vector<double> change;
  std::vector<double> prior;
};

VelocityWeights MakeVelocityWeights(const ModelOptions& options,
                                    const std::vector<NodeSegment>& nodes) {
  VelocityWeights weights;
  for (size_t k = 0; k + 1 < nodes.size(); ++k) {
    weights.change.push_back(VelocityChangeSqrtInfo(options, nodes[k]));
  }
  for (size_t k = 0; k < nodes.size(); ++k) {
    const double duration_s = k + 1 < nodes.size() ? nodes[k].duration_s : nodes[k - 1].duration_s;
    weights.prior.push_back(VelocityPriorSqrtInfo(options, nodes[k].at_rest, duration_s));
  }
  return weights;
}

// The velocities that minimise the velocity terms for the orientations q: with q fixed, each
// world axis is a linear least-squares problem with a tridiagonal normal matrix,
//   (p_k + w_k-1 + w_k) v_k - w_k-1 v_k-1 - w_k v_k+1 = w_k-1 d_k-1 - w_k d_k,
// d_k = (R(q_k) dv_k - g T_k)_axis, w and p the squared weights; solved exactly by forward
// elimination and back substitution. Returned in each node's body frame. Starting from zero
// velocities instead, Levenberg-Marquardt first read the unexplained linear acceleration as
// tilt: on BROAD trial 18 (fast translation) its first steps turned nodes by over 100 degrees.
std::vector<Eigen::Vector3d> InitialVelocities(const std::vector<NodeSegment>& nodes,
                                               const std::vector<Eigen::Quaterniond>& q,
                                               const VelocityWeights& weights) {
  const size_t n = nodes.size();
  std::vector<Eigen::Vector3d> d(n, Eigen::Vector3d::Zero());
  std::vector<double> w(n, 0.0);  // w[k]: squared weight of the change k -> k + 1 (0 for the last)
  for (size_t k = 0; k + 1 < n; ++k) {
    d[k] = q[k] * nodes[k].delta_v_imu_m_s -
           Eigen::Vector3d(0.0, 0.0, kStandardGravityMS2 * nodes[k].duration_s);
    w[k] = weights.change[k] * weights.change[k];
  }
  std::vector<double> diagonal(n), upper(n);
  std::vector<Eigen::Vector3d> rhs(n), v(n);
  for (size_t k = 0; k < n; ++k) {
    const double w_before = k > 0 ? w[k - 1] : 0.0;
    diagonal[k] = weights.prior[k] * weights.prior[k] + w_before + w[k];
    upper[k] = -w[k];
    rhs[k] = (k > 0 ? Eigen::Vector3d(w_before * d[k - 1]) : Eigen::Vector3d::Zero()) - w[k] * d[k];
  }
  // Forward elimination (the matrix is symmetric and diagonally dominant: no pivoting needed).
  for (size_t k = 1; k < n; ++k) {
    const double factor = upper[k - 1] / diagonal[k - 1];
    diagonal[k] -= factor * upper[k - 1];
    rhs[k] -= factor * rhs[k - 1];
  }
  v[n - 1] = rhs[n - 1] / diagonal[n - 1];
  for (size_t k = n - 1; k-- > 0;) v[k] = (rhs[k] - upper[k] * v[k + 1]) / diagonal[k];
  for (size_t k = 0; k < n; ++k) v[k] = q[k].conjugate() * v[k];
  return v;
}

// Dropouts (the interval before their first sample through their last) and sample gaps as
// sorted, merged time intervals.
std::vector<std::pair<double, double>> BlindIntervals(const ImuRecording& imu,
                                                      const EstimatorOptions& options,
                                                      const std::vector<SampleRange>& dropouts) {
  std::vector<std::pair<double, double>> intervals;
  for (const SampleRange& dropout : dropouts) {
    if (dropout.end <= dropout.begin) continue;
    intervals.emplace_back(imu.timestamp_s[dropout.begin > 0 ? dropout.begin - 1 : 0],
                           imu.timestamp_s[dropout.end - 1]);
  }
  for (size_t i = 0; i + 1 < imu.size(); ++i) {
    if (imu.timestamp_s[i + 1] - imu.timestamp_s[i] > options.model.max_gap_s) {
      intervals.emplace_back(imu.timestamp_s[i], imu.timestamp_s[i + 1]);
    }
  }
  std::sort(intervals.begin(), intervals.end());
  std::vector<std::pair<double, double>> merged;
  for (const auto& interval : intervals) {
    if (!merged.empty() && interval.first <= merged.back().second) {
      merged.back().second = std::max(merged.back().second, interval.second);
    } else {
      merged.push_back(interval);
    }
  }
  return merged;
}

}  // namespace

double MotionSqrtInfo(const ModelOptions& options, const NodeSegment& node) {
  double variance =
      options.gyro_noise_rad_s_sqrt_hz * options.gyro_noise_rad_s_sqrt_hz * node.duration_s;
  const double blind_s = GyroBlindIntervalS(node);
  if (blind_s > options.max_gap_s) {
    const double gap_sigma = options.gap_rate_sigma_rad_s * blind_s;
    variance += gap_sigma * gap_sigma;
  }
  return 1.0 / std::sqrt(std::max(variance, 1e-18));
}

double VelocityChangeSqrtInfo(const ModelOptions& options, const NodeSegment& node) {
  // Across a gap in the samples the accelerometer was not summed (the sample after it stands
  // for one median interval) while gravity acted all along: the velocity change says nothing,
  // and weighted it would turn the next node to explain g times the gap (an hour's gap: 37 deg
  // of tilt on the online estimator's first rows after it). The velocity priors hold the nodes.
  if (node.longest_interval_s > options.max_gap_s) return 0.0;
  const double noise = options.accel_noise_m_s2_sqrt_hz;
  double variance = noise * noise * std::max(node.duration_s, 1e-6);
  const double blind_s = GyroBlindIntervalS(node);
  if (blind_s > options.max_gap_s) {
    // Across a gap or a gyro dropout the samples were summed without knowing how the body
    // turned between them: dv is off by about |dv| times half the unknown turn. Measured on
    // ECE recording 2 (a 1 s dropout): 12 -> 5 LM iterations, inclination 4.09 -> 3.69 deg.
    const double turn_rad = 0.5 * options.gap_rate_sigma_rad_s * blind_s;
    variance += node.delta_v_imu_m_s.squaredNorm() * turn_rad * turn_rad;
  }
  return 1.0 / std::sqrt(variance);
}

double VelocityPriorSqrtInfo(const ModelOptions& options, bool at_rest, double duration_s) {
  return at_rest ? 1.0 / options.rest_velocity_sigma_m_s
                 : std::sqrt(duration_s / options.velocity_correlation_s) /
                       options.velocity_sigma_m_s;
}

void AddMotionTerm(ceres::Problem* problem, const NodeSegment& segment, double sqrt_info,
                   bool analytic, double* q, double* q_next, double* bias, double* theta) {
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  ceres::CostFunction* motion =
      analytic ? GyroIntegrationCost::Create(segment.delta_q, segment.j_bias, segment.j_gyro, zero,
                                             sqrt_info)
               : GyroIntegrationResidual::Create(segment.delta_q, segment.j_bias, segment.j_gyro,
                                                 zero, sqrt_info);
  problem->AddResidualBlock(motion, nullptr, q, q_next, bias, theta);
}

void AddVelocityTerm(ceres::Problem* problem, const NodeSegment& segment, double sqrt_info,
                     bool analytic, double* q, double* q_next, double* v, double* v_next,
                     double* accel_errors) {
  ceres::CostFunction* velocity =
      analytic ? VelocityCost::Create(segment.delta_v_imu_m_s, segment.j_accel, segment.duration_s,
                                      kStandardGravityMS2, sqrt_info)
               : VelocityResidual::Create(segment.delta_v_imu_m_s, segment.j_accel,
                                          segment.duration_s, kStandardGravityMS2, sqrt_info);
  problem->AddResidualBlock(velocity, nullptr, q, q_next, v, v_next, accel_errors);
}

void AddDirectionTerm(ceres::Problem* problem, const NodeSegment& segment, double sqrt_info,
                      double* q) {
  problem->AddResidualBlock(
      GravityDirectionResidual::Create(segment.accel_direction_imu, sqrt_info), nullptr, q);
}

void AddPrior3(ceres::Problem* problem, const Eigen::Vector3d& mean, double sqrt_info,
               double* block) {
  problem->AddResidualBlock(
      DiagonalPriorResidual<3>::Create(mean, Eigen::Vector3d::Constant(sqrt_info)), nullptr, block);
}

void AddBiasRandomWalk(ceres::Problem* problem, const ModelOptions& options, double* bias,
                       double* bias_next, int intervals) {
  const double sqrt_info =
      1.0 / (options.bias_random_walk_rad_s_sqrt_s *
             std::sqrt(options.bias_knot_spacing_s * std::max(intervals, 1)));
  problem->AddResidualBlock(BiasRandomWalkResidual::Create(sqrt_info), nullptr, bias, bias_next);
}

void AddHeadingGauge(ceres::Problem* problem, const Eigen::Quaterniond& q_world_ref, double* q) {
  problem->AddResidualBlock(HeadingGaugeResidual::Create(q_world_ref, kHeadingGaugeSqrtInfo),
                            nullptr, q);
}

bool CheckImu(const ImuRecording& imu, std::string* error) {
  const std::string& name = imu.source.empty() ? std::string("IMU recording") : imu.source;
  if (imu.size() < 2) {
    *error = name + ": needs at least 2 samples, got " + std::to_string(imu.size());
    return false;
  }
  if (imu.gyro_rad_s.size() != imu.size() || imu.accel_g.size() != imu.size()) {
    *error = name + ": gyro, accel and timestamp counts differ";
    return false;
  }
  for (size_t i = 0; i < imu.size(); ++i) {
    if (!std::isfinite(imu.timestamp_s[i]) || !imu.gyro_rad_s[i].allFinite() ||
        !imu.accel_g[i].allFinite()) {
      *error = name + ": sample " + std::to_string(i) + " is not finite";
      return false;
    }
    if (i > 0 && !(imu.timestamp_s[i] > imu.timestamp_s[i - 1])) {
      *error = name + ": timestamps not strictly increasing at sample " + std::to_string(i);
      return false;
    }
    if (i > 0 && imu.timestamp_s[i] - imu.timestamp_s[i - 1] > kMaxSampleIntervalS) {
      *error = name + ": " + SampleIntervalTooLong(i, imu.timestamp_s[i] - imu.timestamp_s[i - 1]);
      return false;
    }
  }
  return true;
}

std::vector<Eigen::Quaterniond> InitialNodes(const std::vector<NodeSegment>& nodes,
                                             bool use_accelerometer) {
  std::vector<Eigen::Quaterniond> q(nodes.size());
  q[0] = TiltFromAccelerometer(nodes[0].accel_direction_imu);
  for (size_t k = 0; k + 1 < nodes.size(); ++k) {
    Eigen::Quaterniond next = q[k] * nodes[k].delta_q;
    if (use_accelerometer && nodes[k + 1].accel_weight_s > 0) {
      const Eigen::Vector3d up_predicted_imu = next.conjugate() * Eigen::Vector3d::UnitZ();
      const double gain = std::min(1.0, nodes[k].duration_s / kInitTiltTimeConstantS);
      const Eigen::Vector3d correction =
          gain * nodes[k + 1].accel_direction_imu.normalized().cross(up_predicted_imu);
      next = next * Exp<double>(correction);
    }
    q[k + 1] = next.normalized();
  }
  return q;
}


void Prepare(const ImuRecording& imu, const EstimatorOptions& options, PreparedImu* prepared,
             const std::vector<size_t>& node_samples) {
  // Gyro dropouts: the frozen rate is replaced by zero, and the segments there get the gap
  // treatment (their motion term relaxed by gap_rate_sigma_rad_s over their duration).
  std::vector<SampleRange> dropouts;
  if (options.model.detect_gyro_dropouts && options.model.cost_model == CostModel::kWeighted &&
      options.solver.backend != Backend::kGyro) {
    dropouts = DetectGyroDropouts(imu, options.model);
  }
  ImuRecording& repaired = prepared->repaired;
  if (!dropouts.empty()) {
    repaired = imu;
    for (const SampleRange& dropout : dropouts) {
      for (size_t i = dropout.begin; i < dropout.end; ++i) repaired.gyro_rad_s[i].setZero();
    }
  }
  prepared->data = dropouts.empty() ? &imu : &prepared->repaired;
  prepared->num_dropouts = dropouts.size();
  prepared->blind_intervals_s = BlindIntervals(imu, options, dropouts);
  const ImuRecording& data = *prepared->data;

  std::vector<NodeSegment>& nodes = prepared->nodes;
  std::vector<SampleRange> breaks = dropouts;
  for (const size_t i : node_samples) breaks.push_back({i, i});
  nodes = MakeNodeSegments(data, options.model, breaks);
  int& num_knots = prepared->num_knots;
  num_knots = 1;
  for (const NodeSegment& node : nodes) num_knots = std::max(num_knots, node.bias_knot + 1);
  std::vector<Eigen::Vector3d> bias(num_knots, Eigen::Vector3d::Zero());
  Preintegrate(data, options.model, bias, &nodes);
  for (NodeSegment& node : nodes) {
    for (const SampleRange& dropout : dropouts) {
      if (node.begin >= dropout.begin && node.begin < dropout.end) node.in_gyro_dropout = true;
    }
  }
  prepared->rests =
      options.model.use_rest_periods && options.model.cost_model == CostModel::kWeighted
          ? DetectRestPeriods(data, options.model)
          : std::vector<RestPeriod>();
  for (const RestPeriod& rest : prepared->rests) {
    for (NodeSegment& node : nodes) {
      if (node.begin >= rest.begin && node.begin < rest.end) node.at_rest = true;
    }
  }
}

ceres::Problem::Options EstimatorProblemOptions() {
  ceres::Problem::Options options;
  options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.disable_all_safety_checks = true;  // blocks are built here, not from user input
  return options;
}

SensorErrorBlocks::SensorErrorBlocks(const ModelOptions& options, bool report_cost,
                                     bool with_accel, ceres::Problem* problem)
    : problem_(problem), has_accel_(with_accel) {
  // The gyro error parameters (GyroErrorBasis in estimator/preintegration.h): scale factors,
  // axis non-orthogonality and the gyro triad's rotation, each group with its prior sigma.
  Eigen::Matrix<double, 9, 1> gyro_mean = Eigen::Matrix<double, 9, 1>::Zero();
  if (options.gyro_error_prior_mean.size() == 9) {
    gyro_mean = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(options.gyro_error_prior_mean.data());
  }
  if (!report_cost) {
    if (options.gyro_error_prior_sigma.size() == 9) {
      gyro_sigma_ =
          Eigen::Map<const Eigen::Matrix<double, 9, 1>>(options.gyro_error_prior_sigma.data());
    } else {
      gyro_sigma_ << Eigen::Vector3d::Constant(options.gyro_scale_prior_sigma),
          Eigen::Vector3d::Constant(options.gyro_misalignment_prior_sigma_rad),
          Eigen::Vector3d::Constant(options.gyro_rotation_prior_sigma_rad);
    }
  }
  Add(gyro_mean, gyro_sigma_, &gyro_theta_, &gyro_manifold_);
  if (with_accel) {
    Eigen::Matrix<double, 6, 1> accel_mean = Eigen::Matrix<double, 6, 1>::Zero();
    if (options.accel_error_prior_mean.size() == 6) {
      accel_mean =
          Eigen::Map<const Eigen::Matrix<double, 6, 1>>(options.accel_error_prior_mean.data());
    }
    if (options.accel_error_prior_sigma.size() == 6) {
      accel_sigma_ =
          Eigen::Map<const Eigen::Matrix<double, 6, 1>>(options.accel_error_prior_sigma.data());
    } else {
      accel_sigma_ << Eigen::Vector3d::Constant(options.accel_bias_prior_sigma_g),
          Eigen::Vector3d::Constant(options.accel_scale_prior_sigma);
    }
    Add(accel_mean, accel_sigma_, &accel_, &accel_manifold_);
  }
}

// A block of sensor error parameters with its prior: entry k estimated where sigma[k] > 0, held
// at mean[k] otherwise.
template <int kSize>
void SensorErrorBlocks::Add(const Eigen::Matrix<double, kSize, 1>& mean,
                            const Eigen::Matrix<double, kSize, 1>& sigma,
                            Eigen::Matrix<double, kSize, 1>* block,
                            std::unique_ptr<ceres::SubsetManifold>* manifold) {
  *block = mean;
  std::vector<int> constant;
  Eigen::Matrix<double, kSize, 1> sqrt_info = Eigen::Matrix<double, kSize, 1>::Zero();
  for (int k = 0; k < kSize; ++k) {
    if (sigma[k] > 0) {
      sqrt_info[k] = 1.0 / sigma[k];
    } else {
      constant.push_back(k);
    }
  }
  if (constant.size() == static_cast<size_t>(kSize)) {
    problem_->AddParameterBlock(block->data(), kSize);
    problem_->SetParameterBlockConstant(block->data());
    return;
  }
  if (!constant.empty()) *manifold = std::make_unique<ceres::SubsetManifold>(kSize, constant);
  problem_->AddParameterBlock(block->data(), kSize, manifold->get());
  problem_->AddResidualBlock(DiagonalPriorResidual<kSize>::Create(mean, sqrt_info), nullptr,
                             block->data());
}

TrajectoryProblem::TrajectoryProblem(const EstimatorOptions& options,
                                     const std::vector<NodeSegment>& nodes,
                                     const std::vector<RestPeriod>& rests, const ImuRecording& imu,
                                     int num_knots, const std::vector<Eigen::Quaterniond>& q_init,
                                     bool use_manifold, ceres::Problem* shared_problem,
                                     SensorErrorBlocks* shared) {
  const bool report_cost = options.model.cost_model == CostModel::kReport;
  const bool velocity_model = !report_cost && options.model.accel_model == AccelModel::kVelocity;
  if (shared != nullptr) {
    problem_ = shared_problem;
  } else {
    owned_problem_ = std::make_unique<ceres::Problem>(EstimatorProblemOptions());
    problem_ = owned_problem_.get();
  }
  q_.resize(nodes.size());
  for (size_t k = 0; k < nodes.size(); ++k) {
    Eigen::Map<Eigen::Quaterniond>(q_[k].data()) = q_init[k];
    problem_->AddParameterBlock(q_[k].data(), 4, use_manifold ? &manifold_ : nullptr);
  }
  bias_.assign(num_knots, Eigen::Vector3d::Zero());
  for (auto& b : bias_) problem_->AddParameterBlock(b.data(), 3);
  if (shared != nullptr) {
    errors_ = shared;
  } else {
    owned_errors_ =
        std::make_unique<SensorErrorBlocks>(options.model, report_cost, velocity_model, problem_);
    errors_ = owned_errors_.get();
  }
  double* gyro_error = errors_->gyro_theta().data();
  for (size_t k = 0; k + 1 < nodes.size(); ++k) {
    const NodeSegment& node = nodes[k];
    AddMotionTerm(problem_, node, report_cost ? 1.0 : MotionSqrtInfo(options.model, node),
                  options.solver.analytic_jacobians, q_[k].data(), q_[k + 1].data(),
                  bias_[node.bias_knot].data(), gyro_error);
  }
  if (velocity_model) {
    const VelocityWeights weights = MakeVelocityWeights(options.model, nodes);
    AddVelocityTerms(nodes, weights.change, weights.prior,
                     InitialVelocities(nodes, q_init, weights), options.solver.analytic_jacobians);
  } else {
    AddDirectionTerms(options.model, nodes, report_cost);
  }
  AddBiasTerms(options.model, rests, imu, num_knots, report_cost);
  if (!report_cost) {
    AddHeadingGauge(problem_, q_init[0], q_[0].data());
  }
}

void TrajectoryProblem::AddDirectionTerms(const ModelOptions& options,
                                          const std::vector<NodeSegment>& nodes,
                                          bool report_cost) {
  for (size_t k = 0; k < nodes.size(); ++k) {
    if (nodes[k].accel_weight_s <= 0) continue;
    const double sqrt_info =
        report_cost ? 1.0 : std::sqrt(nodes[k].accel_weight_s) / options.accel_noise_rad_sqrt_s;
    AddDirectionTerm(problem_, nodes[k], sqrt_info, q_[k].data());
  }
}

void TrajectoryProblem::AddVelocityTerms(const std::vector<NodeSegment>& nodes,
                                         const std::vector<double>& change,
                                         const std::vector<double>& prior,
                                         const std::vector<Eigen::Vector3d>& v_init,
                                         bool analytic_jacobians) {
  v_ = v_init;
  for (auto& v : v_) problem_->AddParameterBlock(v.data(), 3);
  double* accel_error = errors_->accel().data();
  for (size_t k = 0; k + 1 < nodes.size(); ++k) {
    AddVelocityTerm(problem_, nodes[k], change[k], analytic_jacobians, q_[k].data(),
                    q_[k + 1].data(), v_[k].data(), v_[k + 1].data(), accel_error);
  }
  for (size_t k = 0; k < nodes.size(); ++k) {
    AddPrior3(problem_, Eigen::Vector3d::Zero(), prior[k], v_[k].data());
  }
}

void TrajectoryProblem::AddBiasTerms(const ModelOptions& options,
                                     const std::vector<RestPeriod>& rests, const ImuRecording& imu,
                                     int num_knots, bool report_cost) {
  if (report_cost || !options.estimate_gyro_bias) {
    for (auto& b : bias_) problem_->SetParameterBlockConstant(b.data());
    return;
  }
  AddPrior3(problem_, Eigen::Vector3d::Zero(), 1.0 / options.bias_prior_sigma_rad_s,
            bias_[0].data());
  const double knot_s = options.bias_knot_spacing_s;
  for (int j = 0; j + 1 < num_knots; ++j) {
    AddBiasRandomWalk(problem_, options, bias_[j].data(), bias_[j + 1].data());
  }
  if (!options.use_rest_periods) return;
  for (const RestPeriod& rest : rests) {
    const size_t middle = (rest.begin + rest.end) / 2;
    const double t0 = imu.timestamp_s.front();
    const int knot =
        knot_s > 0
            ? std::min(num_knots - 1, static_cast<int>((imu.timestamp_s[middle] - t0) / knot_s))
            : 0;
    AddPrior3(problem_, rest.mean_gyro_rad_s, 1.0 / options.rest_bias_sigma_rad_s,
              bias_[knot].data());
  }
}

std::vector<Eigen::Quaterniond> TrajectoryProblem::Nodes() const {
  std::vector<Eigen::Quaterniond> out(q_.size());
  for (size_t k = 0; k < q_.size(); ++k) {
    out[k] = Eigen::Map<const Eigen::Quaterniond>(q_[k].data()).normalized();
  }
  return out;
}

std::vector<double*> TrajectoryProblem::NodeBlocks() {
  std::vector<double*> blocks;
  for (auto& q : q_) blocks.push_back(q.data());
  return blocks;
}

Eigen::Matrix3d TrajectoryProblem::GyroErrorMatrix() const {
  return orientrack::GyroErrorMatrix(errors_->gyro_theta());
}

void TrajectoryProblem::WarmStart(const std::vector<Eigen::Vector3d>& bias,
                                  const Eigen::Matrix<double, 9, 1>& gyro_error_theta) {
  for (size_t j = 0; j < bias_.size() && j < bias.size(); ++j) bias_[j] = bias[j];
  errors_->gyro_theta() = gyro_error_theta;
}

double TrajectoryProblem::Cost() {
  double cost = 0.0;
  problem_->Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
  return cost;
}

}  // namespace detail
}  // namespace orientrack
