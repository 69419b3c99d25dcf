// Stitcher benchmark on real motion: frames rendered from the panorama photographs along the
// VICON recordings, stitched back with the same trajectory (and optionally with solved ones).
//
//   stitch_bench [--photos=indoor_kiara_2k.jpg,...] [--recordings=1,2] [--width_px=1920]
//                [--blends=average,feather,multiband] [--trajectory_csv_dir=DIR]
//
// Per (photo, recording) it prints frames, Mpx/s of camera frames through the stitcher (reading
// and rendering excluded; wall time, and per CPU-second of all threads, which a shared machine
// does not distort: an idle 2-core machine runs at about twice the Mpx/cpu_s) for each blend, and the PSNR of the covered pixels against the
// photograph resampled to the panorama's size. With --trajectory_csv_dir it also stitches with
// DIR/trajN.csv (solved) and DIR/gyroN.csv (plain gyro integration) when present.
#include <sys/stat.h>

#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include <gflags/gflags.h>

#include "camera/simulator.h"
#include "io/csv.h"
#include "io/load.h"
#include "stitch/quality.h"
#include "stitch/stitcher.h"
#include "tools/cli.h"
#include "tools/tool_flags.h"

DEFINE_string(data_dir, ORIENTRACK_SHARED_DATA_DIR, "shared data folder");
DEFINE_string(photos, "indoor_kiara_2k.jpg", "comma-separated photographs in panorama/");
DEFINE_string(recordings, "1,2", "comma-separated VICON recording numbers (viconRotN.p)");
DEFINE_int32(width_px, 1920, "panorama width [px]");
DEFINE_string(blends, "average,feather,multiband", "comma-separated blend modes");
DEFINE_double(rate_hz, 10.0, "camera frame rate [Hz]");
DEFINE_double(noise_std, 0.0, "camera noise [8-bit levels]");
DEFINE_int32(repeats, 3, "stitch runs per blend (the fastest is reported)");
DEFINE_string(trajectory_csv_dir, "", "optional folder with trajN.csv / gyroN.csv");
DEFINE_string(save_dir, "", "optional folder for the panoramas (PNG)");

