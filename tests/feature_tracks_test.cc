#include "vision/feature_tracks.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "camera/simulator.h"
#include "core/quaternion.h"
#include "core/units.h"
#include "io/load.h"
#include "vision/frame_consistency.h"
#include "vision/photometric_alignment.h"
#include "tests/test_data.h"

namespace orientrack::vision {
namespace {

// Verified relative rotations against the truth (one pixel of the course camera is 0.19 deg).
constexpr double kPairToleranceDeg = 0.1;

const camera::CameraModel& CourseCamera() {
  static const camera::CameraModel model{camera::CameraModelOptions()};
  return model;
}

struct RenderedScene {
  std::vector<cv::Mat> frames;
  QuaternionVector truth;  // q_world_camera at each frame
  std::vector<double> timestamp_s;
};

bool Render(const cv::Mat& world, const Trajectory& trajectory, RenderedScene* scene,
            std::string* error) {
  camera::RenderOptions options;
  options.rate_hz = 10.0;
  options.noise_std = 1.5;
  CameraRecording camera;
  camera::RenderReport report;
  if (!camera::RenderCameraFrames(world, trajectory, options, &camera, &report, error))
    return false;
  if (!FramesFromRecording(camera, CourseCamera(), &scene->frames, error)) return false;
  scene->timestamp_s = camera.timestamp_s;
  scene->truth.clear();
  for (const double t : camera.timestamp_s) {
    Eigen::Quaterniond q;
    if (!trajectory.Interpolate(t, &q)) return false;
    scene->truth.push_back(q);
  }
  return true;
}

// What an IMU-only solve gives: a constant heading error and a slow drift (about 1 deg).
QuaternionVector Priors(const RenderedScene& scene) {
  QuaternionVector priors;
  const Eigen::Quaterniond heading(Eigen::AngleAxisd(3.0 * kDegToRad, Eigen::Vector3d::UnitZ()));
  for (size_t k = 0; k < scene.truth.size(); ++k) {
    const double t = scene.timestamp_s[k] - scene.timestamp_s.front();
    const Eigen::Vector3d drift_rad =
        1.0 * kDegToRad * Eigen::Vector3d(std::sin(t), std::cos(0.7 * t), 0.5);
    priors.push_back(
        (heading * scene.truth[k] *
         Eigen::Quaterniond(Eigen::AngleAxisd(drift_rad.norm(), drift_rad.normalized())))
            .normalized());
  }
  return priors;
}

// A 4 s piece of VICON recording 1 rendered from the indoor photograph (40 frames), once.
const RenderedScene& ViconScene() {
  static const RenderedScene* scene = [] {
    auto* rendered = new RenderedScene;
    std::string error;
    cv::Mat world;
    Trajectory vicon;
    if (!camera::LoadWorldImage(testing::SharedDataPath("panorama/indoor_kiara_2k.jpg"), &world,
                                &error) ||
        !LoadTrajectory(testing::SharedDataPath("ece276a/viconRot1.p"), &vicon, &error)) {
      ADD_FAILURE() << error;
      return rendered;
    }
    Trajectory piece;
    const double t0_s = vicon.timestamp_s.front() + 12.0;
    for (size_t k = 0; k < vicon.size(); ++k) {
      if (vicon.timestamp_s[k] >= t0_s && vicon.timestamp_s[k] <= t0_s + 4.0) {
        piece.timestamp_s.push_back(vicon.timestamp_s[k]);
        piece.q_world_body.push_back(vicon.q_world_body[k]);
      }
    }
    if (!Render(world, piece, rendered, &error)) ADD_FAILURE() << error;
    return rendered;
  }();
  return *scene;
}

double PairErrorDeg(const VerifiedPair& pair, const QuaternionVector& truth) {
  const Eigen::Matrix3d R_true =
      (truth[pair.frame_a].conjugate() * truth[pair.frame_b]).toRotationMatrix();
  return Eigen::AngleAxisd(R_true.transpose() * pair.R_a_b).angle() / kDegToRad;
}

void ExpectEveryPairAccurate(const FeatureTracks& tracks, const QuaternionVector& truth) {
  for (const VerifiedPair& pair : tracks.pairs) {
    EXPECT_LT(PairErrorDeg(pair, truth), kPairToleranceDeg)
        << "pair " << pair.frame_a << "-" << pair.frame_b << ", " << pair.inliers << " inliers";
  }
}

// Every observation's bearing is its pixel's ray, observations sorted, tracks in >= 2 distinct
// frames.
void ExpectConsistentTracks(const FeatureTracks& tracks) {
  std::vector<std::set<int>> frames_of_track(tracks.num_tracks);
  std::vector<int> observations_of_track(tracks.num_tracks, 0);
  for (size_t k = 0; k < tracks.observations.size(); ++k) {
    const BearingObservation& o = tracks.observations[k];
    if (k > 0) {
      EXPECT_LE(tracks.observations[k - 1].frame, o.frame);
    }
    ASSERT_GE(o.track, 0);
    ASSERT_LT(o.track, tracks.num_tracks);
    frames_of_track[o.track].insert(o.frame);
    ++observations_of_track[o.track];
    EXPECT_NEAR((o.bearing_camera - CourseCamera().PixelToRay(o.row_px, o.col_px)).norm(), 0.0,
                1e-12);
  }
  for (int t = 0; t < tracks.num_tracks; ++t) {
    EXPECT_GE(frames_of_track[t].size(), 2u);
    EXPECT_EQ(static_cast<int>(frames_of_track[t].size()), observations_of_track[t]);
  }
}

TEST(BuildFeatureTracks, VerifiedPairsMatchTheTruthOnViconMotion) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  const RenderedScene& scene = ViconScene();
  ASSERT_GE(scene.frames.size(), 40u);
  const int num_frames = static_cast<int>(scene.frames.size());
  FeatureTracks tracks;
  std::string error;
  ASSERT_TRUE(BuildFeatureTracks(scene.frames, CourseCamera(), Priors(scene), FrontEndOptions(),
                                 &tracks, &error))
      << error;
  EXPECT_TRUE(tracks.frames_dropped.empty());
  // Every consecutive pair verified, and more.
  EXPECT_GE(tracks.frame_pairs, 60);
  for (int k = 0; k + 1 < num_frames; ++k) {
    EXPECT_TRUE(
        std::any_of(tracks.pairs.begin(), tracks.pairs.end(),
                    [&](const VerifiedPair& p) { return p.frame_a == k && p.frame_b == k + 1; }))
        << "frames " << k << "-" << k + 1;
  }
  ExpectEveryPairAccurate(tracks, scene.truth);
  ExpectConsistentTracks(tracks);
  // Tracks span many frames.
  std::vector<std::set<int>> frames_of_track(tracks.num_tracks);
  for (const BearingObservation& o : tracks.observations) frames_of_track[o.track].insert(o.frame);
  size_t longest = 0;
  for (const auto& frames : frames_of_track) longest = std::max(longest, frames.size());
  EXPECT_GE(longest, 10u);
  EXPECT_GE(static_cast<double>(tracks.observations.size()) / tracks.num_tracks, 4.0);
  EXPECT_GT(tracks.inlier_ratio, 0.5);
  EXPECT_EQ(static_cast<int>(tracks.features_per_frame.size()), num_frames);
}

TEST(BuildFeatureTracks, SameTracksWithOneOrTwoThreads) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  const RenderedScene& scene = ViconScene();
  ASSERT_GE(scene.frames.size(), 40u);
  FrontEndOptions options;
  FeatureTracks one, two;
  std::string error;
  options.num_threads = 1;
  ASSERT_TRUE(
      BuildFeatureTracks(scene.frames, CourseCamera(), Priors(scene), options, &one, &error))
      << error;
  options.num_threads = 2;
  ASSERT_TRUE(
      BuildFeatureTracks(scene.frames, CourseCamera(), Priors(scene), options, &two, &error))
      << error;
  ASSERT_EQ(one.num_tracks, two.num_tracks);
  ASSERT_EQ(one.observations.size(), two.observations.size());
  for (size_t k = 0; k < one.observations.size(); ++k) {
    EXPECT_EQ(one.observations[k].frame, two.observations[k].frame);
    EXPECT_EQ(one.observations[k].track, two.observations[k].track);
    EXPECT_EQ(one.observations[k].row_px, two.observations[k].row_px);
    EXPECT_EQ(one.observations[k].col_px, two.observations[k].col_px);
  }
  ASSERT_EQ(one.pairs.size(), two.pairs.size());
  for (size_t k = 0; k < one.pairs.size(); ++k) {
    EXPECT_TRUE(one.pairs[k].R_a_b.isApprox(two.pairs[k].R_a_b, 0.0));
  }
}

