#include "core/units.h"
#include "eval/metrics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/quaternion.h"
#include "eval/plots.h"

namespace orientrack {
namespace {

using ::testing::HasSubstr;

constexpr double kToleranceDeg = 1e-9;
constexpr double kDtS = 0.01;

Eigen::Quaterniond RotZ(double angle_deg) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle_deg * kDegToRad, Eigen::Vector3d::UnitZ()));
}
Eigen::Quaterniond RotX(double angle_deg) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle_deg * kDegToRad, Eigen::Vector3d::UnitX()));
}

// A moving body: every axis turns over the trial, so errors are not all about one axis.
Eigen::Quaterniond TrueOrientation(double t_s) {
  const Eigen::Vector3d rotation_vector_rad(0.6 * std::sin(0.7 * t_s), 0.4 * std::cos(1.3 * t_s),
                                            0.9 * t_s);
  return Exp<double>(rotation_vector_rad);
}

GroundTruth MakeTruth(size_t n, double t0_s = 0.0) {
  GroundTruth truth;
  truth.source = "synthetic truth";
  for (size_t k = 0; k < n; ++k) {
    const double t_s = t0_s + kDtS * static_cast<double>(k);
    truth.timestamp_s.push_back(t_s);
    truth.q_world_body.push_back(TrueOrientation(t_s));
    truth.valid.push_back(1);
    truth.scored.push_back(1);
  }
  return truth;
}

// The estimate at the truth's own timestamps: q_est = error(k) * q_gt (world-frame error).
template <typename ErrorFn>
Trajectory MakeEstimate(const GroundTruth& truth, ErrorFn world_error) {
  Trajectory estimate;
  for (size_t k = 0; k < truth.size(); ++k) {
    estimate.timestamp_s.push_back(truth.timestamp_s[k]);
    estimate.q_world_body.push_back(world_error(k) * TrueOrientation(truth.timestamp_s[k]));
  }
  return estimate;
}

ErrorFigures Evaluate(const Trajectory& estimate, const GroundTruth& truth,
                      ErrorSeries* series = nullptr) {
  ErrorFigures figures;
  std::string error;
  EXPECT_TRUE(EvaluateTrajectory(estimate, truth, &figures, &error, series)) << error;
  return figures;
}

TEST(EvaluateTrajectory, IdenticalTrajectoriesGiveZeroErrors) {
  const GroundTruth truth = MakeTruth(500);
  const Trajectory estimate =
      MakeEstimate(truth, [](size_t) { return Eigen::Quaterniond::Identity(); });
  const ErrorFigures figures = Evaluate(estimate, truth);
  EXPECT_NEAR(figures.raw_total_deg, 0.0, 1e-6);
  EXPECT_NEAR(figures.total_deg, 0.0, 1e-6);
  EXPECT_NEAR(figures.inclination_deg, 0.0, 1e-6);
  EXPECT_NEAR(figures.heading_deg, 0.0, 1e-6);
  EXPECT_NEAR(figures.heading_offset_deg, 0.0, 1e-6);
  EXPECT_EQ(figures.samples, 500u);
}

TEST(EvaluateTrajectory, NegatedQuaternionsAreTheSameOrientation) {
  const GroundTruth truth = MakeTruth(200);
  Trajectory estimate = MakeEstimate(truth, [](size_t) { return Eigen::Quaterniond::Identity(); });
  for (auto& q : estimate.q_world_body) q.coeffs() = -q.coeffs();
  const ErrorFigures figures = Evaluate(estimate, truth);
  EXPECT_NEAR(figures.raw_total_deg, 0.0, 1e-6);
  EXPECT_NEAR(figures.total_deg, 0.0, 1e-6);
  EXPECT_NEAR(figures.heading_offset_deg, 0.0, 1e-6);
}

