// Laplacian-pyramid (multi-band) blending in float on a cyclic panorama (stitch::detail).
//
// Each frame, warped into a padded box of the panorama, contributes its Laplacian pyramid L_i
// weighted by the Gaussian pyramid W_i of its feathered weight map: S_i += W_i L_i, N_i += W_i.
// The result collapses S_i / N_i from the coarsest level up. Columns wrap at every level
// (the width must be divisible by 2^(levels - 1)), so nothing changes at azimuth +-180 deg.
// Float sums: hundreds of overlapping frames neither overflow nor lose precision
// (cv::detail::MultiBandBlender accumulates in 16-bit integers and does both).
#ifndef ORIENTRACK_STITCH_MULTIBAND_H_
#define ORIENTRACK_STITCH_MULTIBAND_H_

#include <vector>

#include <opencv2/core.hpp>

namespace orientrack::stitch::detail {

class CyclicMultiBandBlender {
 public:
  // num_levels >= 1; reduced so that 2^(levels - 1) divides width and the coarsest level keeps
  // at least 4 rows.
  CyclicMultiBandBlender(int width, int height, int num_levels);
  int num_levels() const { return num_levels_; }
  // Box alignment the feeds must respect (2^(levels - 1)).
  int alignment() const { return 1 << (num_levels_ - 1); }

  // image: CV_32FC3, weight: CV_32F (0 outside the frame), both of the box's size; the box's
  // top-left is (col_begin, row_begin) in unwrapped panorama columns and rows, both multiples of
  // alignment(), as are the box's width and height. Rows must lie within [0, height).
  void Feed(const cv::Mat& image, const cv::Mat& weight, int col_begin, int row_begin);

  // The blended RGB CV_32FC3 panorama (0 where no weight reached level 0).
  cv::Mat Blend() const;

 private:
  int width_, height_, num_levels_;
  std::vector<cv::Mat> sum_;     // CV_32FC3 per level
  std::vector<cv::Mat> weight_;  // CV_32F per level
};

}  // namespace orientrack::stitch::detail

#endif  // ORIENTRACK_STITCH_MULTIBAND_H_