TEST(BuildFeatureTracks, ReturningToTheSameViewGivesLoopPairs) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  cv::Mat world;
  std::string error;
  ASSERT_TRUE(camera::LoadWorldImage(testing::SharedDataPath("panorama/indoor_kiara_2k.jpg"),
                                     &world, &error))
      << error;
  // Yaw 0 -> 100 deg -> 0 over 4 s with a little pitch: the camera leaves its first view and comes
  // back.
  Trajectory trajectory;
  for (int k = 0; k <= 400; ++k) {
    const double t_s = k * 0.01;
    const double yaw_rad = 100.0 * kDegToRad * std::sin(kPi * t_s / 4.0);
    const double pitch_rad = 5.0 * kDegToRad * std::sin(2 * kPi * t_s / 4.0);
    trajectory.timestamp_s.push_back(t_s);
    trajectory.q_world_body.push_back(
        Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY())));
  }
  RenderedScene scene;
  ASSERT_TRUE(Render(world, trajectory, &scene, &error)) << error;
  FeatureTracks tracks;
  ASSERT_TRUE(BuildFeatureTracks(scene.frames, CourseCamera(), Priors(scene), FrontEndOptions(),
                                 &tracks, &error))
      << error;
  EXPECT_GE(tracks.loop_pairs, 3);
  int loops_checked = 0;
  for (const VerifiedPair& pair : tracks.pairs) {
    if (!pair.loop) continue;
    ++loops_checked;
    EXPECT_GE(pair.frame_b - pair.frame_a, 20);  // left the view and came back
  }
  EXPECT_EQ(loops_checked, tracks.loop_pairs);
  ExpectEveryPairAccurate(tracks, scene.truth);
  ExpectConsistentTracks(tracks);
  // Some track is seen both before and after the excursion.
  std::vector<std::set<int>> frames_of_track(tracks.num_tracks);
  for (const BearingObservation& o : tracks.observations) frames_of_track[o.track].insert(o.frame);
  EXPECT_TRUE(std::any_of(
      frames_of_track.begin(), frames_of_track.end(),
      [](const std::set<int>& frames) { return *frames.begin() <= 3 && *frames.rbegin() >= 37; }));
}

TEST(BuildFeatureTracks, UniformWorldGivesNoFeaturesAndDroppedFrames) {
  const cv::Mat world(256, 512, CV_8UC3, cv::Scalar(90, 90, 90));
  Trajectory trajectory;
  trajectory.timestamp_s = {0.0, 1.0};
  trajectory.q_world_body = {Eigen::Quaterniond::Identity(),
                             Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()))};
  RenderedScene scene;
  std::string error;
  ASSERT_TRUE(Render(world, trajectory, &scene, &error)) << error;    // with pixel noise
  scene.frames.push_back(cv::Mat(240, 320, CV_8UC1, cv::Scalar(0)));  // and an all-black gray frame
  scene.truth.push_back(scene.truth.back());
  scene.timestamp_s.push_back(scene.timestamp_s.back() + 0.1);
  FeatureTracks tracks;
  ASSERT_TRUE(BuildFeatureTracks(scene.frames, CourseCamera(), scene.truth, FrontEndOptions(),
                                 &tracks, &error))
      << error;
  EXPECT_EQ(tracks.num_tracks, 0);
  EXPECT_EQ(tracks.frame_pairs, 0);
  EXPECT_TRUE(tracks.observations.empty());
  ASSERT_EQ(tracks.frames_dropped.size(), scene.frames.size());
  for (size_t k = 0; k < scene.frames.size(); ++k) {
    EXPECT_EQ(tracks.features_per_frame[k], 0);
    EXPECT_EQ(tracks.frames_dropped[k].first, static_cast<int>(k));
    EXPECT_EQ(tracks.frames_dropped[k].second, "no features");
  }
}

