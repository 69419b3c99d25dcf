// _orientrack: solve, evaluate, stitch, render. Each runs the library call the tool runs
// (solve_trajectory, evaluate_trajectory, stitch_panorama, render_camera_frames) with the GIL
// released and Ctrl-C wired to the call's CancelledCallback.
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <pybind11/stl.h>

#include "camera/camera_model.h"
#include "camera/recording_checks.h"
#include "camera/simulator.h"
#include "core/imu_simulator.h"
#include "core/units.h"
#include "estimator/estimator.h"
#include "estimator/estimator_options.h"
#include "estimator/online_estimator.h"
#include "estimator/solve_summary.h"
#include "eval/metrics.h"
#include "python/src/bindings.h"
#include "stitch/panorama_geometry.h"
#include "stitch/quality.h"
#include "stitch/report_json.h"
#include "stitch/stitcher.h"
#include "vision/visual_inertial.h"

namespace orientrack::python {
namespace {

std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", value);
  return text;
}

std::string Vector3Text(const std::array<double, 3>& v) {
  return Number(v[0]) + "," + Number(v[1]) + "," + Number(v[2]);
}

// The camera model keywords (the tools' --camera_model, --hfov_deg, --vfov_deg,
// --focal_length_px); rows and cols are the frames'.
camera::CameraModelOptions CameraModelFromKeywords(const std::string& camera_model, double hfov_deg,
                                                   double vfov_deg, double focal_length_px,
                                                   int64_t rows, int64_t cols) {
  camera::CameraModelOptions options;
  if (!camera::ParseCameraProjection(camera_model, &options.projection)) {
    ThrowValueError("camera_model=" + camera_model + ": must be equiangular or pinhole");
  }
  if (rows < 1 || cols < 1 || rows > (1 << 20) || cols > (1 << 20)) {
    ThrowValueError("rows, cols = " + std::to_string(rows) + ", " + std::to_string(cols) +
                    ": out of range");
  }
  options.rows = static_cast<int>(rows);
  options.cols = static_cast<int>(cols);
  options.hfov_deg = hfov_deg;
  options.vfov_deg = vfov_deg;
  options.focal_length_px = focal_length_px;
  std::string error;
  if (!options.IsValid(&error)) ThrowValueError(OptionErrorAsKeyword(error));
  return options;
}

// The camera of `camera`'s frames: the calibration file's (camera_calibration: a path, "" for the
// one beside the frames if any, "none") unless camera_model_given, else the keywords' at the
// frames' size (solve_trajectory's and stitch_panorama's rule). *calibration: the file read.
camera::CameraModelOptions CameraForFrames(const PyCamera& camera, const std::string& camera_model,
                                           double hfov_deg, double vfov_deg,
                                           double focal_length_px,
                                           const std::string& camera_calibration,
                                           bool camera_model_given,
                                           std::optional<camera::CameraCalibration>* calibration) {
  std::string error;
  const std::string path =
      camera::CameraCalibrationPath(camera_calibration, camera.camera.source);
  calibration->reset();
  if (!path.empty()) {
    calibration->emplace();
    if (!camera::ReadCameraCalibration(path, &**calibration, &error)) ThrowValueError(error);
  }
  const camera::CameraModelOptions keywords =
      CameraModelFromKeywords(camera_model, hfov_deg, vfov_deg, focal_length_px,
                              camera.camera.frames.shape[0], camera.camera.frames.shape[1]);
  camera::CameraModelOptions model;
  if (!camera::CameraModelForRecording(
          camera.camera, keywords, *calibration && !camera_model_given ? &**calibration : nullptr,
          &model, &error)) {
    ThrowValueError(error);
  }
  return model;
}

// The rig keywords in solve_trajectory's units (its --camera_rotation_deg,
// --camera_rotation_sigma_deg, --time_offset_sigma_s, --feature_sigma_px,
// --vision_start_from_pairs, --vision_check_consistency, --vision_photometric_pairs,
// --cam_exposure_s).
vision::VisualInertialOptions RigFromKeywords(const std::array<double, 3>& camera_rotation_deg,
                                              double camera_rotation_sigma_deg,
                                              double time_offset_sigma_s, double feature_sigma_px,
                                              bool vision_start_from_pairs,
                                              bool vision_check_consistency,
                                              bool vision_photometric_pairs,
                                              double cam_exposure_s) {
  vision::VisualInertialOptions vio;
  const Eigen::Vector3d rotation_deg(camera_rotation_deg[0], camera_rotation_deg[1],
                                     camera_rotation_deg[2]);
  if (!rotation_deg.allFinite()) {
    ThrowValueError("camera_rotation_deg=" + Vector3Text(camera_rotation_deg) +
                    ": must be three finite numbers rx,ry,rz [deg]");
  }
  vio.rig.camera_rotation_prior_rad = kDegToRad * rotation_deg;
  vio.rig.camera_rotation_sigma_rad = kDegToRad * camera_rotation_sigma_deg;
  vio.rig.time_offset_sigma_s = time_offset_sigma_s;
  vio.feature_sigma_px = feature_sigma_px;
  vio.initialise_from_pairs = vision_start_from_pairs;
  vio.check_consistency = vision_check_consistency;
  vio.front_end.photometric_pairs = vision_photometric_pairs;
  vio.exposure_s = cam_exposure_s;
  std::string error;
  if (!vio.IsValid(&error)) {
    if (error.find("exposure_s") != std::string::npos) {
      ThrowValueError("cam_exposure_s=" + Number(cam_exposure_s) + ": must be in [0, 1) [s]");
    }
    // The fields given in degrees, in the keywords' words and units.
    if (error.find("camera_rotation_sigma_rad") != std::string::npos) {
      ThrowValueError("camera_rotation_sigma_deg=" + Number(camera_rotation_sigma_deg) +
                      ": must be > 0");
    }
    if (error.find("camera_rotation_prior_rad") != std::string::npos) {
      ThrowValueError("camera_rotation_deg=" + Vector3Text(camera_rotation_deg) +
                      ": the rotation must be below 180 deg");
    }
    ThrowValueError(OptionErrorAsKeyword(error));
  }
  return vio;
}

PyTrajectory WrapTrajectory(Trajectory trajectory, std::string source) {
  return PyTrajectory{std::move(trajectory), std::move(source)};
}

py::array_t<double> QuaternionToNumpy(const Eigen::Quaterniond& q) {
  py::array_t<double> array(4);
  const double wxyz[4] = {q.w(), q.x(), q.y(), q.z()};
  for (int i = 0; i < 4; ++i) array.mutable_at(i) = wxyz[i];
  return array;
}

py::object OptionValueToPython(const OptionValue& value) {
  if (const bool* b = std::get_if<bool>(&value)) return py::bool_(*b);
  if (const int64_t* i = std::get_if<int64_t>(&value)) return py::int_(*i);
  if (const double* d = std::get_if<double>(&value)) return py::float_(*d);
  return py::str(std::get<std::string>(value));
}

py::list OptionValuesToPython(const NamedOptionValues& values) {
  py::list list;
  for (const auto& [name, value] : values)
    list.append(py::make_tuple(name, OptionValueToPython(value)));
  return list;
}

// The library's JSON (summary.json's content) as Python objects, without a text round trip.
// Non-finite numbers become None, as JsonToText writes them null.
py::object JsonToPython(const nlohmann::ordered_json& json) {
  switch (json.type()) {
    case nlohmann::ordered_json::value_t::object: {
      py::dict dict;
      for (const auto& [key, value] : json.items()) dict[py::str(key)] = JsonToPython(value);
      return std::move(dict);
    }
    case nlohmann::ordered_json::value_t::array: {
      py::list list(json.size());
      for (size_t i = 0; i < json.size(); ++i) list[i] = JsonToPython(json[i]);
      return std::move(list);
    }
    case nlohmann::ordered_json::value_t::string:
      return py::str(json.get_ref<const std::string&>());
    case nlohmann::ordered_json::value_t::boolean:
      return py::bool_(json.get<bool>());
    case nlohmann::ordered_json::value_t::number_integer:
      return py::int_(json.get<int64_t>());
    case nlohmann::ordered_json::value_t::number_unsigned:
      return py::int_(json.get<uint64_t>());
    case nlohmann::ordered_json::value_t::number_float: {
      const double value = json.get<double>();
      return std::isfinite(value) ? py::object(py::float_(value)) : py::object(py::none());
    }
    default:
      return py::none();
  }
}

const char* OptionTypeName(OptionType type) {
  switch (type) {
    case OptionType::kBool:
      return "bool";
    case OptionType::kInt:
      return "int";
    case OptionType::kDouble:
      return "float";
    case OptionType::kString:
      return "str";
  }
  return "?";
}

// ------------------------------------------------------------------------------------------------
// OnlineEstimator: estimator/online_estimator.h, samples in as arrays (the GIL released while they
// are processed), the rows that became final out as a Trajectory.

class PyOnlineEstimator {
 public:
  PyOnlineEstimator(const std::string& sensor, bool rest_found, const NamedOptionValues& values,
                    double lag_s, double window_s) {
    std::string error;
    EstimatorOptions options;
    if (!MakeEstimatorOptions(sensor, rest_found, values, &options, &error)) {
      ThrowValueError(OptionErrorAsKeyword(error));
    }
    OnlineOptions online = OnlineOptions::ForSensor(sensor);
    online.lag_s = lag_s;
    if (window_s != 0.0) online.window_s = window_s;
    if (!online.IsValid(&error)) ThrowValueError(OptionErrorAsKeyword(error));
    estimator_ = std::make_unique<OnlineEstimator>(options, online);
  }

