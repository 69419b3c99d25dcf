#include "estimator/device_calibration.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <ceres/ceres.h>

#include "core/calibration.h"
#include "core/json_fields.h"
#include "estimator/preintegration.h"
#include "estimator/trajectory_problem.h"

namespace orientrack {
namespace {

using Clock = std::chrono::steady_clock;

constexpr char kFormat[] = "orientrack device calibration";
constexpr int kFormatVersion = 1;

class JointCallback final : public ceres::IterationCallback {
 public:
  JointCallback(const ProgressCallback& on_iteration, const CancelledCallback& cancelled,
                std::vector<double>* costs, std::vector<double>* times_s)
      : on_iteration_(on_iteration), cancelled_(cancelled), costs_(costs), times_s_(times_s) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (summary.iteration > 0) {
      costs_->push_back(summary.cost);
      times_s_->push_back(summary.cumulative_time_in_seconds);
      if (on_iteration_) on_iteration_(summary.iteration, summary.cost);
    }
    return IsCancelled(cancelled_) ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }

 private:
  const ProgressCallback& on_iteration_;
  const CancelledCallback& cancelled_;
  std::vector<double>* costs_;
  std::vector<double>* times_s_;
};

// ceres::Solve; false with *error "interrupted" (cancelled) or "WHAT: solver failed: ...".
bool SolveOrFail(const ceres::Solver::Options& options, ceres::Problem* problem,
                 const std::string& what, ceres::Solver::Summary* summary, std::string* error) {
  ceres::Solve(options, problem, summary);
  if (summary->termination_type == ceres::USER_FAILURE) {
    *error = "interrupted";
    return false;
  }
  if (summary->termination_type == ceres::FAILURE) {
    *error = what + ": solver failed: " + summary->message;
    return false;
  }
  return true;
}

// The posterior covariance of the shared blocks (only the pairs asked for are computed).
bool SharedCovariance(ceres::Problem* problem, detail::SensorErrorBlocks* shared,
                      Eigen::Matrix<double, 9, 9>* gyro, Eigen::Matrix<double, 6, 6>* accel,
                      std::string* error) {
  gyro->setZero();
  accel->setZero();
  const bool gyro_free = !problem->IsParameterBlockConstant(shared->gyro_theta().data());
  const bool accel_free =
      shared->has_accel() && !problem->IsParameterBlockConstant(shared->accel().data());
  if (!gyro_free && !accel_free) return true;
  ceres::Covariance::Options options;
  // Sparse QR of the whole Jacobian; only the rows of the inverse the shared blocks need are
  // then formed, so the cost is one factorisation (about one solver iteration's).
  options.algorithm_type = ceres::SPARSE_QR;
  ceres::Covariance covariance(options);
  std::vector<std::pair<const double*, const double*>> pairs;
  if (gyro_free) pairs.emplace_back(shared->gyro_theta().data(), shared->gyro_theta().data());
  if (accel_free) pairs.emplace_back(shared->accel().data(), shared->accel().data());
  if (!covariance.Compute(pairs, problem)) {
    *error = "the covariance of the shared sensor errors could not be computed (the problem is "
             "rank deficient: some parameter is not observed)";
    return false;
  }
  if (gyro_free) {
    Eigen::Matrix<double, 9, 9, Eigen::RowMajor> block;
    covariance.GetCovarianceBlock(shared->gyro_theta().data(), shared->gyro_theta().data(),
                                  block.data());
    *gyro = block;
  }
  if (accel_free) {
    Eigen::Matrix<double, 6, 6, Eigen::RowMajor> block;
    covariance.GetCovarianceBlock(shared->accel().data(), shared->accel().data(), block.data());
    *accel = block;
  }
  return true;
}

// Array fields of the file.
template <int kSize>
bool ReadVector(const nlohmann::ordered_json& json, const std::string& key,
                Eigen::Matrix<double, kSize, 1>* out, std::string* error) {
  std::vector<double> values;
  if (!ReadJsonField(json, key, &values, error)) return false;
  if (values.size() != static_cast<size_t>(kSize)) {
    *error = "key '" + key + "': expected " + std::to_string(kSize) + " numbers, got " +
             std::to_string(values.size());
    return false;
  }
  for (int k = 0; k < kSize; ++k) {
    if (!std::isfinite(values[k])) {
      *error = "key '" + key + "': element " + std::to_string(k) + ": must be finite (got " +
               (std::isnan(values[k]) ? std::string("null") : std::to_string(values[k])) + ")";
      return false;
    }
    (*out)[k] = values[k];
  }
  return true;
}

template <size_t kSize>
bool ReadFlags(const nlohmann::ordered_json& json, const std::string& key,
               std::array<bool, kSize>* out, std::string* error) {
  const auto found = json.find(key);
  if (found == json.end()) {
    *error = "key '" + key + "': missing";
    return false;
  }
  if (!found->is_array() || found->size() != kSize) {
    *error = "key '" + key + "': expected an array of " + std::to_string(kSize) +
             " booleans, got " +
             (found->is_array() ? std::to_string(found->size()) + " elements"
                                : JsonTypeWithArticle(*found));
    return false;
  }
  for (size_t k = 0; k < kSize; ++k) {
    if (!(*found)[k].is_boolean()) {
      *error = "key '" + key + "': element " + std::to_string(k) + ": expected a boolean, got " +
               JsonTypeWithArticle((*found)[k]);
      return false;
    }
    (*out)[k] = (*found)[k].get<bool>();
  }
  return true;
}

template <int kSize>
nlohmann::ordered_json VectorJson(const Eigen::Matrix<double, kSize, 1>& v) {
  nlohmann::ordered_json array = nlohmann::ordered_json::array();
  for (int k = 0; k < kSize; ++k) array.push_back(v[k]);
  return array;
}

template <size_t kSize>
nlohmann::ordered_json FlagsJson(const std::array<bool, kSize>& flags) {
  nlohmann::ordered_json array = nlohmann::ordered_json::array();
  for (const bool flag : flags) array.push_back(flag);
  return array;
}

// Sigmas >= 0, and entries not estimated zero (with zero sigma). value_key(k): "key 'name':
// element i" for entry k of `value` (a vector may be stored under two keys).
template <int kSize, typename ValueKey>
bool CheckEntries(ValueKey value_key, const Eigen::Matrix<double, kSize, 1>& value,
                  const std::array<bool, kSize>& estimated,
                  const std::vector<std::pair<std::string, Eigen::Matrix<double, kSize, 1>>>&
                      sigmas,
                  std::string* error) {
  for (const auto& [key, sigma] : sigmas) {
    for (int k = 0; k < kSize; ++k) {
      if (!(sigma[k] >= 0)) {
        *error = "key '" + key + "': element " + std::to_string(k) + ": must be >= 0";
        return false;
      }
    }
  }
  for (int k = 0; k < kSize; ++k) {
    if (!estimated[k] && value[k] != 0.0) {
      *error = value_key(k) + ": must be 0 where not estimated";
      return false;
    }
  }
  return true;
}

}  // namespace

