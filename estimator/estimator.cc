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
#include "estimator/camera_anchor.h"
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
using detail::TrajectoryProblem;

class RecordingCallback final : public ceres::IterationCallback {
 public:
  RecordingCallback(EstimatorResult* result, const ProgressCallback& on_iteration,
                    const CancelledCallback& cancelled)
      : result_(result), on_iteration_(on_iteration), cancelled_(cancelled) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (summary.iteration > 0) {
      result_->iteration_costs.push_back(summary.cost);
      result_->iteration_time_s.push_back(summary.cumulative_time_in_seconds);
      if (on_iteration_) on_iteration_(summary.iteration, summary.cost);
    }
    return IsCancelled(cancelled_) ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }

 private:
  EstimatorResult* result_;
  const ProgressCallback& on_iteration_;
  const CancelledCallback& cancelled_;
};

// Ends the solve once the last successful step turned no node by more than `tolerance_rad`,
// counting only steps not cut short by the trust region: one that follows a rejected step was
// taken inside a shrunken region and may be small without being converged. Needs
// Solver::Options::update_state_every_iteration (the blocks then hold each accepted iterate).
class OrientationToleranceCallback final : public ceres::IterationCallback {
 public:
  // scalars: further blocks of size 1 with their own tolerance (e.g. a time offset [s]).
  OrientationToleranceCallback(std::vector<double*> blocks, double tolerance_rad,
                               std::vector<std::pair<double*, double>> scalars = {})
      : blocks_(std::move(blocks)), tolerance_rad_(tolerance_rad), scalars_(std::move(scalars)) {
    Save();
  }
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (summary.iteration == 0) return ceres::SOLVER_CONTINUE;
    if (!summary.step_is_successful) {
      rejected_since_last_step_ = true;
      return ceres::SOLVER_CONTINUE;
    }
    double largest_turn_rad = 0.0;
    for (size_t k = 0; k < blocks_.size(); ++k) {
      const Eigen::Map<const Eigen::Quaterniond> current(blocks_[k]);
      largest_turn_rad = std::max(largest_turn_rad, AngleBetween(previous_[k], current));
    }
    bool scalars_settled = true;
    for (size_t k = 0; k < scalars_.size(); ++k) {
      scalars_settled = scalars_settled &&
                        std::abs(*scalars_[k].first - previous_scalars_[k]) < scalars_[k].second;
    }
    Save();
    const bool full_step = !rejected_since_last_step_;
    rejected_since_last_step_ = false;
    return full_step && largest_turn_rad < tolerance_rad_ && scalars_settled
               ? ceres::SOLVER_TERMINATE_SUCCESSFULLY
               : ceres::SOLVER_CONTINUE;
  }

 private:
  void Save() {
    previous_.resize(blocks_.size());
    for (size_t k = 0; k < blocks_.size(); ++k) {
      previous_[k] = Eigen::Map<const Eigen::Quaterniond>(blocks_[k]);
    }
    previous_scalars_.resize(scalars_.size());
    for (size_t k = 0; k < scalars_.size(); ++k) previous_scalars_[k] = *scalars_[k].first;
  }

  const std::vector<double*> blocks_;
  const double tolerance_rad_;
  const std::vector<std::pair<double*, double>> scalars_;
  std::vector<Eigen::Quaterniond> previous_;
  std::vector<double> previous_scalars_;
  bool rejected_since_last_step_ = false;
};

// The camera solves stop (with the orientation tolerance) only once the time offset moves less
// than this per step [s].
constexpr double kTimeOffsetToleranceS = 1e-4;

