// Vision-aided orientation benchmark (issue 9's tables) on real motion: camera frames rendered
// from a world photograph along each VICON recording with a rig of the kind (camera turned
// against the body, camera clock offset, motion blur, pixel noise), then the IMU-only solve
// (EstimateTrajectory) and the vision-aided one (vision::SolveVisualInertial, default options)
// scored against the truth.
//
//   vision_bench [--recordings=1,2,3|all] [--photos=indoor_kiara_2k.jpg,...]
//                [--camera_rotation_deg=2,-1.5,1] [--time_offset_s=0.035] [--exposure_s=0.008]
//                [--noise_std=1.5] [--rate_hz=10] [--cache_dir=DIR] [--dump_dir=DIR]
//                [--initialise_from_pairs=false] [--observations_per_frame=40,80,160]
//                [--imu=course|simulated] [--estimator_options=field=value,...]
//
// Per photo four tables, one row per recording plus the mean of the rows:
//  A. accuracy [deg RMS]. Camera: each frame's estimated world <- camera against the truth
//     R_world_body(t_file - offset) * R_body_camera (VICON, true rig), raw and after the best
//     constant world rotation (the chordal mean of the world-frame errors R_est R_true^T). For
//     IMU-only the prediction is the IMU-only trajectory at t_file times the prior rig (identity).
//     Body: the trajectory against VICON with eval's figures (total and heading after the
//     constant heading offset, inclination), after the best constant world rotation, and after
//     the IMU's clock lag plus constant world and body rotations (R_est ~ A R_vicon B: the real
//     IMU sits about 1 deg off its VICON body frame, which no world rotation removes).
//  B. rig and panorama: extrinsic error angle(R_body_camera est vs true) [deg], also after the
//     IMU's mounting B (the camera is rendered against the VICON body, the solve sees the IMU's:
//     B R_body_camera_est ~ R_body_camera_true); the estimated time offset and its error against
//     the rendered offset [ms], and against the rendered offset minus the IMU's clock lag (the
//     real IMU lags its VICON by about 30 ms; measured on the IMU-only solve); PSNR [dB] of
//     stitch::StitchPanorama with the camera trajectory against the photo (CoveredPsnr), raw and
//     with the camera trajectory turned by the inverse of its best constant world rotation (the
//     issue scores after the best constant rotation of the whole panorama), for IMU-only, vision
//     and the true camera trajectory (the ceiling).
//  C. front end and time: frames, used, dropped, verified pairs, loop pairs, tracks, whether
//     vision was used, stage times [s] (features, matching, joint solve, IMU-only solve) and the
//     end-to-end SolveVisualInertial wall and CPU time (reading and rendering excluded).
//  D. the frames without a verified pair left out (their camera trajectory rows are the gyro's
//     bridge): how many, the camera error over all frames (A's camV_w) and over the verified ones,
//     and the aligned PSNR (B's psnrV_w) against the panorama stitched without every dropped frame
//     (StitchOptions::excluded_frames = the report's frames_dropped, as make demo does).
// With several --observations_per_frame values: the tables for each, then the
// leave-one-recording-out choice among them (camera error, within the speed target).
#include <gflags/gflags.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "bench/shared_data.h"
#include "bench/vision_cases.h"
#include "camera/recording_checks.h"
#include "camera/simulator.h"
#include "core/calibration.h"
#include "core/camera_frames.h"
#include "core/imu_simulator.h"
#include "core/nearest_rotation.h"
#include "core/quaternion.h"
#include "core/units.h"
#include "estimator/estimator.h"
#include "eval/metrics.h"
#include "io/camera_files.h"
#include "io/load.h"
#include "io/parse_number.h"
#include "stitch/quality.h"
#include "stitch/stitcher.h"
#include "tools/cli.h"
#include "tools/tool_flags.h"
#include "vision/visual_inertial.h"

DEFINE_string(data_dir, ORIENTRACK_SHARED_DATA_DIR, "shared data folder");
DEFINE_string(photos, "indoor_kiara_2k.jpg", "comma-separated photographs in panorama/");
DEFINE_string(recordings, "1,2,3",
              "comma-separated course recording numbers (imuRawN.p + viconRotN.p), or 'all' (1-9)");
DEFINE_string(camera_rotation_deg, "2.0,-1.5,1.0",
              "true R_body_camera of the rendered rig, rotation vector rx,ry,rz [deg]");
DEFINE_double(time_offset_s, 0.035, "rendered camera clock minus VICON clock [s]");
DEFINE_double(exposure_s, 0.008, "rendered exposure (motion blur) [s]");
DEFINE_double(noise_std, 1.5, "rendered pixel noise [8-bit levels]");
DEFINE_double(rate_hz, 10.0, "camera frame rate [Hz]");
DEFINE_int32(width_px, 1920, "panorama width for the PSNR [px]");
DEFINE_int32(num_threads, 0, "threads for rendering, the front end and stitching (0 = all)");
DEFINE_bool(photometric_pairs, orientrack::vision::FrontEndOptions().photometric_pairs,
            "frames without a verified pair aligned from their pixels");
DEFINE_bool(photometric_pairs_at_offset,
            orientrack::vision::FrontEndOptions().photometric_pairs_at_offset,
            "align the consecutive frames no pair joins again at the pairs' time offset");
DEFINE_int32(photometric_loop_pairs_per_frame,
             orientrack::vision::FrontEndOptions().photometric_loop_pairs_per_frame,
             "frames chained to their neighbours only: loop pairs aligned per frame (0 = none)");
DEFINE_string(segment_bridge_start_step_deg, "",
              "FrontEndOptions::segment_bridge_start_step_deg: gyro dropouts bridged from the "
              "camera's turn continued, and from starts this far apart [deg] (0 = not bridged; "
              "empty: its default); several, comma-separated: the tables for each, then the "
              "leave-one-recording-out choice among them by camera error");
DEFINE_int32(max_bridged_run_frames,
             orientrack::vision::FrameConsistencyOptions().max_bridged_run_frames,
             "runs of at most this many frames the check drops get bridged (0 = none)");
DEFINE_double(photometric_min_gradient,
              orientrack::vision::PhotometricOptions().min_gradient,
              "photometric pairs: textured pixels' least gradient [levels per pixel]");
DEFINE_double(photometric_max_correction_deg,
              orientrack::vision::PhotometricOptions().max_correction_deg,
              "photometric pairs: largest move from the IMU's relative rotation [deg]");
DEFINE_double(world_blur_deg, 0.0,
              "Gaussian blur of the photograph (sigma, degrees of azimuth; 0 = none): a world "
              "without corners");
DEFINE_double(world_contrast, 1.0, "the photograph's grey levels scaled about their mean (0, 1]");
DEFINE_string(cache_dir, "",
              "optional folder keeping the rendered frames between runs (created when missing)");
