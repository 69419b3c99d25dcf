#include "estimator/estimator.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>

#include <ceres/ceres.h>

#include "core/quaternion.h"
#include "core/units.h"
#include "estimator/ceres_solve.h"
#include "estimator/gyro_error_check.h"
#include "estimator/preintegration.h"
#include "estimator/trajectory_problem.h"
#include "estimator/uncertainty.h"
#include "manifold/so3_manifold.h"
#include "residuals/bias_random_walk_residual.h"
#include "residuals/camera_bearing_residual.h"
#include "residuals/diagonal_prior_residual.h"
#include "residuals/gravity_direction_residual.h"
#include "residuals/gyro_integration_cost.h"
#include "residuals/gyro_integration_residual.h"
#include "residuals/heading_gauge_residual.h"
#include "residuals/rotation_prior_residual.h"
#include "residuals/velocity_cost.h"
#include "residuals/velocity_residual.h"

namespace orientrack {
namespace {

using Clock = std::chrono::steady_clock;
using detail::CheckImu;
using detail::InitialNodes;
using detail::Prepare;
using detail::PreparedImu;
using detail::SolveWithCeres;
using detail::TrajectoryProblem;

// The seed report's projected gradient descent: q <- normalise(q - step * dcost/dq), Euclidean
// gradient on the four quaternion components, both terms, fixed step.
bool SolveWithPgd(const EstimatorOptions& options, TrajectoryProblem* problem,
                  EstimatorResult* result, std::string* error,
                  const ProgressCallback& on_iteration) {
  std::vector<double*> blocks = problem->NodeBlocks();
  ceres::Problem::EvaluateOptions evaluate;
  evaluate.parameter_blocks = blocks;
  std::vector<double> gradient;
  double cost = 0.0;
  const auto start = Clock::now();
  problem->problem().Evaluate(evaluate, &cost, nullptr, &gradient, nullptr);
  result->initial_cost = cost;
  for (int iteration = 1; iteration <= options.solver.pgd_iterations; ++iteration) {
    if (IsCancelled(options.solver.cancelled)) {
      *error = "interrupted";
      return false;
    }
    for (size_t k = 0; k < blocks.size(); ++k) {
      Eigen::Map<Eigen::Vector4d> q(blocks[k]);
      q -= options.solver.pgd_step * Eigen::Map<const Eigen::Vector4d>(&gradient[4 * k]);
      const double norm = q.norm();
      if (!(norm > 0) || !std::isfinite(norm)) {
        *error = "pgd diverged at iteration " + std::to_string(iteration) + " (step too large?)";
        return false;
      }
      q /= norm;
    }
    problem->problem().Evaluate(evaluate, &cost, nullptr, &gradient, nullptr);
    result->iteration_costs.push_back(cost);
    result->iteration_time_s.push_back(std::chrono::duration<double>(Clock::now() - start).count());
    if (on_iteration) on_iteration(iteration, cost);
  }
  result->final_cost = cost;
  result->iterations = options.solver.pgd_iterations;
  result->termination = "fixed iteration count";
  return true;
}

}  // namespace

bool EstimateTrajectory(const ImuRecording& imu, const EstimatorOptions& options_in,
                        EstimatorResult* result, std::string* error,
                        const ProgressCallback& on_iteration) {
  if (!options_in.IsValid(error)) return false;
  if (!CheckImu(imu, error)) return false;
  if (options_in.solver.compute_uncertainty && options_in.solver.backend != Backend::kCeresLm &&
      options_in.solver.backend != Backend::kCeresDogleg) {
    *error = std::string("the uncertainty needs a Ceres back-end (backend ") +
             BackendName(options_in.solver.backend) + " solves no least-squares problem)";
    return false;
  }
  EstimatorOptions options = options_in;
  if (options.model.cost_model == CostModel::kReport) options.model.node_spacing_s = 0.0;
  const auto start = Clock::now();
  *result = EstimatorResult();
  result->backend = BackendName(options.solver.backend);
  result->cost_model = CostModelName(options.model.cost_model);

  PreparedImu prepared;
  Prepare(imu, options, &prepared);
  const ImuRecording& data = *prepared.data;
  const std::vector<NodeSegment>& nodes = prepared.nodes;
  const std::vector<RestPeriod>& rests = prepared.rests;
  const int num_knots = prepared.num_knots;
  result->gyro_dropouts = prepared.num_dropouts;
  result->blind_intervals_s = prepared.blind_intervals_s;
  result->nodes = nodes.size();
  result->rest_periods = rests.size();
  result->bias_knot_spacing_s = options.model.bias_knot_spacing_s;

  const bool gyro_only = options.solver.backend == Backend::kGyro;
  // The seed started from gyro integration; the other back-ends from a complementary filter.
  const bool init_with_accel = !gyro_only && options.model.cost_model == CostModel::kWeighted;
  const std::vector<Eigen::Quaterniond> q_init = InitialNodes(nodes, init_with_accel);
  TrajectoryProblem problem(options, nodes, rests, data, num_knots, q_init,
                            /*use_manifold=*/options.solver.backend != Backend::kPgd);
  result->iteration_costs.push_back(problem.Cost());
  result->iteration_time_s.push_back(0.0);
  result->initial_cost = result->final_cost = result->iteration_costs.front();

  bool ok = true;
  switch (options.solver.backend) {
    case Backend::kCeresLm:
    case Backend::kCeresDogleg:
      ok = SolveWithCeres(options, &problem, result, error, on_iteration);
      break;
    case Backend::kPgd:
      ok = SolveWithPgd(options, &problem, result, error, on_iteration);
      break;
    case Backend::kGyro:
      result->termination = "no solve (gyro integration)";
      break;
  }
  if (!ok) return false;
  result->gyro_bias_knots_rad_s = problem.bias();
  result->gyro_error_matrix = problem.GyroErrorMatrix();
  result->gyro_error_theta = problem.GyroErrorTheta();
  result->accel_bias_g = problem.AccelError().head<3>();
  result->accel_scale_error = problem.AccelError().tail<3>();
  result->trajectory =
      InterpolateSamples(data, nodes, problem.Nodes(), problem.bias(), result->gyro_error_matrix);
  GyroErrorModelReport& model = result->gyro_error_model;
  const bool ceres_backend =
      options.solver.backend == Backend::kCeresLm || options.solver.backend == Backend::kCeresDogleg;
  double* theta_block = problem.errors().gyro_theta().data();
  const bool theta_free = ceres_backend && problem.problem().HasParameterBlock(theta_block) &&
                          !problem.problem().IsParameterBlockConstant(theta_block);
  for (int k = 0; k < 9; ++k) {
    model.fitted_entries += theta_free && problem.errors().gyro_sigma()[k] > 0;
  }
  if (theta_free) {
    model.model = "fitted";
    model.reason = "the log's own fit (no check asked for)";
  } else if (options.model.cost_model == CostModel::kWeighted && !problem.GyroErrorTheta().isZero(0.0)) {
    model.model = "fixed";
    model.reason = "held at the given device calibration";
  } else {
    model.reason = "no gyro error terms";
  }
  if (theta_free && options.model.gyro_error_check_mean.size() == 9 &&
      options.model.gyro_error_check_chi2 > 0) {
    Eigen::Matrix<double, 9, 9> covariance;
    if (!detail::ComputeGyroErrorCovariance(&problem, &covariance, error)) return false;
    const Eigen::Matrix<double, 9, 1> device_theta(options.model.gyro_error_check_mean.data());
    const detail::GyroErrorCheck check =
        detail::CheckGyroErrorFit(problem.GyroErrorTheta(), device_theta, covariance,
                                  options.model.gyro_error_check_chi2,
                                  options.model.gyro_error_check_hold_all);
    model.checked = true;
    model.deviation_chi2 = check.chi2;
    model.threshold_chi2 = options.model.gyro_error_check_chi2;
    std::ostringstream reason;
    reason << "the log's fit is " << model.deviation_chi2 << " (chi2, " << check.entries.size()
           << " entries) from the device's gyro errors";
    if (!check.held.empty()) {
      // Solved again: the held entries at the device's, the others with the fit's own priors.
      EstimatorOptions device = options_in;
      Eigen::Matrix<double, 9, 1> mean = Eigen::Matrix<double, 9, 1>::Zero();
      if (options.model.gyro_error_prior_mean.size() == 9) {
        mean = Eigen::Matrix<double, 9, 1>(options.model.gyro_error_prior_mean.data());
      }
      Eigen::Matrix<double, 9, 1> sigma = problem.errors().gyro_sigma();
      const bool all_held = check.held.size() == check.entries.size();
      if (all_held) {  // the whole of theta at the device's: a constant block
        mean = device_theta;
        sigma.setZero();
      }
      for (int k : check.held) {
        mean[k] = device_theta[k];
        sigma[k] = 0.0;
      }
      device.model.gyro_error_prior_mean.assign(mean.data(), mean.data() + 9);
      device.model.gyro_error_prior_sigma.assign(sigma.data(), sigma.data() + 9);
      device.model.gyro_error_check_mean.clear();
      reason << ", above " << model.threshold_chi2
             << ": its data pull further than they can support, so ";
      if (all_held) {
        reason << "theta is held at the device's";
      } else {
        reason << "theta";
        for (size_t h = 0; h < check.held.size(); ++h) {
          reason << (h == 0 ? "[" : ", ") << check.held[h];
        }
        reason << "] (chi2 " << check.chi2_held << ") " << (check.held.size() == 1 ? "is" : "are")
               << " held at the device's and the rest fitted (chi2 " << check.chi2_rest << ")";
      }
      const double first_solve_s = std::chrono::duration<double>(Clock::now() - start).count();
      GyroErrorModelReport report = model;
      report.model = all_held ? "device" : "partial";
      report.held_entries = check.held;
      report.fitted_entries -= static_cast<int>(check.held.size());
      report.tilt_from_fit = options.model.gyro_error_check_tilt_from_fit;
      if (report.tilt_from_fit) {
        reason << "; the tilt is the fit's (the accelerometer measures it), the heading the "
                  "re-solve's";
      }
      report.reason = reason.str();
      const Trajectory fitted = std::move(result->trajectory);
      if (!EstimateTrajectory(imu, device, result, error, on_iteration)) return false;
      if (report.tilt_from_fit &&
          !detail::CombineTiltAndHeading(fitted, result->trajectory, &result->trajectory, error)) {
        return false;
      }
      result->gyro_error_model = report;
      result->solve_time_s += first_solve_s;
      return true;
    }
    reason << ", within " << model.threshold_chi2 << ": the fit is kept";
    model.reason = reason.str();
  }
  if (options.solver.compute_uncertainty) {
    const auto covariance_start = Clock::now();
    detail::NodeUncertainty uncertainty;
    if (!detail::ComputeNodeUncertainty(&problem, &uncertainty, error,
                                        options.model.gyro_error_held_sigma)) {
      return false;
    }
    detail::SampleSigmas(data, nodes, uncertainty, &result->tilt_sigma_rad,
                         &result->heading_sigma_rad);
    for (double& sigma : result->tilt_sigma_rad) sigma *= options.model.tilt_sigma_scale;
    for (double& sigma : result->heading_sigma_rad) sigma *= options.model.heading_sigma_scale;
    result->trajectory.tilt_sigma_rad = result->tilt_sigma_rad;
    result->trajectory.heading_sigma_rad = result->heading_sigma_rad;
    result->gyro_error_covariance = uncertainty.gyro_error_covariance;
    result->uncertainty_time_s =
        std::chrono::duration<double>(Clock::now() - covariance_start).count();
  }
  result->solve_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  return true;
}

}  // namespace orientrack
