#include "estimator/estimator_options.h"

#include <cmath>

#include "core/option_error.h"

namespace orientrack {
namespace {

struct BackendName {
  Backend backend;
  const char* name;
};
constexpr BackendName kBackendNames[] = {{Backend::kCeresLm, "ceres_lm"},
                                         {Backend::kCeresDogleg, "ceres_dogleg"},
                                         {Backend::kPgd, "pgd"},
                                         {Backend::kGyro, "gyro"}};

bool Fails(const char* field, double value, const char* rule, std::string* error) {
  return FailOption("EstimatorOptions", field, value, rule, error);
}

}  // namespace

const char* BackendName(Backend backend) {
  for (const auto& entry : kBackendNames) {
    if (entry.backend == backend) return entry.name;
  }
  return "unknown";
}

bool ParseBackend(const std::string& name, Backend* backend) {
  for (const auto& entry : kBackendNames) {
    if (name == entry.name) {
      *backend = entry.backend;
      return true;
    }
  }
  return false;
}

const char* AccelModelName(AccelModel model) {
  return model == AccelModel::kDirection ? "direction" : "velocity";
}

bool ParseAccelModel(const std::string& name, AccelModel* model) {
  if (name == "velocity") {
    *model = AccelModel::kVelocity;
  } else if (name == "direction") {
    *model = AccelModel::kDirection;
  } else {
    return false;
  }
  return true;
}

const char* CostModelName(CostModel model) {
  return model == CostModel::kReport ? "report" : "weighted";
}

bool ParseCostModel(const std::string& name, CostModel* model) {
  if (name == "weighted") {
    *model = CostModel::kWeighted;
  } else if (name == "report" || name == "seed") {  // "seed": the name before
    *model = CostModel::kReport;
  } else {
    return false;
  }
  return true;
}

EstimatorOptions EstimatorOptions::ForSensor(const std::string& sensor_name, bool rest_found) {
  EstimatorOptions options;
  if (sensor_name == "ece276a") {
    options.gyro_scale_prior_sigma = 0.05;
    options.gyro_misalignment_prior_sigma_rad = 0.05;
  }
  if (!rest_found) options.bias_prior_sigma_rad_s = options.no_rest_bias_prior_sigma_rad_s;
  return options;
}

bool EstimatorOptions::IsValid(std::string* error) const {
  const struct {
    const char* field;
    double value;
    bool positive;  // > 0, else >= 0
  } checks[] = {
      {"node_spacing_s", node_spacing_s, false},
      {"gyro_noise_rad_s_sqrt_hz", gyro_noise_rad_s_sqrt_hz, true},
      {"accel_noise_rad_sqrt_s", accel_noise_rad_sqrt_s, true},
      {"accel_magnitude_tolerance_g", accel_magnitude_tolerance_g, true},
      {"accel_noise_m_s2_sqrt_hz", accel_noise_m_s2_sqrt_hz, true},
      {"velocity_sigma_m_s", velocity_sigma_m_s, true},
      {"velocity_correlation_s", velocity_correlation_s, true},
      {"rest_velocity_sigma_m_s", rest_velocity_sigma_m_s, true},
      {"bias_knot_spacing_s", bias_knot_spacing_s, false},
      {"bias_prior_sigma_rad_s", bias_prior_sigma_rad_s, true},
      {"no_rest_bias_prior_sigma_rad_s", no_rest_bias_prior_sigma_rad_s, true},
      {"gyro_scale_prior_sigma", gyro_scale_prior_sigma, false},
      {"gyro_misalignment_prior_sigma_rad", gyro_misalignment_prior_sigma_rad, false},
      {"gyro_rotation_prior_sigma_rad", gyro_rotation_prior_sigma_rad, false},
      {"accel_bias_prior_sigma_g", accel_bias_prior_sigma_g, false},
      {"accel_scale_prior_sigma", accel_scale_prior_sigma, false},
      {"bias_random_walk_rad_s_sqrt_s", bias_random_walk_rad_s_sqrt_s, true},
      {"rest_min_duration_s", rest_min_duration_s, true},
      {"rest_max_gyro_rad_s", rest_max_gyro_rad_s, true},
      {"rest_max_accel_g", rest_max_accel_g, true},
      {"rest_bias_sigma_rad_s", rest_bias_sigma_rad_s, true},
      {"max_gap_s", max_gap_s, true},
      {"gyro_dropout_min_s", gyro_dropout_min_s, true},
      {"gyro_dropout_tolerance_rad_s", gyro_dropout_tolerance_rad_s, false},
      {"gyro_dropout_min_rate_rad_s", gyro_dropout_min_rate_rad_s, false},
      {"gyro_dropout_accel_g", gyro_dropout_accel_g, false},
      {"gyro_dropout_mismatch_rad", gyro_dropout_mismatch_rad, true},
      {"gap_rate_sigma_rad_s", gap_rate_sigma_rad_s, true},
      {"function_tolerance", function_tolerance, true},
      {"orientation_tolerance_rad", orientation_tolerance_rad, false},
      {"initial_trust_region_radius", initial_trust_region_radius, true},
      {"pgd_step", pgd_step, true},
  };
  for (const auto& check : checks) {
    if (!std::isfinite(check.value))
      return Fails(check.field, check.value, "must be finite", error);
    if (check.positive && !(check.value > 0)) {
      return Fails(check.field, check.value, "must be > 0", error);
    }
    if (!check.positive && !(check.value >= 0)) {
      return Fails(check.field, check.value, "must be >= 0", error);
    }
  }
  if (node_spacing_s > 10.0) return Fails("node_spacing_s", node_spacing_s, "must be <= 10", error);
  if (max_num_iterations < 1 || max_num_iterations > 100000) {
    return Fails("max_num_iterations", max_num_iterations, "must be in [1, 100000]", error);
  }
  if (pgd_iterations < 0 || pgd_iterations > 1000000) {
    return Fails("pgd_iterations", pgd_iterations, "must be in [0, 1000000]", error);
  }
  if (num_threads < 1 || num_threads > 256) {
    return Fails("num_threads", num_threads, "must be in [1, 256]", error);
  }
  return true;
}

}  // namespace orientrack
