#include "vision/frame_consistency.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "core/quaternion.h"
#include "core/units.h"

namespace orientrack::vision {
namespace {

using ::testing::ElementsAre;
using ::testing::Field;

// A body turning about a tilted axis at a rate that varies (20 to 100 deg/s), 100 Hz samples
// over 12 s; frames at 10 Hz on the same clock (offset 0), each a random texture of its own.
struct Scene {
  Trajectory body;
  std::vector<double> frame_timestamp_s;
  std::vector<cv::Mat> frames;
  FeatureTracks tracks;  // verified pairs between frames up to 3 apart, rotations exact
};

Eigen::Quaterniond BodyAt(const Trajectory& body, double t_s) {
  Eigen::Quaterniond q;
  EXPECT_TRUE(body.Interpolate(t_s, &q));
  return q;
}

Scene MakeScene() {
  Scene scene;
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();
  double angle_rad = 0.0;
  for (int i = 0; i <= 1200; ++i) {
    const double t = 0.01 * i;
    scene.body.timestamp_s.push_back(t);
    scene.body.q_world_body.push_back(Exp<double>(Eigen::Vector3d(angle_rad * axis)));
    const double rate_deg_s = 60.0 + 40.0 * std::sin(0.9 * t);
    angle_rad += 0.01 * rate_deg_s * kDegToRad;
  }
  std::mt19937 rng(7);
  for (int k = 0; k < 100; ++k) {
    scene.frame_timestamp_s.push_back(0.5 + 0.1 * k);
    cv::Mat frame(48, 64, CV_8UC3);
    cv::randu(frame, cv::Scalar::all(0), cv::Scalar::all(255));
    scene.frames.push_back(frame);
  }
  return scene;
}

// Pairs (a, b) for b - a in 1..3 with the rotation of the views the frames show: frame k shows
// the view at view_s[k].
void AddPairs(const std::vector<double>& view_s, Scene* scene) {
  scene->tracks.pairs.clear();
  for (int a = 0; a < static_cast<int>(view_s.size()); ++a) {
    for (int b = a + 1; b <= a + 3 && b < static_cast<int>(view_s.size()); ++b) {
      VerifiedPair pair;
      pair.frame_a = a;
      pair.frame_b = b;
      pair.R_a_b = (BodyAt(scene->body, view_s[a]).conjugate() * BodyAt(scene->body, view_s[b]))
                       .toRotationMatrix();
      pair.inliers = 50;
      scene->tracks.pairs.push_back(pair);
    }
  }
}

constexpr double kPixelAngleRad = 0.19 * kDegToRad;

TEST(CheckFrameConsistency, CleanFramesPassAndFaultyOnesAreNamed) {
  Scene scene = MakeScene();
  AddPairs(scene.frame_timestamp_s, &scene);
  FrameConsistencyReport report;
  std::string error;
  ASSERT_TRUE(CheckFrameConsistency(scene.frames, scene.frame_timestamp_s, {}, scene.tracks,
                                    scene.body, 0.0, kPixelAngleRad, FrameConsistencyOptions(),
                                    &report, &error))
      << error;
  EXPECT_TRUE(report.inconsistent.empty());
  EXPECT_EQ(report.pairs_tested, static_cast<int>(scene.tracks.pairs.size()));
  EXPECT_EQ(report.pairs_inconsistent, 0);

  // Frames 40-42 show the views of 2 s later (a mis-stamped burst); 70 and 71 repeat 69.
  std::vector<double> view_s = scene.frame_timestamp_s;
  for (int k = 40; k <= 42; ++k) view_s[k] += 2.0;
  view_s[70] = view_s[71] = view_s[69];
  scene.frames[70] = scene.frames[69].clone();
  scene.frames[71] = scene.frames[69].clone();
  AddPairs(view_s, &scene);
  ASSERT_TRUE(CheckFrameConsistency(scene.frames, scene.frame_timestamp_s, {}, scene.tracks,
                                    scene.body, 0.0, kPixelAngleRad, FrameConsistencyOptions(),
                                    &report, &error))
      << error;
  EXPECT_THAT(report.inconsistent,
              ElementsAre(Field(&InconsistentFrame::frame, 40), Field(&InconsistentFrame::frame, 41),
                          Field(&InconsistentFrame::frame, 42), Field(&InconsistentFrame::frame, 70),
                          Field(&InconsistentFrame::frame, 71)));
  EXPECT_EQ(report.inconsistent[0].reason, "inconsistent with the gyro");
  EXPECT_EQ(report.inconsistent[3].reason, "repeats frame 69");
  EXPECT_EQ(report.inconsistent[4].reason, "repeats frame 69");
  EXPECT_EQ(report.inconsistent[4].repeats, 69);

  // The same pairs across a prior segment boundary are not tested: the IMU did not see them.
  std::vector<int> segment(scene.frames.size(), 0);
  for (int k = 40; k < static_cast<int>(segment.size()); ++k) segment[k] = 1;
  for (int k = 43; k < static_cast<int>(segment.size()); ++k) segment[k] = 2;
  ASSERT_TRUE(CheckFrameConsistency(scene.frames, scene.frame_timestamp_s, segment, scene.tracks,
                                    scene.body, 0.0, kPixelAngleRad, FrameConsistencyOptions(),
                                    &report, &error));
  EXPECT_LT(report.pairs_tested, static_cast<int>(scene.tracks.pairs.size()));
}

// A burst whose frames agree with the gyro among themselves (the motion they show resembles the
// motion at their stamps) but with no frame around them: an island, when the view jumps at both
// of its ends (no pair joins them to the frames next to them). Where the end pairs exist (the
// view moves on smoothly: the IMU is what is wrong there), nothing is dropped.
TEST(CheckFrameConsistency, AnIslandOfFramesIsDroppedWhenTheViewJumpsAtItsEnds) {
  Scene scene = MakeScene();
  AddPairs(scene.frame_timestamp_s, &scene);
  auto in_burst = [](int k) { return k >= 40 && k <= 49; };
  for (VerifiedPair& pair : scene.tracks.pairs) {
    if (in_burst(pair.frame_a) == in_burst(pair.frame_b)) continue;
    // Across the burst's ends: the rotation to a view 2 s away.
    const int inside = in_burst(pair.frame_a) ? pair.frame_a : pair.frame_b;
    std::vector<double> view_s = {scene.frame_timestamp_s[pair.frame_a],
                                  scene.frame_timestamp_s[pair.frame_b]};
    view_s[inside == pair.frame_a ? 0 : 1] += 2.0;
    pair.R_a_b = (BodyAt(scene.body, view_s[0]).conjugate() * BodyAt(scene.body, view_s[1]))
                     .toRotationMatrix();
  }
  FrameConsistencyReport report;
  std::string error;
  ASSERT_TRUE(CheckFrameConsistency(scene.frames, scene.frame_timestamp_s, {}, scene.tracks,
                                    scene.body, 0.0, kPixelAngleRad, FrameConsistencyOptions(),
                                    &report, &error));
  EXPECT_TRUE(report.inconsistent.empty());  // joined at both ends: kept

  FeatureTracks jumped = scene.tracks;
  jumped.pairs.erase(std::remove_if(jumped.pairs.begin(), jumped.pairs.end(),
                                    [](const VerifiedPair& p) {
                                      return (p.frame_a == 39 && p.frame_b == 40) ||
                                             (p.frame_a == 49 && p.frame_b == 50);
                                    }),
                     jumped.pairs.end());
  ASSERT_TRUE(CheckFrameConsistency(scene.frames, scene.frame_timestamp_s, {}, jumped,
                                    scene.body, 0.0, kPixelAngleRad, FrameConsistencyOptions(),
                                    &report, &error));
  ASSERT_EQ(report.inconsistent.size(), 10u);
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(report.inconsistent[k].frame, 40 + k);
    EXPECT_EQ(report.inconsistent[k].reason, "inconsistent with the gyro");
  }
}

// A burst that matches only itself (the front end verified no pair between it and any other
// frame) while the frames on both sides match views as far away as the burst's ends: cut off,
// dropped. Where a side's frame matches nothing that far (few features, or the burst's end is
// further than any of its pairs), the burst may be a stretch the front end could not follow:
// kept.
TEST(CheckFrameConsistency, ABurstThatMatchesOnlyItselfIsDropped) {
  Scene scene = MakeScene();
  AddPairs(scene.frame_timestamp_s, &scene);
  auto in_burst = [](int k) { return k >= 40 && k <= 49; };
  FeatureTracks cut = scene.tracks;
  cut.pairs.erase(std::remove_if(cut.pairs.begin(), cut.pairs.end(),
                                 [&](const VerifiedPair& p) {
                                   return in_burst(p.frame_a) != in_burst(p.frame_b);
                                 }),
                  cut.pairs.end());
  FrameConsistencyReport report;
  std::string error;
  ASSERT_TRUE(CheckFrameConsistency(scene.frames, scene.frame_timestamp_s, {}, cut, scene.body,
                                    0.0, kPixelAngleRad, FrameConsistencyOptions(), &report,
                                    &error));
  ASSERT_EQ(report.inconsistent.size(), 10u);
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(report.inconsistent[k].frame, 40 + k);
    EXPECT_EQ(report.inconsistent[k].reason, "inconsistent with the gyro");
  }

