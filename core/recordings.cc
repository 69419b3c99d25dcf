#include "core/recordings.h"

#include <algorithm>
#include <iterator>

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

}  // namespace orientrack