Eigen::Matrix<double, 9, 1> DeviceCalibration::GyroErrorSigma() const {
  return gyro_error_covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
}

Eigen::Matrix3d DeviceCalibration::GyroErrorMatrix() const {
  return orientrack::GyroErrorMatrix(gyro_error_theta);
}

bool DeviceCalibrationOptions::IsValid(std::string* error) const {
  if (!(observed_sigma_ratio > 0) || !(observed_sigma_ratio <= 1)) {
    std::ostringstream message;
    message << "DeviceCalibrationOptions::observed_sigma_ratio = " << observed_sigma_ratio
            << ": must be in (0, 1]";
    *error = message.str();
    return false;
  }
  if (max_num_iterations < 1 || max_num_iterations > 100000) {
    *error = "DeviceCalibrationOptions::max_num_iterations = " +
             std::to_string(max_num_iterations) + ": must be in [1, 100000]";
    return false;
  }
  return true;
}

bool CalibrateDevice(const std::vector<DeviceRecording>& recordings, const std::string& sensor,
                     const DeviceCalibrationOptions& calibration_options,
                     DeviceCalibration* calibration, std::vector<EstimatorResult>* results,
                     std::string* error, const ProgressCallback& on_iteration) {
  if (!calibration_options.IsValid(error)) return false;
  if (recordings.empty()) {
    *error = "device calibration: no recordings";
    return false;
  }
  const auto start = Clock::now();
  for (const DeviceRecording& recording : recordings) {
    const EstimatorOptions& options = recording.options;
    if (recording.imu == nullptr) {
      *error = recording.name + ": no IMU data";
      return false;
    }
    if (!options.IsValid(error) || !detail::CheckImu(*recording.imu, error)) {
      *error = recording.name + ": " + *error;
      return false;
    }
    if (options.model.cost_model != CostModel::kWeighted ||
        (options.solver.backend != Backend::kCeresLm && options.solver.backend != Backend::kCeresDogleg)) {
      *error = recording.name + ": device calibration needs the weighted cost and a Ceres back-end";
      return false;
    }
    if (options.model.accel_model != recordings.front().options.model.accel_model) {
      *error = recording.name + ": every recording needs the same accel_model";
      return false;
    }
  }
  // The device's errors are fitted from their group priors, centred at zero: a calibration the
  // options carry (a preset's, or one applied) is what is being re-estimated, not a prior.
  std::vector<EstimatorOptions> fit_options;
  for (const DeviceRecording& recording : recordings) {
    fit_options.push_back(recording.options);
    fit_options.back().model.gyro_error_prior_mean.clear();
    fit_options.back().model.gyro_error_prior_sigma.clear();
    fit_options.back().model.accel_error_prior_mean.clear();
    fit_options.back().model.accel_error_prior_sigma.clear();
  }
  const EstimatorOptions& shared_options = fit_options.front();
  const bool velocity_model = shared_options.model.accel_model == AccelModel::kVelocity;

  // Stable addresses: the problems point into the prepared recordings.
  std::vector<std::unique_ptr<detail::PreparedImu>> prepared;
  ceres::Problem problem(detail::EstimatorProblemOptions());
  detail::SensorErrorBlocks shared(shared_options.model, /*report_cost=*/false, velocity_model, &problem);
  std::vector<std::unique_ptr<detail::TrajectoryProblem>> problems;
  for (size_t r = 0; r < recordings.size(); ++r) {
    const DeviceRecording& recording = recordings[r];
    prepared.push_back(std::make_unique<detail::PreparedImu>());
    detail::PreparedImu& p = *prepared.back();
    detail::Prepare(*recording.imu, fit_options[r], &p);
    if (p.nodes.size() < 2) {
      *error = recording.name + ": too short for a trajectory (fewer than two nodes)";
      return false;
    }
    problems.push_back(std::make_unique<detail::TrajectoryProblem>(
        fit_options[r], p.nodes, p.rests, *p.data, p.num_knots,
        detail::InitialNodes(p.nodes, /*use_accelerometer=*/true), /*use_manifold=*/true, &problem,
        &shared));
  }

  ceres::Solver::Options solver_options;
  solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver_options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;  // as EstimateTrajectory
  solver_options.max_num_iterations = calibration_options.max_num_iterations;
  solver_options.initial_trust_region_radius = shared_options.solver.initial_trust_region_radius;
  solver_options.max_trust_region_radius =
      std::max(1e16, shared_options.solver.initial_trust_region_radius);
  solver_options.function_tolerance = shared_options.solver.function_tolerance;
  solver_options.gradient_tolerance = 1e-12;
  solver_options.parameter_tolerance = 1e-10;
  solver_options.num_threads = shared_options.solver.num_threads;
  solver_options.logging_type = ceres::SILENT;
  std::vector<double> costs, times_s;
  double initial_cost = 0.0;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &initial_cost, nullptr, nullptr, nullptr);
  costs.push_back(initial_cost);
  times_s.push_back(0.0);
  JointCallback callback(on_iteration, calibration_options.cancelled, &costs, &times_s);
  solver_options.callbacks.push_back(&callback);
  std::string options_error;
  if (!solver_options.IsValid(&options_error)) {
    *error = "ceres: " + options_error;
    return false;
  }
  ceres::Solver::Summary summary;
  if (!SolveOrFail(solver_options, &problem, "device calibration", &summary, error)) return false;

  Eigen::Matrix<double, 9, 9> gyro_covariance;
  Eigen::Matrix<double, 6, 6> accel_covariance;
  if (!SharedCovariance(&problem, &shared, &gyro_covariance, &accel_covariance, error)) {
    *error = "device calibration: " + *error;
    return false;
  }

  DeviceCalibration out;
  out.sensor = sensor;
  for (const DeviceRecording& recording : recordings) out.recordings.push_back(recording.name);
  out.gyro_error_prior_sigma = shared.gyro_sigma();
  const double ratio = calibration_options.observed_sigma_ratio;
  for (int k = 0; k < 9; ++k) {
    const double prior = shared.gyro_sigma()[k];
    const double posterior = std::sqrt(std::max(0.0, gyro_covariance(k, k)));
    out.gyro_error_estimated[k] = prior > 0 && posterior < ratio * prior;
  }
  for (int a = 0; a < 9; ++a) {
    out.gyro_error_theta[a] = out.gyro_error_estimated[a] ? shared.gyro_theta()[a] : 0.0;
    for (int b = 0; b < 9; ++b) {
      out.gyro_error_covariance(a, b) =
          out.gyro_error_estimated[a] && out.gyro_error_estimated[b] ? gyro_covariance(a, b) : 0.0;
    }
  }
  // Exactly symmetric (the file reader checks it).
  out.gyro_error_covariance =
      0.5 * (out.gyro_error_covariance + out.gyro_error_covariance.transpose()).eval();
  if (shared.has_accel()) {
    out.accel_error_prior_sigma = shared.accel_sigma();
    for (int k = 0; k < 6; ++k) {
      const double prior = shared.accel_sigma()[k];
      const double posterior = std::sqrt(std::max(0.0, accel_covariance(k, k)));
      out.accel_error_estimated[k] = prior > 0 && posterior < ratio * prior;
      out.accel_error[k] = out.accel_error_estimated[k] ? shared.accel()[k] : 0.0;
      out.accel_error_sigma[k] = out.accel_error_estimated[k] ? posterior : 0.0;
    }
  }

  if (calibration_options.estimate_spread && recordings.size() >= 2) {
    // Each recording alone, from the joint solution, with the group priors: its own gyro errors
    // and their posterior covariance, the prior divided out.
    std::vector<GyroErrorLikelihood> likelihoods;
    for (size_t r = 0; r < recordings.size(); ++r) {
      const detail::PreparedImu& p = *prepared[r];
      ceres::Problem single(detail::EstimatorProblemOptions());
      detail::SensorErrorBlocks errors(fit_options[r].model, /*report_cost=*/false, velocity_model,
                                       &single);
      detail::TrajectoryProblem own(fit_options[r], p.nodes, p.rests, *p.data, p.num_knots,
                                    problems[r]->Nodes(), /*use_manifold=*/true, &single, &errors);
      own.WarmStart(problems[r]->bias(), shared.gyro_theta());
      ceres::Solver::Options single_options = solver_options;
      single_options.callbacks.clear();
      std::vector<double> ignored_costs, ignored_times;
      const ProgressCallback no_progress;  // JointCallback keeps a reference
      JointCallback cancel(no_progress, calibration_options.cancelled, &ignored_costs,
                           &ignored_times);
      single_options.callbacks.push_back(&cancel);
      ceres::Solver::Summary single_summary;
      if (!SolveOrFail(single_options, &single, recordings[r].name, &single_summary, error)) {
        return false;
      }
      Eigen::Matrix<double, 9, 9> covariance;
      Eigen::Matrix<double, 6, 6> ignored_accel;
      if (!SharedCovariance(&single, &errors, &covariance, &ignored_accel, error)) {
        *error = recordings[r].name + ": " + *error;
        return false;
      }
      likelihoods.push_back(
          LikelihoodFromPosterior(errors.gyro_theta(), covariance, errors.gyro_sigma()));
    }
    out.gyro_error_spread =
        EstimateGyroErrorSpread(likelihoods, out.gyro_error_theta, out.gyro_error_estimated);
  }

  if (results != nullptr) {
    results->clear();
    const double solve_time_s = std::chrono::duration<double>(Clock::now() - start).count();
    for (size_t r = 0; r < recordings.size(); ++r) {
      const detail::PreparedImu& p = *prepared[r];
      const detail::TrajectoryProblem& rp = *problems[r];
      EstimatorResult result;
      result.backend = BackendName(recordings[r].options.solver.backend);
      result.cost_model = CostModelName(recordings[r].options.model.cost_model);
      result.iterations = static_cast<int>(summary.iterations.size()) - 1;
      result.initial_cost = summary.initial_cost;
      result.final_cost = summary.final_cost;
      result.iteration_costs = costs;
      result.iteration_time_s = times_s;
      result.solve_time_s = solve_time_s;
      result.gyro_bias_knots_rad_s = rp.bias();
      result.bias_knot_spacing_s = recordings[r].options.model.bias_knot_spacing_s;
      result.gyro_error_theta = rp.GyroErrorTheta();
      result.gyro_error_matrix = rp.GyroErrorMatrix();
      result.accel_bias_g = rp.AccelError().head<3>();
      result.accel_scale_error = rp.AccelError().tail<3>();
      result.nodes = p.nodes.size();
      result.rest_periods = p.rests.size();
      result.gyro_dropouts = p.num_dropouts;
      result.blind_intervals_s = p.blind_intervals_s;
      result.termination = std::string(ceres::TerminationTypeToString(summary.termination_type)) +
                           " (" + summary.message + ")";
      result.hit_iteration_limit = summary.termination_type == ceres::NO_CONVERGENCE;
      result.trajectory =
          InterpolateSamples(*p.data, p.nodes, rp.Nodes(), rp.bias(), rp.GyroErrorMatrix());
      results->push_back(std::move(result));
    }
  }
  *calibration = std::move(out);
  return true;
}

