#include "camera/recording_checks.h"

#include <cmath>
#include <sstream>

namespace orientrack::camera {

bool ValidateCameraRecording(const CameraRecording& camera, const CameraModel& model,
                             std::string* error) {
  const NdArray& frames = camera.frames;
  const std::string& name = camera.source.empty() ? std::string("camera") : camera.source;
  if (frames.dtype != DType::kUint8) {
    *error = name + ": key 'cam': expected uint8 frames, got dtype " + DTypeName(frames.dtype);
    return false;
  }
  if (frames.Rank() != 4 || frames.shape[0] != model.rows() || frames.shape[1] != model.cols() ||
      frames.shape[2] != 3) {
    std::ostringstream message;
    message << name << ": key 'cam': expected frames of " << model.rows() << " x " << model.cols()
            << " x 3 (rows, cols, RGB, K) for the camera model, got shape "
            << frames.ShapeString();
    *error = message.str();
    return false;
  }
  if (frames.shape[3] == 0) {
    *error = name + ": key 'cam': the recording has no frames";
    return false;
  }
  if (camera.decoder == nullptr &&  // a video's pixels stay in its file
      static_cast<int64_t>(frames.bytes.size()) != frames.NumElements()) {
    *error = name + ": key 'cam': data size does not match shape " + frames.ShapeString();
    return false;
  }
  if (static_cast<int64_t>(camera.timestamp_s.size()) != frames.shape[3]) {
    std::ostringstream message;
    message << name << ": key 'ts': " << camera.timestamp_s.size() << " timestamps for "
            << frames.shape[3] << " frames";
    *error = message.str();
    return false;
  }
  for (size_t k = 0; k < camera.timestamp_s.size(); ++k) {
    if (!std::isfinite(camera.timestamp_s[k])) {
      *error = name + ": key 'ts': timestamp " + std::to_string(k) + " is not finite";
      return false;
    }
    // As a frame list's (io/camera_files.h): in order, each frame once.
    if (k > 0 && !(camera.timestamp_s[k] > camera.timestamp_s[k - 1])) {
      std::ostringstream message;
      message.precision(9);
      message << name << ": key 'ts': timestamp " << k << " (" << camera.timestamp_s[k]
              << " s) is not after the previous frame's (" << camera.timestamp_s[k - 1] << " s)";
      *error = message.str();
      return false;
    }
  }
  return true;
}

bool CameraModelForRecording(const CameraRecording& camera, const CameraModelOptions& options,
                             const CameraCalibration* calibration, CameraModelOptions* model,
                             std::string* error) {
  const NdArray& frames = camera.frames;
  const bool shaped = frames.Rank() == 4 && frames.shape[2] == 3;
  if (calibration != nullptr) {
    *model = calibration->model;
    if (shaped && (frames.shape[0] != model->rows || frames.shape[1] != model->cols)) {
      std::ostringstream message;
      message << (camera.source.empty() ? std::string("camera") : camera.source) << ": frames are "
              << frames.shape[0] << " x " << frames.shape[1] << " (rows x cols) but "
              << calibration->file << "'s resolution is " << model->rows << " x " << model->cols;
      *error = message.str();
      return false;
    }
    return true;
  }
  *model = options;
  if (shaped && (frames.shape[0] < kMinImageSize || frames.shape[1] < kMinImageSize ||
                 frames.shape[0] > kMaxImageSize || frames.shape[1] > kMaxImageSize)) {
    std::ostringstream message;
    message << (camera.source.empty() ? std::string("camera") : camera.source)
            << ": key 'cam': frames of " << frames.shape[0] << " x " << frames.shape[1]
            << " (rows x cols): a camera image has " << kMinImageSize << " to " << kMaxImageSize
            << " pixels each way";
    *error = message.str();
    return false;
  }
  if (shaped) {
    model->rows = static_cast<int>(frames.shape[0]);
    model->cols = static_cast<int>(frames.shape[1]);
  }
  return model->IsValid(error);
}

}  // namespace orientrack::camera