namespace orientrack {
namespace {

bool Exists(const std::string& path) {
  struct stat info;
  return stat(path.c_str(), &info) == 0;
}

// Fastest of --repeats runs; false on failure (printed).
bool TimedStitch(const CameraRecording& camera, const Trajectory& trajectory,
                 const stitch::StitchOptions& options, const cv::Mat& reference,
                 double* mpx_per_s, double* mpx_per_cpu_s, double* psnr_db, cv::Mat* panorama) {
  stitch::StitchReport report;
  std::string error;
  double best_s = 1e30, best_cpu_s = 1e30;
  for (int run = 0; run < std::max(1, FLAGS_repeats); ++run) {
    const std::clock_t cpu_start = std::clock();
    if (!stitch::StitchPanorama(camera, trajectory, options, panorama, &report, &error)) {
      std::fprintf(stderr, "stitch_bench: error: %s\n", error.c_str());
      return false;
    }
    best_cpu_s = std::min(best_cpu_s, static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC);
    best_s = std::min(best_s, report.stitch_time_s);
  }
  *mpx_per_s = report.megapixels / best_s;
  *mpx_per_cpu_s = report.megapixels / best_cpu_s;
  stitch::PsnrResult psnr;
  if (!stitch::CoveredPsnr(*panorama, reference, &psnr, &error)) {
    std::fprintf(stderr, "stitch_bench: error: %s\n", error.c_str());
    return false;
  }
  *psnr_db = psnr.psnr_db;
  return true;
}

int Run() {
  std::vector<stitch::BlendMode> blends;
  for (const std::string& name : SplitCommaList(FLAGS_blends)) {
    stitch::BlendMode mode;
    if (!stitch::ParseBlendMode(name, &mode)) {
      std::fprintf(stderr, "stitch_bench: error: --blends=%s: unknown blend '%s'\n",
                   FLAGS_blends.c_str(), name.c_str());
      return 2;
    }
    blends.push_back(mode);
  }
  const stitch::PanoramaGeometry geometry(stitch::PanoramaProjection::kEquirectangular,
                                          FLAGS_width_px, 0);
  std::printf("%-26s %-4s %-10s %6s %8s", "photo", "rec", "trajectory", "frames", "render_s");
  for (const stitch::BlendMode mode : blends) {
    const std::string name = stitch::BlendModeName(mode);
    std::printf(" %14s %14s %8s", (name + "_Mpx/s").c_str(), (name + "_Mpx/cpu_s").c_str(),
                "PSNR_dB");
  }
  std::printf("\n");
  for (const std::string& photo : SplitCommaList(FLAGS_photos)) {
    std::string error;
    cv::Mat world;
    if (!camera::LoadWorldImage(FLAGS_data_dir + "/panorama/" + photo, &world, &error)) {
      std::fprintf(stderr, "stitch_bench: error: %s\n", error.c_str());
      return 1;
    }
    cv::Mat reference;
    if (!stitch::MakeReferencePanorama(world, geometry, &reference, &error)) {
      std::fprintf(stderr, "stitch_bench: error: %s\n", error.c_str());
      return 1;
    }
    for (const std::string& recording : SplitCommaList(FLAGS_recordings)) {
      Trajectory vicon;
      const std::string vicon_path = FLAGS_data_dir + "/ece276a/viconRot" + recording + ".p";
      if (!LoadTrajectory(vicon_path, &vicon, &error)) {
        std::fprintf(stderr, "stitch_bench: error: %s\n", error.c_str());
        return 1;
      }
      camera::RenderOptions render;
      render.rate_hz = FLAGS_rate_hz;
      render.noise_std = FLAGS_noise_std;
      CameraRecording camera;
      camera::RenderReport render_report;
      if (!camera::RenderCameraFrames(world, vicon, render, &camera, &render_report, &error)) {
        std::fprintf(stderr, "stitch_bench: error: %s\n", error.c_str());
        return 1;
      }
      camera.source = "rendered from " + photo;
      std::vector<std::pair<std::string, std::string>> trajectories = {{"vicon", vicon_path}};
      if (!FLAGS_trajectory_csv_dir.empty()) {
        for (const char* kind : {"traj", "gyro"}) {
          const std::string path = FLAGS_trajectory_csv_dir + "/" + kind + recording + ".csv";
          if (Exists(path)) trajectories.push_back({kind == std::string("traj") ? "solved" : "gyro", path});
        }
      }
      for (const auto& [label, path] : trajectories) {
        Trajectory trajectory;
        if (!LoadTrajectory(path, &trajectory, &error)) {
          std::fprintf(stderr, "stitch_bench: error: %s\n", error.c_str());
          return 1;
        }
        std::printf("%-26s %-4s %-10s %6lld %8.2f", photo.c_str(), recording.c_str(),
                    label.c_str(), static_cast<long long>(camera.NumFrames()),
                    render_report.render_time_s);
        for (const stitch::BlendMode mode : blends) {
          stitch::StitchOptions options;
          options.width_px = FLAGS_width_px;
          options.blend = mode;
          double mpx_per_s = 0, mpx_per_cpu_s = 0, psnr_db = 0;
          cv::Mat panorama;
          if (!TimedStitch(camera, trajectory, options, reference, &mpx_per_s, &mpx_per_cpu_s,
                           &psnr_db, &panorama)) {
            return 1;
          }
          std::printf(" %14.1f %14.1f %8.2f", mpx_per_s, mpx_per_cpu_s, psnr_db);
          std::fflush(stdout);
          if (!FLAGS_save_dir.empty()) {
            const std::string out = FLAGS_save_dir + "/" + photo + "_" + recording + "_" + label +
                                    "_" + stitch::BlendModeName(mode) + ".png";
            if (!stitch::WritePanoramaPng(out, panorama, &error)) {
              std::fprintf(stderr, "stitch_bench: error: %s\n", error.c_str());
            }
          }
        }
        std::printf("\n");
      }
    }
  }
  return 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags(
      "stitch_bench", "stitch_bench [--photos=...] [--recordings=1,2] [--trajectory_csv_dir=DIR]",
      "/bench/", &argc, &argv);
  return orientrack::RunTool("stitch_bench", [] { return orientrack::Run(); });
}
