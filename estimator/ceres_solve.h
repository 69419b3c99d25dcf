// The Ceres solve of a TrajectoryProblem, shared by the IMU-only estimator and the
// visual-inertial problem: Levenberg-Marquardt or dogleg, the solver's iterations recorded (and
// reported to a progress callback), cancellation, and the orientation-tolerance stop.
#ifndef ORIENTRACK_ESTIMATOR_CERES_SOLVE_H_
#define ORIENTRACK_ESTIMATOR_CERES_SOLVE_H_

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <ceres/ceres.h>

#include "estimator/estimator.h"
#include "estimator/trajectory_problem.h"

namespace orientrack::detail {

// Track directions (the camera terms' landmarks) eliminated first: the reduced system is solved
// by conjugate gradients (ITERATIVE_SCHUR, SCHUR_JACOBI), at most max_cg_iterations per step.
struct LandmarkElimination {
  std::shared_ptr<ceres::ParameterBlockOrdering> ordering;  // null: no landmarks
  int max_cg_iterations = 500;                               // Ceres' default
};

// Solves `problem` with options.solver; *result gets the costs, iterations and termination.
// `landmarks.ordering`: when given, the Schur complement eliminates its group 0 first (track
// directions; iterative Schur); else sparse normal Cholesky. The orientation-tolerance stop
// (options.solver.orientation_tolerance_rad) watches the nodes, `watched_quaternions` and each of
// `watched_scalars` against its own tolerance. False with *error when the solver fails or is
// interrupted ("interrupted").
[[nodiscard]] bool SolveWithCeres(
    const EstimatorOptions& options, TrajectoryProblem* problem, EstimatorResult* result,
    std::string* error, const ProgressCallback& on_iteration,
    const LandmarkElimination& landmarks = {},
    const std::vector<double*>& watched_quaternions = {},
    const std::vector<std::pair<double*, double>>& watched_scalars = {});

}  // namespace orientrack::detail

#endif  // ORIENTRACK_ESTIMATOR_CERES_SOLVE_H_
