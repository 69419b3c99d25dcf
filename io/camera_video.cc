#include "io/camera_video.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <memory>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <opencv2/videoio/registry.hpp>

#include "core/atomic_file.h"
#include "core/camera_frames.h"

namespace orientrack {
namespace {

// OpenCV's video back ends (and FFmpeg under them) print warnings of their own for files they
// cannot read, several lines each; the error message says it once. Standard error goes to
// /dev/null while a video is opened or decoded (one reader at a time: FrameDecoder).
class QuietVideoIo {
 public:
  QuietVideoIo() : level_(cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT)) {
    std::fflush(stderr);
    saved_ = dup(STDERR_FILENO);
    const int null = open("/dev/null", O_WRONLY);
    if (saved_ >= 0 && null >= 0) dup2(null, STDERR_FILENO);
    if (null >= 0) close(null);
  }
  ~QuietVideoIo() {
    std::fflush(stderr);
    if (saved_ >= 0) {
      dup2(saved_, STDERR_FILENO);
      close(saved_);
    }
    cv::utils::logging::setLogLevel(level_);
  }
  QuietVideoIo(const QuietVideoIo&) = delete;
  QuietVideoIo& operator=(const QuietVideoIo&) = delete;

 private:
  cv::utils::logging::LogLevel level_;
  int saved_ = -1;
};

// FFmpeg reads what a robot's camera writes; OpenCV's other back ends (GStreamer) are tried only
// where it is missing.
bool OpenVideo(const std::string& path, cv::VideoCapture* capture) {
  const int api = cv::videoio_registry::hasBackend(cv::CAP_FFMPEG) ? cv::CAP_FFMPEG : cv::CAP_ANY;
  return capture->open(path, api);
}

// Decodes forward from the file; an earlier frame reopens it.
class VideoDecoder : public FrameDecoder {
 public:
  VideoDecoder(std::string path, int rows, int cols, int64_t num_frames, bool count_known,
               std::string timestamps_source)
      : path_(std::move(path)),
        rows_(rows),
        cols_(cols),
        num_frames_(num_frames),
        count_known_(count_known),
        timestamps_source_(std::move(timestamps_source)) {}

  bool Decode(int64_t first, const std::vector<uint8_t*>& dst, std::string* error) override {
    const int64_t count = static_cast<int64_t>(dst.size());
    if (first < 0 || first + count > num_frames_) {
      *error = path_ + ": frames " + std::to_string(first) + " to " +
               std::to_string(first + count - 1) + " asked of " + std::to_string(num_frames_);
      return false;
    }
    QuietVideoIo quiet;
    if (!capture_.isOpened() || first < next_) {
      capture_.release();
      if (!OpenVideo(path_, &capture_)) {
        *error = path_ + ": cannot open video (it could be read before)";
        return false;
      }
      next_ = 0;
    }
    for (; next_ < first; ++next_) {
      if (!capture_.grab()) return Ended(error);
    }
    for (int64_t j = 0; j < count; ++j, ++next_) {
      if (!capture_.read(bgr_) || bgr_.empty()) return Ended(error);
      if (bgr_.rows != rows_ || bgr_.cols != cols_) {
        std::ostringstream message;
        message << path_ << ": frame " << next_ << " is " << bgr_.rows << " x " << bgr_.cols
                << " (rows x cols), the first frame " << rows_ << " x " << cols_;
        *error = message.str();
        return false;
      }
      cv::Mat rgb(rows_, cols_, CV_8UC3, dst[j]);
      if (bgr_.type() == CV_8UC3) {
        cv::cvtColor(bgr_, rgb, cv::COLOR_BGR2RGB);
      } else if (bgr_.type() == CV_8UC1) {
        cv::cvtColor(bgr_, rgb, cv::COLOR_GRAY2RGB);
      } else {
        *error = path_ + ": frame " + std::to_string(next_) + ": OpenCV type " +
                 std::to_string(bgr_.type()) + ", expected 8-bit colour or grey";
        return false;
      }
    }
    // A container without a frame count: frames beyond the listed ones show at the end.
    if (!count_known_ && next_ == num_frames_ && capture_.grab()) {
      ++next_;
      *error = path_ + ": the video has more frames than the " + std::to_string(num_frames_) +
               " " + timestamps_source_ + " lists";
      return false;
    }
    return true;
  }

 private:
  bool Ended(std::string* error) {
    *error = path_ + ": the video ends after " + std::to_string(next_) + " frames but " +
             timestamps_source_ + " lists " + std::to_string(num_frames_);
    return false;
  }

  std::string path_;
  int rows_, cols_;
  int64_t num_frames_;
  bool count_known_;
  std::string timestamps_source_;
  cv::VideoCapture capture_;
  int64_t next_ = 0;  // the frame the next read returns
  cv::Mat bgr_;
};

}  // namespace

std::string FileExtension(const std::string& path) {
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || path.find('/', dot) != std::string::npos) return "";
  std::string extension = path.substr(dot);
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

std::string VideoTimestampsPath(const std::string& video_path) {
  return video_path.substr(0, video_path.size() - FileExtension(video_path).size()) + ".csv";
}

bool HasVideoExtension(const std::string& path) {
  static const char* const kExtensions[] = {".mp4", ".m4v", ".mov", ".avi", ".mkv", ".webm",
                                            ".mpg", ".mpeg", ".ts", ".ogv", ".wmv", ".flv",
                                            ".mjpeg", ".h264"};
  const std::string extension = FileExtension(path);
  return std::find(std::begin(kExtensions), std::end(kExtensions), extension) !=
         std::end(kExtensions);
}

