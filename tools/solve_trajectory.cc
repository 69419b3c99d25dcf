// solve_trajectory: calibrated IMU recording in, orientation trajectory (one row per sample) out.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/units.h"
#include "estimator/estimator.h"
#include "estimator/solve_summary.h"
#include "io/camera_files.h"
#include "io/csv.h"
#include "io/json.h"
#include "io/load.h"
#include "stitch/camera_frames.h"
#include "stitch/camera_model.h"
#include "tools/cli.h"
#include "tools/estimator_flags.h"
#include "tools/interrupt.h"
#include "tools/tool_flags.h"
#include "vision/visual_inertial.h"

DEFINE_string(imu, "", "IMU recording: imuRawN.p / .mat (raw counts), a BROAD trial .mat, or a CSV "
                       "with header t,gx,gy,gz,ax,ay,az (s, rad/s, m/s^2). Required.");
DEFINE_string(sensor, "auto", "Sensor: auto (from the file), ece276a (course raw counts; timestamps shifted by its latency, SensorDescription::latency_s), si (rad/s, m/s^2), broad (si with the BROAD IMU latency).");
DEFINE_string(out, "", "Output trajectory CSV (t,qw,qx,qy,qz; world <- body). Required.");
DEFINE_string(summary, "", "Optional summary JSON (iterations, costs, timing, biases).");
DEFINE_bool(quiet, false, "No progress on stderr.");
DEFINE_string(cam, "", "Optional camera frames (camN.p, or a folder of PNGs with timestamps.csv): "
                       "the frames join the solve as rotation-only bearing residuals, and the "
                       "camera's mounting and clock offset are estimated with it.");
DEFINE_string(camera_out, "", "With --cam: camera trajectory CSV, one row per frame (t = the "
                              "frame's timestamp as in the camera file, q = world <- camera), "
                              "which stitch_panorama --trajectory takes as it is.");
DEFINE_string(camera_rotation_deg, "0,0,0", "With --cam: prior of R_body_camera, rotation vector "
                                            "rx,ry,rz [deg].");
DEFINE_double(camera_rotation_sigma_deg, 5.0, "With --cam: sigma of that prior per axis [deg].");
DEFINE_double(time_offset_sigma_s, 0.1, "With --cam: sigma of the camera clock offset's prior "
                                        "(mean 0) [s].");
DEFINE_double(feature_sigma_px, 0.7, "With --cam: feature position noise [px].");
DEFINE_string(camera_model, "equiangular", "With --cam: equiangular (the course's camera) or "
                                           "pinhole.");
DEFINE_double(hfov_deg, 60.0, "With --cam: horizontal field of view [deg].");
DEFINE_double(vfov_deg, 45.0, "With --cam: vertical field of view [deg] (equiangular).");
DEFINE_double(focal_length_px, 0.0, "With --cam: pinhole focal length [px]; 0: from --hfov_deg.");

