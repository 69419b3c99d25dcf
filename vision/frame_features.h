// detail::DetectFrameFeatures: the corners of one frame with sub-pixel positions, their unit
// bearings through the camera model, and ORB descriptors steered to the predicted world-up
// direction (so that frames rolled against each other describe a corner alike).
#ifndef ORIENTRACK_VISION_FRAME_FEATURES_H_
#define ORIENTRACK_VISION_FRAME_FEATURES_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <vector>

#include "camera/camera_model.h"
#include "vision/front_end_options.h"

namespace orientrack::vision::detail {

struct FrameFeatures {
  std::vector<Eigen::Vector2d> pixel_rc;        // (row, col) [px], continuous
  std::vector<Eigen::Vector3d> bearing_camera;  // unit rays, camera frame
  cv::Mat descriptors;                          // CV_8U, one 32-byte ORB row per feature
  size_t size() const { return pixel_rc.size(); }
};

// frame: CV_8UC3 RGB or CV_8UC1 of the model's size (checked by the caller). Shi-Tomasi corners
// (selected as cv::goodFeaturesToTrack does) above options.min_corner_response, refined by
// cv::cornerSubPix, described by ORB at the angle of world up (from q_world_camera_prior) in the
// image.
void DetectFrameFeatures(const cv::Mat& frame, const camera::CameraModel& model,
                         const Eigen::Quaterniond& q_world_camera_prior,
                         const FrontEndOptions& options, FrameFeatures* features);

}  // namespace orientrack::vision::detail

#endif  // ORIENTRACK_VISION_FRAME_FEATURES_H_
