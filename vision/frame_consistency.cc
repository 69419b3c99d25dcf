#include "vision/frame_consistency.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <sstream>

#include <Eigen/SVD>
#include <opencv2/core.hpp>

#include "core/quaternion.h"

namespace orientrack::vision {
namespace {

// Mean absolute difference of two frames over every 4th pixel of every 4th row, all channels.
double MeanAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  constexpr int kStride = 4;
  const int channels = a.channels();
  double sum = 0.0;
  int64_t count = 0;
  for (int r = 0; r < a.rows; r += kStride) {
    const uint8_t* pa = a.ptr<uint8_t>(r);
    const uint8_t* pb = b.ptr<uint8_t>(r);
    for (int c = 0; c < a.cols; c += kStride) {
      for (int ch = 0; ch < channels; ++ch) {
        sum += std::abs(static_cast<int>(pa[c * channels + ch]) - pb[c * channels + ch]);
        ++count;
      }
    }
  }
  return count > 0 ? sum / static_cast<double>(count) : 0.0;
}

// The body's orientation at t, clamped to the trajectory's span.
Eigen::Quaterniond BodyAt(const Trajectory& body, double t_s) {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  (void)body.Interpolate(std::clamp(t_s, body.timestamp_s.front(), body.timestamp_s.back()), &q);
  return q;
}

// The body's turn rate at t [rad/s], over +-5 ms.
double RateAt(const Trajectory& body, double t_s) {
  constexpr double kHalfWindowS = 5e-3;
  return AngleBetween(BodyAt(body, t_s - kHalfWindowS), BodyAt(body, t_s + kHalfWindowS)) /
         (2.0 * kHalfWindowS);
}

}  // namespace

bool FrameConsistencyOptions::IsValid(std::string* error) const {
  auto fail = [error](const char* field, double value, const char* rule) {
    std::ostringstream message;
    message << "FrameConsistencyOptions::" << field << " = " << value << ": " << rule;
    *error = message.str();
    return false;
  };
  const struct {
    const char* field;
    double value;
    bool positive;
  } checks[] = {
      {"repeat_max_mean_abs_diff", repeat_max_mean_abs_diff, false},
      {"repeat_min_turn_px", repeat_min_turn_px, true},
      {"floor_rad", floor_rad, true},
      {"turn_fraction", turn_fraction, false},
      {"time_offset_sigma_s", time_offset_sigma_s, false},
      {"bias_sigma_rad_s", bias_sigma_rad_s, false},
      {"max_sigmas", max_sigmas, true},
      {"neighbourhood_s", neighbourhood_s, true},
      {"max_neighbourhood_fraction", max_neighbourhood_fraction, false},
  };
  for (const auto& check : checks) {
    if (!std::isfinite(check.value)) return fail(check.field, check.value, "must be finite");
    if (check.positive ? !(check.value > 0) : !(check.value >= 0)) {
      return fail(check.field, check.value, check.positive ? "must be > 0" : "must be >= 0");
    }
  }
  if (max_neighbourhood_fraction > 1.0) {
    return fail("max_neighbourhood_fraction", max_neighbourhood_fraction, "must be in [0, 1]");
  }
  return true;
}

