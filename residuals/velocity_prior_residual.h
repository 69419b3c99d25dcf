// A hand-held or robot-mounted IMU does not run away: its velocity stays near zero on average.
//   r = (v - v_prior) / sigma_v                                                         [1]
// v, v_prior [m/s] in the node's body frame (as VelocityResidual; |v| is the same in any frame,
// so a zero prior means the same there); sigma_v [m/s] per node (the velocity's spread), tiny at
// rest. Parameter block: v_imu (3).
#ifndef ORIENTRACK_RESIDUALS_VELOCITY_PRIOR_RESIDUAL_H_
#define ORIENTRACK_RESIDUALS_VELOCITY_PRIOR_RESIDUAL_H_

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>

namespace orientrack {

class VelocityPriorResidual {
 public:
  VelocityPriorResidual(const Eigen::Vector3d& v_prior_m_s, double sqrt_info)
      : v_prior_m_s_(v_prior_m_s), sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* v_imu, T* residual) const {
    for (int k = 0; k < 3; ++k) residual[k] = T(sqrt_info_) * (v_imu[k] - T(v_prior_m_s_[k]));
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& v_prior_m_s, double sqrt_info) {
    return new ceres::AutoDiffCostFunction<VelocityPriorResidual, 3, 3>(
        new VelocityPriorResidual(v_prior_m_s, sqrt_info));
  }

 private:
  const Eigen::Vector3d v_prior_m_s_;
  const double sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_VELOCITY_PRIOR_RESIDUAL_H_
