#include "eval/metrics.h"

#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

#include "core/quaternion.h"
#include "core/units.h"

namespace orientrack {
namespace {


// Angle wrapped to (-pi, pi].
double WrapAngleRad(double angle_rad) {
  double wrapped = std::remainder(angle_rad, 2.0 * kPi);  // [-pi, pi]
  if (wrapped <= -kPi) wrapped += 2.0 * kPi;
  return wrapped;
}

// Swing-twist split of a world-frame error about world z: e = e_heading(z) * e_tilt, with the
// axis of e_tilt horizontal. For e = (w, x, y, z) the twist is (w, 0, 0, z) / |(w, z)|, so
//   heading = 2 atan2(z, w)                      (wrapped; q and -q give the same value)
//   tilt    = 2 atan2(|(x, y)|, |(w, z)|)        in [0, pi]
// The split e = e_tilt' * e_heading has the same twist and e_tilt' = e_heading e_tilt
// e_heading^-1, so both orders give the same two angles. The tilt equals the angle between
// e^-1 z and z, i.e. between the body-frame gravity directions R_est^T z and R_gt^T z.
struct HeadingTilt {
  double heading_rad;
  double tilt_rad;
};

HeadingTilt SplitHeadingTilt(const Eigen::Quaterniond& e_world) {
  const double twist_norm = std::hypot(e_world.w(), e_world.z());
  const double swing_norm = std::hypot(e_world.x(), e_world.y());
  HeadingTilt split;
  // An error of exactly 180 deg about a horizontal axis has no defined twist; call it 0.
  split.heading_rad =
      twist_norm > 0.0 ? WrapAngleRad(2.0 * std::atan2(e_world.z(), e_world.w())) : 0.0;
  split.tilt_rad = 2.0 * std::atan2(swing_norm, twist_norm);
  return split;
}

bool IsUsableQuaternion(const Eigen::Quaterniond& q) {
  return q.coeffs().allFinite() && q.coeffs().squaredNorm() > 0.0;
}

std::string FormatDouble(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%.13g", value);  // Unix seconds to the ms
  return buffer;
}

double Rms(double sum_squares, size_t count) {
  return std::sqrt(sum_squares / static_cast<double>(count));
}

}  // namespace

bool EvaluateTrajectory(const Trajectory& estimate, const GroundTruth& truth, ErrorFigures* figures,
                        std::string* error, ErrorSeries* series) {
  if (estimate.q_world_body.size() != estimate.timestamp_s.size()) {
    *error = "estimate has " + std::to_string(estimate.timestamp_s.size()) + " timestamps but " +
             std::to_string(estimate.q_world_body.size()) + " orientations";
    return false;
  }
  if (truth.q_world_body.size() != truth.size() || truth.valid.size() != truth.size() ||
      truth.scored.size() != truth.size()) {
    *error = truth.source + ": ground truth has " + std::to_string(truth.size()) +
             " timestamps but " + std::to_string(truth.q_world_body.size()) + " orientations, " +
             std::to_string(truth.valid.size()) + " valid flags and " +
             std::to_string(truth.scored.size()) + " scored flags";
    return false;
  }
  if (estimate.size() == 0) {
    *error = "estimate has no samples";
    return false;
  }
  for (size_t k = 0; k < estimate.size(); ++k) {
    if (!std::isfinite(estimate.timestamp_s[k]) || !IsUsableQuaternion(estimate.q_world_body[k])) {
      *error = "estimate sample " + std::to_string(k) +
               " (t = " + FormatDouble(estimate.timestamp_s[k]) +
               " s): not a finite time and non-zero "
               "quaternion";
      return false;
    }
  }

  // Pass 1: world-frame error of every scored sample.
  struct Sample {
    double timestamp_s;
    Eigen::Quaterniond q_est;
    Eigen::Quaterniond q_gt;
    Eigen::Quaterniond e_world;
    HeadingTilt split;
  };
  std::vector<Sample, Eigen::aligned_allocator<Sample>> samples;
  samples.reserve(truth.size());
  for (size_t i = 0; i < truth.size(); ++i) {
    if (!truth.valid[i] || !truth.scored[i]) continue;
    const Eigen::Quaterniond& q_gt_raw = truth.q_world_body[i];
    if (!std::isfinite(truth.timestamp_s[i]) || !IsUsableQuaternion(q_gt_raw)) continue;
    Sample sample;
    sample.timestamp_s = truth.timestamp_s[i];
    if (!estimate.Interpolate(sample.timestamp_s, &sample.q_est)) continue;  // outside the span
    sample.q_est.normalize();
    sample.q_gt = q_gt_raw.normalized();
    sample.e_world = sample.q_est * sample.q_gt.conjugate();
    sample.split = SplitHeadingTilt(sample.e_world);
    samples.push_back(sample);
  }
  if (samples.empty()) {
    *error = truth.source + ": no scored truth sample lies in the estimate's time span [" +
             FormatDouble(estimate.timestamp_s.front()) + ", " +
             FormatDouble(estimate.timestamp_s.back()) +
             "] s (truth: " + std::to_string(truth.size()) + " samples";
    if (truth.size() > 0) {
      *error += " spanning [" + FormatDouble(truth.timestamp_s.front()) + ", " +
                FormatDouble(truth.timestamp_s.back()) + "] s";
    }
    size_t num_valid = 0;
    for (uint8_t valid : truth.valid) num_valid += valid ? 1 : 0;
    *error += ", " + std::to_string(num_valid) + " valid)";
    return false;
  }

  // The constant heading offset: circular mean of the heading errors.
  double sum_sin = 0.0, sum_cos = 0.0;
  for (const Sample& sample : samples) {
    sum_sin += std::sin(sample.split.heading_rad);
    sum_cos += std::cos(sample.split.heading_rad);
  }
  const double offset_rad = std::atan2(sum_sin, sum_cos);
  const Eigen::Quaterniond offset_removal(Eigen::AngleAxisd(-offset_rad, Eigen::Vector3d::UnitZ()));

  // Pass 2: figures after removing the offset.
  double raw_sq = 0.0, total_sq = 0.0, inclination_sq = 0.0, heading_sq = 0.0;
  if (series != nullptr) *series = ErrorSeries();
  for (const Sample& sample : samples) {
    const double raw_rad = AngleBetween(sample.q_gt, sample.q_est);
    const double total_rad = Log<double>(offset_removal * sample.e_world).norm();
    const double heading_rad = WrapAngleRad(sample.split.heading_rad - offset_rad);
    const double inclination_rad = sample.split.tilt_rad;
    raw_sq += raw_rad * raw_rad;
    total_sq += total_rad * total_rad;
    heading_sq += heading_rad * heading_rad;
    inclination_sq += inclination_rad * inclination_rad;
    if (series != nullptr) {
      series->timestamp_s.push_back(sample.timestamp_s);
      series->total_error_deg.push_back(total_rad * kRadToDeg);
      series->inclination_error_deg.push_back(inclination_rad * kRadToDeg);
      series->heading_error_deg.push_back(heading_rad * kRadToDeg);
      series->estimate_rpy_deg.push_back(RollPitchYaw(sample.q_est) * kRadToDeg);
      series->truth_rpy_deg.push_back(RollPitchYaw(sample.q_gt) * kRadToDeg);
    }
  }
  // The constant world rotation: the unit quaternion maximising sum (w . e_i)^2, i.e. the
  // eigenvector of sum e_i e_i^T with the largest eigenvalue (sign-free: handles q and -q).
  Eigen::Matrix4d outer = Eigen::Matrix4d::Zero();
  for (const Sample& sample : samples) outer += sample.e_world.coeffs() * sample.e_world.coeffs().transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eigen(outer);
  Eigen::Quaterniond world;
  world.coeffs() = eigen.eigenvectors().col(3);
  world.normalize();
  double aligned_sq = 0.0;
  for (const Sample& sample : samples) {
    const double rad = Log<double>(world.conjugate() * sample.e_world).norm();
    aligned_sq += rad * rad;
  }
  const size_t n = samples.size();
  figures->aligned_total_deg = Rms(aligned_sq, n) * kRadToDeg;
  figures->world_alignment = world;
  figures->raw_total_deg = Rms(raw_sq, n) * kRadToDeg;
  figures->total_deg = Rms(total_sq, n) * kRadToDeg;
  figures->inclination_deg = Rms(inclination_sq, n) * kRadToDeg;
  figures->heading_deg = Rms(heading_sq, n) * kRadToDeg;
  figures->heading_offset_deg = offset_rad * kRadToDeg;
  figures->samples = n;
  return true;
}

nlohmann::ordered_json ScoresToJson(const ErrorFigures& figures, const GroundTruth& truth) {
  size_t truth_invalid = 0;
  for (uint8_t valid : truth.valid) truth_invalid += valid ? 0 : 1;
  nlohmann::ordered_json scores;
  scores["raw_total_deg"] = figures.raw_total_deg;
  scores["total_deg"] = figures.total_deg;
  scores["inclination_deg"] = figures.inclination_deg;
  scores["heading_deg"] = figures.heading_deg;
  scores["heading_offset_deg"] = figures.heading_offset_deg;
  scores["aligned_total_deg"] = figures.aligned_total_deg;
  scores["samples"] = figures.samples;
  scores["truth_invalid"] = truth_invalid;
  return scores;
}

}  // namespace orientrack
