// vision::CheckFrameConsistency: frames whose content does not match their timestamp, found
// against the gyro before they enter the joint solve.
//
// A camera driver drops frames, repeats the last one when it stalls and stamps bursts of frames
// with the wrong time. Such a frame still matches other frames, and in the joint solve its
// bearings pull the trajectory (and the rig and the time offset) towards motion the IMU never
// saw. The gyro tells them apart: over the span between two frames the IMU-only trajectory
// predicts their relative rotation to a fraction of a degree. Two tests, both without ground
// truth:
//  - repeats: a frame equal to its predecessor (mean absolute difference of a pixel grid at
//    most repeat_max_mean_abs_diff) while the gyro turned the camera by more than
//    repeat_min_turn_px pixels between them: "repeats frame N";
//  - rotations: for each verified pair (a, b) its measured rotation R_a_b against the rotation
//    the body turned between the capture instants t - dt, seen through the rig R_body_camera
//    (fitted to the pairs themselves, robustly, so that the rig's prior may be degrees off). The
//    misfit's sigma grows with the turn (gyro scale errors), the body's rate at both ends (the
//    time offset's uncertainty) and the span (residual gyro bias). A pair is inconsistent beyond
//    max_sigmas. Frames are then removed one at a time, the one with the most inconsistent
//    pairs first, while some frame has more inconsistent than consistent pairs among those left
//    and stands out (its neighbours agree with the gyro across it, or its run of such frames is
//    cut off from the frames around it), so that a stretch where the IMU itself is wrong (an
//    undetected gyro freeze: every frame disagrees with it alike, and the view moves on
//    smoothly) loses no frame. A faulty frame's pairs are mostly inconsistent, and removing it
//    clears its partners' counts, so that good frames next to a burst of faulty ones stay.
//    A burst of mis-stamped frames may agree with the gyro pair by pair (the motion it shows,
//    of another time, can resemble the motion at its stamps) but matches none of the frames
//    around it: a run of at most max_island_frames whose every pair across its ends is
//    inconsistent, and whose end frames have no pair with the frames next to them (the view
//    jumps in time at both ends), is an island and leaves too; so is a run that matches only
//    itself (no verified pair, at any span, to a frame outside it) while the frames on both
//    sides have features and should have matched its ends: elsewhere in the recording
//    consecutive frames turned by as much (within a factor of two) were verified nearly always.
//    "inconsistent with the gyro". (Where the frames around such a run match nothing either,
//    FindBorrowedViews finds the run by its views.)
// Pairs between frames of different prior segments (the IMU was blind between them), and pairs
// further apart than max_span_s, are not tested.
#ifndef ORIENTRACK_VISION_FRAME_CONSISTENCY_H_
#define ORIENTRACK_VISION_FRAME_CONSISTENCY_H_

#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "camera/camera_model.h"
#include "core/recordings.h"
#include "vision/feature_tracks.h"

