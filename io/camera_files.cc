#include "io/camera_files.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/camera_frames.h"
#include "core/image_file.h"
#include "io/camera_video.h"
#include "io/load.h"
#include "io/parse_number.h"
#include "io/pickle.h"

namespace orientrack {
namespace {

bool IsDirectory(const std::string& path) {
  struct stat info;
  return stat(path.c_str(), &info) == 0 && S_ISDIR(info.st_mode);
}

std::string JoinPath(const std::string& folder, const std::string& name) {
  if (!folder.empty() && folder.back() == '/') return folder + name;
  return folder + "/" + name;
}

std::string Trim(const std::string& text) {
  const size_t begin = text.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return "";
  const size_t end = text.find_last_not_of(" \t\r");
  return text.substr(begin, end - begin + 1);
}

// A camera folder's list of frames: timestamps.csv (header `frame,t`: a file name or frame
// number, seconds; '#' lines skipped) or, asl, the ASL layout's data.csv (header
// `#timestamp [ns],filename`: integer nanoseconds, a file name in data/).
bool ReadFrameList(const std::string& path, bool asl, std::vector<std::string>* names,
                   std::vector<double>* timestamps_s, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = path + (asl ? std::string(": cannot open")
                         : ": cannot open (a camera folder needs timestamps.csv with header "
                           "frame,t, or the ASL layout's data.csv and data/)");
    return false;
  }
  const std::string header = asl ? "#timestamp [ns],filename" : "frame,t";
  const std::string t_field = asl ? "timestamp [ns]" : "t";
  const std::string name_field = asl ? "filename" : "frame";
  std::string line;
  int line_number = 0;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || (trimmed[0] == '#' && (header_seen || !asl))) continue;
    const std::string where = path + ": line " + std::to_string(line_number);
    if (!header_seen) {
      std::string compact;  // the ASL header's spaces are optional
      for (const char c : trimmed) {
        if (!asl || c != ' ') compact += c;
      }
      std::string expected = header;
      if (asl) expected.erase(std::remove(expected.begin(), expected.end(), ' '), expected.end());
      if (compact != expected) {
        *error = where + ": expected " + (asl ? "the ASL header '" : "header '") + header +
                 "', got '" + trimmed + "'";
        return false;
      }
      header_seen = true;
      continue;
    }
    const size_t comma = trimmed.find(',');
    if (comma == std::string::npos || trimmed.find(',', comma + 1) != std::string::npos) {
      *error = where + ": expected 2 columns";
      return false;
    }
    const std::string name = Trim(trimmed.substr(asl ? comma + 1 : 0, asl ? std::string::npos : comma));
    const std::string t_text = Trim(trimmed.substr(asl ? 0 : comma + 1, asl ? comma : std::string::npos));
    double t_s = 0.0;
    if (asl ? !ParseNanosecondsAsSeconds(t_text, &t_s)
            : ParseDouble(t_text, &t_s) != NumberParse::kOk) {
      *error = where + ": field '" + t_field + "': '" + t_text + "' is not " +
               (asl ? "integer nanoseconds" : "a finite number");
      return false;
    }
    if (name.empty() || (asl && (name.find("..") != std::string::npos || name[0] == '/'))) {
      *error = where + ": field '" + name_field + "': '" + name + "' is " +
               (asl ? "not a file name inside data/" : "empty");
      return false;
    }
    if (!timestamps_s->empty() && !(t_s > timestamps_s->back())) {
      char text[96];
      std::snprintf(text, sizeof(text), "%.9f s is not after the previous frame's %.9f s", t_s,
                    timestamps_s->back());
      *error = where + ": field '" + t_field + "': " + text +
               " (frames in time order, each once)";
      return false;
    }
    names->push_back(asl ? "data/" + name : name);
    timestamps_s->push_back(t_s);
  }
  if (!header_seen) {
    *error = path + ": empty (expected " + (asl ? "the ASL header '" : "header '") + header + "')";
    return false;
  }
  return true;
}

bool IsFile(const std::string& path) {
  struct stat info;
  return stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode);
}

