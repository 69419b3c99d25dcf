// Prior on a parameter block of kSize entries, each with its own mean and sigma:
//   r_k = sqrt_info_k * (x_k - mean_k),  sqrt_info_k = 1 / sigma_k                         [1]
// (0: no information on that entry). The estimator's diagonal priors:
//   - gyro bias b [rad/s] (3): mean 0 with the bias prior sigma, or the gyro's mean over a
//     detected rest (where it reads its bias) with the rest sigma;
//   - node velocity v_imu [m/s] (3, the node's body frame; |v| is the same in any frame, so a
//     zero mean means the same there): mean 0, one sigma per node (the velocity's spread, tiny
//     at rest), since the IMU stays in a bounded volume;
//   - gyro error parameters theta (9: scale factors, axis non-orthogonality, rotation;
//     GyroErrorBasis in estimator/preintegration.h) and accelerometer errors (6: biases [g],
//     scale factors [1]): mean 0, or a device calibration's (EstimatorOptions
//     gyro_error_prior_mean / accel_error_prior_mean);
//   - the camera's time offset [s] (1) in the vision-aided solve.
// Parameter block: x (kSize).
#ifndef ORIENTRACK_RESIDUALS_DIAGONAL_PRIOR_RESIDUAL_H_
#define ORIENTRACK_RESIDUALS_DIAGONAL_PRIOR_RESIDUAL_H_

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>

namespace orientrack {

template <int kSize>
class DiagonalPriorResidual {
 public:
  using Vector = Eigen::Matrix<double, kSize, 1>;

  DiagonalPriorResidual(const Vector& mean, const Vector& sqrt_info)
      : mean_(mean), sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* x, T* residual) const {
    for (int k = 0; k < kSize; ++k) residual[k] = T(sqrt_info_[k]) * (x[k] - T(mean_[k]));
    return true;
  }

  static ceres::CostFunction* Create(const Vector& mean, const Vector& sqrt_info) {
    return new ceres::AutoDiffCostFunction<DiagonalPriorResidual, kSize, kSize>(
        new DiagonalPriorResidual(mean, sqrt_info));
  }
  // Zero mean.
  static ceres::CostFunction* Create(const Vector& sqrt_info) {
    return Create(Vector::Zero(), sqrt_info);
  }

 private:
  const Vector mean_;
  const Vector sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_DIAGONAL_PRIOR_RESIDUAL_H_
