#include "stitch/stitcher.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <new>
#include <sstream>
#include <thread>
#include <utility>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "camera/recording_checks.h"
#include "core/atomic_file.h"
#include "core/camera_frames.h"
#include "core/option_error.h"
#include "core/units.h"
#include "stitch/multiband.h"
#include "stitch/warp.h"

namespace orientrack::stitch {
namespace {

constexpr int kRowInterleave = 4;  // rows per thread stripe: threads never write the same row
constexpr int kAccumulateBandRows = 16;  // the same for kAverage / kFeather
constexpr size_t kMaxSkippedListed = 1000;

bool OptionFail(const std::string& field, double value, const char* rule, std::string* error) {
  return FailOption("StitchOptions", field, value, rule, error);
}

// Runs fn(stripe) for stripe in [0, num_stripes) on OpenCV's thread pool (the caller's thread
// among them); stripes must not depend on each other, since fewer pool threads than stripes run
// them one after another.
template <typename Fn>
void RunParallel(int num_stripes, const Fn& fn) {
  cv::parallel_for_(
      cv::Range(0, num_stripes),
      [&fn](const cv::Range& range) {
        for (int stripe = range.start; stripe < range.end; ++stripe) fn(stripe);
      },
      num_stripes);
}

// A zero-filled float array straight from the kernel: no memset, and on Linux transparent huge
// pages where the system allows them (the first touch of a 30 MB panorama then costs ~15 page
// faults instead of ~7000). Throws std::bad_alloc when the memory is not there.
class ZeroedFloats {
 public:
  ZeroedFloats() = default;
  explicit ZeroedFloats(size_t size) : bytes_(size * sizeof(float)) {
    if (bytes_ == 0) return;
#if defined(__linux__)
    void* memory =
        mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (memory == MAP_FAILED) throw std::bad_alloc();
#if defined(MADV_HUGEPAGE)
    madvise(memory, bytes_, MADV_HUGEPAGE);  // advice only: fine if refused
#endif
    data_ = static_cast<float*>(memory);
#else
    data_ = static_cast<float*>(std::calloc(size, sizeof(float)));
    if (data_ == nullptr) throw std::bad_alloc();
#endif
  }
  ZeroedFloats(const ZeroedFloats&) = delete;
  ZeroedFloats& operator=(const ZeroedFloats&) = delete;
  ZeroedFloats& operator=(ZeroedFloats&& other) noexcept {
    std::swap(data_, other.data_);
    std::swap(bytes_, other.bytes_);
    return *this;
  }
  ~ZeroedFloats() {
    if (data_ == nullptr) return;
#if defined(__linux__)
    munmap(data_, bytes_);
#else
    std::free(data_);
#endif
  }
  float* data() { return data_; }

