// The prior that marginalised states leave on the states that stay (the online smoother's
// sliding window, estimator/online_estimator.h): the linearised terms of the dropped states with
// those states eliminated (Schur complement), as a dense square-root information
//   r = R * dx + r0,   dx = [x_1 (-) x_1_lin, ..., x_n (-) x_n_lin]
// where (-) is Log(x_lin^-1 * x) for a quaternion block (RightQuaternionManifold's Minus: the
// tangent space the linearisation was taken in) and x - x_lin over the free entries for a vector
// block (all entries, or those a SubsetManifold leaves free). R is m x (sum of tangent sizes), m
// its rank; 1/2 |r|^2 is the eliminated cost to second order, up to a constant. The diagonal
// priors (DiagonalPriorResidual) are the special case of a diagonal R.
// Parameter blocks: the kept states, in the order of `blocks` (quaternions xyzw, 4; vectors of
// any size).
#ifndef ORIENTRACK_RESIDUALS_MARGINAL_PRIOR_RESIDUAL_H_
#define ORIENTRACK_RESIDUALS_MARGINAL_PRIOR_RESIDUAL_H_

#include <utility>
#include <vector>

#include <ceres/cost_function.h>
#include <ceres/jet.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/quaternion.h"

namespace orientrack {

class MarginalPriorResidual final : public ceres::CostFunction {
 public:
  struct Block {
    bool quaternion = false;  // a quaternion block (xyzw, tangent 3); else a vector
    Eigen::Quaterniond q_lin = Eigen::Quaterniond::Identity();  // quaternion: linearised at
    Eigen::VectorXd x_lin;    // vector: linearised at (its size is the block's)
    std::vector<int> free;    // vector: the entries in the tangent space, in order
    int TangentSize() const { return quaternion ? 3 : static_cast<int>(free.size()); }
  };

  MarginalPriorResidual(std::vector<Block> blocks, Eigen::MatrixXd sqrt_information,
                        Eigen::VectorXd offset)
      : blocks_(std::move(blocks)), r_(std::move(sqrt_information)), r0_(std::move(offset)) {
    for (const Block& block : blocks_) {
      mutable_parameter_block_sizes()->push_back(
          block.quaternion ? 4 : static_cast<int>(block.x_lin.size()));
      offsets_.push_back(tangent_size_);
      tangent_size_ += block.TangentSize();
    }
    set_num_residuals(static_cast<int>(r_.rows()));
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    using Jet = ceres::Jet<double, 4>;
    const Eigen::Index m = r_.rows();
    Eigen::VectorXd dx(tangent_size_);
    std::vector<Eigen::Matrix<double, 3, 4>> d_dx(blocks_.size());
    for (size_t b = 0; b < blocks_.size(); ++b) {
      const double* x = parameters[b];
      const Block& block = blocks_[b];
      if (block.quaternion) {
        // Log(q_lin^-1 q) and its derivative in the four stored components.
        Quaternion<Jet> q;
        for (int k = 0; k < 4; ++k) q.coeffs()[k] = Jet(x[k], k);
        const Vector3<Jet> d = Log<Jet>(block.q_lin.conjugate().cast<Jet>() * q);
        for (int k = 0; k < 3; ++k) {
          dx[offsets_[b] + k] = d[k].a;
          d_dx[b].row(k) = d[k].v.transpose();
        }
      } else {
        for (size_t k = 0; k < block.free.size(); ++k) {
          dx[offsets_[b] + static_cast<int>(k)] = x[block.free[k]] - block.x_lin[block.free[k]];
        }
      }
    }
    Eigen::Map<Eigen::VectorXd>(residuals, m) = r_ * dx + r0_;
    if (jacobians == nullptr) return true;
    for (size_t b = 0; b < blocks_.size(); ++b) {
      if (jacobians[b] == nullptr) continue;
      const Block& block = blocks_[b];
      const Eigen::MatrixXd columns = r_.middleCols(offsets_[b], block.TangentSize());
      if (block.quaternion) {
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>>(jacobians[b], m, 4) =
            columns * d_dx[b];
      } else {
        const Eigen::Index size = block.x_lin.size();
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> out(
            jacobians[b], m, size);
        out.setZero();
        for (size_t k = 0; k < block.free.size(); ++k) out.col(block.free[k]) = columns.col(k);
      }
    }
    return true;
  }

  static ceres::CostFunction* Create(std::vector<Block> blocks, Eigen::MatrixXd sqrt_information,
                                     Eigen::VectorXd offset) {
    return new MarginalPriorResidual(std::move(blocks), std::move(sqrt_information),
                                     std::move(offset));
  }

 private:
  std::vector<Block> blocks_;
  Eigen::MatrixXd r_;
  Eigen::VectorXd r0_;
  std::vector<int> offsets_;  // of each block's tangent coordinates in dx
  int tangent_size_ = 0;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_MARGINAL_PRIOR_RESIDUAL_H_
