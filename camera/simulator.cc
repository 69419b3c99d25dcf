#include "camera/simulator.h"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <thread>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "camera/fast_math.h"
#include "core/camera_frames.h"
#include "core/image_file.h"
#include "core/option_error.h"
#include "core/units.h"

namespace orientrack::camera {
namespace {

constexpr int kFramesPerBatch = 16;

bool OptionFail(const std::string& field, double value, const char* rule, std::string* error) {
  return FailOption("RenderOptions", field, value, rule, error);
}

// Counter-based noise: the same (seed, frame, sample) always gives the same value, whatever the
// thread count.
uint64_t SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

void GaussianPair(uint64_t key, float* a, float* b) {
  const uint64_t bits = SplitMix64(key);
  const double u1 = ((bits >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  const double u2 = ((SplitMix64(bits) >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  const double radius = std::sqrt(-2.0 * std::log(u1));
  *a = static_cast<float>(radius * std::cos(2.0 * kPi * u2));
  *b = static_cast<float>(radius * std::sin(2.0 * kPi * u2));
}

// Camera-frame rays of the sub-sample grid, separable: ray(i, j) = ce[i] (ca[j] x + sa[j] y) +
// se[i] z for the equiangular model, (f, u[j], v[i]) unnormalised for the pinhole.
// Other pinholes (decentred, non-square pixels, lens distortion): every sub-sample's unit ray,
// (x, y, z) per sub-pixel, row-major.
struct SubsampleTables {
  std::vector<float> a_col, b_col;  // per sub-column
  std::vector<float> a_row, b_row;  // per sub-row
  std::vector<float> rays;          // the general pinhole's rays
};

SubsampleTables MakeTables(const CameraModel& camera, int s) {
  SubsampleTables tables;
  const int sub_cols = camera.cols() * s, sub_rows = camera.rows() * s;
  tables.a_col.resize(sub_cols);
  tables.b_col.resize(sub_cols);
  tables.a_row.resize(sub_rows);
  tables.b_row.resize(sub_rows);
  if (!camera.IsCentredUndistorted()) {
    tables.rays.resize(static_cast<size_t>(sub_rows) * sub_cols * 3);
    for (int i = 0; i < sub_rows; ++i) {
      for (int j = 0; j < sub_cols; ++j) {
        const Eigen::Vector3d ray = camera.PixelToRay((i + 0.5) / s - 0.5, (j + 0.5) / s - 0.5);
        float* out = &tables.rays[(static_cast<size_t>(i) * sub_cols + j) * 3];
        out[0] = static_cast<float>(ray.x());
        out[1] = static_cast<float>(ray.y());
        out[2] = static_cast<float>(ray.z());
      }
    }
    return tables;
  }
  for (int j = 0; j < sub_cols; ++j) {
    const double col = (j + 0.5) / s - 0.5;
    const double u_px = 0.5 * camera.cols() - (col + 0.5);
    if (camera.projection() == CameraProjection::kPinhole) {
      tables.a_col[j] = static_cast<float>(u_px);
      tables.b_col[j] = 0.0f;
    } else {
      const double azimuth_rad = u_px * camera.hfov_rad() / camera.cols();
      tables.a_col[j] = static_cast<float>(std::cos(azimuth_rad));
      tables.b_col[j] = static_cast<float>(std::sin(azimuth_rad));
    }
  }
  for (int i = 0; i < sub_rows; ++i) {
    const double row = (i + 0.5) / s - 0.5;
    const double v_px = 0.5 * camera.rows() - (row + 0.5);
    if (camera.projection() == CameraProjection::kPinhole) {
      tables.a_row[i] = static_cast<float>(v_px);
      tables.b_row[i] = 0.0f;
    } else {
      const double elevation_rad = v_px * camera.vfov_rad() / camera.rows();
      tables.a_row[i] = static_cast<float>(std::cos(elevation_rad));
      tables.b_row[i] = static_cast<float>(std::sin(elevation_rad));
    }
  }
  return tables;
}

// Renders image rows [row_begin, row_end) of one frame into interleaved RGB: each pixel the mean
// of its s x s sub-samples in each of the views (the sub-views of the exposure).
void RenderRows(const CameraModel& camera, const SubsampleTables& tables, int s,
                const std::vector<Eigen::Matrix3f>& views_R_world_camera, const cv::Mat& world,
                double noise_std, uint64_t noise_key, int row_begin, int row_end, uint8_t* rgb) {
  const int cols = camera.cols();
  const int world_w = world.cols, world_h = world.rows;
  const float u_scale = world_w / (2.0f * detail::kPiF);
  const float v_scale = world_h / detail::kPiF;
  const bool general = !tables.rays.empty();
  const bool pinhole = camera.projection() == CameraProjection::kPinhole;
  const float f = static_cast<float>(camera.focal_length_px());
  const float inv_count = 1.0f / (s * s * static_cast<float>(views_R_world_camera.size()));
  const int sub_cols = cols * s;
  std::vector<float> sums(static_cast<size_t>(cols) * 3);
  std::vector<float> u_buffer(sub_cols), v_buffer(sub_cols);
  float* __restrict u_out = u_buffer.data();
  float* __restrict v_out = v_buffer.data();
  const float* __restrict a_col = tables.a_col.data();
  const float* __restrict b_col = tables.b_col.data();
  const float max_v = static_cast<float>(world_h - 1);
  for (int r = row_begin; r < row_end; ++r) {
    std::fill(sums.begin(), sums.end(), 0.0f);
    const int num_passes = static_cast<int>(views_R_world_camera.size()) * s;
    for (int pass = 0; pass < num_passes; ++pass) {  // (view, sub-row) pairs
      const Eigen::Matrix3f& R_world_camera = views_R_world_camera[pass / s];
      const int si = pass % s;
      const float m00 = R_world_camera(0, 0), m01 = R_world_camera(0, 1),
                  m02 = R_world_camera(0, 2);
      const float m10 = R_world_camera(1, 0), m11 = R_world_camera(1, 1),
                  m12 = R_world_camera(1, 2);
      const float m20 = R_world_camera(2, 0), m21 = R_world_camera(2, 1),
                  m22 = R_world_camera(2, 2);
      const int i = r * s + si;
      // Ray in the camera frame: (ar ac, ar bc, br) (equiangular) or (f, ac, ar) (pinhole);
      // world ray = R_world_camera * ray. First all positions (vectorised), then the samples.
      const float ar = tables.a_row[i], br = tables.b_row[i];
      const float* __restrict table_rays =
          general ? &tables.rays[static_cast<size_t>(i) * sub_cols * 3] : nullptr;
      for (int j = 0; j < sub_cols; ++j) {
        const float cx = general ? table_rays[3 * j] : (pinhole ? f : ar * a_col[j]);
        const float cy = general ? table_rays[3 * j + 1] : (pinhole ? a_col[j] : ar * b_col[j]);
        const float cz = general ? table_rays[3 * j + 2] : (pinhole ? ar : br);
        const float x = m00 * cx + m01 * cy + m02 * cz;
        const float y = m10 * cx + m11 * cy + m12 * cz;
        const float z = m20 * cx + m21 * cy + m22 * cz;
        const float azimuth = detail::FastAtan2(y, x);
        const float elevation = detail::FastAtan2(z, std::sqrt(x * x + y * y));
        u_out[j] = (detail::kPiF - azimuth) * u_scale - 0.5f;
        const float v = (0.5f * detail::kPiF - elevation) * v_scale - 0.5f;
        v_out[j] = v < 0.0f ? 0.0f : (v > max_v ? max_v : v);
      }
      for (int j = 0; j < sub_cols; ++j) {
        const float u = u_out[j], v = v_out[j];
        const float u_floor = std::floor(u);
        const float fx = u - u_floor;
        int x0 = static_cast<int>(u_floor) % world_w;
        if (x0 < 0) x0 += world_w;
        const int x1 = x0 + 1 == world_w ? 0 : x0 + 1;
        const int y0 = std::min(static_cast<int>(v), world_h - 2);
        const float fy = v - y0;
        const uint8_t* row0 = world.ptr<uint8_t>(y0);
        const uint8_t* row1 = world.ptr<uint8_t>(y0 + 1);
        const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy,
                    w11 = fx * fy;
        float* sum = &sums[static_cast<size_t>(j / s) * 3];
        for (int ch = 0; ch < 3; ++ch) {
          sum[ch] += w00 * row0[3 * x0 + ch] + w01 * row0[3 * x1 + ch] + w10 * row1[3 * x0 + ch] +
                     w11 * row1[3 * x1 + ch];
        }
      }
    }
    uint8_t* out = rgb + static_cast<size_t>(r) * cols * 3;
    for (int n = 0; n < cols * 3; n += 2) {
      float noise_a = 0.0f, noise_b = 0.0f;
      if (noise_std > 0.0) {
        GaussianPair(noise_key ^ (static_cast<uint64_t>(r) * cols * 3 + n) * 0x2545F4914F6CDD1Dull,
                     &noise_a, &noise_b);
      }
      out[n] = cv::saturate_cast<uint8_t>(sums[n] * inv_count + noise_std * noise_a);
      if (n + 1 < cols * 3) {
        out[n + 1] = cv::saturate_cast<uint8_t>(sums[n + 1] * inv_count + noise_std * noise_b);
      }
    }
  }
}

// Upper bound of how many pixels a ray crosses per radian the camera turns: a rotation by
// angle a moves every ray by at most a. Equiangular: the finest pixel pitch, azimuth pixels
// shrinking by cos(elevation) towards the top and bottom rows. Pinhole: f / cos^2 at the corner.
double MaxPixelsPerRad(const CameraModel& camera) {
  if (!camera.IsCentredUndistorted()) {
    // Measured: rays through a grid of pixels turned by a small angle about two axes across them.
    constexpr int kGrid = 16;
    constexpr double kTurnRad = 1e-4;
    double most = 0.0;
    for (int gi = 0; gi <= kGrid; ++gi) {
      for (int gj = 0; gj <= kGrid; ++gj) {
        const double row = -0.5 + camera.rows() * static_cast<double>(gi) / kGrid;
        const double col = -0.5 + camera.cols() * static_cast<double>(gj) / kGrid;
        const Eigen::Vector3d ray = camera.PixelToRay(row, col);
        const Eigen::Vector3d side = ray.unitOrthogonal();
        for (const Eigen::Vector3d& axis : {side, ray.cross(side).normalized().eval()}) {
          double r = 0.0, c = 0.0;
          const Eigen::Vector3d turned = Eigen::AngleAxisd(kTurnRad, axis) * ray;
          if (!camera.ProjectRay(turned, &r, &c)) continue;
          most = std::max(most, std::hypot(r - row, c - col) / kTurnRad);
        }
      }
    }
    return most;
  }
  if (camera.projection() == CameraProjection::kPinhole) {
    const double half_diagonal_px = 0.5 * std::hypot(camera.rows(), camera.cols());
    const double tan_corner = half_diagonal_px / camera.focal_length_px();
    return camera.focal_length_px() * (1.0 + tan_corner * tan_corner);
  }
  const double pitch_rad =
      std::min(camera.hfov_rad() / camera.cols(), camera.vfov_rad() / camera.rows());
  return 1.0 / (pitch_rad * std::cos(std::min(0.5 * camera.vfov_rad(), 1.5)));
}

// Angle the orientation turns through over [begin_s, end_s] (within the span): the sum of the
// geodesic angles between the interpolated ends and the samples in between (exact for the
// slerp-interpolated trajectory).
double PathAngleRad(const Trajectory& trajectory, double begin_s, double end_s) {
  Eigen::Quaterniond previous, next;
  if (!trajectory.Interpolate(begin_s, &previous)) return 0.0;
  const auto& t = trajectory.timestamp_s;
  double angle_rad = 0.0;
  for (size_t i = std::upper_bound(t.begin(), t.end(), begin_s) - t.begin();
       i < t.size() && t[i] < end_s; ++i) {
    angle_rad += previous.angularDistance(trajectory.q_world_body[i]);
    previous = trajectory.q_world_body[i];
  }
  if (trajectory.Interpolate(end_s, &next)) angle_rad += previous.angularDistance(next);
  return angle_rad;
}

Eigen::Quaterniond RotationVectorDegToQuaternion(const Eigen::Vector3d& rotation_deg) {
  const Eigen::Vector3d rotation_rad = rotation_deg * (kPi / 180.0);
  const double angle_rad = rotation_rad.norm();
  if (angle_rad == 0.0) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle_rad, rotation_rad / angle_rad));
}

bool RenderImpl(const cv::Mat& world_rgb, const Trajectory& trajectory,
                const RenderOptions& options, CameraRecording* camera_recording,
                RenderReport* report, std::string* error) {
  const auto start = std::chrono::steady_clock::now();
  if (!options.IsValid(error)) return false;
  if (world_rgb.empty() || world_rgb.type() != CV_8UC3 || world_rgb.rows < 2 ||
      world_rgb.cols < 2) {
    *error = "world image: expected a non-empty 8-bit 3-channel image";
    return false;
  }
  if (trajectory.size() < 2 || !(trajectory.timestamp_s.back() > trajectory.timestamp_s.front())) {
    *error = "trajectory: needs at least two samples spanning a positive time";
    return false;
  }
  const CameraModel camera(options.camera);
  // Anti-aliasing: reduce a much finer world, then box-filter s x s sub-samples per pixel.
  const double world_pixel_rad = 2.0 * kPi / world_rgb.cols;
  double ratio = camera.PixelAngleRad() / world_pixel_rad;
  cv::Mat world = world_rgb;
  if (ratio > 2.0) {
    const int width = static_cast<int>(std::ceil(2.0 * kPi / (camera.PixelAngleRad() / 2.0)));
    cv::resize(world_rgb, world, cv::Size(width, std::max(2, width / 2)), 0, 0, cv::INTER_AREA);
    ratio = camera.PixelAngleRad() / (2.0 * kPi / world.cols);
  }
  if (!world.isContinuous()) world = world.clone();
  const int s = options.supersampling > 0
                    ? options.supersampling
                    : std::clamp(static_cast<int>(std::ceil(2.0 * ratio)), 2, 4);
  const SubsampleTables tables = MakeTables(camera, s);

  // Capture instants t0 + k / rate_hz, k in [k_first, k_last]: those whose exposure fits.
  const double t0_s = trajectory.timestamp_s.front(), t1_s = trajectory.timestamp_s.back();
  const double half_exposure_s = 0.5 * options.exposure_s;
  if ((t1_s - t0_s) * options.rate_hz > 1e6) {
    *error = "trajectory: rate_hz gives more than 1000000 frames";
    return false;
  }
  const int64_t k_first = static_cast<int64_t>(std::ceil(half_exposure_s * options.rate_hz - 1e-9));
  const int64_t k_last =
      static_cast<int64_t>(std::floor((t1_s - t0_s - half_exposure_s) * options.rate_hz + 1e-9));
  if (k_last < k_first) {
    std::ostringstream message;
    message << "trajectory: its span " << t1_s - t0_s << " s holds no whole exposure of "
            << options.exposure_s << " s at a frame instant";
    *error = message.str();
    return false;
  }
  const int64_t num_frames = k_last - k_first + 1;
  const Eigen::Quaterniond q_body_camera =
      RotationVectorDegToQuaternion(options.camera_rotation_deg);
  const double pixels_per_rad = MaxPixelsPerRad(camera);
  constexpr double kMaxSubviewSpacingPx = 0.5;
  const int rows = camera.rows(), cols = camera.cols();
  *camera_recording = MakeCameraRecording(rows, cols, num_frames);
  camera_recording->source = "rendered";
  int num_threads = options.num_threads;
  if (num_threads <= 0) num_threads = static_cast<int>(std::thread::hardware_concurrency());
  num_threads = std::clamp(num_threads, 1, 64);

  *report = RenderReport();
  int64_t subviews_total = 0;
  const size_t frame_bytes = static_cast<size_t>(rows) * cols * 3;
  std::vector<std::vector<uint8_t>> buffers(kFramesPerBatch, std::vector<uint8_t>(frame_bytes));
  for (int64_t first = 0; first < num_frames; first += kFramesPerBatch) {
    const int count = static_cast<int>(std::min<int64_t>(kFramesPerBatch, num_frames - first));
    for (int j = 0; j < count; ++j) {
      if (IsCancelled(options.cancelled)) {
        *error = "interrupted";
        return false;
      }
      const int64_t k = first + j;
      const double t_s = t0_s + (k_first + k) / options.rate_hz;
      int num_views = 1;
      if (options.exposure_s > 0.0) {
        if (options.exposure_subviews > 0) {
          num_views = options.exposure_subviews;
        } else {
          const double path_px = PathAngleRad(trajectory, std::max(t0_s, t_s - half_exposure_s),
                                              std::min(t1_s, t_s + half_exposure_s)) *
                                 pixels_per_rad;
          const double needed = std::ceil(path_px / kMaxSubviewSpacingPx);
          num_views = static_cast<int>(
              std::clamp(needed, 1.0, static_cast<double>(kMaxAutoExposureSubviews)));
          if (needed > kMaxAutoExposureSubviews) ++report->frames_at_subview_cap;
        }
      }
      std::vector<Eigen::Matrix3f> views_R_world_camera(num_views);
      for (int i = 0; i < num_views; ++i) {
        const double view_t_s =
            std::clamp(t_s + options.exposure_s * ((i + 0.5) / num_views - 0.5), t0_s, t1_s);
        Eigen::Quaterniond q_world_body;
        if (!trajectory.Interpolate(view_t_s, &q_world_body)) {
          *error = "trajectory: cannot interpolate at t = " + std::to_string(view_t_s);
          return false;
        }
        views_R_world_camera[i] =
            (q_world_body.normalized() * q_body_camera).toRotationMatrix().cast<float>();
      }
      report->max_subviews = std::max(report->max_subviews, num_views);
      subviews_total += num_views;
      camera_recording->timestamp_s[k] = t_s + options.time_offset_s;
      const uint64_t noise_key = SplitMix64(options.seed * 0x100000001B3ull + static_cast<uint64_t>(k));
      // Row stripes on OpenCV's thread pool; the noise is keyed by pixel, so the frame does not
      // depend on how the stripes are scheduled.
      cv::parallel_for_(
          cv::Range(0, num_threads),
          [&](const cv::Range& range) {
            RenderRows(camera, tables, s, views_R_world_camera, world, options.noise_std, noise_key,
                       rows * range.start / num_threads, rows * range.end / num_threads,
                       buffers[j].data());
          },
          num_threads);
      if (options.progress) options.progress(k + 1, num_frames);
    }
    std::vector<const uint8_t*> sources(count);
    for (int j = 0; j < count; ++j) sources[j] = buffers[j].data();
    StoreFrames(sources, first, 0, rows, &camera_recording->frames);
  }
  report->frames = num_frames;
  report->supersampling = s;
  report->world_width_px = world.cols;
  report->mean_subviews = static_cast<double>(subviews_total) / static_cast<double>(num_frames);
  report->render_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return true;
}

}  // namespace

bool RenderOptions::IsValid(std::string* error) const {
  std::string camera_error;
  if (!camera.IsValid(&camera_error)) {
    *error = "RenderOptions::camera: " + camera_error;
    return false;
  }
  if (!(rate_hz > 0.0 && rate_hz <= 10000.0)) {
    return OptionFail("rate_hz", rate_hz, "must be in (0, 10000]", error);
  }
  if (!(noise_std >= 0.0 && noise_std <= 100.0)) {
    return OptionFail("noise_std", noise_std, "must be in [0, 100] (8-bit levels)", error);
  }
  if (supersampling < 0 || supersampling > 16) {
    return OptionFail("supersampling", supersampling, "must be in [0, 16] (0: automatic)", error);
  }
  if (num_threads < 0 || num_threads > 64) {
    return OptionFail("num_threads", num_threads, "must be in [0, 64] (0: all cores)", error);
  }
  if (!camera_rotation_deg.allFinite() || !(camera_rotation_deg.norm() < 180.0)) {
    std::ostringstream message;
    message << "RenderOptions::camera_rotation_deg = " << camera_rotation_deg.x() << ","
            << camera_rotation_deg.y() << "," << camera_rotation_deg.z()
            << ": must be finite with a rotation angle (its norm) below 180 deg";
    *error = message.str();
    return false;
  }
  if (!(std::abs(time_offset_s) <= 10.0)) {
    return OptionFail("time_offset_s", time_offset_s, "must be finite with |offset| <= 10 s",
                      error);
  }
  if (!(exposure_s >= 0.0 && exposure_s < 1.0)) {
    return OptionFail("exposure_s", exposure_s, "must be in [0, 1) s", error);
  }
  if (!(exposure_s < 1.0 / rate_hz)) {
    std::ostringstream rule;
    rule << "must be below the frame period 1 / rate_hz = " << 1.0 / rate_hz << " s";
    return OptionFail("exposure_s", exposure_s, rule.str().c_str(), error);
  }
  if (exposure_subviews < 0 || exposure_subviews > 1024) {
    return OptionFail("exposure_subviews", exposure_subviews, "must be in [0, 1024] (0: automatic)",
                      error);
  }
  return true;
}

bool CheckWorldImage(const cv::Mat& world_rgb, const std::string& name, std::string* error) {
  if (world_rgb.type() != CV_8UC3) {
    *error = name + ": expected an 8-bit 3-channel (RGB) image";
    return false;
  }
  const double aspect =
      world_rgb.rows > 0 ? static_cast<double>(world_rgb.cols) / world_rgb.rows : 0;
  if (aspect < 1.9 || aspect > 2.1 || world_rgb.rows < 2) {
    std::ostringstream message;
    const bool two_to_one = aspect >= 1.9 && aspect <= 2.1;
    message << name << ": " << world_rgb.cols << " x " << world_rgb.rows
            << (two_to_one ? " px is too small for a world image (at least 4 x 2)"
                           : " is not an equirectangular (2:1) world image");
    *error = message.str();
    return false;
  }
  return true;
}

bool LoadWorldImage(const std::string& path, cv::Mat* world_rgb, std::string* error) {
  struct stat info;
  if (stat(path.c_str(), &info) != 0 || !S_ISREG(info.st_mode)) {
    // Checked here: cv::imread would also print a warning of its own on stderr.
    *error = path + ": cannot read image (missing or not a regular file)";
    return false;
  }
  if (!CheckImageFileIsWhole(path, error)) return false;
  try {
    const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
    if (bgr.empty()) {
      *error = path + ": cannot read image (missing, unreadable or not an image)";
      return false;
    }
    if (!CheckWorldImage(bgr, path, error)) return false;
    cv::cvtColor(bgr, *world_rgb, cv::COLOR_BGR2RGB);
    return true;
  } catch (const cv::Exception& e) {
    *error = path + ": cannot read image: " + e.what();
    return false;
  }
}

bool RenderCameraFrames(const cv::Mat& world_rgb, const Trajectory& trajectory,
                        const RenderOptions& options, CameraRecording* camera,
                        RenderReport* report, std::string* error) {
  try {
    return RenderImpl(world_rgb, trajectory, options, camera, report, error);
  } catch (const cv::Exception& e) {
    *error = std::string("OpenCV error while rendering: ") + e.what();
  } catch (const std::bad_alloc&) {
    *error = "out of memory while rendering (too many frames: lower rate_hz)";
  }
  return false;
}

}  // namespace orientrack::camera