DEFINE_string(dump_dir, "",
              "optional folder: frames_<rec>.csv with each frame's camera error (IMU-only, "
              "vision, after each one's world alignment), the true angular rate and the true "
              "camera orientation");
DEFINE_bool(model_exposure, false,
            "VisualInertialOptions::exposure_s = --exposure_s (the motion blur modelled in the "
            "photometric alignments, as solve_trajectory --cam_exposure_s); false: 0 (not "
            "modelled, the tool's default)");
DEFINE_string(observations_per_frame, "",
              "VisualInertialOptions::observations_per_frame (empty: its default); several, "
              "comma-separated: the tables for each, then the leave-one-recording-out choice "
              "among them (use --cache_dir: the frames are rendered once)");
DEFINE_string(imu, "course",
              "the IMU: course (imuRawN.p, whose axes and clock differ from VICON's) or simulated "
              "(simulate_imu on the VICON trajectory: exact axes and clock, so the rig and time "
              "offset are measured against exact truth; noise from --sim_*)");
DEFINE_double(max_e2e_s, 2.0,
              "--observations_per_frame with several values: the speed target a value must keep "
              "on the training recordings, end to end at 313 frames [s] (issue 19: 2.0)");
DEFINE_bool(repair_late_stamps, true,
            "the VICON stamps that came late put back on the period (RepairLateTimestamps) before "
            "the camera and a simulated IMU are given the motion (recordings 1-6 have them)");
DEFINE_string(estimator_options, "",
              "estimator fields over the sensor preset's, field=value,... (numbers or names; "
              "e.g. gyro_noise_rad_s_sqrt_hz=0.005, accel_model=direction)");
DEFINE_double(sim_gyro_noise_rad_s_sqrt_hz, 0.002, "--imu=simulated: gyro white noise");
DEFINE_double(sim_accel_noise_m_s2_sqrt_hz, 0.02, "--imu=simulated: accelerometer white noise");
DEFINE_double(sim_gyro_bias_walk_rad_s2_sqrt_hz, 1e-4, "--imu=simulated: gyro bias walk");
DEFINE_bool(initialise_from_pairs, true,
            "VisualInertialOptions::initialise_from_pairs (false: the joint solve starts from "
            "the IMU-only trajectory)");

