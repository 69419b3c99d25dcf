#include "vision/guided_matching.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <opencv2/core/hal/hal.hpp>

namespace orientrack::vision::detail {

int HammingDistance32(const unsigned char* x, const unsigned char* y) {
  return cv::hal::normHamming(x, y, 32);
}

FeatureGrid::FeatureGrid(const FrameFeatures& features, int rows, int cols, double cell_px)
    : cell_px_(cell_px),
      grid_rows_(std::max(1, static_cast<int>(std::ceil(rows / cell_px)))),
      grid_cols_(std::max(1, static_cast<int>(std::ceil(cols / cell_px)))) {
  const int num_cells = grid_rows_ * grid_cols_;
  std::vector<int> cell_of(features.size());
  cell_start_.assign(num_cells + 1, 0);
  for (size_t k = 0; k < features.size(); ++k) {
    const int r =
        std::clamp(static_cast<int>(features.pixel_rc[k].x() / cell_px_), 0, grid_rows_ - 1);
    const int c =
        std::clamp(static_cast<int>(features.pixel_rc[k].y() / cell_px_), 0, grid_cols_ - 1);
    cell_of[k] = r * grid_cols_ + c;
    ++cell_start_[cell_of[k] + 1];
  }
  for (int k = 0; k < num_cells; ++k) cell_start_[k + 1] += cell_start_[k];
  index_.resize(features.size());
  row_.resize(features.size());
  col_.resize(features.size());
  std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (size_t k = 0; k < features.size(); ++k) {
    const int entry = fill[cell_of[k]]++;
    index_[entry] = static_cast<int>(k);
    row_[entry] = static_cast<float>(features.pixel_rc[k].x());
    col_[entry] = static_cast<float>(features.pixel_rc[k].y());
  }
}

void FeatureGrid::Query(double row, double col, double radius_px, std::vector<int>* found) const {
  const int r0 = std::max(0, static_cast<int>(std::floor((row - radius_px) / cell_px_)));
  const int r1 =
      std::min(grid_rows_ - 1, static_cast<int>(std::floor((row + radius_px) / cell_px_)));
  const int c0 = std::max(0, static_cast<int>(std::floor((col - radius_px) / cell_px_)));
  const int c1 =
      std::min(grid_cols_ - 1, static_cast<int>(std::floor((col + radius_px) / cell_px_)));
  const float radius_squared = static_cast<float>(radius_px * radius_px);
  const float row_f = static_cast<float>(row), col_f = static_cast<float>(col);
  for (int r = r0; r <= r1; ++r) {
    // Cells c0..c1 of one grid row are contiguous entries.
    const int begin = cell_start_[r * grid_cols_ + c0], end = cell_start_[r * grid_cols_ + c1 + 1];
    for (int e = begin; e < end; ++e) {
      const float dr = row_[e] - row_f, dc = col_[e] - col_f;
      if (dr * dr + dc * dc <= radius_squared) found->push_back(index_[e]);
    }
  }
}

namespace {

// Matches each feature j of b to its descriptor-nearest candidate of a (candidates(j, &list)
// fills the indices of a to try; false skips j), with the distance, ratio and margin tests; each
// feature of a keeps only its closest b. Output ordered by index in b.
template <typename Candidates>
void MatchAmong(const FrameFeatures& a, const FrameFeatures& b, const GuidedMatchOptions& options,
                Candidates candidates, std::vector<std::pair<int, int>>* matches) {
  matches->clear();
  if (a.size() == 0 || b.size() == 0) return;
  // best_b_for_a[i]: (distance, index in b) of the closest b that chose feature i of a.
  std::vector<std::pair<int, int>> best_b_for_a(a.size(), {INT_MAX, -1});
  std::vector<int> window;
  for (size_t j = 0; j < b.size(); ++j) {
    window.clear();
    if (!candidates(j, &window)) continue;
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
    if (best_b_for_a[i].second >= 0)
      matches->emplace_back(static_cast<int>(i), best_b_for_a[i].second);
  }
  std::sort(matches->begin(), matches->end(),
            [](const std::pair<int, int>& x, const std::pair<int, int>& y) {
              return x.second < y.second;
            });
}

}  // namespace

void MatchGuided(const FrameFeatures& a, const FeatureGrid& grid_a, const FrameFeatures& b,
                 const Eigen::Matrix3d& R_a_b, const camera::CameraModel& model,
                 const GuidedMatchOptions& options, std::vector<std::pair<int, int>>* matches) {
  MatchAmong(
      a, b, options,
      [&](size_t j, std::vector<int>* window) {
        double row = 0.0, col = 0.0;
        const Eigen::Vector3d ray_a = R_a_b * b.bearing_camera[j];
        if (ray_a.x() <= 0.0) return false;  // behind camera a
        if (!model.ProjectRay(ray_a, &row, &col)) return false;  // beyond the lens's field
        if (row < -options.radius_px || row > model.rows() + options.radius_px ||
            col < -options.radius_px || col > model.cols() + options.radius_px) {
          return false;
        }
        grid_a.Query(row, col, options.radius_px, window);
        return true;
      },
      matches);
}

void MatchUnguided(const FrameFeatures& a, const FrameFeatures& b,
                   const GuidedMatchOptions& options, std::vector<std::pair<int, int>>* matches) {
  std::vector<int> all(a.size());
  for (size_t i = 0; i < a.size(); ++i) all[i] = static_cast<int>(i);
  MatchAmong(
      a, b, options,
      [&all](size_t, std::vector<int>* window) {
        *window = all;
        return true;
      },
      matches);
}

}  // namespace orientrack::vision::detail
