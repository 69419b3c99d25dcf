// vision::BuildFeatureTracks: the vision front end. Corners on every frame, unit bearing rays
// through the camera model, matching guided by the orientation priors between any two frames
// whose predicted views overlap (so that returning to a place closes the loop), verification by
// rotation-only two-point RANSAC on bearings, and tracks across frames by union-find.
//
// Frames: camera frame = body frame unless the caller rotates the priors (x optical axis, y left,
// z up); q_world_camera maps camera vectors to world. The camera only turns about its centre:
// bearing_ci = R_ci_cj * bearing_cj for the same world point in frames i and j.
#ifndef ORIENTRACK_VISION_FEATURE_TRACKS_H_
#define ORIENTRACK_VISION_FEATURE_TRACKS_H_

#include <Eigen/Core>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "camera/camera_model.h"
#include "core/cancellation.h"
#include "core/recordings.h"
#include "vision/front_end_options.h"

namespace orientrack::vision {

struct BearingObservation {
  int frame = 0;        // frame index
  int track = 0;        // track id, 0..num_tracks-1
  double row_px = 0.0;  // pixel position, continuous, pixel centres at integers (camera_model.h)
  double col_px = 0.0;
  Eigen::Vector3d bearing_camera = Eigen::Vector3d::UnitX();  // unit ray in the camera frame
};

// One verified frame pair: R_a_b with bearing_a = R_a_b * bearing_b, from RANSAC on its matches.
struct VerifiedPair {
  int frame_a = 0;  // frame_a < frame_b
  int frame_b = 0;
  Eigen::Matrix3d R_a_b = Eigen::Matrix3d::Identity();
  int candidates = 0;  // matches tried in the final RANSAC
  int inliers = 0;
  double rms_error_rad = 0.0;  // RMS angle residual of the inliers
  // Inliers / features predicted to lie in the other frame (FrontEndOptions::min_match_fraction).
  double match_fraction = 0.0;
  bool loop = false;  // see FrontEndOptions::loop_away_angle_deg
  // Aligned from the frames' pixels (FrontEndOptions::photometric_pairs): R_a_b is the
  // alignment's, inliers the bearings entered as tracks, rms_error_rad its sigma times their
  // square root (so that rms / sqrt(inliers) is the rotation's sigma), no matches.
  bool photometric = false;
};

struct FeatureTracks {
  std::vector<BearingObservation> observations;  // sorted by frame, then track
  int num_tracks = 0;                   // every track has >= 2 observations, in distinct frames
  std::vector<int> features_per_frame;  // corners described per frame
  std::vector<VerifiedPair> pairs;      // sorted by (frame_a, frame_b)
  int pairs_tried = 0;                  // frame pairs matched (overlap test passed)
  int frame_pairs = 0;                  // verified pairs
  // Verified pairs between which the camera looked away (FrontEndOptions::loop_away_angle_deg).
  int loop_pairs = 0;
  int photometric_pairs = 0;   // verified pairs aligned from their pixels
  int photometric_tried = 0;   // frame pairs aligned
  double photometric_time_s = 0.0;  // included in matching_time_s [s]
  // Of photometric_pairs, those AddPhotometricPairs (or ...AtPriors) added.
  int photometric_pairs_added = 0;
  // With FrontEndOptions::photometric_pairs: each frame grey and area-reduced for the alignment
  // (a few tens of kB each; ReduceForAlignment, the factor alignment_scale), kept for
  // AddPhotometricPairs. The caller may clear them.
  std::vector<cv::Mat> alignment_frames;
  int alignment_scale = 0;
  // Per frame, the camera's path over its exposure (AlignmentPyramid::exposure_path: the
  // motion blur the alignments model), as given to BuildFeatureTracks; empty: none modelled.
  std::vector<QuaternionVector> exposure_path;
  // RANSAC inliers / candidate matches over all tried pairs (0 when none had candidates).
  double inlier_ratio = 0.0;
  int conflicting_tracks = 0;  // tracks dropped for holding two features of one frame
  // (frame, reason): "no features", "no verified pair", "no track" (verified, but every match
  // fell into a dropped track).
  std::vector<std::pair<int, std::string>> frames_dropped;
  double features_time_s = 0.0;  // corners, sub-pixel refinement, bearings, descriptors [s]
  double matching_time_s = 0.0;  // pair selection, guided matching, RANSAC, tracks [s]
  double frames_read_time_s = 0.0;  // reading (decoding) the frames, not in features_time_s [s]
};

// frames: K images (CV_8UC3 RGB or CV_8UC1), all model.rows() x model.cols().
// q_world_camera_prior: one predicted camera orientation per frame (e.g. from the IMU-only
// solve; may be off by a few degrees in absolute heading and by ~1-3 deg relative over long
// spans). cancelled: polled between frames and pairs, may be empty.
// Errors (false, *error): invalid options, frame count != prior count, a frame of the wrong
// size or type, a non-finite or zero prior, cancellation ("interrupted"). Frames without
// texture or without any verified pair are not errors: they are listed in frames_dropped, and
// zero verified pairs give empty tracks (the caller falls back to the IMU alone).
[[nodiscard]] bool BuildFeatureTracks(const std::vector<cv::Mat>& frames,
                                      const camera::CameraModel& model,
                                      const QuaternionVector& q_world_camera_prior,
                                      const FrontEndOptions& options, FeatureTracks* tracks,
                                      std::string* error, const CancelledCallback& cancelled = {});

// The same, with the priors' reliability: prior_segment[k] (one per frame, or empty for one
// segment) groups frames whose relative priors hold; between frames of different segments (e.g.
// on either side of a gyro dropout, where the IMU did not see the motion) the relative prior is
// unknown: such pairs are matched against every feature instead of in a window, without the
// prior-deviation test, and the next near_pairs frames are tried whatever their predicted
// overlap.
[[nodiscard]] bool BuildFeatureTracks(const std::vector<cv::Mat>& frames,
                                      const camera::CameraModel& model,
                                      const QuaternionVector& q_world_camera_prior,
                                      const std::vector<int>& prior_segment,
                                      const FrontEndOptions& options, FeatureTracks* tracks,
                                      std::string* error, const CancelledCallback& cancelled = {});

// Fills *frames with frames [first, first + count) (CV_8UC3 RGB or CV_8UC1); called batch after
// batch with first increasing. False with *error to stop.
using FrameBatchReader =
    std::function<bool(int first, int count, std::vector<cv::Mat>* frames, std::string* error)>;

// The same with the frames read a batch at a time (and let go once their features are found):
// num_frames frames, one prior (and segment) per frame; exposure_path: one per frame (the
// camera's path over the frame's exposure, AlignmentPyramid::exposure_path, e.g. from the gyro:
// the motion blur the photometric alignments model) or empty (none).
[[nodiscard]] bool BuildFeatureTracks(int num_frames, const FrameBatchReader& read_frames,
                                      const camera::CameraModel& model,
                                      const QuaternionVector& q_world_camera_prior,
                                      const std::vector<int>& prior_segment,
                                      const std::vector<QuaternionVector>& exposure_path,
                                      const FrontEndOptions& options, FeatureTracks* tracks,
                                      std::string* error, const CancelledCallback& cancelled = {});

// Photometric pairs after the front end, from better priors: before the camera's time offset is
// known a fast turn's relative prior is several degrees off (0.1 s of offset error at a 50 deg/s
// change of rate is 5 deg), beyond what an alignment may move from it
// (PhotometricOptions::max_correction_deg), so the front end's alignments fail exactly where the
// features do (motion blur). Each pair (frame_a < frame_b; those a verified pair joins already
// are skipped) is aligned from tracks->alignment_frames starting at its prior; the verified ones
// join tracks->pairs and the tracks (bearings, as the front end's), and frames that gain a pair
// leave tracks->frames_dropped. Errors (false, *error): no grey copies kept, a pair out of range
// or order, a prior that is not a proper rotation, cancellation ("interrupted").
struct PairToAlign {
  int frame_a = 0;
  int frame_b = 0;
  Eigen::Matrix3d R_a_b_prior = Eigen::Matrix3d::Identity();  // bearing_a = R_a_b * bearing_b
};
[[nodiscard]] bool AddPhotometricPairs(const camera::CameraModel& model,
                                       const std::vector<PairToAlign>& frame_pairs,
                                       const FrontEndOptions& options, FeatureTracks* tracks,
                                       std::string* error,
                                       const CancelledCallback& cancelled = {});

// The same with the priors' relative rotations from one orientation prior per frame (e.g. the
// IMU-only trajectory at the time offset the verified pairs' turns give). Errors also: a prior
// count other than the frames', a non-finite or zero prior.
[[nodiscard]] bool AddPhotometricPairsAtPriors(
    const camera::CameraModel& model, const QuaternionVector& q_world_camera_prior,
    const std::vector<std::pair<int, int>>& frame_pairs, const FrontEndOptions& options,
    FeatureTracks* tracks, std::string* error, const CancelledCallback& cancelled = {});

// The rotation from frame_a to frame_b composed along verified pairs between frames in
// [frame_a, frame_b] (tracks.pairs sorted, as the front end leaves them); false when no chain
// of them joins the two.
[[nodiscard]] bool RotationAlongPairs(const FeatureTracks& tracks, int frame_a, int frame_b,
                                      Eigen::Matrix3d* R_a_b);

// The pairs for AddPhotometricPairsAtPriors after the front end: every two consecutive frames of
// one prior segment (prior_segment: one per frame; any other size, e.g. empty, is one segment)
// that no verified pair joins, and (a, a + 2) across such a miss.
std::vector<std::pair<int, int>> FramesNoPairJoins(const FeatureTracks& tracks,
                                                   const std::vector<int>& prior_segment);

// Loop pairs for AddPhotometricPairs (FrontEndOptions::photometric_loop_pairs_per_frame): for
// each frame that no verified pair joins to a frame more than options.near_pairs away, up to
// that many later frames more than near_pairs away whose views overlap at the priors
// (q_world_camera_prior, one per frame: PredictedOverlap >= options.min_overlap), the
// best-overlapping one per time-gap class [2^k, 2^(k+1)) frames, the largest gaps first, each
// with the rotation composed along the verified pairs between the two (RotationAlongPairs) as
// its prior; none where no chain joins them (across a gyro dropout, or a run cut off from the
// frames around it) or a verified pair joins them already. Empty for priors of another count.
std::vector<PairToAlign> PhotometricLoopPairs(const FeatureTracks& tracks,
                                              const QuaternionVector& q_world_camera_prior,
                                              const camera::CameraModel& model,
                                              const FrontEndOptions& options);

// Across prior-segment breaks (prior_segment, one per frame: frames on either side of a gyro
// dropout, where the IMU did not see the motion): each two consecutive frames of different
// segments that no verified pair joins are aligned from their pixels from the camera's turn over
// the interval before continued at its rate (the rotation between the two frames before, along
// verified pairs or, within one segment, from q_world_camera_prior, scaled to this interval's
// length, the ratio clamped to [1/4, 4]). Where that start is not verified, from each of the 26
// starts around it on a cube of rotation vectors options.segment_bridge_start_step_deg apart (its
// diagonals sqrt(3) times that), the verified alignment of the highest correlation joining the
// pairs (AddPhotometricPairs, which aligns it once more from its own rotation). Forward from the
// last frame joined before each run of breaks, then backward from the first frame joined after
// it, so a run is bridged from both ends. frame_excluded (one per frame, or empty): frames not to
// align (e.g. those the consistency check dropped). *bridged: the pairs added. Errors as
// AddPhotometricPairs's (invalid options included), and a prior, segment or timestamp count other
// than the frames'.
[[nodiscard]] bool BridgeSegmentBreaks(const camera::CameraModel& model,
                                       const QuaternionVector& q_world_camera_prior,
                                       const std::vector<int>& prior_segment,
                                       const std::vector<double>& frame_timestamp_s,
                                       const std::vector<bool>& frame_excluded,
                                       const FrontEndOptions& options, FeatureTracks* tracks,
                                       int* bridged, std::string* error,
                                       const CancelledCallback& cancelled = {});

// The frames of a camera recording as RGB cv::Mat (CV_8UC3, each its own buffer), checked against
// the model (camera::ValidateCameraRecording).
[[nodiscard]] bool FramesFromRecording(const CameraRecording& camera,
                                       const camera::CameraModel& model,
                                       std::vector<cv::Mat>* frames, std::string* error);

}  // namespace orientrack::vision

#endif  // ORIENTRACK_VISION_FEATURE_TRACKS_H_
