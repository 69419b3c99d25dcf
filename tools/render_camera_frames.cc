// render_camera_frames --world=PHOTO --trajectory=PATH --out=camN.p [--rate_hz=10]
//   [--noise_std=0] [--seed=1] [--camera_rotation_deg=0,0,0] [--time_offset_s=0] [--exposure_s=0]
// Simulates the course's camera along a trajectory from an equirectangular photograph, optionally
// turned against the body, on its own clock and with motion blur. --out ending in '/' or naming
// an existing folder gets PNG frames plus timestamps.csv instead.
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gflags/gflags.h>

#include "camera/simulator.h"
#include "core/units.h"
#include "io/camera_files.h"
#include "io/camera_video.h"
#include "io/json.h"
#include "io/load.h"
#include "stitch/report_json.h"
#include "tools/camera_flags.h"
#include "tools/cli.h"
#include "tools/interrupt.h"
#include "tools/output_paths.h"
#include "tools/tool_flags.h"

DEFINE_string(world, "", "equirectangular world photograph (2:1)");
DEFINE_string(trajectory, "", "orientation trajectory: CSV t,qw,qx,qy,qz or a VICON file");
DEFINE_bool(repair_late_stamps, false,
            "put the trajectory's late stamps back on its period before rendering "
            "(a logger stamps late, never early: the course's viconRot1-6 have them)");
DEFINE_string(out, "",
              "output camN.p (a protocol 4 pickle, loaded by Python 3's pickle.load), a folder "
              "(ending in / or existing) for PNGs and timestamps.csv, or a video (.avi: Motion "
              "JPEG, .mp4: MPEG-4; lossy) with its timestamps beside it as NAME.csv (frame,t)");
DEFINE_double(rate_hz, 10.0, "frame rate [Hz]");
DEFINE_double(noise_std, 0.0, "Gaussian pixel noise, standard deviation [8-bit levels]");
DEFINE_uint64(seed, 1, "noise seed");
DEFINE_int32(supersampling, 0, "samples per pixel per axis, 0 = automatic");
DEFINE_int32(rows, 240, "frame height [px]");
DEFINE_int32(cols, 320, "frame width [px]");
DEFINE_int32(num_threads, 0, "worker threads, 0 = all cores");
DEFINE_string(camera_rotation_deg, "0,0,0",
              "rig rotation R_body_camera as a rotation vector rx,ry,rz [deg] in the body frame "
              "(the camera turned against the body: R_world_camera = R_world_body * "
              "R_body_camera); angle (norm) below 180");
DEFINE_double(time_offset_s, 0.0,
              "camera clock minus trajectory clock [s], |offset| <= 10: the frame captured at "
              "trajectory time t is stamped t + offset");
DEFINE_double(exposure_s, 0.0,
              "exposure [s] for motion blur, in [0, 1) and below 1 / rate_hz: each frame is the "
              "mean of sub-views over the exposure centred on its instant; only instants whose "
              "whole exposure lies in the trajectory get a frame; 0 = no blur");
DEFINE_int32(exposure_subviews, 0,
             "sub-views per exposed frame, 0 = automatic (at most 0.5 px apart, at most 64)");

