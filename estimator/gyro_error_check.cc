#include "estimator/gyro_error_check.h"

#include <Eigen/Cholesky>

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

}  // namespace detail
}  // namespace orientrack
