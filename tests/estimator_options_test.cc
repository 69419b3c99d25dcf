// EstimatorOptions by field name (MakeEstimatorOptions, EstimatorOptionValues): the rule
// solve_trajectory's flags and the Python package's keywords share.
#include "estimator/estimator_options.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>
#include <string>

namespace orientrack {
namespace {

using ::testing::HasSubstr;

TEST(MakeEstimatorOptions, NoValuesGiveTheSensorsDefaults) {
  for (const char* sensor : {"", "si", "ece276a", "broad"}) {
    for (const bool rest_found : {true, false}) {
      EstimatorOptions options;
      std::string error;
      ASSERT_TRUE(MakeEstimatorOptions(sensor, rest_found, {}, &options, &error)) << error;
      EXPECT_EQ(EstimatorOptionValues(options),
                EstimatorOptionValues(EstimatorOptions::ForSensor(sensor, rest_found)))
          << sensor << " " << rest_found;
    }
  }
}

TEST(MakeEstimatorOptions, ValuesOverrideTheDefaultsByName) {
  EstimatorOptions options;
  std::string error;
  ASSERT_TRUE(MakeEstimatorOptions("ece276a", true,
                                   {{"node_spacing_s", 0.5},
                                    {"max_num_iterations", int64_t{7}},
                                    {"estimate_gyro_bias", false},
                                    {"bias_knot_spacing_s", int64_t{3}},  // an integer for a double
                                    {"accel_model", std::string("direction")},
                                    {"node_spacing_s", 0.25}},  // the last one wins
                                   &options, &error))
      << error;
  EXPECT_EQ(options.model.node_spacing_s, 0.25);
  EXPECT_EQ(options.solver.max_num_iterations, 7);
  EXPECT_FALSE(options.model.estimate_gyro_bias);
  EXPECT_EQ(options.model.bias_knot_spacing_s, 3.0);
  EXPECT_EQ(options.model.accel_model, AccelModel::kDirection);
  EXPECT_EQ(options.model.gyro_scale_prior_sigma, 0.05);  // the ece276a default, not given
}

TEST(MakeEstimatorOptions, WithoutARestTheBiasPriorIsTheNoRestOneUnlessGiven) {
  EstimatorOptions options;
  std::string error;
  ASSERT_TRUE(MakeEstimatorOptions("si", false, {{"no_rest_bias_prior_sigma_rad_s", 0.07}},
                                   &options, &error));
  EXPECT_EQ(options.model.bias_prior_sigma_rad_s, 0.07);
  // Given itself, it wins, in whichever order the values come.
  ASSERT_TRUE(MakeEstimatorOptions(
      "si", false, {{"bias_prior_sigma_rad_s", 0.003}, {"no_rest_bias_prior_sigma_rad_s", 0.07}},
      &options, &error));
  EXPECT_EQ(options.model.bias_prior_sigma_rad_s, 0.003);
  ASSERT_TRUE(MakeEstimatorOptions("si", true, {{"no_rest_bias_prior_sigma_rad_s", 0.07}}, &options,
                                   &error));
  EXPECT_EQ(options.model.bias_prior_sigma_rad_s, EstimatorOptions().model.bias_prior_sigma_rad_s);
}

TEST(MakeEstimatorOptions, CostModelFollowsTheBackendUnlessGiven) {
  EstimatorOptions options;
  std::string error;
  ASSERT_TRUE(MakeEstimatorOptions("", true, {{"backend", std::string("pgd")}}, &options, &error));
  EXPECT_EQ(options.model.cost_model, CostModel::kReport);
  ASSERT_TRUE(MakeEstimatorOptions(
      "", true, {{"backend", std::string("pgd")}, {"cost_model", std::string("weighted")}},
      &options, &error));
  EXPECT_EQ(options.model.cost_model, CostModel::kWeighted);
  ASSERT_TRUE(
      MakeEstimatorOptions("", true, {{"cost_model", std::string("seed")}}, &options, &error));
  EXPECT_EQ(options.model.cost_model, CostModel::kReport);
  EXPECT_EQ(options.solver.backend, Backend::kCeresLm);
}

TEST(MakeEstimatorOptions, RejectsUnknownNamesWrongTypesAndInvalidValuesNamingThem) {
  const struct {
    NamedOptionValues values;
    const char* message;
  } cases[] = {
      {{{"nodes", 1.0}}, "EstimatorOptions has no field 'nodes'"},
      {{{"cancelled", true}}, "EstimatorOptions has no field 'cancelled'"},
      {{{"node_spacing_s", -1.0}}, "ModelOptions::node_spacing_s = -1: must be >= 0"},
      {{{"node_spacing_s", std::string("a")}},
       "EstimatorOptions::node_spacing_s = 'a': must be a number"},
      {{{"node_spacing_s", true}}, "EstimatorOptions::node_spacing_s = true: must be a number"},
      {{{"max_num_iterations", 2.5}},
       "EstimatorOptions::max_num_iterations = 2.5: must be an integer"},
      {{{"max_num_iterations", int64_t{1} << 40}},
       "max_num_iterations = 1099511627776: is out of range"},
      {{{"max_num_iterations", int64_t{0}}},
       "SolverControls::max_num_iterations = 0: must be in [1, 100000]"},
      {{{"use_rest_periods", int64_t{1}}},
       "EstimatorOptions::use_rest_periods = 1: must be true or false"},
      {{{"backend", std::string("nope")}},
       "EstimatorOptions::backend = nope: must be ceres_lm, ceres_dogleg, pgd or gyro"},
      {{{"backend", 1.0}}, "EstimatorOptions::backend = 1: must be ceres_lm"},
      {{{"cost_model", std::string("x")}},
       "cost_model = x: must be weighted or report (alias seed)"},
      {{{"accel_model", std::string("x")}}, "accel_model = x: must be velocity or direction"},
  };
  for (const auto& test_case : cases) {
    EstimatorOptions options;
    std::string error;
    EXPECT_FALSE(MakeEstimatorOptions("", true, test_case.values, &options, &error));
    EXPECT_THAT(error, HasSubstr(test_case.message));
  }
}

TEST(EstimatorOptionFields, EveryFieldOnceAndEachValueReadsBack) {
  std::set<std::string> names;
  for (const OptionField& field : EstimatorOptionFields()) names.insert(field.name);
  EXPECT_EQ(names.size(), EstimatorOptionFields().size());
  EXPECT_EQ(names.size(), 42u);  // every scalar EstimatorOptions field but the non-flag ones (cancelled, compute_uncertainty, the check and sigma scales)
  // Options far from every default, written out by name and read back: the same options.
  EstimatorOptions changed;
  changed.solver.backend = Backend::kCeresDogleg;
  changed.model.cost_model = CostModel::kReport;
  changed.model.accel_model = AccelModel::kDirection;
  changed.model.node_spacing_s = 0.3;
  changed.model.estimate_gyro_bias = false;
  changed.solver.max_num_iterations = 9;
  changed.solver.pgd_step = 0.002;
  changed.model.gyro_dropout_mismatch_rad = 0.1;
  const NamedOptionValues values = EstimatorOptionValues(changed);
  ASSERT_EQ(values.size(), names.size());
  EstimatorOptions back;
  std::string error;
  ASSERT_TRUE(MakeEstimatorOptions("", true, values, &back, &error)) << error;
  EXPECT_EQ(EstimatorOptionValues(back), values);
}

}  // namespace
}  // namespace orientrack