  // Frame 50 matched nothing (too few features): nothing says the burst should have matched it.
  FeatureTracks weak = cut;
  weak.pairs.erase(std::remove_if(weak.pairs.begin(), weak.pairs.end(),
                                  [](const VerifiedPair& p) {
                                    return p.frame_a == 50 || p.frame_b == 50;
                                  }),
                   weak.pairs.end());
  ASSERT_TRUE(CheckFrameConsistency(scene.frames, scene.frame_timestamp_s, {}, weak, scene.body,
                                    0.0, kPixelAngleRad, FrameConsistencyOptions(), &report,
                                    &error));
  EXPECT_TRUE(report.inconsistent.empty());

  // Where consecutive frames often miss each other (fast motion, blur), a run cut off says
  // nothing: every third consecutive pair missing, kept.
  FeatureTracks unreliable = cut;
  unreliable.pairs.erase(std::remove_if(unreliable.pairs.begin(), unreliable.pairs.end(),
                                        [](const VerifiedPair& p) {
                                          return p.frame_b == p.frame_a + 1 && p.frame_a % 3 == 0;
                                        }),
                         unreliable.pairs.end());
  ASSERT_TRUE(CheckFrameConsistency(scene.frames, scene.frame_timestamp_s, {}, unreliable,
                                    scene.body, 0.0, kPixelAngleRad, FrameConsistencyOptions(),
                                    &report, &error));
  EXPECT_TRUE(report.inconsistent.empty());