// A world of soft blobs (random grey levels blurred) with the corner detector's floor set so
// high that no corner passes: the frames of a plain scene. Without photometric pairs every frame
// is dropped; with them frames one and two apart are aligned from their pixels (to within the
// feature pairs' tolerance), each pair entering as bearings.
// A world without corners (smooth noise), turned at 0.5 rad/s for 3 s.
const RenderedScene& CornerlessScene() {
  static const RenderedScene* scene = [] {
    cv::Mat noise(512, 1024, CV_8UC1);
    cv::RNG rng(5);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
    cv::Mat soft, world;
    cv::GaussianBlur(noise, soft, cv::Size(0, 0), 8.0, 8.0, cv::BORDER_REFLECT);
    cv::normalize(soft, soft, 40, 215, cv::NORM_MINMAX);
    cv::cvtColor(soft, world, cv::COLOR_GRAY2RGB);
    Trajectory trajectory;
    for (int i = 0; i <= 300; ++i) {
      const double t = 0.01 * i;
      trajectory.timestamp_s.push_back(t);
      trajectory.q_world_body.push_back(Eigen::Quaterniond(
          Eigen::AngleAxisd(0.5 * t, Eigen::Vector3d(0.2, 0.3, 1.0).normalized())));
    }
    auto* rendered = new RenderedScene;
    std::string error;
    if (!Render(world, trajectory, rendered, &error)) ADD_FAILURE() << error;
    return rendered;
  }();
  return *scene;
}

TEST(BuildFeatureTracks, FramesWithoutCornersAreAlignedFromTheirPixels) {
  const RenderedScene& scene = CornerlessScene();
  std::string error;
  ASSERT_GE(scene.frames.size(), 25u);
  const QuaternionVector priors = Priors(scene);

  FrontEndOptions plain;
  plain.min_corner_response = 1.0;
  FrontEndOptions off = plain;
  off.photometric_pairs = false;
  FeatureTracks tracks;
  ASSERT_TRUE(BuildFeatureTracks(scene.frames, CourseCamera(), priors, off, &tracks, &error))
      << error;
  EXPECT_EQ(tracks.frame_pairs, 0);
  EXPECT_EQ(tracks.frames_dropped.size(), scene.frames.size());

  ASSERT_TRUE(
      BuildFeatureTracks(scene.frames, CourseCamera(), priors, plain, &tracks, &error))
      << error;
  EXPECT_TRUE(tracks.frames_dropped.empty());
  EXPECT_EQ(tracks.photometric_pairs, tracks.frame_pairs);
  // (k, k + 1) and (k, k + 2) for every k.
  EXPECT_EQ(tracks.photometric_pairs, 2 * static_cast<int>(scene.frames.size()) - 3);
  EXPECT_EQ(tracks.photometric_tried, tracks.photometric_pairs);
  ExpectEveryPairAccurate(tracks, scene.truth);
  ExpectConsistentTracks(tracks);
  for (const VerifiedPair& pair : tracks.pairs) {
    EXPECT_TRUE(pair.photometric);
    EXPECT_GE(pair.inliers, 3);
    EXPECT_GT(pair.rms_error_rad, 0.0);
  }
  // Each pair's bearings carry its rotation exactly.
  std::vector<std::vector<const BearingObservation*>> by_track(tracks.num_tracks);
  for (const BearingObservation& o : tracks.observations) by_track[o.track].push_back(&o);
  for (const VerifiedPair& pair : tracks.pairs) {
    for (const auto& observations : by_track) {
      if (observations.size() != 2 || observations[0]->frame != pair.frame_a ||
          observations[1]->frame != pair.frame_b) {
        continue;
      }
      EXPECT_NEAR((observations[0]->bearing_camera - pair.R_a_b * observations[1]->bearing_camera)
                      .norm(),
                  0.0, 1e-9);
    }
  }
}

TEST(RotationAlongPairs, ComposesInFrameOrder) {
  auto turn = [](double deg, const Eigen::Vector3d& axis) {
    return Eigen::Matrix3d(Eigen::AngleAxisd(deg * kDegToRad, axis.normalized()));
  };
  const Eigen::Matrix3d R_0_1 = turn(20, {1, 0, 0});
  const Eigen::Matrix3d R_1_3 = turn(30, {0, 1, 0});
  const Eigen::Matrix3d R_3_4 = turn(15, {0, 0.3, 1});
  FeatureTracks tracks;
  tracks.features_per_frame.assign(6, 0);
  for (const auto& [a, b, R] : {std::tuple<int, int, Eigen::Matrix3d>{0, 1, R_0_1},
                                {1, 3, R_1_3}, {3, 4, R_3_4}}) {
    VerifiedPair pair;
    pair.frame_a = a;
    pair.frame_b = b;
    pair.R_a_b = R;
    tracks.pairs.push_back(pair);
  }
  Eigen::Matrix3d R;
  ASSERT_TRUE(RotationAlongPairs(tracks, 0, 4, &R));
  EXPECT_TRUE(R.isApprox(R_0_1 * R_1_3 * R_3_4, 1e-12));
  ASSERT_TRUE(RotationAlongPairs(tracks, 1, 4, &R));
  EXPECT_TRUE(R.isApprox(R_1_3 * R_3_4, 1e-12));
  EXPECT_FALSE(RotationAlongPairs(tracks, 0, 2, &R));  // 2 is reached by no pair
  EXPECT_FALSE(RotationAlongPairs(tracks, 0, 5, &R));
  EXPECT_FALSE(RotationAlongPairs(tracks, 2, 4, &R));  // the pair into 3 starts before 2
}

