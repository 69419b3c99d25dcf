// solve_trajectory: calibrated IMU recording in, orientation trajectory (one row per sample) out.
// One recording (--imu=FILE --out=traj.csv), or a batch (--imu=FOLDER or --imu=a.p,b.p with
// --out_dir=DIR): DIR/<stem>.csv and DIR/<stem>.json per recording, one progress line each, a
// failing recording named without stopping the others.
#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gflags/gflags.h>

#include "camera/camera_model.h"
#include "camera/recording_checks.h"
#include "core/atomic_file.h"
#include "core/units.h"
#include "estimator/device_calibration.h"
#include "estimator/estimator.h"
#include "estimator/solve_summary.h"
#include "io/camera_files.h"
#include "io/csv.h"
#include "io/json.h"
#include "io/load.h"
#include "tools/camera_flags.h"
#include "tools/cli.h"
#include "tools/estimator_flags.h"
#include "tools/interrupt.h"
#include "tools/online_solve.h"
#include "tools/output_paths.h"
#include "tools/tool_flags.h"
#include "vision/visual_inertial.h"

DEFINE_string(imu, "",
              "IMU recording: imuRawN.p / .mat (raw counts), a BROAD trial .mat, or a CSV "
              "with header t,gx,gy,gz,ax,ay,az (s, rad/s, m/s^2). Batch (with --out_dir): "
              "a folder (its .p, .mat and .csv files, sorted, except vicon* and cam* "
              "files) or a comma-separated list. Required.");
DEFINE_string(sensor, "auto", "Sensor: auto (from the file), ece276a (course raw counts; timestamps shifted by its latency, SensorDescription::latency_s), si (rad/s, m/s^2), broad (si with the BROAD IMU latency).");
DEFINE_string(out, "", "Output trajectory CSV (layout: --format). Required for one recording.");
DEFINE_string(summary, "", "Optional summary JSON (iterations, costs, timing, biases).");
DEFINE_string(out_dir, "",
              "Batch: folder (created if missing) for <stem>.csv and <stem>.json "
              "(summary) per recording; replaces --out and --summary.");
DEFINE_int32(jobs, 1, "Batch: recordings solved at once, in [1, 64].");
DEFINE_string(format, "quaternion",
              "Output CSV layout: quaternion (t,qw,qx,qy,qz; what "
              "evaluate_trajectory reads), euler_zyx_deg "
              "(t,roll_deg,pitch_deg,yaw_deg) or rotation_matrix "
              "(t,r00..r22, R_world_body row-major).");
DEFINE_bool(quiet, false, "No progress on stderr.");
DEFINE_bool(online, false,
            "Solve online (a fixed-lag smoother over a sliding window, the batch's model; "
            "causal at --lag_s=0): each sample's orientation is final once it is --lag_s old. "
            "With --imu=- the IMU CSV is read from standard input as it arrives, with --out=- "
            "rows go to standard output as they become final.");
DEFINE_double(lag_s, 0.0, "With --online: the lag after which a sample's orientation is final "
              "[s], >= 0 (0: causal, the newest node propagated with the gyro).");
DEFINE_double(window_s, 0.0, "With --online: span of the nodes solved together [s], >= 0 (at "
              "least --lag_s plus one node spacing is kept); 0: the sensor's default (ece276a "
              "2 s, others 0.6 s).");
DEFINE_bool(uncertainty, false,
            "Also compute the solve's marginal covariances: each output row gains "
            "tilt_sigma_deg,heading_sigma_deg (1 sigma; heading relative to the first sample, "
            "whose heading the gauge fixes) and the summary final_heading_sigma_deg and "
            "uncertainty_time_s. Ceres back-ends only; costs about 0.6x a solve.");
DEFINE_string(calibration, "",
              "Device calibration JSON (calibrate_imu --out): the device's gyro (and "
              "accelerometer) errors, applied as --calibration_mode says instead of being "
              "estimated per recording. Its sensor must be the recording's.");
DEFINE_string(calibration_mode, "fixed",
              "With --calibration: fixed (the errors held at the file's values: they leave the "
              "solve), prior (a prior with the file's standard errors of the device mean) or "
              "hierarchical (a prior with the file's between-recording spread, "
              "gyro_error_spread: the log's own gyro errors move from the device's only as far "
              "as its data say).");
DEFINE_string(cam, "", "Optional camera frames (camN.p, a folder of PNGs with timestamps.csv, "
                       "the ASL layout's cam0/, or a video file with --cam_timestamps): the "
                       "frames join the solve as rotation-only bearing residuals, and the "
                       "camera's mounting and clock offset are estimated with it.");
DEFINE_string(cam_timestamps, "", "With --cam: the frames' timestamps, CSV with header frame,t "
                                  "(t in seconds). Needed for a video (frame 0, 1, ... in order, "
                                  "every frame once); for a folder it replaces timestamps.csv.");
