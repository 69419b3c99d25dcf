// Zero-mean prior on a parameter block of kSize entries, each with its own sigma:
//   r_k = x_k / sigma_k                                                                   [1]
// sqrt_info_k = 1 / sigma_k (0: no information on that entry). Used for the gyro error
// parameters theta (9: scale factors, axis non-orthogonality, rotation; GyroErrorBasis in
// estimator/preintegration.h) and the accelerometer error parameters (6: biases [g], scale
// factors [1]).
// Parameter block: x (kSize).
#ifndef ORIENTRACK_RESIDUALS_DIAGONAL_PRIOR_RESIDUAL_H_
#define ORIENTRACK_RESIDUALS_DIAGONAL_PRIOR_RESIDUAL_H_

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>

namespace orientrack {

template <int kSize>
class DiagonalPriorResidual {
 public:
  explicit DiagonalPriorResidual(const Eigen::Matrix<double, kSize, 1>& sqrt_info)
      : sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* x, T* residual) const {
    for (int k = 0; k < kSize; ++k) residual[k] = T(sqrt_info_[k]) * x[k];
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Matrix<double, kSize, 1>& sqrt_info) {
    return new ceres::AutoDiffCostFunction<DiagonalPriorResidual, kSize, kSize>(
        new DiagonalPriorResidual(sqrt_info));
  }

 private:
  const Eigen::Matrix<double, kSize, 1> sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_DIAGONAL_PRIOR_RESIDUAL_H_
