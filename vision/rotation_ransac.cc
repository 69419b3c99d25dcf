#include "vision/rotation_ransac.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

namespace orientrack::vision {
namespace {

// Below this |sin| between two bearings the pair is treated as one line.
constexpr double kMinSinAngle = 1e-6;

template <typename T>
bool OptionFail(const char* field, T value, const char* rule, std::string* error) {
  std::ostringstream message;
  message << "RotationRansacOptions::" << field << " = " << value << ": " << rule;
  if (error != nullptr) *error = message.str();
  return false;
}

bool Fail(const std::string& message, std::string* error) {
  if (error != nullptr) *error = message;
  return false;
}

// The rotation taking the orthonormal triad of (b0, b1) onto that of (a0, a1): exact for a
// consistent pair, with the first bearings matched exactly. All inputs unit.
bool TriadRotation(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1, const Eigen::Vector3d& b0,
                   const Eigen::Vector3d& b1, Eigen::Matrix3d* R_a_b) {
  // Use the bisectors so that both correspondences are treated alike.
  const Eigen::Vector3d a_mid = a0 + a1, b_mid = b0 + b1;
  const Eigen::Vector3d a_cross = a0.cross(a1), b_cross = b0.cross(b1);
  const double a_mid_norm = a_mid.norm(), b_mid_norm = b_mid.norm();
  const double a_cross_norm = a_cross.norm(), b_cross_norm = b_cross.norm();
  if (a_cross_norm < kMinSinAngle || b_cross_norm < kMinSinAngle || a_mid_norm < kMinSinAngle ||
      b_mid_norm < kMinSinAngle) {
    return false;
  }
  Eigen::Matrix3d A, B;
  A.col(0) = a_mid / a_mid_norm;
  A.col(1) = a_cross / a_cross_norm;
  A.col(2) = A.col(0).cross(A.col(1));
  B.col(0) = b_mid / b_mid_norm;
  B.col(1) = b_cross / b_cross_norm;
  B.col(2) = B.col(0).cross(B.col(1));
  *R_a_b = A * B.transpose();
  return true;
}

// Kabsch on unit bearings, optionally weighted (one weight per index); false when H has rank < 2.
bool Kabsch(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b,
            const std::vector<int>& indices, Eigen::Matrix3d* R_a_b,
            const std::vector<double>* weights = nullptr) {
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (size_t n = 0; n < indices.size(); ++n) {
    const int k = indices[n];
    H += (weights != nullptr ? (*weights)[n] : 1.0) * a[k] * b[k].transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d s = svd.singularValues();
  if (!(s(1) > kMinSinAngle * std::max(s(0), 1e-300))) return false;
  const Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (U * V.transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  *R_a_b = U * D * V.transpose();
  return true;
}

double AngleRad(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace

bool RotationRansacOptions::IsValid(std::string* error) const {
  if (!(threshold_rad > 0.0) || !std::isfinite(threshold_rad)) {
    return OptionFail("threshold_rad", threshold_rad, "must be > 0", error);
  }
  if (max_iterations < 1)
    return OptionFail("max_iterations", max_iterations, "must be >= 1", error);
  if (min_iterations < 1 || min_iterations > max_iterations) {
    return OptionFail("min_iterations", min_iterations, "must be in [1, max_iterations]", error);
  }
  if (!(confidence > 0.0 && confidence < 1.0)) {
    return OptionFail("confidence", confidence, "must be in (0, 1)", error);
  }
  if (!(min_sample_separation_rad > 0.0) || !std::isfinite(min_sample_separation_rad)) {
    return OptionFail("min_sample_separation_rad", min_sample_separation_rad, "must be > 0", error);
  }
  if (!(robust_scale_rad >= 0.0) || !std::isfinite(robust_scale_rad)) {
    return OptionFail("robust_scale_rad", robust_scale_rad, "must be >= 0 (0: off)", error);
  }
  if (robust_iterations < 0) {
    return OptionFail("robust_iterations", robust_iterations, "must be >= 0", error);
  }
  if (refine_iterations < 0) {
    return OptionFail("refine_iterations", refine_iterations, "must be >= 0", error);
  }
  return true;
}

bool SolveRotationFromBearings(const std::vector<Eigen::Vector3d>& bearings_a,
                               const std::vector<Eigen::Vector3d>& bearings_b,
                               const std::vector<int>& indices, Eigen::Matrix3d* R_a_b,
                               std::string* error) {
  if (bearings_a.size() != bearings_b.size()) {
    return Fail("SolveRotationFromBearings: " + std::to_string(bearings_a.size()) +
                    " bearings in a but " + std::to_string(bearings_b.size()) + " in b",
                error);
  }
  std::vector<int> all;
  const std::vector<int>* used = &indices;
  if (indices.empty()) {
    all.resize(bearings_a.size());
    for (size_t k = 0; k < all.size(); ++k) all[k] = static_cast<int>(k);
    used = &all;
  }
  if (used->size() < 2) {
    return Fail(
        "SolveRotationFromBearings: need >= 2 correspondences, got " + std::to_string(used->size()),
        error);
  }
  std::vector<Eigen::Vector3d> a, b;
  std::vector<int> local(used->size());
  a.reserve(used->size());
  b.reserve(used->size());
  for (size_t k = 0; k < used->size(); ++k) {
    const int index = (*used)[k];
    if (index < 0 || index >= static_cast<int>(bearings_a.size())) {
      return Fail("SolveRotationFromBearings: index " + std::to_string(index) + " out of range",
                  error);
    }
    const double norm_a = bearings_a[index].norm(), norm_b = bearings_b[index].norm();
    if (!(norm_a > 0.0) || !(norm_b > 0.0) || !std::isfinite(norm_a) || !std::isfinite(norm_b)) {
      return Fail("SolveRotationFromBearings: correspondence " + std::to_string(index) +
                      " has a zero or non-finite bearing",
                  error);
    }
    a.push_back(bearings_a[index] / norm_a);
    b.push_back(bearings_b[index] / norm_b);
    local[k] = static_cast<int>(k);
  }
  if (!Kabsch(a, b, local, R_a_b)) {
    return Fail("SolveRotationFromBearings: degenerate bearings (all along one line)", error);
  }
  return true;
}

bool EstimateRotationRansac(const std::vector<Eigen::Vector3d>& bearings_a,
                            const std::vector<Eigen::Vector3d>& bearings_b,
                            const RotationRansacOptions& options, RotationRansacResult* result,
                            std::string* error) {
  if (!options.IsValid(error)) return false;
  const int n = static_cast<int>(bearings_a.size());
  if (bearings_b.size() != bearings_a.size()) {
    return Fail("EstimateRotationRansac: " + std::to_string(bearings_a.size()) +
                    " bearings in a but " + std::to_string(bearings_b.size()) + " in b",
                error);
  }
  if (n < 2) {
    return Fail("EstimateRotationRansac: need >= 2 correspondences, got " + std::to_string(n),
                error);
  }
  std::vector<Eigen::Vector3d> a(n), b(n);
  for (int k = 0; k < n; ++k) {
    a[k] = bearings_a[k].normalized();
    b[k] = bearings_b[k].normalized();
    if (!a[k].allFinite() || !b[k].allFinite()) {
      return Fail("EstimateRotationRansac: correspondence " + std::to_string(k) +
                      " has a zero or non-finite bearing",
                  error);
    }
  }
  const double cos_threshold = std::cos(options.threshold_rad);
  const double min_separation_cos = std::cos(options.min_sample_separation_rad);
  // Scores a hypothesis: inlier count, ties broken by the summed truncated cosine error.
  auto score = [&](const Eigen::Matrix3d& R, std::vector<int>* inliers, double* cost) {
    int count = 0;
    *cost = 0.0;
    if (inliers != nullptr) inliers->clear();
    const double max_cost = 1.0 - cos_threshold;
    for (int k = 0; k < n; ++k) {
      const double residual = 1.0 - a[k].dot(R * b[k]);
      if (residual <= max_cost) {
        ++count;
        *cost += residual;
        if (inliers != nullptr) inliers->push_back(k);
      } else {
        *cost += max_cost;
      }
    }
    return count;
  };

  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<int> pick(0, n - 1);
  int best_count = -1;
  double best_cost = 0.0;
  Eigen::Matrix3d best_R = Eigen::Matrix3d::Identity();
  int needed = options.max_iterations;
  int iterations = 0;
  int attempts = 0;
  const int max_attempts = 20 * options.max_iterations;
  while (iterations < std::max(options.min_iterations, std::min(needed, options.max_iterations)) &&
         attempts < max_attempts) {
    ++attempts;
    const int i = pick(rng);
    const int j = pick(rng);
    if (i == j) continue;
    // Samples too close together (in either view) fix the rotation badly: draw again.
    if (a[i].dot(a[j]) > min_separation_cos || b[i].dot(b[j]) > min_separation_cos) continue;
    Eigen::Matrix3d R;
    if (!TriadRotation(a[i], a[j], b[i], b[j], &R)) continue;
    ++iterations;
    double cost = 0.0;
    const int count = score(R, nullptr, &cost);
    if (count > best_count || (count == best_count && cost < best_cost)) {
      best_count = count;
      best_cost = cost;
      best_R = R;
      const double inlier_fraction = static_cast<double>(count) / n;
      const double p_good_sample = inlier_fraction * inlier_fraction;
      if (p_good_sample >= 1.0) {
        needed = 0;
      } else if (p_good_sample > 0.0) {
        needed = static_cast<int>(
            std::ceil(std::log(1.0 - options.confidence) / std::log(1.0 - p_good_sample)));
      }
    }
  }
  if (best_count < 0) {
    return Fail("EstimateRotationRansac: no non-degenerate sample among " + std::to_string(n) +
                    " correspondences (bearings too close together)",
                error);
  }
  std::vector<int> inliers;
  double cost = 0.0;
  score(best_R, &inliers, &cost);
  // Least squares on the inliers, re-scored, until the inlier set stops changing.
  for (int refine = 0; refine < options.refine_iterations && inliers.size() >= 2; ++refine) {
    Eigen::Matrix3d R;
    if (!Kabsch(a, b, inliers, &R)) break;
    best_R = R;
    std::vector<int> refined;
    double refined_cost = 0.0;
    score(R, &refined, &refined_cost);
    if (refined == inliers || refined.size() < 2) break;
    inliers.swap(refined);
    if (refine + 1 == options.refine_iterations && Kabsch(a, b, inliers, &R)) best_R = R;
  }
  // Cauchy-weighted refits on the final inliers: residuals near the threshold (corners that
  // moved, near-misses) pull the estimate less than the well-localised majority.
  if (options.robust_scale_rad > 0.0 && inliers.size() >= 3) {
    std::vector<double> weights(inliers.size());
    for (int irls = 0; irls < options.robust_iterations; ++irls) {
      for (size_t m = 0; m < inliers.size(); ++m) {
        // |a x R b| is the sine of the angle: the angle itself at inlier sizes.
        const double e =
            a[inliers[m]].cross(best_R * b[inliers[m]]).norm() / options.robust_scale_rad;
        weights[m] = 1.0 / (1.0 + e * e);
      }
      Eigen::Matrix3d R;
      if (!Kabsch(a, b, inliers, &R, &weights)) break;
      best_R = R;
    }
  }
  double sum_squared = 0.0;
  for (const int k : inliers) {
    const double angle = AngleRad(a[k], best_R * b[k]);
    sum_squared += angle * angle;
  }
  result->R_a_b = best_R;
  result->inliers = std::move(inliers);
  result->iterations = iterations;
  result->rms_error_rad =
      result->inliers.empty() ? 0.0 : std::sqrt(sum_squared / result->inliers.size());
  return true;
}

}  // namespace orientrack::vision
