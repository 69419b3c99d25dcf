#include "estimator/solve_summary.h"


#include <cmath>
#include <cstdio>
#include <utility>

#include "core/json_fields.h"
#include "core/units.h"

namespace orientrack {
namespace {

using nlohmann::ordered_json;

// "an array", "a number", ...
std::string WithArticle(const char* type_name) {
  return std::string(type_name[0] == 'a' || type_name[0] == 'o' ? "an " : "a ") + type_name;
}

ordered_json Vector3ToJson(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// `what` names the value in errors ("key 'accel_bias_g'", "key '...': element 3").
bool JsonToVector3(const ordered_json& json, const std::string& what, Eigen::Vector3d* v,
                   std::string* error) {
  std::vector<double> values;
  if (!JsonToNumbers(json, what, &values, error)) return false;
  if (values.size() != 3) {
    *error = what + ": expected 3 numbers, got " + std::to_string(values.size());
    return false;
  }
  *v = Eigen::Vector3d(values[0], values[1], values[2]);
  return true;
}

bool ReadVector3(const ordered_json& json, const std::string& key, Eigen::Vector3d* v,
                 std::string* error) {
  const auto it = json.find(key);
  if (it == json.end()) {
    *error = "key '" + key + "': missing";
    return false;
  }
  return JsonToVector3(*it, "key '" + key + "'", v, error);
}

// An array of 3-vectors; `element` names one in errors ("element", "row").
bool ReadVector3Array(const ordered_json& json, const std::string& key, const char* element,
                      std::vector<Eigen::Vector3d>* vectors, std::string* error) {
  const auto it = json.find(key);
  if (it == json.end()) {
    *error = "key '" + key + "': missing";
    return false;
  }
  const std::string what = "key '" + key + "'";
  if (!it->is_array()) {
    *error = what + ": expected an array of [x, y, z], got " + WithArticle(it->type_name());
    return false;
  }
  std::vector<Eigen::Vector3d> result(it->size());
  for (size_t k = 0; k < it->size(); ++k) {
    if (!JsonToVector3((*it)[k], what + ": " + element + " " + std::to_string(k), &result[k],
                       error)) {
      return false;
    }
  }
  *vectors = std::move(result);
  return true;
}

}  // namespace

double SolveSummary::UsPerSample() const {
  return samples > 0 ? 1e6 * solve_time_s / static_cast<double>(samples) : 0.0;
}

Eigen::Vector3d SolveSummary::MeanGyroBiasRadS() const {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& knot : gyro_bias_knots_rad_s) mean += knot;
  if (!gyro_bias_knots_rad_s.empty()) mean /= static_cast<double>(gyro_bias_knots_rad_s.size());
  return mean;
}

bool IsConverged(const EstimatorResult& result) {
  // Written as "not above" so that a NaN cost does not count as converged.
  return !result.hit_iteration_limit && result.final_cost <= result.initial_cost;
}

std::string ConvergenceWarning(const EstimatorResult& result,
                               const std::string& iterations_option) {
  if (result.hit_iteration_limit) {
    return "not converged: " + result.termination + "; raise " + iterations_option;
  }
  if (!(result.final_cost <= result.initial_cost)) {
    char text[256];
    std::snprintf(text, sizeof(text),
                  "not converged: the cost rose from %.6e to %.6e (%s, cost %s); "
                  "the trajectory is worse than its start",
                  result.initial_cost, result.final_cost, result.backend.c_str(),
                  result.cost_model.c_str());
    return text;
  }
  return "";
}

SolveSummary MakeSolveSummary(const ImuRecording& imu, const CalibrationReport& calibration,
                              const EstimatorResult& result) {
  SolveSummary summary;
  summary.imu = imu.source;
  summary.sensor = calibration.sensor;
  summary.backend = result.backend;
  summary.cost_model = result.cost_model;
  summary.samples = imu.size();
  summary.nodes = result.nodes;
  summary.iterations = result.iterations;
  summary.initial_cost = result.initial_cost;
  summary.final_cost = result.final_cost;
  summary.converged = IsConverged(result);
  summary.termination = result.termination;
  summary.solve_time_s = result.solve_time_s;
  summary.gyro_zero_rate_level_rad_s = calibration.gyro_zero_rate_level_rad_s;
  summary.gyro_bias_knots_rad_s = result.gyro_bias_knots_rad_s;
  summary.bias_knot_spacing_s = result.bias_knot_spacing_s;
  summary.gyro_error_matrix = result.gyro_error_matrix;
  summary.accel_bias_g = result.accel_bias_g;
  summary.accel_scale_error = result.accel_scale_error;
  summary.static_period_s = calibration.static_period.duration_s;
  summary.rest_periods = result.rest_periods;
  summary.gyro_dropouts = result.gyro_dropouts;
  summary.duplicates_dropped = calibration.duplicates_dropped;
  summary.gaps = calibration.gaps;
  summary.iteration_costs = result.iteration_costs;
  summary.iteration_time_s = result.iteration_time_s;
  summary.gyro_error_model = result.gyro_error_model;
  summary.has_uncertainty = !result.heading_sigma_rad.empty();
  if (summary.has_uncertainty) {
    summary.final_tilt_sigma_deg = result.tilt_sigma_rad.back() * kRadToDeg;
    summary.final_heading_sigma_deg = result.heading_sigma_rad.back() * kRadToDeg;
    summary.uncertainty_time_s = result.uncertainty_time_s;
  }
  return summary;
}

ordered_json ToJson(const SolveSummary& summary) {
  ordered_json knots = ordered_json::array();
  for (const Eigen::Vector3d& knot : summary.gyro_bias_knots_rad_s) {
    knots.push_back(Vector3ToJson(knot));
  }
  ordered_json gyro_error_rows = ordered_json::array();
  for (int row = 0; row < 3; ++row) {
    gyro_error_rows.push_back(Vector3ToJson(summary.gyro_error_matrix.row(row).transpose()));
  }
  ordered_json json;
  json["imu"] = summary.imu;
  json["sensor"] = summary.sensor;
  json["backend"] = summary.backend;
  json["cost_model"] = summary.cost_model;
  json["samples"] = summary.samples;
  json["nodes"] = summary.nodes;
  json["iterations"] = summary.iterations;
  json["initial_cost"] = summary.initial_cost;
  json["final_cost"] = summary.final_cost;
  json["converged"] = summary.converged;
  json["termination"] = summary.termination;
  json["solve_time_s"] = summary.solve_time_s;
  json["us_per_sample"] = summary.UsPerSample();
  json["gyro_zero_rate_level_rad_s"] = Vector3ToJson(summary.gyro_zero_rate_level_rad_s);
  json["gyro_bias_rad_s"] = Vector3ToJson(summary.MeanGyroBiasRadS());
  json["gyro_bias_knots_rad_s"] = std::move(knots);
  json["bias_knot_spacing_s"] = summary.bias_knot_spacing_s;
  json["gyro_error_matrix"] = std::move(gyro_error_rows);
  json["accel_bias_g"] = Vector3ToJson(summary.accel_bias_g);
  json["accel_scale_error"] = Vector3ToJson(summary.accel_scale_error);
  json["static_period_s"] = summary.static_period_s;
  json["rest_periods"] = summary.rest_periods;
  json["gyro_dropouts"] = summary.gyro_dropouts;
  json["duplicates_dropped"] = summary.duplicates_dropped;
  json["gaps"] = summary.gaps;
  json["iteration_costs"] = summary.iteration_costs;
  json["iteration_time_s"] = summary.iteration_time_s;
  const GyroErrorModelReport& model = summary.gyro_error_model;
  ordered_json gyro_model;
  gyro_model["model"] = model.model;
  gyro_model["checked"] = model.checked;
  if (model.checked) {
    gyro_model["deviation_chi2"] = model.deviation_chi2;
    gyro_model["threshold_chi2"] = model.threshold_chi2;
  }
  gyro_model["fitted_entries"] = model.fitted_entries;
  if (model.checked) {
    gyro_model["held_entries"] = model.held_entries;
    gyro_model["tilt_from_fit"] = model.tilt_from_fit;
  }
  gyro_model["reason"] = model.reason;
  json["gyro_error_model"] = std::move(gyro_model);
  if (summary.has_uncertainty) {
    json["final_tilt_sigma_deg"] = summary.final_tilt_sigma_deg;
    json["final_heading_sigma_deg"] = summary.final_heading_sigma_deg;
    json["uncertainty_time_s"] = summary.uncertainty_time_s;
  }
  return json;
}

bool FromJson(const ordered_json& json, SolveSummary* summary, std::string* error) {
  if (!json.is_object()) {
    *error = "expected an object, got " + WithArticle(json.type_name());
    return false;
  }
  SolveSummary s;
  std::vector<Eigen::Vector3d> gyro_error_rows;
  const bool ok =
      ReadJsonField(json, "imu", &s.imu, error) &&
      ReadJsonField(json, "sensor", &s.sensor, error) &&
      ReadJsonField(json, "backend", &s.backend, error) &&
      ReadJsonField(json, "cost_model", &s.cost_model, error) &&
      ReadJsonField(json, "samples", &s.samples, error) &&
      ReadJsonField(json, "nodes", &s.nodes, error) &&
      ReadJsonField(json, "iterations", &s.iterations, error) &&
      ReadJsonField(json, "initial_cost", &s.initial_cost, error) &&
      ReadJsonField(json, "final_cost", &s.final_cost, error) &&
      ReadJsonField(json, "converged", &s.converged, error) &&
      ReadJsonField(json, "termination", &s.termination, error) &&
      ReadJsonField(json, "solve_time_s", &s.solve_time_s, error) &&
      ReadVector3(json, "gyro_zero_rate_level_rad_s", &s.gyro_zero_rate_level_rad_s, error) &&
      ReadVector3Array(json, "gyro_bias_knots_rad_s", "element", &s.gyro_bias_knots_rad_s, error) &&
      ReadJsonField(json, "bias_knot_spacing_s", &s.bias_knot_spacing_s, error) &&
      ReadVector3Array(json, "gyro_error_matrix", "row", &gyro_error_rows, error) &&
      ReadVector3(json, "accel_bias_g", &s.accel_bias_g, error) &&
      ReadVector3(json, "accel_scale_error", &s.accel_scale_error, error) &&
      ReadJsonField(json, "static_period_s", &s.static_period_s, error) &&
      ReadJsonField(json, "rest_periods", &s.rest_periods, error) &&
      ReadJsonField(json, "gyro_dropouts", &s.gyro_dropouts, error) &&
      ReadJsonField(json, "duplicates_dropped", &s.duplicates_dropped, error) &&
      ReadJsonField(json, "gaps", &s.gaps, error) &&
      ReadJsonField(json, "iteration_costs", &s.iteration_costs, error) &&
      ReadJsonField(json, "iteration_time_s", &s.iteration_time_s, error);
  if (!ok) return false;
  if (gyro_error_rows.size() != 3) {
    *error =
        "key 'gyro_error_matrix': expected 3 rows, got " + std::to_string(gyro_error_rows.size());
    return false;
  }
  for (int row = 0; row < 3; ++row) s.gyro_error_matrix.row(row) = gyro_error_rows[row];
  *summary = std::move(s);
  return true;
}

}  // namespace orientrack
