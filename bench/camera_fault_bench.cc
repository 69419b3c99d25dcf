// Camera faults benchmark: frames rendered from a world photograph along each VICON recording
// with a rig (camera turned against the body, clock offset, motion blur, noise), then faults
// of the kinds camera drivers produce, the timestamps left as they were:
//   misstamped  a burst of frames carrying the images of the frames --burst_shift_s later;
//   frozen      a run of frames repeating the frame before them;
//   both        the two together (the 15 faulty frames);
//   wrong_view  a few frames seen with the camera turned --wrong_view_deg away;
//   dropped     a run of frames missing (a gap; nothing to flag);
//   clean       no fault (nothing may be flagged), and once more with the check off.
// Each case runs vision::SolveVisualInertial with default options; "clean" and "both" once more
// with the consistency check off (what the check costs and what it buys). Per case: frames made faulty, frames flagged
// (dropped by the check as "inconsistent with the gyro" or "repeats frame N"), its true
// positives, precision and recall, and the faulty frames caught (dropped for any reason: the
// front end already finds no verified pair for most mis-stamped frames); the camera error of the other frames (RMS after one constant world rotation, against
// the rendered truth) and the clean run's on the same frames; the time offset against the clean
// run's; the vision solve time (features, matching, check, joint solve) and the check's (with
// the offset search it starts from, which the joint solve's start reuses); the aligned PSNR of
// the panorama along the camera trajectory with every frame (psnr_w: a dropped frame without a
// row slerped from its neighbours) and without the dropped ones (psnrx_w, as make demo stitches).
//
//   camera_fault_bench [--recordings=1,2,3] [--photos=indoor_kiara_2k.jpg] [--cache_dir=DIR]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <gflags/gflags.h>

#include "bench/vision_cases.h"
#include "camera/recording_checks.h"
#include "camera/simulator.h"
#include "core/camera_frames.h"
#include "core/quaternion.h"
#include "core/units.h"
#include "estimator/estimator.h"
#include "io/load.h"
#include "stitch/panorama_geometry.h"
#include "stitch/quality.h"
#include "stitch/stitcher.h"
#include "tools/cli.h"
#include "tools/tool_flags.h"
#include "vision/visual_inertial.h"

DEFINE_string(data_dir, ORIENTRACK_SHARED_DATA_DIR, "shared data folder");
DEFINE_string(photos, "indoor_kiara_2k.jpg", "comma-separated photographs in panorama/");
DEFINE_string(recordings, "1,2,3", "comma-separated ECE recordings (1-9)");
DEFINE_string(camera_rotation_deg, "1.2,-2.0,1.5",
              "rendered R_body_camera as a rotation vector rx,ry,rz [deg]");
DEFINE_double(time_offset_s, -0.020, "rendered camera clock minus VICON clock [s]");
DEFINE_double(exposure_s, 0.008, "rendered exposure (motion blur) [s]");
DEFINE_double(noise_std, 1.5, "rendered pixel noise [8-bit levels]");
DEFINE_double(rate_hz, 10.0, "camera frame rate [Hz]");
DEFINE_bool(photometric_pairs, orientrack::vision::FrontEndOptions().photometric_pairs,
            "frames without a verified pair aligned from their pixels");
DEFINE_bool(photometric_pairs_at_offset,
            orientrack::vision::FrontEndOptions().photometric_pairs_at_offset,
            "align the consecutive frames no pair joins again at the pairs' time offset");
DEFINE_int32(photometric_loop_pairs_per_frame,
             orientrack::vision::FrontEndOptions().photometric_loop_pairs_per_frame,
             "frames chained to their neighbours only: loop pairs aligned per frame (0 = none)");
DEFINE_int32(max_bridged_run_frames,
             orientrack::vision::FrameConsistencyOptions().max_bridged_run_frames,
             "runs of at most this many frames the check drops get bridged (0 = none)");
DEFINE_int32(burst_frames, 10, "mis-stamped frames in the burst");
DEFINE_double(burst_shift_s, 2.0, "the burst carries the images of the frames this much later [s]");
DEFINE_int32(frozen_frames, 5, "frames repeating the frame before them");
DEFINE_int32(wrong_view_frames, 3, "frames seen from a wrong orientation");
DEFINE_double(wrong_view_deg, 3.0, "how far those frames' view is turned [deg]");
DEFINE_int32(dropped_frames, 10, "frames missing in the gap case");
DEFINE_int32(num_threads, 0, "threads for rendering and the front end (0 = all)");
DEFINE_string(cache_dir, "",
              "optional folder keeping the rendered frames between runs (created when missing)");