DEFINE_string(camera_out, "", "With --cam: camera trajectory CSV, one row per frame (t = the "
                              "frame's timestamp as in the camera file, q = world <- camera), "
                              "which stitch_panorama --trajectory takes as it is.");
DEFINE_string(camera_rotation_deg, "0,0,0", "With --cam: prior of R_body_camera, rotation vector "
                                            "rx,ry,rz [deg].");
DEFINE_double(camera_rotation_sigma_deg, 5.0, "With --cam: sigma of that prior per axis [deg].");
DEFINE_double(time_offset_s, 0.0, "With --cam: prior mean of the camera clock offset (camera "
                                  "timestamp minus the capture instant on the IMU clock) [s].");
DEFINE_double(time_offset_sigma_s, 0.1, "With --cam: sigma of the camera clock offset's prior "
                                        "(mean --time_offset_s) [s].");
DEFINE_double(feature_sigma_px, 0.7, "With --cam: feature position noise [px].");
DEFINE_bool(vision_start_from_pairs, true,
            "With --cam: start the joint solve from the frames' own geometry (the time offset "
            "searched on the verified pairs' turn angles, the bodies averaged over the pairs "
            "through the rig); false: from the IMU-only trajectory at offset 0 (slower, and "
            "less accurate where the gyro dropped out).");

DEFINE_bool(vision_check_consistency, true,
            "With --cam: drop frames whose content contradicts the gyro (repeated frames, "
            "mis-stamped bursts, wrong views) before the joint solve, and leave them out of "
            "--camera_out; false: every frame that matches joins the solve.");

DEFINE_double(cam_exposure_s, 0.0,
              "With --cam: the frames' exposure time [s], in [0, 1): the frames aligned from "
              "their pixels model each one's motion blur as the camera's turn over it (from the "
              "gyro); 0: not modelled.");

DEFINE_bool(vision_photometric_pairs, true,
            "With --cam: align frames without a verified feature pair (plain walls, sky, "
            "blur) to their neighbours from their pixels, starting from the IMU's rotation; "
            "false: such frames are left to the gyro.");

namespace orientrack {
namespace {

constexpr char kTool[] = "solve_trajectory";

// Where one recording's results go.
struct RecordingOutputs {
  std::string trajectory_csv;
  std::string summary_json;  // "" for none
  TrajectoryCsvFormat format = TrajectoryCsvFormat::kQuaternion;
};

// What one solve did, for the progress lines and warnings.
struct SolvedRecording {
  size_t samples = 0;
  double duration_s = 0.0;
  std::string sensor;
  std::string rest;  // where the rest the biases came from is, in words
  EstimatorResult result;
  // With --cam.
  CameraSolution camera;
  vision::VisualInertialReport vision;
};

// The camera inputs of a vision-aided solve (--cam), checked before any file is read.
struct CameraInputs {
  std::string path;
  std::string timestamps_path;  // --cam_timestamps, "" for the folder's own
  std::string camera_out;  // "" for none
  camera::CameraModelOptions model;
  vision::VisualInertialOptions vio;
  // --camera_calibration (or the file beside the frames); its intrinsics are the camera's unless
  // the camera model flags are given.
  std::optional<camera::CameraCalibration> calibration;
  bool calibration_intrinsics = false;
};

std::string RestWords(const StaticPeriod& rest, double bias_prior_sigma_rad_s) {
  char words[128];
  if (rest.found) {
    std::snprintf(words, sizeof(words), "rest %.2f s at %.2f s", rest.duration_s, rest.start_s);
  } else {
    std::snprintf(words, sizeof(words), "no rest (nominal zero-rate level, bias prior %.3g rad/s)",
                  bias_prior_sigma_rad_s);
  }
  return words;
}

// The flags' estimator options for each sensor a recording may turn out to be, read once on the
// main thread (gflags is not read from the batch's worker threads).
class OptionsBySensor {
 public:
  // calibration: the --calibration file's contents (with its path), or null.
  explicit OptionsBySensor(const DeviceCalibration* calibration = nullptr,
                           const std::string& calibration_path = "",
                           DeviceCalibrationMode mode = DeviceCalibrationMode::kFixed)
      : calibration_(calibration), calibration_path_(calibration_path), mode_(mode) {
    for (const char* sensor : {"ece276a", "si", "broad", ""}) {
      for (const bool rest_found : {true, false}) {
        Entry entry{sensor, rest_found, EstimatorOptions(), ""};
        if (!EstimatorOptionsFromFlags(sensor, &entry.options, &entry.flag_error, rest_found) &&
            entry.flag_error.empty()) {
          entry.flag_error = "invalid options";
        }
        entries_.push_back(entry);
      }
    }
  }
  // False with *flag_error ("--flag=value: rule") when the flags do not suit this sensor.
  // rest_found: whether the log has a rest (CalibrationReport::static_period.found).
  bool Get(const std::string& sensor, bool rest_found, EstimatorOptions* options,
           std::string* flag_error) const {
    for (const Entry& entry : entries_) {
      if ((entry.sensor == sensor || entry.sensor.empty()) && entry.rest_found == rest_found) {
        *options = entry.options;
        *flag_error = entry.flag_error;
        return entry.flag_error.empty();
      }
    }
    return false;  // not reached: the "" entry matches every sensor
  }