TEST(EvaluateTrajectory, ConstantYawOffsetIsRemovedFromTotalAndHeading) {
  const GroundTruth truth = MakeTruth(500);
  const Trajectory estimate = MakeEstimate(truth, [](size_t) { return RotZ(30.0); });
  const ErrorFigures figures = Evaluate(estimate, truth);
  EXPECT_NEAR(figures.raw_total_deg, 30.0, kToleranceDeg);
  EXPECT_NEAR(figures.total_deg, 0.0, 1e-6);
  EXPECT_NEAR(figures.heading_deg, 0.0, kToleranceDeg);
  EXPECT_NEAR(figures.inclination_deg, 0.0, 1e-6);
  EXPECT_NEAR(figures.heading_offset_deg, 30.0, kToleranceDeg);
}

TEST(EvaluateTrajectory, ConstantTiltIsInclinationAndTotal) {
  const GroundTruth truth = MakeTruth(500);
  const Trajectory estimate = MakeEstimate(truth, [](size_t) { return RotX(5.0); });
  const ErrorFigures figures = Evaluate(estimate, truth);
  EXPECT_NEAR(figures.inclination_deg, 5.0, kToleranceDeg);
  EXPECT_NEAR(figures.raw_total_deg, 5.0, kToleranceDeg);
  EXPECT_NEAR(figures.total_deg, 5.0, kToleranceDeg);
  EXPECT_NEAR(figures.heading_deg, 0.0, kToleranceDeg);
  EXPECT_NEAR(figures.heading_offset_deg, 0.0, kToleranceDeg);
}

TEST(EvaluateTrajectory, OneConstantWorldRotationIsRemovedFromTheAlignedTotal) {
  const GroundTruth truth = MakeTruth(500);
  const Trajectory tilted = MakeEstimate(truth, [](size_t) { return RotX(5.0) * RotZ(20.0); });
  const ErrorFigures constant = Evaluate(tilted, truth);
  EXPECT_NEAR(constant.total_deg, 5.0, kToleranceDeg);
  EXPECT_NEAR(constant.aligned_total_deg, 0.0, 1e-6);
  EXPECT_NEAR(AngleBetween(constant.world_alignment, RotX(5.0) * RotZ(20.0)), 0.0, 1e-9);
  // On top of it, +-1 deg about x that alternates: only that is left.
  const Trajectory wobbling = MakeEstimate(
      truth, [](size_t i) { return RotX(5.0) * RotZ(20.0) * RotX(i % 2 == 0 ? 1.0 : -1.0); });
  EXPECT_NEAR(Evaluate(wobbling, truth).aligned_total_deg, 1.0, kToleranceDeg);
}

TEST(EvaluateTrajectory, TiltAndHeadingTogetherSeparate) {
  // e = Rz(40) * Rx(5): heading 40 (all offset), tilt 5.
  const GroundTruth truth = MakeTruth(300);
  const Trajectory estimate = MakeEstimate(truth, [](size_t) { return RotZ(40.0) * RotX(5.0); });
  const ErrorFigures figures = Evaluate(estimate, truth);
  EXPECT_NEAR(figures.heading_offset_deg, 40.0, kToleranceDeg);
  EXPECT_NEAR(figures.inclination_deg, 5.0, kToleranceDeg);
  EXPECT_NEAR(figures.heading_deg, 0.0, kToleranceDeg);
  EXPECT_NEAR(figures.total_deg, 5.0, kToleranceDeg);
  EXPECT_NEAR(figures.raw_total_deg,
              AngleBetween(Eigen::Quaterniond::Identity(), RotZ(40.0) * RotX(5.0)) / kDegToRad,
              kToleranceDeg);
}