  PyTrajectory Add(const py::array_t<double>& t, const py::array_t<double>& gyro_rad_s,
                   const py::array_t<double>& accel_m_s2) {
    ImuRecording chunk;
    chunk.source = "add()";
    chunk.timestamp_s = NumpyToVector(t, "t");
    chunk.gyro_rad_s = NumpyToVector3(gyro_rad_s, chunk.size(), "gyro_rad_s");
    chunk.accel_g = NumpyToVector3(accel_m_s2, chunk.size(), "accel_m_s2");
    for (Eigen::Vector3d& a : chunk.accel_g) a /= kStandardGravityMS2;
    PyTrajectory rows;
    rows.source = "online";
    std::string error;
    bool ok;
    {
      py::gil_scoped_release release;
      const std::lock_guard<std::mutex> lock(mutex_);
      ok = estimator_->Add(chunk, &rows.trajectory, &error);
    }
    if (!ok) ThrowValueError(error);
    return rows;
  }

  PyTrajectory Finish() {
    PyTrajectory rows;
    rows.source = "online";
    std::string error;
    bool ok;
    {
      py::gil_scoped_release release;
      const std::lock_guard<std::mutex> lock(mutex_);
      ok = estimator_->Finish(&rows.trajectory, &error);
    }
    if (!ok) ThrowValueError(error);
    return rows;
  }

