#include "vision/guided_matching.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace orientrack::vision::detail {

int HammingDistance32(const unsigned char* x, const unsigned char* y) {
  int distance = 0;
  for (int k = 0; k < 4; ++k) {
    uint64_t u = 0, v = 0;
    std::memcpy(&u, x + 8 * k, 8);
    std::memcpy(&v, y + 8 * k, 8);
    distance += __builtin_popcountll(u ^ v);
  }
  return distance;
}

FeatureGrid::FeatureGrid(const FrameFeatures& features, int rows, int cols, double cell_px)
    : features_(&features),
      cell_px_(cell_px),
      grid_rows_(std::max(1, static_cast<int>(std::ceil(rows / cell_px)))),
      grid_cols_(std::max(1, static_cast<int>(std::ceil(cols / cell_px)))),
      cells_(static_cast<size_t>(grid_rows_) * grid_cols_) {
  for (size_t k = 0; k < features.size(); ++k) {
    const int r = std::clamp(static_cast<int>(features.pixel_rc[k].x() / cell_px_), 0, grid_rows_ - 1);
    const int c = std::clamp(static_cast<int>(features.pixel_rc[k].y() / cell_px_), 0, grid_cols_ - 1);
    cells_[static_cast<size_t>(r) * grid_cols_ + c].push_back(static_cast<int>(k));
  }
}

void FeatureGrid::Query(double row, double col, double radius_px, std::vector<int>* found) const {
  const int r0 = std::max(0, static_cast<int>(std::floor((row - radius_px) / cell_px_)));
  const int r1 = std::min(grid_rows_ - 1, static_cast<int>(std::floor((row + radius_px) / cell_px_)));
  const int c0 = std::max(0, static_cast<int>(std::floor((col - radius_px) / cell_px_)));
  const int c1 = std::min(grid_cols_ - 1, static_cast<int>(std::floor((col + radius_px) / cell_px_)));
  const double radius_squared = radius_px * radius_px;
  for (int r = r0; r <= r1; ++r) {
    for (int c = c0; c <= c1; ++c) {
      for (const int k : cells_[static_cast<size_t>(r) * grid_cols_ + c]) {
        const double dr = features_->pixel_rc[k].x() - row, dc = features_->pixel_rc[k].y() - col;
        if (dr * dr + dc * dc <= radius_squared) found->push_back(k);
      }
    }
  }
}

void MatchGuided(const FrameFeatures& a, const FeatureGrid& grid_a, const FrameFeatures& b,
                 const Eigen::Matrix3d& R_a_b, const stitch::CameraModel& model,
                 const GuidedMatchOptions& options, std::vector<std::pair<int, int>>* matches) {
  matches->clear();
  if (a.size() == 0 || b.size() == 0) return;
  // best_b_for_a[i]: (distance, index in b) of the closest b that chose feature i of a.
  std::vector<std::pair<int, int>> best_b_for_a(a.size(), {INT_MAX, -1});
  std::vector<int> window;
  for (size_t j = 0; j < b.size(); ++j) {
    double row = 0.0, col = 0.0;
    const Eigen::Vector3d ray_a = R_a_b * b.bearing_camera[j];
    if (ray_a.x() <= 0.0) continue;  // behind camera a
    (void)model.RayToPixel(ray_a, &row, &col);
    if (row < -options.radius_px || row > model.rows() + options.radius_px ||
        col < -options.radius_px || col > model.cols() + options.radius_px) {
      continue;
    }
    window.clear();
    grid_a.Query(row, col, options.radius_px, &window);
    int best = INT_MAX, second = INT_MAX, best_index = -1;
    const unsigned char* descriptor_b = b.descriptors.ptr<unsigned char>(static_cast<int>(j));
    for (const int i : window) {
      const int distance = HammingDistance32(a.descriptors.ptr<unsigned char>(i), descriptor_b);
      if (distance < best) {
        second = best;
        best = distance;
        best_index = i;
      } else if (distance < second) {
        second = distance;
      }
    }
    if (best_index < 0 || best > options.max_distance) continue;
    if (second != INT_MAX &&
        (!(best < options.ratio * second) || second - best < options.min_distance_margin)) {
      continue;
    }
    if (best < best_b_for_a[best_index].first) {
      best_b_for_a[best_index] = {best, static_cast<int>(j)};
    }
  }
  for (size_t i = 0; i < a.size(); ++i) {
    if (best_b_for_a[i].second >= 0) matches->emplace_back(static_cast<int>(i), best_b_for_a[i].second);
  }
  std::sort(matches->begin(), matches->end(),
            [](const std::pair<int, int>& x, const std::pair<int, int>& y) { return x.second < y.second; });
}

}  // namespace orientrack::vision::detail
