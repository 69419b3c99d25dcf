#include "estimator/estimator_options.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include "core/option_error.h"

namespace orientrack {
namespace {

struct BackendEntry {
  Backend backend;
  const char* name;
};
constexpr BackendEntry kBackendNames[] = {{Backend::kCeresLm, "ceres_lm"},
                                          {Backend::kCeresDogleg, "ceres_dogleg"},
                                          {Backend::kPgd, "pgd"},
                                          {Backend::kGyro, "gyro"}};

bool FailModel(const char* field, double value, const char* rule, std::string* error) {
  return FailOption("ModelOptions", field, value, rule, error);
}

bool FailSolver(const char* field, double value, const char* rule, std::string* error) {
  return FailOption("SolverControls", field, value, rule, error);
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
    // The priors of a per-log or device fit of the course board's gyro errors.
    options.model.gyro_scale_prior_sigma = 0.05;
    options.model.gyro_misalignment_prior_sigma_rad = 0.05;
    // The board's device calibration, held fixed (no per-log gyro errors): calibrate_imu
    // --imu=imuRaw1.p,...,imuRaw9.p --out (data/ece276a_device_calibration.json; sigmas 0.003
    // 0.004 0.013 0.006 0.005 0.006). By leave-one-recording-out over ECE 1-9
    // (bench/device_calibration_loo: calibrated on the other eight, solved fixed) total /
    // inclination 2.604 / 1.210 deg against 3.704 / 1.302 with the per-log fit (worst imuRaw4
    // 9.11 against 10.30); no recording worse.
    options.model.gyro_error_prior_mean = {0.08142488403142488,   0.04817201124777236,
                                     -0.04587167916603147,  0.013588428980879171,
                                     -0.0029771567407858995, -0.008323426241507033,
                                     0.0,                   0.0,
                                     0.0};
    options.model.gyro_error_prior_sigma.assign(9, 0.0);
    // Uncertainty: by leave-one-recording-out over ECE 1-9 (bench/uncertainty_bench
    // --datasets=ece) 94.5 % / 94.0 % of the tilt / heading errors within 2 sigma, worst
    // recording imuRaw8 (heading 66.8 %).
    // The calibration's sqrt(standard error^2 + spread^2) per entry, for the uncertainty.
    options.model.gyro_error_held_sigma = {0.00285526, 0.00363527, 0.0125691, 0.00629684, 0.005067,
                                     0.00556798, 0.0,        0.0,       0.0};
    options.model.tilt_sigma_scale = 0.982;
    options.model.heading_sigma_scale = 0.269;
  }
  if (sensor_name == "broad") {
    // The log's own gyro error fit (the group priors above), checked against the BROAD IMU's
    // device calibration (calibrate_imu over the 17 shared trials:
    // data/broad_device_calibration.json):
    // a fit more than chi2 4 from it is rejected, theta held at the device's and the samples
    // given that solve's heading on the fit's tilt. By leave-one-recording-out over the 17 trials
    // (bench/gyro_model_loo; threshold among 2,4,8,16,32,never) total / inclination
    // 0.966 / 0.257 deg (in-sample 0.906 / 0.257) against
    // 1.147 / 0.257 for the unchecked fit (trial 15: 5.17 -> 1.07) and 1.354 / 0.263 for the
    // device calibration held fixed (the attached-magnet trials 33, 35: 4.74, 6.12).
    options.model.gyro_error_check_mean = {-0.0010861657798951318,
                                     -0.0008625509820366586,
                                     -0.0012053037955415292,
                                     0.00013572044158338507,
                                     0.0010016178031348178,
                                     -0.002057363363272807,
                                     0.0,
                                     0.0,
                                     0.0};
    options.model.gyro_error_check_chi2 = 4.0;
    // Uncertainty: by leave-one-recording-out over the 17 trials (bench/uncertainty_bench
    // --datasets=broad) 94.8 % / 93.7 % of the tilt / heading errors within 2 sigma, worst trial
    // 12 (heading 59.3 %).
    // The device calibration's sqrt(standard error^2 + spread^2) per entry: the uncertainty of
    // theta when the check holds it at the device's.
    options.model.gyro_error_held_sigma = {0.000882191, 0.00128792, 0.00103422, 0.00043952, 0.00116167,
                                     0.00111609,  0.0,        0.0,        0.0};
    options.model.tilt_sigma_scale = 0.292;
    options.model.heading_sigma_scale = 0.274;
  }
  if (!rest_found) options.model.bias_prior_sigma_rad_s = options.model.no_rest_bias_prior_sigma_rad_s;
  return options;
}

bool ModelOptions::IsValid(std::string* error) const {
  if (!CheckRanges(
          "ModelOptions",
          {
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
              {"gyro_error_check_chi2", gyro_error_check_chi2, false},
              {"tilt_sigma_scale", tilt_sigma_scale, true},
              {"heading_sigma_scale", heading_sigma_scale, true},
          },
          error)) {
    return false;
  }
  if (node_spacing_s > 10.0)
    return FailModel("node_spacing_s", node_spacing_s, "must be <= 10", error);
  // A knot per tenth of a second at most: a bias follows the temperature, over minutes.
  if (bias_knot_spacing_s > 0.0 && bias_knot_spacing_s < 0.1) {
    return FailModel("bias_knot_spacing_s", bias_knot_spacing_s, "must be 0 (constant) or >= 0.1",
                     error);
  }
  // The per-entry sensor error priors: empty or the block's size, finite, sigmas >= 0.
  const struct {
    const char* field;
    const std::vector<double>* values;
    size_t size;
    bool is_sigma;
  } vectors[] = {
      {"gyro_error_prior_mean", &gyro_error_prior_mean, 9, false},
      {"gyro_error_prior_sigma", &gyro_error_prior_sigma, 9, true},
      {"accel_error_prior_mean", &accel_error_prior_mean, 6, false},
      {"accel_error_prior_sigma", &accel_error_prior_sigma, 6, true},
      {"gyro_error_check_mean", &gyro_error_check_mean, 9, false},
      {"gyro_error_held_sigma", &gyro_error_held_sigma, 9, true},
  };
  for (const auto& vector : vectors) {
    const std::vector<double>& values = *vector.values;
    if (!values.empty() && values.size() != vector.size) {
      return FailModel(vector.field, static_cast<double>(values.size()),
                   ("entries: must be empty or " + std::to_string(vector.size)).c_str(), error);
    }
    for (size_t k = 0; k < values.size(); ++k) {
      const std::string field = std::string(vector.field) + "[" + std::to_string(k) + "]";
      if (!std::isfinite(values[k])) return FailModel(field.c_str(), values[k], "must be finite", error);
      if (vector.is_sigma && !(values[k] >= 0)) {
        return FailModel(field.c_str(), values[k], "must be >= 0", error);
      }
    }
  }
  return true;
}

bool SolverControls::IsValid(std::string* error) const {
  if (!CheckRanges("SolverControls",
                   {{"initial_trust_region_radius", initial_trust_region_radius, true},
                    {"orientation_tolerance_rad", orientation_tolerance_rad, false},
                    {"function_tolerance", function_tolerance, true},
                    {"pgd_step", pgd_step, true}},
                   error)) {
    return false;
  }
  if (max_num_iterations < 1 || max_num_iterations > 100000) {
    return FailSolver("max_num_iterations", max_num_iterations, "must be in [1, 100000]", error);
  }
  if (pgd_iterations < 0 || pgd_iterations > 1000000) {
    return FailSolver("pgd_iterations", pgd_iterations, "must be in [0, 1000000]", error);
  }
  if (num_threads < 1 || num_threads > 256) {
    return FailSolver("num_threads", num_threads, "must be in [1, 256]", error);
  }
  return true;
}

bool EstimatorOptions::IsValid(std::string* error) const {
  return model.IsValid(error) && solver.IsValid(error);
}

namespace {

// One settable field: its name and type, and where it lives (exactly one member pointer is set,
// none for the kString fields, which are enums).
// A field of the model or of the solver controls: which part, and the member in it.
struct FieldEntry {
  const char* name;
  OptionType type;
  double ModelOptions::*model_double = nullptr;
  int SolverControls::*solver_int = nullptr;
  double SolverControls::*solver_double = nullptr;
  bool ModelOptions::*model_bool = nullptr;
  bool SolverControls::*solver_bool = nullptr;