  py::object Current() const {
    double t_s = 0.0;
    Eigen::Quaterniond q;
    bool known;
    {
      // An add() on another thread runs without the GIL: wait for it, without the GIL too.
      py::gil_scoped_release release;
      const std::lock_guard<std::mutex> lock(mutex_);
      known = estimator_->Current(&t_s, &q);
    }
    if (!known) return py::none();
    Trajectory one;
    one.timestamp_s = {t_s};
    one.q_world_body = {q};
    return py::make_tuple(t_s, QuaternionsToNumpy(one.q_world_body));
  }

  py::dict Stats() const {
    OnlineStats stats;
    double p50_ms = 0.0, p99_ms = 0.0;
    {
      py::gil_scoped_release release;
      const std::lock_guard<std::mutex> lock(mutex_);
      stats = estimator_->stats();
      p50_ms = estimator_->UpdatePercentileMs(50);
      p99_ms = estimator_->UpdatePercentileMs(99);
    }
    py::dict out;
    out["samples"] = stats.samples;
    out["duplicates_dropped"] = stats.duplicates_dropped;
    out["nodes"] = stats.nodes;
    out["updates"] = stats.updates;
    out["rests"] = stats.rests;
    out["gyro_dropouts"] = stats.gyro_dropouts;
    out["rows"] = stats.rows;
    out["solve_time_s"] = stats.solve_time_s;
    out["update_p50_ms"] = p50_ms;
    out["update_p99_ms"] = p99_ms;
    return out;
  }