namespace orientrack {
namespace {

using bench::AlignedError;
using bench::RenderOrLoad;
using bench::ScoreAligned;
using bench::ScoreTrajectory;
using bench::TrustedFrames;
using bench::TrustedTruthSpans;

constexpr char kTool[] = "vision_bench";

// `trajectory` turned by A^-1 in the world: what the best constant rotation of the panorama does.
Trajectory Unaligned(const Trajectory& trajectory, const Eigen::Quaterniond& q_alignment) {
  Trajectory out = trajectory;
  for (Eigen::Quaterniond& q : out.q_world_body) q = (q_alignment.conjugate() * q).normalized();
  return out;
}

// Best constant rotations on both sides, R_est ~ A R_true B, by alternating chordal means (each
// step is the exact minimiser of sum |A R_true B - R_est|_F^2 over one of them). B is a
// body-side constant such as the IMU's mounting against the VICON markers, which no world
// rotation removes. Returns the RMS angle after both; *q_body_alignment = B.
double ScoreTwoSided(const QuaternionVector& estimate, const QuaternionVector& truth,
                     Eigen::Quaterniond* q_body_alignment) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity(), B = Eigen::Matrix3d::Identity();
  for (int iteration = 0; iteration < 20; ++iteration) {
    Eigen::Matrix3d sum_a = Eigen::Matrix3d::Zero(), sum_b = Eigen::Matrix3d::Zero();
    for (size_t k = 0; k < estimate.size(); ++k) {
      sum_a +=
          estimate[k].toRotationMatrix() * B.transpose() * truth[k].toRotationMatrix().transpose();
    }
    A = NearestRotation(sum_a);
    for (size_t k = 0; k < estimate.size(); ++k) {
      sum_b +=
          truth[k].toRotationMatrix().transpose() * A.transpose() * estimate[k].toRotationMatrix();
    }
    B = NearestRotation(sum_b);
  }
  const Eigen::Quaterniond qa(A), qb(B);
  double sq = 0.0;
  for (size_t k = 0; k < estimate.size(); ++k) {
    sq += std::pow(AngleBetween(qa * truth[k] * qb, estimate[k]), 2);
  }
  *q_body_alignment = qb.normalized();
  return estimate.empty() ? NAN : std::sqrt(sq / estimate.size()) / kDegToRad;
}

// truth with every timestamp moved by shift_s.
Trajectory Shifted(const Trajectory& truth, double shift_s) {
  Trajectory out = truth;
  for (double& t : out.timestamp_s) t += shift_s;
  return out;
}

// The IMU clock minus the VICON clock for the same instant [s]: the shift of the VICON
// timestamps that minimises the IMU-only trajectory's error after the best constant world
// rotation (1 ms grid over +-150 ms, then 0.1 ms around the best).
double MeasureImuLag(const Trajectory& imu_only, const Trajectory& vicon) {
  double best_s = 0.0, best_rms = 1e30;
  auto try_shift = [&](double shift_s) {
    const double rms = ScoreTrajectory(imu_only, Shifted(vicon, shift_s)).aligned_rms_deg;
    if (rms < best_rms) {
      best_rms = rms;
      best_s = shift_s;
    }
  };
  for (int ms = -150; ms <= 150; ++ms) try_shift(1e-3 * ms);
  const double coarse_s = best_s;
  for (int tenth = -10; tenth <= 10; ++tenth) try_shift(coarse_s + 1e-4 * tenth);
  return best_s;
}

// The samples of `truth` at the timestamps `frames` has (the same file timestamps).
Trajectory AtFrames(const Trajectory& truth, const Trajectory& frames) {
  const std::set<double> kept(frames.timestamp_s.begin(), frames.timestamp_s.end());
  Trajectory out;
  for (size_t k = 0; k < truth.size(); ++k) {
    if (kept.count(truth.timestamp_s[k]) == 0) continue;
    out.timestamp_s.push_back(truth.timestamp_s[k]);
    out.q_world_body.push_back(truth.q_world_body[k]);
  }
  return out;
}

// One line per truth frame: t, error of each estimate after its world alignment [deg], the true
// rotation since the previous frame [deg].
void DumpFrames(const std::string& path, const Trajectory& truth, const Trajectory& imu,
                const Eigen::Quaterniond& imu_alignment, const Trajectory& vision,
                const Eigen::Quaterniond& vision_alignment) {
  std::FILE* file = std::fopen(path.c_str(), "w");
  if (file == nullptr) return;
  std::fprintf(file,
               "t,err_imu_deg,err_vision_deg,true_step_deg,err_vision_x_deg,err_vision_y_deg,"
               "err_vision_z_deg,true_qw,true_qx,true_qy,true_qz\n");
  for (size_t k = 0; k < truth.size(); ++k) {
    const double t = truth.timestamp_s[k];
    Eigen::Quaterniond qi, qv;
    const double ei = imu.Interpolate(t, &qi)
                          ? AngleBetween(truth.q_world_body[k], imu_alignment.conjugate() * qi)
                          : NAN;
    // The vision error as a rotation vector in the true camera frame (a constant one is a
    // rig-like error that the world alignment cannot take).
    const Eigen::Vector3d ev_camera =
        vision.Interpolate(t, &qv)
            ? Log<double>(truth.q_world_body[k].conjugate() * vision_alignment.conjugate() * qv)
            : Eigen::Vector3d::Constant(NAN);
    const double ev = ev_camera.norm();
    const double step =
        k == 0 ? 0.0 : AngleBetween(truth.q_world_body[k - 1], truth.q_world_body[k]);
    const Eigen::Quaterniond& q_true = truth.q_world_body[k];
    std::fprintf(file, "%.4f,%.4f,%.4f,%.3f,%.4f,%.4f,%.4f,%.9f,%.9f,%.9f,%.9f\n", t,
                 ei * kRadToDeg, ev * kRadToDeg, step * kRadToDeg, ev_camera.x() * kRadToDeg,
                 ev_camera.y() * kRadToDeg, ev_camera.z() * kRadToDeg, q_true.w(), q_true.x(),
                 q_true.y(), q_true.z());
  }
  std::fclose(file);
}

struct Row {
  std::string recording;
  // A, over the frames the vision solve used (AtFrames)
  AlignedError camera_imu, camera_vision;
  int frames_scored = 0;
  ErrorFigures body_imu, body_vision;
  AlignedError body_imu_world, body_vision_world;
  // After the IMU's clock lag, a constant world and a constant body rotation.
  double body_imu_two_sided_deg = NAN, body_vision_two_sided_deg = NAN;
  // B
  double extrinsic_error_deg = NAN;
  double time_offset_ms = NAN;
  double time_offset_error_ms = NAN;
  double imu_lag_ms = NAN;                      // IMU clock minus VICON clock (MeasureImuLag)
  double time_offset_error_imu_clock_ms = NAN;  // against rendered offset - lag
  double body_mount_imu_deg = NAN;  // the same for the IMU-only body
  Eigen::Vector3d body_mount_rotation_deg = Eigen::Vector3d::Constant(NAN);  // Log(B), vision
  double body_mount_deg = NAN;                  // angle of B (vision body vs VICON)
  double extrinsic_error_mount_deg = NAN;       // angle(B R_body_camera_est, true)
  double psnr_imu_db = NAN, psnr_imu_aligned_db = NAN;
  double psnr_vision_db = NAN, psnr_vision_aligned_db = NAN;
  double psnr_truth_db = NAN;
  // D: the frames the front end left without a verified pair (gyro-bridged in the camera
  // trajectory) left out: the camera error over the verified frames, and the panorama without them.
  AlignedError camera_vision_verified;
  double psnr_vision_verified_aligned_db = NAN;
  double frames_unverified = 0.0;
  // C
  vision::VisualInertialReport report;
  double frames_dropped = 0.0;  // report.frames_dropped.size(); a mean in the mean row
  int64_t frames_untrusted_truth = 0;  // rendered, but not used: VICON gap or flip (see above)
  size_t late_stamps = 0;               // VICON stamps repaired (--repair_late_stamps)
  double end_to_end_s = NAN, end_to_end_cpu_s = NAN, render_s = NAN;
};

bool Psnr(const CameraRecording& camera, const Trajectory& camera_trajectory,
          const cv::Mat& reference, double* psnr_db, std::string* error,
          const std::vector<int64_t>& excluded_frames = {}) {
  stitch::StitchOptions options;
  options.excluded_frames = excluded_frames;
  options.width_px = FLAGS_width_px;
  options.num_threads = FLAGS_num_threads;
  cv::Mat panorama;
  stitch::StitchReport report;
  if (!stitch::StitchPanorama(camera, camera_trajectory, options, &panorama, &report, error)) {
    return false;
  }
  stitch::PsnrResult psnr;
  if (!stitch::CoveredPsnr(panorama, reference, &psnr, error)) return false;
  *psnr_db = psnr.psnr_db;
  return true;
}

bool RunRecording(const cv::Mat& world, const cv::Mat& reference, const std::string& photo,
                  const std::string& recording, const camera::RenderOptions& render,
                  int observations_per_frame, double segment_bridge_start_step_deg, Row* row,
                  std::string* error) {
  row->recording = recording;
  const std::string ece = FLAGS_data_dir + "/ece276a/";
  Trajectory vicon;  // valid samples only
  GroundTruth truth;
  if (!bench::LoadViconMotion(ece + "viconRot" + recording + ".p", FLAGS_repair_late_stamps,
                              &vicon, &row->late_stamps, error) ||
      !LoadGroundTruth(ece + "viconRot" + recording + ".p", &truth, error)) {
    return false;
  }
  ImuRecording imu;
  CalibrationReport calibration;
  const bool simulated = FLAGS_imu == "simulated";
  if (simulated) {
    ImuSimulationOptions simulation;
    simulation.gyro_noise_rad_s_sqrt_hz = FLAGS_sim_gyro_noise_rad_s_sqrt_hz;
    simulation.accel_noise_m_s2_sqrt_hz = FLAGS_sim_accel_noise_m_s2_sqrt_hz;
    simulation.gyro_bias_walk_rad_s2_sqrt_hz = FLAGS_sim_gyro_bias_walk_rad_s2_sqrt_hz;
    simulation.gyro_bias_rad_s = Eigen::Vector3d(0.004, -0.008, 0.003);
    simulation.seed = std::stoull(recording);
    ImuRecording raw;
    if (!SimulateImu(vicon, simulation, &raw, error) ||
        !CalibrateSiImu(raw, StaticDetectorOptions(), "simulated", &imu, &calibration, error)) {
      return false;
    }
  } else if (!LoadImu(ece + "imuRaw" + recording + ".p", "ece276a", StaticDetectorOptions(), &imu,
                      &calibration, error)) {
    return false;
  }
  CameraRecording rendered;
  if (!RenderOrLoad(world, photo, recording, FLAGS_repair_late_stamps, vicon, render,
                    FLAGS_cache_dir, &rendered, &row->render_s, error)) {
    return false;
  }
  const CameraRecording camera = TrustedFrames(rendered, TrustedTruthSpans(vicon), render);
  row->frames_untrusted_truth = rendered.NumFrames() - camera.NumFrames();
  const camera::CameraModel model{camera::CameraModelOptions()};
  if (!camera::ValidateCameraRecording(camera, model, error)) return false;

  // The truth camera trajectory at the frames' file timestamps.
  const Eigen::Quaterniond q_body_camera_true =
      Exp<double>(Eigen::Vector3d(kDegToRad * render.camera_rotation_deg));
  const Trajectory camera_truth = bench::CameraTruth(vicon, camera.timestamp_s, render);

  // The sensor's defaults, with --estimator_options' fields (numbers or names) over them.
  NamedOptionValues values;
  if (!ParseEstimatorOptionsFlag(FLAGS_estimator_options, &values, error)) return false;
  EstimatorOptions options;
  if (!MakeEstimatorOptions(simulated ? "si" : "ece276a", calibration.static_period.found, values,
                            &options, error)) {
    return false;
  }
  EstimatorResult imu_only;
  if (!EstimateTrajectory(imu, options, &imu_only, error)) return false;
  vision::VisualInertialOptions vio;
  vio.front_end.num_threads = FLAGS_num_threads;
  vio.front_end.photometric_pairs = FLAGS_photometric_pairs;
  vio.front_end.photometric_pairs_at_offset = FLAGS_photometric_pairs_at_offset;
  vio.front_end.photometric_loop_pairs_per_frame = FLAGS_photometric_loop_pairs_per_frame;
  vio.front_end.segment_bridge_start_step_deg = segment_bridge_start_step_deg;
  vio.consistency.max_bridged_run_frames = FLAGS_max_bridged_run_frames;
  vio.front_end.photometric.min_gradient = FLAGS_photometric_min_gradient;
  vio.front_end.photometric.max_correction_deg = FLAGS_photometric_max_correction_deg;
  vio.initialise_from_pairs = FLAGS_initialise_from_pairs;
  vio.observations_per_frame = observations_per_frame;
  if (FLAGS_model_exposure) vio.exposure_s = FLAGS_exposure_s;
  EstimatorResult joint;
  CameraSolution solution;
  const auto wall_start = std::chrono::steady_clock::now();
  const std::clock_t cpu_start = std::clock();
  if (!vision::SolveVisualInertial(imu, camera, model, options, vio, &joint, &solution,
                                   &row->report, error)) {
    return false;
  }
  row->frames_dropped = static_cast<double>(row->report.frames_dropped.size());
  row->end_to_end_cpu_s = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  row->end_to_end_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  // (a) camera trajectories. IMU-only: its trajectory at t_file, prior rig (identity).
  Trajectory camera_imu;
  for (const double t_file_s : camera.timestamp_s) {
    Eigen::Quaterniond q;
    if (!imu_only.trajectory.Interpolate(t_file_s, &q)) continue;
    camera_imu.timestamp_s.push_back(t_file_s);
    camera_imu.q_world_body.push_back(
        (q * Exp<double>(vio.rig.camera_rotation_prior_rad)).normalized());
  }
  // Both scored on the frames the vision solve used (its camera trajectory's rows, what a user
  // gets): a dropped frame is not scored by interpolation (recording 7's four sit where VICON
  // itself jitters by up to 1.9 deg, which their images show and the gyro does not).
  const Trajectory scored_truth = AtFrames(camera_truth, solution.camera_trajectory);
  row->frames_scored = static_cast<int>(scored_truth.size());
  row->camera_imu = ScoreTrajectory(camera_imu, scored_truth);
  row->camera_vision = ScoreTrajectory(solution.camera_trajectory, scored_truth);
  if (!FLAGS_dump_dir.empty()) {
    DumpFrames(FLAGS_dump_dir + "/frames_" + recording + ".csv", camera_truth, camera_imu,
               row->camera_imu.q_alignment, solution.camera_trajectory,
               row->camera_vision.q_alignment);
  }

  // (b) body trajectories against VICON.
  if (!EvaluateTrajectory(imu_only.trajectory, truth, &row->body_imu, error) ||
      !EvaluateTrajectory(joint.trajectory, truth, &row->body_vision, error)) {
    return false;
  }
  row->body_imu_world = ScoreTrajectory(imu_only.trajectory, vicon);
  row->body_vision_world = ScoreTrajectory(joint.trajectory, vicon);

  // The real IMU's clock lag and mounting against its VICON: with R_body_est ~ A R_vicon B and the
  // camera right, B R_body_camera_est ~ R_body_camera_true, and the camera's offset on the IMU
  // clock is the rendered one minus the lag.
  const double lag_s = MeasureImuLag(imu_only.trajectory, vicon);
  row->imu_lag_ms = 1e3 * lag_s;
  const Trajectory vicon_on_imu_clock = Shifted(vicon, lag_s);
  auto matched = [&](const Trajectory& estimate, QuaternionVector* est, QuaternionVector* tru) {
    for (size_t k = 0; k < vicon_on_imu_clock.size(); ++k) {
      Eigen::Quaterniond q;
      if (!estimate.Interpolate(vicon_on_imu_clock.timestamp_s[k], &q)) continue;
      est->push_back(q);
      tru->push_back(vicon_on_imu_clock.q_world_body[k]);
    }
  };
  Eigen::Quaterniond q_mount_imu, q_mount_vision;
  {
    QuaternionVector est, tru;
    matched(imu_only.trajectory, &est, &tru);
    row->body_imu_two_sided_deg = ScoreTwoSided(est, tru, &q_mount_imu);
  }
  {
    QuaternionVector est, tru;
    matched(joint.trajectory, &est, &tru);
    row->body_vision_two_sided_deg = ScoreTwoSided(est, tru, &q_mount_vision);
  }
  row->body_mount_deg = Log<double>(q_mount_vision).norm() / kDegToRad;
  row->body_mount_imu_deg = Log<double>(q_mount_imu).norm() / kDegToRad;
  row->body_mount_rotation_deg = Log<double>(q_mount_vision) / kDegToRad;

  // (c) rig.
  row->extrinsic_error_deg = AngleBetween(solution.q_body_camera, q_body_camera_true) / kDegToRad;
  row->extrinsic_error_mount_deg =
      AngleBetween(q_mount_vision * solution.q_body_camera, q_body_camera_true) / kDegToRad;
  row->time_offset_ms = 1e3 * solution.time_offset_s;
  row->time_offset_error_ms = 1e3 * (solution.time_offset_s - render.time_offset_s);
  row->time_offset_error_imu_clock_ms =
      1e3 * (solution.time_offset_s - (render.time_offset_s - lag_s));

  // (d) panoramas.
  if (!Psnr(camera, camera_imu, reference, &row->psnr_imu_db, error) ||
      !Psnr(camera, Unaligned(camera_imu, row->camera_imu.q_alignment), reference,
            &row->psnr_imu_aligned_db, error) ||
      !Psnr(camera, solution.camera_trajectory, reference, &row->psnr_vision_db, error) ||
      !Psnr(camera, Unaligned(solution.camera_trajectory, row->camera_vision.q_alignment),
            reference, &row->psnr_vision_aligned_db, error) ||
      !Psnr(camera, camera_truth, reference, &row->psnr_truth_db, error)) {
    return false;
  }

  // (e) the dropped frames left out: of the camera trajectory's rows those without a verified
  // pair (the others have none), of the panorama every one.
  std::vector<int64_t> unverified, dropped;
  for (const auto& [frame, reason] : row->report.frames_dropped) {
    dropped.push_back(frame);
    if (reason == "no features" || reason == "no verified pair" || reason == "no track") {
      unverified.push_back(frame);
    }
  }
  row->frames_unverified = static_cast<double>(unverified.size());
  std::set<double> unverified_s;
  for (const int64_t k : unverified) unverified_s.insert(camera.timestamp_s[k]);
  Trajectory verified;
  for (size_t k = 0; k < solution.camera_trajectory.size(); ++k) {
    if (unverified_s.count(solution.camera_trajectory.timestamp_s[k]) > 0) continue;
    verified.timestamp_s.push_back(solution.camera_trajectory.timestamp_s[k]);
    verified.q_world_body.push_back(solution.camera_trajectory.q_world_body[k]);
  }
  row->camera_vision_verified = ScoreTrajectory(verified, AtFrames(camera_truth, verified));
  if (!Psnr(camera, Unaligned(solution.camera_trajectory, row->camera_vision_verified.q_alignment),
            reference, &row->psnr_vision_verified_aligned_db, error, dropped)) {
    return false;
  }
  return true;
}

// Mean of the rows, as a row (NaNs where a field is not averaged).
Row MeanRow(const std::vector<Row>& rows) {
  Row mean;
  mean.recording = "mean";
  const double n = static_cast<double>(rows.size());
  auto avg = [&](auto field) {
    double sum = 0.0;
    for (const Row& row : rows) sum += field(row);
    return sum / n;
  };
  mean.camera_imu.raw_rms_deg = avg([](const Row& r) { return r.camera_imu.raw_rms_deg; });
  mean.camera_imu.aligned_rms_deg = avg([](const Row& r) { return r.camera_imu.aligned_rms_deg; });
  mean.camera_vision.raw_rms_deg = avg([](const Row& r) { return r.camera_vision.raw_rms_deg; });
  mean.camera_vision.aligned_rms_deg =
      avg([](const Row& r) { return r.camera_vision.aligned_rms_deg; });
  for (auto [out, in] : {std::pair{&mean.body_imu, &Row::body_imu},
                         std::pair{&mean.body_vision, &Row::body_vision}}) {
    out->total_deg = avg([in = in](const Row& r) { return (r.*in).total_deg; });
    out->inclination_deg = avg([in = in](const Row& r) { return (r.*in).inclination_deg; });
    out->heading_deg = avg([in = in](const Row& r) { return (r.*in).heading_deg; });
    out->raw_total_deg = avg([in = in](const Row& r) { return (r.*in).raw_total_deg; });
  }
  mean.body_imu_world.aligned_rms_deg =
      avg([](const Row& r) { return r.body_imu_world.aligned_rms_deg; });
  mean.body_vision_world.aligned_rms_deg =
      avg([](const Row& r) { return r.body_vision_world.aligned_rms_deg; });
  mean.body_imu_two_sided_deg = avg([](const Row& r) { return r.body_imu_two_sided_deg; });
  mean.body_vision_two_sided_deg = avg([](const Row& r) { return r.body_vision_two_sided_deg; });
  mean.imu_lag_ms = avg([](const Row& r) { return r.imu_lag_ms; });
  mean.time_offset_error_imu_clock_ms =
      avg([](const Row& r) { return std::abs(r.time_offset_error_imu_clock_ms); });
  mean.body_mount_deg = avg([](const Row& r) { return r.body_mount_deg; });
  mean.body_mount_imu_deg = avg([](const Row& r) { return r.body_mount_imu_deg; });
  mean.extrinsic_error_mount_deg = avg([](const Row& r) { return r.extrinsic_error_mount_deg; });
  mean.extrinsic_error_deg = avg([](const Row& r) { return r.extrinsic_error_deg; });
  mean.time_offset_ms = avg([](const Row& r) { return r.time_offset_ms; });
  mean.time_offset_error_ms = avg([](const Row& r) { return std::abs(r.time_offset_error_ms); });
  mean.psnr_imu_db = avg([](const Row& r) { return r.psnr_imu_db; });
  mean.psnr_imu_aligned_db = avg([](const Row& r) { return r.psnr_imu_aligned_db; });
  mean.psnr_vision_db = avg([](const Row& r) { return r.psnr_vision_db; });
  mean.psnr_vision_aligned_db = avg([](const Row& r) { return r.psnr_vision_aligned_db; });
  mean.psnr_truth_db = avg([](const Row& r) { return r.psnr_truth_db; });
  mean.camera_vision_verified.aligned_rms_deg =
      avg([](const Row& r) { return r.camera_vision_verified.aligned_rms_deg; });
  mean.psnr_vision_verified_aligned_db =
      avg([](const Row& r) { return r.psnr_vision_verified_aligned_db; });
  mean.frames_unverified = avg([](const Row& r) { return r.frames_unverified; });
  vision::VisualInertialReport& m = mean.report;
  m.frames = static_cast<int>(std::lround(avg([](const Row& r) { return r.report.frames; })));
  m.frames_used =
      static_cast<int>(std::lround(avg([](const Row& r) { return r.report.frames_used; })));
  m.frame_pairs =
      static_cast<int>(std::lround(avg([](const Row& r) { return r.report.frame_pairs; })));
  m.loop_pairs =
      static_cast<int>(std::lround(avg([](const Row& r) { return r.report.loop_pairs; })));
  m.tracks = static_cast<int>(std::lround(avg([](const Row& r) { return r.report.tracks; })));
  m.features_per_frame = avg([](const Row& r) { return r.report.features_per_frame; });
  m.reprojection_rms_px = avg([](const Row& r) { return r.report.reprojection_rms_px; });
  m.vision_features_s = avg([](const Row& r) { return r.report.vision_features_s; });
  m.vision_matching_s = avg([](const Row& r) { return r.report.vision_matching_s; });
  m.solve_time_s = avg([](const Row& r) { return r.report.solve_time_s; });
  m.imu_only_solve_time_s = avg([](const Row& r) { return r.report.imu_only_solve_time_s; });
  mean.frames_dropped = avg([](const Row& r) { return r.frames_dropped; });
  mean.end_to_end_s = avg([](const Row& r) { return r.end_to_end_s; });
  mean.end_to_end_cpu_s = avg([](const Row& r) { return r.end_to_end_cpu_s; });
  mean.render_s = avg([](const Row& r) { return r.render_s; });
  return mean;
}

void PrintTables(const std::string& photo, const std::vector<Row>& rows) {
  std::vector<Row> all = rows;
  all.push_back(MeanRow(rows));
  std::printf(
      "\n== %s: A. accuracy [deg RMS] (cam: vs R_world_body(t - offset) R_body_camera, on the "
      "frames the vision solve used; "
      "body: vs VICON, tot/inc/hdg as evaluate_trajectory; _w: after the best constant "
      "world rotation; _wb: after the IMU's clock lag and constant world and body "
      "rotations)\n",
      photo.c_str());
  std::printf("%-5s | %8s %8s %8s %8s | %9s %9s %9s %8s %8s | %9s %9s %9s %8s %8s\n", "rec",
              "camI_raw", "camI_w", "camV_raw", "camV_w", "bodyI_tot", "bodyI_inc", "bodyI_hdg",
              "bodyI_w", "bodyI_wb", "bodyV_tot", "bodyV_inc", "bodyV_hdg", "bodyV_w", "bodyV_wb");
  for (const Row& r : all) {
    std::printf(
        "%-5s | %8.3f %8.3f %8.3f %8.3f | %9.3f %9.3f %9.3f %8.3f %8.3f | %9.3f %9.3f "
        "%9.3f %8.3f %8.3f\n",
        r.recording.c_str(), r.camera_imu.raw_rms_deg, r.camera_imu.aligned_rms_deg,
        r.camera_vision.raw_rms_deg, r.camera_vision.aligned_rms_deg, r.body_imu.total_deg,
        r.body_imu.inclination_deg, r.body_imu.heading_deg, r.body_imu_world.aligned_rms_deg,
        r.body_imu_two_sided_deg, r.body_vision.total_deg, r.body_vision.inclination_deg,
        r.body_vision.heading_deg, r.body_vision_world.aligned_rms_deg,
        r.body_vision_two_sided_deg);
  }
  std::printf(
      "\n== %s: B. rig and panorama. extr: angle(R_body_camera est, true); extr_mnt: "
      "after the IMU's mounting B (R_body_est ~ A R_vicon B; mountI / mountV = angle B for "
      "the IMU-only / vision body). offset: "
      "estimated [ms], rendered %.1f ms on the VICON clock; lag: IMU clock minus VICON "
      "clock measured on the IMU-only solve; err_imu: against rendered - lag (mean row: "
      "mean |error|). PSNR [dB] at W = %d; _w: camera trajectory turned by its best "
      "constant world rotation\n",
      photo.c_str(), 1e3 * FLAGS_time_offset_s, FLAGS_width_px);
  std::printf("%-5s | %8s %7s %7s %-20s %8s | %9s %8s %8s %8s | %8s %8s %8s %8s %8s\n", "rec",
              "extr_deg", "mountI", "mountV", "mountV_rotvec_deg", "extr_mnt", "offset_ms",
              "lag_ms", "err_ms", "err_imu", "psnrI", "psnrI_w", "psnrV", "psnrV_w", "psnrTrue");
  for (const Row& r : all) {
    char rotvec[64];
    std::snprintf(rotvec, sizeof(rotvec), "(%.2f,%.2f,%.2f)", r.body_mount_rotation_deg.x(),
                  r.body_mount_rotation_deg.y(), r.body_mount_rotation_deg.z());
    std::printf(
        "%-5s | %8.3f %7.3f %7.3f %-20s %8.3f | %9.2f %8.2f %8.2f %8.2f | %8.2f %8.2f %8.2f "
        "%8.2f %8.2f\n",
        r.recording.c_str(), r.extrinsic_error_deg, r.body_mount_imu_deg, r.body_mount_deg,
        r.recording == "mean" ? "-" : rotvec, r.extrinsic_error_mount_deg,
        r.time_offset_ms, r.imu_lag_ms, r.time_offset_error_ms, r.time_offset_error_imu_clock_ms,
        r.psnr_imu_db, r.psnr_imu_aligned_db, r.psnr_vision_db, r.psnr_vision_aligned_db,
        r.psnr_truth_db);
  }
  std::printf(
      "\n== %s: D. the frames without a verified pair (bridged by the gyro in the camera "
      "trajectory) left out: camera error over the verified frames [deg]; PSNR after its best "
      "constant world rotation [dB], stitched without every dropped frame (psnrVv_w)\n",
      photo.c_str());
  std::printf("%-5s | %10s %9s %9s | %8s %9s\n", "rec", "unverified", "camV_all", "camV_ver",
              "psnrV_w", "psnrVv_w");
  for (const Row& r : all) {
    std::printf("%-5s | %10.1f %9.3f %9.3f | %8.2f %9.2f\n", r.recording.c_str(),
                r.frames_unverified, r.camera_vision.aligned_rms_deg,
                r.camera_vision_verified.aligned_rms_deg, r.psnr_vision_aligned_db,
                r.psnr_vision_verified_aligned_db);
  }
  std::printf(
      "\n== %s: C. front end and time [s] (e2e: SolveVisualInertial wall / CPU of all "
      "threads, reading and rendering excluded)\n",
      photo.c_str());
  std::printf("%-5s | %6s %5s %5s %6s %5s %6s %7s %6s %4s | %7s %7s %7s %7s %7s %7s | %8s\n", "rec",
              "frames", "used", "drop", "pairs", "loops", "tracks", "feat/fr", "rms_px", "vis",
              "feat_s", "match_s", "joint_s", "imu_s", "e2e_s", "e2e_cpu", "render_s");
  for (const Row& r : all) {
    const vision::VisualInertialReport& v = r.report;
    std::printf(
        "%-5s | %6d %5d %5.0f %6d %5d %6d %7.1f %6.3f %4s | %7.3f %7.3f %7.3f %7.3f %7.3f "
        "%7.3f | %8.2f\n",
        r.recording.c_str(), v.frames, v.frames_used, r.frames_dropped, v.frame_pairs, v.loop_pairs,
        v.tracks, v.features_per_frame, v.reprojection_rms_px,
        r.recording == "mean" ? "-" : (v.vision_used ? "yes" : "NO"), v.vision_features_s,
        v.vision_matching_s, v.solve_time_s, v.imu_only_solve_time_s, r.end_to_end_s,
        r.end_to_end_cpu_s, r.render_s);
  }
  for (const Row& r : rows) {
    std::map<std::string, int> reasons;
    for (const auto& [frame, reason] : r.report.frames_dropped) ++reasons[reason];
    for (const auto& [reason, count] : reasons) {
      std::printf("  recording %s: %d frame(s) dropped: %s\n", r.recording.c_str(), count,
                  reason.c_str());
    }
    if (r.report.photometric_pairs > 0) {
      std::printf("  recording %s: %d of %d verified pairs aligned from their pixels (%d of them "
                  "at the pairs' time offset, %d across frames the check dropped, %d across gyro "
                  "dropouts, %d loops)\n",
                  r.recording.c_str(), r.report.photometric_pairs, r.report.frame_pairs,
                  r.report.photometric_pairs_at_offset, r.report.bridging_pairs,
                  r.report.dropout_pairs, r.report.photometric_loop_pairs);
    }
    if (r.late_stamps > 0) {
      std::printf("  recording %s: %zu late VICON stamp(s) repaired\n", r.recording.c_str(),
                  r.late_stamps);
    }
    if (r.frames_untrusted_truth > 0) {
      std::printf("  recording %s: %lld rendered frame(s) left out: VICON gap or flip\n",
                  r.recording.c_str(), static_cast<long long>(r.frames_untrusted_truth));
    }
    if (!r.report.vision_used) {
      std::printf("  recording %s: vision not used: %s\n", r.recording.c_str(),
                  r.report.vision_skipped_reason.c_str());
    }
  }
  std::fflush(stdout);
}

// The leave-one-recording-out choice of observations_per_frame: for each recording, the value
// with the lowest mean camera error (after one world rotation) on the others among those that
// keep every other recording within the speed target, 313 frames in --max_e2e_s end to end
// (scaled to each recording's frame count; the fastest value if none does), scored on the one
// left out. Printed with the in-sample choice and the worst recording.
void PrintLeaveOneOut(const std::string& photo, const std::vector<int>& values,
                      const std::vector<std::string>& recordings,
                      const std::vector<std::vector<Row>>& rows_by_value) {
  constexpr double kTargetFrames = 313.0;
  const size_t n = recordings.size();
  // End to end at 313 frames.
  auto per_target_frames_s = [&](const Row& row) {
    return row.end_to_end_s * kTargetFrames / std::max(1, row.report.frames);
  };
  auto choose = [&](long left_out) {
    size_t best = 0, fastest = 0;
    double best_error = INFINITY, fastest_s = INFINITY;
    for (size_t v = 0; v < values.size(); ++v) {
      double sum = 0.0, slowest = 0.0;
      int count = 0;
      for (size_t r = 0; r < n; ++r) {
        if (static_cast<long>(r) == left_out) continue;
        sum += rows_by_value[v][r].camera_vision.aligned_rms_deg;
        slowest = std::max(slowest, per_target_frames_s(rows_by_value[v][r]));
        ++count;
      }
      const double mean = count > 0 ? sum / count : INFINITY;
      if (slowest <= FLAGS_max_e2e_s && mean < best_error) {
        best_error = mean;
        best = v;
      }
      if (slowest < fastest_s) {
        fastest_s = slowest;
        fastest = v;
      }
    }
    return std::isfinite(best_error) ? best : fastest;
  };
  std::printf("\n== %s: observations_per_frame by leave-one-recording-out (camera error after one "
              "world rotation [deg]; a value qualifies when the training recordings stay within "
              "%.2f s end to end at 313 frames; max_e2e313: the slowest, so scaled)\n",
              photo.c_str(), FLAGS_max_e2e_s);
  std::printf("%-6s |", "value");
  for (const std::string& r : recordings) std::printf(" %7s", ("rec" + r).c_str());
  std::printf(" | %7s %10s %8s\n", "mean", "max_e2e313", "psnr_w");
  for (size_t v = 0; v < values.size(); ++v) {
    double sum = 0.0, slowest = 0.0, psnr = 0.0;
    std::printf("%-6d |", values[v]);
    for (size_t r = 0; r < n; ++r) {
      const Row& row = rows_by_value[v][r];
      std::printf(" %7.3f", row.camera_vision.aligned_rms_deg);
      sum += row.camera_vision.aligned_rms_deg;
      slowest = std::max(slowest, per_target_frames_s(row));
      psnr += row.psnr_vision_aligned_db;
    }
    std::printf(" | %7.3f %10.2f %8.2f\n", sum / n, slowest, psnr / n);
  }
  const size_t in_sample = choose(-1);
  double loo_sum = 0.0, worst = 0.0;
  std::string worst_recording;
  std::printf("left out:");
  for (size_t r = 0; r < n; ++r) {
    const size_t v = choose(static_cast<long>(r));
    const double e = rows_by_value[v][r].camera_vision.aligned_rms_deg;
    std::printf(" rec%s->%d (%.3f)", recordings[r].c_str(), values[v], e);
    loo_sum += e;
    if (e > worst) {
      worst = e;
      worst_recording = recordings[r];
    }
  }
  double in_sample_sum = 0.0;
  for (size_t r = 0; r < n; ++r) in_sample_sum += rows_by_value[in_sample][r].camera_vision.aligned_rms_deg;
  std::printf("\nin-sample choice %d: mean %.3f deg; leave-one-out mean %.3f deg, worst %.3f deg "
              "(recording %s)\n",
              values[in_sample], in_sample_sum / n, loo_sum / n, worst, worst_recording.c_str());
}

// The leave-one-recording-out choice of segment_bridge_start_step_deg: for each recording, the
// value with the lowest mean camera error (after one world rotation) on the others (ties: the
// one listed first), scored on the one left out; printed with the in-sample choice and the
// worst recording.
void PrintStepLeaveOneOut(const std::string& photo, const std::vector<double>& values,
                          const std::vector<std::string>& recordings,
                          const std::vector<std::vector<Row>>& rows_by_value) {
  const size_t n = recordings.size();
  auto error_of = [&](size_t v, size_t r) {
    return rows_by_value[v][r].camera_vision.aligned_rms_deg;
  };
  auto best_without = [&](size_t left_out) {
    size_t best = 0;
    double best_mean = INFINITY;
    for (size_t v = 0; v < values.size(); ++v) {
      double sum = 0.0;
      for (size_t r = 0; r < n; ++r) sum += r == left_out ? 0.0 : error_of(v, r);
      if (sum < best_mean) best_mean = sum, best = v;
    }
    return best;
  };
  std::printf("\n== %s: segment_bridge_start_step_deg by leave-one-recording-out (camera deg)\n",
              photo.c_str());
  std::printf("%-5s | %8s %9s\n", "rec", "choice", "camV_w");
  double loo_sum = 0.0, worst = -1.0;
  std::string worst_recording;
  for (size_t r = 0; r < n; ++r) {
    const size_t v = best_without(r);
    loo_sum += error_of(v, r);
    if (error_of(v, r) > worst) worst = error_of(v, r), worst_recording = recordings[r];
    std::printf("%-5s | %8g %9.3f\n", recordings[r].c_str(), values[v], error_of(v, r));
  }
  const size_t in_sample = best_without(n);  // no recording left out
  double in_sample_sum = 0.0;
  for (size_t r = 0; r < n; ++r) in_sample_sum += error_of(in_sample, r);
  std::printf("in-sample choice %g: %.3f deg mean; leave-one-out %.3f deg mean, worst recording "
              "%s (%.3f)\n",
              values[in_sample], in_sample_sum / n, loo_sum / n, worst_recording.c_str(), worst);
  std::fflush(stdout);
}

int Run() {
  if (FLAGS_imu != "course" && FLAGS_imu != "simulated") {
    return FailFlag(kTool, "imu", FLAGS_imu, "must be course or simulated");
  }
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
  std::string error;
  if (!render.IsValid(&error)) return FailOptions(kTool, error);
  const std::vector<std::string> recordings =
      FLAGS_recordings == "all"
          ? std::vector<std::string>{"1", "2", "3", "4", "5", "6", "7", "8", "9"}
          : SplitCommaList(FLAGS_recordings);
  std::printf(
      "vision_bench: rig R_body_camera (%.2f, %.2f, %.2f) deg (%.2f deg), offset %+.1f ms, "
      "exposure %.1f ms, noise %.2f levels, %.1f Hz; default VisualInertialOptions%s\n",
      render.camera_rotation_deg.x(), render.camera_rotation_deg.y(),
      render.camera_rotation_deg.z(), render.camera_rotation_deg.norm(), 1e3 * render.time_offset_s,
      1e3 * render.exposure_s, render.noise_std, render.rate_hz,
      FLAGS_initialise_from_pairs ? "" : " but initialise_from_pairs off");
  std::vector<int> observation_values;
  if (FLAGS_observations_per_frame.empty()) {
    observation_values.push_back(vision::VisualInertialOptions().observations_per_frame);
  } else {
    for (const std::string& text : SplitCommaList(FLAGS_observations_per_frame)) {
      char* end = nullptr;
      const long value = std::strtol(text.c_str(), &end, 10);
      if (end == text.c_str() || *end != '\0' || value < 1 || value > 100000) {
        return FailFlag(kTool, "observations_per_frame", FLAGS_observations_per_frame,
                        "must be comma-separated integers >= 1");
      }
      observation_values.push_back(static_cast<int>(value));
    }
  }
  std::vector<double> step_values;
  if (FLAGS_segment_bridge_start_step_deg.empty()) {
    step_values.push_back(vision::FrontEndOptions().segment_bridge_start_step_deg);
  } else {
    for (const std::string& text : SplitCommaList(FLAGS_segment_bridge_start_step_deg)) {
      double value = NAN;
      if (ParseDouble(text, &value) != NumberParse::kOk || !(value >= 0.0 && value <= 45.0)) {
        return FailFlag(kTool, "segment_bridge_start_step_deg",
                        FLAGS_segment_bridge_start_step_deg,
                        "must be comma-separated numbers in [0, 45]");
      }
      step_values.push_back(value);
    }
  }
  if (observation_values.size() > 1 && step_values.size() > 1) {
    return FailFlag(kTool, "segment_bridge_start_step_deg", FLAGS_segment_bridge_start_step_deg,
                    "sweeps one value at a time: not with several --observations_per_frame");
  }
  // The runs: one per value of whichever option is swept.
  struct Setting {
    int observations_per_frame;
    double step_deg;
  };
  std::vector<Setting> settings;
  for (const int observations : observation_values) {
    for (const double step_deg : step_values) settings.push_back({observations, step_deg});
  }
  const stitch::PanoramaGeometry geometry(stitch::PanoramaProjection::kEquirectangular,
                                          FLAGS_width_px, 0);
  for (const std::string& photo : SplitCommaList(FLAGS_photos)) {
    cv::Mat world, reference;
    if (!camera::LoadWorldImage(FLAGS_data_dir + "/panorama/" + photo, &world, &error)) {
      return Fail(kTool, error);
    }
    // A world without corners (the frames' cache knows it by a name of its own).
    std::string world_name;
    if (!bench::LowerTexture(photo, FLAGS_world_blur_deg, FLAGS_world_contrast, &world,
                             &world_name, &error)) {
      return Fail(kTool, error);
    }
    if (!stitch::MakeReferencePanorama(world, geometry, &reference, &error)) {
      return Fail(kTool, error);
    }
    std::vector<std::vector<Row>> rows_by_value;
    for (const Setting& setting : settings) {
      std::vector<Row> rows;
      for (const std::string& recording : recordings) {
        Row row;
        if (!RunRecording(world, reference, world_name, recording, render,
                          setting.observations_per_frame, setting.step_deg, &row, &error)) {
          return Fail(kTool, photo + ", recording " + recording + ": " + error);
        }
        std::fprintf(stderr,
                     "%s: %s recording %s (observations_per_frame %d, bridge step %g deg): "
                     "camera %.3f -> %.3f deg (world-aligned, %d frames used), PSNR %.2f -> "
                     "%.2f dB, e2e %.2f s\n",
                     kTool, photo.c_str(), recording.c_str(), setting.observations_per_frame,
                     setting.step_deg, row.camera_imu.aligned_rms_deg,
                     row.camera_vision.aligned_rms_deg, row.frames_scored,
                     row.psnr_imu_aligned_db, row.psnr_vision_aligned_db, row.end_to_end_s);
        rows.push_back(std::move(row));
      }
      if (observation_values.size() > 1) {
        std::printf("\n#### %s, observations_per_frame = %d\n", photo.c_str(),
                    setting.observations_per_frame);
      } else if (step_values.size() > 1) {
        std::printf("\n#### %s, segment_bridge_start_step_deg = %g\n", photo.c_str(),
                    setting.step_deg);
      }
      PrintTables(photo, rows);
      rows_by_value.push_back(std::move(rows));
    }
    if (observation_values.size() > 1) {
      PrintLeaveOneOut(photo, observation_values, recordings, rows_by_value);
    } else if (step_values.size() > 1) {
      PrintStepLeaveOneOut(photo, step_values, recordings, rows_by_value);
    }
  }
  return 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags(
      "vision_bench", "vision_bench [--recordings=1,2,3|all] [--photos=...] [--cache_dir=DIR]",
      "/bench/", &argc, &argv);
  return orientrack::RunTool("vision_bench", [] { return orientrack::Run(); });
}