// Without corners the front end chains frames one and two apart only; the loop pairs join frames
// further apart, each from the chain's own rotation, and come out as accurate as the chain's.
TEST(PhotometricLoopPairs, JoinFramesFurtherApartFromTheChain) {
  const RenderedScene& scene = CornerlessScene();
  std::string error;
  const QuaternionVector priors = Priors(scene);
  FrontEndOptions options;
  options.min_corner_response = 1.0;  // no corners: every pair is photometric
  const int num_frames = static_cast<int>(scene.frames.size());
  FeatureTracks tracks;
  ASSERT_TRUE(BuildFeatureTracks(scene.frames, CourseCamera(), priors, options, &tracks, &error))
      << error;
  for (const VerifiedPair& pair : tracks.pairs) {
    ASSERT_LE(pair.frame_b - pair.frame_a, options.near_pairs);
  }
  const std::vector<PairToAlign> loops =
      PhotometricLoopPairs(tracks, priors, CourseCamera(), options);
  // 2 per frame while later frames more than two apart overlap (the camera turns 2.9 deg per
  // frame; 0.3 of the view overlaps up to about 40 deg).
  ASSERT_GE(static_cast<int>(loops.size()), num_frames);
  std::vector<int> per_frame(num_frames, 0);
  for (const PairToAlign& loop : loops) {
    EXPECT_GT(loop.frame_b - loop.frame_a, options.near_pairs);
    EXPECT_LE(++per_frame[loop.frame_a], options.photometric_loop_pairs_per_frame);
    Eigen::Matrix3d chain;
    ASSERT_TRUE(RotationAlongPairs(tracks, loop.frame_a, loop.frame_b, &chain));
    EXPECT_TRUE(loop.R_a_b_prior.isApprox(chain, 1e-9));
  }
  const int before = tracks.frame_pairs;
  ASSERT_TRUE(AddPhotometricPairs(CourseCamera(), loops, options, &tracks, &error)) << error;
  EXPECT_GE(tracks.frame_pairs - before, static_cast<int>(loops.size()) * 3 / 4);
  ExpectEveryPairAccurate(tracks, scene.truth);
  ExpectConsistentTracks(tracks);
  // Every frame has a long pair now (or none overlaps): nothing more to ask for.
  for (const PairToAlign& loop : PhotometricLoopPairs(tracks, priors, CourseCamera(), options)) {
    ADD_FAILURE() << "loop " << loop.frame_a << "-" << loop.frame_b << " asked for again";
  }

  // None across segments no chain joins, none when off, none for priors of another count.
  std::vector<int> segments(num_frames, 0);
  for (int k = num_frames / 2; k < num_frames; ++k) segments[k] = 1;
  ASSERT_TRUE(BuildFeatureTracks(scene.frames, CourseCamera(), priors, segments, options,
                                 &tracks, &error))
      << error;
  const std::vector<PairToAlign> split =
      PhotometricLoopPairs(tracks, priors, CourseCamera(), options);
  EXPECT_FALSE(split.empty());
  for (const PairToAlign& loop : split) {
    EXPECT_EQ(segments[loop.frame_a], segments[loop.frame_b]);
  }
  FrontEndOptions off = options;
  off.photometric_loop_pairs_per_frame = 0;
  EXPECT_TRUE(PhotometricLoopPairs(tracks, priors, CourseCamera(), off).empty());
  EXPECT_TRUE(PhotometricLoopPairs(tracks, QuaternionVector(3), CourseCamera(), options).empty());
  off.photometric_loop_pairs_per_frame = 17;
  EXPECT_FALSE(off.IsValid(&error));
  EXPECT_NE(error.find("photometric_loop_pairs_per_frame = 17"), std::string::npos) << error;
}

// Frames 5-8 carry the images of frames 20-23 (a mis-stamped burst, 43 deg of turn away), and
// the pairs chain them only to one another: their views are found elsewhere, they leave.
TEST(FindBorrowedViews, AGroupShowingAnotherTimesViewsIsFound) {
  const RenderedScene& scene = CornerlessScene();
  const int num_frames = static_cast<int>(scene.frames.size());
  ASSERT_GE(num_frames, 25);
  Trajectory body;  // the camera is the body; its true orientation at every frame
  body.timestamp_s = scene.timestamp_s;
  body.q_world_body = scene.truth;
  auto in_burst = [](int k) { return k >= 5 && k <= 8; };
  auto make_tracks = [&](bool burst) {
    FeatureTracks tracks;
    tracks.features_per_frame.assign(num_frames, 0);
    for (int k = 0; k < num_frames; ++k) {
      const cv::Mat& frame = scene.frames[burst && in_burst(k) ? k + 15 : k];
      tracks.alignment_frames.push_back(
          ReduceForAlignment(frame, PhotometricOptions(), &tracks.alignment_scale));
    }
    for (int a = 0; a + 1 < num_frames; ++a) {
      VerifiedPair pair;
      pair.frame_a = a;
      pair.frame_b = in_burst(a) != in_burst(a + 1) ? (a == 4 ? 9 : -1) : a + 1;
      if (pair.frame_b > a) tracks.pairs.push_back(pair);
    }
    return tracks;
  };
  const FrameConsistencyOptions options;
  std::vector<InconsistentFrame> found;
  std::string error;
  ASSERT_TRUE(FindBorrowedViews(make_tracks(true), CourseCamera(), PhotometricOptions(),
                                scene.timestamp_s, {}, body, 0.0, options, {}, &found, &error))
      << error;
  ASSERT_EQ(found.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(found[i].frame, 5 + i);
    EXPECT_EQ(found[i].reason, "inconsistent with the gyro");
  }

  // The same group showing its own views: nothing else looks like it where the gyro turned away.
  ASSERT_TRUE(FindBorrowedViews(make_tracks(false), CourseCamera(), PhotometricOptions(),
                                scene.timestamp_s, {}, body, 0.0, options, {}, &found, &error))
      << error;
  EXPECT_TRUE(found.empty());
  // Its views' own time further away than the span looked at, or dropped already: kept.
  FrameConsistencyOptions near = options;
  near.borrowed_view_max_span_s = 1.0;
  ASSERT_TRUE(FindBorrowedViews(make_tracks(true), CourseCamera(), PhotometricOptions(),
                                scene.timestamp_s, {}, body, 0.0, near, {}, &found, &error));
  EXPECT_TRUE(found.empty());
  std::vector<InconsistentFrame> dropped;
  for (int k = 5; k <= 8; ++k) dropped.push_back({k, "inconsistent with the gyro", -1});
  ASSERT_TRUE(FindBorrowedViews(make_tracks(true), CourseCamera(), PhotometricOptions(),
                                scene.timestamp_s, {}, body, 0.0, options, dropped, &found,
                                &error));
  EXPECT_TRUE(found.empty());
  // Another prior segment for the frames after the burst: no view of theirs is looked at.
  std::vector<int> segments(num_frames, 0);
  for (int k = 9; k < num_frames; ++k) segments[k] = 1;
  ASSERT_TRUE(FindBorrowedViews(make_tracks(true), CourseCamera(), PhotometricOptions(),
                                scene.timestamp_s, segments, body, 0.0, options, {}, &found,
                                &error));
  EXPECT_TRUE(found.empty());
  // No grey copies: nothing to look at. Mismatched sizes and bad options: false.
  FeatureTracks plain = make_tracks(true);
  plain.alignment_frames.clear();
  ASSERT_TRUE(FindBorrowedViews(plain, CourseCamera(), PhotometricOptions(), scene.timestamp_s,
                                {}, body, 0.0, options, {}, &found, &error));
  EXPECT_TRUE(found.empty());
  EXPECT_FALSE(FindBorrowedViews(plain, CourseCamera(), PhotometricOptions(), scene.timestamp_s,
                                 {0, 1}, body, 0.0, options, {}, &found, &error));
  EXPECT_NE(error.find("FindBorrowedViews"), std::string::npos) << error;
  FrameConsistencyOptions bad = options;
  bad.borrowed_view_min_turn_deg = 0.0;
  EXPECT_FALSE(FindBorrowedViews(plain, CourseCamera(), PhotometricOptions(), scene.timestamp_s,
                                 {}, body, 0.0, bad, {}, &found, &error));
  EXPECT_NE(error.find("borrowed_view_min_turn_deg"), std::string::npos) << error;
}

