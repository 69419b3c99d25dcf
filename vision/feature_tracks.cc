#include "vision/feature_tracks.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "camera/recording_checks.h"
#include "core/camera_frames.h"
#include "core/quaternion.h"
#include "core/units.h"
#include "vision/frame_features.h"
#include "vision/guided_matching.h"
#include "vision/pair_selection.h"
#include "vision/photometric_alignment.h"
#include "vision/rotation_ransac.h"

namespace orientrack::vision {
namespace {

constexpr double kGridCellPx = 16.0;

bool Fail(const std::string& message, std::string* error) {
  if (error != nullptr) *error = message;
  return false;
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Runs work(item) for item in [0, count) on num_threads threads (the caller's one of them),
// stopping early once stop() is true; stop is called under a lock (cancellation callbacks need
// not be thread-safe).
template <typename Work>
bool ParallelFor(int count, int num_threads, const CancelledCallback& cancelled, Work work) {
  std::atomic<int> next{0};
  std::atomic<bool> stopped{false};
  std::mutex cancel_mutex;
  auto run = [&]() {
    while (!stopped.load()) {
      const int item = next.fetch_add(1);
      if (item >= count) return;
      if (cancelled) {
        std::lock_guard<std::mutex> lock(cancel_mutex);
        if (cancelled()) {
          stopped = true;
          return;
        }
      }
      work(item);
    }
  };
  std::vector<std::thread> workers;
  const int threads = std::clamp(std::min(num_threads, count), 1, 64);
  for (int t = 1; t < threads; ++t) workers.emplace_back(run);
  run();
  for (std::thread& worker : workers) worker.join();
  return !stopped.load();
}

struct PairResult {
  bool verified = false;
  int candidates = 0;  // of the last RANSAC run
  int inliers = 0;
  Eigen::Matrix3d R_a_b = Eigen::Matrix3d::Identity();
  double rms_error_rad = 0.0;
  double match_fraction = 0.0;
  std::vector<std::pair<int, int>> matches;  // verified (feature in a, feature in b)
};

// Verified matches / features that R_a_b predicts to lie in the other frame (the fewer of the two
// directions): corners repeat, so the right rotation matches a good share of them, while a wrong
// one that found a consistent set by chance (repetitive texture, a prior off by more than the
// window) matches few.
double MatchFraction(const detail::FrameFeatures& a, const detail::FrameFeatures& b,
                     const Eigen::Matrix3d& R_a_b, const camera::CameraModel& model, int inliers) {
  auto count_inside = [&](const detail::FrameFeatures& from, const Eigen::Matrix3d& R_to_from) {
    int inside = 0;
    double row = 0.0, col = 0.0;
    for (const Eigen::Vector3d& bearing : from.bearing_camera) {
      if (model.RayToPixel(R_to_from * bearing, &row, &col)) ++inside;
    }
    return inside;
  };
  const int expected = std::min(count_inside(b, R_a_b), count_inside(a, R_a_b.transpose()));
  return expected > 0 ? std::min(1.0, static_cast<double>(inliers) / expected) : 0.0;
}

// Guided matching with the prior (or, with prior_known false, against every feature), RANSAC,
// matching again around the RANSAC rotation, RANSAC.
PairResult VerifyPair(const detail::FrameFeatures& a, const detail::FeatureGrid& grid_a,
                      const detail::FrameFeatures& b, const Eigen::Matrix3d& R_a_b_prior,
                      bool prior_known, const camera::CameraModel& model,
                      const FrontEndOptions& options, uint64_t seed) {
  PairResult result;
  RotationRansacOptions ransac;
  ransac.threshold_rad = options.ransac_threshold_px * model.PixelAngleRad();
  ransac.max_iterations = options.ransac_max_iterations;
  ransac.min_iterations = std::min(10, ransac.max_iterations);
  ransac.seed = seed;
  ransac.robust_scale_rad = options.robust_scale_px * model.PixelAngleRad();
  detail::GuidedMatchOptions match;
  match.radius_px = options.search_radius_px;
  match.max_distance = options.max_descriptor_distance;
  match.ratio = options.ratio_test;
  match.min_distance_margin = options.min_distance_margin;
  Eigen::Matrix3d R_a_b = R_a_b_prior;
  const double max_prior_deviation_rad = options.max_prior_deviation_deg * kDegToRad;
  std::vector<std::pair<int, int>> matches;
  for (int stage = 0; stage < 2; ++stage) {
    if (stage == 0 && !prior_known) {
      detail::MatchUnguided(a, b, match, &matches);
    } else {
      detail::MatchGuided(a, grid_a, b, R_a_b, model, match, &matches);
    }
    result.candidates = static_cast<int>(matches.size());
    result.inliers = 0;
    if (static_cast<int>(matches.size()) < options.min_inliers) return result;
    std::vector<Eigen::Vector3d> bearings_a, bearings_b;
    bearings_a.reserve(matches.size());
    bearings_b.reserve(matches.size());
    for (const auto& [i, j] : matches) {
      bearings_a.push_back(a.bearing_camera[i]);
      bearings_b.push_back(b.bearing_camera[j]);
    }
    RotationRansacResult estimate;
    std::string ignored;
    if (!EstimateRotationRansac(bearings_a, bearings_b, ransac, &estimate, &ignored)) return result;
    result.inliers = static_cast<int>(estimate.inliers.size());
    if (result.inliers < options.min_inliers) return result;
    R_a_b = estimate.R_a_b;
    // A rotation further from the prior than the prior can be wrong is a chance set (e.g.
    // repetitive texture shifted by a period), not the match the window was searched for.
    if (prior_known &&
        Eigen::AngleAxisd(R_a_b_prior.transpose() * R_a_b).angle() > max_prior_deviation_rad) {
      result.inliers = 0;
      return result;
    }
    if (stage == 1) {
      result.match_fraction = MatchFraction(a, b, R_a_b, model, result.inliers);
      if (result.inliers < options.min_inlier_ratio * result.candidates) return result;
      if (result.match_fraction < options.min_match_fraction) return result;
      result.verified = true;
      result.R_a_b = estimate.R_a_b;
      result.rms_error_rad = estimate.rms_error_rad;
      for (const int k : estimate.inliers) result.matches.push_back(matches[k]);
    }
    match.radius_px = options.refine_radius_px;
  }
  return result;
}

// Bearings that carry a photometric pair's rotation into the joint solve: rays through a 3 x 3
// grid of frame a (at a fifth, half and four fifths of each side) that land in frame b.
struct PhotometricBearing {
  Eigen::Vector3d ray_a;
  Eigen::Vector2d pixel_a;  // (row, col)
  Eigen::Vector3d ray_b;
  Eigen::Vector2d pixel_b;
};
std::vector<PhotometricBearing> PhotometricBearings(const Eigen::Matrix3d& R_a_b,
                                                    const camera::CameraModel& model) {
  std::vector<PhotometricBearing> bearings;
  constexpr double kFractions[] = {0.2, 0.5, 0.8};
  for (const double fr : kFractions) {
    for (const double fc : kFractions) {
      PhotometricBearing b;
      b.pixel_a = {fr * (model.rows() - 1), fc * (model.cols() - 1)};
      b.ray_a = model.PixelToRay(b.pixel_a.x(), b.pixel_a.y());
      b.ray_b = (R_a_b.transpose() * b.ray_a).normalized();
      if (model.RayToPixel(b.ray_b, &b.pixel_b.x(), &b.pixel_b.y())) bearings.push_back(b);
    }
  }
  return bearings;
}

// The least bearings a photometric pair must keep in both frames.
constexpr int kMinPhotometricBearings = 3;

// Aligns the candidate frame pairs in parallel from their grey copies at their priors; the verified
// ones that keep enough bearings are appended to tracks->pairs (their bearings are not yet
// tracks). False when cancelled.
bool AlignCandidatePairs(const std::vector<cv::Mat>& reduced, int scale,
                         const camera::CameraModel& model,
                         const std::vector<PairToAlign>& candidates,
                         const FrontEndOptions& options, int num_threads,
                         const CancelledCallback& cancelled,
                         std::vector<int>* verified_pairs_per_frame, FeatureTracks* tracks) {
  const auto start = std::chrono::steady_clock::now();
  const std::vector<QuaternionVector>& blur = tracks->exposure_path;
  std::vector<PhotometricPair> aligned(candidates.size());
  const bool done = ParallelFor(static_cast<int>(candidates.size()), num_threads, cancelled,
                                [&](int c) {
                                  const PairToAlign& pair = candidates[c];
                                  AlignmentPyramid a = MakeAlignmentPyramid(
                                      reduced[pair.frame_a], scale, options.photometric);
                                  AlignmentPyramid b = MakeAlignmentPyramid(
                                      reduced[pair.frame_b], scale, options.photometric);
                                  if (!blur.empty()) {
                                    a.exposure_path = blur[pair.frame_a];
                                    b.exposure_path = blur[pair.frame_b];
                                  }
                                  aligned[c] = AlignPhotometrically(a, b, model, pair.R_a_b_prior,
                                                                    options.photometric);
                                });
  if (!done) return false;
  for (size_t c = 0; c < candidates.size(); ++c) {
    if (!aligned[c].verified) continue;
    const int bearings = static_cast<int>(PhotometricBearings(aligned[c].R_a_b, model).size());
    if (bearings < kMinPhotometricBearings) continue;
    VerifiedPair pair;
    pair.frame_a = candidates[c].frame_a;
    pair.frame_b = candidates[c].frame_b;
    pair.R_a_b = aligned[c].R_a_b;
    pair.inliers = pair.candidates = bearings;
    pair.rms_error_rad = aligned[c].sigma_rad * std::sqrt(static_cast<double>(bearings));
    pair.match_fraction = aligned[c].ncc;
    pair.photometric = true;
    tracks->pairs.push_back(pair);
    ++(*verified_pairs_per_frame)[pair.frame_a];
    ++(*verified_pairs_per_frame)[pair.frame_b];
    ++tracks->photometric_pairs;
  }
  tracks->photometric_tried += static_cast<int>(candidates.size());
  tracks->photometric_time_s += SecondsSince(start);
  return true;
}

// A photometric pair's rotation as tracks: the rays on a grid of frame a and where the rotation
// puts them in frame b, one track each.
void AddPhotometricBearings(const VerifiedPair& pair, const camera::CameraModel& model,
                            FeatureTracks* tracks, std::vector<int>* observations_per_frame) {
  for (const auto& [ray_a, pixel_a, ray_b, pixel_b] : PhotometricBearings(pair.R_a_b, model)) {
    const int track = tracks->num_tracks++;
    tracks->observations.push_back({pair.frame_a, track, pixel_a.x(), pixel_a.y(), ray_a});
    tracks->observations.push_back({pair.frame_b, track, pixel_b.x(), pixel_b.y(), ray_b});
    ++(*observations_per_frame)[pair.frame_a];
    ++(*observations_per_frame)[pair.frame_b];
  }
}

void SortPairsAndObservations(FeatureTracks* tracks) {
  std::sort(tracks->pairs.begin(), tracks->pairs.end(),
            [](const VerifiedPair& x, const VerifiedPair& y) {
              return x.frame_a != y.frame_a ? x.frame_a < y.frame_a : x.frame_b < y.frame_b;
            });
  std::stable_sort(tracks->observations.begin(), tracks->observations.end(),
                   [](const BearingObservation& x, const BearingObservation& y) {
                     return x.frame != y.frame ? x.frame < y.frame : x.track < y.track;
                   });
}

// Worker threads for FrontEndOptions::num_threads (0: all hardware threads), in [1, 64].
int ThreadCount(int requested) {
  const int threads =
      requested > 0 ? requested : static_cast<int>(std::thread::hardware_concurrency());
  return std::clamp(threads, 1, 64);
}

// The orientation priors as rotation matrices; false with *error (prefixed by `caller`) on a
// zero or non-finite one.
bool PriorRotations(const QuaternionVector& q_world_camera_prior, const std::string& caller,
                    std::vector<Eigen::Matrix3d>* R_world_camera, std::string* error) {
  R_world_camera->resize(q_world_camera_prior.size());
  for (size_t k = 0; k < q_world_camera_prior.size(); ++k) {
    const double norm = q_world_camera_prior[k].norm();
    if (!std::isfinite(norm) || norm < 1e-6) {
      return Fail(caller + ": orientation prior " + std::to_string(k) + " is zero or not finite",
                  error);
    }
    (*R_world_camera)[k] = q_world_camera_prior[k].normalized().toRotationMatrix();
  }
  return true;
}

int Find(std::vector<int>* parent, int x) {
  while ((*parent)[x] != x) {
    (*parent)[x] = (*parent)[(*parent)[x]];
    x = (*parent)[x];
  }
  return x;
}

}  // namespace

bool FramesFromRecording(const CameraRecording& camera, const camera::CameraModel& model,
                         std::vector<cv::Mat>* frames, std::string* error) {
  if (!camera::ValidateCameraRecording(camera, model, error)) return false;
  const int64_t count = camera.NumFrames();
  frames->assign(count, cv::Mat());
  for (cv::Mat& frame : *frames) frame.create(model.rows(), model.cols(), CV_8UC3);
  // In batches: the course layout interleaves the frames pixel by pixel, so one frame at a time
  // would read the whole recording once per frame.
  constexpr int64_t kBatch = 64;
  for (int64_t first = 0; first < count; first += kBatch) {
    std::vector<uint8_t*> batch;
    for (int64_t k = first; k < std::min(count, first + kBatch); ++k) {
      batch.push_back((*frames)[k].data);
    }
    if (!ReadFrames(camera, first, batch, error)) return false;
  }
  return true;
}

bool BuildFeatureTracks(const std::vector<cv::Mat>& frames, const camera::CameraModel& model,
                        const QuaternionVector& q_world_camera_prior,
                        const FrontEndOptions& options, FeatureTracks* tracks, std::string* error,
                        const CancelledCallback& cancelled) {
  return BuildFeatureTracks(frames, model, q_world_camera_prior, std::vector<int>(), options,
                            tracks, error, cancelled);
}

bool BuildFeatureTracks(const std::vector<cv::Mat>& frames, const camera::CameraModel& model,
                        const QuaternionVector& q_world_camera_prior,
                        const std::vector<int>& prior_segment, const FrontEndOptions& options,
                        FeatureTracks* tracks, std::string* error,
                        const CancelledCallback& cancelled) {
  const FrameBatchReader read = [&frames](int first, int count, std::vector<cv::Mat>* batch,
                                          std::string*) {
    batch->assign(frames.begin() + first, frames.begin() + first + count);
    return true;
  };
  return BuildFeatureTracks(static_cast<int>(frames.size()), read, model, q_world_camera_prior,
                            prior_segment, {}, options, tracks, error, cancelled);
}

bool BuildFeatureTracks(int num_frames, const FrameBatchReader& read_frames,
                        const camera::CameraModel& model,
                        const QuaternionVector& q_world_camera_prior,
                        const std::vector<int>& prior_segment,
                        const std::vector<QuaternionVector>& exposure_path,
                        const FrontEndOptions& options, FeatureTracks* tracks, std::string* error,
                        const CancelledCallback& cancelled) {
  if (!options.IsValid(error)) return false;
  if (num_frames < 0 || static_cast<size_t>(num_frames) != q_world_camera_prior.size()) {
    return Fail("BuildFeatureTracks: " + std::to_string(num_frames) + " frames but " +
                    std::to_string(q_world_camera_prior.size()) + " orientation priors",
                error);
  }
  if (!prior_segment.empty() && prior_segment.size() != static_cast<size_t>(num_frames)) {
    return Fail("BuildFeatureTracks: " + std::to_string(num_frames) + " frames but " +
                    std::to_string(prior_segment.size()) + " prior segment ids",
                error);
  }
  auto same_segment = [&prior_segment](int i, int j) {
    return prior_segment.empty() || prior_segment[i] == prior_segment[j];
  };
  if (!exposure_path.empty() && exposure_path.size() != static_cast<size_t>(num_frames)) {
    return Fail("BuildFeatureTracks: " + std::to_string(num_frames) + " frames but " +
                    std::to_string(exposure_path.size()) + " exposure paths",
                error);
  }
  for (const QuaternionVector& path : exposure_path) {
    for (const Eigen::Quaterniond& q : path) {
      if (!q.coeffs().allFinite() || std::abs(q.norm() - 1.0) > 1e-6) {
        return Fail("BuildFeatureTracks: an exposure path holds a non-unit orientation", error);
      }
    }
  }
  std::vector<Eigen::Matrix3d> R_world_camera;
  if (!PriorRotations(q_world_camera_prior, "BuildFeatureTracks", &R_world_camera, error)) {
    return false;
  }
  const int num_threads = ThreadCount(options.num_threads);
  *tracks = FeatureTracks();
  tracks->exposure_path = exposure_path;

  // Features, a batch of frames at a time: only the batch's images are held.
  constexpr int kFramesPerBatch = 32;
  double features_s = 0.0, read_s = 0.0;
  std::vector<detail::FrameFeatures> features(num_frames);
  // With photometric pairs: each frame grey and reduced (a few tens of kB), for the frames that
  // turn out to have no verified pair.
  std::vector<cv::Mat> reduced(options.photometric_pairs ? num_frames : 0);
  const int reduced_scale = AlignmentScale(model.cols(), options.photometric);
  std::vector<cv::Mat> batch;
  for (int first = 0; first < num_frames; first += kFramesPerBatch) {
    const int count = std::min(kFramesPerBatch, num_frames - first);
    auto start = std::chrono::steady_clock::now();
    batch.clear();
    if (!read_frames(first, count, &batch, error)) return false;
    read_s += SecondsSince(start);
    start = std::chrono::steady_clock::now();
    if (static_cast<int>(batch.size()) != count) {
      return Fail("BuildFeatureTracks: asked for " + std::to_string(count) + " frames from " +
                      std::to_string(first) + ", got " + std::to_string(batch.size()),
                  error);
    }
    for (int j = 0; j < count; ++j) {
      const cv::Mat& frame = batch[j];
      if (frame.rows != model.rows() || frame.cols != model.cols()) {
        std::ostringstream message;
        message << "BuildFeatureTracks: frame " << first + j << ": expected " << model.rows()
                << " x " << model.cols() << " pixels, got " << frame.rows << " x " << frame.cols;
        return Fail(message.str(), error);
      }
      if (frame.type() != CV_8UC3 && frame.type() != CV_8UC1) {
        return Fail("BuildFeatureTracks: frame " + std::to_string(first + j) +
                        ": expected 8-bit RGB (CV_8UC3) or gray (CV_8UC1), got OpenCV type " +
                        std::to_string(frame.type()),
                    error);
      }
    }
    const bool detected = ParallelFor(count, num_threads, cancelled, [&](int j) {
      detail::DetectFrameFeatures(batch[j], model, q_world_camera_prior[first + j], options,
                                  &features[first + j]);
      if (options.photometric_pairs) {
        int scale = 1;
        reduced[first + j] = ReduceForAlignment(batch[j], options.photometric, &scale);
      }
    });
    if (!detected) return Fail("interrupted", error);
    features_s += SecondsSince(start);
  }
  batch.clear();
  tracks->features_per_frame.resize(num_frames);
  for (int k = 0; k < num_frames; ++k)
    tracks->features_per_frame[k] = static_cast<int>(features[k].size());
  tracks->features_time_s = features_s;
  tracks->frames_read_time_s = read_s;

  // Pairs.
  auto start = std::chrono::steady_clock::now();
  std::vector<detail::FeatureGrid> grids;
  grids.reserve(num_frames);
  for (int k = 0; k < num_frames; ++k)
    grids.emplace_back(features[k], model.rows(), model.cols(), kGridCellPx);
  std::vector<std::pair<int, int>> pairs = detail::SelectFramePairs(R_world_camera, model, options);
  // Across a break in the priors their overlap says nothing: the next frames are always tried.
  if (!prior_segment.empty()) {
    for (int i = 0; i < num_frames; ++i) {
      for (int j = i + 1; j < num_frames && j <= i + options.near_pairs; ++j) {
        if (!same_segment(i, j)) pairs.emplace_back(i, j);
      }
    }
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  }
  pairs.erase(
      std::remove_if(pairs.begin(), pairs.end(),
                     [&](const std::pair<int, int>& p) {
                       return static_cast<int>(features[p.first].size()) < options.min_inliers ||
                              static_cast<int>(features[p.second].size()) < options.min_inliers;
                     }),
      pairs.end());
  std::vector<PairResult> results(pairs.size());
  const bool matched =
      ParallelFor(static_cast<int>(pairs.size()), num_threads, cancelled, [&](int p) {
        const auto [i, j] = pairs[p];
        results[p] = VerifyPair(features[i], grids[i], features[j],
                                R_world_camera[i].transpose() * R_world_camera[j],
                                same_segment(i, j), model, options,
                                options.ransac_seed + static_cast<uint64_t>(p));
      });
  if (!matched) return Fail("interrupted", error);
  tracks->pairs_tried = static_cast<int>(pairs.size());

  // Tracks: union-find over (frame, feature) nodes joined by verified matches.
  std::vector<int> offset(num_frames + 1, 0);
  for (int k = 0; k < num_frames; ++k)
    offset[k + 1] = offset[k] + static_cast<int>(features[k].size());
  std::vector<int> parent(offset[num_frames]);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<int> verified_pairs_per_frame(num_frames, 0);
  int64_t total_candidates = 0, total_inliers = 0;
  const double away_angle_rad = options.loop_away_angle_deg * kDegToRad;
  for (size_t p = 0; p < pairs.size(); ++p) {
    const PairResult& result = results[p];
    total_candidates += result.candidates;
    total_inliers += result.inliers;
    if (!result.verified) continue;
    const auto [i, j] = pairs[p];
    VerifiedPair verified;
    verified.frame_a = i;
    verified.frame_b = j;
    verified.R_a_b = result.R_a_b;
    verified.candidates = result.candidates;
    verified.inliers = result.inliers;
    verified.rms_error_rad = result.rms_error_rad;
    verified.match_fraction = result.match_fraction;
    verified.loop = detail::IsLoopPair(R_world_camera, i, j, away_angle_rad);
    tracks->pairs.push_back(verified);
    if (verified.loop) ++tracks->loop_pairs;
    ++verified_pairs_per_frame[i];
    ++verified_pairs_per_frame[j];
    for (const auto& [feature_i, feature_j] : result.matches) {
      const int root_i = Find(&parent, offset[i] + feature_i);
      const int root_j = Find(&parent, offset[j] + feature_j);
      if (root_i != root_j) parent[std::max(root_i, root_j)] = std::min(root_i, root_j);
    }
  }
  if (options.photometric_pairs) {
    // Frames one and two apart, of one prior segment, where a frame at or between them has no
    // verified feature pair: (a, a + 2) so that the consistency check sees pairs bridging a + 1;
    // none where a feature pair joins the two already.
    const std::vector<int> feature_pairs = verified_pairs_per_frame;
    auto unpaired = [&feature_pairs](int k) { return feature_pairs[k] == 0; };
    std::set<std::pair<int, int>> joined;
    for (const VerifiedPair& pair : tracks->pairs) joined.emplace(pair.frame_a, pair.frame_b);
    std::vector<PairToAlign> candidates;
    auto add = [&](int a, int b) {
      candidates.push_back({a, b, R_world_camera[a].transpose() * R_world_camera[b]});
    };
    for (int a = 0; a + 1 < num_frames; ++a) {
      if (same_segment(a, a + 1) && (unpaired(a) || unpaired(a + 1))) add(a, a + 1);
      if (a + 2 < num_frames && same_segment(a, a + 2) &&
          (unpaired(a) || unpaired(a + 1) || unpaired(a + 2)) && joined.count({a, a + 2}) == 0) {
        add(a, a + 2);
      }
    }
    if (!AlignCandidatePairs(reduced, reduced_scale, model, candidates, options, num_threads,
                             cancelled, &verified_pairs_per_frame, tracks)) {
      return Fail("interrupted", error);
    }
  }
  tracks->frame_pairs = static_cast<int>(tracks->pairs.size());
  tracks->inlier_ratio =
      total_candidates > 0 ? static_cast<double>(total_inliers) / total_candidates : 0.0;

  // Group the nodes by root; nodes are visited frame by frame, so each group is in frame order.
  // Roots are the smallest node of their set, so sets come out in order of first appearance.
  std::vector<std::vector<int>> groups(offset[num_frames]);  // root -> nodes
  for (int node = 0; node < offset[num_frames]; ++node) groups[Find(&parent, node)].push_back(node);
  std::vector<int> node_frame(offset[num_frames]);
  for (int k = 0; k < num_frames; ++k) {
    for (int node = offset[k]; node < offset[k + 1]; ++node) node_frame[node] = k;
  }
  std::vector<int> observations_per_frame(num_frames, 0);
  for (const std::vector<int>& nodes : groups) {
    if (nodes.size() < 2) continue;
    bool conflict = false;
    for (size_t n = 1; n < nodes.size(); ++n) {
      if (node_frame[nodes[n]] == node_frame[nodes[n - 1]]) conflict = true;
    }
    if (conflict) {
      ++tracks->conflicting_tracks;
      continue;
    }
    const int track = tracks->num_tracks++;
    for (const int node : nodes) {
      const int k = node_frame[node];
      const int feature = node - offset[k];
      BearingObservation observation;
      observation.frame = k;
      observation.track = track;
      observation.row_px = features[k].pixel_rc[feature].x();
      observation.col_px = features[k].pixel_rc[feature].y();
      observation.bearing_camera = features[k].bearing_camera[feature];
      tracks->observations.push_back(observation);
      ++observations_per_frame[k];
    }
  }
  // A photometric pair's rotation enters as bearings.
  for (const VerifiedPair& pair : tracks->pairs) {
    if (pair.photometric) AddPhotometricBearings(pair, model, tracks, &observations_per_frame);
  }
  SortPairsAndObservations(tracks);
  for (int k = 0; k < num_frames; ++k) {
    if (verified_pairs_per_frame[k] == 0) {
      tracks->frames_dropped.emplace_back(
          k, features[k].size() == 0 ? "no features" : "no verified pair");
    } else if (observations_per_frame[k] == 0) {
      tracks->frames_dropped.emplace_back(k, "no track");
    }
  }
  tracks->matching_time_s = SecondsSince(start);
  tracks->alignment_frames = std::move(reduced);
  tracks->alignment_scale = reduced_scale;
  return true;
}

std::vector<std::pair<int, int>> FramesNoPairJoins(const FeatureTracks& tracks,
                                                   const std::vector<int>& prior_segment) {
  const int num_frames = static_cast<int>(tracks.features_per_frame.size());
  std::set<std::pair<int, int>> joined;
  for (const VerifiedPair& pair : tracks.pairs) joined.emplace(pair.frame_a, pair.frame_b);
  const bool one_segment = prior_segment.size() != static_cast<size_t>(num_frames);
  auto same_segment = [&](int i, int j) {
    return one_segment || prior_segment[i] == prior_segment[j];
  };
  auto missed = [&joined](int a) { return joined.count({a, a + 1}) == 0; };
  std::vector<std::pair<int, int>> candidates;
  for (int a = 0; a + 1 < num_frames; ++a) {
    if (same_segment(a, a + 1) && missed(a)) candidates.emplace_back(a, a + 1);
    if (a + 2 < num_frames && same_segment(a, a + 2) && (missed(a) || missed(a + 1)) &&
        joined.count({a, a + 2}) == 0) {
      candidates.emplace_back(a, a + 2);
    }
  }
  return candidates;
}

std::vector<PairToAlign> PhotometricLoopPairs(const FeatureTracks& tracks,
                                              const QuaternionVector& q_world_camera_prior,
                                              const camera::CameraModel& model,
                                              const FrontEndOptions& options) {
  const int num_frames = static_cast<int>(tracks.features_per_frame.size());
  std::vector<PairToAlign> loops;
  std::vector<Eigen::Matrix3d> R_world_camera;
  std::string unused;
  if (q_world_camera_prior.size() != static_cast<size_t>(num_frames) ||
      options.photometric_loop_pairs_per_frame <= 0 ||
      !PriorRotations(q_world_camera_prior, "PhotometricLoopPairs", &R_world_camera, &unused)) {
    return loops;
  }
  std::set<std::pair<int, int>> joined;
  std::vector<bool> has_long_pair(num_frames, false);
  for (const VerifiedPair& pair : tracks.pairs) {
    joined.emplace(pair.frame_a, pair.frame_b);
    if (pair.frame_b - pair.frame_a > options.near_pairs) {
      has_long_pair[pair.frame_a] = has_long_pair[pair.frame_b] = true;
    }
  }
  for (int a = 0; a < num_frames; ++a) {
    if (has_long_pair[a]) continue;
    for (const int b : detail::BestPerGapClass(R_world_camera, model, options.min_overlap, a,
                                               a + options.near_pairs + 1,
                                               options.photometric_loop_pairs_per_frame)) {
      PairToAlign loop{a, b, Eigen::Matrix3d::Identity()};
      if (joined.count({a, b}) != 0 || !RotationAlongPairs(tracks, a, b, &loop.R_a_b_prior)) {
        continue;
      }
      loop.R_a_b_prior = Eigen::Quaterniond(loop.R_a_b_prior).normalized().toRotationMatrix();
      loops.push_back(loop);
    }
  }
  return loops;
}

bool AddPhotometricPairs(const camera::CameraModel& model,
                         const std::vector<PairToAlign>& frame_pairs,
                         const FrontEndOptions& options, FeatureTracks* tracks, std::string* error,
                         const CancelledCallback& cancelled) {
  if (!options.IsValid(error)) return false;
  const int num_frames = static_cast<int>(tracks->features_per_frame.size());
  if (static_cast<int>(tracks->alignment_frames.size()) != num_frames) {
    return Fail("AddPhotometricPairs: the front end kept no grey copies of the frames "
                "(FrontEndOptions::photometric_pairs off, or cleared)",
                error);
  }
  std::set<std::pair<int, int>> joined;
  std::vector<int> verified_pairs_per_frame(num_frames, 0);
  for (const VerifiedPair& pair : tracks->pairs) {
    joined.emplace(pair.frame_a, pair.frame_b);
    ++verified_pairs_per_frame[pair.frame_a];
    ++verified_pairs_per_frame[pair.frame_b];
  }
  std::vector<PairToAlign> candidates;
  for (const PairToAlign& pair : frame_pairs) {
    const int a = pair.frame_a, b = pair.frame_b;
    if (a < 0 || b >= num_frames || a >= b) {
      return Fail("AddPhotometricPairs: frame pair (" + std::to_string(a) + ", " +
                      std::to_string(b) + ") is not two frames in order of " +
                      std::to_string(num_frames),
                  error);
    }
    if (!pair.R_a_b_prior.allFinite() ||
        !(pair.R_a_b_prior * pair.R_a_b_prior.transpose()).isIdentity(1e-6) ||
        !(pair.R_a_b_prior.determinant() > 0.0)) {
      return Fail("AddPhotometricPairs: the prior of frame pair (" + std::to_string(a) + ", " +
                      std::to_string(b) + ") is not a rotation",
                  error);
    }
    if (joined.insert({a, b}).second) candidates.push_back(pair);
  }
  const int num_threads = ThreadCount(options.num_threads);
  const auto start = std::chrono::steady_clock::now();
  const size_t before = tracks->pairs.size();
  const int photometric_before = tracks->photometric_pairs;
  if (!AlignCandidatePairs(tracks->alignment_frames, tracks->alignment_scale, model, candidates,
                           options, num_threads, cancelled, &verified_pairs_per_frame, tracks)) {
    return Fail("interrupted", error);
  }
  std::vector<int> observations_per_frame(num_frames, 0);
  std::vector<bool> gained(num_frames, false);
  for (size_t p = before; p < tracks->pairs.size(); ++p) {
    AddPhotometricBearings(tracks->pairs[p], model, tracks, &observations_per_frame);
    gained[tracks->pairs[p].frame_a] = gained[tracks->pairs[p].frame_b] = true;
  }
  tracks->photometric_pairs_added += tracks->photometric_pairs - photometric_before;
  tracks->frame_pairs = static_cast<int>(tracks->pairs.size());
  SortPairsAndObservations(tracks);
  std::vector<std::pair<int, std::string>>& dropped = tracks->frames_dropped;
  dropped.erase(std::remove_if(dropped.begin(), dropped.end(),
                               [&gained](const std::pair<int, std::string>& d) {
                                 return gained[d.first];
                               }),
                dropped.end());
  tracks->matching_time_s += SecondsSince(start);
  return true;
}

bool AddPhotometricPairsAtPriors(const camera::CameraModel& model,
                                 const QuaternionVector& q_world_camera_prior,
                                 const std::vector<std::pair<int, int>>& frame_pairs,
                                 const FrontEndOptions& options, FeatureTracks* tracks,
                                 std::string* error, const CancelledCallback& cancelled) {
  const int num_frames = static_cast<int>(tracks->features_per_frame.size());
  if (q_world_camera_prior.size() != static_cast<size_t>(num_frames)) {
    return Fail("AddPhotometricPairsAtPriors: " + std::to_string(num_frames) + " frames but " +
                    std::to_string(q_world_camera_prior.size()) + " orientation priors",
                error);
  }
  std::vector<Eigen::Matrix3d> R_world_camera;
  if (!PriorRotations(q_world_camera_prior, "AddPhotometricPairsAtPriors", &R_world_camera,
                      error)) {
    return false;
  }
  std::vector<PairToAlign> pairs;
  for (const auto& [a, b] : frame_pairs) {
    const bool in_range = a >= 0 && b < num_frames && a < b;
    pairs.push_back({a, b,
                     in_range ? Eigen::Matrix3d(R_world_camera[a].transpose() * R_world_camera[b])
                              : Eigen::Matrix3d::Identity()});
  }
  return AddPhotometricPairs(model, pairs, options, tracks, error, cancelled);
}

bool BridgeSegmentBreaks(const camera::CameraModel& model,
                         const QuaternionVector& q_world_camera_prior,
                         const std::vector<int>& prior_segment,
                         const std::vector<double>& frame_timestamp_s,
                         const std::vector<bool>& frame_excluded, const FrontEndOptions& options,
                         FeatureTracks* tracks, int* bridged,
                         std::string* error, const CancelledCallback& cancelled) {
  *bridged = 0;
  if (!options.IsValid(error)) return false;
  const auto start_time = std::chrono::steady_clock::now();
  const double matching_before = tracks->matching_time_s;
  const int num_frames = static_cast<int>(tracks->features_per_frame.size());
  if (q_world_camera_prior.size() != static_cast<size_t>(num_frames) ||
      prior_segment.size() != static_cast<size_t>(num_frames) ||
      frame_timestamp_s.size() != static_cast<size_t>(num_frames)) {
    return Fail("BridgeSegmentBreaks: " + std::to_string(num_frames) + " frames but " +
                    std::to_string(q_world_camera_prior.size()) + " orientation priors, " +
                    std::to_string(prior_segment.size()) + " segment ids, " +
                    std::to_string(frame_timestamp_s.size()) + " timestamps",
                error);
  }
  if (options.segment_bridge_start_step_deg <= 0.0) return true;
  std::vector<Eigen::Matrix3d> R_world_camera;
  if (!PriorRotations(q_world_camera_prior, "BridgeSegmentBreaks", &R_world_camera, error)) {
    return false;
  }
  // The rotation between frames a < b known without the pixels of the pair being bridged.
  auto known = [&](int a, int b, Eigen::Matrix3d* R_a_b) {
    if (RotationAlongPairs(*tracks, a, b, R_a_b)) return true;
    if (prior_segment[a] != prior_segment[b]) return false;
    *R_a_b = R_world_camera[a].transpose() * R_world_camera[b];
    return true;
  };
  auto joined = [&](int a, int b) {
    return std::any_of(tracks->pairs.begin(), tracks->pairs.end(), [&](const VerifiedPair& p) {
      return p.frame_a == a && p.frame_b == b;
    });
  };
  // A turn continued at its rate: the rotation vector of `turn` over `from_s`, over `to_s`.
  auto continued = [](const Eigen::Matrix3d& turn, double from_s, double to_s) {
    const double scale = from_s > 0.0 ? std::clamp(to_s / from_s, 0.25, 4.0) : 1.0;
    return Eigen::Matrix3d(
        Exp<double>(scale * Log<double>(Eigen::Quaterniond(turn).normalized())).toRotationMatrix());
  };
  const double step_rad = options.segment_bridge_start_step_deg * kDegToRad;
  // The starts around the prediction: a cube of 3 x 3 x 3 rotation vectors step_rad apart.
  std::vector<Eigen::Matrix3d> start_turns;
  for (int x = -1; x <= 1; ++x) {
    for (int y = -1; y <= 1; ++y) {
      for (int z = -1; z <= 1; ++z) {
        if (x == 0 && y == 0 && z == 0) continue;
        start_turns.push_back(Exp<double>(step_rad * Eigen::Vector3d(x, y, z)).toRotationMatrix());
      }
    }
  }
  const int num_threads = ThreadCount(options.num_threads);
  const std::vector<QuaternionVector>& blur = tracks->exposure_path;
  // Aligns (a, a + 1) from `prior`, or else from every start around it; the verified alignment
  // of the highest correlation joins the pairs (a false minimum that passes the tests
  // correlates less).
  auto bridge = [&](int a, const Eigen::Matrix3d& prior, bool* verified) {
    if (static_cast<int>(tracks->alignment_frames.size()) != num_frames) {
      return Fail("BridgeSegmentBreaks: the front end kept no grey copies of the frames", error);
    }
    AlignmentPyramid pyramid_a = MakeAlignmentPyramid(
        tracks->alignment_frames[a], tracks->alignment_scale, options.photometric);
    AlignmentPyramid pyramid_b = MakeAlignmentPyramid(
        tracks->alignment_frames[a + 1], tracks->alignment_scale, options.photometric);
    if (!blur.empty()) {
      pyramid_a.exposure_path = blur[a];
      pyramid_b.exposure_path = blur[a + 1];
    }
    const Eigen::Matrix3d prior_rotation = Eigen::Quaterniond(prior).normalized().toRotationMatrix();
    std::vector<PhotometricPair> aligned = {
        AlignPhotometrically(pyramid_a, pyramid_b, model, prior_rotation, options.photometric)};
    if (!aligned[0].verified) {
      aligned.resize(1 + start_turns.size());
      if (!ParallelFor(static_cast<int>(start_turns.size()), num_threads, cancelled, [&](int s) {
            const Eigen::Matrix3d start =
                Eigen::Quaterniond(prior * start_turns[s]).normalized().toRotationMatrix();
            aligned[1 + s] = AlignPhotometrically(pyramid_a, pyramid_b, model, start,
                                                  options.photometric);
          })) {
        return Fail("interrupted", error);
      }
    }
    const PhotometricPair* best = nullptr;
    for (const PhotometricPair& candidate : aligned) {
      if (candidate.verified && (best == nullptr || candidate.ncc > best->ncc)) best = &candidate;
    }
    *verified = false;
    if (best == nullptr) return true;
    const size_t before = tracks->pairs.size();
    if (!AddPhotometricPairs(model, {{a, a + 1, best->R_a_b}}, options, tracks, error,
                             cancelled)) {
      return false;
    }
    *verified = tracks->pairs.size() > before;
    *bridged += *verified ? 1 : 0;
    return true;
  };
  const std::vector<double>& t = frame_timestamp_s;
  auto excluded = [&frame_excluded](int k) {
    return k < static_cast<int>(frame_excluded.size()) && frame_excluded[k];
  };
  // Whether (a, a + 1) is to be bridged from the turn (c, c + 1).
  auto wanted = [&](int a, int c) {
    return prior_segment[a] != prior_segment[a + 1] && !excluded(a) && !excluded(a + 1) &&
           !excluded(c) && !excluded(c + 1) && !joined(a, a + 1);
  };
  // Forward: (a, a + 1) from the turn (a - 1, a).
  for (int a = 1; a + 1 < num_frames; ++a) {
    if (!wanted(a, a - 1)) continue;
    Eigen::Matrix3d before;
    if (!known(a - 1, a, &before)) continue;
    bool verified = false;
    if (!bridge(a, continued(before, t[a] - t[a - 1], t[a + 1] - t[a]), &verified)) return false;
  }
  // Backward: (a, a + 1) from the turn (a + 1, a + 2).
  for (int a = num_frames - 3; a >= 0; --a) {
    if (!wanted(a, a + 1)) continue;
    Eigen::Matrix3d after;
    if (!known(a + 1, a + 2, &after)) continue;
    bool verified = false;
    if (!bridge(a, continued(after, t[a + 2] - t[a + 1], t[a + 1] - t[a]), &verified)) {
      return false;
    }
  }
  // All of it matching (AddPhotometricPairs timed only its own share).
  tracks->matching_time_s = matching_before + SecondsSince(start_time);
  return true;
}

bool RotationAlongPairs(const FeatureTracks& tracks, int frame_a, int frame_b,
                        Eigen::Matrix3d* R_a_b) {
  if (frame_a < 0 || frame_b <= frame_a) return false;
  // Frames in order: each reached from an earlier one by a pair within [frame_a, frame_b].
  std::vector<std::optional<Eigen::Matrix3d>> reached(frame_b - frame_a + 1);
  reached[0] = Eigen::Matrix3d::Identity();
  for (const VerifiedPair& pair : tracks.pairs) {  // sorted by frame_a, then frame_b
    if (pair.frame_a < frame_a || pair.frame_b > frame_b) continue;
    const std::optional<Eigen::Matrix3d>& from = reached[pair.frame_a - frame_a];
    std::optional<Eigen::Matrix3d>& to = reached[pair.frame_b - frame_a];
    if (from && !to) to = Eigen::Matrix3d(*from * pair.R_a_b);
  }
  if (!reached.back()) return false;
  *R_a_b = *reached.back();
  return true;
}

}  // namespace orientrack::vision