TEST(EvaluateTrajectory, InclinationIsAngleBetweenBodyGravityDirections) {
  // Arbitrary errors (any axis, up to 150 deg): the inclination of each sample must equal the
  // angle between R_est^T z and R_gt^T z, and heading + tilt must recompose the error.
  GroundTruth truth = MakeTruth(400);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<Eigen::Quaterniond, Eigen::aligned_allocator<Eigen::Quaterniond>> errors;
  for (size_t k = 0; k < truth.size(); ++k) {
    Eigen::Vector3d axis(uniform(rng), uniform(rng), uniform(rng));
    axis.normalize();
    const double angle_rad = 150.0 * kDegToRad * std::abs(uniform(rng));
    errors.push_back(Exp<double>(angle_rad * axis));
  }
  const Trajectory estimate = MakeEstimate(truth, [&](size_t k) { return errors[k]; });
  ErrorSeries series;
  const ErrorFigures figures = Evaluate(estimate, truth, &series);
  ASSERT_EQ(series.inclination_error_deg.size(), truth.size());
  const Eigen::Quaterniond offset_removal = RotZ(-figures.heading_offset_deg);
  for (size_t k = 0; k < truth.size(); ++k) {
    const Eigen::Matrix3d R_est = estimate.q_world_body[k].toRotationMatrix();
    const Eigen::Matrix3d R_gt = truth.q_world_body[k].toRotationMatrix();
    const Eigen::Vector3d gravity_est_body = R_est.transpose() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d gravity_gt_body = R_gt.transpose() * Eigen::Vector3d::UnitZ();
    const double angle_deg = std::atan2(gravity_est_body.cross(gravity_gt_body).norm(),
                                        gravity_est_body.dot(gravity_gt_body)) /
                             kDegToRad;
    EXPECT_NEAR(series.inclination_error_deg[k], angle_deg, 1e-7) << "sample " << k;
    // Rz(offset + heading) * tilt(axis horizontal, angle inclination) must be the error itself.
    const double heading_deg = series.heading_error_deg[k] + figures.heading_offset_deg;
    const Eigen::Quaterniond e_tilt = RotZ(-heading_deg) * errors[k];
    EXPECT_NEAR(e_tilt.z(), 0.0, 1e-9) << "tilt part has a vertical component, sample " << k;
    EXPECT_NEAR(AngleBetween(Eigen::Quaterniond::Identity(), e_tilt) / kDegToRad,
                series.inclination_error_deg[k], 1e-7);
    EXPECT_NEAR(
        series.total_error_deg[k],
        AngleBetween(Eigen::Quaterniond::Identity(), offset_removal * errors[k]) / kDegToRad, 1e-7);
  }
}

TEST(EvaluateTrajectory, TimeVaryingHeadingErrorHasItsMeanRemoved) {
  // Heading error 30 deg for the first half, 10 deg for the second: offset 20, residual +-10.
  const GroundTruth truth = MakeTruth(400);
  const Trajectory estimate =
      MakeEstimate(truth, [](size_t k) { return RotZ(k < 200 ? 30.0 : 10.0); });
  const ErrorFigures figures = Evaluate(estimate, truth);
  EXPECT_NEAR(figures.heading_offset_deg, 20.0, kToleranceDeg);
  EXPECT_NEAR(figures.heading_deg, 10.0, kToleranceDeg);
  EXPECT_NEAR(figures.total_deg, 10.0, kToleranceDeg);
  EXPECT_NEAR(figures.inclination_deg, 0.0, 1e-6);
  EXPECT_NEAR(figures.raw_total_deg, std::sqrt((30.0 * 30.0 + 10.0 * 10.0) / 2.0), kToleranceDeg);
}

TEST(EvaluateTrajectory, HeadingOffsetIsACircularMeanAcrossPlusMinus180) {
  // Errors of 177 and -179 (= 181) deg: the circular mean is 179; an arithmetic mean would be -1.
  const GroundTruth truth = MakeTruth(400);
  const Trajectory estimate =
      MakeEstimate(truth, [](size_t k) { return RotZ(k % 2 == 0 ? 177.0 : -179.0); });
  const ErrorFigures figures = Evaluate(estimate, truth);
  EXPECT_NEAR(figures.heading_offset_deg, 179.0, kToleranceDeg);
  EXPECT_NEAR(figures.heading_deg, 2.0, kToleranceDeg);
  EXPECT_NEAR(figures.total_deg, 2.0, kToleranceDeg);
}