// The priors' relative rotations 3 deg off (a time offset not yet known, in a fast turn): the
// front end's alignments move beyond their 2 deg and fail; at the right priors they succeed.
TEST(AddPhotometricPairsAtPriors, AlignsAgainWhatWrongPriorsMissed) {
  const RenderedScene& scene = CornerlessScene();
  std::string error;
  ASSERT_GE(scene.frames.size(), 25u);
  const QuaternionVector priors = Priors(scene);
  QuaternionVector drifting = priors;
  for (size_t k = 0; k < drifting.size(); ++k) {
    drifting[k] = drifting[k] * Eigen::Quaterniond(Eigen::AngleAxisd(
                                    3.0 * kDegToRad * k, Eigen::Vector3d(0.0, 0.6, 0.8)));
  }
  FrontEndOptions options;
  options.min_corner_response = 1.0;  // no corners: every pair is photometric
  const int num_frames = static_cast<int>(scene.frames.size());
  FeatureTracks tracks;
  ASSERT_TRUE(
      BuildFeatureTracks(scene.frames, CourseCamera(), drifting, options, &tracks, &error))
      << error;
  EXPECT_EQ(tracks.frame_pairs, 0);
  EXPECT_EQ(static_cast<int>(tracks.frames_dropped.size()), num_frames);
  ASSERT_EQ(static_cast<int>(tracks.alignment_frames.size()), num_frames);

  ASSERT_TRUE(AddPhotometricPairsAtPriors(CourseCamera(), priors, FramesNoPairJoins(tracks, {}),
                                          options, &tracks, &error))
      << error;
  EXPECT_EQ(tracks.frame_pairs, 2 * num_frames - 3);
  EXPECT_EQ(tracks.photometric_pairs, tracks.frame_pairs);
  EXPECT_EQ(tracks.photometric_pairs_added, tracks.frame_pairs);
  EXPECT_TRUE(tracks.frames_dropped.empty());
  ExpectEveryPairAccurate(tracks, scene.truth);
  ExpectConsistentTracks(tracks);
  for (size_t p = 1; p < tracks.pairs.size(); ++p) {
    const VerifiedPair& x = tracks.pairs[p - 1];
    const VerifiedPair& y = tracks.pairs[p];
    EXPECT_TRUE(x.frame_a < y.frame_a || (x.frame_a == y.frame_a && x.frame_b < y.frame_b));
  }
  // The pairs compose along the chain to the truth's relative rotation.
  Eigen::Matrix3d R_2_9;
  ASSERT_TRUE(RotationAlongPairs(tracks, 2, 9, &R_2_9));
  const Eigen::Quaterniond truth_2_9 = scene.truth[2].conjugate() * scene.truth[9];
  EXPECT_LT(AngleBetween(Eigen::Quaterniond(R_2_9), truth_2_9), 0.2 * kDegToRad);
  EXPECT_FALSE(RotationAlongPairs(tracks, 5, 5, &R_2_9));
  EXPECT_FALSE(RotationAlongPairs(tracks, 5, num_frames, &R_2_9));
  // Nothing left to join: a second call adds nothing.
  const int tried = tracks.photometric_tried;
  ASSERT_TRUE(AddPhotometricPairsAtPriors(CourseCamera(), priors, FramesNoPairJoins(tracks, {}),
                                          options, &tracks, &error))
      << error;
  EXPECT_EQ(tracks.frame_pairs, 2 * num_frames - 3);
  EXPECT_EQ(tracks.photometric_tried, tried);

  // Different segments are not aligned across.
  std::vector<int> segments(num_frames, 0);
  for (int k = num_frames / 2; k < num_frames; ++k) segments[k] = 1;
  ASSERT_TRUE(BuildFeatureTracks(scene.frames, CourseCamera(), drifting, segments, options,
                                 &tracks, &error))
      << error;
  ASSERT_TRUE(AddPhotometricPairsAtPriors(CourseCamera(), priors,
                                          FramesNoPairJoins(tracks, segments), options, &tracks,
                                          &error))
      << error;
  EXPECT_EQ(tracks.frame_pairs, 2 * num_frames - 3 - 3);
  for (const VerifiedPair& pair : tracks.pairs) {
    EXPECT_EQ(segments[pair.frame_a], segments[pair.frame_b]);
  }
  // No chain joins the two segments.
  EXPECT_FALSE(RotationAlongPairs(tracks, 2, num_frames - 2, &R_2_9));
  EXPECT_TRUE(RotationAlongPairs(tracks, 2, num_frames / 2 - 1, &R_2_9));

  // Bad input: one line, false.
  EXPECT_FALSE(AddPhotometricPairsAtPriors(CourseCamera(), QuaternionVector(3), {}, options,
                                           &tracks, &error));
  EXPECT_NE(error.find("orientation priors"), std::string::npos) << error;
  QuaternionVector zero = priors;
  zero[4] = Eigen::Quaterniond(0, 0, 0, 0);
  EXPECT_FALSE(AddPhotometricPairsAtPriors(CourseCamera(), zero, {}, options, &tracks, &error));
  EXPECT_NE(error.find("orientation prior 4"), std::string::npos) << error;
  for (const std::pair<int, int>& bad :
       {std::pair<int, int>{3, 3}, {5, 2}, {-1, 2}, {0, num_frames}}) {
    EXPECT_FALSE(
        AddPhotometricPairsAtPriors(CourseCamera(), priors, {bad}, options, &tracks, &error));
    EXPECT_NE(error.find("is not two frames in order"), std::string::npos) << error;
  }
  // A pair further apart, asked for by name (e.g. across frames the consistency check drops).
  const int pairs_before = tracks.frame_pairs;
  ASSERT_TRUE(
      AddPhotometricPairsAtPriors(CourseCamera(), priors, {{3, 6}}, options, &tracks, &error))
      << error;
  EXPECT_EQ(tracks.frame_pairs, pairs_before + 1);
  ExpectEveryPairAccurate(tracks, scene.truth);
  FrontEndOptions off = options;
  off.photometric_pairs = false;
  ASSERT_TRUE(BuildFeatureTracks(scene.frames, CourseCamera(), priors, off, &tracks, &error))
      << error;
  EXPECT_FALSE(AddPhotometricPairsAtPriors(CourseCamera(), priors, {}, off, &tracks, &error));
  EXPECT_NE(error.find("no grey copies"), std::string::npos) << error;
  EXPECT_FALSE(AddPhotometricPairs(CourseCamera(), {{2, 4, Eigen::Matrix3d::Identity()}}, off,
                                   &tracks, &error));
  EXPECT_NE(error.find("no grey copies"), std::string::npos) << error;
}