 private:
  std::unique_ptr<OnlineEstimator> estimator_;
  // add() and finish() release the GIL: calls from several threads take turns here, each
  // chunk whole (samples of two chunks never interleave).
  mutable std::mutex mutex_;
};

// ------------------------------------------------------------------------------------------------
// solve: solve_trajectory's SolveRecording, from a loaded recording.

py::dict Solve(const PyRecording& recording, const NamedOptionValues& values,
               const PyCamera* camera, const std::string& camera_model, double hfov_deg,
               double vfov_deg, double focal_length_px,
               const std::array<double, 3>& camera_rotation_deg, double camera_rotation_sigma_deg,
               double time_offset_sigma_s, double feature_sigma_px, bool vision_start_from_pairs,
               bool vision_check_consistency, bool vision_photometric_pairs,
               double cam_exposure_s, bool uncertainty,
               const std::string& camera_calibration, bool camera_model_given,
               bool camera_rotation_given, double time_offset_s, bool time_offset_given) {
  std::string error;
  EstimatorOptions options;
  if (!MakeEstimatorOptions(recording.calibration.sensor, recording.calibration.static_period.found,
                            values, &options, &error)) {
    ThrowValueError(OptionErrorAsKeyword(error));
  }
  std::optional<camera::CameraModel> model;
  vision::VisualInertialOptions vio;
  std::optional<camera::CameraCalibration> calibration;
  if (camera != nullptr) {
    const camera::CameraModelOptions model_options =
        CameraForFrames(*camera, camera_model, hfov_deg, vfov_deg, focal_length_px,
                        camera_calibration, camera_model_given, &calibration);
    model.emplace(model_options);
    if (!camera::ValidateCameraRecording(camera->camera, *model, &error)) ThrowValueError(error);
    vio = RigFromKeywords(camera_rotation_deg, camera_rotation_sigma_deg, time_offset_sigma_s,
                          feature_sigma_px, vision_start_from_pairs, vision_check_consistency,
                          vision_photometric_pairs, cam_exposure_s);
    vio.rig.time_offset_prior_s = time_offset_s;
    if (calibration) {
      vision::ApplyCalibrationPriors(*calibration, camera_rotation_given, time_offset_given,
                                     &vio.rig);
    }
    if (!vio.IsValid(&error)) {
      // The prior's mean is the keyword time_offset_s.
      if (error.find("time_offset_prior_s") != std::string::npos) {
        ThrowValueError("time_offset_s=" + Number(vio.rig.time_offset_prior_s) +
                        ": must be finite, within 10 s");
      }
      ThrowValueError(OptionErrorAsKeyword(error));
    }
  }
  Interruptible interrupt;
  options.solver.cancelled = interrupt.Callback();
  if (uncertainty && camera != nullptr) {
    ThrowValueError("uncertainty=True: not computed for the vision-aided solve (camera=) yet");
  }
  options.solver.compute_uncertainty = uncertainty;
  EstimatorResult result;
  CameraSolution camera_solution;
  vision::VisualInertialReport report;
  bool ok;
  const auto call_start = std::chrono::steady_clock::now();
  {
    py::gil_scoped_release release;
    ok = camera == nullptr
             ? EstimateTrajectory(recording.imu, options, &result, &error)
             : vision::SolveVisualInertial(recording.imu, camera->camera, *model, options, vio,
                                           &result, &camera_solution, &report, &error);
  }
  const double call_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - call_start).count();
  interrupt.RethrowIfInterrupted();
  if (!ok) {
    const std::string inputs =
        recording.imu.source + (camera != nullptr ? " + " + camera->camera.source : "");
    ThrowError(PyExc_RuntimeError, inputs + ": " + error);
  }
  nlohmann::ordered_json summary =
      ToJson(MakeSolveSummary(recording.imu, recording.calibration, result));
  if (camera != nullptr) {
    vision::AddToSolveSummary(report, camera->camera.source,
                              calibration ? calibration->file : "", &summary);
  }

  py::dict out;
  out["summary"] = JsonToPython(summary);
  out["library_call_s"] = call_s;
  out["warning"] = ConvergenceWarning(result, "max_num_iterations");
  out["options"] = OptionValuesToPython(EstimatorOptionValues(options));
  if (camera != nullptr) {
    out["camera_trajectory"] = WrapTrajectory(std::move(camera_solution.camera_trajectory),
                                              "camera of " + recording.imu.source);
    out["q_body_camera_wxyz"] = QuaternionToNumpy(camera_solution.q_body_camera);
    out["camera_time_offset_s"] = camera_solution.time_offset_s;
    out["vision_skipped_reason"] = report.vision_used ? "" : report.vision_skipped_reason;
  }
  if (!result.tilt_sigma_rad.empty()) {
    std::vector<double> tilt_deg = result.tilt_sigma_rad, heading_deg = result.heading_sigma_rad;
    for (double& v : tilt_deg) v *= kRadToDeg;
    for (double& v : heading_deg) v *= kRadToDeg;
    out["tilt_sigma_deg"] = py::array_t<double>(tilt_deg.size(), tilt_deg.data());
    out["heading_sigma_deg"] = py::array_t<double>(heading_deg.size(), heading_deg.data());
  }
  out["trajectory"] =
      WrapTrajectory(std::move(result.trajectory), "solve of " + recording.imu.source);
  return out;
}

