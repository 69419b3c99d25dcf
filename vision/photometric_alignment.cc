#include "vision/photometric_alignment.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

#include "core/option_error.h"
#include "core/quaternion.h"
#include "core/units.h"

namespace orientrack::vision {
namespace {

constexpr char kType[] = "PhotometricOptions";

// Bilinear sample of a CV_32F image at continuous (row, col), pixel centres at integers; false
// outside [0, rows - 1] x [0, cols - 1].
bool Sample(const cv::Mat& image, double row, double col, double* value) {
  if (!(row >= 0.0 && col >= 0.0 && row <= image.rows - 1 && col <= image.cols - 1)) return false;
  const int r0 = std::min(static_cast<int>(row), image.rows - 2);
  const int c0 = std::min(static_cast<int>(col), image.cols - 2);
  const double fr = row - r0, fc = col - c0;
  const float* top = image.ptr<float>(r0);
  const float* bottom = image.ptr<float>(r0 + 1);
  *value = (1 - fr) * ((1 - fc) * top[c0] + fc * top[c0 + 1]) +
           fr * ((1 - fc) * bottom[c0] + fc * bottom[c0 + 1]);
  return true;
}

// Level coordinates of full-resolution ones (pixel centres at integers at both), and back, for
// a level reduced by `factor`.
double ToLevel(double full, int factor) { return (full + 0.5) / factor - 0.5; }
double ToFull(double level, int factor) { return (level + 0.5) * factor - 0.5; }

struct UsedPixel {
  Eigen::Vector3d ray_a;
  double value_a;
};

// Most samples along a blur per pixel and side (a blur of more pixels of the level gets its
// samples further apart).
constexpr int kMaxBlurSamples = 24;

// A motion blur as the turns of the rays it averages over: n instants of the exposure path,
// evenly spread in time (interpolated between the path's), about a pixel of the level apart (at
// most kMaxBlurSamples), each carried into another camera frame by `into` (turn -> into * turn *
// into^T); one identity turn for a blur under half a pixel, or none.
std::vector<Eigen::Matrix3d> BlurTurns(const QuaternionVector& path, const Eigen::Matrix3d& into,
                                       int factor, const camera::CameraModel& model) {
  const std::vector<Eigen::Matrix3d> none = {Eigen::Matrix3d::Identity()};
  if (path.size() < 2) return none;
  // The blur's length: the longest path of the image's centre and corners (a roll hardly moves
  // the centre).
  const int k = static_cast<int>(path.size());
  double length_px = 0.0;
  const double last_row = model.rows() - 1.0, last_col = model.cols() - 1.0;
  for (const auto& [row, col] : {std::pair{0.5 * last_row, 0.5 * last_col}, std::pair{0.0, 0.0},
                                 std::pair{0.0, last_col}, std::pair{last_row, 0.0},
                                 std::pair{last_row, last_col}}) {
    const Eigen::Vector3d ray = into.transpose() * model.PixelToRay(row, col);
    double r0 = 0.0, c0 = 0.0, r1 = 0.0, c1 = 0.0;
    if (model.RayToPixel(into * (path.front() * ray), &r0, &c0) &&
        model.RayToPixel(into * (path.back() * ray), &r1, &c1)) {
      // The first and last instants lie half a spacing inside the exposure.
      length_px = std::max(length_px, std::hypot(r1 - r0, c1 - c0) * k / (k - 1) / factor);
    }
  }
  if (!(length_px >= 0.5)) return none;
  const int n = std::min(kMaxBlurSamples, static_cast<int>(std::ceil(length_px)) + 1);
  std::vector<Eigen::Matrix3d> turns;
  turns.reserve(n);
  for (int j = 0; j < n; ++j) {
    // The path at time (j + 0.5) / n of the exposure, between its instants (index u; beyond the
    // first and last, extrapolated from the nearest two).
    const double u = std::clamp((j + 0.5) * k / n - 0.5, -0.5, k - 0.5);
    const int i = std::clamp(static_cast<int>(std::floor(u)), 0, k - 2);
    const Eigen::Quaterniond turn = path[i].slerp(u - i, path[i + 1]);
    turns.push_back(into * turn.normalized().toRotationMatrix() * into.transpose());
  }
  return turns;
}

// Frame a's textured pixels of one level, a regular subsample of at most max_pixels, each with
// its grey level blurred again by `blur` (frame b's motion blur in frame a: both frames then
// carry both blurs).
std::vector<UsedPixel> TexturedPixels(const AlignmentPyramid& a, int level, int factor,
                                      const camera::CameraModel& model,
                                      const std::vector<Eigen::Matrix3d>& blur,
                                      const PhotometricOptions& options) {
  const cv::Mat& image = a.image[level];
  std::vector<cv::Point> textured;
  const double min_sq = options.min_gradient * options.min_gradient;
  for (int r = 1; r + 1 < image.rows; ++r) {
    const float* gr = a.gradient_row[level].ptr<float>(r);
    const float* gc = a.gradient_col[level].ptr<float>(r);
    for (int c = 1; c + 1 < image.cols; ++c) {
      if (gr[c] * gr[c] + gc[c] * gc[c] >= min_sq) textured.emplace_back(c, r);
    }
  }
  const size_t stride =
      std::max<size_t>(1, (textured.size() + options.max_pixels - 1) / options.max_pixels);
  std::vector<UsedPixel> pixels;
  pixels.reserve(textured.size() / stride + 1);
  for (size_t i = 0; i < textured.size(); i += stride) {
    const cv::Point& p = textured[i];
    const Eigen::Vector3d ray = model.PixelToRay(ToFull(p.y, factor), ToFull(p.x, factor));
    if (blur.size() == 1) {
      pixels.push_back({ray, static_cast<double>(image.at<float>(p.y, p.x))});
      continue;
    }
    double sum = 0.0;
    bool inside = true;
    for (const Eigen::Matrix3d& turn : blur) {
      double row = 0.0, col = 0.0, value = 0.0;
      inside = model.RayToPixel(turn * ray, &row, &col) &&
               Sample(image, ToLevel(row, factor), ToLevel(col, factor), &value);
      if (!inside) break;
      sum += value;
    }
    if (inside) pixels.push_back({ray, sum / static_cast<double>(blur.size())});
  }
  return pixels;
}

struct Linearised {
  Eigen::Matrix<double, 5, 5> H = Eigen::Matrix<double, 5, 5>::Zero();
  Eigen::Matrix<double, 5, 1> g = Eigen::Matrix<double, 5, 1>::Zero();
  double weighted_sq = 0.0;  // sum of w e^2
  int used = 0;
  std::vector<double> residuals;
  std::vector<double> a_values, b_values;  // the used pixels' grey levels
};

// Frame b's grey level and its gradient (row, col) at a ray, averaged over the turns of frame
// a's motion blur in frame b (one identity turn: no blur), with d(full-resolution pixel) / d ray
// for each turn; false where a turned ray leaves the image.
struct BlurredSample {
  double value = 0.0;
  Eigen::Matrix<double, 1, 3> d_ray = Eigen::Matrix<double, 1, 3>::Zero();  // d value / d ray_b
};
bool SampleBlurred(const AlignmentPyramid& b, int level, int factor,
                   const camera::CameraModel& model, const Eigen::Vector3d& ray_b,
                   const std::vector<Eigen::Matrix3d>& blur, BlurredSample* out) {
  *out = BlurredSample();
  for (const Eigen::Matrix3d& turn : blur) {
    const Eigen::Vector3d ray = blur.size() == 1 ? ray_b : Eigen::Vector3d(turn * ray_b);
    double row = 0.0, col = 0.0;
    // d(full-resolution row, col) / d ray; the level's are 1 / factor of it.
    Eigen::Matrix<double, 2, 3> d_pixel;
    if (!model.ProjectRayWithJacobian(ray, &row, &col, &d_pixel)) return false;
    const double lr = ToLevel(row, factor), lc = ToLevel(col, factor);
    double value = 0.0, grad_r = 0.0, grad_c = 0.0;
    if (!Sample(b.image[level], lr, lc, &value) ||
        !Sample(b.gradient_row[level], lr, lc, &grad_r) ||
        !Sample(b.gradient_col[level], lr, lc, &grad_c)) {
      return false;
    }
    out->value += value;
    const Eigen::Matrix<double, 1, 3> d_ray =
        Eigen::RowVector2d(grad_r, grad_c) * d_pixel / static_cast<double>(factor);
    out->d_ray += blur.size() == 1 ? d_ray : Eigen::Matrix<double, 1, 3>(d_ray * turn);
  }
  const double n = static_cast<double>(blur.size());
  out->value /= n;
  out->d_ray /= n;
  return true;
}

// Residuals g * I_b + o - I_a of the pixels landing in frame b at rotation R, with their
// Jacobian in [rotation increment (R <- R Exp(d)), gain, offset], Huber-weighted at scale k.
// blur_b: frame a's motion blur as turns in frame b (BlurTurns), applied to frame b's samples.
Linearised Linearise(const std::vector<UsedPixel>& pixels, const AlignmentPyramid& b, int level,
                     int factor, const camera::CameraModel& model, const Eigen::Matrix3d& R,
                     double gain, double offset, double huber_k,
                     const std::vector<Eigen::Matrix3d>& blur_b) {
  Linearised out;
  out.residuals.reserve(pixels.size());
  const Eigen::Matrix3d Rt = R.transpose();
  BlurredSample sample;
  for (const UsedPixel& pixel : pixels) {
    const Eigen::Vector3d ray_b = Rt * pixel.ray_a;
    if (!SampleBlurred(b, level, factor, model, ray_b, blur_b, &sample)) continue;
    // ray_b(d) = Exp(-d) R^T ray_a ~ ray_b + ray_b x d.
    const Eigen::Matrix<double, 1, 3> d_rotation = gain * sample.d_ray * Skew<double>(ray_b);
    Eigen::Matrix<double, 5, 1> j;
    j << d_rotation.transpose(), sample.value, 1.0;
    const double e = gain * sample.value + offset - pixel.value_a;
    const double w = std::abs(e) <= huber_k ? 1.0 : huber_k / std::abs(e);
    out.H += w * j * j.transpose();
    out.g += w * j * e;
    out.weighted_sq += w * e * e;
    out.residuals.push_back(e);
    out.a_values.push_back(pixel.value_a);
    out.b_values.push_back(sample.value);
    ++out.used;
  }
  return out;
}

// Huber's scale from the residuals' median absolute deviation.
double HuberScale(std::vector<double> residuals) {
  if (residuals.empty()) return 1e9;
  for (double& r : residuals) r = std::abs(r);
  std::nth_element(residuals.begin(), residuals.begin() + residuals.size() / 2, residuals.end());
  return std::max(1.345 * 1.4826 * residuals[residuals.size() / 2], 0.5);
}

double Ncc(const std::vector<double>& x, const std::vector<double>& y) {
  const size_t n = x.size();
  if (n < 2) return 0.0;
  double mx = 0, my = 0;
  for (size_t i = 0; i < n; ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= n;
  my /= n;
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < n; ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  return sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : 0.0;
}

// A level's Gauss-Newton steps stop below this rotation [rad]: the finest at about a thousandth
// of a degree, the coarser ones once inside the finer level's basin.
double ConvergedStepRad(int level) { return level == 0 ? 2e-5 : 1e-4; }

}  // namespace

bool PhotometricOptions::IsValid(std::string* error) const {
  if (max_cols < 16 || max_cols > 4096) {
    return FailOption(kType, "max_cols", max_cols, "must be in [16, 4096]", error);
  }
  if (levels < 1 || levels > 8) return FailOption(kType, "levels", levels, "must be in [1, 8]", error);
  if (max_iterations < 1 || max_iterations > 100) {
    return FailOption(kType, "max_iterations", max_iterations, "must be in [1, 100]", error);
  }
  if (max_pixels < 16) return FailOption(kType, "max_pixels", max_pixels, "must be >= 16", error);
  if (min_pixels < 6) return FailOption(kType, "min_pixels", min_pixels, "must be >= 6", error);
  if (!CheckRanges(kType,
                   {{"min_gradient", min_gradient, false},
                    {"min_ncc", min_ncc, false},
                    {"max_correction_deg", max_correction_deg, true},
                    {"max_sigma_deg", max_sigma_deg, true}},
                   error)) {
    return false;
  }
  if (min_ncc > 1.0) return FailOption(kType, "min_ncc", min_ncc, "must be in [0, 1]", error);
  return true;
}

int AlignmentScale(int cols, const PhotometricOptions& options) {
  int scale = 1;
  while (cols / scale > options.max_cols) scale *= 2;
  return scale;
}

cv::Mat ReduceForAlignment(const cv::Mat& frame, const PhotometricOptions& options, int* scale) {
  cv::Mat grey;
  if (frame.channels() == 3) {
    cv::cvtColor(frame, grey, cv::COLOR_RGB2GRAY);
  } else {
    grey = frame.clone();
  }
  *scale = AlignmentScale(frame.cols, options);
  for (int s = 1; s < *scale; s *= 2) {
    cv::resize(grey, grey, cv::Size(grey.cols / 2, grey.rows / 2), 0, 0, cv::INTER_AREA);
  }
  return grey;
}

AlignmentPyramid MakeAlignmentPyramid(const cv::Mat& reduced, int scale,
                                      const PhotometricOptions& options) {
  AlignmentPyramid pyramid;
  pyramid.scale = scale;
  cv::Mat level;
  reduced.convertTo(level, CV_32F);
  for (int l = 0; l < options.levels && level.cols >= 8 && level.rows >= 8; ++l) {
    if (l > 0) {
      cv::resize(level, level, cv::Size(level.cols / 2, level.rows / 2), 0, 0, cv::INTER_AREA);
    }
    cv::Mat gr, gc;
    cv::Sobel(level, gr, CV_32F, 0, 1, 3, 1.0 / 8.0);
    cv::Sobel(level, gc, CV_32F, 1, 0, 3, 1.0 / 8.0);
    pyramid.image.push_back(level.clone());
    pyramid.gradient_row.push_back(gr);
    pyramid.gradient_col.push_back(gc);
  }
  return pyramid;
}

AlignmentPyramid MakeAlignmentPyramid(const cv::Mat& frame, const PhotometricOptions& options) {
  int scale = 1;
  const cv::Mat reduced = ReduceForAlignment(frame, options, &scale);
  return MakeAlignmentPyramid(reduced, scale, options);
}

QuaternionVector ExposurePath(const Trajectory& body, double capture_s, double exposure_s,
                              const Eigen::Quaterniond& q_body_camera) {
  if (!(exposure_s > 0) || body.timestamp_s.empty()) return {};
  auto at = [&body](double t_s) {
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    (void)body.Interpolate(std::clamp(t_s, body.timestamp_s.front(), body.timestamp_s.back()), &q);
    return q;
  };
  const Eigen::Quaterniond middle_inverse = (at(capture_s) * q_body_camera).conjugate();
  QuaternionVector path(kExposurePathInstants);
  for (int i = 0; i < kExposurePathInstants; ++i) {
    const double t_s = capture_s + exposure_s * ((i + 0.5) / kExposurePathInstants - 0.5);
    path[i] = (middle_inverse * at(t_s) * q_body_camera).normalized();
  }
  return path;
}

PhotometricPair AlignPhotometrically(const AlignmentPyramid& a, const AlignmentPyramid& b,
                                     const camera::CameraModel& model,
                                     const Eigen::Matrix3d& R_a_b_prior,
                                     const PhotometricOptions& options) {
  PhotometricPair out;
  const int levels = static_cast<int>(std::min(a.image.size(), b.image.size()));
  if (levels == 0 || a.scale != b.scale) {
    out.reason = "no pyramid";
    return out;
  }
  Eigen::Matrix3d R = R_a_b_prior;
  double gain = 1.0, offset = 0.0;
  Linearised last;
  for (int level = levels - 1; level >= 0; --level) {
    const int factor = a.scale << level;
    // Each frame blurred again by the other's blur (carried into it at this level's start):
    // then both hold the same two blurs, whichever way the camera turned during each exposure.
    const std::vector<Eigen::Matrix3d> blur_a = BlurTurns(b.exposure_path, R, factor, model);
    const std::vector<Eigen::Matrix3d> blur_b =
        BlurTurns(a.exposure_path, R.transpose(), factor, model);
    const std::vector<UsedPixel> pixels = TexturedPixels(a, level, factor, model, blur_a, options);
    double huber_k = HuberScale(
        Linearise(pixels, b, level, factor, model, R, gain, offset, 1e9, blur_b).residuals);
    for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
      const Linearised lin =
          Linearise(pixels, b, level, factor, model, R, gain, offset, huber_k, blur_b);
      if (lin.used < 6) break;
      Eigen::Matrix<double, 5, 5> H = lin.H;
      H.diagonal() *= 1.0 + 1e-6;
      const Eigen::Matrix<double, 5, 1> step = H.ldlt().solve(-lin.g);
      if (!step.allFinite()) break;
      R = R * Exp<double>(Eigen::Vector3d(step.head<3>()));
      gain += step[3];
      offset += step[4];
      huber_k = HuberScale(lin.residuals);
      if (step.head<3>().norm() < ConvergedStepRad(level)) break;
    }
    if (level == 0) {
      last = Linearise(pixels, b, level, factor, model, R, gain, offset, huber_k, blur_b);
    }
  }
  out.R_a_b = R;
  out.pixels = last.used;
  out.correction_rad = AngleBetween(Eigen::Quaterniond(R_a_b_prior), Eigen::Quaterniond(R));
  out.ncc = Ncc(last.a_values, last.b_values);
  if (last.used >= 6) {
    const double variance = last.weighted_sq / std::max(last.used - 5, 1);
    const Eigen::Matrix<double, 5, 5> covariance =
        variance * last.H.ldlt().solve(Eigen::Matrix<double, 5, 5>::Identity());
    const Eigen::Matrix3d rotation = covariance.topLeftCorner<3, 3>();
    out.sigma_rad = std::sqrt(std::max(rotation.trace() / 3.0, 0.0));
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(rotation);
    out.max_sigma_rad = std::sqrt(std::max(eigen.eigenvalues().maxCoeff(), 0.0));
    if (!std::isfinite(out.max_sigma_rad)) out.max_sigma_rad = 1e9;
  }
  if (last.used < options.min_pixels) {
    out.reason = "too few textured pixels in view (" + std::to_string(last.used) + ")";
  } else if (!(out.ncc >= options.min_ncc)) {
    out.reason = "correlation " + std::to_string(out.ncc) + " after alignment";
  } else if (!(out.correction_rad <= options.max_correction_deg * kDegToRad)) {
    out.reason = "moved " + std::to_string(out.correction_rad * kRadToDeg) + " deg from the prior";
  } else if (!(out.max_sigma_rad <= options.max_sigma_deg * kDegToRad)) {
    out.reason = "rotation undetermined about an axis (sigma " +
                 std::to_string(out.max_sigma_rad * kRadToDeg) + " deg)";
  } else {
    out.verified = true;
  }
  return out;
}

}  // namespace orientrack::vision
