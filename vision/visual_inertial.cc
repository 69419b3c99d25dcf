#include "vision/visual_inertial.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "camera/recording_checks.h"
#include "core/camera_frames.h"
#include "core/quaternion.h"
#include "core/units.h"
#include "estimator/rotation_averaging.h"
#include "estimator/time_offset_search.h"
#include "vision/feature_tracks.h"
#include "vision/frame_consistency.h"
#include "vision/photometric_alignment.h"

namespace orientrack::vision {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The camera trajectory the IMU-only solve predicts: R_world_body(t_j - 0) R_body_camera_prior at
// each frame inside the IMU recording; `inside` gets their indices.
Trajectory PredictCamera(const Trajectory& body, const CameraRecording& camera,
                         const Eigen::Quaterniond& q_body_camera, double time_offset_s,
                         std::vector<int>* inside) {
  Trajectory predicted;
  inside->clear();
  for (size_t j = 0; j < camera.timestamp_s.size(); ++j) {
    Eigen::Quaterniond q_world_body;
    if (!body.Interpolate(camera.timestamp_s[j] - time_offset_s, &q_world_body)) continue;
    inside->push_back(static_cast<int>(j));
    predicted.timestamp_s.push_back(camera.timestamp_s[j]);
    predicted.q_world_body.push_back((q_world_body * q_body_camera).normalized());
  }
  return predicted;
}

// Whole tracks, longest first, each joining while some frame it is seen in has fewer than
// min_per_frame observations: every frame keeps about that many, and the tracks kept are the
// long ones (they tie the most frames together). Track ids are renumbered densely.
CameraTracks SelectTracks(const FeatureTracks& tracks, int min_per_frame,
                          const std::vector<double>& frame_timestamp_s, double bearing_sigma_rad) {
  std::vector<std::vector<const BearingObservation*>> by_track(tracks.num_tracks);
  for (const BearingObservation& o : tracks.observations) by_track[o.track].push_back(&o);
  std::vector<int> order(tracks.num_tracks);
  for (int t = 0; t < tracks.num_tracks; ++t) order[t] = t;
  std::stable_sort(order.begin(), order.end(),
                   [&by_track](int a, int b) { return by_track[a].size() > by_track[b].size(); });
  std::vector<int> per_frame(frame_timestamp_s.size(), 0);
  CameraTracks out;
  out.frame_timestamp_s = frame_timestamp_s;
  out.bearing_sigma_rad = bearing_sigma_rad;
  for (const int t : order) {
    if (by_track[t].size() < 2) continue;
    bool needed = false;
    for (const BearingObservation* o : by_track[t])
      needed = needed || per_frame[o->frame] < min_per_frame;
    if (!needed) continue;
    for (const BearingObservation* o : by_track[t]) {
      ++per_frame[o->frame];
      out.observations.push_back({o->frame, out.num_tracks, o->bearing_camera});
    }
    ++out.num_tracks;
  }
  return out;
}

// The report's front-end drops ("no features", "no verified pair", "no track") of the frames
// that have gained a pair since (no longer in tracks.frames_dropped) leave it.
void ForgetGainedFrames(const FeatureTracks& tracks, const std::vector<int>& inside,
                        VisualInertialReport* report) {
  std::set<int> still_unpaired;
  for (const auto& [frame, reason] : tracks.frames_dropped) still_unpaired.insert(inside[frame]);
  auto& dropped = report->frames_dropped;
  dropped.erase(std::remove_if(dropped.begin(), dropped.end(),
                               [&](const std::pair<int, std::string>& d) {
                                 const bool front_end = d.second == "no features" ||
                                                        d.second == "no verified pair" ||
                                                        d.second == "no track";
                                 return front_end && still_unpaired.count(d.first) == 0;
                               }),
                dropped.end());
}

// Frames on the same side of every interval where the IMU was blind share a segment id: a frame
// starts a new segment when a blind interval meets [t_previous - margin, t + margin] (margin: the
// camera clock's uncertainty against the IMU's).
std::vector<int> PriorSegments(const std::vector<double>& frame_timestamp_s,
                               const std::vector<std::pair<double, double>>& blind_intervals_s,
                               double margin_s) {
  std::vector<int> segment(frame_timestamp_s.size(), 0);
  for (size_t k = 1; k < frame_timestamp_s.size(); ++k) {
    const double begin_s = frame_timestamp_s[k - 1] - margin_s;
    const double end_s = frame_timestamp_s[k] + margin_s;
    bool blind = false;
    for (const auto& [blind_begin_s, blind_end_s] : blind_intervals_s) {
      blind = blind || (blind_begin_s <= end_s && blind_end_s >= begin_s);
    }
    segment[k] = segment[k - 1] + (blind ? 1 : 0);
  }
  return segment;
}

// The gyro's turn between consecutive frames joins the rotation averaging with this sigma per
// axis: a floor plus a fraction of the turn (the gyro's scale errors, and the unknown camera time
// offset, which moves both ends of the interval) [rad, 1].
constexpr double kGyroTurnSigmaFloorRad = 2e-3;
constexpr double kGyroTurnSigmaFraction = 0.05;

// Frame pairs (between cameras, through the rig) and the gyro's turns between consecutive frames
// of one prior segment (between bodies), as relative rotations for AverageRotations over the
// bodies at the frames' capture instants. A pair's sigma: its RANSAC RMS over the square root of
// its inliers, at least a tenth of a feature sigma.
std::vector<RelativeRotation> FrameRelativeRotations(const FeatureTracks& tracks,
                                                     const QuaternionVector& q_world_body_prior,
                                                     const std::vector<int>& prior_segment,
                                                     double bearing_sigma_rad) {
  std::vector<RelativeRotation> relative;
  for (const VerifiedPair& pair : tracks.pairs) {
    RelativeRotation r;
    r.a = pair.frame_a;
    r.b = pair.frame_b;
    r.q_a_b = Eigen::Quaterniond(pair.R_a_b).normalized();
    r.sigma_rad = std::max(pair.rms_error_rad / std::sqrt(std::max(pair.inliers, 1)),
                           0.1 * bearing_sigma_rad);
    r.robust = true;
    r.through_rig = true;
    relative.push_back(r);
  }
  for (size_t j = 0; j + 1 < q_world_body_prior.size(); ++j) {
    if (!prior_segment.empty() && prior_segment[j] != prior_segment[j + 1]) continue;
    RelativeRotation r;
    r.a = static_cast<int>(j);
    r.b = static_cast<int>(j + 1);
    r.q_a_b = (q_world_body_prior[j].conjugate() * q_world_body_prior[j + 1]).normalized();
    r.sigma_rad = kGyroTurnSigmaFloorRad + kGyroTurnSigmaFraction * Log<double>(r.q_a_b).norm();
    r.robust = false;
    relative.push_back(r);
  }
  return relative;
}

// `body` turned onto new frame orientations: each frame's correction C_j = q_new_j q_prior_j^-1
// (world frame) at its timestamp, slerped between frames, held before the first and after the
// last.
Trajectory TurnOntoFrames(const Trajectory& body, const std::vector<double>& frame_timestamp_s,
                          const QuaternionVector& q_prior, const QuaternionVector& q_new) {
  QuaternionVector correction(q_prior.size());
  for (size_t j = 0; j < q_prior.size(); ++j) {
    correction[j] = (q_new[j] * q_prior[j].conjugate()).normalized();
  }
  Trajectory turned = body;
  size_t j = 0;
  for (size_t i = 0; i < body.size(); ++i) {
    const double t = body.timestamp_s[i];
    while (j + 1 < frame_timestamp_s.size() && frame_timestamp_s[j + 1] <= t) ++j;
    Eigen::Quaterniond c = correction[j];
    if (t > frame_timestamp_s[j] && j + 1 < frame_timestamp_s.size()) {
      const double f = (t - frame_timestamp_s[j]) / (frame_timestamp_s[j + 1] - frame_timestamp_s[j]);
      c = Slerp(correction[j], correction[j + 1], f);
    }
    turned.q_world_body[i] = (c * body.q_world_body[i]).normalized();
  }
  return turned;
}

// The camera's time offset from the turn angles of the verified pairs within one prior segment
// (SearchTimeOffset, within 3 prior sigmas of the prior mean); the prior mean when no pair lies
// best is the range's end. With `near_s`, first within kNearSearchS of it (an earlier search on
// more or fewer pairs), the whole range only when the best is that window's end.
constexpr double kNearSearchS = 0.01;
double PairsTimeOffset(const Trajectory& imu_only, const FeatureTracks& tracks,
                       const std::vector<double>& frame_timestamp_s,
                       const std::vector<int>& prior_segment, const CameraRigOptions& rig,
                       std::optional<double> near_s = std::nullopt) {
  const double max_abs_offset_s = 3.0 * rig.time_offset_sigma_s;
  const double prior_s = rig.time_offset_prior_s;
  auto search_around = [&](double center_s, double half_width_s, double* offset_s) {
    std::vector<MeasuredTurn> turns;
    for (const VerifiedPair& pair : tracks.pairs) {
      if (prior_segment[pair.frame_a] != prior_segment[pair.frame_b]) continue;
      turns.push_back({frame_timestamp_s[pair.frame_a] - center_s,
                       frame_timestamp_s[pair.frame_b] - center_s,
                       Log<double>(Eigen::Quaterniond(pair.R_a_b)).norm()});
    }
    TimeOffsetSearchOptions search;
    search.max_abs_offset_s = half_width_s;
    search.step_s = std::min(search.step_s, 0.5 * half_width_s);
    TimeOffsetSearchResult found;
    std::string search_error;
    if (!SearchTimeOffset(imu_only, turns, search, &found, &search_error) ||
        found.at_search_limit) {
      return false;
    }
    *offset_s = center_s + found.time_offset_s;
    return true;
  };
  double offset_s = 0.0;
  if (near_s.has_value() && std::abs(*near_s - prior_s) + kNearSearchS < max_abs_offset_s &&
      search_around(*near_s, kNearSearchS, &offset_s)) {
    return offset_s;
  }
  return search_around(prior_s, max_abs_offset_s, &offset_s) ? offset_s : prior_s;
}

// The frame pairs just outside each run of at most max_run consecutive frames found
// inconsistent with the gyro (repeats aside), of one prior segment.
std::vector<std::pair<int, int>> PairsAcross(const std::vector<InconsistentFrame>& inconsistent,
                                             const std::vector<int>& prior_segment,
                                             int num_frames, int max_run) {
  std::vector<bool> flagged(num_frames, false);
  for (const InconsistentFrame& frame : inconsistent) {
    if (frame.repeats < 0) flagged[frame.frame] = true;
  }
  std::vector<std::pair<int, int>> pairs;
  for (int first = 0; first < num_frames;) {
    if (!flagged[first]) {
      ++first;
      continue;
    }
    int last = first;
    while (last + 1 < num_frames && flagged[last + 1]) ++last;
    const int a = first - 1, b = last + 1;
    if (a >= 0 && b < num_frames && last - first + 1 <= max_run &&
        (prior_segment.empty() || prior_segment[a] == prior_segment[b])) {
      pairs.emplace_back(a, b);
    }
    first = last + 1;
  }
  return pairs;
}

// The body's orientation at each frame's capture instant t - offset_s (and the instants); a
// frame whose instant falls outside the recording keeps the nearest end's orientation.
QuaternionVector BodyAtCaptures(const Trajectory& body,
                                const std::vector<double>& frame_timestamp_s, double offset_s,
                                std::vector<double>* capture_s) {
  QuaternionVector q_world_body(frame_timestamp_s.size());
  capture_s->resize(frame_timestamp_s.size());
  for (size_t j = 0; j < frame_timestamp_s.size(); ++j) {
    (*capture_s)[j] = std::clamp(frame_timestamp_s[j] - offset_s, body.timestamp_s.front(),
                                 body.timestamp_s.back());
    (void)body.Interpolate((*capture_s)[j], &q_world_body[j]);
  }
  return q_world_body;
}

// Each frame's exposure path (AlignmentPyramid::exposure_path) around its capture (frame
// timestamp - offset_s), from the body trajectory through the rig; empty for no exposure.
std::vector<QuaternionVector> ExposurePaths(const Trajectory& body,
                                            const std::vector<double>& frame_timestamp_s,
                                            double offset_s,
                                            const Eigen::Quaterniond& q_body_camera,
                                            double exposure_s) {
  if (!(exposure_s > 0)) return {};
  std::vector<QuaternionVector> paths;
  paths.reserve(frame_timestamp_s.size());
  for (const double t_s : frame_timestamp_s) {
    paths.push_back(ExposurePath(body, t_s - offset_s, exposure_s, q_body_camera));
  }
  return paths;
}

// An earlier offset search: on these very pairs (exact), or on more of them (near_s, where the
// search on these starts).
struct SearchedOffset {
  bool exact = false;
  double offset_s = 0.0;
  std::optional<double> near_s;
};

// Where the joint solve starts (VisualInertialOptions::initialise_from_pairs): the time offset
// from the turn angles of the verified pairs within one prior segment (SearchTimeOffset, within
// 3 prior sigmas; 0 when no pair lies inside the recording or the best is the range's end); then
// the bodies at the capture instants t - dt averaged over the pairs (through the rig, estimated
// with them, so that the rig does not turn the bodies) and the gyro's turns, and the body
// trajectory turned onto them. Sets rig->initial_time_offset_s, initial_camera_rotation_rad,
// start_near_solution and *body. `searched`: what an earlier search found.
bool InitialiseFromPairs(const Trajectory& imu_only, const FeatureTracks& tracks,
                         const std::vector<double>& frame_timestamp_s,
                         const std::vector<int>& prior_segment,
                         const Eigen::Quaterniond& q_body_camera, double bearing_sigma_rad,
                         int num_threads, const SearchedOffset& searched, CameraRigOptions* rig,
                         Trajectory* body, std::string* error) {
  const double offset_s =
      searched.exact ? searched.offset_s
                     : PairsTimeOffset(imu_only, tracks, frame_timestamp_s, prior_segment, *rig,
                                       searched.near_s);
  rig->initial_time_offset_s = offset_s;
  rig->start_near_solution = true;

  std::vector<double> capture_s;
  // World <- body at the capture instants.
  const QuaternionVector q_prior =
      BodyAtCaptures(imu_only, frame_timestamp_s, offset_s, &capture_s);
  RotationAveragingOptions averaging;
  averaging.num_threads = num_threads;
  averaging.rig_prior_sigma_rad = rig->camera_rotation_sigma_rad;
  Eigen::Quaterniond q_rig = q_body_camera;
  QuaternionVector q_world_body;
  if (!AverageRotations(q_prior,
                        FrameRelativeRotations(tracks, q_prior, prior_segment, bearing_sigma_rad),
                        averaging, &q_world_body, error, &q_rig)) {
    return false;
  }
  rig->initial_camera_rotation_rad = Log<double>(q_rig);
  *body = TurnOntoFrames(imu_only, capture_s, q_prior, q_world_body);
  return true;
}

}  // namespace

