// Rotation-only geometry between two views of a camera that turns about its centre: the same
// world point seen along unit bearing b_b in view b is seen along b_a = R_a_b * b_b in view a.
// No translation, so two correspondences fix the rotation.
#ifndef ORIENTRACK_VISION_ROTATION_RANSAC_H_
#define ORIENTRACK_VISION_ROTATION_RANSAC_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace orientrack::vision {

// Least-squares rotation (Kabsch / orthogonal Procrustes): R_a_b minimising
//   sum_k || bearing_a[k] - R_a_b * bearing_b[k] ||^2,
// from H = sum_k bearing_a[k] bearing_b[k]^T = U S V^T: R_a_b = U diag(1, 1, det(U V^T)) V^T.
// With two correspondences this is the exact minimal solution when they are consistent.
// `indices` selects the correspondences (all when empty). Bearings need not be unit: they are
// normalised. False (with *error) for fewer than two correspondences, mismatched sizes, or a
// degenerate set (all bearings within ~1e-6 rad of one line: rotation about it unobservable).
[[nodiscard]] bool SolveRotationFromBearings(const std::vector<Eigen::Vector3d>& bearings_a,
                                             const std::vector<Eigen::Vector3d>& bearings_b,
                                             const std::vector<int>& indices,
                                             Eigen::Matrix3d* R_a_b, std::string* error);

struct RotationRansacOptions {
  // Inlier threshold on the angle between bearing_a and R_a_b * bearing_b [rad], > 0.
  // Default 0.0065 rad (about 2 pixels of the course camera).
  double threshold_rad = 0.0065;
  int max_iterations = 500;  // hypotheses drawn at most, >= 1. Default 500.
  int min_iterations = 10;   // hypotheses drawn at least, in [1, max_iterations]. Default 10.
  // Probability that one all-inlier sample was drawn, for the adaptive stop, in (0, 1). Default
  // 0.999.
  double confidence = 0.999;
  // The two bearings of a sample must be at least this far apart [rad], > 0: closer pairs fix
  // the rotation about their common direction badly. Default 0.02 rad (about 6 pixels).
  double min_sample_separation_rad = 0.02;
  int refine_iterations =
      3;  // least-squares refits on the inliers (then re-scoring), >= 0. Default 3.
  // Scale of the Cauchy weights 1 / (1 + (angle / scale)^2) of the final refits on the inliers
  // [rad], >= 0; 0 = plain least squares. Default 0.0016 rad (about half a pixel).
  double robust_scale_rad = 0.0016;
  int robust_iterations = 3;  // weighted refits, >= 0. Default 3.
  uint64_t seed = 1;          // sampling seed: same inputs and seed, same result. Default 1.
  // On failure sets *error, e.g. "RotationRansacOptions::threshold_rad = 0: must be > 0".
  [[nodiscard]] bool IsValid(std::string* error) const;
};

struct RotationRansacResult {
  Eigen::Matrix3d R_a_b = Eigen::Matrix3d::Identity();  // refined on the inliers
  std::vector<int> inliers;                             // indices into the bearings, ascending
  int iterations = 0;                                   // hypotheses drawn
  double rms_error_rad = 0.0;                           // RMS angle residual over the inliers
};

// RANSAC over two-point samples (an exact two-point solution each), scored by inlier count,
// best hypothesis refined by least squares on its inliers (re-scored until they stop changing),
// then by Cauchy-weighted least squares. Deterministic for a given seed.
// Returns true when a model was found (result->inliers may still be few: the caller decides
// what counts); false (with *error) for invalid options, mismatched sizes, fewer than two
// correspondences, or no non-degenerate sample.
[[nodiscard]] bool EstimateRotationRansac(const std::vector<Eigen::Vector3d>& bearings_a,
                                          const std::vector<Eigen::Vector3d>& bearings_b,
                                          const RotationRansacOptions& options,
                                          RotationRansacResult* result, std::string* error);

}  // namespace orientrack::vision

#endif  // ORIENTRACK_VISION_ROTATION_RANSAC_H_