// `landmark_ordering`: when given, the Schur complement eliminates its group 0 first
// (SPARSE_SCHUR); else sparse normal Cholesky.
bool SolveWithCeres(const EstimatorOptions& options, TrajectoryProblem* problem,
                    EstimatorResult* result, std::string* error,
                    const ProgressCallback& on_iteration,
                    std::shared_ptr<ceres::ParameterBlockOrdering> landmark_ordering = nullptr,
                    const std::vector<double*>& watched_quaternions = {},
                    const std::vector<std::pair<double*, double>>& watched_scalars = {}) {
  ceres::Solver::Options solver_options;
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type =
      options.solver.backend == Backend::kCeresDogleg ? ceres::DOGLEG : ceres::LEVENBERG_MARQUARDT;
  solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  // The normal equations are nearly banded (a chain of nodes plus a few global blocks): Eigen's
  // simplicial Cholesky solves them in about half the time CHOLMOD's supernodal one takes here
  // (measured on BROAD trial 18: 1.9 vs 4.6 ms per iteration).
  solver_options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  if (landmark_ordering) {
    // Track directions eliminated first; the reduced system couples every pair of frames that
    // share a track (loops make it dense), so it is solved by conjugate gradients rather than
    // factorised. Measured on course recording 1 with 555 frames (loaded 2-core machine): joint
    // solve 8.8 s with ITERATIVE_SCHUR + SCHUR_JACOBI, 25 s with SPARSE_NORMAL_CHOLESKY, 57 s
    // with SPARSE_SCHUR; camera error 0.059 / 0.047 / 0.047 deg.
    solver_options.linear_solver_type = ceres::ITERATIVE_SCHUR;
    solver_options.preconditioner_type = ceres::SCHUR_JACOBI;
    solver_options.linear_solver_ordering = landmark_ordering;
  }
  solver_options.max_num_iterations = options.solver.max_num_iterations;
  solver_options.initial_trust_region_radius = options.solver.initial_trust_region_radius;
  solver_options.max_trust_region_radius = std::max(1e16, options.solver.initial_trust_region_radius);
  solver_options.function_tolerance = options.solver.function_tolerance;
  solver_options.gradient_tolerance = 1e-12;
  solver_options.parameter_tolerance = 1e-10;
  solver_options.num_threads = options.solver.num_threads;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  RecordingCallback callback(result, on_iteration, options.solver.cancelled);
  solver_options.callbacks.push_back(&callback);
  std::unique_ptr<OrientationToleranceCallback> orientation_tolerance;
  if (options.solver.orientation_tolerance_rad > 0) {
    std::vector<double*> blocks = problem->NodeBlocks();
    blocks.insert(blocks.end(), watched_quaternions.begin(), watched_quaternions.end());
    orientation_tolerance = std::make_unique<OrientationToleranceCallback>(
        std::move(blocks), options.solver.orientation_tolerance_rad, watched_scalars);
    solver_options.update_state_every_iteration = true;
    solver_options.callbacks.push_back(orientation_tolerance.get());
  }
  std::string options_error;
  if (!solver_options.IsValid(&options_error)) {
    *error = "ceres: " + options_error;
    return false;
  }
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem->problem(), &summary);
  result->initial_cost = summary.initial_cost;
  result->final_cost = summary.final_cost;
  result->iterations = static_cast<int>(summary.iterations.size()) - 1;
  result->hit_iteration_limit = summary.termination_type == ceres::NO_CONVERGENCE;
  if (summary.termination_type == ceres::USER_SUCCESS) {
    std::ostringstream reason;
    reason << "CONVERGENCE (no node turned by more than " << options.solver.orientation_tolerance_rad
           << " rad in the last step)";
    result->termination = reason.str();
  } else {
    result->termination = std::string(ceres::TerminationTypeToString(summary.termination_type)) +
                          " (" + summary.message + ")";
  }
  if (summary.termination_type == ceres::USER_FAILURE) {
    *error = "interrupted";
    return false;
  }
  if (summary.termination_type == ceres::FAILURE) {
    *error = "solver failed: " + summary.message;
    return false;
  }
  return true;
}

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
    std::vector<int> entries;
    for (int k = 0; k < 9; ++k) {
      if (covariance(k, k) > 0) entries.push_back(k);
    }
    const int m = static_cast<int>(entries.size());
    Eigen::MatrixXd c(m, m);
    Eigen::VectorXd d(m);
    for (int a = 0; a < m; ++a) {
      d[a] = problem.GyroErrorTheta()[entries[a]] - options.model.gyro_error_check_mean[entries[a]];
      for (int b = 0; b < m; ++b) c(a, b) = covariance(entries[a], entries[b]);
    }
    model.checked = true;
    model.deviation_chi2 = m > 0 ? d.dot(c.ldlt().solve(d)) : 0.0;
    model.threshold_chi2 = options.model.gyro_error_check_chi2;
    std::ostringstream reason;
    reason << "the log's fit is " << model.deviation_chi2 << " (chi2, " << m
           << " entries) from the device's gyro errors";
    if (model.deviation_chi2 > model.threshold_chi2) {
      reason << ", above " << model.threshold_chi2
             << ": its data pull further than they can support, so theta is held at the device's";
      EstimatorOptions device = options_in;
      device.model.gyro_error_prior_mean = options.model.gyro_error_check_mean;
      device.model.gyro_error_prior_sigma.assign(9, 0.0);
      device.model.gyro_error_check_mean.clear();
      const double first_solve_s = std::chrono::duration<double>(Clock::now() - start).count();
      const GyroErrorModelReport report = model;
      if (!EstimateTrajectory(imu, device, result, error, on_iteration)) return false;
      result->gyro_error_model = report;
      result->gyro_error_model.model = "device";
      result->gyro_error_model.reason = reason.str();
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

namespace {

bool CheckCameraTracks(const CameraTracks& tracks, std::string* error) {
  const size_t num_frames = tracks.frame_timestamp_s.size();
  for (size_t j = 0; j < num_frames; ++j) {
    if (!std::isfinite(tracks.frame_timestamp_s[j])) {
      *error = "camera tracks: frame " + std::to_string(j) + ": timestamp is not finite";
      return false;
    }
  }
  if (!(tracks.bearing_sigma_rad > 0) || !std::isfinite(tracks.bearing_sigma_rad)) {
    *error = "camera tracks: bearing_sigma_rad must be > 0";
    return false;
  }
  for (size_t i = 0; i < tracks.observations.size(); ++i) {
    const TrackObservation& o = tracks.observations[i];
    if (o.frame < 0 || static_cast<size_t>(o.frame) >= num_frames || o.track < 0 ||
        o.track >= tracks.num_tracks || !o.bearing_camera.allFinite() ||
        !(o.bearing_camera.norm() > 0.5)) {
      *error = "camera tracks: observation " + std::to_string(i) +
               ": frame or track index out of range, or not a unit bearing";
      return false;
    }
  }
  return true;
}

// The camera's unknowns between relinearisations; Ceres blocks point into it.
struct CameraState {
  std::array<double, 4> q_body_camera{0, 0, 0, 1};  // xyzw
  double time_offset_s = 0.0;
  std::vector<std::array<double, 3>> landmarks;
  std::vector<uint8_t> observation_active;
};

Eigen::Quaterniond QuaternionOf(const std::array<double, 4>& xyzw) {
  return Eigen::Map<const Eigen::Quaterniond>(xyzw.data()).normalized();
}

// Anchors of every frame at the current time offset, bias and gyro errors; -1 where the capture
// instant is outside the node span.
struct FrameAnchors {
  std::vector<long> node;
  std::vector<CameraFrameAnchor> anchor;
};

FrameAnchors AnchorFrames(const ImuRecording& data, const std::vector<NodeSegment>& nodes,
                          const std::vector<Eigen::Vector3d>& bias, const Eigen::Matrix3d& m,
                          const CameraTracks& tracks, double time_offset_s) {
  FrameAnchors out;
  const size_t num_frames = tracks.frame_timestamp_s.size();
  out.node.assign(num_frames, -1);
  out.anchor.resize(num_frames);
  for (size_t j = 0; j < num_frames; ++j) {
    size_t k = 0;
    if (AnchorAt(data, nodes, bias, m, tracks.frame_timestamp_s[j] - time_offset_s, &k,
                 &out.anchor[j])) {
      out.node[j] = static_cast<long>(k);
      out.anchor[j].dt0_s = time_offset_s;
    }
  }
  return out;
}

}  // namespace

bool CameraRigOptions::IsValid(std::string* error) const {
  auto fail = [error](const char* field, double value, const char* rule) {
    std::ostringstream message;
    message << "CameraRigOptions::" << field << " = " << value << ": " << rule;
    *error = message.str();
    return false;
  };
  if (!camera_rotation_prior_rad.allFinite() || !(camera_rotation_prior_rad.norm() < kPi)) {
    return fail("camera_rotation_prior_rad", camera_rotation_prior_rad.norm(),
                "must be finite with an angle below 180 deg");
  }
  if (!(camera_rotation_sigma_rad > 0) || !std::isfinite(camera_rotation_sigma_rad)) {
    return fail("camera_rotation_sigma_rad", camera_rotation_sigma_rad, "must be > 0");
  }
  if (!(time_offset_sigma_s > 0) || !std::isfinite(time_offset_sigma_s)) {
    return fail("time_offset_sigma_s", time_offset_sigma_s, "must be > 0");
  }
  if (initial_camera_rotation_rad &&
      (!initial_camera_rotation_rad->allFinite() || !(initial_camera_rotation_rad->norm() < kPi))) {
    return fail("initial_camera_rotation_rad", initial_camera_rotation_rad->norm(),
                "must be finite with an angle below 180 deg");
  }
  if (!(std::abs(time_offset_prior_s) <= 10.0)) {
    return fail("time_offset_prior_s", time_offset_prior_s, "must be finite, within 10 s");
  }
  if (initial_time_offset_s && !std::isfinite(*initial_time_offset_s)) {
    return fail("initial_time_offset_s", *initial_time_offset_s, "must be finite");
  }
  if (!(robust_loss_sigmas > 0) || !std::isfinite(robust_loss_sigmas)) {
    return fail("robust_loss_sigmas", robust_loss_sigmas, "must be > 0");
  }
  if (!(outlier_sigmas > 0) || !std::isfinite(outlier_sigmas)) {
    return fail("outlier_sigmas", outlier_sigmas, "must be > 0");
  }
  if (relinearisations < 1 || relinearisations > 10) {
    return fail("relinearisations", relinearisations, "must be in [1, 10]");
  }
  if (!(time_offset_convergence_s > 0) || !std::isfinite(time_offset_convergence_s)) {
    return fail("time_offset_convergence_s", time_offset_convergence_s, "must be > 0");
  }
  if (!(refine_initial_trust_region_radius > 0) ||
      !std::isfinite(refine_initial_trust_region_radius)) {
    return fail("refine_initial_trust_region_radius", refine_initial_trust_region_radius,
                "must be > 0");
  }
  return true;
}

bool EstimateTrajectoryWithCamera(const ImuRecording& imu, const CameraTracks& tracks,
                                  const CameraRigOptions& rig, const EstimatorOptions& options_in,
                                  const EstimatorResult& imu_only, EstimatorResult* result,
                                  CameraSolution* camera, std::string* error,
                                  const ProgressCallback& on_iteration) {
  if (!options_in.IsValid(error) || !rig.IsValid(error)) return false;
  if (options_in.solver.backend != Backend::kCeresLm && options_in.solver.backend != Backend::kCeresDogleg) {
    *error = std::string("camera terms need a Ceres back-end (ceres_lm or ceres_dogleg), not ") +
             BackendName(options_in.solver.backend);
    return false;
  }
  if (options_in.model.cost_model != CostModel::kWeighted) {
    *error = "camera terms need the weighted cost";
    return false;
  }
  if (!CheckImu(imu, error) || !CheckCameraTracks(tracks, error)) return false;
  if (imu_only.trajectory.size() != imu.size()) {
    *error = "the IMU-only result does not belong to this recording";
    return false;
  }
  // The IMU-only solve's gyro error model carries over: a fit its check rejected stays held at
  // the device's here too (the check itself needs the IMU-only fit, so it is not repeated).
  EstimatorOptions options = options_in;
  if (imu_only.gyro_error_model.model == "device" && options.model.gyro_error_check_mean.size() == 9) {
    options.model.gyro_error_prior_mean = options.model.gyro_error_check_mean;
    options.model.gyro_error_prior_sigma.assign(9, 0.0);
  }
  options.model.gyro_error_check_mean.clear();
  const auto start = Clock::now();
  *result = EstimatorResult();
  *camera = CameraSolution();
  result->gyro_error_model = imu_only.gyro_error_model;
  result->backend = BackendName(options.solver.backend);
  result->cost_model = CostModelName(options.model.cost_model);

  // The capture instants become nodes (the camera orientation is then a node's, not the gyro
  // integrated across part of a segment, whose scale errors the vision would otherwise absorb);
  // re-made every round as the time offset moves.
  auto capture_samples = [&imu, &tracks](double time_offset_s) {
    std::vector<size_t> samples;
    const auto& t = imu.timestamp_s;
    for (const double t_frame : tracks.frame_timestamp_s) {
      const double t_capture = t_frame - time_offset_s;
      if (!(t_capture > t.front() && t_capture < t.back())) continue;
      const size_t after = static_cast<size_t>(std::lower_bound(t.begin(), t.end(), t_capture) -
                                               t.begin());
      samples.push_back(after > 0 && t_capture - t[after - 1] < t[after] - t_capture ? after - 1
                                                                                      : after);
    }
    return samples;
  };
  Trajectory body = imu_only.trajectory;  // the current estimate at every sample
  std::vector<Eigen::Vector3d> bias = imu_only.gyro_bias_knots_rad_s;
  Eigen::Matrix<double, 9, 1> theta = imu_only.gyro_error_theta;
  CameraState state;
  Eigen::Map<Eigen::Quaterniond>(state.q_body_camera.data()) =
      Exp<double>(rig.initial_camera_rotation_rad.value_or(rig.camera_rotation_prior_rad));
  state.time_offset_s = rig.StartTimeOffsetS();
  state.landmarks.assign(tracks.num_tracks, {0.0, 0.0, 0.0});
  state.observation_active.assign(tracks.observations.size(), 1);

  RightQuaternionManifold quaternion_manifold;
  ceres::SphereManifold<3> sphere_manifold;
  const double sqrt_info = 1.0 / tracks.bearing_sigma_rad;
  result->iteration_costs.clear();
  int iterations = 0;
  std::unique_ptr<PreparedImu> prepared;
  std::vector<Eigen::Quaterniond> q_nodes;
  for (int round = 0; round < rig.relinearisations; ++round) {
    prepared = std::make_unique<PreparedImu>();
    Prepare(imu, options, prepared.get(), capture_samples(state.time_offset_s));
    const ImuRecording& data = *prepared->data;
    const std::vector<NodeSegment>& nodes = prepared->nodes;
    result->gyro_dropouts = prepared->num_dropouts;
    result->blind_intervals_s = prepared->blind_intervals_s;
    result->nodes = nodes.size();
    result->rest_periods = prepared->rests.size();
    result->bias_knot_spacing_s = options.model.bias_knot_spacing_s;
    if (nodes.size() < 2) {
      *error = "camera terms need at least two trajectory nodes";
      return false;
    }
    q_nodes.assign(nodes.size(), Eigen::Quaterniond::Identity());
    for (size_t k = 0; k < nodes.size(); ++k) q_nodes[k] = body.q_world_body[nodes[k].begin];
    bias.resize(prepared->num_knots, bias.empty() ? Eigen::Vector3d::Zero() : bias.back());
    const FrameAnchors anchors = AnchorFrames(data, nodes, bias, GyroErrorMatrix(theta), tracks,
                                              state.time_offset_s);
    if (round == 0) {
      // Track directions from the IMU-only camera orientations: the mean world ray.
      std::vector<Eigen::Vector3d> sum(tracks.num_tracks, Eigen::Vector3d::Zero());
      const Eigen::Quaterniond q_bc = QuaternionOf(state.q_body_camera);
      for (const TrackObservation& o : tracks.observations) {
        const long k = anchors.node[o.frame];
        if (k < 0) continue;
        const Eigen::Quaterniond q_wc =
            BodyOrientationAt(anchors.anchor[o.frame], q_nodes[k], q_nodes[k + 1]) * q_bc;
        sum[o.track] += q_wc * o.bearing_camera.normalized();
      }
      for (int t = 0; t < tracks.num_tracks; ++t) {
        if (sum[t].norm() > 1e-9) {
          Eigen::Map<Eigen::Vector3d>(state.landmarks[t].data()) = sum[t].normalized();
        }
      }
    }
    // Tracks with at least two active observations in anchored frames.
    std::vector<int> count(tracks.num_tracks, 0);
    for (size_t i = 0; i < tracks.observations.size(); ++i) {
      const TrackObservation& o = tracks.observations[i];
      if (state.observation_active[i] && anchors.node[o.frame] >= 0) ++count[o.track];
    }
    TrajectoryProblem problem(options, nodes, prepared->rests, data, prepared->num_knots, q_nodes,
                              /*use_manifold=*/true);
    problem.WarmStart(bias, theta);
    ceres::Problem& p = problem.problem();
    const std::vector<double*> node_blocks = problem.NodeBlocks();
    p.AddParameterBlock(state.q_body_camera.data(), 4, &quaternion_manifold);
    p.AddResidualBlock(RotationPriorResidual::Create(Exp<double>(rig.camera_rotation_prior_rad),
                                                     1.0 / rig.camera_rotation_sigma_rad),
                       nullptr, state.q_body_camera.data());
    p.AddParameterBlock(&state.time_offset_s, 1);
    p.AddResidualBlock(
        DiagonalPriorResidual<1>::Create(Eigen::Matrix<double, 1, 1>(rig.time_offset_prior_s),
                                         Eigen::Matrix<double, 1, 1>(1.0 / rig.time_offset_sigma_s)),
        nullptr, &state.time_offset_s);
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    ceres::LossFunction* loss = new ceres::CauchyLoss(rig.robust_loss_sigmas);
    bool loss_used = false;
    for (size_t i = 0; i < tracks.observations.size(); ++i) {
      const TrackObservation& o = tracks.observations[i];
      const long k = anchors.node[o.frame];
      if (!state.observation_active[i] || k < 0 || count[o.track] < 2) continue;
      double* l = state.landmarks[o.track].data();
      if (!p.HasParameterBlock(l)) {
        p.AddParameterBlock(l, 3, &sphere_manifold);
        ordering->AddElementToGroup(l, 0);
      }
      p.AddResidualBlock(CameraBearingResidual::Create(anchors.anchor[o.frame], o.bearing_camera,
                                                       sqrt_info),
                         loss, node_blocks[k], node_blocks[k + 1], state.q_body_camera.data(),
                         &state.time_offset_s, l);
      loss_used = true;
    }
    if (!loss_used) {
      delete loss;
      ordering.reset();
    } else {
      std::vector<double*> all;
      p.GetParameterBlocks(&all);
      for (double* block : all) {
        if (!ordering->IsMember(block)) ordering->AddElementToGroup(block, 1);
      }
    }
    EstimatorResult round_result;
    round_result.iteration_costs.push_back(problem.Cost());
    if (round == 0) result->initial_cost = round_result.iteration_costs.front();
    EstimatorOptions round_options = options;
    if (round > 0 || rig.start_near_solution) {
      round_options.solver.initial_trust_region_radius =
          std::min(options.solver.initial_trust_region_radius, rig.refine_initial_trust_region_radius);
    }
    // The orientation-tolerance stop also waits for R_body_camera and the time offset, which
    // move while the nodes hardly do.
    if (!SolveWithCeres(round_options, &problem, &round_result, error, on_iteration, ordering,
                        {state.q_body_camera.data()},
                        {{&state.time_offset_s, kTimeOffsetToleranceS}})) {
      return false;
    }
    iterations += round_result.iterations;
    result->iteration_costs.insert(result->iteration_costs.end(),
                                   round_result.iteration_costs.begin(),
                                   round_result.iteration_costs.end());
    result->final_cost = round_result.final_cost;
    result->termination = round_result.termination;
    result->hit_iteration_limit = round_result.hit_iteration_limit;
    q_nodes = problem.Nodes();
    bias = problem.bias();
    theta = problem.GyroErrorTheta();
    body = InterpolateSamples(data, nodes, q_nodes, bias, GyroErrorMatrix(theta));
    result->accel_bias_g = problem.AccelError().head<3>();
    result->accel_scale_error = problem.AccelError().tail<3>();
    // Converged when this solve moved the time offset little from where its anchors were made;
    // at least two solves, so that outliers are dropped once.
    const double anchored_offset_s = camera->time_offset_history_s.empty()
                                         ? rig.StartTimeOffsetS()
                                         : camera->time_offset_history_s.back();
    camera->time_offset_history_s.push_back(state.time_offset_s);
    const bool last_round =
        round + 1 == rig.relinearisations ||
        (round > 0 && std::abs(state.time_offset_s - anchored_offset_s) <
                          rig.time_offset_convergence_s);
    if (last_round) {
      // The rig's uncertainty at the solution, with everything else marginalised.
      Eigen::MatrixXd covariance;
      std::string covariance_error;
      if (detail::ComputeBlockCovariance(&p, {state.q_body_camera.data(), &state.time_offset_s},
                                         &covariance, &covariance_error)) {
        camera->camera_rotation_sigma_rad = covariance.diagonal().head<3>().cwiseSqrt();
        camera->time_offset_sigma_s = std::sqrt(covariance(3, 3));
      }
    }

    // Bearing errors at the solution (same anchors: the model just solved); outliers leave.
    const Eigen::Quaterniond q_bc = QuaternionOf(state.q_body_camera);
    double sum_sq = 0.0;
    size_t used = 0, rejected = 0, tracks_used = 0;
    for (int t = 0; t < tracks.num_tracks; ++t) tracks_used += count[t] >= 2 ? 1 : 0;
    for (size_t i = 0; i < tracks.observations.size(); ++i) {
      const TrackObservation& o = tracks.observations[i];
      const long k = anchors.node[o.frame];
      if (!state.observation_active[i] || k < 0 || count[o.track] < 2) continue;
      // The residual as the solve saw it, shift included.
      const CameraFrameAnchor& a = anchors.anchor[o.frame];
      const double shift_s = state.time_offset_s - a.dt0_s;
      CameraFrameAnchor shifted = a;
      shifted.fraction = a.fraction - shift_s / a.duration_s;
      const Eigen::Quaterniond q_wb = BodyOrientationAt(shifted, q_nodes[k], q_nodes[k + 1]) *
                                      Exp<double>(-shift_s * a.rate_body_rad_s);
      const Eigen::Vector3d l = Eigen::Map<const Eigen::Vector3d>(state.landmarks[o.track].data());
      const Eigen::Vector3d predicted = ((q_wb * q_bc).conjugate() * l).normalized();
      const double angle_rad =
          std::atan2(predicted.cross(o.bearing_camera.normalized()).norm(),
                     predicted.dot(o.bearing_camera.normalized()));
      if (!last_round && angle_rad > rig.outlier_sigmas * tracks.bearing_sigma_rad) {
        state.observation_active[i] = 0;
        ++rejected;
        continue;
      }
      sum_sq += angle_rad * angle_rad;
      ++used;
    }
    camera->observations_rejected += rejected;
    camera->observations_used = used;
    camera->tracks_used = tracks_used;
    camera->bearing_rms_rad = used > 0 ? std::sqrt(sum_sq / static_cast<double>(used)) : 0.0;
    if (last_round) break;
  }
  result->iterations = iterations;

  const Eigen::Matrix3d m = GyroErrorMatrix(theta);
  result->gyro_bias_knots_rad_s = bias;
  result->gyro_error_matrix = m;
  result->gyro_error_theta = theta;
  const ImuRecording& data = *prepared->data;
  const std::vector<NodeSegment>& nodes = prepared->nodes;
  result->trajectory = body;

  camera->q_body_camera = QuaternionOf(state.q_body_camera);
  camera->time_offset_s = state.time_offset_s;
  const FrameAnchors anchors = AnchorFrames(data, nodes, bias, m, tracks, state.time_offset_s);
  for (size_t j = 0; j < tracks.frame_timestamp_s.size(); ++j) {
    const long k = anchors.node[j];
    if (k < 0) {
      camera->frames_outside_imu.push_back(static_cast<int>(j));
      continue;
    }
    camera->frames_used.push_back(static_cast<int>(j));
    camera->camera_trajectory.timestamp_s.push_back(tracks.frame_timestamp_s[j]);
    camera->camera_trajectory.q_world_body.push_back(
        BodyOrientationAt(anchors.anchor[j], q_nodes[k], q_nodes[k + 1]) * camera->q_body_camera);
  }
  result->solve_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  return true;
}

}  // namespace orientrack
