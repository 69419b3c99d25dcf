// render_camera_frames --world=PHOTO --trajectory=PATH --out=camN.p [--rate_hz=10]
//   [--noise_std=0] [--seed=1]
// Simulates the course's camera along a trajectory from an equirectangular photograph. --out
// ending in '/' or naming an existing folder gets PNG frames plus timestamps.csv instead.
#include <sys/stat.h>

#include <cstdio>
#include <exception>
#include <string>

#include <gflags/gflags.h>

#include "io/camera_files.h"
#include "io/json.h"
#include "io/load.h"
#include "stitch/simulator.h"
#include "tools/camera_flags.h"
#include "tools/cli.h"
#include "tools/interrupt.h"
#include "tools/output_paths.h"
#include "tools/tool_flags.h"

DEFINE_string(world, "", "equirectangular world photograph (2:1)");
DEFINE_string(trajectory, "", "orientation trajectory: CSV t,qw,qx,qy,qz or a VICON file");
DEFINE_string(out, "", "output camN.p, or a folder (ending in / or existing) for PNGs");
DEFINE_double(rate_hz, 10.0, "frame rate [Hz]");
DEFINE_double(noise_std, 0.0, "Gaussian pixel noise, standard deviation [8-bit levels]");
DEFINE_uint64(seed, 1, "noise seed");
DEFINE_int32(supersampling, 0, "samples per pixel per axis, 0 = automatic");
DEFINE_int32(rows, 240, "frame height [px]");
DEFINE_int32(cols, 320, "frame width [px]");
DEFINE_int32(num_threads, 0, "worker threads, 0 = all cores");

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
  stitch::RenderOptions options;
  if (const int status = CameraModelOptionsFromFlags(kTool, &options.camera); status != 0) {
    return status;
  }
  options.camera.rows = FLAGS_rows;
  options.camera.cols = FLAGS_cols;
  options.rate_hz = FLAGS_rate_hz;
  options.noise_std = FLAGS_noise_std;
  options.seed = FLAGS_seed;
  options.supersampling = FLAGS_supersampling;
  options.num_threads = FLAGS_num_threads;
  std::string error;
  if (!options.camera.IsValid(&error) || !options.IsValid(&error)) {
    return FailOptions(kTool, error);
  }
  InstallInterruptHandler();
  cv::Mat world;
  if (!stitch::LoadWorldImage(FLAGS_world, &world, &error)) return Fail(kTool, error);
  Trajectory trajectory;
  if (!LoadTrajectory(FLAGS_trajectory, &trajectory, &error)) return Fail(kTool, error);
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
  stitch::RenderReport report;
  options.cancelled = InterruptRequested;
  if (!stitch::RenderCameraFrames(world, trajectory, options, &camera, &report, &error)) {
    if (InterruptRequested()) return FailInterrupted(kTool);
    return Fail(kTool, FLAGS_world + ": " + error);
  }
  if (InterruptRequested()) return FailInterrupted(kTool);
  if (out_folder ? !WriteCameraFolder(FLAGS_out, camera, &error)
                 : !WriteCameraPickle(FLAGS_out, camera, &error)) {
    return Fail(kTool, error);
  }
  nlohmann::ordered_json summary;
  summary["world"] = FLAGS_world;
  summary["trajectory"] = FLAGS_trajectory;
  summary["out"] = FLAGS_out;
  summary["format"] = out_folder ? "png_folder" : "pickle";
  summary["frames"] = report.frames;
  summary["rate_hz"] = options.rate_hz;
  summary["noise_std"] = options.noise_std;
  summary["supersampling"] = report.supersampling;
  summary["render_time_s"] = report.render_time_s;
  std::printf("%s\n", JsonToText(summary, /*one_line=*/true).c_str());
  return 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags(
      "render_camera_frames",
      "render_camera_frames --world=PHOTO --trajectory=PATH --out=camN.p [--rate_hz=10] "
      "[--noise_std=0] [--seed=1] [--camera_model=equiangular|pinhole] [--hfov_deg=60]",
      "/tools/", &argc, &argv);
  return orientrack::RunTool("render_camera_frames", [] { return orientrack::Run(); });
}
