// vision::AlignPhotometrically: the rotation between two frames from their pixels, for the frames
// where descriptor matching verifies no pair (plain walls, sky, floor, motion blur: corners too
// weak or too few, while the grey levels still vary).
//
// The camera only turns about its centre, so frame b's pixel for frame a's pixel p is
// pi(R_a_b^T * ray_a(p)) through the camera model exactly (any projection and distortion). The
// rotation minimises sum_p rho(g * I_b(pi(R_a_b^T ray_a(p))) + o - I_a(p)) over frame a's
// pixels whose grey-level gradient is at least min_gradient, with a gain g and offset o for the
// exposure (auto exposure changes both) and Huber's rho; Gauss-Newton from the IMU's rotation,
// coarse to fine over a pyramid of area-reduced grey images. Verified when enough textured
// pixels land in frame b, the zero-mean normalised cross-correlation of the used pixels after
// alignment is at least min_ncc, the rotation moved at most max_correction_deg from the prior,
// and every axis of it is determined (its sigma at most max_sigma_deg).
#ifndef ORIENTRACK_VISION_PHOTOMETRIC_ALIGNMENT_H_
#define ORIENTRACK_VISION_PHOTOMETRIC_ALIGNMENT_H_

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "camera/camera_model.h"
#include "core/recordings.h"
#include "vision/front_end_options.h"

namespace orientrack::vision {


// A frame's grey pyramid: level 0 is the frame area-reduced by `scale`, each next level by two
// more; with their gradients (per pixel of the level).
struct AlignmentPyramid {
  int scale = 1;
  std::vector<cv::Mat> image, gradient_row, gradient_col;  // CV_32F, one per level
  // The motion blur: the camera's orientation at instants evenly spread over the frame's
  // exposure (the i-th of K at (i + 0.5) / K - 0.5 of it from its middle), each relative to the
  // orientation at the middle (R_world_camera(t_i) = R_world_camera(t_mid) * path[i]); empty:
  // no blur, or unknown. Set by the caller (from the gyro: ExposurePath).
  QuaternionVector exposure_path;
  bool empty() const { return image.empty(); }
};

// The frame as the pyramid's level 0 keeps it: grey (CV_8UC1), area-reduced by the smallest power
// of two (*scale) that makes it at most options.max_cols wide. frame: CV_8UC3 RGB or CV_8UC1.
int AlignmentScale(int cols, const PhotometricOptions& options);
cv::Mat ReduceForAlignment(const cv::Mat& frame, const PhotometricOptions& options, int* scale);
// The pyramid of a reduced frame (ReduceForAlignment's), or of a frame.
AlignmentPyramid MakeAlignmentPyramid(const cv::Mat& reduced, int scale,
                                      const PhotometricOptions& options);
AlignmentPyramid MakeAlignmentPyramid(const cv::Mat& frame, const PhotometricOptions& options);

// Instants per exposure in an exposure path.
inline constexpr int kExposurePathInstants = 8;

// The exposure path (AlignmentPyramid::exposure_path) of a frame captured at capture_s with the
// camera at R_world_body(t) * q_body_camera, from the body trajectory `body` (interpolated,
// clamped to its span); empty for exposure_s = 0.
QuaternionVector ExposurePath(const Trajectory& body, double capture_s, double exposure_s,
                              const Eigen::Quaterniond& q_body_camera);

struct PhotometricPair {
  bool verified = false;
  Eigen::Matrix3d R_a_b = Eigen::Matrix3d::Identity();  // bearing_a = R_a_b * bearing_b
  double sigma_rad = 0.0;       // the rotation's sigma, RMS over its three axes
  double max_sigma_rad = 0.0;   // ... about its worst-determined axis
  double ncc = 0.0;             // after alignment, over the used pixels
  double correction_rad = 0.0;  // angle from the prior
  int pixels = 0;               // used at the finest level
  std::string reason;           // why not verified ("" when verified)
};

// R_a_b_prior: the orientation priors' relative rotation (bearing_a = R * bearing_b).
PhotometricPair AlignPhotometrically(const AlignmentPyramid& a, const AlignmentPyramid& b,
                                     const camera::CameraModel& model,
                                     const Eigen::Matrix3d& R_a_b_prior,
                                     const PhotometricOptions& options);

}  // namespace orientrack::vision

#endif  // ORIENTRACK_VISION_PHOTOMETRIC_ALIGNMENT_H_
