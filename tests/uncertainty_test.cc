#include "estimator/uncertainty.h"

#include <ceres/ceres.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "core/quaternion.h"
#include "estimator/estimator.h"
#include "estimator/preintegration.h"
#include "estimator/trajectory_problem.h"

namespace orientrack {
namespace {

using ::testing::HasSubstr;

// 100 Hz, 30 s of turning about all axes; the gyro with a 1 % scale error on x and noise.
ImuRecording MakeRecording() {
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  ImuRecording imu;
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (int i = 0; i < 3000; ++i) {
    const double t = 0.01 * i;
    Eigen::Vector3d rate = Eigen::Vector3d::Zero();
    if (t > 1.0) rate = Eigen::Vector3d(0.8 * std::sin(0.7 * t), 0.6 * std::cos(0.4 * t), 0.5);
    q = (q * Exp<double>(rate * 0.01)).normalized();
    imu.timestamp_s.push_back(t);
    imu.gyro_rad_s.push_back(Eigen::Vector3d(1.01 * rate.x(), rate.y(), rate.z()) +
                             0.002 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
    imu.accel_g.push_back(q.conjugate() * Eigen::Vector3d::UnitZ() +
                          0.003 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
  }
  imu.source = "synthetic";
  return imu;
}

TEST(NodeUncertainty, SelectedInversionMatchesCeresCovariance) {
  const ImuRecording imu = MakeRecording();
  EstimatorOptions options;
  options.model.gyro_scale_prior_sigma = 0.01;
  options.model.gyro_misalignment_prior_sigma_rad = 0.0;  // a partly held theta block
  detail::PreparedImu prepared;
  detail::Prepare(imu, options, &prepared);
  detail::TrajectoryProblem problem(options, prepared.nodes, prepared.rests, *prepared.data,
                                    prepared.num_knots, detail::InitialNodes(prepared.nodes, true),
                                    true);
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem.problem(), &summary);
  ASSERT_TRUE(summary.IsSolutionUsable());

  detail::NodeUncertainty ours;
  std::string error;
  ASSERT_TRUE(detail::ComputeNodeUncertainty(&problem, &ours, &error)) << error;
  Eigen::Matrix<double, 9, 9> theta_only;
  ASSERT_TRUE(detail::ComputeGyroErrorCovariance(&problem, &theta_only, &error)) << error;

  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::SPARSE_QR;
  ceres::Covariance covariance(covariance_options);
  std::vector<std::pair<const double*, const double*>> pairs;
  const std::vector<double*> blocks = problem.NodeBlocks();
  double* theta = problem.errors().gyro_theta().data();
  for (double* block : blocks) pairs.emplace_back(block, block);
  pairs.emplace_back(theta, theta);
  ASSERT_TRUE(covariance.Compute(pairs, &problem.problem()));
  const std::vector<Eigen::Quaterniond> nodes = problem.Nodes();
  ASSERT_EQ(ours.covariance_world.size(), blocks.size());
  for (size_t k = 0; k < blocks.size(); ++k) {
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> tangent;
    ASSERT_TRUE(covariance.GetCovarianceBlockInTangentSpace(blocks[k], blocks[k], tangent.data()));
    const Eigen::Matrix3d r = nodes[k].toRotationMatrix();
    const Eigen::Matrix3d expected = r * Eigen::Matrix3d(tangent) * r.transpose();
    EXPECT_LT((ours.covariance_world[k] - expected).norm(), 1e-6 * expected.norm() + 1e-14)
        << "node " << k;
  }
  Eigen::Matrix<double, 9, 9, Eigen::RowMajor> expected_theta;
  covariance.GetCovarianceBlock(theta, theta, expected_theta.data());
  EXPECT_LT((ours.gyro_error_covariance - Eigen::Matrix<double, 9, 9>(expected_theta)).norm(),
            1e-6 * expected_theta.norm());
  EXPECT_LT((theta_only - ours.gyro_error_covariance).norm(), 1e-6 * expected_theta.norm());
  EXPECT_GT(theta_only(0, 0), 0.0);
  EXPECT_EQ(theta_only(3, 3), 0.0);  // held (prior sigma 0)
}

TEST(NodeUncertainty, EstimateTrajectoryReportsSigmasPerSample) {
  const ImuRecording imu = MakeRecording();
  EstimatorOptions options;
  options.solver.compute_uncertainty = true;
  EstimatorResult result;
  std::string error;
  ASSERT_TRUE(EstimateTrajectory(imu, options, &result, &error)) << error;
  ASSERT_EQ(result.tilt_sigma_rad.size(), imu.size());
  ASSERT_EQ(result.heading_sigma_rad.size(), imu.size());
  ASSERT_TRUE(result.trajectory.HasSigmas());
  for (size_t i = 0; i < imu.size(); ++i) {
    ASSERT_TRUE(std::isfinite(result.tilt_sigma_rad[i]) && result.tilt_sigma_rad[i] > 0) << i;
    ASSERT_TRUE(std::isfinite(result.heading_sigma_rad[i]) && result.heading_sigma_rad[i] >= 0)
        << i;
  }
  // The gauge fixes the first heading; heading drifts without a measurement, tilt does not.
  EXPECT_LT(result.heading_sigma_rad.front(), 1e-3);
  EXPECT_GT(result.heading_sigma_rad.back(), 5 * result.heading_sigma_rad.front());
  EXPECT_GT(result.heading_sigma_rad.back(), result.tilt_sigma_rad.back());
  EXPECT_GT(result.uncertainty_time_s, 0.0);
  EXPECT_GT(result.gyro_error_covariance(0, 0), 0.0);

  // The sigma scales multiply.
  options.model.heading_sigma_scale = 0.5;
  EstimatorResult scaled;
  ASSERT_TRUE(EstimateTrajectory(imu, options, &scaled, &error)) << error;
  EXPECT_NEAR(scaled.heading_sigma_rad.back(), 0.5 * result.heading_sigma_rad.back(),
              1e-9 + 1e-6 * result.heading_sigma_rad.back());

  // Gyro errors held at a device's values: exact, or uncertain with the device's sigmas, which
  // widens the heading (the scale error turns heading with every turn).
  EstimatorOptions held = options;
  held.model.heading_sigma_scale = 1.0;
  held.model.gyro_error_prior_mean.assign(9, 0.0);
  held.model.gyro_error_prior_mean[0] = 0.01;
  held.model.gyro_error_prior_sigma.assign(9, 0.0);
  EstimatorResult exact, uncertain;
  ASSERT_TRUE(EstimateTrajectory(imu, held, &exact, &error)) << error;
  held.model.gyro_error_held_sigma = {0.01, 0.01, 0.01, 0.02, 0.02, 0.02, 0.0, 0.0, 0.0};
  ASSERT_TRUE(EstimateTrajectory(imu, held, &uncertain, &error)) << error;
  EXPECT_EQ(exact.gyro_error_covariance, (Eigen::Matrix<double, 9, 9>::Zero()));
  EXPECT_GT(uncertain.heading_sigma_rad.back(), 1.05 * exact.heading_sigma_rad.back());
  // The log's data narrow the held entries' sigmas; the pinned ones stay out.
  EXPECT_GT(uncertain.gyro_error_covariance(0, 0), 0.0);
  EXPECT_LT(uncertain.gyro_error_covariance(0, 0), 0.01 * 0.01);
  EXPECT_EQ(uncertain.gyro_error_covariance(7, 7), 0.0);
  // The trajectory itself is the same solve.
  EXPECT_EQ(uncertain.trajectory.q_world_body.back().coeffs(),
            exact.trajectory.q_world_body.back().coeffs());

  options.solver.backend = Backend::kGyro;
  EXPECT_FALSE(EstimateTrajectory(imu, options, &result, &error));
  EXPECT_THAT(error, HasSubstr("needs a Ceres back-end"));
}

}  // namespace
}  // namespace orientrack