TEST(EvaluateTrajectory, InvalidTruthSamplesAreSkipped) {
  GroundTruth truth = MakeTruth(300);
  const Trajectory estimate =
      MakeEstimate(truth, [](size_t) { return Eigen::Quaterniond::Identity(); });
  size_t invalid = 0;
  for (size_t k = 40; k < 300; k += 7) {
    truth.valid[k] = 0;
    truth.scored[k] = 0;
    truth.q_world_body[k].coeffs().setConstant(std::nan(""));  // as a NaN VICON matrix gives
    ++invalid;
  }
  truth.valid[3] = 0;  // zero matrix
  truth.scored[3] = 0;
  truth.q_world_body[3].coeffs().setZero();
  ++invalid;
  ErrorSeries series;
  const ErrorFigures figures = Evaluate(estimate, truth, &series);
  EXPECT_EQ(figures.samples, 300u - invalid);
  EXPECT_EQ(series.timestamp_s.size(), 300u - invalid);
  EXPECT_NEAR(figures.raw_total_deg, 0.0, 1e-6);
  EXPECT_NEAR(figures.total_deg, 0.0, 1e-6);
  for (double t_s : series.timestamp_s) EXPECT_TRUE(std::isfinite(t_s));
}

TEST(EvaluateTrajectory, OnlyScoredSamplesCount) {
  // BROAD-style mask: the estimate is 90 deg off wherever the mask is 0.
  GroundTruth truth = MakeTruth(300);
  for (size_t k = 100; k < 200; ++k) truth.scored[k] = 0;
  const Trajectory estimate = MakeEstimate(truth, [](size_t k) {
    return k >= 100 && k < 200 ? RotX(90.0) : Eigen::Quaterniond::Identity();
  });
  const ErrorFigures figures = Evaluate(estimate, truth);
  EXPECT_EQ(figures.samples, 200u);
  EXPECT_NEAR(figures.raw_total_deg, 0.0, 1e-6);
  EXPECT_NEAR(figures.inclination_deg, 0.0, 1e-6);
}

TEST(EvaluateTrajectory, TruthOutsideTheEstimateSpanIsSkipped) {
  const GroundTruth truth = MakeTruth(300);  // t in [0, 2.99] s
  Trajectory estimate;
  for (size_t k = 100; k <= 200; ++k) {  // t in [1, 2] s
    estimate.timestamp_s.push_back(truth.timestamp_s[k]);
    estimate.q_world_body.push_back(TrueOrientation(truth.timestamp_s[k]));
  }
  ErrorSeries series;
  const ErrorFigures figures = Evaluate(estimate, truth, &series);
  EXPECT_EQ(figures.samples, 101u);
  ASSERT_FALSE(series.timestamp_s.empty());
  EXPECT_DOUBLE_EQ(series.timestamp_s.front(), truth.timestamp_s[100]);
  EXPECT_DOUBLE_EQ(series.timestamp_s.back(), truth.timestamp_s[200]);
  EXPECT_NEAR(figures.raw_total_deg, 0.0, 1e-6);
}