TEST(BuildFeatureTracks, WrongPriorOnOneFrameGivesNoWrongPairs) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  const RenderedScene& scene = ViconScene();
  ASSERT_GE(scene.frames.size(), 40u);
  QuaternionVector priors = Priors(scene);
  constexpr int kBadFrame = 20;
  priors[kBadFrame] =
      priors[kBadFrame] * Eigen::Quaterniond(Eigen::AngleAxisd(
                              12.0 * kDegToRad, Eigen::Vector3d(0.3, 1, 0.5).normalized()));
  FeatureTracks tracks;
  std::string error;
  ASSERT_TRUE(
      BuildFeatureTracks(scene.frames, CourseCamera(), priors, FrontEndOptions(), &tracks, &error))
      << error;
  ExpectEveryPairAccurate(tracks, scene.truth);
  ExpectConsistentTracks(tracks);
  for (const VerifiedPair& pair : tracks.pairs) {
    EXPECT_TRUE(pair.frame_a != kBadFrame && pair.frame_b != kBadFrame)
        << "pair " << pair.frame_a << "-" << pair.frame_b;
  }
  ASSERT_EQ(tracks.frames_dropped.size(), 1u);
  EXPECT_EQ(tracks.frames_dropped[0].first, kBadFrame);
  EXPECT_EQ(tracks.frames_dropped[0].second, "no verified pair");
  EXPECT_GE(tracks.frame_pairs, 50);  // the others still match
}

// Prior segments of `n` frames whose IMU was blind over frames first..last: each frame of the
// stretch its own segment, the frames after it one more.
std::vector<int> BlindStretchSegments(size_t n, int first, int last) {
  std::vector<int> segment(n, 0);
  for (size_t k = first; k < n; ++k) {
    segment[k] = static_cast<int>(k) <= last ? static_cast<int>(k) - first + 1 : last - first + 2;
  }
  return segment;
}

// Where the IMU was blind (a gyro dropout), its priors are a smooth guess: here frames 15-25
// carry a 25 deg swing the priors do not have. Told where the priors break, the front end
// matches those frames without the window and still finds only right pairs.
TEST(BuildFeatureTracks, FramesWherePriorsBreakAreMatchedWithoutThem) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  const RenderedScene& scene = ViconScene();
  ASSERT_GE(scene.frames.size(), 40u);
  QuaternionVector priors = Priors(scene);
  constexpr int kFirst = 15, kLast = 25;
  const std::vector<int> segment = BlindStretchSegments(priors.size(), kFirst, kLast);
  for (int k = kFirst; k <= kLast; ++k) {
    const double swing_deg = 25.0 * std::sin(kPi * (k - kFirst + 1) / (kLast - kFirst + 2));
    priors[k] = Eigen::Quaterniond(Eigen::AngleAxisd(swing_deg * kDegToRad,
                                                     Eigen::Vector3d::UnitZ())) *
                priors[k];
  }
  std::string error;
  FeatureTracks guided, told;
  ASSERT_TRUE(
      BuildFeatureTracks(scene.frames, CourseCamera(), priors, FrontEndOptions(), &guided, &error))
      << error;
  ASSERT_TRUE(BuildFeatureTracks(scene.frames, CourseCamera(), priors, segment, FrontEndOptions(),
                                 &told, &error))
      << error;
  auto dropped_in_stretch = [](const FeatureTracks& tracks) {
    int dropped = 0;
    for (const auto& [frame, reason] : tracks.frames_dropped) {
      dropped += frame >= kFirst && frame <= kLast ? 1 : 0;
    }
    return dropped;
  };
  // Verified pairs with one frame in the stretch and one outside it.
  auto pairs_across = [](const FeatureTracks& tracks) {
    int across = 0;
    for (const VerifiedPair& pair : tracks.pairs) {
      const bool a_in = pair.frame_a >= kFirst && pair.frame_a <= kLast;
      const bool b_in = pair.frame_b >= kFirst && pair.frame_b <= kLast;
      across += a_in != b_in ? 1 : 0;
    }
    return across;
  };
  // The windows miss where the priors are wrong: the stretch is cut off from the rest.
  EXPECT_EQ(pairs_across(guided), 0);
  EXPECT_EQ(dropped_in_stretch(told), 0);
  EXPECT_GE(pairs_across(told), 2);
  ExpectEveryPairAccurate(told, scene.truth);
  ExpectConsistentTracks(told);
  EXPECT_GT(told.frame_pairs, guided.frame_pairs);
}