  // The field in *options (null for the kString fields, which are enums).
  double* DoubleIn(EstimatorOptions* options) const {
    return model_double != nullptr ? &(options->model.*model_double)
                                   : &(options->solver.*solver_double);
  }
  int* IntIn(EstimatorOptions* options) const { return &(options->solver.*solver_int); }
  bool* BoolIn(EstimatorOptions* options) const {
    return model_bool != nullptr ? &(options->model.*model_bool) : &(options->solver.*solver_bool);
  }
};

constexpr FieldEntry Double(const char* name, double ModelOptions::*member) {
  return {name, OptionType::kDouble, member};
}
constexpr FieldEntry Double(const char* name, double SolverControls::*member) {
  return {name, OptionType::kDouble, nullptr, nullptr, member};
}
constexpr FieldEntry Int(const char* name, int SolverControls::*member) {
  return {name, OptionType::kInt, nullptr, member};
}
constexpr FieldEntry Bool(const char* name, bool ModelOptions::*member) {
  return {name, OptionType::kBool, nullptr, nullptr, nullptr, member};
}
constexpr FieldEntry Bool(const char* name, bool SolverControls::*member) {
  return {name, OptionType::kBool, nullptr, nullptr, nullptr, nullptr, member};
}
constexpr FieldEntry String(const char* name) { return {name, OptionType::kString}; }

// backend, then the model's fields and the solver controls', each in declaration order.
const FieldEntry kFields[] = {
    String("backend"),
    String("cost_model"),
    Double("node_spacing_s", &ModelOptions::node_spacing_s),
    Double("gyro_noise_rad_s_sqrt_hz", &ModelOptions::gyro_noise_rad_s_sqrt_hz),
    Double("accel_noise_rad_sqrt_s", &ModelOptions::accel_noise_rad_sqrt_s),
    String("accel_model"),
    Double("accel_noise_m_s2_sqrt_hz", &ModelOptions::accel_noise_m_s2_sqrt_hz),
    Double("velocity_sigma_m_s", &ModelOptions::velocity_sigma_m_s),
    Double("velocity_correlation_s", &ModelOptions::velocity_correlation_s),
    Double("rest_velocity_sigma_m_s", &ModelOptions::rest_velocity_sigma_m_s),
    Double("accel_magnitude_tolerance_g", &ModelOptions::accel_magnitude_tolerance_g),
    Bool("estimate_gyro_bias", &ModelOptions::estimate_gyro_bias),
    Double("bias_knot_spacing_s", &ModelOptions::bias_knot_spacing_s),
    Double("bias_prior_sigma_rad_s", &ModelOptions::bias_prior_sigma_rad_s),
    Double("no_rest_bias_prior_sigma_rad_s", &ModelOptions::no_rest_bias_prior_sigma_rad_s),
    Double("bias_random_walk_rad_s_sqrt_s", &ModelOptions::bias_random_walk_rad_s_sqrt_s),
    Double("gyro_scale_prior_sigma", &ModelOptions::gyro_scale_prior_sigma),
    Double("gyro_misalignment_prior_sigma_rad",
           &ModelOptions::gyro_misalignment_prior_sigma_rad),
    Double("gyro_rotation_prior_sigma_rad", &ModelOptions::gyro_rotation_prior_sigma_rad),
    Double("accel_bias_prior_sigma_g", &ModelOptions::accel_bias_prior_sigma_g),
    Double("accel_scale_prior_sigma", &ModelOptions::accel_scale_prior_sigma),
    Bool("use_rest_periods", &ModelOptions::use_rest_periods),
    Double("rest_min_duration_s", &ModelOptions::rest_min_duration_s),
    Double("rest_max_gyro_rad_s", &ModelOptions::rest_max_gyro_rad_s),
    Double("rest_max_accel_g", &ModelOptions::rest_max_accel_g),
    Double("rest_bias_sigma_rad_s", &ModelOptions::rest_bias_sigma_rad_s),
    Bool("detect_gyro_dropouts", &ModelOptions::detect_gyro_dropouts),
    Double("gyro_dropout_min_s", &ModelOptions::gyro_dropout_min_s),
    Double("gyro_dropout_tolerance_rad_s", &ModelOptions::gyro_dropout_tolerance_rad_s),
    Double("gyro_dropout_min_rate_rad_s", &ModelOptions::gyro_dropout_min_rate_rad_s),
    Double("gyro_dropout_accel_g", &ModelOptions::gyro_dropout_accel_g),
    Double("gyro_dropout_mismatch_rad", &ModelOptions::gyro_dropout_mismatch_rad),
    Double("max_gap_s", &ModelOptions::max_gap_s),
    Double("gap_rate_sigma_rad_s", &ModelOptions::gap_rate_sigma_rad_s),
    Bool("analytic_jacobians", &SolverControls::analytic_jacobians),
    Int("max_num_iterations", &SolverControls::max_num_iterations),
    Double("initial_trust_region_radius", &SolverControls::initial_trust_region_radius),
    Double("orientation_tolerance_rad", &SolverControls::orientation_tolerance_rad),
    Double("function_tolerance", &SolverControls::function_tolerance),
    Int("num_threads", &SolverControls::num_threads),
    Int("pgd_iterations", &SolverControls::pgd_iterations),
    Double("pgd_step", &SolverControls::pgd_step),
};

const FieldEntry* FindField(const std::string& name) {
  for (const FieldEntry& field : kFields) {
    if (name == field.name) return &field;
  }
  return nullptr;
}

// The value as the message shows it: numbers as %g, strings as given for a string field and
// quoted for any other.
std::string ValueText(const OptionValue& value, bool quote_strings) {
  if (const bool* b = std::get_if<bool>(&value)) return *b ? "true" : "false";
  if (const int64_t* i = std::get_if<int64_t>(&value)) return std::to_string(*i);
  if (const double* d = std::get_if<double>(&value)) {
    char number[32];
    std::snprintf(number, sizeof(number), "%g", *d);
    return number;
  }
  const std::string& text = std::get<std::string>(value);
  return quote_strings ? "'" + text + "'" : text;
}

bool FailValue(const FieldEntry& field, const OptionValue& value, const std::string& rule,
               std::string* error) {
  *error = std::string("EstimatorOptions::") + field.name + " = " +
           ValueText(value, field.type != OptionType::kString) + ": " + rule;
  return false;
}

bool SetField(const FieldEntry& field, const OptionValue& value, EstimatorOptions* options,
              std::string* error) {
  const std::string name = field.name;
  switch (field.type) {
    case OptionType::kString: {
      const std::string* text = std::get_if<std::string>(&value);
      if (name == "backend") {
        if (text == nullptr || !ParseBackend(*text, &options->solver.backend)) {
          return FailValue(field, value, "must be ceres_lm, ceres_dogleg, pgd or gyro", error);
        }
      } else if (name == "cost_model") {
        if (text == nullptr || !ParseCostModel(*text, &options->model.cost_model)) {
          return FailValue(field, value, "must be weighted or report (alias seed)", error);
        }
      } else if (text == nullptr || !ParseAccelModel(*text, &options->model.accel_model)) {
        return FailValue(field, value, "must be velocity or direction", error);
      }
      return true;
    }
    case OptionType::kBool: {
      const bool* b = std::get_if<bool>(&value);
      if (b == nullptr) return FailValue(field, value, "must be true or false", error);
      *field.BoolIn(options) = *b;
      return true;
    }
    case OptionType::kInt: {
      const int64_t* i = std::get_if<int64_t>(&value);
      if (i == nullptr) return FailValue(field, value, "must be an integer", error);
      if (*i < std::numeric_limits<int>::min() || *i > std::numeric_limits<int>::max()) {
        return FailValue(field, value, "is out of range", error);
      }
      *field.IntIn(options) = static_cast<int>(*i);
      return true;
    }
    case OptionType::kDouble: {
      if (const double* d = std::get_if<double>(&value)) {
        *field.DoubleIn(options) = *d;
      } else if (const int64_t* i = std::get_if<int64_t>(&value)) {
        *field.DoubleIn(options) = static_cast<double>(*i);
      } else {
        return FailValue(field, value, "must be a number", error);
      }
      return true;
    }
  }
  return false;
}

}  // namespace

const std::vector<OptionField>& EstimatorOptionFields() {
  static const std::vector<OptionField>* fields = [] {
    auto* list = new std::vector<OptionField>();
    for (const FieldEntry& field : kFields) list->push_back({field.name, field.type});
    return list;
  }();
  return *fields;
}

bool MakeEstimatorOptions(const std::string& sensor_name, bool rest_found,
                          const NamedOptionValues& values, EstimatorOptions* options,
                          std::string* error) {
  EstimatorOptions result = EstimatorOptions::ForSensor(sensor_name, rest_found);
  const OptionValue* bias_prior = nullptr;
  bool cost_model_given = false;
  for (const auto& [name, value] : values) {
    const FieldEntry* field = FindField(name);
    if (field == nullptr) {
      *error = "EstimatorOptions has no field '" + name + "'";
      return false;
    }
    if (name == "bias_prior_sigma_rad_s") {  // applied last: it wins over the no-rest rule
      bias_prior = &value;
      continue;
    }
    if (name == "cost_model") cost_model_given = true;
    if (name == "gyro_scale_prior_sigma" || name == "gyro_misalignment_prior_sigma_rad" ||
        name == "gyro_rotation_prior_sigma_rad") {
      // A gyro prior given: the per-log model, in place of the preset's device calibration.
      result.model.gyro_error_prior_mean.clear();
      result.model.gyro_error_prior_sigma.clear();
    }
    if (!SetField(*field, value, &result, error)) return false;
  }
  if (!rest_found) result.model.bias_prior_sigma_rad_s = result.model.no_rest_bias_prior_sigma_rad_s;
  if (bias_prior != nullptr &&
      !SetField(*FindField("bias_prior_sigma_rad_s"), *bias_prior, &result, error)) {
    return false;
  }
  if (!cost_model_given) {
    result.model.cost_model = result.solver.backend == Backend::kPgd ? CostModel::kReport : CostModel::kWeighted;
  }
  if (!result.IsValid(error)) return false;
  *options = std::move(result);
  return true;
}

NamedOptionValues EstimatorOptionValues(const EstimatorOptions& options_in) {
  EstimatorOptions options = options_in;  // the field accessors take a mutable struct
  NamedOptionValues values;
  for (const FieldEntry& field : kFields) {
    const std::string name = field.name;
    switch (field.type) {
      case OptionType::kString:
        values.emplace_back(
            name, std::string(name == "backend"      ? BackendName(options.solver.backend)
                              : name == "cost_model" ? CostModelName(options.model.cost_model)
                                                     : AccelModelName(options.model.accel_model)));
        break;
      case OptionType::kBool:
        values.emplace_back(name, *field.BoolIn(&options));
        break;
      case OptionType::kInt:
        values.emplace_back(name, static_cast<int64_t>(*field.IntIn(&options)));
        break;
      case OptionType::kDouble:
        values.emplace_back(name, *field.DoubleIn(&options));
        break;
    }
  }
  return values;
}

}  // namespace orientrack