// ------------------------------------------------------------------------------------------------
// evaluate: evaluate_trajectory's scores (and the series its plots draw).

py::tuple Evaluate(const PyTrajectory& estimate, const PyTruth& truth, bool with_series) {
  ErrorFigures figures;
  ErrorSeries series;
  std::string error;
  bool ok;
  {
    py::gil_scoped_release release;
    ok = EvaluateTrajectory(estimate.trajectory, truth.truth, &figures, &error,
                            with_series ? &series : nullptr);
  }
  if (!ok) ThrowValueError(error);
  const py::object scores = JsonToPython(ScoresToJson(figures, truth.truth));
  if (!with_series) return py::make_tuple(scores, py::none());
  py::dict arrays;
  arrays["t"] = VectorToNumpy(series.timestamp_s);
  arrays["total_error_deg"] = VectorToNumpy(series.total_error_deg);
  arrays["inclination_error_deg"] = VectorToNumpy(series.inclination_error_deg);
  arrays["heading_error_deg"] = VectorToNumpy(series.heading_error_deg);
  arrays["estimate_rpy_deg"] = Vector3ToNumpy(series.estimate_rpy_deg);
  arrays["truth_rpy_deg"] = Vector3ToNumpy(series.truth_rpy_deg);
  return py::make_tuple(scores, arrays);
}

// ------------------------------------------------------------------------------------------------
// stitch: stitch_panorama.

py::array_t<uint8_t> MatToNumpy4(const cv::Mat& mat) {
  py::array_t<uint8_t> array({static_cast<py::ssize_t>(mat.rows),
                              static_cast<py::ssize_t>(mat.cols),
                              static_cast<py::ssize_t>(mat.channels())});
  const size_t row_bytes = static_cast<size_t>(mat.cols) * mat.elemSize();
  for (int r = 0; r < mat.rows; ++r) {
    std::memcpy(array.mutable_data() + r * row_bytes, mat.ptr(r), row_bytes);
  }
  return array;
}

stitch::PanoramaProjection ParseProjection(const std::string& projection) {
  stitch::PanoramaProjection result;
  if (!stitch::ParsePanoramaProjection(projection, &result)) {
    ThrowValueError("projection=" + projection + ": must be equirectangular or cylindrical");
  }
  return result;
}

py::tuple Stitch(const PyCamera& camera, const PyTrajectory& trajectory, int width_px,
                 const std::string& projection, const std::string& blend,
                 double cylindrical_max_elevation_deg, int multiband_num_bands, int num_threads,
                 const std::string& camera_model, double hfov_deg, double vfov_deg,
                 double focal_length_px, const std::string& camera_calibration,
                 bool camera_model_given, const std::vector<int64_t>& excluded_frames) {
  stitch::StitchOptions options;
  options.excluded_frames = excluded_frames;
  options.projection = ParseProjection(projection);
  if (!stitch::ParseBlendMode(blend, &options.blend)) {
    ThrowValueError("blend=" + blend + ": must be average, feather or multiband");
  }
  std::optional<camera::CameraCalibration> calibration;
  options.camera = CameraForFrames(camera, camera_model, hfov_deg, vfov_deg, focal_length_px,
                                   camera_calibration, camera_model_given, &calibration);
  options.width_px = width_px;
  options.cylindrical_max_elevation_deg = cylindrical_max_elevation_deg;
  options.multiband_num_bands = multiband_num_bands;
  options.num_threads = num_threads;
  std::string error;
  if (!options.IsValid(&error)) ThrowValueError(OptionErrorAsKeyword(error));
  if (!camera::ValidateCameraRecording(camera.camera, camera::CameraModel(options.camera),
                                       &error)) {
    ThrowValueError(error);
  }
  Interruptible interrupt;
  options.cancelled = interrupt.Callback();
  cv::Mat panorama;
  stitch::StitchReport report;
  bool ok;
  {
    py::gil_scoped_release release;
    ok = stitch::StitchPanorama(camera.camera, trajectory.trajectory, options, &panorama, &report,
                                &error);
  }
  interrupt.RethrowIfInterrupted();
  if (!ok) {
    // As stitch_panorama: errors about the recording already name it.
    const std::string& source = camera.camera.source;
    ThrowValueError(error.rfind(source, 0) == 0 ? error : source + ": " + error);
  }
  return py::make_tuple(MatToNumpy4(panorama), JsonToPython(stitch::ToJson(report, options)));
}