namespace orientrack {
namespace {

constexpr char kTool[] = "render_camera_frames";

bool IsDirectory(const std::string& path) {
  struct stat info;
  return stat(path.c_str(), &info) == 0 && S_ISDIR(info.st_mode);
}

int Run() {
  if (FLAGS_world.empty()) return FailFlag(kTool, "world", "", "is required");
  if (FLAGS_trajectory.empty()) return FailFlag(kTool, "trajectory", "", "is required");
  if (FLAGS_out.empty()) return FailFlag(kTool, "out", "", "is required");
  const bool out_folder = FLAGS_out.back() == '/' || IsDirectory(FLAGS_out);
  if (const int status =
          out_folder ? CheckOutputFolderFlag(kTool, "out", FLAGS_out, /*create_parents=*/false)
                     : CheckOutputFileFlag(kTool, "out", FLAGS_out);
      status != 0) {
    return status;
  }
  if (const int status = CheckOutputsAreNotInputs(
          kTool, {{"world", FLAGS_world}, {"trajectory", FLAGS_trajectory}}, {{"out", FLAGS_out}});
      status != 0) {
    return status;
  }
  camera::RenderOptions options;
  if (const int status = CameraModelOptionsFromFlags(kTool, &options.camera); status != 0) {
    return status;
  }
  options.camera.rows = FLAGS_rows;
  options.camera.cols = FLAGS_cols;
  // A calibration file renders its camera (intrinsics, lens, resolution) with its rig.
  std::optional<camera::CameraCalibration> calibration;
  if (!FLAGS_camera_calibration.empty()) {
    if (const int status = CameraCalibrationFromFlags(kTool, "", &calibration); status != 0) {
      return status;
    }
  }
  if (calibration) {
    for (const char* flag : {"rows", "cols"}) {
      if (!gflags::GetCommandLineFlagInfoOrDie(flag).is_default) {
        return FailFlag(kTool, flag, gflags::GetCommandLineFlagInfoOrDie(flag).current_value,
                        "conflicts with --camera_calibration (its resolution is the frames')");
      }
    }
    if (!CameraModelFlagsGiven()) options.camera = calibration->model;
  }
  options.rate_hz = FLAGS_rate_hz;
  options.noise_std = FLAGS_noise_std;
  options.seed = FLAGS_seed;
  options.supersampling = FLAGS_supersampling;
  options.num_threads = FLAGS_num_threads;
  if (!ParseVector3(FLAGS_camera_rotation_deg, &options.camera_rotation_deg)) {
    return FailFlag(kTool, "camera_rotation_deg", FLAGS_camera_rotation_deg,
                    "must be three finite numbers rx,ry,rz [deg]");
  }
  options.time_offset_s = FLAGS_time_offset_s;
  if (calibration && calibration->R_body_camera &&
      gflags::GetCommandLineFlagInfoOrDie("camera_rotation_deg").is_default) {
    const Eigen::AngleAxisd rotation(*calibration->R_body_camera);
    options.camera_rotation_deg = kRadToDeg * rotation.angle() * rotation.axis();
  }
  if (calibration && calibration->time_offset_s &&
      gflags::GetCommandLineFlagInfoOrDie("time_offset_s").is_default) {
    options.time_offset_s = *calibration->time_offset_s;
  }
  options.exposure_s = FLAGS_exposure_s;
  options.exposure_subviews = FLAGS_exposure_subviews;
  std::string error;
  if (!options.camera.IsValid(&error) || !options.IsValid(&error)) {
    return FailOptions(kTool, error);
  }
  InstallInterruptHandler();
  cv::Mat world;
  if (!camera::LoadWorldImage(FLAGS_world, &world, &error)) return Fail(kTool, error);
  Trajectory trajectory;
  if (!LoadTrajectory(FLAGS_trajectory, &trajectory, &error)) return Fail(kTool, error);
  if (FLAGS_repair_late_stamps) {
    std::fprintf(stderr, "%s: %zu late stamp(s) of %s repaired\n", kTool,
                 RepairLateTimestamps(&trajectory), FLAGS_trajectory.c_str());
  }
  if (trajectory.size() < 2) {
    return Fail(kTool, FLAGS_trajectory + ": needs at least two valid samples, got " +
                           std::to_string(trajectory.size()));
  }
  int last_decile = -1;
  options.progress = [&last_decile](int64_t done, int64_t total) {
    const int decile = static_cast<int>(10 * done / total);
    if (decile != last_decile) {
      std::fprintf(stderr, "%s: %3d%% (%lld/%lld frames)\n", kTool, decile * 10,
                   static_cast<long long>(done), static_cast<long long>(total));
      last_decile = decile;
    }
  };
  CameraRecording camera;
  camera::RenderReport report;
  options.cancelled = InterruptRequested;
  if (!camera::RenderCameraFrames(world, trajectory, options, &camera, &report, &error)) {
    if (InterruptRequested()) return FailInterrupted(kTool);
    // Name the file the problem is in: "trajectory: ..." is about --trajectory.
    const std::string kTrajectoryPrefix = "trajectory: ";
    if (error.compare(0, kTrajectoryPrefix.size(), kTrajectoryPrefix) == 0) {
      return Fail(kTool, FLAGS_trajectory + ": " + error.substr(kTrajectoryPrefix.size()));
    }
    return Fail(kTool, FLAGS_world + ": " + error);
  }
  if (InterruptRequested()) return FailInterrupted(kTool);
  const bool out_video = !out_folder && HasVideoExtension(FLAGS_out);
  const std::string timestamps_out = VideoTimestampsPath(FLAGS_out);
  if (out_folder ? !WriteCameraFolder(FLAGS_out, camera, &error)
      : out_video ? !WriteCameraVideo(FLAGS_out, timestamps_out, camera, &error)
                  : !WriteCameraPickle(FLAGS_out, camera, &error)) {
    return Fail(kTool, error);
  }
  nlohmann::ordered_json summary;
  summary["world"] = FLAGS_world;
  summary["trajectory"] = FLAGS_trajectory;
  summary["out"] = FLAGS_out;
  summary["format"] = out_folder ? "png_folder" : out_video ? "video" : "pickle";
  if (out_video) summary["timestamps"] = timestamps_out;
  summary.update(stitch::ToJson(report, options));
  std::printf("%s\n", JsonToText(summary, /*one_line=*/true).c_str());
  return 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags(
      "render_camera_frames",
      "render_camera_frames --world=PHOTO --trajectory=PATH --out=camN.p [--rate_hz=10] "
      "[--noise_std=0] [--seed=1] [--camera_rotation_deg=0,0,0] [--time_offset_s=0] "
      "[--exposure_s=0] [--camera_model=equiangular|pinhole] [--hfov_deg=60]",
      "/tools/", &argc, &argv);
  return orientrack::RunTool("render_camera_frames", [] { return orientrack::Run(); });
}