  // With --calibration: checks that it is for `sensor` and applies it to *options. False with
  // *error naming the file and the key otherwise.
  bool ApplyCalibration(const std::string& sensor, const std::string& imu_path,
                        EstimatorOptions* options, std::string* error) const {
    if (calibration_ == nullptr) return true;
    if (calibration_->sensor != sensor) {
      *error = calibration_path_ + ": key 'sensor': the calibration is for sensor '" +
               calibration_->sensor + "', but " + imu_path + " is read as '" + sensor + "'";
      return false;
    }
    ApplyDeviceCalibration(*calibration_, mode_, options);
    return true;
  }
  // The summary's record of the calibration used (null without one).
  nlohmann::ordered_json CalibrationJson() const {
    if (calibration_ == nullptr) return nullptr;
    nlohmann::ordered_json json;
    json["file"] = calibration_path_;
    json["mode"] = DeviceCalibrationModeName(mode_);
    json["sensor"] = calibration_->sensor;
    json["recordings"] = calibration_->recordings.size();
    return json;
  }

 private:
  const DeviceCalibration* calibration_;
  std::string calibration_path_;
  DeviceCalibrationMode mode_;
  struct Entry {
    std::string sensor;
    bool rest_found = true;
    EstimatorOptions options;
    std::string flag_error;
  };
  std::vector<Entry> entries_;
};

// What a solve reports while it runs (either may be empty).
struct SolveCallbacks {
  std::function<void(const SolvedRecording&)> loaded;  // the recording is read and calibrated
  ProgressCallback progress;                           // after each solver iteration
};

// Solves one recording: loads imu_path, solves with the flags' options for its sensor, writes
// the outputs. Returns 0, or the exit status with *error set to one line naming the file
// (kExitBadFlags when a flag does not suit this sensor, kExitInterrupted on Ctrl-C).
// camera: the --cam inputs, or null for the IMU alone.
int SolveRecording(const std::string& imu_path, const OptionsBySensor& options_by_sensor,
                   const RecordingOutputs& outputs, const SolveCallbacks& callbacks,
                   const CameraInputs* camera, SolvedRecording* solved, std::string* error) {
  // The camera file first: a bad one is reported before the IMU is read and solved.
  CameraRecording frames;
  std::optional<camera::CameraModel> model;
  if (camera != nullptr) {
    if (!LoadCameraFrames(camera->path, camera->timestamps_path, &frames, error)) {
      return kExitBadInput;
    }
    camera::CameraModelOptions model_options;
    if (!camera::CameraModelForRecording(
            frames, camera->model, camera->calibration_intrinsics ? &*camera->calibration : nullptr,
            &model_options, error)) {
      return kExitBadInput;
    }
    model.emplace(model_options);
    if (!camera::ValidateCameraRecording(frames, *model, error)) return kExitBadInput;
  }
  ImuRecording imu;
  CalibrationReport calibration;
  if (!LoadImu(imu_path, FLAGS_sensor, StaticDetectorOptions(), &imu, &calibration, error)) {
    return kExitBadInput;
  }
  EstimatorOptions options;
  if (!options_by_sensor.Get(calibration.sensor, calibration.static_period.found, &options,
                             error)) {
    *error = *error + " (sensor " + calibration.sensor + ", " + imu_path + ")";
    return kExitBadFlags;
  }
  if (!options_by_sensor.ApplyCalibration(calibration.sensor, imu_path, &options, error)) {
    return kExitBadInput;
  }
  solved->samples = imu.size();
  solved->duration_s = imu.timestamp_s.back() - imu.timestamp_s.front();
  solved->sensor = calibration.sensor;
  solved->rest = RestWords(calibration.static_period, options.model.bias_prior_sigma_rad_s);
  if (callbacks.loaded) callbacks.loaded(*solved);
  options.solver.cancelled = InterruptRequested;
  options.solver.compute_uncertainty = FLAGS_uncertainty;
  EstimatorResult& result = solved->result;
  if (camera == nullptr) {
    if (!EstimateTrajectory(imu, options, &result, error, callbacks.progress)) {
      if (InterruptRequested()) {
        *error = "interrupted";
        return kExitInterrupted;
      }
      *error = imu_path + ": " + *error;
      return kExitBadInput;
    }
  } else {
    if (!vision::SolveVisualInertial(imu, frames, *model, options, camera->vio, &result,
                                     &solved->camera, &solved->vision, error,
                                     callbacks.progress)) {
      if (InterruptRequested()) {
        *error = "interrupted";
        return kExitInterrupted;
      }
      *error = imu_path + " + " + camera->path + ": " + *error;
      return kExitBadInput;
    }
  }
  std::string summary_text;
  if (!outputs.summary_json.empty()) {
    const SolveSummary summary = MakeSolveSummary(imu, calibration, result);
    nlohmann::ordered_json json = ToJson(summary);
    if (camera != nullptr) {
      vision::AddToSolveSummary(solved->vision, camera->path,
                                camera->calibration ? camera->calibration->file : "", &json);
    }
    const nlohmann::ordered_json device = options_by_sensor.CalibrationJson();
    if (!device.is_null()) json["device_calibration"] = device;
    summary_text = JsonToText(json, /*one_line=*/false) + "\n";
  }
  // Each output atomically; one that cannot be written takes those written before it away, so
  // a failed run leaves none of its outputs.
  std::vector<std::string> written;
  auto failed = [&written]() {
    for (const std::string& path : written) {
      if (path != "-") std::remove(path.c_str());
    }
    return kExitBadInput;
  };
  if (!WriteTrajectoryCsv(outputs.trajectory_csv, result.trajectory, outputs.format, error)) {
    return failed();
  }
  written.push_back(outputs.trajectory_csv);
  if (camera != nullptr && !camera->camera_out.empty()) {
    if (!WriteTrajectoryCsv(camera->camera_out, solved->camera.camera_trajectory,
                            TrajectoryCsvFormat::kQuaternion, error)) {
      return failed();
    }
    written.push_back(camera->camera_out);
  }
  if (!outputs.summary_json.empty() &&
      !WriteFileAtomically(outputs.summary_json, summary_text, error)) {
    return failed();
  }
  return 0;
}

// The --cam flags, checked before any file is read.
int CameraOptionsFromFlags(vision::VisualInertialOptions* vio,
                           camera::CameraModelOptions* camera) {
  if (const int status = CameraModelOptionsFromFlags(kTool, camera); status != 0) return status;
  std::string error;
  // The image size is the frames'; the flags' ranges are checked here, before any file is read.
  if (!camera->IsValid(&error)) return FailOptions(kTool, error);
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();
  if (!ParseVector3(FLAGS_camera_rotation_deg, &rotation_deg)) {
    return FailFlag(kTool, "camera_rotation_deg", FLAGS_camera_rotation_deg,
                    "must be three finite numbers rx,ry,rz [deg]");
  }
  vio->rig.camera_rotation_prior_rad = kDegToRad * rotation_deg;
  vio->rig.camera_rotation_sigma_rad = kDegToRad * FLAGS_camera_rotation_sigma_deg;
  vio->rig.time_offset_prior_s = FLAGS_time_offset_s;
  vio->rig.time_offset_sigma_s = FLAGS_time_offset_sigma_s;
  vio->feature_sigma_px = FLAGS_feature_sigma_px;
  vio->initialise_from_pairs = FLAGS_vision_start_from_pairs;
  vio->check_consistency = FLAGS_vision_check_consistency;
  vio->front_end.photometric_pairs = FLAGS_vision_photometric_pairs;
  vio->exposure_s = FLAGS_cam_exposure_s;
  if (!vio->IsValid(&error)) {
    // CameraRigOptions / VisualInertialOptions fields in the flags' words and units.
    if (error.find("camera_rotation_sigma_rad") != std::string::npos) {
      std::string value;  // as gflags prints it ("0", not "0.000000")
      gflags::GetCommandLineOption("camera_rotation_sigma_deg", &value);
      return FailFlag(kTool, "camera_rotation_sigma_deg", value, "must be > 0");
    }
    if (error.find("exposure_s") != std::string::npos) {
      std::string value;
      gflags::GetCommandLineOption("cam_exposure_s", &value);
      return FailFlag(kTool, "cam_exposure_s", value, "must be in [0, 1) [s]");
    }
    if (error.find("time_offset_prior_s") != std::string::npos) {
      std::string value;
      gflags::GetCommandLineOption("time_offset_s", &value);
      return FailFlag(kTool, "time_offset_s", value, "must be finite, within 10 s");
    }
    if (error.find("camera_rotation_prior_rad") != std::string::npos) {
      return FailFlag(kTool, "camera_rotation_deg", FLAGS_camera_rotation_deg,
                      "the rotation must be below 180 deg");
    }
    return FailOptions(kTool, error);
  }
  return 0;
}

// The files the tool reads, which no output may overwrite.
std::vector<FileFlag> SolveInputs() {
  return {{"imu", FLAGS_imu},
          {"calibration", FLAGS_calibration},
          {"cam", FLAGS_cam},
          {"cam_timestamps", FLAGS_cam_timestamps},
          {"camera_calibration", FLAGS_camera_calibration}};
}

int RunOne(TrajectoryCsvFormat format, const OptionsBySensor& options_by_sensor) {
  if (FLAGS_out.empty())
    return FailFlag(kTool, "out", "", "is required (or --out_dir for a batch)");
  if (const int status = CheckOutputFileFlag(kTool, "out", FLAGS_out); status != 0) return status;
  if (const int status = CheckOutputFileFlag(kTool, "summary", FLAGS_summary); status != 0) {
    return status;
  }
  if (const int status = CheckOutputsAreNotInputs(kTool, SolveInputs(),
                                                  {{"out", FLAGS_out},
                                                   {"summary", FLAGS_summary},
                                                   {"camera_out", FLAGS_camera_out}});
      status != 0) {
    return status;
  }
  const RecordingOutputs outputs{FLAGS_out, FLAGS_summary, format};
  CameraInputs camera;
  if (!FLAGS_cam.empty()) {
    if (const int status = CheckOutputFileFlag(kTool, "camera_out", FLAGS_camera_out);
        status != 0) {
      return status;
    }
    if (const int status = CameraOptionsFromFlags(&camera.vio, &camera.model); status != 0) {
      return status;
    }
    camera.path = FLAGS_cam;
    camera.timestamps_path = FLAGS_cam_timestamps;
    camera.camera_out = FLAGS_camera_out;
    if (const int status = CameraCalibrationFromFlags(kTool, FLAGS_cam, &camera.calibration);
        status != 0) {
      return status;
    }
    if (camera.calibration) {
      // The file's values, unless the flags say otherwise.
      camera.calibration_intrinsics = !CameraModelFlagsGiven();
      vision::ApplyCalibrationPriors(
          *camera.calibration,
          !gflags::GetCommandLineFlagInfoOrDie("camera_rotation_deg").is_default,
          !gflags::GetCommandLineFlagInfoOrDie("time_offset_s").is_default, &camera.vio.rig);
    }
  } else if (!FLAGS_camera_out.empty()) {
    return FailFlag(kTool, "camera_out", FLAGS_camera_out, "needs --cam");
  }
  SolveCallbacks callbacks;
  if (!FLAGS_quiet) {
    callbacks.loaded = [](const SolvedRecording& solved) {
      std::fprintf(stderr, "%s: %s: %zu samples over %.1f s, sensor %s, %s\n", kTool,
                   FLAGS_imu.c_str(), solved.samples, solved.duration_s, solved.sensor.c_str(),
                   solved.rest.c_str());
    };
    callbacks.progress = [](int iteration, double cost) {
      std::fprintf(stderr, "%s: iteration %3d  cost %.6e\n", kTool, iteration, cost);
    };
  }
  SolvedRecording solved;
  std::string error;
  const int status =
      SolveRecording(FLAGS_imu, options_by_sensor, outputs, callbacks,
                     FLAGS_cam.empty() ? nullptr : &camera, &solved, &error);
  if (status == kExitInterrupted) return FailInterrupted(kTool);
  if (status != 0) {
    std::fprintf(stderr, "%s: error: %s\n", kTool, error.c_str());
    return status;
  }
  const EstimatorResult& result = solved.result;
  const vision::VisualInertialReport& vision = solved.vision;
  if (!FLAGS_cam.empty() && !vision.vision_used) {
    std::fprintf(stderr, "%s: warning: %s: vision not used: %s; the result is the IMU's alone\n",
                 kTool, FLAGS_cam.c_str(), vision.vision_skipped_reason.c_str());
  } else if (!FLAGS_cam.empty() && !FLAGS_quiet) {
    const Eigen::Vector3d& r = vision.camera_body_rotation_deg;
    std::fprintf(stderr,
                 "%s: vision: %d of %d frames, %d pairs (%d loops), %d tracks, %.2f px RMS; "
                 "R_body_camera (%.3f, %.3f, %.3f) deg, time offset %.1f ms; features %.2f s, "
                 "matching %.2f s, joint solve %.2f s\n",
                 kTool, vision.frames_used, vision.frames, vision.frame_pairs, vision.loop_pairs,
                 vision.tracks, vision.reprojection_rms_px, r.x(), r.y(), r.z(),
                 1e3 * vision.camera_time_offset_s, vision.vision_features_s,
                 vision.vision_matching_s, vision.solve_time_s);
  }
  if (!FLAGS_quiet) {
    std::fprintf(
        stderr, "%s: %s: %d iterations, cost %.6e -> %.6e, %.1f ms (%.2f us/sample), wrote %s\n",
        kTool, result.backend.c_str(), result.iterations, result.initial_cost, result.final_cost,
        1e3 * result.solve_time_s, 1e6 * result.solve_time_s / static_cast<double>(solved.samples),
        FLAGS_out.c_str());
  }
  const std::string warning = ConvergenceWarning(result, "--max_num_iterations");
  if (!warning.empty()) std::fprintf(stderr, "%s: warning: %s\n", kTool, warning.c_str());
  return 0;
}

std::string BaseName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// "dir/imuRaw1.p" -> "imuRaw1".
std::string Stem(const std::string& path) {
  const std::string name = BaseName(path);
  const size_t dot = name.find_last_of('.');
  return dot == std::string::npos || dot == 0 ? name : name.substr(0, dot);
}

bool IsFolder(const std::string& path) {
  struct stat info;
  return stat(path.c_str(), &info) == 0 && S_ISDIR(info.st_mode);
}

// A folder's IMU recordings, sorted: its .p, .mat and .csv files, except the course's truth and
// camera files (vicon*, cam*), which sit beside the IMU files.
bool ListImuFiles(const std::string& folder, std::vector<std::string>* paths, std::string* error) {
  DIR* dir = opendir(folder.c_str());
  if (dir == nullptr) {
    *error = folder + ": cannot list the folder";
    return false;
  }
  while (const dirent* entry = readdir(dir)) {
    const std::string name = entry->d_name;
    if (name.empty() || name[0] == '.') continue;
    if (!HasExtension(name, ".p") && !HasExtension(name, ".mat") && !HasExtension(name, ".csv")) {
      continue;
    }
    if (name.rfind("vicon", 0) == 0 || name.rfind("cam", 0) == 0) continue;
    const std::string path = (folder.back() == '/' ? folder : folder + "/") + name;
    if (!IsFolder(path)) paths->push_back(path);
  }
  closedir(dir);
  std::sort(paths->begin(), paths->end());
  return true;
}

int RunBatch(TrajectoryCsvFormat format, const OptionsBySensor& options_by_sensor) {
  if (!FLAGS_out.empty() || !FLAGS_summary.empty()) {
    return FailFlag(kTool, FLAGS_out.empty() ? "summary" : "out",
                    FLAGS_out.empty() ? FLAGS_summary : FLAGS_out,
                    "goes with one recording; --out_dir names the outputs of a batch");
  }
  if (FLAGS_jobs < 1 || FLAGS_jobs > 64) {
    return FailFlag(kTool, "jobs", std::to_string(FLAGS_jobs), "must be in [1, 64]");
  }
  if (const int status =
          CheckOutputFolderFlag(kTool, "out_dir", FLAGS_out_dir, /*create_parents=*/true);
      status != 0) {
    return status;
  }
  std::vector<std::string> inputs;
  std::string error;
  if (IsFolder(FLAGS_imu)) {
    if (!ListImuFiles(FLAGS_imu, &inputs, &error)) return Fail(kTool, error);
    if (inputs.empty()) {
      return Fail(kTool, FLAGS_imu + ": no IMU recording (.p, .mat, .csv) in the folder");
    }
  } else {
    inputs = SplitCommaList(FLAGS_imu);
    for (const std::string& input : inputs) {
      if (input.empty()) return FailFlag(kTool, "imu", FLAGS_imu, "empty entry in the list");
    }
  }
  std::vector<std::string> stems;
  for (const std::string& input : inputs) {
    const std::string stem = Stem(input);
    if (std::find(stems.begin(), stems.end(), stem) != stems.end()) {
      return FailFlag(kTool, "imu", FLAGS_imu,
                      "two recordings named '" + stem + "' would write the same outputs");
    }
    stems.push_back(stem);
  }
  std::error_code ec;
  std::filesystem::create_directories(FLAGS_out_dir, ec);
  if (ec) return Fail(kTool, FLAGS_out_dir + ": cannot create the folder: " + ec.message());
  const std::string dir = FLAGS_out_dir.back() == '/' ? FLAGS_out_dir : FLAGS_out_dir + "/";

  std::mutex print;
  std::atomic<size_t> next{0};
  std::atomic<int> failures{0};
  std::atomic<bool> interrupted{false};
  auto worker = [&] {
    for (size_t i = next++; i < inputs.size() && !InterruptRequested(); i = next++) {
      const RecordingOutputs outputs{dir + stems[i] + ".csv", dir + stems[i] + ".json", format};
      SolvedRecording solved;
      std::string one_error;
      const int status = SolveRecording(inputs[i], options_by_sensor, outputs, SolveCallbacks(),
                                        /*camera=*/nullptr, &solved, &one_error);
      const std::lock_guard<std::mutex> lock(print);
      if (status == kExitInterrupted) {
        interrupted = true;
        continue;
      }
      if (status != 0) {
        ++failures;
        std::fprintf(stderr, "%s: error: %s\n", kTool, one_error.c_str());
        continue;
      }
      const EstimatorResult& result = solved.result;
      const std::string warning = ConvergenceWarning(result, "--max_num_iterations");
      if (!FLAGS_quiet || !warning.empty()) {
        std::fprintf(stderr,
                     "%s: [%zu/%zu] %s: %zu samples, sensor %s, %s %d iterations, cost %.6e -> "
                     "%.6e, %.1f ms, wrote %s%s%s\n",
                     kTool, i + 1, inputs.size(), inputs[i].c_str(), solved.samples,
                     solved.sensor.c_str(), result.backend.c_str(), result.iterations,
                     result.initial_cost, result.final_cost, 1e3 * result.solve_time_s,
                     outputs.trajectory_csv.c_str(),
                     warning.empty() ? "" : "; warning: ", warning.c_str());
      }
    }
  };
  const int jobs = std::min<int>(FLAGS_jobs, static_cast<int>(inputs.size()));
  std::vector<std::thread> threads;
  for (int j = 1; j < jobs; ++j) threads.emplace_back(worker);
  worker();
  for (std::thread& thread : threads) thread.join();
  if (interrupted || InterruptRequested()) return FailInterrupted(kTool);
  if (failures > 0) {
    std::fprintf(stderr, "%s: %d of %zu recordings failed\n", kTool, failures.load(),
                 inputs.size());
    return kExitBadInput;
  }
  return 0;
}

int RunOnline(TrajectoryCsvFormat format, const OptionsBySensor& options_by_sensor) {
  OnlineSolveInputs inputs;
  inputs.imu_path = FLAGS_imu;
  inputs.sensor = FLAGS_sensor;
  inputs.out_path = FLAGS_out;
  inputs.summary_path = FLAGS_summary;
  inputs.format = format;
  inputs.online.lag_s = FLAGS_lag_s;
  inputs.online.window_s = FLAGS_window_s;
  inputs.quiet = FLAGS_quiet;
  return RunOnlineSolve(kTool, inputs,
                        [&](const std::string& sensor, bool rest_found, EstimatorOptions* options,
                            std::string* error) {
                          return options_by_sensor.Get(sensor, rest_found, options, error) &&
                                 options_by_sensor.ApplyCalibration(sensor, FLAGS_imu, options,
                                                                    error);
                        });
}

// The --online flags, and the flags that need it, checked before any file is read.
int CheckOnlineFlags() {
  auto given = [](const char* flag) {
    return !gflags::GetCommandLineFlagInfoOrDie(flag).is_default;
  };
  if (!FLAGS_online) {
    for (const char* flag : {"lag_s", "window_s"}) {
      if (given(flag)) {
        std::string value;
        gflags::GetCommandLineOption(flag, &value);
        return FailFlag(kTool, flag, value, "needs --online");
      }
    }
    if (FLAGS_imu == "-") return FailFlag(kTool, "imu", "-", "standard input needs --online");
    if (FLAGS_out == "-") return FailFlag(kTool, "out", "-", "standard output needs --online");
    return 0;
  }
  OnlineOptions online;
  online.lag_s = FLAGS_lag_s;
  // 0: the sensor's, resolved once the sensor is known; checked here as the generic default.
  if (FLAGS_window_s != 0.0) online.window_s = FLAGS_window_s;
  std::string error;
  if (!online.IsValid(&error)) {
    std::string value;
    const char* flag = error.find("lag_s") != std::string::npos ? "lag_s" : "window_s";
    gflags::GetCommandLineOption(flag, &value);
    return FailFlag(kTool, flag, value, "must be >= 0");
  }
  for (const char* flag : {"out_dir", "cam", "cam_timestamps", "camera_out"}) {
    if (given(flag)) {
      std::string value;
      gflags::GetCommandLineOption(flag, &value);
      return FailFlag(kTool, flag, value, "is not taken with --online (one recording, IMU only)");
    }
  }
  if (FLAGS_uncertainty) {
    return FailFlag(kTool, "uncertainty", "true", "is not computed online (--online)");
  }
  if (FLAGS_out.empty()) return FailFlag(kTool, "out", "", "is required (- for standard output)");
  if (FLAGS_out != "-") {
    if (const int status = CheckOutputFileFlag(kTool, "out", FLAGS_out); status != 0) return status;
  }
  if (const int status = CheckOutputFileFlag(kTool, "summary", FLAGS_summary); status != 0) {
    return status;
  }
  if (FLAGS_imu.find(',') != std::string::npos || (FLAGS_imu != "-" && IsFolder(FLAGS_imu))) {
    return FailFlag(kTool, "imu", FLAGS_imu, "--online takes one recording");
  }
  return CheckOutputsAreNotInputs(kTool, SolveInputs(),
                                  {{"out", FLAGS_out}, {"summary", FLAGS_summary}});
}

int Run() {
  if (FLAGS_imu.empty()) return FailFlag(kTool, "imu", "", "is required");
  if (const int status = CheckOnlineFlags(); status != 0) return status;
  if (!IsSensorChoice(FLAGS_sensor)) {
    return FailFlag(kTool, "sensor", FLAGS_sensor, std::string("must be ") + kSensorChoices);
  }
  TrajectoryCsvFormat format;
  if (!ParseTrajectoryCsvFormat(FLAGS_format, &format)) {
    return FailFlag(kTool, "format", FLAGS_format,
                    "must be quaternion, euler_zyx_deg or rotation_matrix");
  }
  EstimatorOptions options;  // flags checked before any file is read, then per sensor
  if (const int status = EstimatorOptionsFromFlags(kTool, "", &options); status != 0) return status;
  const bool batch = !FLAGS_out_dir.empty();
  if (FLAGS_online && options.solver.backend != Backend::kCeresLm &&
      options.solver.backend != Backend::kCeresDogleg) {
    return FailFlag(kTool, "online", "true",
                    std::string("needs a Ceres back-end (ceres_lm or ceres_dogleg), not "
                                "--backend=") +
                        BackendName(options.solver.backend));
  }
  if (FLAGS_online && options.model.cost_model != CostModel::kWeighted) {
    return FailFlag(kTool, "online", "true", "needs the weighted cost (--cost=weighted)");
  }
  if (FLAGS_uncertainty && options.solver.backend != Backend::kCeresLm &&
      options.solver.backend != Backend::kCeresDogleg) {
    return FailFlag(kTool, "uncertainty", "true",
                    std::string("needs a Ceres back-end (ceres_lm or ceres_dogleg), not "
                                "--backend=") +
                        BackendName(options.solver.backend));
  }
  if (FLAGS_uncertainty && !FLAGS_cam.empty()) {
    return FailFlag(kTool, "uncertainty", "true",
                    "is not computed for the vision-aided solve (--cam) yet");
  }
  if (!FLAGS_cam_timestamps.empty() && FLAGS_cam.empty()) {
    return FailFlag(kTool, "cam_timestamps", FLAGS_cam_timestamps, "is taken with --cam only");
  }
  if (batch && !FLAGS_cam.empty()) {
    return FailFlag(kTool, "cam", FLAGS_cam, "takes one recording (--out), not a batch");
  }
  if (!batch && FLAGS_imu.find(',') != std::string::npos) {
    return FailFlag(kTool, "imu", FLAGS_imu, "a list of recordings needs --out_dir");
  }
  if (!batch && IsFolder(FLAGS_imu)) {  // exit 1, as for any unreadable input file
    return Fail(kTool, FLAGS_imu + ": is a folder (a folder of recordings needs --out_dir)");
  }
  DeviceCalibrationMode mode;
  if (!ParseDeviceCalibrationMode(FLAGS_calibration_mode, &mode)) {
    return FailFlag(kTool, "calibration_mode", FLAGS_calibration_mode, "must be fixed, prior or hierarchical");
  }
  DeviceCalibration device;
  if (!FLAGS_calibration.empty()) {
    nlohmann::ordered_json json;
    std::string error;
    if (!ReadJsonObjectFile(FLAGS_calibration, &json, &error)) return Fail(kTool, error);
    if (!FromJson(json, &device, &error)) return Fail(kTool, FLAGS_calibration + ": " + error);
  } else if (!gflags::GetCommandLineFlagInfoOrDie("calibration_mode").is_default) {
    return FailFlag(kTool, "calibration_mode", FLAGS_calibration_mode, "needs --calibration");
  }
  const OptionsBySensor options_by_sensor(FLAGS_calibration.empty() ? nullptr : &device,
                                          FLAGS_calibration, mode);
  if (FLAGS_online) return RunOnline(format, options_by_sensor);
  return batch ? RunBatch(format, options_by_sensor) : RunOne(format, options_by_sensor);
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags(
      "solve_trajectory",
      "solve_trajectory --imu=imuRaw1.p --out=traj.csv [--summary=summary.json] "
      "[--format=quaternion|euler_zyx_deg|rotation_matrix] [--backend=ceres_lm] "
      "[--flagfile=run.flags]\n"
      "  solve_trajectory --imu=FOLDER|a.p,b.p --out_dir=DIR [--jobs=N]   (DIR/<stem>.csv, .json)\n"
      "  solve_trajectory --online [--lag_s=0] --imu=imu.csv|- --out=traj.csv|-   (streaming)\n"
      "Batch orientation estimate (world <- body, Hamilton, w first) at every IMU sample.",
      "/tools/", &argc, &argv);
  return orientrack::RunTool("solve_trajectory", [] { return orientrack::Run(); });
}
