#include "camera/camera_calibration.h"

#include <sys/stat.h>

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <fstream>
#include <iterator>
#include <vector>

#include <Eigen/LU>
#include <yaml-cpp/yaml.h>

#include "core/nearest_rotation.h"

namespace orientrack::camera {
namespace {

// Whether `path` is a regular file; its size in *bytes.
bool IsFile(const std::string& path, int64_t* bytes = nullptr) {
  struct stat info;
  if (stat(path.c_str(), &info) != 0 || !S_ISREG(info.st_mode)) return false;
  if (bytes != nullptr) *bytes = static_cast<int64_t>(info.st_size);
  return true;
}

// Text from the file (or yaml-cpp's message about it, which can quote a raw byte of it) made fit
// for a one-line error: control and non-ASCII bytes escaped as \xNN, cut after max_chars.
std::string OneLine(const std::string& text, size_t max_chars = 200) {
  static const char kHex[] = "0123456789abcdef";
  std::string out;
  for (const char c : text) {
    if (out.size() >= max_chars) {
      out += "...";
      break;
    }
    const unsigned char byte = static_cast<unsigned char>(c);
    if (byte < 0x20 || byte >= 0x7f) {
      out += "\\x";
      out += kHex[byte >> 4];
      out += kHex[byte & 15];
    } else {
      out += c;
    }
  }
  return out;
}

std::string ParentFolder(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

// One file's keys, each failure one line naming the file and the key.
class Reader {
 public:
  Reader(std::string file, std::string prefix, std::string* error)
      : file_(std::move(file)), prefix_(std::move(prefix)), error_(error) {}

  bool Fail(const std::string& key, const std::string& what) const {
    *error_ = file_ + ": key '" + prefix_ + OneLine(key) + "': " + OneLine(what, 400);
    return false;
  }

  bool Required(const YAML::Node& node, const std::string& key, YAML::Node* value) const {
    const YAML::Node child = node[key];  // undefined (not an error yet) when missing
    if (!child.IsDefined() || child.IsNull()) return Fail(key, "missing");
    value->reset(child);
    return true;
  }

  bool Text(const YAML::Node& node, const std::string& key, std::string* value) const {
    YAML::Node child;
    if (!Required(node, key, &child)) return false;
    if (!child.IsScalar()) return Fail(key, "expected text");
    *value = child.Scalar();
    return true;
  }

  bool Number(const YAML::Node& node, const std::string& key, double* value) const {
    if (!node.IsScalar() || !YAML::convert<double>::decode(node, *value) || !std::isfinite(*value)) {
      return Fail(key, "expected a finite number, got '" + (node.IsScalar() ? node.Scalar() : "") +
                           "'");
    }
    return true;
  }

  // A flat list of between min_count and max_count numbers.
  bool Numbers(const YAML::Node& node, const std::string& key, size_t min_count,
               size_t max_count, std::vector<double>* values) const {
    if (!node.IsSequence()) return Fail(key, "expected a list of numbers");
    if (node.size() < min_count || node.size() > max_count) {
      return Fail(key, "expected " +
                           (min_count == max_count ? std::to_string(min_count)
                                                   : std::to_string(min_count) + " to " +
                                                         std::to_string(max_count)) +
                           " numbers, got " + std::to_string(node.size()));
    }
    values->resize(node.size());
    for (size_t i = 0; i < node.size(); ++i) {
      if (!Number(node[i], key, &(*values)[i])) return false;
    }
    return true;
  }

  bool Numbers(const YAML::Node& parent, const std::string& key, size_t count,
               std::vector<double>* values) const {
    YAML::Node node;
    return Required(parent, key, &node) && Numbers(node, key, count, count, values);
  }

  // The rotation of a 4 x 4 rigid transform (row-major numbers), checked to be one.
  bool Rotation(const std::vector<double>& t, const std::string& key, Eigen::Matrix3d* R) const {
    Eigen::Matrix3d m;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) m(i, j) = t[4 * i + j];
    }
    if ((m.transpose() * m - Eigen::Matrix3d::Identity()).norm() > 1e-3 || m.determinant() < 0) {
      return Fail(key, "its upper-left 3 x 3 is not a rotation");
    }
    if (std::abs(t[12]) > 1e-9 || std::abs(t[13]) > 1e-9 || std::abs(t[14]) > 1e-9 ||
        std::abs(t[15] - 1.0) > 1e-9) {
      return Fail(key, "its bottom row is not 0, 0, 0, 1 (not a rigid transform)");
    }
    *R = NearestRotation(m);
    return true;
  }

