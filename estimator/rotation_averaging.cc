#include "estimator/rotation_averaging.h"

#include <cmath>
#include <sstream>

#include <ceres/ceres.h>

#include "manifold/so3_manifold.h"
#include "residuals/relative_rotation_residual.h"
#include "residuals/rig_relative_rotation_residual.h"
#include "residuals/rotation_prior_residual.h"

namespace orientrack {

bool RotationAveragingOptions::IsValid(std::string* error) const {
  auto fail = [error](const char* field, double value, const char* rule) {
    std::ostringstream message;
    message << "RotationAveragingOptions::" << field << " = " << value << ": " << rule;
    *error = message.str();
    return false;
  };
  if (!(prior_sigma_rad > 0) || !std::isfinite(prior_sigma_rad)) {
    return fail("prior_sigma_rad", prior_sigma_rad, "must be > 0");
  }
  if (!(robust_sigmas > 0) || !std::isfinite(robust_sigmas)) {
    return fail("robust_sigmas", robust_sigmas, "must be > 0");
  }
  if (!(rig_prior_sigma_rad > 0) || !std::isfinite(rig_prior_sigma_rad)) {
    return fail("rig_prior_sigma_rad", rig_prior_sigma_rad, "must be > 0");
  }
  if (max_num_iterations < 1) return fail("max_num_iterations", max_num_iterations, "must be > 0");
  if (num_threads < 1) return fail("num_threads", num_threads, "must be > 0");
  return true;
}

bool AverageRotations(const QuaternionVector& q_world_frame_prior,
                      const std::vector<RelativeRotation>& relative,
                      const RotationAveragingOptions& options, QuaternionVector* q_world_frame,
                      std::string* error, Eigen::Quaterniond* q_rig) {
  if (!options.IsValid(error)) return false;
  const int n = static_cast<int>(q_world_frame_prior.size());
  for (int j = 0; j < n; ++j) {
    if (!q_world_frame_prior[j].coeffs().allFinite() ||
        !(q_world_frame_prior[j].norm() > 0.5)) {
      *error = "rotation averaging: prior " + std::to_string(j) + " is not a unit quaternion";
      return false;
    }
  }
  for (size_t m = 0; m < relative.size(); ++m) {
    const RelativeRotation& r = relative[m];
    if (r.a < 0 || r.a >= n || r.b < 0 || r.b >= n || r.a == r.b ||
        !r.q_a_b.coeffs().allFinite() || !(r.q_a_b.norm() > 0.5) || !(r.sigma_rad > 0) ||
        !std::isfinite(r.sigma_rad)) {
      *error = "rotation averaging: measurement " + std::to_string(m) +
               ": index out of range, a == b, or not a unit rotation with a positive sigma";
      return false;
    }
    if (r.through_rig &&
        (q_rig == nullptr || !q_rig->coeffs().allFinite() || !(q_rig->norm() > 0.5))) {
      *error = "rotation averaging: measurement " + std::to_string(m) +
               " is through the rig, but no unit rig rotation was given";
      return false;
    }
  }
  // Parameter blocks in Eigen's xyzw order (core/quaternion.h).
  QuaternionVector q(n);
  for (int j = 0; j < n; ++j) q[j] = q_world_frame_prior[j].normalized();
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  RightQuaternionManifold manifold;
  for (int j = 0; j < n; ++j) {
    problem.AddParameterBlock(q[j].coeffs().data(), 4, &manifold);
    problem.AddResidualBlock(RotationPriorResidual::Create(q[j], 1.0 / options.prior_sigma_rad),
                             nullptr, q[j].coeffs().data());
  }
  Eigen::Quaterniond rig = q_rig != nullptr ? q_rig->normalized() : Eigen::Quaterniond::Identity();
  for (const RelativeRotation& r : relative) {
    ceres::LossFunction* loss =
        r.robust ? new ceres::CauchyLoss(options.robust_sigmas) : nullptr;
    if (!r.through_rig) {
      problem.AddResidualBlock(
          RelativeRotationResidual::Create(r.q_a_b.normalized(), 1.0 / r.sigma_rad), loss,
          q[r.a].coeffs().data(), q[r.b].coeffs().data());
      continue;
    }
    if (!problem.HasParameterBlock(rig.coeffs().data())) {
      problem.AddParameterBlock(rig.coeffs().data(), 4, &manifold);
      problem.AddResidualBlock(RotationPriorResidual::Create(rig, 1.0 / options.rig_prior_sigma_rad),
                               nullptr, rig.coeffs().data());
    }
    problem.AddResidualBlock(
        RigRelativeRotationResidual::Create(r.q_a_b.normalized(), 1.0 / r.sigma_rad), loss,
        q[r.a].coeffs().data(), q[r.b].coeffs().data(), rig.coeffs().data());
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver_options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  solver_options.max_num_iterations = options.max_num_iterations;
  solver_options.num_threads = options.num_threads;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (summary.termination_type == ceres::FAILURE || !summary.IsSolutionUsable()) {
    *error = "rotation averaging: solver failed: " + summary.message;
    return false;
  }
  q_world_frame->assign(q.begin(), q.end());
  if (q_rig != nullptr) *q_rig = rig.normalized();
  for (Eigen::Quaterniond& x : *q_world_frame) x.normalize();
  return true;
}

}  // namespace orientrack
