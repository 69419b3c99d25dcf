#include "vision/frame_features.h"

#include <algorithm>
#include <cmath>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/units.h"

namespace orientrack::vision::detail {
namespace {

// Angle [deg, OpenCV keypoint convention: x = col right, y = row down] of the world-up direction
// in the image at a pixel, i.e. where a ray through the pixel moves when tilted towards world up.
float UpAngleDeg(const camera::CameraModel& model, const Eigen::Vector3d& bearing,
                 const Eigen::Vector3d& up_camera, double row, double col, float fallback_deg) {
  Eigen::Vector3d tangent = up_camera - up_camera.dot(bearing) * bearing;
  const double norm = tangent.norm();
  if (norm < 1e-3) return fallback_deg;  // looking straight up or down
  tangent /= norm;
  const double step_rad = model.PixelAngleRad();
  double row_up = 0.0, col_up = 0.0;
  // Also just outside the image (ProjectRay, not RayToPixel).
  if (!model.ProjectRay(bearing + step_rad * tangent, &row_up, &col_up)) return fallback_deg;
  const double angle_deg = std::atan2(row_up - row, col_up - col) * kRadToDeg;
  return static_cast<float>(angle_deg < 0.0 ? angle_deg + 360.0 : angle_deg);
}

// Shi-Tomasi corners as cv::goodFeaturesToTrack selects them (local maxima of the smaller
// structure-tensor eigenvalue above corner_quality times the frame's largest, strongest first,
// at least min_feature_distance_px apart), plus the absolute floor min_corner_response, from one
// cv::cornerMinEigenVal pass; only corners at least `margin` pixels inside the image.
void SelectCorners(const cv::Mat& gray, int margin, const FrontEndOptions& options,
                   std::vector<cv::Point2f>* corners) {
  cv::Mat response;
  cv::cornerMinEigenVal(gray, response, /*blockSize=*/3, /*ksize=*/3);
  double max_response = 0.0;
  cv::minMaxLoc(response, nullptr, &max_response);
  const float threshold = static_cast<float>(
      std::max(options.corner_quality * max_response, options.min_corner_response));
  if (!(max_response > 0.0) || max_response < threshold) return;
  cv::Mat dilated;
  cv::dilate(response, dilated, cv::Mat());
  struct Candidate {
    float response;
    int row, col;
  };
  std::vector<Candidate> candidates;
  for (int r = margin; r < gray.rows - margin; ++r) {
    const float* value = response.ptr<float>(r);
    const float* local_max = dilated.ptr<float>(r);
    for (int c = margin; c < gray.cols - margin; ++c) {
      if (value[c] >= threshold && value[c] > 0.0f && value[c] == local_max[c]) {
        candidates.push_back({value[c], r, c});
      }
    }
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& x, const Candidate& y) { return x.response > y.response; });
  // Minimum distance through a grid of cells min_distance wide: neighbours are in the 3 x 3 cells.
  const double min_distance = options.min_feature_distance_px;
  const int cell_px = std::max(1, static_cast<int>(std::ceil(min_distance)));
  const int grid_cols = gray.cols / cell_px + 1, grid_rows = gray.rows / cell_px + 1;
  std::vector<std::vector<cv::Point2f>> grid(static_cast<size_t>(grid_rows) * grid_cols);
  for (const Candidate& candidate : candidates) {
    if (static_cast<int>(corners->size()) >= options.max_features_per_frame) break;
    const int gr = candidate.row / cell_px, gc = candidate.col / cell_px;
    bool too_close = false;
    for (int r = std::max(0, gr - 1); r <= std::min(grid_rows - 1, gr + 1) && !too_close; ++r) {
      for (int c = std::max(0, gc - 1); c <= std::min(grid_cols - 1, gc + 1) && !too_close; ++c) {
        for (const cv::Point2f& kept : grid[static_cast<size_t>(r) * grid_cols + c]) {
          const double dx = kept.x - candidate.col, dy = kept.y - candidate.row;
          if (dx * dx + dy * dy < min_distance * min_distance) {
            too_close = true;
            break;
          }
        }
      }
    }
    if (too_close) continue;
    const cv::Point2f point(static_cast<float>(candidate.col), static_cast<float>(candidate.row));
    grid[static_cast<size_t>(gr) * grid_cols + gc].push_back(point);
    corners->push_back(point);
  }
}

}  // namespace

void DetectFrameFeatures(const cv::Mat& frame, const camera::CameraModel& model,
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
  std::vector<cv::Point2f> corners;
  SelectCorners(gray, margin, options, &corners);
  if (corners.empty()) return;
  cv::cornerSubPix(gray, corners, cv::Size(3, 3), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 10, 0.01));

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
  cv::Ptr<cv::ORB> orb = cv::ORB::create(static_cast<int>(keypoints.size()), 1.2f, /*nlevels=*/1,
                                         /*edgeThreshold=*/options.descriptor_patch_px / 2 + 1,
                                         /*firstLevel=*/0, /*WTA_K=*/2, cv::ORB::HARRIS_SCORE,
                                         /*patchSize=*/options.descriptor_patch_px);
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
