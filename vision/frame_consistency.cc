#include "vision/frame_consistency.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>

#include "core/nearest_rotation.h"
#include "core/option_error.h"
#include "core/quaternion.h"
#include "core/units.h"
#include "vision/photometric_alignment.h"

namespace orientrack::vision {
namespace {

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

double FrameDifference(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type() || a.depth() != CV_8U) return -1.0;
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

bool FrameConsistencyOptions::IsValid(std::string* error) const {
  constexpr char kType[] = "FrameConsistencyOptions";
  if (!CheckRanges(kType,
                   {{"repeat_max_mean_abs_diff", repeat_max_mean_abs_diff, false},
                    {"repeat_min_turn_px", repeat_min_turn_px, true},
                    {"floor_rad", floor_rad, true},
                    {"turn_fraction", turn_fraction, false},
                    {"time_offset_sigma_s", time_offset_sigma_s, false},
                    {"bias_sigma_rad_s", bias_sigma_rad_s, false},
                    {"max_span_s", max_span_s, true},
                    {"max_sigmas", max_sigmas, true},
                    {"max_bridging_fraction", max_bridging_fraction, false},
                    {"cut_off_min_match_fraction", cut_off_min_match_fraction, false},
                    {"borrowed_view_max_span_s", borrowed_view_max_span_s, true},
                    {"borrowed_view_min_turn_deg", borrowed_view_min_turn_deg, true}},
                   error)) {
    return false;
  }
  if (max_island_frames < 2) {
    return FailOption(kType, "max_island_frames", max_island_frames, "must be >= 2", error);
  }
  if (max_bridged_run_frames < 0 || max_bridged_run_frames > 30) {
    return FailOption(kType, "max_bridged_run_frames", max_bridged_run_frames,
                      "must be in [0, 30]", error);
  }
  if (max_bridging_fraction > 1.0) {
    return FailOption(kType, "max_bridging_fraction", max_bridging_fraction, "must be in [0, 1]",
                      error);
  }
  if (cut_off_min_match_fraction > 1.0) {
    return FailOption(kType, "cut_off_min_match_fraction", cut_off_min_match_fraction,
                      "must be in [0, 1]", error);
  }
  return true;
}

bool CheckFrameConsistency(const std::vector<cv::Mat>& frames,
                           const std::vector<double>& frame_timestamp_s,
                           const std::vector<int>& prior_segment, const FeatureTracks& tracks,
                           const Trajectory& body, double time_offset_s, double pixel_angle_rad,
                           const FrameConsistencyOptions& options, FrameConsistencyReport* report,
                           std::string* error) {
  std::vector<double> difference(frames.size(), -1.0);
  for (size_t k = 1; k < frames.size(); ++k) {
    difference[k] = FrameDifference(frames[k], frames[k - 1]);
  }
  return CheckFrameConsistency(difference, frame_timestamp_s, prior_segment, tracks, body,
                               time_offset_s, pixel_angle_rad, options, report, error);
}

bool CheckFrameConsistency(const std::vector<double>& difference_to_previous,
                           const std::vector<double>& frame_timestamp_s,
                           const std::vector<int>& prior_segment, const FeatureTracks& tracks,
                           const Trajectory& body, double time_offset_s, double pixel_angle_rad,
                           const FrameConsistencyOptions& options, FrameConsistencyReport* report,
                           std::string* error) {
  const auto start = std::chrono::steady_clock::now();
  *report = FrameConsistencyReport();
  if (!options.IsValid(error)) return false;
  const size_t n = difference_to_previous.size();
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
    if (difference_to_previous[k] < 0.0) continue;
    const double turn_rad =
        AngleBetween(capture(static_cast<int>(k - 1)), capture(static_cast<int>(k)));
    if (turn_rad <= options.repeat_min_turn_px * pixel_angle_rad) continue;
    if (difference_to_previous[k] > options.repeat_max_mean_abs_diff) continue;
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
    if (std::abs(t_b - t_a) > options.max_span_s) continue;
    Tested t{a,
             b,
             Log<double>(capture(a).conjugate() * capture(b)),
             Log<double>(Eigen::Quaterniond(pair.R_a_b).normalized()),
             0.0,
             true};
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
    // X maximises sum v_camera . X^T v_body = trace(X^T H).
    if (H.norm() > 0) X = NearestRotation(H);
    for (size_t i = 0; i < tested.size(); ++i) {
      in_fit[i] = misfit(tested[i]) <= options.max_sigmas * tested[i].sigma_rad;
    }
  }
  for (Tested& t : tested) {
    const double misfit_rad = misfit(t);
    t.consistent = misfit_rad <= options.max_sigmas * t.sigma_rad;
    ++report->pairs_tested;
    if (!t.consistent) ++report->pairs_inconsistent;
    report->pairs.push_back({t.a, t.b, misfit_rad, t.sigma_rad});
  }
  // Each frame's tested pairs (indices into `tested`): pairs are at most max_span_s long, so a
  // frame has a few dozen.
  std::vector<std::vector<int>> pairs_of(n);
  for (size_t i = 0; i < tested.size(); ++i) {
    pairs_of[tested[i].a].push_back(static_cast<int>(i));
    pairs_of[tested[i].b].push_back(static_cast<int>(i));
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
  // A frame looks faulty while it has more inconsistent than consistent pairs left. Whether it
  // stands out, or the IMU is what is wrong there (an undetected gyro freeze: a run of frames
  // that all disagree with it alike):
  //  - the pairs that bridge it (a < k < b) between frames that do not look faulty: a faulty
  //    frame disagrees with the gyro while its neighbours agree across it; where the IMU is
  //    wrong, the bridging pairs disagree too. At most max_bridging_fraction inconsistent.
  //  - without such pairs, its run (the consecutive frames that look faulty with it): a burst of
  //    faulty frames is cut off from the frames around it (no consistent pair across the run's
  //    ends), a stretch where the IMU is wrong is not (the camera's view moves on smoothly, and
  //    some pair across its ends agrees with the gyro).
  auto looks_faulty = [&](int k) { return !removed[k] && bad[k] > 0 && bad[k] > good[k]; };
  auto stands_out = [&](int k) {
    // Bridging pairs start before k, within max_span_s of it.
    int bridging = 0, bridging_inconsistent = 0;
    for (int a = k - 1;
         a >= 0 && frame_timestamp_s[k] - frame_timestamp_s[a] <= options.max_span_s; --a) {
      if (removed[a] || looks_faulty(a)) continue;
      for (const int i : pairs_of[a]) {
        const Tested& t = tested[i];
        if (t.a != a || t.b <= k || removed[t.b] || looks_faulty(t.b)) continue;
        ++bridging;
        if (!t.consistent) ++bridging_inconsistent;
      }
    }
    if (bridging > 0) {
      return bridging_inconsistent <= options.max_bridging_fraction * bridging;
    }
    int first = k, last = k;
    while (first > 0 && looks_faulty(first - 1)) --first;
    while (last + 1 < static_cast<int>(n) && looks_faulty(last + 1)) ++last;
    for (int j = first; j <= last; ++j) {
      for (const int i : pairs_of[j]) {
        const Tested& t = tested[i];
        const int other = t.a == j ? t.b : t.a;
        if ((other >= first && other <= last) || removed[other]) continue;
        if (t.consistent) return false;  // connected to the frames around the run
      }
    }
    return true;
  };
  while (true) {
    int worst = -1;
    for (size_t k = 0; k < n; ++k) {
      if (!looks_faulty(static_cast<int>(k)) || !stands_out(static_cast<int>(k))) continue;
      if (worst < 0 || bad[k] - good[k] > bad[worst] - good[worst]) worst = static_cast<int>(k);
    }
    if (worst < 0) break;
    removed[worst] = true;
    inconsistent.insert(worst);
    for (const int i : pairs_of[worst]) {
      const Tested& t = tested[i];
      const int other = t.a == worst ? t.b : t.a;
      if (removed[other]) continue;
      (t.consistent ? good : bad)[other]--;
    }
  }

  // Islands: a burst of mis-stamped frames matches itself (the motion it shows is the motion of
  // another time, which may resemble the gyro's here) but nothing around it: a run of at most
  // max_island_frames frames, with pairs inside it, whose every pair to the frames around it
  // (at least two) is inconsistent.
  // Whether a tested pair joins frames a < b.
  auto joined = [&](int a, int b) {
    if (a < 0 || b >= static_cast<int>(n)) return false;
    for (const int i : pairs_of[a]) {
      if (tested[i].b == b) return true;
    }
    return false;
  };
  // Each frame's verified partners among the frames left, at any span (the front end tries the
  // pairs the IMU predicts to overlap, and loop pairs).
  std::vector<std::vector<int>> partners(n);
  for (const VerifiedPair& pair : tracks.pairs) {
    const int a = pair.frame_a, b = pair.frame_b;
    if (a < 0 || b < 0 || a >= static_cast<int>(n) || b >= static_cast<int>(n)) continue;
    if (removed[a] || removed[b] || repeats[a] >= 0 || repeats[b] >= 0) continue;
    partners[a].push_back(b);
    partners[b].push_back(a);
  }
  // Whether frame k, next to the run [first, last] at its end frame `end`, should have matched
  // it: k has features (some verified pair), and elsewhere in the recording consecutive frames
  // that the gyro turned within a factor of two of the turn between k and `end` were verified
  // (at least cut_off_min_match_fraction of them, and at least kMinConsecutive). Fast motion
  // blurs and its frames often miss their neighbours: there a missing pair says nothing.
  constexpr int kMinConsecutive = 10;
  // Per consecutive pair (a, a + 1) of frames with features in one segment: the gyro's turn
  // between them (-1 otherwise), and whether they were verified.
  std::vector<double> consecutive_turn_rad(n, -1.0);
  std::vector<bool> consecutive_verified(n, false);
  for (size_t a = 0; a + 1 < n; ++a) {
    const int i = static_cast<int>(a);
    if (partners[a].empty() || partners[a + 1].empty() || segment(i) != segment(i + 1)) continue;
    consecutive_turn_rad[a] = AngleBetween(capture(i), capture(i + 1));
    consecutive_verified[a] =
        std::find(partners[a].begin(), partners[a].end(), i + 1) != partners[a].end();
  }
  auto should_have_matched = [&](int k, int end, int first, int last) {
    if (k < 0 || k >= static_cast<int>(n) || removed[k] || repeats[k] >= 0 ||
        partners[k].empty() || segment(k) != segment(end)) {
      return false;
    }
    const double turn_rad = AngleBetween(capture(k), capture(end));
    int similar = 0, verified = 0;
    for (int a = 0; a + 1 < static_cast<int>(n); ++a) {
      const double turn_a_rad = consecutive_turn_rad[a];
      if ((a >= first - 1 && a <= last) || turn_a_rad < 0.5 * turn_rad ||
          turn_a_rad > 2.0 * turn_rad) {
        continue;
      }
      ++similar;
      verified += consecutive_verified[a] ? 1 : 0;
    }
    return similar >= kMinConsecutive &&
           verified >= options.cut_off_min_match_fraction * similar;
  };
  for (int first = 0; first < static_cast<int>(n); ++first) {
    if (removed[first]) continue;
    // The run [first, last] grows one frame at a time; its pair counts follow the new frame's
    // pairs (a pair to a frame inside the run moves from across to inside).
    int inside = 0, across = 0, across_consistent = 0;
    int lowest_partner = first, highest_partner = first;  // over the run's verified partners
    for (int last = first; last < static_cast<int>(n) && last - first < options.max_island_frames;
         ++last) {
      if (removed[last]) break;
      for (const int j : partners[last]) {
        lowest_partner = std::min(lowest_partner, j);
        highest_partner = std::max(highest_partner, j);
      }
      // Cut off: the run's frames match only each other, while the frames on both sides should
      // have matched its ends (a burst showing another time's views).
      if (last > first && lowest_partner >= first && highest_partner <= last &&
          !partners[first].empty() && !partners[last].empty() &&
          should_have_matched(first - 1, first, first, last) &&
          should_have_matched(last + 1, last, first, last)) {
        for (int k = first; k <= last; ++k) {
          removed[k] = true;
          inconsistent.insert(k);
        }
        first = last;
        break;
      }
      for (const int i : pairs_of[last]) {
        const Tested& t = tested[i];
        const int other = t.a == last ? t.b : t.a;
        if (removed[other]) continue;
        if (other >= first && other < last) {
          ++inside;
          --across;
          if (t.consistent) --across_consistent;
        } else {
          ++across;
          if (t.consistent) ++across_consistent;
        }
      }
      if (last == first || inside == 0 || across < 2 || across_consistent > 0) continue;
      // The view jumps at both ends: no pair joins the run's ends to the frames next to them
      // (where the IMU is wrong instead, the view moves on smoothly and they match).
      if (joined(first - 1, first) || joined(last, last + 1)) continue;
      for (int k = first; k <= last; ++k) {
        removed[k] = true;
        inconsistent.insert(k);
      }
      first = last;
      break;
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

bool FindBorrowedViews(const FeatureTracks& tracks, const camera::CameraModel& model,
                       const PhotometricOptions& photometric,
                       const std::vector<double>& frame_timestamp_s,
                       const std::vector<int>& prior_segment, const Trajectory& body,
                       double time_offset_s, const FrameConsistencyOptions& options,
                       const std::vector<InconsistentFrame>& excluded,
                       std::vector<InconsistentFrame>* found, std::string* error) {
  found->clear();
  if (!options.IsValid(error) || !photometric.IsValid(error)) return false;
  const int n = static_cast<int>(frame_timestamp_s.size());
  if ((!prior_segment.empty() && static_cast<int>(prior_segment.size()) != n) ||
      body.size() < 2) {
    *error = "FindBorrowedViews: " + std::to_string(n) + " timestamps, " +
             std::to_string(prior_segment.size()) + " segments, " + std::to_string(body.size()) +
             " body samples";
    return false;
  }
  if (static_cast<int>(tracks.alignment_frames.size()) != n || n == 0) return true;
  auto segment = [&prior_segment](int k) { return prior_segment.empty() ? 0 : prior_segment[k]; };
  auto capture = [&](int k) { return BodyAt(body, frame_timestamp_s[k] - time_offset_s); };
  std::vector<bool> out(n, false);
  for (const InconsistentFrame& frame : excluded) {
    if (frame.frame >= 0 && frame.frame < n) out[frame.frame] = true;
  }
  // The groups the pairs join (union-find over the frames left).
  std::vector<int> parent(n);
  for (int k = 0; k < n; ++k) parent[k] = k;
  auto find = [&parent](int k) {
    while (parent[k] != k) k = parent[k] = parent[parent[k]];
    return k;
  };
  std::vector<bool> paired(n, false);
  for (const VerifiedPair& pair : tracks.pairs) {
    const int a = pair.frame_a, b = pair.frame_b;
    if (a < 0 || b < 0 || a >= n || b >= n || out[a] || out[b]) continue;
    paired[a] = paired[b] = true;
    parent[find(a)] = find(b);
  }
  std::vector<std::vector<int>> groups(n);
  for (int k = 0; k < n; ++k) {
    if (paired[k]) groups[find(k)].push_back(k);
  }
  int largest = -1;
  for (int k = 0; k < n; ++k) {
    if (largest < 0 || groups[k].size() > groups[largest].size()) largest = k;
  }
  // Grey thumbnails, zero mean and unit norm, for the correlation that picks the candidates.
  constexpr int kThumbCols = 32, kThumbRows = 24;
  std::vector<cv::Mat> thumb(n);
  auto thumbnail = [&](int k) -> const cv::Mat& {
    if (thumb[k].empty()) {
      cv::Mat small;
      cv::resize(tracks.alignment_frames[k], small, cv::Size(kThumbCols, kThumbRows), 0, 0,
                 cv::INTER_AREA);
      small.convertTo(thumb[k], CV_64F);
      thumb[k] -= cv::mean(thumb[k])[0];
      const double norm = cv::norm(thumb[k]);
      if (norm > 0) thumb[k] /= norm;
    }
    return thumb[k];
  };
  // Each frame's alignment pyramid, made once when first needed.
  std::vector<std::optional<AlignmentPyramid>> pyramids(n);
  auto pyramid = [&](int k) -> const AlignmentPyramid& {
    if (!pyramids[k]) {
      pyramids[k] =
          MakeAlignmentPyramid(tracks.alignment_frames[k], tracks.alignment_scale, photometric);
    }
    return *pyramids[k];
  };
  // The body at each capture instant, once.
  QuaternionVector at_capture(n);
  for (int k = 0; k < n; ++k) at_capture[k] = capture(k);
  const double min_turn_rad = options.borrowed_view_min_turn_deg * kDegToRad;
  constexpr int kCandidates = 2;
  for (int root = 0; root < n; ++root) {
    const std::vector<int>& group = groups[root];
    if (root == largest || group.size() < 2 ||
        static_cast<int>(group.size()) > options.max_island_frames) {
      continue;
    }
    int borrowed = 0;
    for (const int f : group) {
      std::vector<std::pair<double, int>> candidates;  // (-correlation, frame)
      for (int g = 0; g < n; ++g) {
        if (!paired[g] || find(g) == root || segment(g) != segment(f) ||
            std::abs(frame_timestamp_s[g] - frame_timestamp_s[f]) >
                options.borrowed_view_max_span_s ||
            AngleBetween(at_capture[f], at_capture[g]) < min_turn_rad) {
          continue;
        }
        candidates.emplace_back(-thumbnail(f).dot(thumbnail(g)), g);
      }
      std::sort(candidates.begin(), candidates.end());
      if (candidates.size() > kCandidates) candidates.resize(kCandidates);
      if (candidates.empty()) continue;
      for (const auto& [correlation, g] : candidates) {
        const PhotometricPair aligned = AlignPhotometrically(
            pyramid(f), pyramid(g), model, Eigen::Matrix3d::Identity(), photometric);
        if (!aligned.verified) continue;
        ++borrowed;
        break;
      }
    }
    if (borrowed < 2 || 2 * borrowed < static_cast<int>(group.size())) continue;
    for (const int f : group) found->push_back({f, "inconsistent with the gyro", -1});
  }
  std::sort(found->begin(), found->end(),
            [](const InconsistentFrame& x, const InconsistentFrame& y) { return x.frame < y.frame; });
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
                                       return drop.count(p.frame_a) > 0 ||
                                              drop.count(p.frame_b) > 0;
                                     }),
                      tracks->pairs.end());
  tracks->frame_pairs = static_cast<int>(tracks->pairs.size());
  tracks->loop_pairs = static_cast<int>(std::count_if(
      tracks->pairs.begin(), tracks->pairs.end(), [](const VerifiedPair& p) { return p.loop; }));
  tracks->photometric_pairs = static_cast<int>(
      std::count_if(tracks->pairs.begin(), tracks->pairs.end(),
                    [](const VerifiedPair& p) { return p.photometric; }));
}

}  // namespace orientrack::vision