bool VisualInertialOptions::IsValid(std::string* error) const {
  if (!front_end.IsValid(error) || !rig.IsValid(error) || !consistency.IsValid(error)) {
    return false;
  }
  auto fail = [error](const char* field, double value, const char* rule) {
    std::ostringstream message;
    message << "VisualInertialOptions::" << field << " = " << value << ": " << rule;
    *error = message.str();
    return false;
  };
  if (!(feature_sigma_px > 0) || !std::isfinite(feature_sigma_px)) {
    return fail("feature_sigma_px", feature_sigma_px, "must be > 0");
  }
  if (min_frame_pairs < 1) return fail("min_frame_pairs", min_frame_pairs, "must be >= 1");
  if (observations_per_frame < 1) {
    return fail("observations_per_frame", observations_per_frame, "must be >= 1");
  }
  if (!(max_prior_sigmas > 0) || !std::isfinite(max_prior_sigmas)) {
    return fail("max_prior_sigmas", max_prior_sigmas, "must be > 0");
  }
  if (!(exposure_s >= 0 && exposure_s < 1)) {
    return fail("exposure_s", exposure_s, "must be in [0, 1)");
  }
  return true;
}

nlohmann::ordered_json ToJson(const VisualInertialReport& report) {
  nlohmann::ordered_json json;
  json["vision_used"] = report.vision_used;
  json["vision_skipped_reason"] = report.vision_skipped_reason;
  json["camera_body_rotation_deg"] = {report.camera_body_rotation_deg.x(),
                                      report.camera_body_rotation_deg.y(),
                                      report.camera_body_rotation_deg.z()};
  json["camera_body_rotation_sigma_deg"] = {report.camera_body_rotation_sigma_deg.x(),
                                            report.camera_body_rotation_sigma_deg.y(),
                                            report.camera_body_rotation_sigma_deg.z()};
  json["camera_time_offset_s"] = report.camera_time_offset_s;
  json["camera_time_offset_sigma_s"] = report.camera_time_offset_sigma_s;
  json["camera_time_offset_search_s"] = report.time_offset_search_s;
  json["frames"] = report.frames;
  json["frames_used"] = report.frames_used;
  nlohmann::ordered_json dropped = nlohmann::ordered_json::array();
  for (const auto& [frame, reason] : report.frames_dropped) {
    dropped.push_back({{"frame", frame}, {"reason", reason}});
  }
  json["frames_dropped"] = dropped;
  nlohmann::ordered_json by_reason = nlohmann::ordered_json::object();
  for (const auto& [frame, reason] : report.frames_dropped) {
    // "repeats frame N" counts under "repeats frame".
    const std::string kind = reason.rfind("repeats frame ", 0) == 0 ? "repeats frame" : reason;
    by_reason[kind] = by_reason.value(kind, 0) + 1;
  }
  json["frames_dropped_by_reason"] = by_reason;
  json["features_per_frame"] = report.features_per_frame;
  json["frame_pairs"] = report.frame_pairs;
  json["loop_pairs"] = report.loop_pairs;
  json["photometric_pairs"] = report.photometric_pairs;
  json["photometric_pairs_at_offset"] = report.photometric_pairs_at_offset;
  json["photometric_loop_pairs"] = report.photometric_loop_pairs;
  json["bridging_pairs"] = report.bridging_pairs;
  json["dropout_pairs"] = report.dropout_pairs;
  json["inlier_ratio"] = report.inlier_ratio;
  json["tracks"] = report.tracks;
  json["observations_used"] = report.observations_used;
  json["observations_rejected"] = report.observations_rejected;
  json["reprojection_rms_px"] = report.reprojection_rms_px;
  json["imu_only_solve_time_s"] = report.imu_only_solve_time_s;
  json["vision_features_s"] = report.vision_features_s;
  json["vision_matching_s"] = report.vision_matching_s;
  json["consistency_check_s"] = report.consistency_check_s;
  json["solve_time_s"] = report.solve_time_s;
  return json;
}