namespace orientrack::vision {

struct FrameConsistencyOptions {
  // Repeats: a frame counts as its predecessor's repeat at a mean absolute difference of at
  // most this over a grid of its pixels [8-bit levels], >= 0. Default 0.5 (a stalled driver
  // repeats the bytes; two exposures differ by their noise).
  double repeat_max_mean_abs_diff = 0.5;
  // ... when the gyro turned the camera by more than this many pixel angles between their
  // capture instants, > 0. Default 2.
  double repeat_min_turn_px = 2.0;
  // Rotation misfit sigma: floor [rad] + turn_fraction * the predicted turn + the body's rate
  // at both ends times time_offset_sigma_s + bias_sigma_rad_s * the span. Each > 0 (the
  // fraction and the bias >= 0). Defaults 2e-3 rad, 0.02, 3 ms, 3e-4 rad/s.
  double floor_rad = 2e-3;
  double turn_fraction = 0.02;
  double time_offset_sigma_s = 3e-3;
  double bias_sigma_rad_s = 3e-4;
  // Only pairs at most this far apart are tested [s], > 0: over longer spans (loop pairs) the
  // IMU-only trajectory drifts by more than a fault shows (degrees on the course board's gyro).
  // A faulty frame's pairs with its neighbours in time show it. Default 1 s.
  double max_span_s = 1.0;
  // A pair is inconsistent when its misfit exceeds this many sigmas, > 0. Default 5.
  double max_sigmas = 5.0;
  // A frame with more inconsistent than consistent pairs is removed only when it stands out:
  // at most this fraction of the pairs bridging it (between frames on either side that do not
  // look faulty) inconsistent, or, without such pairs, when no consistent pair joins its run of
  // faulty-looking frames to the frames around it. In [0, 1]. Default 0.25.
  double max_bridging_fraction = 0.25;
  // The longest run of frames taken for a mis-stamped island (a run that matches itself but
  // none of the frames around it), >= 2. Default 30.
  int max_island_frames = 30;
  // A run cut off from the frames on both sides is taken when consecutive frames turned by as
  // much as between its ends and their neighbours were verified at least this often elsewhere
  // (at least 10 such pairs), in [0, 1]. Default 0.95 (fast motion, whose blurred frames often
  // miss their neighbours, verified 72-75 % on a recording where a cut-off run was clean).
  double cut_off_min_match_fraction = 0.95;
  // In the vision solve (vision::SolveVisualInertial), with photometric pairs aligned at the
  // offset (FrontEndOptions::photometric_pairs_at_offset): around each run of at most this many
  // consecutive frames found inconsistent with the gyro, the frames just outside it are aligned
  // from their pixels and the check runs again (a view without corners
  // chains its frames with pairs one and two apart only, so a run that leaves would cut the
  // chain, and without a pair bridging it the check cannot tell a faulty frame from the IMU
  // being off there). 0 = none, in [0, 30]. Default 3.
  int max_bridged_run_frames = 3;
  // Borrowed views (vision::FindBorrowedViews): a group of frames that the verified pairs chain to
  // one another but to no other frame is dropped when most of them show the view of another frame
  // at most this far away in time [s], > 0, while the gyro turned the camera by at least
  // borrowed_view_min_turn_deg [deg], > 0, between the two. Defaults 5 s, 5 deg (an alignment
  // from equal views moves at most PhotometricOptions::max_correction_deg, 2).
  double borrowed_view_max_span_s = 5.0;
  double borrowed_view_min_turn_deg = 5.0;
  [[nodiscard]] bool IsValid(std::string* error) const;
};

struct InconsistentFrame {
  int frame = 0;  // index into the frames checked
  // "repeats frame N" (N: the index of the frame repeated, in the frames checked; the caller
  // renumbers) or "inconsistent with the gyro".
  std::string reason;
  int repeats = -1;  // N for a repeat, else -1
};

// One tested pair: its misfit against the body's rotation and the misfit's sigma [rad].
struct PairMisfit {
  int frame_a = 0, frame_b = 0;
  double misfit_rad = 0.0, sigma_rad = 0.0;
};

struct FrameConsistencyReport {
  std::vector<InconsistentFrame> inconsistent;  // in frame order
  int pairs_tested = 0;
  int pairs_inconsistent = 0;
  std::vector<PairMisfit> pairs;  // every tested pair
  // R_body_camera fitted to the pairs (the test's own; the joint solve estimates the rig).
  Eigen::Quaterniond q_body_camera = Eigen::Quaterniond::Identity();
  double check_time_s = 0.0;
};

// frames: the frames the tracks were built on (CV_8UC3 or CV_8UC1, one size); their timestamps
// on the camera clock; prior_segment one per frame (or empty: one segment); body: the IMU-only
// trajectory; time_offset_s: camera clock minus the capture instant (the offset search's);
// pixel_angle_rad: the camera's angle per pixel. False with *error only for invalid options or
// mismatched sizes.
[[nodiscard]] bool CheckFrameConsistency(const std::vector<cv::Mat>& frames,
                                         const std::vector<double>& frame_timestamp_s,
                                         const std::vector<int>& prior_segment,
                                         const FeatureTracks& tracks, const Trajectory& body,
                                         double time_offset_s, double pixel_angle_rad,
                                         const FrameConsistencyOptions& options,
                                         FrameConsistencyReport* report, std::string* error);

// The same from each frame's difference to the frame before it (FrameDifference; entry 0 and
// negative entries: not comparable), for frames read a batch at a time and let go.
[[nodiscard]] bool CheckFrameConsistency(const std::vector<double>& difference_to_previous,
                                         const std::vector<double>& frame_timestamp_s,
                                         const std::vector<int>& prior_segment,
                                         const FeatureTracks& tracks, const Trajectory& body,
                                         double time_offset_s, double pixel_angle_rad,
                                         const FrameConsistencyOptions& options,
                                         FrameConsistencyReport* report, std::string* error);

// Mis-stamped frames found by what they show: a burst of frames carrying the images of another
// time matches itself, and its frames next to the frames around it often match nothing, so that
// nothing says the burst should have matched them (CheckFrameConsistency's cut-off runs). But
// its views are in the recording at their own time. Each group of at most max_island_frames
// frames that the verified pairs join to one another and to no other frame (a connected
// component of the pairs other than the largest) is tested: each of its frames against the two
// frames outside it, of its prior segment and within borrowed_view_max_span_s, with pairs of
// their own, whose grey thumbnails correlate best with it among those the gyro turned by at
// least borrowed_view_min_turn_deg away from it, aligned photometrically from the identity
// (tracks.alignment_frames). Where at least half of the group's frames (and two) align with such
// a frame, the views are equal while the gyro says they differ: the group is returned, in frame
// order, "inconsistent with the gyro". Frames in `excluded` (already dropped) are not used. No
// grey copies kept: nothing found. False with *error for invalid options or mismatched sizes.
[[nodiscard]] bool FindBorrowedViews(const FeatureTracks& tracks, const camera::CameraModel& model,
                                     const PhotometricOptions& photometric,
                                     const std::vector<double>& frame_timestamp_s,
                                     const std::vector<int>& prior_segment, const Trajectory& body,
                                     double time_offset_s, const FrameConsistencyOptions& options,
                                     const std::vector<InconsistentFrame>& excluded,
                                     std::vector<InconsistentFrame>* found, std::string* error);

// The mean absolute difference of two frames over a grid of every 4th pixel of every 4th row,
// all channels (grey levels); -1 for frames of different sizes or types.
double FrameDifference(const cv::Mat& a, const cv::Mat& b);

// The tracks without the given frames: their observations, and the pairs they are in, removed
// (tracks left with fewer than two observations are then skipped by the track selection). The
// per-frame counts (features_per_frame) stay.
void RemoveFrames(const std::vector<InconsistentFrame>& frames, FeatureTracks* tracks);

}  // namespace orientrack::vision

#endif  // ORIENTRACK_VISION_FRAME_CONSISTENCY_H_