  // Pinhole intrinsics, distortion and resolution from `node` (shared by both formats).
  bool Intrinsics(const YAML::Node& node, const std::string& coefficients_key,
                  CameraModelOptions* model) const {
    std::string camera_model;
    if (!Text(node, "camera_model", &camera_model)) return false;
    if (camera_model != "pinhole") {
      return Fail("camera_model", "unknown model '" + camera_model + "' (pinhole)");
    }
    std::vector<double> intrinsics, resolution;
    if (!Numbers(node, "intrinsics", 4, &intrinsics)) return false;
    if (!Numbers(node, "resolution", 2, &resolution)) return false;
    for (const double size : resolution) {
      if (!(size >= kMinImageSize && size <= kMaxImageSize && size == std::floor(size))) {
        return Fail("resolution", "expected [width, height] in whole pixels, 16 to 100000");
      }
    }
    model->projection = CameraProjection::kPinhole;
    model->cols = static_cast<int>(resolution[0]);
    model->rows = static_cast<int>(resolution[1]);
    model->fx_px = intrinsics[0];
    model->fy_px = intrinsics[1];
    model->cx_px = intrinsics[2];
    model->cy_px = intrinsics[3];
    std::string distortion_name = "none";
    if (node["distortion_model"].IsDefined() && !Text(node, "distortion_model", &distortion_name)) {
      return false;
    }
    if (!ParseLensDistortion(distortion_name, &model->distortion)) {
      return Fail("distortion_model", "unknown model '" + distortion_name +
                                          "' (none, radtan / radial-tangential, equidistant)");
    }
    model->distortion_coefficients = {};
    const int min_count = MinDistortionCoefficients(model->distortion);
    const int max_count = MaxDistortionCoefficients(model->distortion);
    if (max_count > 0 || node[coefficients_key].IsDefined()) {
      YAML::Node coefficients;
      std::vector<double> values;
      if (!Required(node, coefficients_key, &coefficients) ||
          !Numbers(coefficients, coefficients_key, min_count, max_count, &values)) {
        return false;
      }
      for (size_t i = 0; i < values.size(); ++i) model->distortion_coefficients[i] = values[i];
    }
    std::string invalid;
    if (!model->IsValid(&invalid)) {
      // The key whose values the rule is about: the lens's coefficients, or the intrinsics.
      const bool lens = invalid.find("distortion") != std::string::npos;
      return Fail(lens ? coefficients_key : "intrinsics", invalid);
    }
    return true;
  }