 private:
  float* data_ = nullptr;
  size_t bytes_ = 0;
};

bool OwnsRow(int v, int thread, int num_threads) {
  return (v / kRowInterleave) % num_threads == thread;
}

// sum/weight accumulation for kAverage and kFeather: buffer of (r, g, b, w) floats per pixel.
void AccumulateFrames(const camera::CameraModel& camera, const PanoramaGeometry& geometry,
                      const std::vector<detail::FrameWarp>& warps, bool feather, int thread,
                      int num_threads, float* accumulator) {
  detail::RowSamples samples;
  const int rows = camera.rows(), cols = camera.cols(), width = geometry.width_px();
  const int height = geometry.height_px();
  // Band by band, every frame of the batch: consecutive frames overlap, so a band's
  // accumulator rows stay in cache while the batch is summed into them.
  for (int band = thread * kAccumulateBandRows; band < height;
       band += kAccumulateBandRows * num_threads) {
    for (const detail::FrameWarp& warp : warps) {
      const detail::Footprint& footprint = warp.footprint;
      const int v_end = std::min(footprint.row_end, band + kAccumulateBandRows);
      for (int v = std::max(footprint.row_begin, band); v < v_end; ++v) {
        float* row_accumulator = accumulator + static_cast<int64_t>(v) * width * 4;
        detail::ForEachSegment(footprint, width, [&](int begin, int end, int /*shift*/) {
          detail::MapRowSegmentFast(camera, geometry, warp, v, begin, end, &samples);
          detail::AccumulateRowSamples(warp.rgb, rows, cols, samples, feather, row_accumulator);
        });
      }
    }
  }
}

// One frame warped into its (padded, aligned) box for the multiband blender: CV_32FC3 colour and
// CV_32F feathered weight (0 outside the frame), marked in the coverage map. Outside the frame
// the box holds the frame's edge extended, so that the pyramids see no artificial black border.
void WarpFrameToImage(const camera::CameraModel& camera, const PanoramaGeometry& geometry,
                      const detail::FrameWarp& warp, int thread, int num_threads, cv::Mat* image,
                      cv::Mat* weight, uint8_t* coverage) {
  detail::RowSamples samples;
  const int rows = camera.rows(), cols = camera.cols(), width = geometry.width_px();
  const detail::Footprint& footprint = warp.footprint;
  for (int v = footprint.row_begin; v < footprint.row_end; ++v) {
    if (!OwnsRow(v, thread, num_threads)) continue;
    cv::Vec3f* image_row = image->ptr<cv::Vec3f>(v - footprint.row_begin);
    float* weight_row = weight->ptr<float>(v - footprint.row_begin);
    detail::ForEachSegment(footprint, width, [&](int begin, int end, int shift) {
      detail::MapRowSegmentFast(camera, geometry, warp, v, begin, end, &samples,
                                /*keep_outside=*/true);
      for (int i = 0; i < samples.count; ++i) {
        float rgb[3];
        detail::SampleBilinear(warp.rgb, rows, cols, samples.row[i], samples.col[i], rgb);
        const int x = samples.index[i] + shift - footprint.col_begin;
        image_row[x] = cv::Vec3f(rgb[0], rgb[1], rgb[2]);
        if (samples.inside[i]) {
          weight_row[x] = detail::FeatherWeight(rows, cols, samples.row[i], samples.col[i]);
          coverage[static_cast<int64_t>(v) * width + samples.index[i]] = 1;
        }
      }
    });
  }
}

// The footprint grown by a margin for the pyramid and aligned to the blender's grid.
detail::Footprint MultiBandBox(const detail::Footprint& footprint, int alignment, int width,
                               int height) {
  const int gap = 2 * alignment;
  auto floor_to = [alignment](int x) { return x >= 0 ? x / alignment * alignment
                                                     : -((-x + alignment - 1) / alignment) * alignment; };
  auto ceil_to = [&](int x) { return -floor_to(-x); };
  detail::Footprint box;
  box.row_begin = std::max(0, floor_to(footprint.row_begin - gap));
  box.row_end = std::min(height, ceil_to(footprint.row_end + gap));
  box.col_begin = floor_to(footprint.col_begin - gap);
  box.col_end = ceil_to(footprint.col_end + gap);
  if (box.col_end - box.col_begin >= width) {
    box.col_begin = 0;
    box.col_end = width;
  }
  return box;
}

bool StitchImpl(const CameraRecording& camera_recording, const Trajectory& trajectory,
                const StitchOptions& options, cv::Mat* panorama_rgba, StitchReport* report,
                std::string* error) {
  const auto start = std::chrono::steady_clock::now();
  if (!options.IsValid(error)) return false;
  const camera::CameraModel camera(options.camera);
  if (!camera::ValidateCameraRecording(camera_recording, camera, error)) return false;
  const PanoramaGeometry geometry(options.projection, options.width_px,
                                  options.cylindrical_max_elevation_deg * kDegToRad);
  const int width = geometry.width_px(), height = geometry.height_px();
  const int rows = camera.rows(), cols = camera.cols();
  int num_threads = options.num_threads;
  if (num_threads <= 0) num_threads = static_cast<int>(std::thread::hardware_concurrency());
  num_threads = std::clamp(num_threads, 1, 64);

  *report = StitchReport();
  report->width_px = width;
  report->height_px = height;
  const int64_t num_frames = camera_recording.NumFrames();
  report->frames = num_frames;
  std::vector<Eigen::Quaterniond, Eigen::aligned_allocator<Eigen::Quaterniond>> q_world_body(
      num_frames);
  std::vector<uint8_t> usable(num_frames, 0);
  std::vector<uint8_t> excluded(num_frames, 0);
  for (const int64_t k : options.excluded_frames) {
    if (k < 0 || k >= num_frames) {
      *error = camera_recording.source + ": StitchOptions::excluded_frames names frame " +
               std::to_string(k) + ", but the recording has " + std::to_string(num_frames) +
               " frames";
      return false;
    }
    excluded[k] = 1;
  }
  for (int64_t k = 0; k < num_frames; ++k) {
    if (excluded[k]) {
      ++report->frames_excluded;
    } else if (trajectory.Interpolate(camera_recording.timestamp_s[k], &q_world_body[k])) {
      usable[k] = 1;
      ++report->frames_used;
    } else {
      ++report->frames_skipped;
      if (report->skipped_frames.size() < kMaxSkippedListed) report->skipped_frames.push_back(k);
    }
  }
  if (report->frames_excluded == num_frames) {
    *error = camera_recording.source + ": all " + std::to_string(num_frames) +
             " frames are excluded (StitchOptions::excluded_frames)";
    return false;
  }
  if (report->frames_used == 0) {
    std::ostringstream message;
    message << camera_recording.source << ": none of the " << num_frames - report->frames_excluded
            << " frames " << (report->frames_excluded > 0 ? "not excluded " : "")
            << "lies within the trajectory";
    if (trajectory.size() > 0) {
      message.precision(15);
      message << " (" << trajectory.timestamp_s.front() << " s to "
              << trajectory.timestamp_s.back() << " s)";
    } else {
      message << " (the trajectory is empty)";
    }
    *error = message.str();
    return false;
  }

  const bool multiband = options.blend == BlendMode::kMultiband;
  ZeroedFloats accumulator;
  std::vector<uint8_t> coverage;
  std::unique_ptr<detail::CyclicMultiBandBlender> blender;
  if (multiband) {
    coverage.assign(static_cast<size_t>(width) * height, 0);
    blender = std::make_unique<detail::CyclicMultiBandBlender>(width, height,
                                                               options.multiband_num_bands);
  } else {
    accumulator = ZeroedFloats(static_cast<size_t>(width) * height * 4);
  }

  const int batch = options.frames_per_batch;
  const size_t frame_bytes = static_cast<size_t>(rows) * cols * 3;
  // Padded: the bilinear sampler reads 4 bytes per 3-byte pixel.
  std::vector<std::vector<uint8_t>> buffers(batch, std::vector<uint8_t>(frame_bytes + 16));
  for (int64_t first = 0; first < num_frames; first += batch) {
    if (IsCancelled(options.cancelled)) {
      *error = "interrupted";
      return false;
    }
    const int count = static_cast<int>(std::min<int64_t>(batch, num_frames - first));
    std::vector<uint8_t*> destinations(count);
    for (int j = 0; j < count; ++j) destinations[j] = buffers[j].data();
    std::vector<detail::FrameWarp> batch_warps(count);
    // A video decodes forward, one reader: the batch first. In memory: a band of rows per thread.
    const bool decoded = camera_recording.decoder != nullptr;
    if (decoded && !ReadFrames(camera_recording, first, destinations, error)) return false;
    RunParallel(num_threads, [&](int t) {
      const int row_begin = rows * t / num_threads, row_end = rows * (t + 1) / num_threads;
      if (!decoded) {
        ExtractFrames(camera_recording.frames, first, destinations, row_begin, row_end);
      }
      for (int j = t; j < count; j += num_threads) {
        if (usable[first + j]) {
          batch_warps[j] =
              detail::MakeFrameWarp(q_world_body[first + j], destinations[j], camera, geometry);
        }
      }
    });
    std::vector<detail::FrameWarp> warps;
    for (int j = 0; j < count; ++j) {
      if (usable[first + j]) warps.push_back(batch_warps[j]);
    }
    if (!multiband) {
      RunParallel(num_threads, [&](int t) {
        AccumulateFrames(camera, geometry, warps, options.blend == BlendMode::kFeather, t,
                         num_threads, accumulator.data());
      });
    } else {
      for (detail::FrameWarp warp : warps) {
        if (warp.footprint.empty()) continue;
        warp.footprint = MultiBandBox(warp.footprint, blender->alignment(), width, height);
        const int box_rows = warp.footprint.row_end - warp.footprint.row_begin;
        const int box_cols = warp.footprint.col_end - warp.footprint.col_begin;
        cv::Mat image(box_rows, box_cols, CV_32FC3, cv::Scalar::all(0));
        cv::Mat weight(box_rows, box_cols, CV_32F, cv::Scalar::all(0));
        RunParallel(num_threads, [&](int t) {
          WarpFrameToImage(camera, geometry, warp, t, num_threads, &image, &weight,
                           coverage.data());
        });
        blender->Feed(image, weight, warp.footprint.col_begin, warp.footprint.row_begin);
      }
    }
    if (options.progress) options.progress(first + count, num_frames);
  }

  cv::Mat rgba(height, width, CV_8UC4);
  int64_t covered = 0;
  if (!multiband) {
    std::vector<int64_t> covered_by_thread(num_threads, 0);
    RunParallel(num_threads, [&](int t) {
      for (int v = height * t / num_threads; v < height * (t + 1) / num_threads; ++v) {
        const float* in = accumulator.data() + static_cast<int64_t>(v) * width * 4;
        cv::Vec4b* out = rgba.ptr<cv::Vec4b>(v);
        for (int u = 0; u < width; ++u, in += 4) {
          if (in[3] > 0.0f) {
            const float inv = 1.0f / in[3];
            out[u] = cv::Vec4b(cv::saturate_cast<uint8_t>(in[0] * inv),
                               cv::saturate_cast<uint8_t>(in[1] * inv),
                               cv::saturate_cast<uint8_t>(in[2] * inv), 255);
            ++covered_by_thread[t];
          } else {
            out[u] = cv::Vec4b(0, 0, 0, 0);
          }
        }
      }
    });
    for (const int64_t n : covered_by_thread) covered += n;
  } else {
    const cv::Mat rgb_float = blender->Blend();
    cv::Mat rgb;
    rgb_float.convertTo(rgb, CV_8UC3);
    for (int v = 0; v < height; ++v) {
      const cv::Vec3b* in = rgb.ptr<cv::Vec3b>(v);
      const uint8_t* covered_row = coverage.data() + static_cast<int64_t>(v) * width;
      cv::Vec4b* out = rgba.ptr<cv::Vec4b>(v);
      for (int u = 0; u < width; ++u) {
        if (covered_row[u]) {
          out[u] = cv::Vec4b(in[u][0], in[u][1], in[u][2], 255);
          ++covered;
        } else {
          out[u] = cv::Vec4b(0, 0, 0, 0);
        }
      }
    }
  }
  *panorama_rgba = rgba;
  report->megapixels = static_cast<double>(report->frames_used) * rows * cols * 1e-6;
  report->covered_fraction = static_cast<double>(covered) / (static_cast<double>(width) * height);
  report->stitch_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return true;
}

}  // namespace

const char* BlendModeName(BlendMode mode) {
  switch (mode) {
    case BlendMode::kAverage: return "average";
    case BlendMode::kFeather: return "feather";
    case BlendMode::kMultiband: return "multiband";
  }
  return "unknown";
}

bool ParseBlendMode(const std::string& name, BlendMode* mode) {
  if (name == "average") {
    *mode = BlendMode::kAverage;
  } else if (name == "feather") {
    *mode = BlendMode::kFeather;
  } else if (name == "multiband") {
    *mode = BlendMode::kMultiband;
  } else {
    return false;
  }
  return true;
}

bool StitchOptions::IsValid(std::string* error) const {
  std::string camera_error;
  if (!camera.IsValid(&camera_error)) {
    *error = "StitchOptions::camera: " + camera_error;
    return false;
  }
  if (width_px < 8 || width_px > 65536 || width_px % 2 != 0) {
    return OptionFail("width_px", width_px, "must be even and in [8, 65536]", error);
  }
  if (!(cylindrical_max_elevation_deg > 0.0 && cylindrical_max_elevation_deg <= 89.0)) {
    return OptionFail("cylindrical_max_elevation_deg", cylindrical_max_elevation_deg,
                      "must be in (0, 89]", error);
  }
  if (multiband_num_bands < 1 || multiband_num_bands > 10) {
    return OptionFail("multiband_num_bands", multiband_num_bands, "must be in [1, 10]", error);
  }
  if (num_threads < 0 || num_threads > 64) {
    return OptionFail("num_threads", num_threads, "must be in [0, 64] (0: all cores)", error);
  }
  if (frames_per_batch < 1 || frames_per_batch > 256) {
    return OptionFail("frames_per_batch", frames_per_batch, "must be in [1, 256]", error);
  }
  return true;
}

bool StitchPanorama(const CameraRecording& camera, const Trajectory& trajectory,
                    const StitchOptions& options, cv::Mat* panorama_rgba, StitchReport* report,
                    std::string* error) {
  try {
    return StitchImpl(camera, trajectory, options, panorama_rgba, report, error);
  } catch (const cv::Exception& e) {
    *error = std::string("OpenCV error while stitching: ") + e.what();
  } catch (const std::bad_alloc&) {
    *error = "out of memory while stitching (try a smaller --width_px)";
  }
  return false;
}

bool EncodePanoramaPng(const cv::Mat& panorama_rgba, std::string* png, std::string* error) {
  try {
    if (panorama_rgba.empty() || panorama_rgba.type() != CV_8UC4) {
      *error = "panorama: expected a non-empty 8-bit RGBA image";
      return false;
    }
    cv::Mat bgra;
    cv::cvtColor(panorama_rgba, bgra, cv::COLOR_RGBA2BGRA);
    std::vector<uint8_t> buffer;
    if (!cv::imencode(".png", bgra, buffer)) {
      *error = "panorama: PNG encoding failed";
      return false;
    }
    png->assign(buffer.begin(), buffer.end());
    return true;
  } catch (const cv::Exception& e) {
    *error = std::string("panorama: PNG encoding failed: ") + e.what();
    return false;
  }
}

bool WritePanoramaPng(const std::string& path, const cv::Mat& panorama_rgba, std::string* error) {
  std::string png;
  if (!EncodePanoramaPng(panorama_rgba, &png, error)) {
    *error = path + ": " + *error;
    return false;
  }
  return WriteFileAtomically(path, png, error);
}

}  // namespace orientrack::stitch