bool CheckFrameConsistency(const std::vector<cv::Mat>& frames,
                           const std::vector<double>& frame_timestamp_s,
                           const std::vector<int>& prior_segment, const FeatureTracks& tracks,
                           const Trajectory& body, double time_offset_s, double pixel_angle_rad,
                           const FrameConsistencyOptions& options,
                           FrameConsistencyReport* report, std::string* error) {
  const auto start = std::chrono::steady_clock::now();
  *report = FrameConsistencyReport();
  if (!options.IsValid(error)) return false;
  const size_t n = frames.size();
  if (frame_timestamp_s.size() != n || (!prior_segment.empty() && prior_segment.size() != n) ||
      body.size() < 2 || !(pixel_angle_rad > 0)) {
    *error = "CheckFrameConsistency: " + std::to_string(n) + " frames, " +
             std::to_string(frame_timestamp_s.size()) + " timestamps, " +
             std::to_string(prior_segment.size()) + " segments, " + std::to_string(body.size()) +
             " body samples";
    return false;
  }
  auto segment = [&prior_segment](int k) { return prior_segment.empty() ? 0 : prior_segment[k]; };
  auto capture = [&](int k) { return BodyAt(body, frame_timestamp_s[k] - time_offset_s); };

  // Repeats: a frame equal to its predecessor while the camera turned.
  std::vector<int> repeats(n, -1);
  for (size_t k = 1; k < n; ++k) {
    if (segment(static_cast<int>(k)) != segment(static_cast<int>(k - 1))) continue;
    if (frames[k].size() != frames[k - 1].size() || frames[k].type() != frames[k - 1].type()) {
      continue;
    }
    const double turn_rad = AngleBetween(capture(static_cast<int>(k - 1)), capture(static_cast<int>(k)));
    if (turn_rad <= options.repeat_min_turn_px * pixel_angle_rad) continue;
    if (MeanAbsDiff(frames[k], frames[k - 1]) > options.repeat_max_mean_abs_diff) continue;
    repeats[k] = repeats[k - 1] >= 0 ? repeats[k - 1] : static_cast<int>(k - 1);
  }

  // The verified pairs' rotations against the body's. The rig X = R_body_camera turns the body's
  // relative rotation into the camera's, R_a_b = X^T R_body_a_b X, so rotation vectors map as
  // v_camera = X^T v_body: X from the pairs themselves (a least-squares rotation, refitted
  // without the pairs whose fit is far off: faulty frames' pairs are a minority), then each
  // pair's misfit is the angle between its rotation and the body's turned by X.
  struct Tested {
    int a, b;
    Eigen::Vector3d v_body, v_camera;
    double sigma_rad;
    bool consistent;
  };
  std::vector<Tested> tested;
  for (const VerifiedPair& pair : tracks.pairs) {
    const int a = pair.frame_a, b = pair.frame_b;
    if (a < 0 || b < 0 || a >= static_cast<int>(n) || b >= static_cast<int>(n)) continue;
    if (segment(a) != segment(b) || repeats[a] >= 0 || repeats[b] >= 0) continue;
    const double t_a = frame_timestamp_s[a] - time_offset_s;
    const double t_b = frame_timestamp_s[b] - time_offset_s;
    Tested t{a, b, Log<double>(capture(a).conjugate() * capture(b)),
             Log<double>(Eigen::Quaterniond(pair.R_a_b).normalized()), 0.0, true};
    t.sigma_rad = options.floor_rad + options.turn_fraction * t.v_body.norm() +
                  options.time_offset_sigma_s * (RateAt(body, t_a) + RateAt(body, t_b)) +
                  options.bias_sigma_rad_s * std::abs(t_b - t_a);
    tested.push_back(t);
  }
  Eigen::Matrix3d X = Eigen::Matrix3d::Identity();
  std::vector<bool> in_fit(tested.size(), true);
  auto misfit = [&X](const Tested& t) {
    return AngleBetween(Exp<double>(Eigen::Vector3d(X.transpose() * t.v_body)),
                        Exp<double>(t.v_camera));
  };
  for (int round = 0; round < 3; ++round) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();  // sum of v_body v_camera^T over the fit
    for (size_t i = 0; i < tested.size(); ++i) {
      if (in_fit[i]) H += tested[i].v_body * tested[i].v_camera.transpose();
    }
    // X maximises sum v_camera . X^T v_body = trace(X^T H): X = U V^T of H = U S V^T.
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
    d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
    if (svd.singularValues()(1) > 0) X = svd.matrixU() * d * svd.matrixV().transpose();
    for (size_t i = 0; i < tested.size(); ++i) {
      in_fit[i] = misfit(tested[i]) <= options.max_sigmas * tested[i].sigma_rad;
    }
  }
  for (Tested& t : tested) {
    t.consistent = misfit(t) <= options.max_sigmas * t.sigma_rad;
    ++report->pairs_tested;
    if (!t.consistent) ++report->pairs_inconsistent;
    report->pairs.push_back({t.a, t.b, misfit(t), t.sigma_rad});
  }
  report->q_body_camera = Eigen::Quaterniond(X).normalized();

  // Frames out one at a time: the most inconsistent pairs first, while some frame has more
  // inconsistent than consistent pairs left.
  std::vector<bool> removed(n, false);
  std::vector<int> bad(n, 0), good(n, 0);
  for (const Tested& t : tested) {
    (t.consistent ? good : bad)[t.a]++;
    (t.consistent ? good : bad)[t.b]++;
  }
  std::set<int> inconsistent;
  // The inconsistent fraction of the frames around k (within neighbourhood_s on the camera
  // clock, k itself and removed frames left out), their median: where the IMU itself is wrong
  // (an undetected gyro dropout) every frame disagrees with it, and none stands out.
  auto neighbourhood_fraction = [&](size_t k) {
    std::vector<double> fractions;
    for (size_t j = 0; j < n; ++j) {
      if (j == k || removed[j] || bad[j] + good[j] == 0) continue;
      if (std::abs(frame_timestamp_s[j] - frame_timestamp_s[k]) > options.neighbourhood_s) continue;
      fractions.push_back(static_cast<double>(bad[j]) / (bad[j] + good[j]));
    }
    if (fractions.empty()) return 0.0;
    std::nth_element(fractions.begin(), fractions.begin() + fractions.size() / 2, fractions.end());
    return fractions[fractions.size() / 2];
  };
  while (true) {
    int worst = -1;
    for (size_t k = 0; k < n; ++k) {
      if (removed[k] || bad[k] == 0 || bad[k] <= good[k]) continue;
      if (neighbourhood_fraction(k) > options.max_neighbourhood_fraction) continue;
      if (worst < 0 || bad[k] - good[k] > bad[worst] - good[worst]) worst = static_cast<int>(k);
    }
    if (worst < 0) break;
    removed[worst] = true;
    inconsistent.insert(worst);
    for (const Tested& t : tested) {
      if (t.a != worst && t.b != worst) continue;
      const int other = t.a == worst ? t.b : t.a;
      if (removed[other]) continue;
      (t.consistent ? good : bad)[other]--;
    }
  }

  for (size_t k = 0; k < n; ++k) {
    if (repeats[k] >= 0) {
      report->inconsistent.push_back(
          {static_cast<int>(k), "repeats frame " + std::to_string(repeats[k]), repeats[k]});
    } else if (inconsistent.count(static_cast<int>(k)) > 0) {
      report->inconsistent.push_back({static_cast<int>(k), "inconsistent with the gyro", -1});
    }
  }
  report->check_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return true;
}

void RemoveFrames(const std::vector<InconsistentFrame>& frames, FeatureTracks* tracks) {
  if (frames.empty()) return;
  std::set<int> drop;
  for (const InconsistentFrame& f : frames) drop.insert(f.frame);
  tracks->observations.erase(
      std::remove_if(tracks->observations.begin(), tracks->observations.end(),
                     [&drop](const BearingObservation& o) { return drop.count(o.frame) > 0; }),
      tracks->observations.end());
  tracks->pairs.erase(std::remove_if(tracks->pairs.begin(), tracks->pairs.end(),
                                     [&drop](const VerifiedPair& p) {
                                       return drop.count(p.frame_a) > 0 || drop.count(p.frame_b) > 0;
                                     }),
                      tracks->pairs.end());
  tracks->frame_pairs = static_cast<int>(tracks->pairs.size());
  tracks->loop_pairs = static_cast<int>(
      std::count_if(tracks->pairs.begin(), tracks->pairs.end(),
                    [](const VerifiedPair& p) { return p.loop; }));
}

}  // namespace orientrack::vision
