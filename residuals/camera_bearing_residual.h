// A feature track's world direction seen by the camera at one frame, the camera's orientation
// taken from the IMU nodes around the capture instant (rotation only: the scene is far, or the
// camera turns about its centre):
//   dt      camera clock minus IMU clock [s]; the frame's capture instant is t_frame - dt
//   f       = f0 - (dt - dt0) / T                    fraction of node segment k -> k+1 at t_frame - dt
//   m       = Log(delta_q_k^-1 * q_k^-1 * q_k+1)     mismatch at the next node (spread linearly in
//                                                    time, as InterpolateSamples does)
//   q_wb    = q_k * delta_q_p * Exp(f m) * Exp(-w_body (dt - dt0))     body at the capture instant
//   p_cam   = (q_wb * q_body_camera)^-1 * l_world    predicted bearing in the camera frame
//   r       = sqrt_info * B^T (p_cam / |p_cam| - u_cam)                                   [1]
// delta_q_p: gyro integrated from node k to t_frame - dt0, delta_q_k: to node k+1 (both with the
// same linearisation bias and gyro error matrix); w_body: body rate at t_frame - dt0 [rad/s];
// B: 3x2 orthonormal basis of the plane orthogonal to the observed unit bearing u_cam, so r is
// the bearing error in radians (tangent plane) times sqrt_info = 1 / sigma_rad.
// Parameter blocks: q_world_body_k (4, xyzw), q_world_body_k+1 (4), q_body_camera (4),
// dt (1) [s], l_world (3, unit: ceres::SphereManifold<3>).
#ifndef ORIENTRACK_RESIDUALS_CAMERA_BEARING_RESIDUAL_H_
#define ORIENTRACK_RESIDUALS_CAMERA_BEARING_RESIDUAL_H_

#include <cmath>

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/quaternion.h"

namespace orientrack {

// What the residual needs of the IMU around one frame, precomputed in double.
struct CameraFrameAnchor {
  Eigen::Quaterniond delta_q_partial = Eigen::Quaterniond::Identity();  // node k -> t_frame - dt0
  Eigen::Quaterniond delta_q_segment = Eigen::Quaterniond::Identity();  // node k -> node k+1
  Eigen::Vector3d rate_body_rad_s = Eigen::Vector3d::Zero();            // at t_frame - dt0
  double fraction = 0.0;    // f0 in [0, 1]
  double duration_s = 1.0;  // T, the segment's length (> 0)
  double dt0_s = 0.0;       // the time offset the anchor was computed for
};

// B^T for the unit bearing u: rows b1, b2, an orthonormal basis of the plane orthogonal to u
// (any unit vector not parallel to u, projected out, then the cross product completes it).
inline Eigen::Matrix<double, 2, 3> BearingTangentBasis(const Eigen::Vector3d& u) {
  const Eigen::Vector3d seed =
      std::abs(u.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d b1 = (seed - seed.dot(u) * u).normalized();
  Eigen::Matrix<double, 2, 3> basis_t;
  basis_t.row(0) = b1.transpose();
  basis_t.row(1) = u.cross(b1).transpose();
  return basis_t;
}

class CameraBearingResidual {
 public:
  CameraBearingResidual(const CameraFrameAnchor& anchor, const Eigen::Vector3d& bearing_camera,
                        double sqrt_info)
      : anchor_(anchor), u_(bearing_camera.normalized()), sqrt_info_(sqrt_info) {
    const Eigen::Matrix<double, 2, 3> basis_t = BearingTangentBasis(u_);
    b1_ = basis_t.row(0).transpose();
    b2_ = basis_t.row(1).transpose();
  }

  template <typename T>
  bool operator()(const T* q_world_body_k, const T* q_world_body_k1, const T* q_body_camera,
                  const T* dt_s, const T* l_world, T* residual) const {
    const Eigen::Map<const Quaternion<T>> q_k(q_world_body_k);
    const Eigen::Map<const Quaternion<T>> q_k1(q_world_body_k1);
    const Eigen::Map<const Quaternion<T>> q_bc(q_body_camera);
    const Eigen::Map<const Vector3<T>> l(l_world);
    const T shift_s = dt_s[0] - T(anchor_.dt0_s);
    const T f = T(anchor_.fraction) - shift_s / T(anchor_.duration_s);
    const Vector3<T> mismatch =
        Log<T>(anchor_.delta_q_segment.conjugate().cast<T>() * q_k.conjugate() * q_k1);
    const Vector3<T> rate = anchor_.rate_body_rad_s.cast<T>();
    const Quaternion<T> q_wb = q_k * anchor_.delta_q_partial.cast<T>() *
                               Exp<T>(Vector3<T>(f * mismatch)) * Exp<T>(Vector3<T>(-shift_s * rate));
    const Vector3<T> p = (q_wb * q_bc).conjugate() * l;
    const Vector3<T> error = p / p.norm() - u_.cast<T>();
    residual[0] = T(sqrt_info_) * b1_.cast<T>().dot(error);
    residual[1] = T(sqrt_info_) * b2_.cast<T>().dot(error);
    return true;
  }

  static ceres::CostFunction* Create(const CameraFrameAnchor& anchor,
                                     const Eigen::Vector3d& bearing_camera, double sqrt_info) {
    return new ceres::AutoDiffCostFunction<CameraBearingResidual, 2, 4, 4, 4, 1, 3>(
        new CameraBearingResidual(anchor, bearing_camera, sqrt_info));
  }

 private:
  const CameraFrameAnchor anchor_;
  const Eigen::Vector3d u_;
  Eigen::Vector3d b1_, b2_;
  const double sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_CAMERA_BEARING_RESIDUAL_H_
