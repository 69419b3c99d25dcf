#include "estimator/ceres_solve.h"

#include <algorithm>
#include <memory>
#include <sstream>

#include "core/quaternion.h"

namespace orientrack::detail {
namespace {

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

}  // namespace

bool SolveWithCeres(const EstimatorOptions& options, TrajectoryProblem* problem,
                    EstimatorResult* result, std::string* error,
                    const ProgressCallback& on_iteration,
                    const LandmarkElimination& landmarks,
                    const std::vector<double*>& watched_quaternions,
                    const std::vector<std::pair<double*, double>>& watched_scalars) {
  ceres::Solver::Options solver_options;
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type =
      options.solver.backend == Backend::kCeresDogleg ? ceres::DOGLEG : ceres::LEVENBERG_MARQUARDT;
  solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  // The normal equations are nearly banded (a chain of nodes plus a few global blocks): Eigen's
  // simplicial Cholesky solves them in about half the time CHOLMOD's supernodal one takes here
  // (measured on BROAD trial 18: 1.9 vs 4.6 ms per iteration).
  solver_options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  if (landmarks.ordering) {
    // Track directions eliminated first; the reduced system couples every pair of frames that
    // share a track (loops make it dense), so it is solved by conjugate gradients rather than
    // factorised. Measured on course recording 1 with 555 frames (loaded 2-core machine): joint
    // solve 8.8 s with ITERATIVE_SCHUR + SCHUR_JACOBI, 25 s with SPARSE_NORMAL_CHOLESKY, 57 s
    // with SPARSE_SCHUR; camera error 0.059 / 0.047 / 0.047 deg.
    solver_options.linear_solver_type = ceres::ITERATIVE_SCHUR;
    solver_options.preconditioner_type = ceres::SCHUR_JACOBI;
    solver_options.linear_solver_ordering = landmarks.ordering;
    solver_options.max_linear_solver_iterations = landmarks.max_cg_iterations;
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

}  // namespace orientrack::detail