void AddToSolveSummary(const VisualInertialReport& report, const std::string& camera_source,
                       const std::string& calibration_file, nlohmann::ordered_json* summary) {
  (*summary)["cam"] = camera_source;
  (*summary)["camera_calibration"] = calibration_file;
  const nlohmann::ordered_json vision_json = ToJson(report);
  for (const auto& [key, value] : vision_json.items()) {
    (*summary)[key == "solve_time_s" ? "vision_solve_time_s" : key] = value;
  }
}

void ApplyCalibrationPriors(const camera::CameraCalibration& calibration, bool rotation_given,
                            bool time_offset_given, CameraRigOptions* rig) {
  if (calibration.R_body_camera && !rotation_given) {
    const Eigen::AngleAxisd rotation(*calibration.R_body_camera);
    rig->camera_rotation_prior_rad = rotation.angle() * rotation.axis();
  }
  if (calibration.time_offset_s && !time_offset_given) {
    rig->time_offset_prior_s = *calibration.time_offset_s;
  }
}

bool SolveVisualInertial(const ImuRecording& imu, const CameraRecording& camera,
                         const camera::CameraModel& model, const EstimatorOptions& options,
                         const VisualInertialOptions& vio, EstimatorResult* result,
                         CameraSolution* camera_solution, VisualInertialReport* report,
                         std::string* error, const ProgressCallback& on_iteration) {
  if (!vio.IsValid(error)) return false;
  *report = VisualInertialReport();
  *camera_solution = CameraSolution();
  if (!camera::ValidateCameraRecording(camera, model, error)) return false;
  report->frames = static_cast<int>(camera.NumFrames());

  EstimatorResult imu_only;
  if (!EstimateTrajectory(imu, options, &imu_only, error, on_iteration)) return false;
  report->imu_only_solve_time_s = imu_only.solve_time_s;
  *result = imu_only;
  const Eigen::Quaterniond q_body_camera_prior = Exp<double>(vio.rig.camera_rotation_prior_rad);
  std::vector<int> inside;
  const Trajectory predicted =
      PredictCamera(imu_only.trajectory, camera, q_body_camera_prior,
                    vio.rig.time_offset_prior_s, &inside);
  // Until vision succeeds, the answer is the IMU's.
  camera_solution->q_body_camera = q_body_camera_prior;
  camera_solution->camera_trajectory = predicted;
  camera_solution->frames_used = inside;
  report->frames_used = static_cast<int>(inside.size());
  report->camera_body_rotation_deg = kRadToDeg * vio.rig.camera_rotation_prior_rad;
  auto skip = [report](const std::string& reason) {
    report->vision_used = false;
    report->vision_skipped_reason = reason;
    return true;
  };
  for (size_t j = 0, k = 0; j < camera.timestamp_s.size(); ++j) {
    if (k < inside.size() && inside[k] == static_cast<int>(j)) {
      ++k;
    } else {
      report->frames_dropped.push_back({static_cast<int>(j), "outside the IMU recording"});
    }
  }
  if (inside.size() < 2) {
    std::ostringstream reason;
    reason << std::fixed << std::setprecision(3) << "the camera's timestamps ("
           << camera.timestamp_s.front() << " to " << camera.timestamp_s.back()
           << " s) do not overlap the IMU recording (" << imu.timestamp_s.front() << " to "
           << imu.timestamp_s.back() << " s): frames of another recording, or on another clock?";
    return skip(reason.str());
  }

  // The frames inside the IMU recording, read (a video: decoded) a batch at a time and let go
  // once their features are found; each one's difference to the one before, for the repeat test.
  const int num_inside = static_cast<int>(inside.size());
  std::vector<double> difference_to_previous(num_inside, -1.0);
  cv::Mat previous;
  const FrameBatchReader read_inside = [&](int first, int count, std::vector<cv::Mat>* batch,
                                           std::string* read_error) {
    for (int j = 0; j < count;) {
      int run = 1;  // recording frames in a row: one read
      while (j + run < count && inside[first + j + run] == inside[first + j] + run) ++run;
      std::vector<uint8_t*> destinations;
      for (int r = 0; r < run; ++r) {
        batch->emplace_back(model.rows(), model.cols(), CV_8UC3);
        destinations.push_back(batch->back().data);
      }
      if (!ReadFrames(camera, inside[first + j], destinations, read_error)) return false;
      j += run;
    }
    for (int j = 0; j < count; ++j) {
      if (!previous.empty()) {
        difference_to_previous[first + j] = FrameDifference((*batch)[j], previous);
      }
      previous = (*batch)[j];
    }
    return true;
  };
  FeatureTracks tracks;
  const std::vector<int> prior_segment = PriorSegments(
      predicted.timestamp_s, imu_only.blind_intervals_s, vio.rig.time_offset_sigma_s);
  // The front end's alignments model no motion blur: until the time offset is known the gyro's
  // path over an exposure is the path of another instant (the prior is 0.1 s wide).
  const bool built = BuildFeatureTracks(num_inside, read_inside, model, predicted.q_world_body,
                                        prior_segment, {}, vio.front_end, &tracks, error,
                                        options.solver.cancelled);
  previous.release();
  if (!built) {
    if (IsCancelled(options.solver.cancelled)) *error = "interrupted";
    return false;
  }
  // The front end's photometric alignments started from priors at the time offset's prior mean,
  // where a fast turn's relative prior is degrees off; at the offset the verified pairs' turns
  // give, the consecutive frames they left unjoined are aligned once more.
  std::optional<double> pairs_offset_s;  // searched on the pairs as they are
  std::optional<double> near_offset_s;   // ... on fewer of them
  double pairs_offset_search_s = 0.0;
  QuaternionVector at_offset;  // the camera's priors there
  if (vio.front_end.photometric_pairs && vio.front_end.photometric_pairs_at_offset &&
      tracks.frame_pairs > 0) {
    const auto search_start = Clock::now();
    pairs_offset_s = PairsTimeOffset(imu_only.trajectory, tracks, predicted.timestamp_s,
                                     prior_segment, vio.rig);
    pairs_offset_search_s = SecondsSince(search_start);
    const int before = tracks.frame_pairs;
    std::vector<double> capture_s;
    at_offset = BodyAtCaptures(imu_only.trajectory, predicted.timestamp_s, *pairs_offset_s,
                               &capture_s);
    for (Eigen::Quaterniond& q : at_offset) q = (q * q_body_camera_prior).normalized();
    // From here on the alignments model each frame's blur: the gyro's path at the offset.
    tracks.exposure_path = ExposurePaths(imu_only.trajectory, predicted.timestamp_s,
                                         *pairs_offset_s, q_body_camera_prior, vio.exposure_s);
    if (!AddPhotometricPairsAtPriors(model, at_offset, FramesNoPairJoins(tracks, prior_segment),
                                     vio.front_end, &tracks, error, options.solver.cancelled)) {
      if (IsCancelled(options.solver.cancelled)) *error = "interrupted";
      return false;
    }
    if (tracks.frame_pairs != before) {  // more pairs: searched again, near it
      near_offset_s = pairs_offset_s;
      pairs_offset_s.reset();
    }
  }
  report->vision_features_s = tracks.features_time_s;
  report->vision_matching_s = tracks.matching_time_s;
  double feature_sum = 0.0;
  for (const int n : tracks.features_per_frame) feature_sum += n;
  report->features_per_frame =
      tracks.features_per_frame.empty() ? 0.0 : feature_sum / tracks.features_per_frame.size();
  report->frame_pairs = tracks.frame_pairs;
  report->loop_pairs = tracks.loop_pairs;
  report->photometric_pairs = tracks.photometric_pairs;
  report->photometric_pairs_at_offset = tracks.photometric_pairs_added;
  report->inlier_ratio = tracks.inlier_ratio;
  report->tracks = tracks.num_tracks;
  for (const auto& [frame, reason] : tracks.frames_dropped) {
    report->frames_dropped.push_back({inside[frame], reason});
  }
  if (tracks.frame_pairs < vio.min_frame_pairs || tracks.num_tracks == 0) {
    int featureless = 0;
    for (const int n : tracks.features_per_frame) featureless += n == 0 ? 1 : 0;
    std::ostringstream reason;
    if (featureless == num_inside) {
      reason << "no features in any frame (no texture, or black frames)";
    } else {
      reason << tracks.frame_pairs << " verified frame pairs (at least " << vio.min_frame_pairs
             << " needed): the frames do not match each other where the IMU predicts";
    }
    return skip(reason.str());
  }

  // Frames whose content contradicts the gyro leave before the time offset and the rig are
  // estimated (vision/frame_consistency.h).
  // The offset searched on the pairs: reused while the pairs stay the same, else where the
  // search on the consistent pairs starts.
  SearchedOffset searched;
  std::vector<bool> inconsistent(num_inside, false);
  if (vio.check_consistency) {
    const auto check_start = Clock::now();
    const double offset_s =
        pairs_offset_s ? *pairs_offset_s
                       : PairsTimeOffset(imu_only.trajectory, tracks, predicted.timestamp_s,
                                         prior_segment, vio.rig, near_offset_s);
    FrameConsistencyReport consistency;
    if (!CheckFrameConsistency(difference_to_previous, predicted.timestamp_s, prior_segment, tracks,
                               imu_only.trajectory, offset_s, model.PixelAngleRad(),
                               vio.consistency, &consistency, error)) {
      return false;
    }
    // Short runs of frames that contradict the gyro: the frames around each one aligned across
    // it (FrameConsistencyOptions::max_bridged_run_frames), and the check again, while new runs
    // get bridged (at most kBridgingRounds times).
    constexpr int kBridgingRounds = 3;
    for (int round = 0; round < kBridgingRounds && !at_offset.empty() &&
                        vio.consistency.max_bridged_run_frames > 0;
         ++round) {
      // Each alignment starts from the verified pairs through the run where they chain (where
      // the IMU is off, so is its prior), else from the IMU's.
      std::vector<PairToAlign> bridges;
      for (const auto& [a, b] : PairsAcross(consistency.inconsistent, prior_segment, num_inside,
                                            vio.consistency.max_bridged_run_frames)) {
        PairToAlign bridge{a, b, (at_offset[a].conjugate() * at_offset[b]).toRotationMatrix()};
        (void)RotationAlongPairs(tracks, a, b, &bridge.R_a_b_prior);
        bridges.push_back(bridge);
      }
      const int before = tracks.frame_pairs;
      if (!AddPhotometricPairs(model, bridges, vio.front_end, &tracks, error,
                               options.solver.cancelled)) {
        if (IsCancelled(options.solver.cancelled)) *error = "interrupted";
        return false;
      }
      if (tracks.frame_pairs == before) break;
      report->bridging_pairs += tracks.frame_pairs - before;
      if (!CheckFrameConsistency(difference_to_previous, predicted.timestamp_s, prior_segment,
                                 tracks, imu_only.trajectory, offset_s, model.PixelAngleRad(),
                                 vio.consistency, &consistency, error)) {
        return false;
      }
    }
    // Groups of frames chained only to one another whose views are other frames' (a burst of
    // mis-stamped frames whose ends match nothing around it).
    std::vector<InconsistentFrame> borrowed;
    if (!FindBorrowedViews(tracks, model, vio.front_end.photometric, predicted.timestamp_s,
                           prior_segment, imu_only.trajectory, offset_s, vio.consistency,
                           consistency.inconsistent, &borrowed, error)) {
      return false;
    }
    if (!borrowed.empty()) {
      consistency.inconsistent.insert(consistency.inconsistent.end(), borrowed.begin(),
                                      borrowed.end());
      std::sort(consistency.inconsistent.begin(), consistency.inconsistent.end(),
                [](const InconsistentFrame& x, const InconsistentFrame& y) {
                  return x.frame < y.frame;
                });
    }
    // The offset search included.
    report->consistency_check_s =
        SecondsSince(check_start) + pairs_offset_search_s;
    if (report->bridging_pairs > 0) ForgetGainedFrames(tracks, inside, report);
    searched.exact = consistency.inconsistent.empty() && report->bridging_pairs == 0;
    searched.offset_s = offset_s;
    searched.near_s = offset_s;
    for (const InconsistentFrame& frame : consistency.inconsistent) {
      inconsistent[frame.frame] = true;
      const std::string reason = frame.repeats >= 0
                                     ? "repeats frame " + std::to_string(inside[frame.repeats])
                                     : frame.reason;
      // A repeat the front end found no pair for is listed once, as the repeat it is.
      auto listed = std::find_if(
          report->frames_dropped.begin(), report->frames_dropped.end(),
          [&](const std::pair<int, std::string>& d) { return d.first == inside[frame.frame]; });
      if (listed != report->frames_dropped.end()) {
        listed->second = reason;
      } else {
        report->frames_dropped.push_back({inside[frame.frame], reason});
      }
    }
    RemoveFrames(consistency.inconsistent, &tracks);
    report->frame_pairs = tracks.frame_pairs;
    report->loop_pairs = tracks.loop_pairs;
    report->photometric_pairs = tracks.photometric_pairs;
    if (tracks.frame_pairs < vio.min_frame_pairs) {
      std::ostringstream reason;
      reason << tracks.frame_pairs << " verified frame pairs between frames consistent with the "
             << "gyro (at least " << vio.min_frame_pairs << " needed)";
      return skip(reason.str());
    }
  }

  // Across gyro dropouts the IMU says nothing of the turn between frames: each pair there
  // aligned from the camera's turn before it, continued.
  if (!at_offset.empty() && vio.front_end.segment_bridge_start_step_deg > 0.0) {
    if (!BridgeSegmentBreaks(model, at_offset, prior_segment, predicted.timestamp_s,
                             inconsistent, vio.front_end, &tracks, &report->dropout_pairs, error,
                             options.solver.cancelled)) {
      if (IsCancelled(options.solver.cancelled)) *error = "interrupted";
      return false;
    }
    if (report->dropout_pairs > 0) {
      searched.exact = false;
      ForgetGainedFrames(tracks, inside, report);
      report->frame_pairs = tracks.frame_pairs;
      report->photometric_pairs = tracks.photometric_pairs;
      report->vision_matching_s = tracks.matching_time_s;
    }
  }

  // Where the consistent pairs chain frames one and two apart only, they drift: loops closed
  // from their pixels, each from the chain's own rotation between its frames.
  if (!at_offset.empty() && vio.front_end.photometric_loop_pairs_per_frame > 0) {
    const int before = tracks.frame_pairs;
    if (!AddPhotometricPairs(model, PhotometricLoopPairs(tracks, at_offset, model, vio.front_end),
                             vio.front_end, &tracks, error, options.solver.cancelled)) {
      if (IsCancelled(options.solver.cancelled)) *error = "interrupted";
      return false;
    }
    report->photometric_loop_pairs = tracks.frame_pairs - before;
    if (report->photometric_loop_pairs > 0) searched.exact = false;
    report->frame_pairs = tracks.frame_pairs;
    report->photometric_pairs = tracks.photometric_pairs;
    report->vision_matching_s = tracks.matching_time_s;
  }
  tracks.alignment_frames = std::vector<cv::Mat>();
  const CameraTracks camera_tracks =
      SelectTracks(tracks, vio.observations_per_frame, predicted.timestamp_s,
                   vio.feature_sigma_px * model.PixelAngleRad());
  report->tracks = camera_tracks.num_tracks;
  // The joint solve's Jacobians and Schur complement parallelise well: all cores unless the
  // caller asked for more than one thread.
  EstimatorOptions joint_options = options;
  if (joint_options.solver.num_threads <= 1) {
    joint_options.solver.num_threads = std::max(1u, std::thread::hardware_concurrency());
  }
  EstimatorResult joint;
  CameraSolution solution;
  const auto solve_start = Clock::now();
  EstimatorResult start = imu_only;
  CameraRigOptions rig = vio.rig;
  if (vio.initialise_from_pairs &&
      !InitialiseFromPairs(imu_only.trajectory, tracks, predicted.timestamp_s, prior_segment,
                           q_body_camera_prior, camera_tracks.bearing_sigma_rad,
                           joint_options.solver.num_threads, searched, &rig,
                           &start.trajectory, error)) {
    return false;
  }
  report->time_offset_search_s = rig.StartTimeOffsetS();
  if (!EstimateTrajectoryWithCamera(imu, camera_tracks, rig, joint_options, start, &joint,
                                    &solution, error, on_iteration)) {
    return false;
  }
  report->solve_time_s = SecondsSince(solve_start);
  report->observations_used = solution.observations_used;
  report->observations_rejected = solution.observations_rejected;
  report->reprojection_rms_px = solution.bearing_rms_rad / model.PixelAngleRad();

  // A solution that contradicts its own priors is a wrong association, not a better answer.
  const double rig_sigmas =
      Log<double>(q_body_camera_prior.conjugate() * solution.q_body_camera).norm() /
      vio.rig.camera_rotation_sigma_rad;
  const double offset_sigmas =
      std::abs(solution.time_offset_s - vio.rig.time_offset_prior_s) / vio.rig.time_offset_sigma_s;
  const double bearing_sigmas = report->reprojection_rms_px / vio.feature_sigma_px;
  if (rig_sigmas > vio.max_prior_sigmas || offset_sigmas > vio.max_prior_sigmas ||
      bearing_sigmas > vio.max_prior_sigmas || solution.frames_used.empty()) {
    std::ostringstream reason;
    reason << "the vision solution contradicts its priors (camera rotation " << rig_sigmas
           << " sigmas, time offset " << offset_sigmas << " sigmas, bearing RMS " << bearing_sigmas
           << " sigmas): IMU-only result kept";
    return skip(reason.str());
  }

  // Frames that contradict the gyro are not the camera's view at their timestamps: not in the
  // camera trajectory either. Frame indices back to the camera recording's.
  Trajectory kept;
  std::vector<int> kept_frames;
  for (size_t k = 0; k < solution.frames_used.size(); ++k) {
    if (inconsistent[solution.frames_used[k]]) continue;
    kept_frames.push_back(solution.frames_used[k]);
    kept.timestamp_s.push_back(solution.camera_trajectory.timestamp_s[k]);
    kept.q_world_body.push_back(solution.camera_trajectory.q_world_body[k]);
  }
  solution.frames_used = std::move(kept_frames);
  solution.camera_trajectory = std::move(kept);
  for (int& j : solution.frames_used) j = inside[j];
  for (int& j : solution.frames_outside_imu) {
    j = inside[j];
    // A frame listed already (no verified pair, say) is listed once, for this reason.
    const std::string reason = "capture instant outside the IMU recording";
    auto listed = std::find_if(report->frames_dropped.begin(), report->frames_dropped.end(),
                               [j](const std::pair<int, std::string>& d) { return d.first == j; });
    if (listed != report->frames_dropped.end()) {
      listed->second = reason;
    } else {
      report->frames_dropped.push_back({j, reason});
    }
  }
  *result = joint;
  *camera_solution = solution;
  report->vision_used = true;
  report->frames_used = static_cast<int>(solution.frames_used.size());
  report->camera_body_rotation_deg = kRadToDeg * Log<double>(solution.q_body_camera);
  report->camera_time_offset_s = solution.time_offset_s;
  report->camera_body_rotation_sigma_deg = kRadToDeg * solution.camera_rotation_sigma_rad;
  report->camera_time_offset_sigma_s = solution.time_offset_sigma_s;
  return true;
}

}  // namespace orientrack::vision