 private:
  std::string file_;
  std::string prefix_;
  std::string* error_;
};

constexpr size_t kMaxCalibrationBytes = 1 << 20;
constexpr int kMaxNesting = 32;    // flow collections ([ {) inside each other
constexpr size_t kMaxIndent = 256;  // columns of block indentation

bool LoadYaml(const std::string& path, YAML::Node* root, std::string* error) {
  int64_t bytes = 0;
  if (!IsFile(path, &bytes)) {
    *error = path + ": cannot open (a camera calibration YAML file)";
    return false;
  }
  // Calibration files are a few kB. yaml-cpp parses nested collections recursively: a file of
  // deeply nested brackets or indentation is refused before it can exhaust the stack.
  if (bytes > static_cast<int64_t>(kMaxCalibrationBytes)) {
    *error = path + ": " + std::to_string(bytes) +
             " bytes: too large for a camera calibration file (at most 1 MB)";
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) {
    *error = path + ": read failed";
    return false;
  }
  int depth = 0, max_depth = 0, line = 1;
  size_t indent = 0;
  bool leading = true;  // still in the line's indentation (spaces and list dashes)
  for (const char c : text) {
    if (c == '[' || c == '{') max_depth = std::max(max_depth, ++depth);
    if (c == ']' || c == '}') depth = std::max(0, depth - 1);
    if (c == '\n') {
      ++line;
      indent = 0;
      leading = true;
    } else if (leading && (c == ' ' || c == '-')) {
      if (++indent > kMaxIndent) max_depth = kMaxNesting + 1;
    } else {
      leading = false;
    }
    if (max_depth > kMaxNesting) {
      *error = path + ":" + std::to_string(line) + ": nested too deeply for a calibration file";
      return false;
    }
  }
  try {
    *root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    *error = path + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
             ": not YAML: " + OneLine(e.msg);
    return false;
  }
  if (!root->IsMap()) {
    *error = path + ": expected a YAML mapping (ASL sensor.yaml or Kalibr camchain.yaml)";
    return false;
  }
  return true;
}

// The 4 x 4 T_BS of an ASL sensor.yaml: {rows: 4, cols: 4, data: [16 numbers]}.
bool AslTransform(const Reader& reader, const YAML::Node& root, Eigen::Matrix3d* R) {
  YAML::Node transform;
  if (!reader.Required(root, "T_BS", &transform)) return false;
  std::vector<double> data;
  if (!transform.IsMap()) return reader.Fail("T_BS", "expected {rows: 4, cols: 4, data: [...]}");
  for (const char* size : {"rows", "cols"}) {
    if (!transform[size].IsDefined()) continue;  // optional; when given, 4
    double value = 0.0;
    if (!reader.Number(transform[size], std::string("T_BS.") + size, &value)) return false;
    if (value != 4.0) {
      return reader.Fail(std::string("T_BS.") + size, "must be 4 (a 4 x 4 transform)");
    }
  }
  if (!reader.Numbers(transform, "data", 16, &data)) return false;
  return reader.Rotation(data, "T_BS", R);
}

bool ReadAsl(const std::string& path, const YAML::Node& root, CameraCalibration* calibration,
             std::string* error) {
  const Reader reader(path, "", error);
  if (root["sensor_type"].IsDefined()) {
    std::string sensor_type;
    if (!reader.Text(root, "sensor_type", &sensor_type)) return false;
    if (sensor_type != "camera") {
      return reader.Fail("sensor_type", "expected 'camera', got '" + sensor_type + "'");
    }
  }
  if (!reader.Intrinsics(root, "distortion_coefficients", &calibration->model)) return false;
  Eigen::Matrix3d R_body_opencv;
  if (!AslTransform(reader, root, &R_body_opencv)) return false;
  // The IMU beside it (mav0/imu0/sensor.yaml): our body frame is the IMU's.
  const std::string imu_yaml = ParentFolder(ParentFolder(path)) + "/imu0/sensor.yaml";
  Eigen::Matrix3d R_body_imu = Eigen::Matrix3d::Identity();
  if (ParentFolder(path) != ParentFolder(ParentFolder(path)) && IsFile(imu_yaml)) {
    YAML::Node imu_root;
    if (!LoadYaml(imu_yaml, &imu_root, error)) return false;
    if (!AslTransform(Reader(imu_yaml, "", error), imu_root, &R_body_imu)) return false;
  }
  calibration->format = "asl";
  calibration->R_body_camera = R_body_imu.transpose() * R_body_opencv * OpenCvFromOurCameraAxes();
  return true;
}

bool ReadKalibr(const std::string& path, const YAML::Node& root, CameraCalibration* calibration,
                std::string* error) {
  const YAML::Node camera = root["cam0"];
  if (!camera.IsMap()) {
    *error = path + ": key 'cam0': missing (a Kalibr camchain.yaml has cam0, cam1, ...)";
    return false;
  }
  const Reader reader(path, "cam0.", error);
  if (!reader.Intrinsics(camera, "distortion_coeffs", &calibration->model)) return false;
  calibration->format = "kalibr";
  if (camera["T_cam_imu"].IsDefined()) {
    const YAML::Node rows = camera["T_cam_imu"];
    if (!rows.IsSequence() || rows.size() != 4) {
      return reader.Fail("T_cam_imu", "expected 4 rows of 4 numbers");
    }
    std::vector<double> data;
    for (size_t i = 0; i < 4; ++i) {
      std::vector<double> row;
      if (!reader.Numbers(rows[i], "T_cam_imu", 4, 4, &row)) return false;
      data.insert(data.end(), row.begin(), row.end());
    }
    Eigen::Matrix3d R_opencv_imu;
    if (!reader.Rotation(data, "T_cam_imu", &R_opencv_imu)) return false;
    calibration->R_body_camera = R_opencv_imu.transpose() * OpenCvFromOurCameraAxes();
  }
  if (camera["timeshift_cam_imu"].IsDefined()) {
    double shift_s = 0.0;
    if (!reader.Number(camera["timeshift_cam_imu"], "timeshift_cam_imu", &shift_s)) return false;
    if (!(std::fabs(shift_s) <= 10.0)) {
      return reader.Fail("timeshift_cam_imu", "must be within 10 s");
    }
    calibration->time_offset_s = -shift_s;  // t_imu = t_cam + shift
  }
  return true;
}

}  // namespace

bool ReadCameraCalibration(const std::string& path, CameraCalibration* calibration,
                           std::string* error) {
  YAML::Node root;
  if (!LoadYaml(path, &root, error)) return false;
  *calibration = CameraCalibration();
  calibration->file = path;
  try {
    if (root["cam0"].IsDefined()) return ReadKalibr(path, root, calibration, error);
    if (root["camera_model"].IsDefined() || root["sensor_type"].IsDefined()) {
      return ReadAsl(path, root, calibration, error);
    }
  } catch (const YAML::Exception& e) {
    *error = path + ": " + OneLine(e.what());
    return false;
  }
  *error = path + ": neither an ASL sensor.yaml (camera_model, intrinsics, T_BS) nor a Kalibr "
                  "camchain.yaml (cam0)";
  return false;
}

std::string FindCameraCalibration(const std::string& camera_path) {
  for (const char* name : {"sensor.yaml", "camchain.yaml"}) {
    const std::string candidate = camera_path + "/" + name;
    if (IsFile(candidate)) return candidate;
  }
  return "";
}

std::string CameraCalibrationPath(const std::string& requested, const std::string& camera_path) {
  if (requested == "none") return "";
  return requested.empty() ? FindCameraCalibration(camera_path) : requested;
}

}  // namespace orientrack::camera
