// SearchTimeOffset: the camera's clock offset from turn angles alone, whatever R_body_camera.
#include "estimator/time_offset_search.h"

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/quaternion.h"

namespace orientrack {
namespace {

// 20 s at 200 Hz: a body swinging about a tilted axis with a varying rate (so that the turn
// between two instants depends on when they are).
Trajectory Swinging(double rate_variation) {
  Trajectory body;
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  const double dt_s = 0.005;
  for (int i = 0; i < 4000; ++i) {
    const double t = i * dt_s;
    body.timestamp_s.push_back(t);
    body.q_world_body.push_back(q);
    const double rate = 1.0 + rate_variation * std::sin(2.0 * t) * std::sin(0.7 * t);
    const Eigen::Vector3d axis(0.3, std::sin(0.2 * t), 1.0);
    q = (q * Exp<double>(rate * dt_s * axis.normalized())).normalized();
  }
  return body;
}

// Turns between frames 1 and 2 apart at 10 Hz from t = 1 s, seen by a camera whose clock reads
// capture instant + offset_s; angle noise noise_rad.
std::vector<MeasuredTurn> Turns(const Trajectory& body, double offset_s, double noise_rad,
                                std::mt19937* rng) {
  std::normal_distribution<double> noise(0.0, noise_rad);
  std::vector<MeasuredTurn> turns;
  for (int j = 10; j < 190; ++j) {
    for (const int step : {1, 2}) {
      const double t_a = 0.1 * j, t_b = 0.1 * (j + step);
      Eigen::Quaterniond q_a, q_b;
      if (!body.Interpolate(t_a, &q_a) || !body.Interpolate(t_b, &q_b)) continue;
      turns.push_back({t_a + offset_s, t_b + offset_s, AngleBetween(q_a, q_b) + noise(*rng)});
    }
  }
  return turns;
}

TEST(SearchTimeOffset, FindsTheOffsetWithinAMillisecond) {
  const Trajectory body = Swinging(0.8);
  std::mt19937 rng(1);
  for (const double offset_s : {0.035, -0.12, 0.0}) {
    const std::vector<MeasuredTurn> turns = Turns(body, offset_s, 2e-4, &rng);
    TimeOffsetSearchResult found;
    std::string error;
    ASSERT_TRUE(SearchTimeOffset(body, turns, {}, &found, &error)) << error;
    EXPECT_NEAR(found.time_offset_s, offset_s, 1e-3);
    EXPECT_GT(found.turns_used, 300);
    EXPECT_LE(found.misfit_at_best, found.misfit_at_zero);
    EXPECT_FALSE(found.at_search_limit);
  }
  // An offset beyond the searched range ends at its limit, and says so.
  std::mt19937 rng2(7);
  TimeOffsetSearchOptions narrow;
  narrow.max_abs_offset_s = 0.05;
  TimeOffsetSearchResult found;
  std::string error;
  ASSERT_TRUE(SearchTimeOffset(body, Turns(body, 0.12, 2e-4, &rng2), narrow, &found, &error))
      << error;
  EXPECT_TRUE(found.at_search_limit);
  EXPECT_NEAR(found.time_offset_s, 0.05, 1e-9);
}

TEST(SearchTimeOffset, WrongTurnsDoNotMoveIt) {
  const Trajectory body = Swinging(0.8);
  std::mt19937 rng(2);
  std::vector<MeasuredTurn> turns = Turns(body, 0.035, 2e-4, &rng);
  for (size_t m = 0; m < turns.size(); m += 10) turns[m].angle_rad += 0.3;  // every tenth
  TimeOffsetSearchResult found;
  std::string error;
  ASSERT_TRUE(SearchTimeOffset(body, turns, {}, &found, &error)) << error;
  EXPECT_NEAR(found.time_offset_s, 0.035, 2e-3);
}

TEST(SearchTimeOffset, AConstantRateLeavesTheMisfitFlat) {
  const Trajectory body = Swinging(0.0);  // the axis still turns, the rate does not
  std::mt19937 rng(3);
  const std::vector<MeasuredTurn> turns = Turns(body, 0.035, 0.0, &rng);
  TimeOffsetSearchResult found;
  std::string error;
  ASSERT_TRUE(SearchTimeOffset(body, turns, {}, &found, &error)) << error;
  EXPECT_LT(found.misfit_at_zero, 1e-8);
}

TEST(SearchTimeOffset, RefusesBadInput) {
  const Trajectory body = Swinging(0.8);
  TimeOffsetSearchResult found;
  std::string error;
  EXPECT_FALSE(SearchTimeOffset(body, {{2.0, 1.0, 0.1}}, {}, &found, &error));
  EXPECT_NE(error.find("turn 0"), std::string::npos) << error;
  EXPECT_FALSE(SearchTimeOffset(body, {{1.0, 2.0, std::nan("")}}, {}, &found, &error));
  EXPECT_FALSE(SearchTimeOffset(body, {{100.0, 101.0, 0.1}}, {}, &found, &error));
  EXPECT_NE(error.find("no measured turn"), std::string::npos) << error;
  EXPECT_FALSE(SearchTimeOffset(Trajectory(), {{1.0, 2.0, 0.1}}, {}, &found, &error));
  TimeOffsetSearchOptions options;
  options.step_s = 1.0;
  EXPECT_FALSE(SearchTimeOffset(body, {{1.0, 2.0, 0.1}}, options, &found, &error));
  EXPECT_NE(error.find("step_s"), std::string::npos) << error;
}

}  // namespace
}  // namespace orientrack
