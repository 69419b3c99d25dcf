// The rotation nearest a 3x3 matrix in the Frobenius norm: U diag(1, 1, det(U V^T)) V^T for
// M = U S V^T. With M = sum a_k b_k^T it is the least-squares rotation R maximising
// sum a_k . R b_k (Kabsch); with M a sum of rotations, their chordal mean; with M a rotation
// recorded to a few decimals, the rotation it stands for.
#ifndef ORIENTRACK_CORE_NEAREST_ROTATION_H_
#define ORIENTRACK_CORE_NEAREST_ROTATION_H_

#include <Eigen/Core>

namespace orientrack {

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m);

}  // namespace orientrack

#endif  // ORIENTRACK_CORE_NEAREST_ROTATION_H_
