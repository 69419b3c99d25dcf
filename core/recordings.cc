#include "core/recordings.h"

#include <algorithm>
#include <iterator>
#include <string>
#include <utility>

#include "core/quaternion.h"

namespace orientrack {

size_t GroundTruth::NumValid() const {
  return static_cast<size_t>(
      std::count_if(valid.begin(), valid.end(), [](uint8_t v) { return v != 0; }));
}

bool Trajectory::Interpolate(double t_s, Eigen::Quaterniond* q_world_body_at_t) const {
  if (timestamp_s.empty() || q_world_body.size() != timestamp_s.size()) return false;
  if (!(t_s >= timestamp_s.front() && t_s <= timestamp_s.back())) return false;  // also NaN
  // First sample strictly after t; t lies in [timestamp_s[upper - 1], timestamp_s[upper]).
  const auto upper_it = std::upper_bound(timestamp_s.begin(), timestamp_s.end(), t_s);
  if (upper_it == timestamp_s.end()) {  // t == back()
    *q_world_body_at_t = q_world_body.back();
    return true;
  }
  const size_t upper = static_cast<size_t>(std::distance(timestamp_s.begin(), upper_it));
  const size_t lower = upper - 1;  // upper >= 1 because t >= front()
  const double span_s = timestamp_s[upper] - timestamp_s[lower];
  const double fraction = span_s > 0.0 ? (t_s - timestamp_s[lower]) / span_s : 0.0;
  *q_world_body_at_t = Slerp(q_world_body[lower], q_world_body[upper], fraction);
  return true;
}

bool TrajectoryFromGroundTruth(const GroundTruth& truth, Trajectory* trajectory,
                               std::string* error) {
  Trajectory result;
  const size_t n = std::min({truth.size(), truth.q_world_body.size(), truth.valid.size()});
  for (size_t k = 0; k < n; ++k) {
    if (!truth.valid[k]) continue;
    // Interpolation needs strictly increasing time: a repeated timestamp keeps its first sample.
    if (!result.timestamp_s.empty() && truth.timestamp_s[k] <= result.timestamp_s.back()) continue;
    result.timestamp_s.push_back(truth.timestamp_s[k]);
    result.q_world_body.push_back(truth.q_world_body[k]);
  }
  if (result.timestamp_s.empty()) {
    *error =
        truth.source + ": no valid samples (all " + std::to_string(truth.size()) + " are invalid)";
    return false;
  }
  *trajectory = std::move(result);
  return true;
}

size_t RepairLateTimestamps(Trajectory* trajectory) {
  constexpr size_t kSpanSamples = 20;  // the period from 20 intervals at a time
  constexpr size_t kWindow = 8;        // a stamp is bounded by the next 8 stamps
  const std::vector<double>& t = trajectory->timestamp_s;
  const size_t n = t.size();
  if (n <= kSpanSamples) return 0;
  // A gap: over 3 median intervals.
  std::vector<double> intervals(n - 1);
  for (size_t k = 0; k + 1 < n; ++k) intervals[k] = t[k + 1] - t[k];
  std::vector<double> sorted = intervals;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double max_interval_s = 3.0 * sorted[sorted.size() / 2];
  // The period: the median of kSpanSamples-interval spans without a gap, divided by their
  // count (a late stamp moves a span's end, not the median of many; a dropped sample is rare).
  std::vector<double> periods;
  size_t run_start = 0;  // first sample after the last gap
  for (size_t k = 0; k + 1 < n; ++k) {
    if (intervals[k] > max_interval_s) run_start = k + 1;
    if (k + 1 >= run_start + kSpanSamples) {
      periods.push_back((t[k + 1] - t[k + 1 - kSpanSamples]) / kSpanSamples);
    }
  }
  if (periods.empty()) return 0;
  std::nth_element(periods.begin(), periods.begin() + periods.size() / 2, periods.end());
  const double period_s = periods[periods.size() / 2];
  // Each stamp at most each of the next stamps (within its run) minus their distance in periods;
  // moved when that is more than a hundredth of a period earlier (rounding is not lateness).
  std::vector<double> repaired = t;
  size_t moved = 0;
  for (size_t k = 0; k + 1 < n; ++k) {
    double bound_s = t[k];
    for (size_t j = k + 1; j < n && j <= k + kWindow && intervals[j - 1] <= max_interval_s; ++j) {
      bound_s = std::min(bound_s, t[j] - static_cast<double>(j - k) * period_s);
    }
    if (bound_s < t[k] - 1e-2 * period_s) repaired[k] = bound_s;
  }
  // Strictly increasing, as before (within a run the bound keeps a period between neighbours).
  for (size_t k = n - 1; k-- > 0;) {
    if (repaired[k] >= repaired[k + 1]) repaired[k] = repaired[k + 1] - 0.5 * period_s;
  }
  for (size_t k = 0; k < n; ++k) moved += repaired[k] < t[k];
  trajectory->timestamp_s = std::move(repaired);
  return moved;
}

GroundTruth GroundTruthFromTrajectory(const Trajectory& trajectory, const std::string& source) {
  GroundTruth truth;
  truth.source = source;
  truth.timestamp_s = trajectory.timestamp_s;
  truth.q_world_body = trajectory.q_world_body;
  truth.valid.assign(trajectory.size(), 1);
  truth.scored = truth.valid;
  return truth;
}

}  // namespace orientrack
