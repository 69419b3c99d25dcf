// detail::GuidedMatcher: descriptor matching between two frames restricted to a window around
// where a predicted rotation sends each feature (the priors, or a RANSAC estimate).
#ifndef ORIENTRACK_VISION_GUIDED_MATCHING_H_
#define ORIENTRACK_VISION_GUIDED_MATCHING_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <utility>
#include <vector>

#include "camera/camera_model.h"
#include "vision/frame_features.h"

namespace orientrack::vision::detail {

// Buckets a frame's features by pixel for window queries.
class FeatureGrid {
 public:
  FeatureGrid(const FrameFeatures& features, int rows, int cols, double cell_px);
  // Features whose pixel lies within radius_px of (row, col), appended to *found.
  void Query(double row, double col, double radius_px, std::vector<int>* found) const;

 private:
  double cell_px_;
  int grid_rows_, grid_cols_;
  // Compressed rows: the features of cell k are entries [cell_start_[k], cell_start_[k + 1]).
  std::vector<int> cell_start_;
  std::vector<int> index_;        // feature index per entry
  std::vector<float> row_, col_;  // its pixel, per entry
};

struct GuidedMatchOptions {
  double radius_px = 24.0;       // window radius around the predicted pixel [px]
  int max_distance = 80;         // largest accepted Hamming distance [bits]
  double ratio = 0.85;           // best / second best within the window must be below it
  int min_distance_margin = 12;  // and second - best at least this [bits]
};

// For each feature of b: R_a_b * bearing_b projected into a, the descriptor-nearest feature of a
// within the window, kept when it passes the distance and ratio tests; each feature of a keeps
// only its closest b. Output pairs (index in a, index in b), ordered by index in b.
void MatchGuided(const FrameFeatures& a, const FeatureGrid& grid_a, const FrameFeatures& b,
                 const Eigen::Matrix3d& R_a_b, const camera::CameraModel& model,
                 const GuidedMatchOptions& options, std::vector<std::pair<int, int>>* matches);

// The same tests without a prediction: each feature of b against every feature of a (for frame
// pairs whose relative orientation the priors do not know, e.g. across a gyro dropout).
void MatchUnguided(const FrameFeatures& a, const FrameFeatures& b,
                   const GuidedMatchOptions& options, std::vector<std::pair<int, int>>* matches);

// Hamming distance of two 32-byte ORB descriptors.
int HammingDistance32(const unsigned char* x, const unsigned char* y);

}  // namespace orientrack::vision::detail

#endif  // ORIENTRACK_VISION_GUIDED_MATCHING_H_
