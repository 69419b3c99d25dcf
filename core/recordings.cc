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
