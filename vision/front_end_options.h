// Options of the vision front end (vision::BuildFeatureTracks).
#ifndef ORIENTRACK_VISION_FRONT_END_OPTIONS_H_
#define ORIENTRACK_VISION_FRONT_END_OPTIONS_H_

#include <cstdint>
#include <string>

namespace orientrack::vision {

// Options of vision::AlignPhotometrically (vision/photometric_alignment.h).
struct PhotometricOptions {
  // The finest level's width at most [px], in [16, 4096]: the frame area-reduced by the smallest
  // power of two that fits. Default 160.
  int max_cols = 160;
  // Pyramid levels (each half the one before), in [1, 8]. Default 3.
  int levels = 3;
  // Gauss-Newton steps per level, in [1, 100]. Default 15.
  int max_iterations = 15;
  // Pixels used: gradient magnitude at least this [grey levels per pixel of the level], >= 0.
  // Default 0.75: by leave-one-recording-out over the nine course recordings, each rendered
  // from the indoor and the outdoor photograph (vision_bench --photometric_min_gradient), 0.75
  // in every fold among 0.5, 0.75 and 1.5 (camera error indoor 0.086 at all three, outdoor
  // 0.106 / 0.106 / 0.112 deg: a sunrise sky's gradients are under 1.5).
  double min_gradient = 0.75;
  // Pixels used per level at most (a regular subsample of the textured ones), >= 16.
  // Default 2500.
  int max_pixels = 2500;
  // Fewer textured pixels of frame a landing in frame b at the finest level: not aligned,
  // >= 6. Default 150.
  int min_pixels = 150;
  // Zero-mean normalised cross-correlation of the used pixels after alignment, in [0, 1].
  // Default 0.9.
  double min_ncc = 0.9;
  // Largest move from the prior rotation [deg], > 0: the IMU's relative rotation over a frame
  // interval is good to a fraction of a degree at the right time offset, a larger move is a
  // false minimum or a frame of another time. Before the offset is known (its prior 35 ms off)
  // fast turns moved 2-5 deg at a correlation of 0.999 (a world without corners, recording 3):
  // by leave-one-recording-out over the nine recordings on both photographs (vision_bench
  // --photometric_max_correction_deg, 2 / 3 / 5 / 8 / 12) the camera error mean goes 0.097 /
  // 0.089 / 0.073 / 0.070 / 0.069 deg (12 in every fold), but at 12 the mis-stamped frames of
  // camera_fault_bench verify pairs with their neighbours and escape the consistency check
  // (caught of 15 on recordings 2-7: 14, 11, 13, 15, 14, 13 -> 10, 7, 12, 14, 13, 12). Kept at 2:
  // the fast turns' pairs are aligned again once the offset is known
  // (photometric_pairs_at_offset). Default 2.
  double max_correction_deg = 2.0;
  // Largest sigma of the rotation about any axis [deg], > 0 (texture in one direction only, a
  // horizon, leaves the rotation along it free). Default 0.3.
  double max_sigma_deg = 0.3;
  [[nodiscard]] bool IsValid(std::string* error) const;
};

struct FrontEndOptions {
  // Corners kept per frame (strongest first), in [1, 10000]. Default 300.
  int max_features_per_frame = 300;
  // Smallest distance between two corners of a frame [px], in [1, 100]. Default 7.
  double min_feature_distance_px = 7.0;
  // Shi-Tomasi corner strength relative to the frame's strongest corner, in (0, 1). Default 0.005.
  double corner_quality = 0.005;
  // Absolute floor on the Shi-Tomasi response (smaller eigenvalue of the 3 x 3 structure tensor
  // of gray levels scaled to [0, 1], as cv::cornerMinEigenVal computes it), >= 0: flat or
  // noise-only frames give no corners. Default 2e-4.
  double min_corner_response = 2e-4;
  // ORB descriptor patch size [px], in [7, 63]; corners closer than half of it to the border
  // are not described. Default 23.
  int descriptor_patch_px = 23;
  // Guided-matching window around the position the orientation priors predict [px], > 0:
  // covers the priors' relative error (1-3 deg is 5-16 px of the course camera). Default 24.
  double search_radius_px = 24.0;
  // Largest Hamming distance of an accepted descriptor match [bits of 256], in [1, 256].
  // Default 80.
  int max_descriptor_distance = 80;
  // Lowe's ratio: best / second-best descriptor distance within the window must be below it,
  // in (0, 1]. Default 0.85.
  double ratio_test = 0.85;
  // ... and second-best minus best at least this [bits], in [0, 256]: near-identical
  // descriptors (repetitive texture) pass a ratio test on a few bits of noise. Default 12.
  int min_distance_margin = 12;
  // RANSAC inlier threshold [px], > 0; converted to an angle with the camera's pixel angle.
  // Default 1.5.
  double ransac_threshold_px = 1.5;
  // Scale of the Cauchy weights of the final refit on the inliers [px], >= 0; 0 = plain least
  // squares. Default 0.5.
  double robust_scale_px = 0.5;
  // After the first RANSAC, features are matched again around the positions its rotation
  // predicts, within this radius [px], > 0 (a tight window finds matches the ratio test lost in
  // the wide one). Default 4.
  double refine_radius_px = 4.0;
  // A frame pair counts only with this many verified matches, >= 2. Default 15.
  int min_inliers = 15;
  // Verified matches / candidate matches a pair needs, in [0, 1]: a pair whose window matches are
  // mostly outliers is not trusted even with min_inliers of them. Default 0.25.
  double min_inlier_ratio = 0.25;
  // Verified matches / features that the verified rotation puts inside the other frame (the
  // fewer of the two directions) a pair needs, in [0, 1]: the right rotation matches a good share
  // of the repeated corners, a wrong one found by chance few (bench: right pairs >= 0.43 at the
  // 1st percentile, wrong ones 0.11-0.20). Default 0.3.
  double min_match_fraction = 0.3;
  // A verified rotation must lie within this angle of the priors' relative rotation [deg],
  // > 0: a consistent set further away is a chance alignment (repetitive texture shifted by a
  // period). Default 4 (priors' relative error up to ~3 deg).
  double max_prior_deviation_deg = 4.0;
  // Predicted view overlap (fraction of one frame's image that the other sees, from the priors)
  // needed to try a pair, in (0, 1]. Default 0.3.
  double min_overlap = 0.3;
  // Frame pairs tried per frame as the earlier frame, >= 1: the next near_pairs frames, then a
  // spread of time gaps among the overlapping ones (loop candidates). Default 8.
  int max_pairs_per_frame = 8;
  // The next frames always tried (if they overlap), in [1, max_pairs_per_frame]. Default 2.
  int near_pairs = 2;
  // A verified pair (i, j) is a loop pair when the camera's optical axis turned more than
  // this angle [deg] away from frame i's at some frame between i and j, in (0, 180). Default 60
  // (the course camera's horizontal field of view: no overlap in between).
  double loop_away_angle_deg = 60.0;
  // RANSAC hypotheses per pair at most, >= 1. Default 300.
  int ransac_max_iterations = 300;
  uint64_t ransac_seed = 1;  // RANSAC sampling seed (same seed, same tracks). Default 1.
  // Worker threads, in [0, 64]; 0 = all hardware threads. Default 0.
  int num_threads = 0;
  // Consecutive frames of which one has no verified pair (of one prior segment) are aligned
  // from their pixels (vision::AlignPhotometrically); a verified alignment joins the pairs
  // (VerifiedPair::photometric) with a few bearings of its rotation as tracks. Default true.
  bool photometric_pairs = true;
  // With photometric_pairs, in the vision solve (vision::SolveVisualInertial): once the verified
  // pairs' turns give the time offset, the consecutive frames no pair joins are aligned again
  // from the priors at that offset (vision::AddPhotometricPairsAtPriors). Default true.
  bool photometric_pairs_at_offset = true;
  // With photometric_pairs_at_offset, after the consistency check: each frame without a verified
  // pair to a frame more than near_pairs later or earlier (a view without corners chains its
  // frames one and two apart only, and the chain drifts) is aligned with up to this many later
  // frames whose predicted views overlap (the best-overlapping per time-gap class, the largest
  // gaps first), each from the rotation composed along the verified pairs between them
  // (vision::PhotometricLoopPairs). 0 = none, in [0, 16]. Default 2.
  int photometric_loop_pairs_per_frame = 2;
  // With photometric_pairs_at_offset, after the consistency check: consecutive frames of
  // different prior segments (a gyro dropout: the IMU gives no relative rotation) that no
  // verified pair joins are aligned from the camera's turn continued at its rate
  // (vision::BridgeSegmentBreaks), from that start and, where it is not verified, from the 26
  // starts around it on a cube of rotation vectors this far apart [deg]. 0 = not bridged, in
  // [0, 45]. Default 3: by leave-one-recording-out over the nine course recordings in a world
  // without corners (vision_bench --segment_bridge_start_step_deg=0,2,3,4: camera error 1.551 /
  // 1.264 / 1.261 / 1.455 deg in-sample), 3 in eight folds, 2 in recording 9's (1.324 LOO).
  double segment_bridge_start_step_deg = 3.0;
  PhotometricOptions photometric;
  // On failure sets *error, e.g. "FrontEndOptions::min_inliers = 1: must be >= 2".
  [[nodiscard]] bool IsValid(std::string* error) const;
};

}  // namespace orientrack::vision

#endif  // ORIENTRACK_VISION_FRONT_END_OPTIONS_H_