// A (H, W, C) uint8 array as a cv::Mat over its buffer (no copy; valid while the array lives).
cv::Mat MatOver(const py::array_t<uint8_t, py::array::c_style>& image, int channels,
                const std::string& what) {
  if (image.ndim() != 3 || image.shape(2) != channels || image.shape(0) < 1 || image.shape(1) < 1) {
    ThrowValueError(what + ": expected a uint8 array (rows, cols, " + std::to_string(channels) +
                    ")");
  }
  return cv::Mat(static_cast<int>(image.shape(0)), static_cast<int>(image.shape(1)),
                 CV_MAKETYPE(CV_8U, channels), const_cast<uint8_t*>(image.data()));
}

py::dict CoveredPsnr(const py::array_t<uint8_t, py::array::c_style>& panorama_rgba,
                     const py::array_t<uint8_t, py::array::c_style>& world_rgb,
                     const std::string& projection, double cylindrical_max_elevation_deg,
                     const std::string& world_name) {
  const cv::Mat panorama = MatOver(panorama_rgba, 4, "panorama");
  const cv::Mat world = MatOver(world_rgb, 3, world_name);
  stitch::StitchOptions geometry_options;  // the checks PanoramaGeometry needs
  geometry_options.projection = ParseProjection(projection);
  geometry_options.width_px = panorama.cols;
  geometry_options.cylindrical_max_elevation_deg = cylindrical_max_elevation_deg;
  std::string error;
  if (!geometry_options.IsValid(&error))
    ThrowValueError("panorama: " + OptionErrorAsKeyword(error));
  if (!camera::CheckWorldImage(world, world_name, &error)) ThrowValueError(error);
  const stitch::PanoramaGeometry geometry(geometry_options.projection, panorama.cols,
                                          kDegToRad * cylindrical_max_elevation_deg);
  if (geometry.height_px() != panorama.rows) {
    ThrowValueError("panorama: " + std::to_string(panorama.cols) + " x " +
                    std::to_string(panorama.rows) + " is not a " + projection +
                    " panorama (expected a height of " + std::to_string(geometry.height_px()) +
                    " px)");
  }
  cv::Mat reference;
  stitch::PsnrResult psnr;
  stitch::AlignedPsnrResult aligned;
  bool ok;
  {
    py::gil_scoped_release release;
    ok = stitch::MakeReferencePanorama(world, geometry, &reference, &error) &&
         stitch::CoveredPsnr(panorama, reference, &psnr, &error) &&
         stitch::AlignedCoveredPsnr(panorama, world, geometry, &aligned, &error);
  }
  if (!ok) ThrowValueError(world_name + ": " + error);
  py::dict result;
  result["psnr_db"] = psnr.psnr_db;
  result["psnr_aligned_db"] = aligned.psnr.psnr_db;
  result["alignment_rotation_deg"] =
      py::make_tuple(aligned.alignment_rotation_deg.x(), aligned.alignment_rotation_deg.y(),
                     aligned.alignment_rotation_deg.z());
  result["mse"] = psnr.mse;
  result["covered_pixels"] = psnr.covered_pixels;
  return result;
}

// ------------------------------------------------------------------------------------------------
// render_camera_frames.