  // Across a prior segment boundary the gyro predicts nothing: kept.
  std::vector<int> segment(scene.frames.size(), 0);
  for (int k = 40; k < static_cast<int>(segment.size()); ++k) segment[k] = 1;
  ASSERT_TRUE(CheckFrameConsistency(scene.frames, scene.frame_timestamp_s, segment, cut,
                                    scene.body, 0.0, kPixelAngleRad, FrameConsistencyOptions(),
                                    &report, &error));
  EXPECT_TRUE(report.inconsistent.empty());
}

TEST(CheckFrameConsistency, AFrameAtRestIsNoRepeat) {
  // Equal frames while the body does not turn: a camera at rest, not a stalled driver.
  Scene scene = MakeScene();
  for (Eigen::Quaterniond& q : scene.body.q_world_body) q = Eigen::Quaterniond::Identity();
  for (cv::Mat& frame : scene.frames) frame = scene.frames[0].clone();
  AddPairs(scene.frame_timestamp_s, &scene);
  FrameConsistencyReport report;
  std::string error;
  ASSERT_TRUE(CheckFrameConsistency(scene.frames, scene.frame_timestamp_s, {}, scene.tracks,
                                    scene.body, 0.0, kPixelAngleRad, FrameConsistencyOptions(),
                                    &report, &error));
  EXPECT_TRUE(report.inconsistent.empty());
}

