#include "stitch/multiband.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

namespace orientrack::stitch::detail {
namespace {

constexpr float kWeightEps = 1e-6f;

// pyrUp of a horizontally cyclic image: wrap-pad, upsample, crop.
cv::Mat CyclicPyrUp(const cv::Mat& image, cv::Size size) {
  constexpr int kPad = 2;
  cv::Mat padded, up;
  cv::copyMakeBorder(image, padded, 0, 0, kPad, kPad, cv::BORDER_WRAP);
  cv::pyrUp(padded, up, cv::Size(padded.cols * 2, size.height));
  return up(cv::Rect(2 * kPad, 0, size.width, size.height)).clone();
}

}  // namespace

CyclicMultiBandBlender::CyclicMultiBandBlender(int width, int height, int num_levels)
    : width_(width), height_(height), num_levels_(std::max(1, num_levels)) {
  while (num_levels_ > 1 && (width % (1 << (num_levels_ - 1)) != 0 ||
                             height % (1 << (num_levels_ - 1)) != 0 ||
                             (height >> (num_levels_ - 1)) < 4)) {
    --num_levels_;
  }
  for (int level = 0; level < num_levels_; ++level) {
    sum_.emplace_back(height >> level, width >> level, CV_32FC3, cv::Scalar::all(0));
    weight_.emplace_back(height >> level, width >> level, CV_32F, cv::Scalar::all(0));
  }
}

void CyclicMultiBandBlender::Feed(const cv::Mat& image, const cv::Mat& weight, int col_begin,
                                  int row_begin) {
  std::vector<cv::Mat> gauss(num_levels_), weights(num_levels_);
  gauss[0] = image;
  weights[0] = weight;
  for (int level = 1; level < num_levels_; ++level) {
    cv::pyrDown(gauss[level - 1], gauss[level]);
    cv::pyrDown(weights[level - 1], weights[level]);
  }
  for (int level = 0; level < num_levels_; ++level) {
    cv::Mat laplace;
    if (level + 1 < num_levels_) {
      cv::Mat up;
      cv::pyrUp(gauss[level + 1], up, gauss[level].size());
      laplace = gauss[level] - up;
    } else {
      laplace = gauss[level];
    }
    const int level_width = width_ >> level;
    const int x0 = col_begin >> level, y0 = row_begin >> level;
    cv::Mat& sum = sum_[level];
    cv::Mat& weight_sum = weight_[level];
    for (int y = 0; y < laplace.rows; ++y) {
      const int row = y0 + y;
      if (row < 0 || row >= sum.rows) continue;
      const cv::Vec3f* l = laplace.ptr<cv::Vec3f>(y);
      const float* w = weights[level].ptr<float>(y);
      cv::Vec3f* s = sum.ptr<cv::Vec3f>(row);
      float* n = weight_sum.ptr<float>(row);
      int column = ((x0 % level_width) + level_width) % level_width;
      for (int x = 0; x < laplace.cols; ++x) {
        if (w[x] > 0.0f) {
          s[column] += w[x] * l[x];
          n[column] += w[x];
        }
        if (++column == level_width) column = 0;
      }
    }
  }
}

cv::Mat CyclicMultiBandBlender::Blend() const {
  cv::Mat result;
  for (int level = num_levels_ - 1; level >= 0; --level) {
    cv::Mat normalized(sum_[level].size(), CV_32FC3);
    for (int y = 0; y < normalized.rows; ++y) {
      const cv::Vec3f* s = sum_[level].ptr<cv::Vec3f>(y);
      const float* n = weight_[level].ptr<float>(y);
      cv::Vec3f* out = normalized.ptr<cv::Vec3f>(y);
      for (int x = 0; x < normalized.cols; ++x) {
        out[x] = n[x] > kWeightEps ? s[x] / n[x] : cv::Vec3f(0, 0, 0);
      }
    }
    result = result.empty() ? normalized : CyclicPyrUp(result, normalized.size()) + normalized;
  }
  return result;
}

}  // namespace orientrack::stitch::detail
