// stitch_panorama --cam=camN.p --trajectory=PATH --out=pano.png [--width_px=1920]
//   [--projection=equirectangular|cylindrical] [--blend=average|feather|multiband]
//   [--summary=stitch.json] [--reference=PHOTO] [--exclude_frames_from=summary.json]
// Camera frames + an orientation trajectory (solved CSV or VICON file) -> RGBA panorama PNG.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include <gflags/gflags.h>

#include "camera/recording_checks.h"
#include "camera/simulator.h"
#include "core/atomic_file.h"
#include "core/units.h"
#include "io/camera_files.h"
#include "io/json.h"
#include "io/load.h"
#include "stitch/quality.h"
#include "stitch/report_json.h"
#include "stitch/stitcher.h"
#include "tools/camera_flags.h"
#include "tools/cli.h"
#include "tools/interrupt.h"
#include "tools/output_paths.h"
#include "tools/tool_flags.h"

DEFINE_string(cam, "", "camera frames: camN.p, a folder of images with timestamps.csv (or the "
                       "ASL layout's cam0/), or a video file with --cam_timestamps");
DEFINE_string(cam_timestamps, "", "the frames' timestamps, CSV with header frame,t (t in "
                                  "seconds): needed for a video (frame 0, 1, ... in order, every "
                                  "frame once); for a folder it replaces timestamps.csv");
DEFINE_string(trajectory, "", "orientation trajectory: CSV t,qw,qx,qy,qz or a VICON file");
DEFINE_bool(repair_late_stamps, false,
            "put the trajectory's late stamps back on its period (as render_camera_frames "
            "--repair_late_stamps rendered the frames)");
DEFINE_string(out, "", "output panorama PNG (RGBA, written atomically); must end in .png");
DEFINE_int32(width_px, 1920, "panorama width [px], even, in [8, 65536]");
DEFINE_string(projection, "equirectangular", "equirectangular or cylindrical");
DEFINE_double(cylindrical_max_elevation_deg, 60.0, "cylindrical extent: +-this elevation [deg]");
DEFINE_string(blend, "feather", "average, feather or multiband");
DEFINE_int32(multiband_num_bands, 5, "pyramid levels for --blend=multiband, in [1, 10]");
DEFINE_int32(num_threads, 0, "worker threads, 0 = all cores");
DEFINE_string(summary, "", "optional JSON summary file");
DEFINE_string(exclude_frames_from, "",
              "optional summary JSON of the vision-aided solve (solve_trajectory --cam "
              "--summary): the frames it lists in frames_dropped are not stitched. Their camera "
              "trajectory rows are the gyro's bridge (no verified pair) or absent, when they would "
              "be slerped from their neighbours (frames that contradict the gyro)");
DEFINE_string(reference, "",
              "optional equirectangular world photograph the frames were rendered from: the "
              "summary gets psnr_db, the PSNR of the covered pixels against it (no alignment), and "
              "psnr_aligned_db with alignment_rotation_deg, after the one constant rotation of "
              "the panorama that fits it best");