TEST(CheckFrameConsistency, ATimeOffsetShiftsThePrediction) {
  // Frames stamped 30 ms late on the camera clock: with the offset given, every pair agrees.
  Scene scene = MakeScene();
  std::vector<double> view_s = scene.frame_timestamp_s;
  AddPairs(view_s, &scene);
  for (double& t : scene.frame_timestamp_s) t += 0.03;
  FrameConsistencyReport report;
  std::string error;
  ASSERT_TRUE(CheckFrameConsistency(scene.frames, scene.frame_timestamp_s, {}, scene.tracks,
                                    scene.body, 0.03, kPixelAngleRad, FrameConsistencyOptions(),
                                    &report, &error));
  EXPECT_EQ(report.pairs_inconsistent, 0);
}

TEST(CheckFrameConsistency, RejectsBadOptionsAndSizes) {
  Scene scene = MakeScene();
  FrameConsistencyReport report;
  std::string error;
  FrameConsistencyOptions options;
  options.max_sigmas = 0;
  EXPECT_FALSE(CheckFrameConsistency(scene.frames, scene.frame_timestamp_s, {}, scene.tracks,
                                     scene.body, 0.0, kPixelAngleRad, options, &report, &error));
  EXPECT_EQ(error, "FrameConsistencyOptions::max_sigmas = 0: must be > 0");
  options = FrameConsistencyOptions();
  options.cut_off_min_match_fraction = 1.5;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "FrameConsistencyOptions::cut_off_min_match_fraction = 1.5: must be in [0, 1]");
  options = FrameConsistencyOptions();
  options.floor_rad = std::nan("");
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "FrameConsistencyOptions::floor_rad = nan: must be finite");
  std::vector<double> short_timestamps(scene.frame_timestamp_s.begin(),
                                       scene.frame_timestamp_s.end() - 1);
  EXPECT_FALSE(CheckFrameConsistency(scene.frames, short_timestamps, {}, scene.tracks, scene.body,
                                     0.0, kPixelAngleRad, FrameConsistencyOptions(), &report,
                                     &error));
  EXPECT_THAT(error, ::testing::HasSubstr("100 frames, 99 timestamps"));
}

TEST(RemoveFrames, TakesTheFramesObservationsAndPairs) {
  FeatureTracks tracks;
  tracks.observations = {{0, 0}, {1, 0}, {2, 0}, {1, 1}, {2, 1}};
  for (const auto& [a, b] : {std::pair{0, 1}, std::pair{1, 2}, std::pair{0, 2}}) {
    VerifiedPair pair;
    pair.frame_a = a;
    pair.frame_b = b;
    pair.loop = a == 0 && b == 2;
    tracks.pairs.push_back(pair);
  }
  tracks.frame_pairs = 3;
  tracks.loop_pairs = 1;
  RemoveFrames({{1, "inconsistent with the gyro", -1}}, &tracks);
  ASSERT_EQ(tracks.observations.size(), 3u);
  for (const BearingObservation& o : tracks.observations) EXPECT_NE(o.frame, 1);
  ASSERT_EQ(tracks.pairs.size(), 1u);
  EXPECT_EQ(tracks.pairs[0].frame_a, 0);
  EXPECT_EQ(tracks.pairs[0].frame_b, 2);
  EXPECT_EQ(tracks.frame_pairs, 1);
  EXPECT_EQ(tracks.loop_pairs, 1);
}

}  // namespace
}  // namespace orientrack::vision