std::string FrameFileName(int64_t k) {
  char name[32];
  std::snprintf(name, sizeof(name), "frame_%06lld.png", static_cast<long long>(k));
  return name;
}

// A video's frame list: `frame,t` with frame k on row k (frame numbers from 0, in order).
bool ReadVideoTimestamps(const std::string& csv_path, std::vector<double>* timestamps_s,
                         std::string* error) {
  if (!IsFile(csv_path)) {
    *error = csv_path + ": cannot open the video's timestamps (missing or not a regular file)";
    return false;
  }
  std::vector<std::string> names;
  if (!ReadFrameList(csv_path, /*asl=*/false, &names, timestamps_s, error)) return false;
  for (size_t k = 0; k < names.size(); ++k) {
    if (names[k] != std::to_string(k)) {
      *error = csv_path + ": row " + std::to_string(k + 1) + ": field 'frame': '" + names[k] +
               "', expected " + std::to_string(k) + " (a video's frames are listed in order, " +
               "every frame, numbered from 0)";
      return false;
    }
  }
  return true;
}

bool ReadCameraFolder(const std::string& folder, const std::string& timestamps_path,
                      CameraRecording* camera, std::string* error) {
  std::vector<std::string> names;
  std::vector<double> timestamps_s;
  std::string csv_path = timestamps_path.empty() ? JoinPath(folder, "timestamps.csv")
                                                 : timestamps_path;
  if (!timestamps_path.empty()) {
    if (!ReadFrameList(csv_path, /*asl=*/false, &names, &timestamps_s, error)) return false;
  } else if (!IsFile(csv_path) && IsFile(JoinPath(folder, "data.csv"))) {  // the ASL layout
    csv_path = JoinPath(folder, "data.csv");
    if (!ReadFrameList(csv_path, /*asl=*/true, &names, &timestamps_s, error)) return false;
  } else if (!ReadFrameList(csv_path, /*asl=*/false, &names, &timestamps_s, error)) {
    return false;
  }
  if (names.empty()) {
    *error = csv_path + ": no frames listed (empty recording)";
    return false;
  }
  int rows = 0, cols = 0;
  std::vector<uint8_t*> destination(1);
  for (size_t k = 0; k < names.size(); ++k) {
    std::string name = names[k];
    if (name.find_first_not_of("0123456789") == std::string::npos) {  // a bare frame number
      errno = 0;
      const long long number = std::strtoll(name.c_str(), nullptr, 10);
      if (errno == ERANGE) {
        *error = csv_path + ": frame " + std::to_string(k) + ": frame number '" + name +
                 "' is out of range";
        return false;
      }
      name = FrameFileName(number);
    }
    const std::string image_path = JoinPath(folder, name);
    struct stat info;
    if (stat(image_path.c_str(), &info) != 0 || !S_ISREG(info.st_mode)) {
      // Checked here: cv::imread would also print a warning of its own on stderr.
      *error = image_path + ": cannot read image (missing or not a regular file; listed in " +
               csv_path + ")";
      return false;
    }
    if (!CheckImageFileIsWhole(image_path, error)) {
      *error += " (listed in " + csv_path + ")";
      return false;
    }
    cv::Mat bgr;
    try {
      bgr = cv::imread(image_path, cv::IMREAD_COLOR);
    } catch (const cv::Exception& e) {
      *error = image_path + ": cannot read image: " + e.what();
      return false;
    }
    if (bgr.empty()) {
      *error = image_path + ": cannot read image (missing or not an image)";
      return false;
    }
    if (k == 0) {
      rows = bgr.rows;
      cols = bgr.cols;
      *camera = MakeCameraRecording(rows, cols, static_cast<int64_t>(names.size()));
    } else if (bgr.rows != rows || bgr.cols != cols) {
      std::ostringstream message;
      message << image_path << ": frame size " << bgr.rows << " x " << bgr.cols
              << " differs from the first frame's " << rows << " x " << cols;
      *error = message.str();
      return false;
    }
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    if (!rgb.isContinuous()) rgb = rgb.clone();
    StoreFrames({rgb.ptr<uint8_t>()}, static_cast<int64_t>(k), 0, rows, &camera->frames);
  }
  camera->timestamp_s = timestamps_s;
  camera->source = folder;
  return true;
}

}  // namespace