py::tuple Render(const py::array_t<uint8_t, py::array::c_style>& world_rgb,
                 const PyTrajectory& trajectory, const std::string& world_name, double rate_hz,
                 double noise_std, uint64_t seed, int supersampling, int64_t rows, int64_t cols,
                 int num_threads, const std::array<double, 3>& camera_rotation_deg,
                 double time_offset_s, double exposure_s, int exposure_subviews,
                 const std::string& camera_model, double hfov_deg, double vfov_deg,
                 double focal_length_px) {
  const cv::Mat world = MatOver(world_rgb, 3, world_name);
  std::string error;
  if (!camera::CheckWorldImage(world, world_name, &error)) ThrowValueError(error);
  camera::RenderOptions options;
  options.camera =
      CameraModelFromKeywords(camera_model, hfov_deg, vfov_deg, focal_length_px, rows, cols);
  options.rate_hz = rate_hz;
  options.noise_std = noise_std;
  options.seed = seed;
  options.supersampling = supersampling;
  options.num_threads = num_threads;
  options.camera_rotation_deg =
      Eigen::Vector3d(camera_rotation_deg[0], camera_rotation_deg[1], camera_rotation_deg[2]);
  if (!options.camera_rotation_deg.allFinite()) {
    ThrowValueError("camera_rotation_deg=" + Vector3Text(camera_rotation_deg) +
                    ": must be three finite numbers rx,ry,rz [deg]");
  }
  options.time_offset_s = time_offset_s;
  options.exposure_s = exposure_s;
  options.exposure_subviews = exposure_subviews;
  if (!options.IsValid(&error)) ThrowValueError(OptionErrorAsKeyword(error));
  Interruptible interrupt;
  options.cancelled = interrupt.Callback();
  PyCamera camera;
  camera::RenderReport report;
  bool ok;
  {
    py::gil_scoped_release release;
    ok = camera::RenderCameraFrames(world, trajectory.trajectory, options, &camera.camera, &report,
                                    &error);
  }
  interrupt.RethrowIfInterrupted();
  if (!ok) {
    // As render_camera_frames: "trajectory: ..." is about the trajectory.
    const std::string kTrajectoryPrefix = "trajectory: ";
    if (error.compare(0, kTrajectoryPrefix.size(), kTrajectoryPrefix) == 0) {
      ThrowValueError(trajectory.source + ": " + error.substr(kTrajectoryPrefix.size()));
    }
    ThrowValueError(world_name + ": " + error);
  }
  camera.camera.source = "render of " + world_name;
  return py::make_tuple(std::move(camera), JsonToPython(stitch::ToJson(report, options)));
}

}  // namespace

// ------------------------------------------------------------------------------------------------
// simulate_imu: the tool's SimulateImu.

py::tuple SimulateImuArrays(const PyTrajectory& trajectory, double rate_hz, double latency_s,
                            double gyro_noise_rad_s_sqrt_hz, double accel_noise_m_s2_sqrt_hz,
                            const std::array<double, 3>& gyro_bias_rad_s,
                            const std::array<double, 3>& accel_bias_m_s2,
                            double gyro_bias_walk_rad_s2_sqrt_hz,
                            double accel_bias_walk_m_s3_sqrt_hz,
                            const std::array<double, 3>& gyro_scale_error,
                            const std::array<double, 3>& accel_scale_error, uint64_t seed) {
  ImuSimulationOptions options;
  options.rate_hz = rate_hz;
  options.latency_s = latency_s;
  options.gyro_noise_rad_s_sqrt_hz = gyro_noise_rad_s_sqrt_hz;
  options.accel_noise_m_s2_sqrt_hz = accel_noise_m_s2_sqrt_hz;
  options.gyro_bias_rad_s = Eigen::Vector3d(gyro_bias_rad_s.data());
  options.accel_bias_m_s2 = Eigen::Vector3d(accel_bias_m_s2.data());
  options.gyro_bias_walk_rad_s2_sqrt_hz = gyro_bias_walk_rad_s2_sqrt_hz;
  options.accel_bias_walk_m_s3_sqrt_hz = accel_bias_walk_m_s3_sqrt_hz;
  options.gyro_error_matrix = Eigen::Vector3d(gyro_scale_error.data()).asDiagonal();
  options.accel_scale_error = Eigen::Vector3d(accel_scale_error.data());
  options.seed = seed;
  std::string error;
  if (!options.IsValid(&error)) ThrowValueError(OptionErrorAsKeyword(error));
  ImuRecording imu;
  if (!SimulateImu(trajectory.trajectory, options, &imu, &error)) ThrowValueError(error);
  return py::make_tuple(VectorToNumpy(imu.timestamp_s), Vector3ToNumpy(imu.gyro_rad_s),
                        Vector3ToNumpy(imu.accel_g, kStandardGravityMS2));
}

