// The one place the project states its rotation conventions.
//
// Hamilton quaternions (ij = k), unit norm, active rotation: v_world = q_world_imu * v_imu.
// In memory (Ceres parameter blocks, Eigen::Map, Eigen::Quaternion::coeffs()) the order is
// Eigen's [x, y, z, w]; in files and logs it is [w, x, y, z] (columns qw,qx,qy,qz).
// Only io code converts between the two (io/csv.cc, io/load.cc).
//
// Frames: world z up (gravity along -z), body x forward, y left, z up.
// Tangent vectors are rotation vectors in radians (full angle, not half angle), applied on the
// right: q_world_imu * Exp(delta_imu).
//
// Every function here is templated so that it works with double and with ceres::Jet.
#ifndef ORIENTRACK_CORE_QUATERNION_H_
#define ORIENTRACK_CORE_QUATERNION_H_

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace orientrack {

template <typename T>
using Quaternion = Eigen::Quaternion<T>;
template <typename T>
using Vector3 = Eigen::Matrix<T, 3, 1>;

// Below this rotation angle [rad] Exp/Log use their Taylor series: the closed forms divide
// by the angle, which has NaN derivatives at exactly zero (the seed's NaNs).
constexpr double kSmallAngleRad = 1e-6;

// Exp: rotation vector [rad] -> unit quaternion. Exp(v) = [cos(|v|/2), sin(|v|/2) v/|v|].
template <typename T>
Quaternion<T> Exp(const Vector3<T>& rotation_vector_rad) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta_sq = rotation_vector_rad.squaredNorm();
  T w, k;  // k = sin(theta/2) / theta
  if (theta_sq > T(kSmallAngleRad * kSmallAngleRad)) {
    const T theta = sqrt(theta_sq);
    w = cos(theta / T(2));
    k = sin(theta / T(2)) / theta;
  } else {
    w = T(1) - theta_sq / T(8);
    k = T(0.5) - theta_sq / T(48);
  }
  return Quaternion<T>(w, k * rotation_vector_rad.x(), k * rotation_vector_rad.y(),
                       k * rotation_vector_rad.z());
}

// Log: unit quaternion -> rotation vector [rad], angle in [0, pi]. The double cover is
// handled here: q and -q give the same result (w >= 0 is forced first).
template <typename T>
Vector3<T> Log(const Quaternion<T>& q) {
  using std::atan2;
  using std::sqrt;
  const T sign = q.w() < T(0) ? T(-1) : T(1);
  const T w = sign * q.w();
  const Vector3<T> v = sign * q.vec();
  const T sin_half_sq = v.squaredNorm();
  if (sin_half_sq > T(kSmallAngleRad * kSmallAngleRad)) {
    const T sin_half = sqrt(sin_half_sq);
    const T theta = T(2) * atan2(sin_half, w);
    return (theta / sin_half) * v;
  }
  // theta = 2 asin(s) ~ 2 s (1 + s^2/6); w ~ 1 for a unit quaternion.
  return (T(2) / w) * (T(1) + sin_half_sq / T(6)) * v;
}

// [v]x: the matrix with [v]x w = v x w.
template <typename T>
Eigen::Matrix<T, 3, 3> Skew(const Vector3<T>& v) {
  Eigen::Matrix<T, 3, 3> s;
  s << T(0), -v.z(), v.y(), v.z(), T(0), -v.x(), -v.y(), v.x(), T(0);
  return s;
}

// Right Jacobian of SO(3): Exp(v + d) ~ Exp(v) Exp(Jr(v) d).
//   Jr(v) = I - (1 - cos t)/t^2 [v]x + (t - sin t)/t^3 [v]x^2, t = |v|.
inline Eigen::Matrix3d RightJacobian(const Eigen::Vector3d& v) {
  const double t2 = v.squaredNorm();
  const Eigen::Matrix3d s = Skew<double>(v);
  if (t2 < 1e-10) return Eigen::Matrix3d::Identity() - 0.5 * s + s * s / 6.0;
  const double t = std::sqrt(t2);
  return Eigen::Matrix3d::Identity() - (1.0 - std::cos(t)) / t2 * s +
         (t - std::sin(t)) / (t2 * t) * s * s;
}

// Its inverse: Log(Exp(v) Exp(d)) ~ v + Jr^-1(v) d.
//   Jr^-1(v) = I + [v]x / 2 + (1/t^2 - (1 + cos t) / (2 t sin t)) [v]x^2.
inline Eigen::Matrix3d RightJacobianInverse(const Eigen::Vector3d& v) {
  const double t2 = v.squaredNorm();
  const Eigen::Matrix3d s = Skew<double>(v);
  if (t2 < 1e-10) return Eigen::Matrix3d::Identity() + 0.5 * s + s * s / 12.0;
  const double t = std::sqrt(t2);
  return Eigen::Matrix3d::Identity() + 0.5 * s +
         (1.0 / t2 - (1.0 + std::cos(t)) / (2.0 * t * std::sin(t))) * s * s;
}

// A quaternion parameter block (Ceres' memory order, [x, y, z, w]) as a unit quaternion.
inline Eigen::Quaterniond QuaternionOfBlock(const std::array<double, 4>& xyzw) {
  return Eigen::Map<const Eigen::Quaterniond>(xyzw.data()).normalized();
}

// Error of an estimated orientation against truth as one rotation angle [rad] in [0, pi].
inline double AngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Log<double>(a.conjugate() * b).norm();
}

// Spherical interpolation a -> b at fraction f in [0, 1], along the short arc.
inline Eigen::Quaterniond Slerp(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b,
                                double f) {
  const Eigen::Quaterniond delta = a.conjugate() * b;
  return (a * Exp<double>(f * Log<double>(delta))).normalized();
}

// Orientation whose body z axis is aligned with a measured specific force (accelerometer
// reading at rest, any unit), with zero heading: the gauge the estimators start from.
inline Eigen::Quaterniond TiltFromAccelerometer(const Eigen::Vector3d& accel_imu) {
  // At rest the accelerometer measures +1 g along world z expressed in the body frame:
  // accel_imu = R(q_world_imu)^T [0, 0, 1]. The shortest rotation taking accel_imu to z.
  Eigen::Quaterniond q_world_imu =
      Eigen::Quaterniond::FromTwoVectors(accel_imu.normalized(), Eigen::Vector3d::UnitZ());
  // FromTwoVectors picks the shortest arc, which has zero yaw about world z only up to
  // numerical noise; remove any residual heading explicitly.
  const Eigen::Vector3d x_world = q_world_imu * Eigen::Vector3d::UnitX();
  const double yaw_rad = std::atan2(x_world.y(), x_world.x());
  if (std::abs(x_world.z()) < 1.0 - 1e-9) {
    q_world_imu = Eigen::AngleAxisd(-yaw_rad, Eigen::Vector3d::UnitZ()) * q_world_imu;
  }
  return q_world_imu.normalized();
}

// Roll, pitch, yaw [rad] of q_world_imu, ZYX (yaw about world z, then pitch, then roll).
inline Eigen::Vector3d RollPitchYaw(const Eigen::Quaterniond& q_world_imu) {
  const Eigen::Matrix3d R = q_world_imu.toRotationMatrix();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return Eigen::Vector3d(roll, pitch, yaw);
}

}  // namespace orientrack

#endif  // ORIENTRACK_CORE_QUATERNION_H_
