// Gyro bias as a random walk between knots:
//   r = (b_j - b_i) / (sigma_walk * sqrt(T_ij))                                       [1]
// sigma_walk [rad/s/sqrt(s)]; T_ij the time between the knots [s]; b in rad/s.
// Parameter blocks: b_i (3), b_j (3).
#ifndef ORIENTRACK_RESIDUALS_BIAS_RANDOM_WALK_RESIDUAL_H_
#define ORIENTRACK_RESIDUALS_BIAS_RANDOM_WALK_RESIDUAL_H_

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>

namespace orientrack {

class BiasRandomWalkResidual {
 public:
  explicit BiasRandomWalkResidual(double sqrt_info) : sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* bias_i_rad_s, const T* bias_j_rad_s, T* residual) const {
    for (int k = 0; k < 3; ++k) residual[k] = T(sqrt_info_) * (bias_j_rad_s[k] - bias_i_rad_s[k]);
    return true;
  }

  static ceres::CostFunction* Create(double sqrt_info) {
    return new ceres::AutoDiffCostFunction<BiasRandomWalkResidual, 3, 3, 3>(
        new BiasRandomWalkResidual(sqrt_info));
  }

 private:
  const double sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_BIAS_RANDOM_WALK_RESIDUAL_H_