bool OpenCameraVideo(const std::string& video_path, const std::vector<double>& timestamp_s,
                     const std::string& timestamps_source, CameraRecording* camera,
                     std::string* error) {
  struct stat info;
  if (stat(video_path.c_str(), &info) != 0 || !S_ISREG(info.st_mode)) {
    *error = video_path + ": cannot open video (missing or not a regular file)";
    return false;
  }
  if (timestamp_s.empty()) {
    *error = timestamps_source + ": no frames listed (empty recording)";
    return false;
  }
  QuietVideoIo quiet;
  cv::VideoCapture capture;
  cv::Mat first;
  try {
    if (!OpenVideo(video_path, &capture)) {
      *error = video_path + ": cannot open video (not a format OpenCV's video I/O reads)";
      return false;
    }
    if (!capture.read(first) || first.empty()) {
      *error = video_path + ": cannot decode its first frame (not a video, or no frames)";
      return false;
    }
  } catch (const cv::Exception& e) {
    *error = video_path + ": cannot read video: " + e.what();
    return false;
  }
  const int64_t listed = static_cast<int64_t>(timestamp_s.size());
  // The container's count (exact for MP4 and AVI indexes, an estimate for some streams): a
  // mismatch is an error before any work; decoding checks the end again.
  const double counted = capture.get(cv::CAP_PROP_FRAME_COUNT);
  if (counted > 0 && static_cast<int64_t>(counted) != listed) {
    std::ostringstream message;
    message << video_path << ": " << static_cast<int64_t>(counted) << " frames but "
            << timestamps_source << " lists " << listed << " (one row per frame, frame 0 first)";
    *error = message.str();
    return false;
  }
  *camera = CameraRecording();
  camera->frames.dtype = DType::kUint8;
  camera->frames.shape = {first.rows, first.cols, 3, listed};
  camera->decoder =
      std::make_shared<VideoDecoder>(video_path, first.rows, first.cols, listed, counted > 0,
                                     timestamps_source);
  camera->timestamp_s = timestamp_s;
  camera->source = video_path;
  return true;
}

constexpr double kJpegQuality = 95;  // Motion JPEG (.avi); FFmpeg's encoders keep their own

bool WriteCameraVideo(const std::string& path, const std::string& timestamps_path,
                      const CameraRecording& camera, std::string* error) {
  const int64_t num_frames = camera.NumFrames();
  if (num_frames < 1 || camera.timestamp_s.size() != static_cast<size_t>(num_frames)) {
    *error = path + ": no frames to write, or not one timestamp per frame";
    return false;
  }
  const std::string extension = FileExtension(path);
  int fourcc, api;
  if (extension == ".avi") {  // OpenCV's own Motion JPEG writer: no FFmpeg needed, quality set
    fourcc = cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
    api = cv::CAP_OPENCV_MJPEG;
  } else if (extension == ".mkv") {
    fourcc = cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
    api = cv::CAP_FFMPEG;
  } else if (extension == ".mp4" || extension == ".mov" || extension == ".m4v") {
    fourcc = cv::VideoWriter::fourcc('m', 'p', '4', 'v');
    api = cv::CAP_FFMPEG;
  } else {
    *error = path + ": writes .avi, .mkv, .mp4, .mov or .m4v videos, not '" + extension + "'";
    return false;
  }
  const double span_s = camera.timestamp_s.back() - camera.timestamp_s.front();
  const double fps = num_frames > 1 && span_s > 0 ? (num_frames - 1) / span_s : 10.0;
  const int rows = static_cast<int>(camera.frames.shape[0]);
  const int cols = static_cast<int>(camera.frames.shape[1]);
  // The temporary name keeps the extension: it picks the container.
  const std::string temp_path = path.substr(0, path.size() - extension.size()) + ".tmp" +
                                std::to_string(getpid()) + extension;
  {
    QuietVideoIo quiet;
    cv::VideoWriter writer;
    try {
      if (!writer.open(temp_path, api, fourcc, fps, cv::Size(cols, rows), /*isColor=*/true)) {
        std::remove(temp_path.c_str());
        *error = path + ": cannot write a video (no encoder for '" + extension + "'?)";
        return false;
      }
      writer.set(cv::VIDEOWRITER_PROP_QUALITY, kJpegQuality);
      cv::Mat bgr;
      const bool written = VisitFrames(
          camera,
          [&](int64_t, const uint8_t* rgb, std::string*) {
            cv::cvtColor(cv::Mat(rows, cols, CV_8UC3, const_cast<uint8_t*>(rgb)), bgr,
                         cv::COLOR_RGB2BGR);
            writer.write(bgr);
            return true;
          },
          error);
      if (!written) {
        std::remove(temp_path.c_str());
        return false;
      }
    } catch (const cv::Exception& e) {
      std::remove(temp_path.c_str());
      *error = path + ": cannot write video: " + e.what();
      return false;
    }
  }
  std::ostringstream csv;
  csv << "frame,t\n";
  char t_text[64];
  for (int64_t k = 0; k < num_frames; ++k) {
    std::snprintf(t_text, sizeof(t_text), "%.9f", camera.timestamp_s[k]);
    csv << k << "," << t_text << "\n";
  }
  if (!WriteFileAtomically(timestamps_path, csv.str(), error)) {
    std::remove(temp_path.c_str());
    return false;
  }
  if (std::rename(temp_path.c_str(), path.c_str()) != 0) {
    std::remove(temp_path.c_str());
    *error = path + ": cannot rename the written video into place";
    return false;
  }
  return true;
}

}  // namespace orientrack