namespace orientrack {
namespace {

constexpr char kTool[] = "solve_trajectory";

// The --cam flags, checked before any file is read.
int CameraOptionsFromFlags(vision::VisualInertialOptions* vio,
                           stitch::CameraModelOptions* camera) {
  if (!stitch::ParseCameraProjection(FLAGS_camera_model, &camera->projection)) {
    return FailFlag(kTool, "camera_model", FLAGS_camera_model, "must be equiangular or pinhole");
  }
  camera->hfov_deg = FLAGS_hfov_deg;
  camera->vfov_deg = FLAGS_vfov_deg;
  camera->focal_length_px = FLAGS_focal_length_px;
  std::string error;
  if (!camera->IsValid(&error)) return FailOptions(kTool, error);
  const std::vector<std::string> parts = SplitCommaList(FLAGS_camera_rotation_deg);
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();
  bool ok = parts.size() == 3;
  for (size_t k = 0; ok && k < 3; ++k) {
    char* end = nullptr;
    rotation_deg[k] = std::strtod(parts[k].c_str(), &end);
    ok = !parts[k].empty() && end != nullptr && *end == '\0' && std::isfinite(rotation_deg[k]);
  }
  if (!ok) {
    return FailFlag(kTool, "camera_rotation_deg", FLAGS_camera_rotation_deg,
                    "must be three finite numbers rx,ry,rz [deg]");
  }
  vio->rig.camera_rotation_prior_rad = kDegToRad * rotation_deg;
  vio->rig.camera_rotation_sigma_rad = kDegToRad * FLAGS_camera_rotation_sigma_deg;
  vio->rig.time_offset_sigma_s = FLAGS_time_offset_sigma_s;
  vio->feature_sigma_px = FLAGS_feature_sigma_px;
  if (!vio->IsValid(&error)) {
    // CameraRigOptions / VisualInertialOptions fields in the flags' words and units.
    if (error.find("camera_rotation_sigma_rad") != std::string::npos) {
      return FailFlag(kTool, "camera_rotation_sigma_deg",
                      std::to_string(FLAGS_camera_rotation_sigma_deg), "must be > 0");
    }
    if (error.find("camera_rotation_prior_rad") != std::string::npos) {
      return FailFlag(kTool, "camera_rotation_deg", FLAGS_camera_rotation_deg,
                      "the rotation must be below 180 deg");
    }
    return FailOptions(kTool, error);
  }
  return 0;
}

int Run() {
  if (FLAGS_imu.empty()) return FailFlag(kTool, "imu", "", "is required");
  if (FLAGS_out.empty()) return FailFlag(kTool, "out", "", "is required");
  if (!IsSensorChoice(FLAGS_sensor)) {
    return FailFlag(kTool, "sensor", FLAGS_sensor, std::string("must be ") + kSensorChoices);
  }
  EstimatorOptions options;  // flags checked before any file is read, then per sensor below
  if (const int status = EstimatorOptionsFromFlags(kTool, "", &options); status != 0) return status;

  vision::VisualInertialOptions vio;
  stitch::CameraModelOptions camera_options;
  if (!FLAGS_cam.empty()) {
    if (const int status = CameraOptionsFromFlags(&vio, &camera_options); status != 0) {
      return status;
    }
  } else if (!FLAGS_camera_out.empty()) {
    return FailFlag(kTool, "camera_out", FLAGS_camera_out, "needs --cam");
  }

  std::string error;
  ImuRecording imu;
  CalibrationReport calibration;
  if (!LoadImu(FLAGS_imu, FLAGS_sensor, StaticDetectorOptions(), &imu, &calibration, &error)) {
    return Fail(kTool, error);
  }
  if (const int status = EstimatorOptionsFromFlags(kTool, calibration.sensor, &options,
                                                   calibration.static_period.found);
      status != 0) {
    return status;
  }
  if (!FLAGS_quiet) {
    const StaticPeriod& rest = calibration.static_period;
    char rest_words[128];
    if (rest.found) {
      std::snprintf(rest_words, sizeof(rest_words), "rest %.2f s at %.2f s", rest.duration_s,
                    rest.start_s);
    } else {
      std::snprintf(rest_words, sizeof(rest_words),
                    "no rest (nominal zero-rate level, bias prior %.3g rad/s)",
                    options.bias_prior_sigma_rad_s);
    }
    std::fprintf(stderr, "%s: %s: %zu samples over %.1f s, sensor %s, %s\n", kTool,
                 FLAGS_imu.c_str(), imu.size(), imu.timestamp_s.back() - imu.timestamp_s.front(),
                 calibration.sensor.c_str(), rest_words);
  }
  const ProgressCallback progress = [](int iteration, double cost) {
    if (!FLAGS_quiet) std::fprintf(stderr, "%s: iteration %3d  cost %.6e\n", kTool, iteration, cost);
  };
  options.cancelled = InterruptRequested;
  EstimatorResult result;
  CameraSolution camera_solution;
  vision::VisualInertialReport vision_report;
  if (FLAGS_cam.empty()) {
    if (!EstimateTrajectory(imu, options, &result, &error, progress)) {
      if (InterruptRequested()) return FailInterrupted(kTool);
      return Fail(kTool, FLAGS_imu + ": " + error);
    }
  } else {
    CameraRecording camera;
    if (!LoadCameraFrames(FLAGS_cam, &camera, &error)) return Fail(kTool, error);
    const stitch::CameraModel model(camera_options);
    if (!stitch::ValidateCameraRecording(camera, model, &error)) return Fail(kTool, error);
    if (!vision::SolveVisualInertial(imu, camera, model, options, vio, &result, &camera_solution,
                                     &vision_report, &error, progress)) {
      if (InterruptRequested()) return FailInterrupted(kTool);
      return Fail(kTool, FLAGS_imu + " + " + FLAGS_cam + ": " + error);
    }
    if (!vision_report.vision_used) {
      std::fprintf(stderr, "%s: warning: %s: vision not used: %s; the result is the IMU's alone\n",
                   kTool, FLAGS_cam.c_str(), vision_report.vision_skipped_reason.c_str());
    } else if (!FLAGS_quiet) {
      const Eigen::Vector3d& r = vision_report.camera_body_rotation_deg;
      std::fprintf(stderr,
                   "%s: vision: %d of %d frames, %d pairs (%d loops), %d tracks, %.2f px RMS; "
                   "R_body_camera (%.3f, %.3f, %.3f) deg, time offset %.1f ms; features %.2f s, "
                   "matching %.2f s, solve %.2f s\n",
                   kTool, vision_report.frames_used, vision_report.frames,
                   vision_report.frame_pairs, vision_report.loop_pairs, vision_report.tracks,
                   vision_report.reprojection_rms_px, r.x(), r.y(), r.z(),
                   1e3 * vision_report.camera_time_offset_s, vision_report.vision_features_s,
                   vision_report.vision_matching_s, vision_report.solve_time_s);
    }
  }
  if (!WriteTrajectoryCsv(FLAGS_out, result.trajectory, &error)) return Fail(kTool, error);
  if (!FLAGS_camera_out.empty() &&
      !WriteTrajectoryCsv(FLAGS_camera_out, camera_solution.camera_trajectory, &error)) {
    return Fail(kTool, error);
  }
  const SolveSummary summary = MakeSolveSummary(imu, calibration, result);
  nlohmann::ordered_json summary_json = ToJson(summary);
  if (!FLAGS_cam.empty()) {
    summary_json["cam"] = FLAGS_cam;
    for (const auto& [key, value] : ToJson(vision_report).items()) {
      summary_json[key == "solve_time_s" ? "vision_solve_time_s" : key] = value;
    }
  }
  if (!FLAGS_summary.empty() &&
      !WriteFileAtomically(FLAGS_summary, JsonToText(summary_json, /*one_line=*/false) + "\n",
                           &error)) {
    return Fail(kTool, error);
  }
  if (!FLAGS_quiet) {
    std::fprintf(stderr,
                 "%s: %s: %d iterations, cost %.6e -> %.6e, %.1f ms (%.2f us/sample), wrote %s\n",
                 kTool, result.backend.c_str(), result.iterations, result.initial_cost,
                 result.final_cost, 1e3 * result.solve_time_s,
                 1e6 * result.solve_time_s / static_cast<double>(imu.size()), FLAGS_out.c_str());
  }
  if (result.hit_iteration_limit) {
    std::fprintf(stderr, "%s: warning: not converged: %s; raise --max_num_iterations\n", kTool,
                 result.termination.c_str());
  }
  if (!(result.final_cost <= result.initial_cost)) {
    std::fprintf(stderr,
                 "%s: warning: not converged: the cost rose from %.6e to %.6e (%s, cost %s); "
                 "the trajectory is worse than its start\n",
                 kTool, result.initial_cost, result.final_cost, result.backend.c_str(),
                 result.cost_model.c_str());
  }
  return 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags(
      "solve_trajectory",
      "solve_trajectory --imu=imuRaw1.p --out=traj.csv [--summary=summary.json] "
      "[--backend=ceres_lm] [--flagfile=run.flags] [--cam=cam1.p --camera_out=camera.csv]\n"
      "Batch orientation estimate (world <- body, Hamilton, w first) at every IMU sample.",
      "/tools/", &argc, &argv);
  return orientrack::RunTool("solve_trajectory", [] { return orientrack::Run(); });
}