TEST(EvaluateTrajectory, EstimateIsSlerpedAtTruthTimestamps) {
  // Constant-rate rotation: slerp between estimate samples is exact, so an estimate at 10 Hz
  // scored at truth times in between has zero error. Nearest-sample matching would not.
  const Eigen::Quaterniond q0 = RotX(20.0);
  const double rate_deg_s = 90.0;
  const auto orientation = [&](double t_s) { return RotZ(rate_deg_s * t_s) * q0; };
  Trajectory estimate;
  for (int k = 0; k <= 30; ++k) {
    estimate.timestamp_s.push_back(0.1 * k);
    estimate.q_world_body.push_back(orientation(0.1 * k));
  }
  GroundTruth truth;
  truth.source = "offset truth";
  for (int k = 0; k < 300; ++k) {
    const double t_s = 0.013 + 0.01 * k;
    truth.timestamp_s.push_back(t_s);
    truth.q_world_body.push_back(orientation(t_s));
    truth.valid.push_back(1);
    truth.scored.push_back(1);
  }
  ErrorSeries series;
  const ErrorFigures figures = Evaluate(estimate, truth, &series);
  EXPECT_EQ(figures.samples, 299u);  // the last one (3.003 s) is after the estimate ends
  EXPECT_NEAR(figures.raw_total_deg, 0.0, 1e-6);
  EXPECT_NEAR(figures.total_deg, 0.0, 1e-6);
  ASSERT_EQ(series.timestamp_s.size(), 299u);
  EXPECT_DOUBLE_EQ(series.timestamp_s[5], truth.timestamp_s[5]);
  // Yaw of both follows the rotation: 90 deg/s * t (ZYX of Rz(yaw) * Rx(20)).
  EXPECT_NEAR(series.truth_rpy_deg[5].z(), rate_deg_s * truth.timestamp_s[5], 1e-9);
  EXPECT_NEAR(series.estimate_rpy_deg[5].z(), rate_deg_s * truth.timestamp_s[5], 1e-6);
  EXPECT_NEAR(series.estimate_rpy_deg[5].x(), 20.0, 1e-6);
}

TEST(EvaluateTrajectory, NoOverlapIsAnErrorNamingTheSpans) {
  const GroundTruth truth = MakeTruth(100, /*t0_s=*/50.0);
  Trajectory estimate;
  estimate.timestamp_s = {0.0, 1.0};
  estimate.q_world_body = {Eigen::Quaterniond::Identity(), Eigen::Quaterniond::Identity()};
  ErrorFigures figures;
  std::string error;
  EXPECT_FALSE(EvaluateTrajectory(estimate, truth, &figures, &error));
  EXPECT_THAT(error, HasSubstr("synthetic truth"));
  EXPECT_THAT(error, HasSubstr("[0, 1] s"));
  EXPECT_THAT(error, HasSubstr("[50, 50.99] s"));
}

TEST(EvaluateTrajectory, InconsistentInputsAreErrorsNotCrashes) {
  GroundTruth truth = MakeTruth(10);
  Trajectory estimate = MakeEstimate(truth, [](size_t) { return Eigen::Quaterniond::Identity(); });
  ErrorFigures figures;
  std::string error;

  Trajectory empty;
  EXPECT_FALSE(EvaluateTrajectory(empty, truth, &figures, &error));
  EXPECT_THAT(error, HasSubstr("no samples"));

  Trajectory short_q = estimate;
  short_q.q_world_body.pop_back();
  EXPECT_FALSE(EvaluateTrajectory(short_q, truth, &figures, &error));
  EXPECT_THAT(error, HasSubstr("orientations"));

  Trajectory nan_q = estimate;
  nan_q.q_world_body[4].coeffs().setConstant(std::nan(""));
  EXPECT_FALSE(EvaluateTrajectory(nan_q, truth, &figures, &error));
  EXPECT_THAT(error, HasSubstr("sample 4"));

  GroundTruth short_valid = truth;
  short_valid.valid.pop_back();
  EXPECT_FALSE(EvaluateTrajectory(estimate, short_valid, &figures, &error));
  EXPECT_THAT(error, HasSubstr("valid flags"));

  GroundTruth none_valid = truth;
  std::fill(none_valid.valid.begin(), none_valid.valid.end(), 0);
  EXPECT_FALSE(EvaluateTrajectory(estimate, none_valid, &figures, &error));
  EXPECT_THAT(error, HasSubstr("0 valid"));
}

// ---- Plots (need the gnuplot program) ----

class PlotsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!GnuplotAvailable()) GTEST_SKIP() << "gnuplot not installed";
    folder_ = std::filesystem::path(::testing::TempDir()) /
              ("orientrack_plots_test_" + std::to_string(getpid()));
    std::filesystem::create_directories(folder_);
  }
  void TearDown() override {
    std::error_code ignored;
    if (!folder_.empty()) std::filesystem::remove_all(folder_, ignored);
  }
  static bool IsPng(const std::filesystem::path& path) {
    std::ifstream stream(path, std::ios::binary);
    char magic[8] = {};
    stream.read(magic, sizeof(magic));
    return stream.gcount() == 8 && std::string(magic, 8) == std::string("\x89PNG\r\n\x1a\n", 8);
  }
  std::filesystem::path folder_;
};

TEST_F(PlotsTest, WritesRollPitchYawErrorAndCostPngs) {
  const GroundTruth truth = MakeTruth(600, /*t0_s=*/1.3e9);
  const Trajectory estimate = MakeEstimate(truth, [](size_t k) { return RotZ(0.02 * k); });
  ErrorSeries series;
  const ErrorFigures figures = Evaluate(estimate, truth, &series);
  ASSERT_GT(figures.samples, 0u);
  PlotOptions options;
  options.title = "it's a \"test\" with_underscores ^ {braces} @";
  std::string error;

  RollPitchYawSeries est{"estimate", series.timestamp_s, series.estimate_rpy_deg};
  RollPitchYawSeries gt{"truth's", series.timestamp_s, series.truth_rpy_deg};
  const auto rpy = folder_ / "rpy.png";
  ASSERT_TRUE(PlotRollPitchYaw({est, gt}, options, rpy.string(), &error)) << error;
  EXPECT_TRUE(IsPng(rpy));

  const auto error_png = folder_ / "error.png";
  ASSERT_TRUE(PlotErrorOverTime(series.timestamp_s, series.total_error_deg,
                                series.inclination_error_deg, series.heading_error_deg, options,
                                error_png.string(), &error))
      << error;
  EXPECT_TRUE(IsPng(error_png));

  const auto cost = folder_ / "cost.png";
  ASSERT_TRUE(
      PlotCostPerIteration({{"ceres", {1e4, 1e2, 3.0, 0.5, 0.49}}, {"gauss-newton", {1e4, 10.0}}},
                           options, cost.string(), &error))
      << error;
  EXPECT_TRUE(IsPng(cost));
  // Nothing but the three pictures is left in the output folder.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(folder_),
                          std::filesystem::directory_iterator()),
            3);
}

TEST_F(PlotsTest, MissingGnuplotIsAnErrorAndWritesNothing) {
  PlotOptions options;
  options.gnuplot_binary = "/nonexistent/gnuplot";
  std::string error;
  const auto cost = folder_ / "cost.png";
  EXPECT_FALSE(PlotCostPerIteration({{"ceres", {3.0, 2.0}}}, options, cost.string(), &error));
  EXPECT_THAT(error, HasSubstr("/nonexistent/gnuplot"));
  EXPECT_FALSE(std::filesystem::exists(cost));
}

TEST_F(PlotsTest, EmptyOrMismatchedSeriesAreErrors) {
  PlotOptions options;
  std::string error;
  const auto png = folder_ / "x.png";
  EXPECT_FALSE(PlotRollPitchYaw({}, options, png.string(), &error));
  EXPECT_THAT(error, HasSubstr("empty"));
  EXPECT_FALSE(
      PlotErrorOverTime({0.0, 1.0}, {1.0}, {1.0, 2.0}, {1.0, 2.0}, options, png.string(), &error));
  EXPECT_THAT(error, HasSubstr("2 timestamps"));
  EXPECT_FALSE(PlotCostPerIteration({{"nan", {std::nan("")}}}, options, png.string(), &error));
  EXPECT_THAT(error, HasSubstr("no finite cost"));
  options.width_px = 10;
  EXPECT_FALSE(PlotCostPerIteration({{"a", {1.0}}}, options, png.string(), &error));
  EXPECT_THAT(error, HasSubstr("width"));
  EXPECT_FALSE(std::filesystem::exists(png));
}

}  // namespace
}  // namespace orientrack