namespace orientrack {
namespace {

constexpr char kTool[] = "stitch_panorama";

// The frame indices of a solve summary's frames_dropped ([{frame, reason}], vision's ToJson), of
// a camera recording of num_frames frames (the summary's `frames` must say as many: else it is
// another recording's).
[[nodiscard]] bool ReadFramesDropped(const std::string& path, int64_t num_frames,
                                     std::vector<int64_t>* frames, std::string* error) {
  nlohmann::ordered_json summary;
  if (!ReadJsonObjectFile(path, &summary, error)) return false;
  int summary_frames = 0;
  std::string field_error;
  if (!ReadJsonField(summary, "frames", &summary_frames, &field_error)) {
    *error = path + ": " + field_error + " (not the summary of a solve with --cam?)";
    return false;
  }
  if (summary_frames != num_frames) {
    *error = path + ": key 'frames' = " + std::to_string(summary_frames) +
             ": the summary is of a camera recording of another length (--cam has " +
             std::to_string(num_frames) + " frames)";
    return false;
  }
  const auto dropped = summary.find("frames_dropped");
  if (dropped == summary.end()) {
    *error = path + ": key 'frames_dropped': missing (not the summary of a solve with --cam?)";
    return false;
  }
  if (!dropped->is_array()) {
    *error = path + ": key 'frames_dropped': expected an array of {frame, reason}";
    return false;
  }
  for (size_t i = 0; i < dropped->size(); ++i) {
    const nlohmann::ordered_json& entry = (*dropped)[i];
    const std::string element = path + ": key 'frames_dropped' element " + std::to_string(i);
    int frame = -1;
    if (!entry.is_object()) {
      *error = element + ": expected an object {frame, reason}";
      return false;
    }
    if (!ReadJsonField(entry, "frame", &frame, &field_error)) {
      *error = element + ": " + field_error;
      return false;
    }
    if (frame < 0 || frame >= num_frames) {
      *error = element + ": key 'frame' = " + std::to_string(frame) + ": must be in [0, " +
               std::to_string(num_frames) + ") (--cam's frames)";
      return false;
    }
    frames->push_back(frame);
  }
  return true;
}

int Run() {
  if (FLAGS_cam.empty()) return FailFlag(kTool, "cam", "", "is required");
  if (FLAGS_trajectory.empty()) return FailFlag(kTool, "trajectory", "", "is required");
  if (FLAGS_out.empty()) return FailFlag(kTool, "out", "", "is required");
  if (!HasExtension(FLAGS_out, ".png")) {
    return FailFlag(kTool, "out", FLAGS_out, "must end in .png (the panorama is written as PNG)");
  }
  if (const int status = CheckOutputFileFlag(kTool, "out", FLAGS_out); status != 0) return status;
  if (const int status = CheckOutputFileFlag(kTool, "summary", FLAGS_summary); status != 0) {
    return status;
  }
  if (const int status = CheckOutputsAreNotInputs(kTool,
                                                  {{"cam", FLAGS_cam},
                                                   {"cam_timestamps", FLAGS_cam_timestamps},
                                                   {"trajectory", FLAGS_trajectory},
                                                   {"reference", FLAGS_reference},
                                                   {"exclude_frames_from",
                                                    FLAGS_exclude_frames_from}},
                                                  {{"out", FLAGS_out}, {"summary", FLAGS_summary}});
      status != 0) {
    return status;
  }
  stitch::StitchOptions options;
  if (!stitch::ParsePanoramaProjection(FLAGS_projection, &options.projection)) {
    return FailFlag(kTool, "projection", FLAGS_projection, "must be equirectangular or cylindrical");
  }
  if (!stitch::ParseBlendMode(FLAGS_blend, &options.blend)) {
    return FailFlag(kTool, "blend", FLAGS_blend, "must be average, feather or multiband");
  }
  if (const int status = CameraModelOptionsFromFlags(kTool, &options.camera); status != 0) {
    return status;
  }
  options.width_px = FLAGS_width_px;
  options.cylindrical_max_elevation_deg = FLAGS_cylindrical_max_elevation_deg;
  options.multiband_num_bands = FLAGS_multiband_num_bands;
  options.num_threads = FLAGS_num_threads;
  std::string error;
  if (!options.camera.IsValid(&error) || !options.IsValid(&error)) {
    return FailOptions(kTool, error);
  }
  InstallInterruptHandler();

  const auto read_start = std::chrono::steady_clock::now();
  cv::Mat reference;  // in the panorama's geometry
  cv::Mat world;
  if (!FLAGS_reference.empty()) {
    if (!camera::LoadWorldImage(FLAGS_reference, &world, &error)) return Fail(kTool, error);
    const stitch::PanoramaGeometry geometry(options.projection, options.width_px,
                                            kDegToRad * options.cylindrical_max_elevation_deg);
    if (!stitch::MakeReferencePanorama(world, geometry, &reference, &error)) {
      return Fail(kTool, FLAGS_reference + ": " + error);
    }
  }
  CameraRecording camera;
  if (!LoadCameraFrames(FLAGS_cam, FLAGS_cam_timestamps, &camera, &error)) {
    return Fail(kTool, error);
  }
  if (camera.source.empty()) camera.source = FLAGS_cam;
  Trajectory trajectory;
  if (!LoadTrajectory(FLAGS_trajectory, &trajectory, &error)) return Fail(kTool, error);
  if (!FLAGS_exclude_frames_from.empty() &&
      !ReadFramesDropped(FLAGS_exclude_frames_from, camera.NumFrames(), &options.excluded_frames,
                         &error)) {
    return Fail(kTool, error);
  }
  if (FLAGS_repair_late_stamps) {
    std::fprintf(stderr, "%s: %zu late stamp(s) of %s repaired\n", kTool,
                 RepairLateTimestamps(&trajectory), FLAGS_trajectory.c_str());
  }
  const double read_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - read_start).count();
  // The camera: the calibration file's (--camera_calibration, or the one beside the frames)
  // unless the camera model flags are given; else the flags' at the frames' size.
  std::optional<camera::CameraCalibration> calibration;
  if (const int status = CameraCalibrationFromFlags(kTool, FLAGS_cam, &calibration); status != 0) {
    return status;
  }
  if (!camera::CameraModelForRecording(
          camera, options.camera, calibration && !CameraModelFlagsGiven() ? &*calibration : nullptr,
          &options.camera, &error) ||
      !camera::ValidateCameraRecording(camera, camera::CameraModel(options.camera), &error)) {
    return Fail(kTool, error);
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
  cv::Mat panorama;
  stitch::StitchReport report;
  options.cancelled = InterruptRequested;
  if (!stitch::StitchPanorama(camera, trajectory, options, &panorama, &report, &error)) {
    if (InterruptRequested()) return FailInterrupted(kTool);
    // Errors about the recording already name it; the others get the file prepended.
    return Fail(kTool, error.rfind(camera.source, 0) == 0 ? error : camera.source + ": " + error);
  }
  if (report.frames_excluded > 0) {
    std::fprintf(stderr, "%s: %lld of %lld frames excluded (frames_dropped of %s)\n", kTool,
                 static_cast<long long>(report.frames_excluded),
                 static_cast<long long>(report.frames), FLAGS_exclude_frames_from.c_str());
  }
  if (report.frames_skipped > 0) {
    std::fprintf(stderr, "%s: %lld of %lld frames lie outside the trajectory and were skipped\n",
                 kTool, static_cast<long long>(report.frames_skipped),
                 static_cast<long long>(report.frames));
  }
  stitch::PsnrResult psnr;
  stitch::AlignedPsnrResult aligned;
  if (!reference.empty()) {
    const stitch::PanoramaGeometry geometry(options.projection, options.width_px,
                                            kDegToRad * options.cylindrical_max_elevation_deg);
    if (!stitch::CoveredPsnr(panorama, reference, &psnr, &error) ||
        !stitch::AlignedCoveredPsnr(panorama, world, geometry, &aligned, &error)) {
      return Fail(kTool, FLAGS_reference + ": " + error);
    }
  }
  if (InterruptRequested()) return FailInterrupted(kTool);
  if (!stitch::WritePanoramaPng(FLAGS_out, panorama, &error)) return Fail(kTool, error);

  nlohmann::ordered_json summary;
  summary["cam"] = FLAGS_cam;
  summary["trajectory"] = FLAGS_trajectory;
  summary["out"] = FLAGS_out;
  summary["exclude_frames_from"] = FLAGS_exclude_frames_from;
  summary.update(stitch::ToJson(report, options));
  summary["read_time_s"] = read_time_s;
  if (!reference.empty()) {
    summary["reference"] = FLAGS_reference;
    summary["psnr_db"] = psnr.psnr_db;
    summary["psnr_aligned_db"] = aligned.psnr.psnr_db;
    summary["alignment_rotation_deg"] = {aligned.alignment_rotation_deg.x(),
                                         aligned.alignment_rotation_deg.y(),
                                         aligned.alignment_rotation_deg.z()};
    summary["psnr_covered_pixels"] = psnr.covered_pixels;
    summary["alignment_evaluations"] = aligned.evaluations;
    summary["alignment_time_s"] = aligned.time_s;
  }
  const std::string line = JsonToText(summary, /*one_line=*/true);
  std::printf("%s\n", line.c_str());
  if (!FLAGS_summary.empty() &&
      !WriteFileAtomically(FLAGS_summary, JsonToText(summary, /*one_line=*/false) + "\n", &error)) {
    return Fail(kTool, error);
  }
  return 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags(
      "stitch_panorama",
      "stitch_panorama --cam=camN.p --trajectory=PATH --out=pano.png [--width_px=1920] "
      "[--projection=equirectangular|cylindrical] [--blend=average|feather|multiband] "
      "[--summary=stitch.json] [--reference=PHOTO] [--exclude_frames_from=summary.json]",
      "/tools/", &argc, &argv);
  return orientrack::RunTool("stitch_panorama", [] { return orientrack::Run(); });
}