DEFINE_string(cases, "", "comma-separated cases to run (default: all)");
DEFINE_double(max_sigmas, orientrack::vision::FrameConsistencyOptions().max_sigmas,
              "FrameConsistencyOptions::max_sigmas for the check");

namespace orientrack {
namespace {

constexpr char kTool[] = "camera_fault_bench";

// Frame `from` of `source` copied into frame `to` of `*target`.
void CopyFrame(const CameraRecording& source, int64_t from, int64_t to, CameraRecording* target) {
  const int rows = static_cast<int>(source.frames.shape[0]);
  const int cols = static_cast<int>(source.frames.shape[1]);
  std::vector<uint8_t> buffer(static_cast<size_t>(rows) * cols * 3);
  ExtractFrames(source.frames, from, {buffer.data()}, 0, rows);
  StoreFrames({buffer.data()}, to, 0, rows, &target->frames);
}

// The recording without frames [first, first + count).
CameraRecording WithoutFrames(const CameraRecording& camera, int64_t first, int64_t count) {
  const int rows = static_cast<int>(camera.frames.shape[0]);
  const int cols = static_cast<int>(camera.frames.shape[1]);
  CameraRecording out = MakeCameraRecording(rows, cols, camera.NumFrames() - count);
  out.source = camera.source;
  for (int64_t k = 0, n = 0; k < camera.NumFrames(); ++k) {
    if (k >= first && k < first + count) continue;
    CopyFrame(camera, k, n, &out);
    out.timestamp_s[n++] = camera.timestamp_s[k];
  }
  return out;
}

struct Case {
  std::string name;
  CameraRecording camera;
  std::set<int> faulty;  // frame indices of `camera`
  bool check = true;
};

struct Outcome {
  std::string name;
  int frames = 0, faulty = 0, flagged = 0, true_positives = 0;
  int caught = 0;  // faulty frames dropped for any reason (most mis-stamped: no verified pair)
  double other_error_deg = NAN, clean_other_error_deg = NAN;
  double time_offset_ms = NAN, offset_vs_clean_ms = NAN;
  double vision_s = NAN, check_ms = NAN;
  // Aligned PSNR [dB] of the panorama along the camera trajectory: every frame stitched (a
  // dropped frame without a row is slerped from its neighbours), and the dropped ones excluded.
  double psnr_all_db = NAN, psnr_excluded_db = NAN;
  bool vision_used = false;
};

// stitch::StitchPanorama along `camera_trajectory` without `excluded`, then its PSNR against the
// photograph after the best constant rotation (stitch::AlignedCoveredPsnr).
bool AlignedPsnr(const CameraRecording& camera, const Trajectory& camera_trajectory,
                 const cv::Mat& world, const std::vector<int64_t>& excluded, double* psnr_db,
                 std::string* error) {
  stitch::StitchOptions options;
  options.num_threads = FLAGS_num_threads;
  options.excluded_frames = excluded;
  cv::Mat panorama;
  stitch::StitchReport report;
  stitch::AlignedPsnrResult aligned;
  const stitch::PanoramaGeometry geometry(options.projection, options.width_px, 0.0);
  if (!stitch::StitchPanorama(camera, camera_trajectory, options, &panorama, &report, error) ||
      !stitch::AlignedCoveredPsnr(panorama, world, geometry, &aligned, error)) {
    return false;
  }
  *psnr_db = aligned.psnr.psnr_db;
  return true;
}

bool IsFaultReason(const std::string& reason) {
  return reason == "inconsistent with the gyro" || reason.rfind("repeats frame ", 0) == 0;
}

// Camera error over the frames of `camera_trajectory` whose file timestamps are in `keep_s`
// (rows of the estimate and the truth are at the same file timestamps).
double ErrorOn(const Trajectory& camera_trajectory, const Trajectory& truth,
               const std::set<double>& keep_s) {
  std::map<double, Eigen::Quaterniond> estimate_at;
  for (size_t k = 0; k < camera_trajectory.size(); ++k) {
    if (keep_s.count(camera_trajectory.timestamp_s[k]) > 0) {
      estimate_at[camera_trajectory.timestamp_s[k]] = camera_trajectory.q_world_body[k];
    }
  }
  QuaternionVector est, tru;
  for (size_t k = 0; k < truth.size(); ++k) {
    const auto found = estimate_at.find(truth.timestamp_s[k]);
    if (found == estimate_at.end()) continue;
    est.push_back(found->second);
    tru.push_back(truth.q_world_body[k]);
  }
  return bench::ScoreAligned(est, tru).aligned_rms_deg;
}

bool RunRecording(const cv::Mat& world, const std::string& photo, const std::string& recording,
                  const camera::RenderOptions& render, std::vector<Outcome>* outcomes,
                  std::string* error) {
  const std::string ece = FLAGS_data_dir + "/ece276a/";
  Trajectory vicon;
  ImuRecording imu;
  CalibrationReport calibration;
  size_t late_stamps = 0;
  if (!bench::LoadViconMotion(ece + "viconRot" + recording + ".p", true, &vicon, &late_stamps,
                              error) ||
      !LoadImu(ece + "imuRaw" + recording + ".p", "ece276a", StaticDetectorOptions(), &imu,
               &calibration, error)) {
    return false;
  }
  CameraRecording rendered;
  double render_s = 0.0;
  if (!bench::RenderOrLoad(world, photo, recording, true, vicon, render, FLAGS_cache_dir,
                           &rendered, &render_s, error)) {
    return false;
  }
  const CameraRecording clean =
      bench::TrustedFrames(rendered, bench::TrustedTruthSpans(vicon), render);
  const int64_t n = clean.NumFrames();
  const int64_t shift = std::llround(FLAGS_burst_shift_s * render.rate_hz);
  if (n < shift + 4 * (FLAGS_burst_frames + FLAGS_frozen_frames + FLAGS_dropped_frames)) {
    *error = "only " + std::to_string(n) + " frames";
    return false;
  }
  // Where the faults go: the burst at 30 % of the frames, the frozen run at 60 %, the wrong
  // views at 80 %, the gap at 45 %.
  const int64_t burst_at = n * 3 / 10, frozen_at = n * 6 / 10, wrong_at = n * 8 / 10,
                gap_at = n * 45 / 100;

  std::vector<Case> cases;
  cases.push_back({"clean", clean, {}, true});
  cases.push_back({"clean_unchecked", clean, {}, false});
  Case misstamped{"misstamped", clean, {}, true};
  for (int64_t k = burst_at; k < burst_at + FLAGS_burst_frames; ++k) {
    CopyFrame(clean, k + shift, k, &misstamped.camera);
    misstamped.faulty.insert(static_cast<int>(k));
  }
  Case frozen{"frozen", clean, {}, true};
  for (int64_t k = frozen_at; k < frozen_at + FLAGS_frozen_frames; ++k) {
    CopyFrame(clean, frozen_at - 1, k, &frozen.camera);
    frozen.faulty.insert(static_cast<int>(k));
  }
  Case both{"both", misstamped.camera, misstamped.faulty, true};
  for (int64_t k = frozen_at; k < frozen_at + FLAGS_frozen_frames; ++k) {
    CopyFrame(clean, frozen_at - 1, k, &both.camera);
    both.faulty.insert(static_cast<int>(k));
  }
  Case unchecked = both;
  unchecked.name = "both_unchecked";
  unchecked.check = false;
  // Wrong views: the same instants rendered with the rig turned by wrong_view_deg about a
  // horizontal axis (a sub-trajectory around them, so that only those frames are rendered).
  Case wrong{"wrong_view", clean, {}, true};
  {
    camera::RenderOptions turned = render;
    turned.camera_rotation_deg += Eigen::Vector3d(0.0, FLAGS_wrong_view_deg, 0.0);
    const double first_s = clean.timestamp_s[wrong_at - 1] - render.time_offset_s;
    const double last_s =
        clean.timestamp_s[wrong_at + FLAGS_wrong_view_frames] - render.time_offset_s;
    Trajectory window;
    Eigen::Quaterniond q;
    if (!vicon.Interpolate(first_s, &q)) {
      *error = "wrong-view window outside VICON";
      return false;
    }
    window.timestamp_s.push_back(first_s);
    window.q_world_body.push_back(q);
    for (size_t k = 0; k < vicon.size(); ++k) {
      if (vicon.timestamp_s[k] <= first_s || vicon.timestamp_s[k] >= last_s) continue;
      window.timestamp_s.push_back(vicon.timestamp_s[k]);
      window.q_world_body.push_back(vicon.q_world_body[k]);
    }
    if (!vicon.Interpolate(last_s, &q)) {
      *error = "wrong-view window outside VICON";
      return false;
    }
    window.timestamp_s.push_back(last_s);
    window.q_world_body.push_back(q);
    CameraRecording views;
    camera::RenderReport report;
    if (!camera::RenderCameraFrames(world, window, turned, &views, &report, error)) return false;
    for (int64_t v = 0; v < views.NumFrames(); ++v) {
      for (int64_t k = wrong_at; k < wrong_at + FLAGS_wrong_view_frames; ++k) {
        if (std::abs(views.timestamp_s[v] - clean.timestamp_s[k]) > 1e-6) continue;
        CopyFrame(views, v, k, &wrong.camera);
        wrong.faulty.insert(static_cast<int>(k));
      }
    }
  }
  Case dropped{"dropped", WithoutFrames(clean, gap_at, FLAGS_dropped_frames), {}, true};
  cases.push_back(std::move(misstamped));
  cases.push_back(std::move(frozen));
  cases.push_back(std::move(both));
  cases.push_back(std::move(unchecked));
  cases.push_back(std::move(wrong));
  cases.push_back(std::move(dropped));

  const camera::CameraModel model{camera::CameraModelOptions()};
  const EstimatorOptions options =
      EstimatorOptions::ForSensor("ece276a", calibration.static_period.found);
  Trajectory clean_trajectory;
  double clean_offset_s = NAN;
  const std::vector<std::string> wanted = SplitCommaList(FLAGS_cases);
  for (const Case& c : cases) {
    if (!wanted.empty() && c.name != "clean" &&
        std::find(wanted.begin(), wanted.end(), c.name) == wanted.end()) {
      continue;
    }
    vision::VisualInertialOptions vio;
    vio.front_end.num_threads = FLAGS_num_threads;
    vio.check_consistency = c.check;
    vio.front_end.photometric_pairs = FLAGS_photometric_pairs;
    vio.front_end.photometric_pairs_at_offset = FLAGS_photometric_pairs_at_offset;
    vio.front_end.photometric_loop_pairs_per_frame = FLAGS_photometric_loop_pairs_per_frame;
    vio.consistency.max_bridged_run_frames = FLAGS_max_bridged_run_frames;
    vio.consistency.max_sigmas = FLAGS_max_sigmas;
    EstimatorResult joint;
    CameraSolution solution;
    vision::VisualInertialReport report;
    if (!vision::SolveVisualInertial(imu, c.camera, model, options, vio, &joint, &solution,
                                     &report, error)) {
      return false;
    }
    Outcome out;
    out.name = c.name;
    out.vision_used = report.vision_used;
    out.frames = static_cast<int>(c.camera.NumFrames());
    out.faulty = static_cast<int>(c.faulty.size());
    std::string false_flags, unpaired;
    for (const auto& [frame, reason] : report.frames_dropped) {
      if (reason == "no verified pair" || reason == "no features") {
        unpaired += " " + std::to_string(frame);
      }
      const bool faulty = c.faulty.count(frame) > 0;
      if (faulty) ++out.caught;
      if (!IsFaultReason(reason)) continue;
      ++out.flagged;
      if (faulty) {
        ++out.true_positives;
      } else {
        false_flags += " " + std::to_string(frame);
      }
    }
    if (!unpaired.empty()) {
      std::fprintf(stderr, "%s: recording %s %s: frames without a verified pair:%s\n", kTool,
                   recording.c_str(), c.name.c_str(), unpaired.c_str());
    }
    if (!false_flags.empty()) {
      std::fprintf(stderr, "%s: recording %s %s: frames flagged but not faulty:%s\n", kTool,
                   recording.c_str(), c.name.c_str(), false_flags.c_str());
    }
    const Trajectory truth = bench::CameraTruth(vicon, c.camera.timestamp_s, render);
    std::set<double> others;
    for (int64_t k = 0; k < c.camera.NumFrames(); ++k) {
      if (c.faulty.count(static_cast<int>(k)) == 0) others.insert(c.camera.timestamp_s[k]);
    }
    out.other_error_deg = ErrorOn(solution.camera_trajectory, truth, others);
    if (c.name == "clean") {
      clean_trajectory = solution.camera_trajectory;
      clean_offset_s = solution.time_offset_s;
    }
    out.clean_other_error_deg = ErrorOn(clean_trajectory, truth, others);
    out.time_offset_ms = 1e3 * solution.time_offset_s;
    out.offset_vs_clean_ms = 1e3 * (solution.time_offset_s - clean_offset_s);
    out.vision_s = report.vision_features_s + report.vision_matching_s +
                   report.consistency_check_s + report.solve_time_s;
    out.check_ms = 1e3 * report.consistency_check_s;
    std::vector<int64_t> excluded;
    for (const auto& [frame, reason] : report.frames_dropped) excluded.push_back(frame);
    if (!AlignedPsnr(c.camera, solution.camera_trajectory, world, {}, &out.psnr_all_db, error) ||
        !AlignedPsnr(c.camera, solution.camera_trajectory, world, excluded,
                     &out.psnr_excluded_db, error)) {
      return false;
    }
    std::fprintf(stderr, "%s: %s recording %s %s: flagged %d (%d of %d faulty), others %.3f deg\n",
                 kTool, photo.c_str(), recording.c_str(), c.name.c_str(), out.flagged,
                 out.true_positives, out.faulty, out.other_error_deg);
    outcomes->push_back(out);
  }
  return true;
}

int Run() {
  camera::RenderOptions render;
  render.rate_hz = FLAGS_rate_hz;
  render.noise_std = FLAGS_noise_std;
  render.time_offset_s = FLAGS_time_offset_s;
  render.exposure_s = FLAGS_exposure_s;
  render.num_threads = FLAGS_num_threads;
  if (!ParseVector3(FLAGS_camera_rotation_deg, &render.camera_rotation_deg)) {
    return FailFlag(kTool, "camera_rotation_deg", FLAGS_camera_rotation_deg,
                    "must be three finite numbers rx,ry,rz");
  }
  if (FLAGS_burst_frames < 1 || FLAGS_frozen_frames < 1 || FLAGS_wrong_view_frames < 1 ||
      FLAGS_dropped_frames < 1 || !(FLAGS_burst_shift_s > 0)) {
    return FailFlag(kTool, "burst_frames", std::to_string(FLAGS_burst_frames),
                    "fault counts must be >= 1 and --burst_shift_s > 0");
  }
  std::string error;
  if (!render.IsValid(&error)) return FailOptions(kTool, error);
  std::printf("camera_fault_bench: rig R_body_camera (%.2f, %.2f, %.2f) deg, offset %+.1f ms, "
              "exposure %.1f ms, noise %.2f levels, %.1f Hz; burst %d frames +%.1f s, frozen %d, "
              "wrong view %d x %.1f deg, gap %d\n",
              render.camera_rotation_deg.x(), render.camera_rotation_deg.y(),
              render.camera_rotation_deg.z(), 1e3 * render.time_offset_s,
              1e3 * render.exposure_s, render.noise_std, render.rate_hz, FLAGS_burst_frames,
              FLAGS_burst_shift_s, FLAGS_frozen_frames, FLAGS_wrong_view_frames,
              FLAGS_wrong_view_deg, FLAGS_dropped_frames);
  for (const std::string& photo : SplitCommaList(FLAGS_photos)) {
    cv::Mat world;
    if (!camera::LoadWorldImage(FLAGS_data_dir + "/panorama/" + photo, &world, &error)) {
      return Fail(kTool, error);
    }
    std::printf("\n## %s\n%-4s %-16s %6s %6s %7s %4s %6s %6s %6s %9s %9s %9s %9s %8s %8s %4s "
                "%7s %7s\n",
                photo.c_str(), "rec", "case", "frames", "faulty", "flagged", "tp", "prec",
                "recall", "caught", "others_deg", "clean_deg", "offset_ms", "d_off_ms", "vision_s",
                "check_ms", "vis", "psnr_w", "psnrx_w");
    for (const std::string& recording : SplitCommaList(FLAGS_recordings)) {
      std::vector<Outcome> outcomes;
      if (!RunRecording(world, photo, recording, render, &outcomes, &error)) {
        return Fail(kTool, photo + ", recording " + recording + ": " + error);
      }
      for (const Outcome& o : outcomes) {
        const double precision = o.flagged > 0 ? double(o.true_positives) / o.flagged : NAN;
        const double recall = o.faulty > 0 ? double(o.true_positives) / o.faulty : NAN;
        std::printf("%-4s %-16s %6d %6d %7d %4d %6.2f %6.2f %6d %9.3f %9.3f %9.2f %9.2f %8.2f "
                    "%8.2f %4s %7.2f %7.2f\n",
                    recording.c_str(), o.name.c_str(), o.frames, o.faulty, o.flagged,
                    o.true_positives, precision, recall, o.caught, o.other_error_deg,
                    o.clean_other_error_deg, o.time_offset_ms, o.offset_vs_clean_ms, o.vision_s,
                    o.check_ms, o.vision_used ? "yes" : "no", o.psnr_all_db, o.psnr_excluded_db);
      }
      std::fflush(stdout);
    }
  }
  return 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags(
      "camera_fault_bench",
      "camera_fault_bench [--recordings=1,2,3] [--photos=...] [--cache_dir=DIR]", "/bench/",
      &argc, &argv);
  return orientrack::RunTool("camera_fault_bench", [] { return orientrack::Run(); });
}
