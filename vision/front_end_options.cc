#include "vision/front_end_options.h"

#include <cmath>
#include <sstream>

namespace orientrack::vision {
namespace {

template <typename T>
bool Fail(const char* field, T value, const char* rule, std::string* error) {
  std::ostringstream message;
  message << "FrontEndOptions::" << field << " = " << value << ": " << rule;
  if (error != nullptr) *error = message.str();
  return false;
}

bool InRange(double value, double low, double high) {
  return std::isfinite(value) && value >= low && value <= high;
}

}  // namespace

bool FrontEndOptions::IsValid(std::string* error) const {
  if (max_features_per_frame < 1 || max_features_per_frame > 10000) {
    return Fail("max_features_per_frame", max_features_per_frame, "must be in [1, 10000]", error);
  }
  if (!InRange(min_feature_distance_px, 1.0, 100.0)) {
    return Fail("min_feature_distance_px", min_feature_distance_px, "must be in [1, 100]", error);
  }
  if (!(corner_quality > 0.0 && corner_quality < 1.0)) {
    return Fail("corner_quality", corner_quality, "must be in (0, 1)", error);
  }
  if (!(min_corner_response >= 0.0) || !std::isfinite(min_corner_response)) {
    return Fail("min_corner_response", min_corner_response, "must be >= 0", error);
  }
  if (descriptor_patch_px < 7 || descriptor_patch_px > 63) {
    return Fail("descriptor_patch_px", descriptor_patch_px, "must be in [7, 63]", error);
  }
  if (!(search_radius_px > 0.0) || !std::isfinite(search_radius_px)) {
    return Fail("search_radius_px", search_radius_px, "must be > 0", error);
  }
  if (max_descriptor_distance < 1 || max_descriptor_distance > 256) {
    return Fail("max_descriptor_distance", max_descriptor_distance, "must be in [1, 256]", error);
  }
  if (!(ratio_test > 0.0 && ratio_test <= 1.0)) {
    return Fail("ratio_test", ratio_test, "must be in (0, 1]", error);
  }
  if (min_distance_margin < 0 || min_distance_margin > 256) {
    return Fail("min_distance_margin", min_distance_margin, "must be in [0, 256]", error);
  }
  if (!(ransac_threshold_px > 0.0) || !std::isfinite(ransac_threshold_px)) {
    return Fail("ransac_threshold_px", ransac_threshold_px, "must be > 0", error);
  }
  if (!(robust_scale_px >= 0.0) || !std::isfinite(robust_scale_px)) {
    return Fail("robust_scale_px", robust_scale_px, "must be >= 0 (0: off)", error);
  }
  if (!(refine_radius_px > 0.0) || !std::isfinite(refine_radius_px)) {
    return Fail("refine_radius_px", refine_radius_px, "must be > 0", error);
  }
  if (min_inliers < 2) return Fail("min_inliers", min_inliers, "must be >= 2", error);
  if (!InRange(min_inlier_ratio, 0.0, 1.0)) {
    return Fail("min_inlier_ratio", min_inlier_ratio, "must be in [0, 1]", error);
  }
  if (!InRange(min_match_fraction, 0.0, 1.0)) {
    return Fail("min_match_fraction", min_match_fraction, "must be in [0, 1]", error);
  }
  if (!(max_prior_deviation_deg > 0.0) || !std::isfinite(max_prior_deviation_deg)) {
    return Fail("max_prior_deviation_deg", max_prior_deviation_deg, "must be > 0", error);
  }
  if (!(min_overlap > 0.0 && min_overlap <= 1.0)) {
    return Fail("min_overlap", min_overlap, "must be in (0, 1]", error);
  }
  if (max_pairs_per_frame < 1) {
    return Fail("max_pairs_per_frame", max_pairs_per_frame, "must be >= 1", error);
  }
  if (near_pairs < 1 || near_pairs > max_pairs_per_frame) {
    return Fail("near_pairs", near_pairs, "must be in [1, max_pairs_per_frame]", error);
  }
  if (!(loop_away_angle_deg > 0.0 && loop_away_angle_deg < 180.0)) {
    return Fail("loop_away_angle_deg", loop_away_angle_deg, "must be in (0, 180)", error);
  }
  if (ransac_max_iterations < 1) {
    return Fail("ransac_max_iterations", ransac_max_iterations, "must be >= 1", error);
  }
  if (photometric_loop_pairs_per_frame < 0 || photometric_loop_pairs_per_frame > 16) {
    return Fail("photometric_loop_pairs_per_frame", photometric_loop_pairs_per_frame,
                "must be in [0, 16] (0: none)", error);
  }
  if (!(segment_bridge_start_step_deg >= 0.0 && segment_bridge_start_step_deg <= 45.0)) {
    return Fail("segment_bridge_start_step_deg", segment_bridge_start_step_deg,
                "must be in [0, 45] (0: not bridged)", error);
  }
  if (num_threads < 0 || num_threads > 64) {
    return Fail("num_threads", num_threads, "must be in [0, 64] (0: all cores)", error);
  }
  return photometric.IsValid(error);
}

}  // namespace orientrack::vision
