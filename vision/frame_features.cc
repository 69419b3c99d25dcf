#include "vision/frame_features.h"

#include <algorithm>
#include <cmath>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

namespace orientrack::vision::detail {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Angle [deg, OpenCV keypoint convention: x = col right, y = row down] of the world-up direction
// in the image at a pixel, i.e. where a ray through the pixel moves when tilted towards world up.
float UpAngleDeg(const stitch::CameraModel& model, const Eigen::Vector3d& bearing,
                 const Eigen::Vector3d& up_camera, double row, double col, float fallback_deg) {
  Eigen::Vector3d tangent = up_camera - up_camera.dot(bearing) * bearing;
  const double norm = tangent.norm();
  if (norm < 1e-3) return fallback_deg;  // looking straight up or down
  tangent /= norm;
  const double step_rad = model.PixelAngleRad();
  double row_up = 0.0, col_up = 0.0;
  // RayToPixel is false outside the image, but its coordinates are still meaningful.
  (void)model.RayToPixel(bearing + step_rad * tangent, &row_up, &col_up);
  const double angle_deg = std::atan2(row_up - row, col_up - col) * 180.0 / kPi;
  return static_cast<float>(angle_deg < 0.0 ? angle_deg + 360.0 : angle_deg);
}

}  // namespace

void DetectFrameFeatures(const cv::Mat& frame, const stitch::CameraModel& model,
                         const Eigen::Quaterniond& q_world_camera_prior,
                         const FrontEndOptions& options, FrameFeatures* features) {
  features->pixel_rc.clear();
  features->bearing_camera.clear();
  features->descriptors.release();
  cv::Mat gray;
  if (frame.channels() == 3) {
    cv::cvtColor(frame, gray, cv::COLOR_RGB2GRAY);
  } else {
    gray = frame;
  }
  // Corners whose descriptor patch fits the image (ORB drops the others anyway).
  const int margin = options.descriptor_patch_px / 2 + 2;
  if (gray.rows <= 2 * margin || gray.cols <= 2 * margin) return;
  cv::Mat mask(gray.size(), CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(margin, margin, gray.cols - 2 * margin, gray.rows - 2 * margin)).setTo(255);
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(gray, corners, options.max_features_per_frame, options.corner_quality,
                          options.min_feature_distance_px, mask, /*blockSize=*/3,
                          /*useHarrisDetector=*/false);
  if (corners.empty()) return;
  // goodFeaturesToTrack's threshold is relative; flat or noise-only frames need an absolute one.
  cv::Mat response;
  cv::cornerMinEigenVal(gray, response, /*blockSize=*/3, /*ksize=*/3);
  corners.erase(std::remove_if(corners.begin(), corners.end(),
                               [&](const cv::Point2f& p) {
                                 return response.at<float>(cvRound(p.y), cvRound(p.x)) <
                                        options.min_corner_response;
                               }),
                corners.end());
  if (corners.empty()) return;
  cv::cornerSubPix(gray, corners, cv::Size(3, 3), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 20, 0.01));

  const Eigen::Vector3d up_camera =
      q_world_camera_prior.normalized().conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d centre_ray = model.PixelToRay(0.5 * (gray.rows - 1), 0.5 * (gray.cols - 1));
  const float centre_angle_deg = UpAngleDeg(model, centre_ray, up_camera, 0.5 * (gray.rows - 1),
                                            0.5 * (gray.cols - 1), 270.0f);
  std::vector<cv::KeyPoint> keypoints;
  std::vector<Eigen::Vector3d> bearings;
  std::vector<Eigen::Vector2d> pixels;
  keypoints.reserve(corners.size());
  bearings.reserve(corners.size());
  for (size_t k = 0; k < corners.size(); ++k) {
    const double row = corners[k].y, col = corners[k].x;
    if (!(row >= margin - 1 && row <= gray.rows - margin && col >= margin - 1 &&
          col <= gray.cols - margin)) {
      continue;  // cornerSubPix moved it out of the described area
    }
    const Eigen::Vector3d bearing = model.PixelToRay(row, col);
    cv::KeyPoint keypoint(corners[k], static_cast<float>(options.descriptor_patch_px),
                          UpAngleDeg(model, bearing, up_camera, row, col, centre_angle_deg));
    keypoint.octave = 0;
    keypoint.class_id = static_cast<int>(bearings.size());
    keypoints.push_back(keypoint);
    bearings.push_back(bearing);
    pixels.emplace_back(row, col);
  }
  if (keypoints.empty()) return;
  cv::Ptr<cv::ORB> orb = cv::ORB::create(
      static_cast<int>(keypoints.size()), 1.2f, /*nlevels=*/1,
      /*edgeThreshold=*/options.descriptor_patch_px / 2 + 1, /*firstLevel=*/0, /*WTA_K=*/2,
      cv::ORB::HARRIS_SCORE, /*patchSize=*/options.descriptor_patch_px);
  cv::Mat descriptors;
  orb->compute(gray, keypoints, descriptors);
  features->pixel_rc.reserve(keypoints.size());
  features->bearing_camera.reserve(keypoints.size());
  for (size_t k = 0; k < keypoints.size(); ++k) {
    const int source = keypoints[k].class_id;
    features->pixel_rc.push_back(pixels[source]);
    features->bearing_camera.push_back(bearings[source]);
  }
  features->descriptors = descriptors;
}

}  // namespace orientrack::vision::detail