bool LoadCameraFrames(const std::string& path, CameraRecording* camera, std::string* error) {
  return LoadCameraFrames(path, "", camera, error);
}

bool LoadCameraFrames(const std::string& path, const std::string& timestamps_path,
                      CameraRecording* camera, std::string* error) {
  if (IsDirectory(path)) return ReadCameraFolder(path, timestamps_path, camera, error);
  if (!timestamps_path.empty()) {
    const std::string extension = FileExtension(path);
    if (extension == ".p" || extension == ".pkl" || extension == ".pickle") {
      *error = path + ": a camN.p pickle holds its own timestamps ('ts'); --cam_timestamps is for "
               "a video or a folder of images";
      return false;
    }
    std::vector<double> timestamps_s;
    if (!ReadVideoTimestamps(timestamps_path, &timestamps_s, error)) return false;
    return OpenCameraVideo(path, timestamps_s, timestamps_path, camera, error);
  }
  if (HasVideoExtension(path)) {
    *error = path + ": a video needs its frames' timestamps (--cam_timestamps=FILE, header " +
             "frame,t: frame 0, 1, ... and seconds)";
    return false;
  }
  return LoadCameraPickle(path, camera, error);
}

bool WriteCameraPickle(const std::string& path, const CameraRecording& camera,
                       std::string* error) {
  ArrayDict arrays;
  if (camera.decoder != nullptr) {  // a video: its pixels decoded first
    CameraRecording decoded = camera;
    if (!DecodeAllFrames(&decoded, error)) return false;
    return WriteCameraPickle(path, decoded, error);
  }
  arrays["cam"] = camera.frames;
  NdArray ts;
  ts.dtype = DType::kFloat64;
  ts.shape = {1, static_cast<int64_t>(camera.timestamp_s.size())};
  ts.bytes.resize(camera.timestamp_s.size() * sizeof(double));
  if (!camera.timestamp_s.empty()) {
    std::memcpy(ts.bytes.data(), camera.timestamp_s.data(), ts.bytes.size());
  }
  arrays["ts"] = std::move(ts);
  return WritePickleProtocol4(path, arrays, error);
}

bool WriteCameraFolder(const std::string& folder, const CameraRecording& camera,
                       std::string* error) {
  if (!IsDirectory(folder) && mkdir(folder.c_str(), 0755) != 0) {
    *error = folder + ": cannot create folder: " + std::strerror(errno);
    return false;
  }
  const int rows = static_cast<int>(camera.frames.shape[0]);
  const int cols = static_cast<int>(camera.frames.shape[1]);
  cv::Mat bgr;
  std::ostringstream csv;
  csv << "frame,t\n";
  auto write_frame = [&](int64_t k, const uint8_t* rgb, std::string* frame_error) {
    cv::cvtColor(cv::Mat(rows, cols, CV_8UC3, const_cast<uint8_t*>(rgb)), bgr, cv::COLOR_RGB2BGR);
    std::vector<uint8_t> png;
    try {
      if (!cv::imencode(".png", bgr, png)) {
        *frame_error = folder + ": cannot encode frame " + std::to_string(k) + " as PNG";
        return false;
      }
    } catch (const cv::Exception& e) {
      *frame_error = folder + ": cannot encode frame " + std::to_string(k) + ": " + e.what();
      return false;
    }
    const std::string name = FrameFileName(k);
    if (!WriteFileAtomically(JoinPath(folder, name), std::string(png.begin(), png.end()),
                             frame_error)) {
      return false;
    }
    char t_text[64];
    std::snprintf(t_text, sizeof(t_text), "%.9f", camera.timestamp_s[k]);
    csv << name << "," << t_text << "\n";
    return true;
  };
  return VisitFrames(camera, write_frame, error) &&
         WriteFileAtomically(JoinPath(folder, "timestamps.csv"), csv.str(), error);
}

}  // namespace orientrack