// A gyro dropout in frames without corners: the priors there are wrong and say so (each frame its
// own segment), so neither features nor the front end's alignments join the stretch; the
// camera's turn before it, continued, bridges it frame by frame from both ends.
TEST(BridgeSegmentBreaks, AlignsAcrossADropoutFromTheTurnBeforeIt) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  const RenderedScene& scene = ViconScene();
  ASSERT_GE(scene.frames.size(), 40u);
  QuaternionVector priors = Priors(scene);
  constexpr int kFirst = 15, kLast = 25;
  const std::vector<int> segment = BlindStretchSegments(priors.size(), kFirst, kLast);
  for (int k = kFirst; k <= kLast; ++k) {
    priors[k] = Eigen::Quaterniond(Eigen::AngleAxisd(20.0 * kDegToRad, Eigen::Vector3d::UnitZ())) *
                priors[kFirst - 1];  // a frozen gyro: the prior stops turning, 20 deg off
  }
  FrontEndOptions plain;
  plain.min_corner_response = 1.0;  // no corners: only alignments from the pixels
  std::string error;
  FeatureTracks tracks;
  ASSERT_TRUE(
      BuildFeatureTracks(scene.frames, CourseCamera(), priors, segment, plain, &tracks, &error))
      << error;
  auto dropped_in_stretch = [&tracks]() {
    int dropped = 0;
    for (const auto& [frame, reason] : tracks.frames_dropped) {
      dropped += frame >= kFirst && frame <= kLast ? 1 : 0;
    }
    return dropped;
  };
  EXPECT_EQ(dropped_in_stretch(), kLast - kFirst + 1);
  FeatureTracks unbridged = tracks;
  FrontEndOptions off = plain;
  off.segment_bridge_start_step_deg = 0.0;
  int bridged = -1;
  ASSERT_TRUE(BridgeSegmentBreaks(CourseCamera(), priors, segment, scene.timestamp_s, {}, off,
                                  &unbridged, &bridged, &error))
      << error;
  EXPECT_EQ(bridged, 0);
  EXPECT_EQ(unbridged.frame_pairs, tracks.frame_pairs);

  ASSERT_TRUE(BridgeSegmentBreaks(CourseCamera(), priors, segment, scene.timestamp_s, {}, plain,
                                  &tracks, &bridged, &error))
      << error;
  // The 12 consecutive pairs from frame 14 to 26.
  EXPECT_EQ(bridged, kLast - kFirst + 2);
  EXPECT_EQ(dropped_in_stretch(), 0);
  ExpectEveryPairAccurate(tracks, scene.truth);
  ExpectConsistentTracks(tracks);

  // Frames excluded (e.g. by the consistency check) are not aligned: the chain stops there and
  // is taken up from the other end.
  FeatureTracks with_excluded = unbridged;
  std::vector<bool> excluded(priors.size(), false);
  excluded[20] = true;
  ASSERT_TRUE(BridgeSegmentBreaks(CourseCamera(), priors, segment, scene.timestamp_s, excluded,
                                  plain, &with_excluded, &bridged, &error))
      << error;
  EXPECT_EQ(bridged, kLast - kFirst);
  for (const VerifiedPair& pair : with_excluded.pairs) {
    EXPECT_NE(pair.frame_a, 20);
    EXPECT_NE(pair.frame_b, 20);
  }
  ExpectEveryPairAccurate(with_excluded, scene.truth);

  // The turns before and after the dropout 5 deg off (the priors of frames 14 and 26 turned, so
  // that their pairs with 13 and 27 are not verified and the continued turns come from the
  // priors): the continued start misses by more than an alignment may move (2 deg), one of the
  // cube's starts around it does not.
  QuaternionVector off_priors = priors;
  const Eigen::Vector3d off_rad = 5.0 * kDegToRad * Eigen::Vector3d(1.0, 1.0, 0.0).normalized();
  for (const int k : {kFirst - 1, kLast + 1}) {
    off_priors[k] =
        off_priors[k] * Eigen::Quaterniond(Eigen::AngleAxisd(off_rad.norm(), off_rad.normalized()));
  }
  FeatureTracks off_tracks;
  ASSERT_TRUE(BuildFeatureTracks(scene.frames, CourseCamera(), off_priors, segment, plain,
                                 &off_tracks, &error))
      << error;
  Eigen::Matrix3d joined_before;
  ASSERT_FALSE(RotationAlongPairs(off_tracks, kFirst - 2, kFirst - 1, &joined_before));
  FeatureTracks continued_only = off_tracks;
  FrontEndOptions one_start = plain;
  one_start.segment_bridge_start_step_deg = 1e-9;  // the 26 starts on the continued one
  ASSERT_TRUE(BridgeSegmentBreaks(CourseCamera(), off_priors, segment, scene.timestamp_s, {},
                                  one_start, &continued_only, &bridged, &error))
      << error;
  const int bridged_from_one_start = bridged;
  ASSERT_TRUE(BridgeSegmentBreaks(CourseCamera(), off_priors, segment, scene.timestamp_s, {},
                                  plain, &off_tracks, &bridged, &error))
      << error;
  EXPECT_GT(bridged, bridged_from_one_start);
  EXPECT_EQ(bridged, kLast - kFirst + 2);
  ExpectEveryPairAccurate(off_tracks, scene.truth);
  EXPECT_FALSE(BridgeSegmentBreaks(CourseCamera(), priors, {0, 1}, scene.timestamp_s, {}, plain,
                                   &with_excluded, &bridged, &error));
  EXPECT_NE(error.find("2 segment ids"), std::string::npos) << error;
}

