#include "vision/pair_selection.h"

#include <algorithm>
#include <cmath>

namespace orientrack::vision::detail {
namespace {

constexpr int kOverlapGrid = 5;

std::vector<Eigen::Vector3d> GridRays(const camera::CameraModel& model) {
  std::vector<Eigen::Vector3d> rays;
  for (int r = 0; r < kOverlapGrid; ++r) {
    for (int c = 0; c < kOverlapGrid; ++c) {
      rays.push_back(model.PixelToRay((r + 0.5) * model.rows() / kOverlapGrid - 0.5,
                                      (c + 0.5) * model.cols() / kOverlapGrid - 0.5));
    }
  }
  return rays;
}

// Whether a unit camera ray lands in the image, without trigonometry: inside the azimuth wedge
// |atan2(y, x)| <= hfov / 2 and, equiangular, |asin(z)| <= vfov / 2 or, pinhole,
// |z| / x <= tan(vfov / 2). Other cameras (decentred, distorted): the model's own projection.
struct ImageCone {
  explicit ImageCone(const camera::CameraModel& model)
      : general(model.IsCentredUndistorted() ? nullptr : &model),
        pinhole(model.projection() == camera::CameraProjection::kPinhole),
        tan_half_h(std::tan(0.5 * model.hfov_rad())),
        half_v(pinhole ? std::tan(0.5 * model.vfov_rad()) : std::sin(0.5 * model.vfov_rad())) {}
  bool Contains(const Eigen::Vector3d& ray) const {
    if (general != nullptr) {
      double row = 0.0, col = 0.0;
      return general->RayToPixel(ray, &row, &col);
    }
    if (!(ray.x() > 0.0) || std::abs(ray.y()) > tan_half_h * ray.x()) return false;
    return pinhole ? std::abs(ray.z()) <= half_v * ray.x() : std::abs(ray.z()) <= half_v;
  }
  const camera::CameraModel* general;
  bool pinhole;
  double tan_half_h, half_v;
};

double Overlap(const Eigen::Matrix3d& R_a_b, const camera::CameraModel& model,
               const std::vector<Eigen::Vector3d>& rays) {
  const ImageCone cone(model);
  int inside = 0;
  for (const Eigen::Vector3d& ray : rays) {
    if (cone.Contains(R_a_b * ray)) ++inside;
  }
  return static_cast<double>(inside) / rays.size();
}

}  // namespace

double PredictedOverlap(const Eigen::Matrix3d& R_a_b, const camera::CameraModel& model) {
  return Overlap(R_a_b, model, GridRays(model));
}

std::vector<int> BestPerGapClass(const std::vector<Eigen::Matrix3d>& R_world_camera,
                                const camera::CameraModel& model, double min_overlap, int i,
                                int first, int max_count) {
  const int num_frames = static_cast<int>(R_world_camera.size());
  const std::vector<Eigen::Vector3d> rays = GridRays(model);
  // Optical axes further apart than the image diagonal's angle cannot overlap.
  const double max_axis_angle_rad = std::hypot(model.hfov_rad(), model.vfov_rad());
  const double min_axis_cos = std::cos(std::min(max_axis_angle_rad, 3.0));
  const Eigen::Matrix3d R_ci_world = R_world_camera[i].transpose();
  const Eigen::Vector3d axis_i = R_world_camera[i].col(0);
  // Best overlap per gap class, floor(log2(j - i)).
  std::vector<std::pair<double, int>> best_per_class;
  for (int j = std::max(first, i + 1); j < num_frames; ++j) {
    if (axis_i.dot(R_world_camera[j].col(0)) < min_axis_cos) continue;
    const double overlap = Overlap(R_ci_world * R_world_camera[j], model, rays);
    if (overlap < min_overlap) continue;
    const int gap_class = static_cast<int>(std::floor(std::log2(static_cast<double>(j - i))));
    if (gap_class >= static_cast<int>(best_per_class.size())) {
      best_per_class.resize(gap_class + 1, {-1.0, -1});
    }
    if (overlap > best_per_class[gap_class].first) best_per_class[gap_class] = {overlap, j};
  }
  std::vector<int> later;
  for (int c = static_cast<int>(best_per_class.size()) - 1;
       c >= 0 && static_cast<int>(later.size()) < max_count; --c) {
    if (best_per_class[c].second >= 0) later.push_back(best_per_class[c].second);
  }
  return later;
}

std::vector<std::pair<int, int>> SelectFramePairs(
    const std::vector<Eigen::Matrix3d>& R_world_camera, const camera::CameraModel& model,
    const FrontEndOptions& options) {
  const int num_frames = static_cast<int>(R_world_camera.size());
  const std::vector<Eigen::Vector3d> rays = GridRays(model);
  std::vector<std::pair<int, int>> pairs;
  for (int i = 0; i < num_frames; ++i) {
    const Eigen::Matrix3d R_ci_world = R_world_camera[i].transpose();
    int taken = 0;
    for (int j = i + 1; j < num_frames && j <= i + options.near_pairs; ++j) {
      if (Overlap(R_ci_world * R_world_camera[j], model, rays) >= options.min_overlap) {
        pairs.emplace_back(i, j);
        ++taken;
      }
    }
    for (const int j : BestPerGapClass(R_world_camera, model, options.min_overlap, i,
                                       i + options.near_pairs + 1,
                                       options.max_pairs_per_frame - taken)) {
      pairs.emplace_back(i, j);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

bool IsLoopPair(const std::vector<Eigen::Matrix3d>& R_world_camera, int i, int j,
                double away_angle_rad) {
  const double away_cos = std::cos(away_angle_rad);
  const Eigen::Vector3d axis_i = R_world_camera[i].col(0);
  for (int k = i + 1; k < j; ++k) {
    if (axis_i.dot(R_world_camera[k].col(0)) < away_cos) return true;
  }
  return false;
}

}  // namespace orientrack::vision::detail
