#ifndef ORIENTRACK_ESTIMATOR_GYRO_ERROR_CHECK_H_
#define ORIENTRACK_ESTIMATOR_GYRO_ERROR_CHECK_H_

// The per-log check of a fitted gyro error model against the device's (ModelOptions::
// gyro_error_check_mean): how far the log's own fit lies from the device in the fit's posterior
// covariance, and which entries to hold at the device's when it lies too far.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/recordings.h"

namespace orientrack {
namespace detail {

struct GyroErrorCheck {
  std::vector<int> entries;  // the fitted entries of theta (GyroErrorBasis order) the check saw
  double chi2 = 0.0;         // d^T C^-1 d over them, d = fit - device
  // Entries of theta (GyroErrorBasis order) to hold at the device's, most deviating first; empty
  // when chi2 is within the threshold.
  std::vector<int> held;
  double chi2_held = 0.0;    // the held entries' own (marginal) chi2
  double chi2_rest = 0.0;    // the others' chi2 given the held ones at the device's: chi2 - chi2_held
};

// theta and device: the fit and the device's values; covariance: the fit's posterior covariance
// of theta (zero rows for entries the fit held). Above `threshold`, hold_all puts every fitted
// entry in `held`; otherwise entries are held one at a time, each time the one that takes the
// most chi2 with it (given those already held), until the rest's conditional chi2 is within the
// threshold: an entry moves away from the device only as far as the log's data support.
GyroErrorCheck CheckGyroErrorFit(const Eigen::Matrix<double, 9, 1>& theta,
                                 const Eigen::Matrix<double, 9, 1>& device,
                                 const Eigen::Matrix<double, 9, 9>& covariance, double threshold,
                                 bool hold_all);

// Each sample's orientation with the tilt of `tilt` (its gravity direction in the body) and the
// heading of `heading`: tilt's orientation turned about the world's z axis by the twist (about z)
// of heading * tilt^-1. Where a check rejected a log's fit, the fit's tilt is kept (the
// accelerometer measures the tilt whatever the gyro errors) and the heading, which nothing but the
// gyro measures, is the re-solve's. The two must have the same timestamps (the same log); the
// sigmas are heading's.
[[nodiscard]] bool CombineTiltAndHeading(const Trajectory& tilt, const Trajectory& heading,
                                         Trajectory* combined, std::string* error);

}  // namespace detail
}  // namespace orientrack

#endif  // ORIENTRACK_ESTIMATOR_GYRO_ERROR_CHECK_H_