TEST(BuildFeatureTracks, RepetitiveTextureGivesNoWrongPairs) {
  // A checkerboard of 3 deg squares (16 px of the course camera; the same corner repeats every
  // 4.2 deg, 23 px, inside the 24 px search window), priors off by +-0.5 deg alternately: every
  // corner has look-alikes in the window, and at 2 deg per frame frames 3 apart look the same
  // at the same pixels (6 deg, one period): such a chance set is 5 deg from the priors.
  cv::Mat world(1024, 2048, CV_8UC3);
  const int square_px = 2048 / 120;
  for (int r = 0; r < world.rows; ++r) {
    for (int c = 0; c < world.cols; ++c) {
      const bool white = ((r / square_px) + (c / square_px)) % 2 == 0;
      world.at<cv::Vec3b>(r, c) = white ? cv::Vec3b(220, 220, 220) : cv::Vec3b(30, 30, 30);
    }
  }
  Trajectory trajectory;
  for (int k = 0; k <= 200; ++k) {
    const double t_s = k * 0.01;
    trajectory.timestamp_s.push_back(t_s);
    trajectory.q_world_body.push_back(
        Eigen::Quaterniond(Eigen::AngleAxisd(20.0 * kDegToRad * t_s, Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(10.0 * kDegToRad, Eigen::Vector3d::UnitY())));
  }
  RenderedScene scene;
  std::string error;
  ASSERT_TRUE(Render(world, trajectory, &scene, &error)) << error;
  QuaternionVector priors;
  for (size_t k = 0; k < scene.truth.size(); ++k) {
    const double sign = k % 2 == 0 ? 1.0 : -1.0;
    priors.push_back(scene.truth[k] * Eigen::Quaterniond(Eigen::AngleAxisd(
                                          sign * 0.5 * kDegToRad, Eigen::Vector3d::UnitZ())));
  }
  FeatureTracks tracks;
  ASSERT_TRUE(
      BuildFeatureTracks(scene.frames, CourseCamera(), priors, FrontEndOptions(), &tracks, &error))
      << error;
  EXPECT_GT(tracks.features_per_frame[0], 50);  // plenty of corners, all alike
  RecordProperty("verified_pairs", tracks.frame_pairs);
  ExpectEveryPairAccurate(tracks, scene.truth);
  ExpectConsistentTracks(tracks);
  // Without any prior (every frame its own segment: matched against every feature), the
  // look-alikes are everywhere; still no wrong pair.
  std::vector<int> segment(priors.size());
  for (size_t k = 0; k < segment.size(); ++k) segment[k] = static_cast<int>(k);
  FeatureTracks unguided;
  ASSERT_TRUE(BuildFeatureTracks(scene.frames, CourseCamera(), priors, segment,
                                 FrontEndOptions(), &unguided, &error))
      << error;
  RecordProperty("verified_pairs_unguided", unguided.frame_pairs);
  ExpectEveryPairAccurate(unguided, scene.truth);
  ExpectConsistentTracks(unguided);
}

TEST(BuildFeatureTracks, RejectsWrongFrameSizeAndCountNamingThem) {
  std::vector<cv::Mat> frames = {cv::Mat(240, 320, CV_8UC3, cv::Scalar(0)),
                                 cv::Mat(120, 160, CV_8UC3, cv::Scalar(0))};
  QuaternionVector priors(2, Eigen::Quaterniond::Identity());
  FeatureTracks tracks;
  std::string error;
  EXPECT_FALSE(
      BuildFeatureTracks(frames, CourseCamera(), priors, FrontEndOptions(), &tracks, &error));
  EXPECT_EQ(error, "BuildFeatureTracks: frame 1: expected 240 x 320 pixels, got 120 x 160");
  frames[1] = cv::Mat(240, 320, CV_32FC1, cv::Scalar(0));
  EXPECT_FALSE(
      BuildFeatureTracks(frames, CourseCamera(), priors, FrontEndOptions(), &tracks, &error));
  EXPECT_NE(error.find("frame 1: expected 8-bit RGB"), std::string::npos) << error;
  priors.pop_back();
  EXPECT_FALSE(
      BuildFeatureTracks(frames, CourseCamera(), priors, FrontEndOptions(), &tracks, &error));
  EXPECT_EQ(error, "BuildFeatureTracks: 2 frames but 1 orientation priors");
  frames.assign(2, cv::Mat(240, 320, CV_8UC3, cv::Scalar(0)));
  priors.assign(2, Eigen::Quaterniond(0, 0, 0, 0));
  EXPECT_FALSE(
      BuildFeatureTracks(frames, CourseCamera(), priors, FrontEndOptions(), &tracks, &error));
  EXPECT_EQ(error, "BuildFeatureTracks: orientation prior 0 is zero or not finite");
  // Exposure paths: one per frame, unit orientations.
  priors.assign(2, Eigen::Quaterniond::Identity());
  const FrameBatchReader read = [&frames](int first, int count, std::vector<cv::Mat>* batch,
                                          std::string*) {
    batch->assign(frames.begin() + first, frames.begin() + first + count);
    return true;
  };
  std::vector<QuaternionVector> paths(1, QuaternionVector(8, Eigen::Quaterniond::Identity()));
  EXPECT_FALSE(BuildFeatureTracks(2, read, CourseCamera(), priors, {}, paths, FrontEndOptions(),
                                  &tracks, &error));
  EXPECT_EQ(error, "BuildFeatureTracks: 2 frames but 1 exposure paths");
  paths.assign(2, QuaternionVector(8, Eigen::Quaterniond(2, 0, 0, 0)));
  EXPECT_FALSE(BuildFeatureTracks(2, read, CourseCamera(), priors, {}, paths, FrontEndOptions(),
                                  &tracks, &error));
  EXPECT_EQ(error, "BuildFeatureTracks: an exposure path holds a non-unit orientation");
}

TEST(BuildFeatureTracks, CancelledStopsWithAnError) {
  const std::vector<cv::Mat> frames(3, cv::Mat(240, 320, CV_8UC3, cv::Scalar(0)));
  const QuaternionVector priors(3, Eigen::Quaterniond::Identity());
  FeatureTracks tracks;
  std::string error;
  EXPECT_FALSE(BuildFeatureTracks(frames, CourseCamera(), priors, FrontEndOptions(), &tracks,
                                  &error, [] { return true; }));
  EXPECT_EQ(error, "interrupted");
}

TEST(FrontEndOptions, InvalidFieldsAreNamedWithValueAndRule) {
  FrontEndOptions options;
  std::string error;
  EXPECT_TRUE(options.IsValid(&error)) << error;
  options.min_inliers = 1;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "FrontEndOptions::min_inliers = 1: must be >= 2");
  options = FrontEndOptions();
  options.search_radius_px = -3;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "FrontEndOptions::search_radius_px = -3: must be > 0");
  options = FrontEndOptions();
  options.near_pairs = 20;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "FrontEndOptions::near_pairs = 20: must be in [1, max_pairs_per_frame]");
  for (const double step_deg : {-1.0, 46.0, std::nan("")}) {
    FrontEndOptions bridge;
    bridge.segment_bridge_start_step_deg = step_deg;
    EXPECT_FALSE(bridge.IsValid(&error)) << step_deg;
    EXPECT_NE(error.find("FrontEndOptions::segment_bridge_start_step_deg = "), std::string::npos);
    EXPECT_NE(error.find("must be in [0, 45] (0: not bridged)"), std::string::npos) << error;
  }
  FeatureTracks tracks;
  EXPECT_FALSE(BuildFeatureTracks({}, CourseCamera(), {}, options, &tracks, &error));
  EXPECT_NE(error.find("near_pairs"), std::string::npos);
}

}  // namespace
}  // namespace orientrack::vision
