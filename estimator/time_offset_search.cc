#include "estimator/time_offset_search.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <sstream>
#include <thread>
#include <vector>

#include "core/quaternion.h"

namespace orientrack {
namespace {

// The body's orientation (Trajectory::Interpolate's slerp between the samples around t) for
// instants that only move back: the bracket walks back from where it was.
class BackwardInterpolator {
 public:
  // `latest_s`: no later instant is asked for; inside the trajectory.
  BackwardInterpolator(const Trajectory& body, double latest_s)
      : body_(body),
        upper_(static_cast<size_t>(
            std::upper_bound(body.timestamp_s.begin(), body.timestamp_s.end(), latest_s) -
            body.timestamp_s.begin())) {}

  // t_s inside the trajectory, no later than the instant before.
  Eigen::Quaterniond At(double t_s) {
    const std::vector<double>& t = body_.timestamp_s;
    while (upper_ > 1 && t[upper_ - 1] > t_s) --upper_;
    if (upper_ >= t.size()) return body_.q_world_body.back();  // t == back()
    const size_t lower = upper_ - 1;
    const double span_s = t[upper_] - t[lower];
    const double fraction = span_s > 0.0 ? (t_s - t[lower]) / span_s : 0.0;
    return Slerp(body_.q_world_body[lower], body_.q_world_body[upper_], fraction);
  }

 private:
  const Trajectory& body_;
  size_t upper_;  // the first sample after the last instant asked for
};

}  // namespace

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
  const int num_offsets = 2 * half + 1;
  // The grid turn by turn: as the offset grows, both instants move back, so each one's bracket
  // of samples walks back from the last (no search per offset). Turns in fixed blocks, each
  // block's sums of its own, added in block order: the same figures on any number of threads.
  constexpr size_t kTurnsPerBlock = 64;
  const size_t num_blocks = (inside.size() + kTurnsPerBlock - 1) / kTurnsPerBlock;
  std::vector<std::vector<double>> block_sums(num_blocks, std::vector<double>(num_offsets, 0.0));
  auto score_block = [&](size_t block) {
    std::vector<double>& sums = block_sums[block];
    const size_t end = std::min(inside.size(), (block + 1) * kTurnsPerBlock);
    for (size_t m = block * kTurnsPerBlock; m < end; ++m) {
      const MeasuredTurn& turn = *inside[m];
      BackwardInterpolator at_a(body, turn.t_a_s + half * options.step_s);
      BackwardInterpolator at_b(body, turn.t_b_s + half * options.step_s);
      for (int k = 0; k < num_offsets; ++k) {
        const double offset_s = (k - half) * options.step_s;
        const double d = AngleBetween(at_a.At(turn.t_a_s - offset_s),
                                      at_b.At(turn.t_b_s - offset_s)) -
                         turn.angle_rad;
        sums[k] += c2 * (std::sqrt(1.0 + d * d / c2) - 1.0);
      }
    }
  };
  const size_t num_threads =
      std::min<size_t>(num_blocks, std::max(1u, std::thread::hardware_concurrency()));
  std::atomic<size_t> next_block{0};
  auto work = [&] {
    for (size_t block = next_block++; block < num_blocks; block = next_block++) score_block(block);
  };
  std::vector<std::thread> workers;
  for (size_t w = 1; w < num_threads; ++w) workers.emplace_back(work);
  work();
  for (std::thread& worker : workers) worker.join();
  std::vector<double> f(num_offsets, 0.0);
  for (const std::vector<double>& sums : block_sums) {
    for (int k = 0; k < num_offsets; ++k) f[k] += sums[k];
  }
  int best = 0;
  for (int k = 0; k < num_offsets; ++k) {
    f[k] /= static_cast<double>(inside.size());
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
