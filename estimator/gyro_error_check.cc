#include "estimator/gyro_error_check.h"

#include <cmath>
#include <string>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

namespace orientrack {
namespace detail {
namespace {

// d_S^T C_SS^-1 d_S over the subset S (indices into d).
double SubsetChi2(const Eigen::VectorXd& d, const Eigen::MatrixXd& c, const std::vector<int>& s) {
  const int m = static_cast<int>(s.size());
  if (m == 0) return 0.0;
  Eigen::VectorXd ds(m);
  Eigen::MatrixXd cs(m, m);
  for (int a = 0; a < m; ++a) {
    ds[a] = d[s[a]];
    for (int b = 0; b < m; ++b) cs(a, b) = c(s[a], s[b]);
  }
  return ds.dot(cs.ldlt().solve(ds));
}

}  // namespace

GyroErrorCheck CheckGyroErrorFit(const Eigen::Matrix<double, 9, 1>& theta,
                                 const Eigen::Matrix<double, 9, 1>& device,
                                 const Eigen::Matrix<double, 9, 9>& covariance, double threshold,
                                 bool hold_all) {
  GyroErrorCheck check;
  for (int k = 0; k < 9; ++k) {
    if (covariance(k, k) > 0) check.entries.push_back(k);
  }
  const int m = static_cast<int>(check.entries.size());
  Eigen::VectorXd d(m);
  Eigen::MatrixXd c(m, m);
  for (int a = 0; a < m; ++a) {
    d[a] = theta[check.entries[a]] - device[check.entries[a]];
    for (int b = 0; b < m; ++b) c(a, b) = covariance(check.entries[a], check.entries[b]);
  }
  std::vector<int> all(m);
  for (int a = 0; a < m; ++a) all[a] = a;
  check.chi2 = SubsetChi2(d, c, all);
  check.chi2_rest = check.chi2;
  if (!(check.chi2 > threshold)) return check;
  // The chi2 splits into the held entries' marginal part and the rest's part given them, so
  // holding the entry that takes the most marginal chi2 leaves the least behind.
  std::vector<int> held, free = all;
  while (!free.empty() && (hold_all || check.chi2 - check.chi2_held > threshold)) {
    size_t best = 0;
    double best_chi2 = -1.0;
    for (size_t f = 0; f < free.size(); ++f) {
      std::vector<int> trial = held;
      trial.push_back(free[f]);
      const double chi2 = SubsetChi2(d, c, trial);
      if (chi2 > best_chi2) {
        best_chi2 = chi2;
        best = f;
      }
    }
    held.push_back(free[best]);
    free.erase(free.begin() + static_cast<std::ptrdiff_t>(best));
    check.chi2_held = best_chi2;
  }
  check.chi2_rest = free.empty() ? 0.0 : check.chi2 - check.chi2_held;
  for (int a : held) check.held.push_back(check.entries[a]);
  return check;
}

bool CombineTiltAndHeading(const Trajectory& tilt, const Trajectory& heading,
                           Trajectory* combined, std::string* error) {
  if (tilt.timestamp_s != heading.timestamp_s || tilt.q_world_body.size() != tilt.size() ||
      heading.q_world_body.size() != heading.size()) {
    *error = "CombineTiltAndHeading: the two trajectories must have the same samples (" +
             std::to_string(tilt.size()) + " and " + std::to_string(heading.size()) + ")";
    return false;
  }
  Trajectory out = heading;
  for (size_t i = 0; i < out.size(); ++i) {
    const Eigen::Quaterniond& q_tilt = tilt.q_world_body[i];
    const Eigen::Quaterniond delta = heading.q_world_body[i] * q_tilt.conjugate();
    // The twist about world z: delta's (w, z) part. Zero only for a half turn about a horizontal
    // axis, where the two disagree about the tilt itself: the sample keeps heading's orientation.
    const double norm = std::hypot(delta.w(), delta.z());
    if (!(norm > 1e-9)) continue;
    const Eigen::Quaterniond twist(delta.w() / norm, 0.0, 0.0, delta.z() / norm);
    out.q_world_body[i] = (twist * q_tilt).normalized();
  }
  *combined = std::move(out);
  return true;
}

}  // namespace detail
}  // namespace orientrack
