// Orientation error figures, exactly as ../shared/data/README.md defines them.
//
// For an estimate q_est (world <- body) against truth q_gt, RMSE in degrees over the scored samples:
// - raw total: angle of R_gt^T R_est, no alignment;
// - inclination: tilt part of the world-frame error e = q_est * q_gt^-1 (angle of its non-vertical
//   part: e = e_heading(z) * e_tilt, angle of e_tilt);
// - heading: vertical-axis part of e after removing one constant heading offset (the circular mean
//   of the heading errors over the trial);
// - total: angle of e after removing that same constant heading offset.
// ECE truth is matched at VICON timestamps (estimate slerped there; truth samples outside the
// estimate's time span or invalid are skipped). BROAD truth is scored per sample where `scored`.
#ifndef ORIENTRACK_EVAL_METRICS_H_
#define ORIENTRACK_EVAL_METRICS_H_

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/recordings.h"

namespace orientrack {

struct ErrorFigures {
  double raw_total_deg = 0.0;
  double total_deg = 0.0;
  double inclination_deg = 0.0;
  double heading_deg = 0.0;
  double heading_offset_deg = 0.0;  // the constant removed
  // The whole error after removing one constant world rotation W (not only its heading): how
  // well the estimate's shape matches, whatever its world frame (a panorama turned as a whole
  // is not ghosted). W is the chordal mean of e = q_est * q_gt^-1: W^-1 * q_est ~ q_gt.
  double aligned_total_deg = 0.0;
  Eigen::Quaterniond world_alignment = Eigen::Quaterniond::Identity();  // W
  size_t samples = 0;               // scored truth samples
};

// Per-sample series for plots (degrees, at the scored truth times).
struct ErrorSeries {
  std::vector<double> timestamp_s;
  std::vector<double> total_error_deg;        // after heading offset removal
  std::vector<double> inclination_error_deg;
  std::vector<double> heading_error_deg;      // after heading offset removal
  std::vector<Eigen::Vector3d> estimate_rpy_deg;  // roll, pitch, yaw of the estimate
  std::vector<Eigen::Vector3d> truth_rpy_deg;
};

// False (with *error) when no truth sample can be scored.
[[nodiscard]] bool EvaluateTrajectory(const Trajectory& estimate, const GroundTruth& truth,
                                      ErrorFigures* figures, std::string* error,
                                      ErrorSeries* series = nullptr);

// The scores as evaluate_trajectory prints them (and the Python package's evaluate() returns them),
// in this order: raw_total_deg, total_deg, inclination_deg, heading_deg, heading_offset_deg,
// aligned_total_deg, samples, truth_invalid (truth samples that are not valid).
nlohmann::ordered_json ScoresToJson(const ErrorFigures& figures, const GroundTruth& truth);

}  // namespace orientrack

#endif  // ORIENTRACK_EVAL_METRICS_H_