GyroErrorLikelihood LikelihoodFromPosterior(const Eigen::Matrix<double, 9, 1>& mean,
                                            const Eigen::Matrix<double, 9, 9>& covariance,
                                            const Eigen::Matrix<double, 9, 1>& prior_sigma) {
  std::vector<int> free;
  for (int k = 0; k < 9; ++k) {
    if (prior_sigma[k] > 0 && covariance(k, k) > 0) free.push_back(k);
  }
  GyroErrorLikelihood likelihood;
  const int n = static_cast<int>(free.size());
  if (n == 0) return likelihood;
  Eigen::MatrixXd c(n, n);
  Eigen::VectorXd m(n), prior_information(n);
  for (int a = 0; a < n; ++a) {
    m[a] = mean[free[a]];
    prior_information[a] = 1.0 / (prior_sigma[free[a]] * prior_sigma[free[a]]);
    for (int b = 0; b < n; ++b) c(a, b) = covariance(free[a], free[b]);
  }
  // Posterior information minus prior information, projected onto the positive semi-definite
  // cone (the linearisation can leave tiny negative eigenvalues where the data add nothing).
  const Eigen::MatrixXd posterior_information = c.ldlt().solve(Eigen::MatrixXd::Identity(n, n));
  Eigen::MatrixXd information = posterior_information;
  information.diagonal() -= prior_information;
  const Eigen::MatrixXd symmetric = 0.5 * (information + information.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(symmetric);
  const Eigen::MatrixXd psd = eigen.eigenvectors() *
                              eigen.eigenvalues().cwiseMax(0.0).asDiagonal() *
                              eigen.eigenvectors().transpose();
  // The prior's mean is zero, so the posterior's information times its mean is the data's.
  const Eigen::VectorXd information_mean = posterior_information * m;
  for (int a = 0; a < n; ++a) {
    likelihood.information_mean[free[a]] = information_mean[a];
    for (int b = 0; b < n; ++b) likelihood.information(free[a], free[b]) = psd(a, b);
  }
  return likelihood;
}

Eigen::Matrix<double, 9, 1> EstimateGyroErrorSpread(
    const std::vector<GyroErrorLikelihood>& recordings,
    const Eigen::Matrix<double, 9, 1>& device_mean, const std::array<bool, 9>& estimated) {
  Eigen::Matrix<double, 9, 1> spread = Eigen::Matrix<double, 9, 1>::Zero();
  std::vector<int> entries;
  for (int k = 0; k < 9; ++k) {
    if (estimated[k]) entries.push_back(k);
  }
  const int n = static_cast<int>(entries.size());
  if (n == 0 || recordings.size() < 2) return spread;
  // EM from a spread far above any gyro's (1 %, 10 mrad): it only shrinks towards the data.
  // The variance floor keeps T^-1 finite; an entry that ends there has no spread to speak of.
  constexpr double kInitialVariance = 1e-4;
  constexpr double kFloorVariance = 1e-14;
  constexpr int kIterations = 2000;
  Eigen::VectorXd variance = Eigen::VectorXd::Constant(n, kInitialVariance);
  Eigen::VectorXd mu(n);
  for (int a = 0; a < n; ++a) mu[a] = device_mean[entries[a]];
  for (int iteration = 0; iteration < kIterations; ++iteration) {
    Eigen::VectorXd next = Eigen::VectorXd::Zero(n);
    for (const GyroErrorLikelihood& r : recordings) {
      Eigen::MatrixXd p(n, n);
      Eigen::VectorXd b(n);
      for (int a = 0; a < n; ++a) {
        b[a] = r.information_mean[entries[a]] + mu[a] / variance[a];
        for (int c = 0; c < n; ++c) p(a, c) = r.information(entries[a], entries[c]);
        p(a, a) += 1.0 / variance[a];
      }
      const Eigen::LLT<Eigen::MatrixXd> llt(p);
      const Eigen::MatrixXd v = llt.solve(Eigen::MatrixXd::Identity(n, n));
      const Eigen::VectorXd m = v * b;
      next += (m - mu).cwiseAbs2() + v.diagonal();
    }
    next /= static_cast<double>(recordings.size());
    next = next.cwiseMax(kFloorVariance);
    const double change = ((next - variance).cwiseAbs().array() / variance.array()).maxCoeff();
    variance = next;
    if (change < 1e-6) break;
  }
  for (int a = 0; a < n; ++a) spread[entries[a]] = std::sqrt(variance[a]);
  return spread;
}

const char* DeviceCalibrationModeName(DeviceCalibrationMode mode) {
  switch (mode) {
    case DeviceCalibrationMode::kPrior:
      return "prior";
    case DeviceCalibrationMode::kHierarchical:
      return "hierarchical";
    case DeviceCalibrationMode::kFixed:
      break;
  }
  return "fixed";
}

bool ParseDeviceCalibrationMode(const std::string& name, DeviceCalibrationMode* mode) {
  if (name == "fixed") {
    *mode = DeviceCalibrationMode::kFixed;
  } else if (name == "prior") {
    *mode = DeviceCalibrationMode::kPrior;
  } else if (name == "hierarchical") {
    *mode = DeviceCalibrationMode::kHierarchical;
  } else {
    return false;
  }
  return true;
}

void ApplyDeviceCalibration(const DeviceCalibration& calibration, DeviceCalibrationMode mode,
                            EstimatorOptions* options) {
  const bool prior = mode != DeviceCalibrationMode::kFixed;
  const Eigen::Matrix<double, 9, 1> gyro_sigma = mode == DeviceCalibrationMode::kHierarchical
                                                     ? calibration.gyro_error_spread
                                                     : calibration.GyroErrorSigma();
  options->model.gyro_error_prior_mean.assign(9, 0.0);
  options->model.gyro_error_prior_sigma.assign(9, 0.0);
  for (int k = 0; k < 9; ++k) {
    if (!calibration.gyro_error_estimated[k]) continue;
    options->model.gyro_error_prior_mean[k] = calibration.gyro_error_theta[k];
    options->model.gyro_error_prior_sigma[k] = prior ? gyro_sigma[k] : 0.0;
  }
  if (options->model.accel_model != AccelModel::kVelocity) return;
  options->model.accel_error_prior_mean.assign(6, 0.0);
  options->model.accel_error_prior_sigma.assign(6, 0.0);
  for (int k = 0; k < 6; ++k) {
    if (!calibration.accel_error_estimated[k]) continue;
    options->model.accel_error_prior_mean[k] = calibration.accel_error[k];
    options->model.accel_error_prior_sigma[k] = prior ? calibration.accel_error_sigma[k] : 0.0;
  }
}

nlohmann::ordered_json ToJson(const DeviceCalibration& c) {
  nlohmann::ordered_json json;
  json["format"] = kFormat;
  json["format_version"] = kFormatVersion;
  json["sensor"] = c.sensor;
  json["tool_version"] = c.tool_version;
  json["recordings"] = c.recordings;
  if (!c.recording_sha256.empty()) json["recording_sha256"] = c.recording_sha256;
  json["gyro_error_theta"] = VectorJson<9>(c.gyro_error_theta);
  json["gyro_error_estimated"] = FlagsJson<9>(c.gyro_error_estimated);
  json["gyro_error_prior_sigma"] = VectorJson<9>(c.gyro_error_prior_sigma);
  json["gyro_error_sigma"] = VectorJson<9>(c.GyroErrorSigma());
  nlohmann::ordered_json covariance = nlohmann::ordered_json::array();
  for (int a = 0; a < 9; ++a) {
    covariance.push_back(VectorJson<9>(Eigen::Matrix<double, 9, 1>(c.gyro_error_covariance.row(a))));
  }
  json["gyro_error_covariance"] = covariance;
  nlohmann::ordered_json matrix = nlohmann::ordered_json::array();
  const Eigen::Matrix3d m = c.GyroErrorMatrix();
  for (int a = 0; a < 3; ++a) matrix.push_back(VectorJson<3>(Eigen::Vector3d(m.row(a))));
  json["gyro_error_matrix"] = matrix;
  json["gyro_error_spread"] = VectorJson<9>(c.gyro_error_spread);
  json["accel_bias_g"] = VectorJson<3>(Eigen::Vector3d(c.accel_error.head<3>()));
  json["accel_scale_error"] = VectorJson<3>(Eigen::Vector3d(c.accel_error.tail<3>()));
  json["accel_error_estimated"] = FlagsJson<6>(c.accel_error_estimated);
  json["accel_error_prior_sigma"] = VectorJson<6>(c.accel_error_prior_sigma);
  json["accel_error_sigma"] = VectorJson<6>(c.accel_error_sigma);
  return json;
}

bool FromJson(const nlohmann::ordered_json& json, DeviceCalibration* calibration,
              std::string* error) {
  if (!json.is_object()) {
    *error = "expected a JSON object, got " + JsonTypeWithArticle(json);
    return false;
  }
  DeviceCalibration c;
  std::string format;
  int version = 0;
  if (!ReadJsonField(json, "format", &format, error)) return false;
  if (format != kFormat) {
    *error = "key 'format': expected \"" + std::string(kFormat) + "\", got \"" + format + "\"";
    return false;
  }
  if (!ReadJsonField(json, "format_version", &version, error)) return false;
  if (version != kFormatVersion) {
    *error = "key 'format_version': " + std::to_string(version) + " is not supported (only " +
             std::to_string(kFormatVersion) + ")";
    return false;
  }
  if (!ReadJsonField(json, "sensor", &c.sensor, error) ||
      !ReadJsonField(json, "tool_version", &c.tool_version, error)) {
    return false;
  }
  if (c.sensor.empty()) {
    *error = "key 'sensor': must not be empty";
    return false;
  }
  const auto recordings = json.find("recordings");
  if (recordings == json.end()) {
    *error = "key 'recordings': missing";
    return false;
  }
  if (!recordings->is_array()) {
    *error = "key 'recordings': expected an array of strings, got " +
             JsonTypeWithArticle(*recordings);
    return false;
  }
  for (size_t k = 0; k < recordings->size(); ++k) {
    if (!(*recordings)[k].is_string()) {
      *error = "key 'recordings': element " + std::to_string(k) + ": expected a string, got " +
               JsonTypeWithArticle((*recordings)[k]);
      return false;
    }
    c.recordings.push_back((*recordings)[k].get<std::string>());
  }
  const auto hashes = json.find("recording_sha256");  // optional (files before it was written)
  if (hashes != json.end()) {
    if (!hashes->is_array() || hashes->size() != c.recordings.size()) {
      *error = "key 'recording_sha256': expected an array of " +
               std::to_string(c.recordings.size()) + " strings (one per recording), got " +
               (hashes->is_array() ? std::to_string(hashes->size()) + " elements"
                                   : JsonTypeWithArticle(*hashes));
      return false;
    }
    for (size_t k = 0; k < hashes->size(); ++k) {
      const auto& hash = (*hashes)[k];
      const bool hex = hash.is_string() && hash.get<std::string>().size() == 64 &&
                       hash.get<std::string>().find_first_not_of("0123456789abcdef") ==
                           std::string::npos;
      if (!hex) {
        *error = "key 'recording_sha256': element " + std::to_string(k) +
                 ": expected 64 lower-case hex digits";
        return false;
      }
      c.recording_sha256.push_back(hash.get<std::string>());
    }
  }
  Eigen::Vector3d accel_bias_g, accel_scale;
  if (!ReadVector<9>(json, "gyro_error_theta", &c.gyro_error_theta, error) ||
      !ReadFlags<9>(json, "gyro_error_estimated", &c.gyro_error_estimated, error) ||
      !ReadVector<9>(json, "gyro_error_prior_sigma", &c.gyro_error_prior_sigma, error) ||
      !ReadVector<3>(json, "accel_bias_g", &accel_bias_g, error) ||
      !ReadVector<3>(json, "accel_scale_error", &accel_scale, error) ||
      !ReadFlags<6>(json, "accel_error_estimated", &c.accel_error_estimated, error) ||
      !ReadVector<6>(json, "accel_error_prior_sigma", &c.accel_error_prior_sigma, error) ||
      !ReadVector<6>(json, "accel_error_sigma", &c.accel_error_sigma, error)) {
    return false;
  }
  c.accel_error << accel_bias_g, accel_scale;
  // Optional (files written before the spread was estimated): absent = 0, a fixed device.
  if (json.contains("gyro_error_spread") &&
      !ReadVector<9>(json, "gyro_error_spread", &c.gyro_error_spread, error)) {
    return false;
  }
  const auto covariance = json.find("gyro_error_covariance");
  if (covariance == json.end()) {
    *error = "key 'gyro_error_covariance': missing";
    return false;
  }
  if (!covariance->is_array() || covariance->size() != 9) {
    *error = "key 'gyro_error_covariance': expected 9 rows of 9 numbers, got " +
             (covariance->is_array() ? std::to_string(covariance->size()) + " rows"
                                     : JsonTypeWithArticle(*covariance));
    return false;
  }
  for (int a = 0; a < 9; ++a) {
    std::vector<double> row;
    const std::string what = "key 'gyro_error_covariance': row " + std::to_string(a);
    if (!(*covariance)[a].is_array() || (*covariance)[a].size() != 9) {
      *error = what + ": expected 9 numbers";
      return false;
    }
    if (!JsonToNumbers((*covariance)[a], what, &row, error)) return false;
    for (int b = 0; b < 9; ++b) {
      if (!std::isfinite(row[b])) {
        *error = what + ": element " + std::to_string(b) + ": must be finite";
        return false;
      }
      c.gyro_error_covariance(a, b) = row[b];
    }
  }
  for (int a = 0; a < 9; ++a) {
    if (!(c.gyro_error_covariance(a, a) >= 0)) {
      *error = "key 'gyro_error_covariance': diagonal element " + std::to_string(a) +
               ": must be >= 0";
      return false;
    }
    for (int b = 0; b < a; ++b) {
      const double x = c.gyro_error_covariance(a, b), y = c.gyro_error_covariance(b, a);
      if (std::abs(x - y) > 1e-9 * std::max({1e-300, std::abs(x), std::abs(y)})) {
        *error = "key 'gyro_error_covariance': not symmetric at row " + std::to_string(a) +
                 ", column " + std::to_string(b);
        return false;
      }
    }
  }
  auto element = [](const char* key, int k) {
    return "key '" + std::string(key) + "': element " + std::to_string(k);
  };
  if (!CheckEntries<9>([&](int k) { return element("gyro_error_theta", k); },
                       c.gyro_error_theta, c.gyro_error_estimated,
                       {{"gyro_error_prior_sigma", c.gyro_error_prior_sigma},
                        {"gyro_error_spread", c.gyro_error_spread}},
                       error) ||
      !CheckEntries<6>(
          [&](int k) {
            return k < 3 ? element("accel_bias_g", k) : element("accel_scale_error", k - 3);
          },
          c.accel_error, c.accel_error_estimated,
          {{"accel_error_prior_sigma", c.accel_error_prior_sigma},
           {"accel_error_sigma", c.accel_error_sigma}},
          error)) {
    return false;
  }
  // A gyro or accelerometer error of kMaxSensorError or more is no calibration.
  auto Number = [](double value) {
    std::ostringstream text;
    text << value;
    return text.str();
  };
  for (int k = 0; k < 9; ++k) {
    if (!(std::abs(c.gyro_error_theta[k]) < kMaxSensorError)) {
      *error = element("gyro_error_theta", k) + ": " + Number(c.gyro_error_theta[k]) +
               " is beyond a sensor error (|entry| < 0.5)";
      return false;
    }
  }
  for (int k = 3; k < 6; ++k) {
    if (!(std::abs(c.accel_error[k]) < kMaxSensorError)) {
      *error = element("accel_scale_error", k - 3) + ": " + Number(c.accel_error[k]) +
               " is beyond a sensor error (|entry| < 0.5)";
      return false;
    }
  }
  *calibration = std::move(c);
  return true;
}

}  // namespace orientrack
