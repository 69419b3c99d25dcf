#include "estimator/time_offset_search.h"

#include <cmath>
#include <sstream>

#include "core/quaternion.h"

namespace orientrack {

bool TimeOffsetSearchOptions::IsValid(std::string* error) const {
  auto fail = [error](const char* field, double value, const char* rule) {
    std::ostringstream message;
    message << "TimeOffsetSearchOptions::" << field << " = " << value << ": " << rule;
    *error = message.str();
    return false;
  };
  if (!(max_abs_offset_s > 0) || !std::isfinite(max_abs_offset_s)) {
    return fail("max_abs_offset_s", max_abs_offset_s, "must be > 0");
  }
  if (!(step_s > 0) || !(step_s < max_abs_offset_s)) {
    return fail("step_s", step_s, "must be > 0 and below max_abs_offset_s");
  }
  if (!(huber_rad > 0) || !std::isfinite(huber_rad)) {
    return fail("huber_rad", huber_rad, "must be > 0");
  }
  return true;
}

bool SearchTimeOffset(const Trajectory& body, const std::vector<MeasuredTurn>& turns,
                      const TimeOffsetSearchOptions& options, TimeOffsetSearchResult* result,
                      std::string* error) {
  if (!options.IsValid(error)) return false;
  for (size_t m = 0; m < turns.size(); ++m) {
    const MeasuredTurn& turn = turns[m];
    if (!std::isfinite(turn.t_a_s) || !std::isfinite(turn.t_b_s) || !(turn.t_a_s < turn.t_b_s) ||
        !(turn.angle_rad >= 0) || !std::isfinite(turn.angle_rad)) {
      *error = "time offset search: turn " + std::to_string(m) +
               ": timestamps not finite and increasing, or angle not finite and >= 0";
      return false;
    }
  }
  // Only the turns inside the body trajectory at every offset count, so that each offset is
  // scored on the same turns.
  std::vector<const MeasuredTurn*> inside;
  if (body.size() >= 2) {
    for (const MeasuredTurn& turn : turns) {
      if (turn.t_a_s - options.max_abs_offset_s >= body.timestamp_s.front() &&
          turn.t_b_s + options.max_abs_offset_s <= body.timestamp_s.back()) {
        inside.push_back(&turn);
      }
    }
  }
  if (inside.empty()) {
    *error = "time offset search: no measured turn lies inside the body trajectory";
    return false;
  }
  const double c2 = options.huber_rad * options.huber_rad;
  auto misfit = [&](double offset_s) {
    double sum = 0.0;
    for (const MeasuredTurn* turn : inside) {
      Eigen::Quaterniond q_a, q_b;
      // Inside by construction; Interpolate cannot fail here.
      (void)body.Interpolate(turn->t_a_s - offset_s, &q_a);
      (void)body.Interpolate(turn->t_b_s - offset_s, &q_b);
      const double d = AngleBetween(q_a, q_b) - turn->angle_rad;
      sum += c2 * (std::sqrt(1.0 + d * d / c2) - 1.0);
    }
    return sum / static_cast<double>(inside.size());
  };
  const int half = static_cast<int>(std::floor(options.max_abs_offset_s / options.step_s));
  std::vector<double> f(2 * half + 1);
  int best = 0;
  for (int k = 0; k <= 2 * half; ++k) {
    f[k] = misfit((k - half) * options.step_s);
    if (f[k] < f[best]) best = k;
  }
  double offset_s = (best - half) * options.step_s;
  result->at_search_limit = best == 0 || best == 2 * half;
  if (!result->at_search_limit) {
    const double curvature = f[best - 1] - 2.0 * f[best] + f[best + 1];
    if (curvature > 0) offset_s += 0.5 * options.step_s * (f[best - 1] - f[best + 1]) / curvature;
  }
  result->time_offset_s = offset_s;
  result->turns_used = static_cast<int>(inside.size());
  result->misfit_at_best = misfit(offset_s);
  result->misfit_at_zero = f[half];
  return true;
}

}  // namespace orientrack