void RegisterComputations(py::module_& m) {
  m.def(
      "estimator_option_fields",
      [] {
        py::list list;
        for (const OptionField& field : EstimatorOptionFields()) {
          list.append(py::make_tuple(field.name, OptionTypeName(field.type)));
        }
        return list;
      },
      "(name, type) of every EstimatorOptions field solve() takes as a keyword.");
  m.def(
      "estimator_option_defaults",
      [](const std::string& sensor, bool rest_found) {
        EstimatorOptions options;
        std::string error;
        if (!MakeEstimatorOptions(sensor, rest_found, {}, &options, &error)) ThrowValueError(error);
        return OptionValuesToPython(EstimatorOptionValues(options));
      },
      py::arg("sensor"), py::arg("rest_found"));
  m.def(
      "solve",
      [](const PyRecording& recording, const NamedOptionValues& values, const PyCamera* camera,
         const std::string& camera_model, double hfov_deg, double vfov_deg, double focal_length_px,
         const std::array<double, 3>& camera_rotation_deg, double camera_rotation_sigma_deg,
         double time_offset_sigma_s, double feature_sigma_px, bool vision_start_from_pairs,
         bool vision_check_consistency, bool vision_photometric_pairs, double cam_exposure_s,
         bool uncertainty, const std::string& camera_calibration, bool camera_model_given,
         bool camera_rotation_given, double time_offset_s, bool time_offset_given) {
        return Solve(recording, values, camera, camera_model, hfov_deg, vfov_deg, focal_length_px,
                     camera_rotation_deg, camera_rotation_sigma_deg, time_offset_sigma_s,
                     feature_sigma_px, vision_start_from_pairs, vision_check_consistency,
                     vision_photometric_pairs, cam_exposure_s, uncertainty, camera_calibration,
                     camera_model_given, camera_rotation_given, time_offset_s, time_offset_given);
      },
      py::arg("recording"), py::arg("options"), py::arg("camera").none(true),
      py::arg("camera_model"), py::arg("hfov_deg"), py::arg("vfov_deg"), py::arg("focal_length_px"),
      py::arg("camera_rotation_deg"), py::arg("camera_rotation_sigma_deg"),
      py::arg("time_offset_sigma_s"), py::arg("feature_sigma_px"),
      py::arg("vision_start_from_pairs"), py::arg("vision_check_consistency"),
      py::arg("vision_photometric_pairs"), py::arg("cam_exposure_s"), py::arg("uncertainty"),
      py::arg("camera_calibration"), py::arg("camera_model_given"),
      py::arg("camera_rotation_given"), py::arg("time_offset_s"), py::arg("time_offset_given"));
  py::class_<PyOnlineEstimator>(m, "OnlineEstimator")
      .def(py::init<const std::string&, bool, const NamedOptionValues&, double, double>(),
           py::arg("sensor"), py::arg("rest_found"), py::arg("options"), py::arg("lag_s"),
           py::arg("window_s"))
      .def("add", &PyOnlineEstimator::Add, py::arg("t"), py::arg("gyro_rad_s"),
           py::arg("accel_m_s2"))
      .def("finish", &PyOnlineEstimator::Finish)
      .def("current", &PyOnlineEstimator::Current)
      .def_property_readonly("stats", &PyOnlineEstimator::Stats);
  m.def("simulate_imu", &SimulateImuArrays, py::arg("trajectory"), py::arg("rate_hz"),
        py::arg("latency_s"), py::arg("gyro_noise_rad_s_sqrt_hz"),
        py::arg("accel_noise_m_s2_sqrt_hz"), py::arg("gyro_bias_rad_s"),
        py::arg("accel_bias_m_s2"), py::arg("gyro_bias_walk_rad_s2_sqrt_hz"),
        py::arg("accel_bias_walk_m_s3_sqrt_hz"), py::arg("gyro_scale_error"),
        py::arg("accel_scale_error"), py::arg("seed"));
  m.def("evaluate", &Evaluate, py::arg("estimate"), py::arg("truth"), py::arg("series"));
  m.def("stitch", &Stitch, py::arg("camera"), py::arg("trajectory"), py::arg("width_px"),
        py::arg("projection"), py::arg("blend"), py::arg("cylindrical_max_elevation_deg"),
        py::arg("multiband_num_bands"), py::arg("num_threads"), py::arg("camera_model"),
        py::arg("hfov_deg"), py::arg("vfov_deg"), py::arg("focal_length_px"),
        py::arg("camera_calibration"), py::arg("camera_model_given"), py::arg("excluded_frames"));
  m.def("covered_psnr", &CoveredPsnr, py::arg("panorama_rgba"), py::arg("world_rgb"),
        py::arg("projection"), py::arg("cylindrical_max_elevation_deg"), py::arg("world_name"));
  m.def("render_camera_frames", &Render, py::arg("world_rgb"), py::arg("trajectory"),
        py::arg("world_name"), py::arg("rate_hz"), py::arg("noise_std"), py::arg("seed"),
        py::arg("supersampling"), py::arg("rows"), py::arg("cols"), py::arg("num_threads"),
        py::arg("camera_rotation_deg"), py::arg("time_offset_s"), py::arg("exposure_s"),
        py::arg("exposure_subviews"), py::arg("camera_model"), py::arg("hfov_deg"),
        py::arg("vfov_deg"), py::arg("focal_length_px"));
}

}  // namespace orientrack::python
