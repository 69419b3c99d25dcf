// detail::SelectFramePairs: which frame pairs the front end tries, from the orientation priors.
#ifndef ORIENTRACK_VISION_PAIR_SELECTION_H_
#define ORIENTRACK_VISION_PAIR_SELECTION_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <utility>
#include <vector>

#include "camera/camera_model.h"
#include "vision/front_end_options.h"

namespace orientrack::vision::detail {

// Fraction of frame b's image (a 5 x 5 grid of pixels) that lands inside frame a when rotated by
// R_a_b (bearing_a = R_a_b * bearing_b).
double PredictedOverlap(const Eigen::Matrix3d& R_a_b, const camera::CameraModel& model);

// Pairs (i, j), i < j, sorted: for each i the next options.near_pairs frames, then among the later
// frames with PredictedOverlap >= options.min_overlap the best-overlapping one per time-gap class
// [2^k, 2^(k+1)) frames, largest gaps first, up to options.max_pairs_per_frame in all.
// R_world_camera[k]: prior orientation of frame k.
std::vector<std::pair<int, int>> SelectFramePairs(
    const std::vector<Eigen::Matrix3d>& R_world_camera, const camera::CameraModel& model,
    const FrontEndOptions& options);

// For frame i, among the later frames j >= first with PredictedOverlap >= min_overlap, the
// best-overlapping one per time-gap class floor(log2(j - i)), the largest gaps first, at most
// max_count of them.
std::vector<int> BestPerGapClass(const std::vector<Eigen::Matrix3d>& R_world_camera,
                                const camera::CameraModel& model, double min_overlap, int i,
                                int first, int max_count);

// True when between frames i < j some frame's optical axis is more than away_angle_rad from
// frame i's (the camera looked away and came back).
bool IsLoopPair(const std::vector<Eigen::Matrix3d>& R_world_camera, int i, int j,
                double away_angle_rad);

}  // namespace orientrack::vision::detail

#endif  // ORIENTRACK_VISION_PAIR_SELECTION_H_
