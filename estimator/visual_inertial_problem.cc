#include "estimator/visual_inertial_problem.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>

#include "core/quaternion.h"
#include "core/units.h"
#include "estimator/ceres_solve.h"
#include "estimator/preintegration.h"
#include "estimator/trajectory_problem.h"
#include "estimator/uncertainty.h"
#include "manifold/so3_manifold.h"
#include "residuals/camera_bearing_cost.h"
#include "residuals/diagonal_prior_residual.h"
#include "residuals/rotation_prior_residual.h"

namespace orientrack {
namespace detail {
namespace {

bool CheckCameraTracks(const CameraTracks& tracks, std::string* error) {
  const size_t num_frames = tracks.frame_timestamp_s.size();
  for (size_t j = 0; j < num_frames; ++j) {
    if (!std::isfinite(tracks.frame_timestamp_s[j])) {
      *error = "camera tracks: frame " + std::to_string(j) + ": timestamp is not finite";
      return false;
    }
  }
  if (!(tracks.bearing_sigma_rad > 0) || !std::isfinite(tracks.bearing_sigma_rad)) {
    *error = "camera tracks: bearing_sigma_rad must be > 0";
    return false;
  }
  for (size_t i = 0; i < tracks.observations.size(); ++i) {
    const TrackObservation& o = tracks.observations[i];
    if (o.frame < 0 || static_cast<size_t>(o.frame) >= num_frames || o.track < 0 ||
        o.track >= tracks.num_tracks || !o.bearing_camera.allFinite() ||
        !(o.bearing_camera.norm() > 0.5)) {
      *error = "camera tracks: observation " + std::to_string(i) +
               ": frame or track index out of range, or not a unit bearing";
      return false;
    }
  }
  return true;
}

// Anchors of every frame at the current time offset, bias and gyro errors.
FrameAnchors AnchorFrames(const ImuRecording& data, const std::vector<NodeSegment>& nodes,
                          const std::vector<Eigen::Vector3d>& bias, const Eigen::Matrix3d& m,
                          const CameraTracks& tracks, double time_offset_s) {
  FrameAnchors out;
  const size_t num_frames = tracks.frame_timestamp_s.size();
  out.node.assign(num_frames, -1);
  out.anchor.resize(num_frames);
  for (size_t j = 0; j < num_frames; ++j) {
    size_t k = 0;
    if (AnchorAt(data, nodes, bias, m, tracks.frame_timestamp_s[j] - time_offset_s, &k,
                 &out.anchor[j])) {
      out.node[j] = static_cast<long>(k);
      out.anchor[j].dt0_s = time_offset_s;
    }
  }
  return out;
}

// Per track, its active observations in frames anchored in node segments [node_begin, node_end).
std::vector<int> ObservationsPerTrack(const CameraTracks& tracks, const FrameAnchors& anchors,
                                      size_t node_begin, size_t node_end,
                                      const CameraState& state) {
  std::vector<int> count(tracks.num_tracks, 0);
  for (size_t i = 0; i < tracks.observations.size(); ++i) {
    const TrackObservation& o = tracks.observations[i];
    const long k = anchors.node[o.frame];
    if (state.observation_active[i] && k >= static_cast<long>(node_begin) &&
        k < static_cast<long>(node_end)) {
      ++count[o.track];
    }
  }
  return count;
}

}  // namespace

void AddCameraRigPriors(const CameraRigOptions& rig, CameraState* state,
                        TrajectoryProblem* problem) {
  static RightQuaternionManifold quaternion_manifold;  // the problem does not own its manifolds
  ceres::Problem& p = problem->problem();
  p.AddParameterBlock(state->q_body_camera.data(), 4, &quaternion_manifold);
  p.AddResidualBlock(RotationPriorResidual::Create(Exp<double>(rig.camera_rotation_prior_rad),
                                                   1.0 / rig.camera_rotation_sigma_rad),
                     nullptr, state->q_body_camera.data());
  p.AddParameterBlock(&state->time_offset_s, 1);
  p.AddResidualBlock(
      DiagonalPriorResidual<1>::Create(Eigen::Matrix<double, 1, 1>(rig.time_offset_prior_s),
                                       Eigen::Matrix<double, 1, 1>(1.0 / rig.time_offset_sigma_s)),
      nullptr, &state->time_offset_s);
}

bool AddCameraBearingTerms(const CameraTracks& tracks, const FrameAnchors& anchors,
                           size_t node_begin, size_t node_end, ceres::LossFunction* loss,
                           CameraState* state, TrajectoryProblem* problem,
                           ceres::ParameterBlockOrdering* ordering) {
  static ceres::SphereManifold<3> sphere_manifold;
  ceres::Problem& p = problem->problem();
  const std::vector<double*> node_blocks = problem->NodeBlocks();
  const std::vector<int> count =
      ObservationsPerTrack(tracks, anchors, node_begin, node_end, *state);
  const double sqrt_info = 1.0 / tracks.bearing_sigma_rad;
  bool loss_used = false;
  for (size_t i = 0; i < tracks.observations.size(); ++i) {
    const TrackObservation& o = tracks.observations[i];
    const long k = anchors.node[o.frame];
    if (!state->observation_active[i] || k < static_cast<long>(node_begin) ||
        k >= static_cast<long>(node_end) || count[o.track] < 2) {
      continue;
    }
    double* l = state->landmarks[o.track].data();
    if (!p.HasParameterBlock(l)) {
      p.AddParameterBlock(l, 3, &sphere_manifold);
      ordering->AddElementToGroup(l, 0);
    }
    p.AddResidualBlock(CameraBearingCost::Create(anchors.anchor[o.frame], o.bearing_camera,
                                                     sqrt_info),
                       loss, node_blocks[k], node_blocks[k + 1], state->q_body_camera.data(),
                       &state->time_offset_s, l);
    loss_used = true;
  }
  return loss_used;
}

namespace {

// The camera solves stop (with the orientation tolerance) only once the time offset moves less
// than this per step [s].
constexpr double kTimeOffsetToleranceS = 1e-4;

}  // namespace
}  // namespace detail

using detail::CameraState;
using detail::FrameAnchors;
using detail::PreparedImu;
using detail::TrajectoryProblem;
using Clock = std::chrono::steady_clock;

bool CameraRigOptions::IsValid(std::string* error) const {
  auto fail = [error](const char* field, double value, const char* rule) {
    std::ostringstream message;
    message << "CameraRigOptions::" << field << " = " << value << ": " << rule;
    *error = message.str();
    return false;
  };
  if (!camera_rotation_prior_rad.allFinite() || !(camera_rotation_prior_rad.norm() < kPi)) {
    return fail("camera_rotation_prior_rad", camera_rotation_prior_rad.norm(),
                "must be finite with an angle below 180 deg");
  }
  if (!(camera_rotation_sigma_rad > 0) || !std::isfinite(camera_rotation_sigma_rad)) {
    return fail("camera_rotation_sigma_rad", camera_rotation_sigma_rad, "must be > 0");
  }
  if (!(time_offset_sigma_s > 0) || !std::isfinite(time_offset_sigma_s)) {
    return fail("time_offset_sigma_s", time_offset_sigma_s, "must be > 0");
  }
  if (initial_camera_rotation_rad &&
      (!initial_camera_rotation_rad->allFinite() || !(initial_camera_rotation_rad->norm() < kPi))) {
    return fail("initial_camera_rotation_rad", initial_camera_rotation_rad->norm(),
                "must be finite with an angle below 180 deg");
  }
  if (!(std::abs(time_offset_prior_s) <= 10.0)) {
    return fail("time_offset_prior_s", time_offset_prior_s, "must be finite, within 10 s");
  }
  if (initial_time_offset_s && !std::isfinite(*initial_time_offset_s)) {
    return fail("initial_time_offset_s", *initial_time_offset_s, "must be finite");
  }
  if (!(robust_loss_sigmas > 0) || !std::isfinite(robust_loss_sigmas)) {
    return fail("robust_loss_sigmas", robust_loss_sigmas, "must be > 0");
  }
  if (!(outlier_sigmas > 0) || !std::isfinite(outlier_sigmas)) {
    return fail("outlier_sigmas", outlier_sigmas, "must be > 0");
  }
  if (relinearisations < 1 || relinearisations > 10) {
    return fail("relinearisations", relinearisations, "must be in [1, 10]");
  }
  if (!(time_offset_convergence_s > 0) || !std::isfinite(time_offset_convergence_s)) {
    return fail("time_offset_convergence_s", time_offset_convergence_s, "must be > 0");
  }
  if (!(refine_initial_trust_region_radius > 0) ||
      !std::isfinite(refine_initial_trust_region_radius)) {
    return fail("refine_initial_trust_region_radius", refine_initial_trust_region_radius,
                "must be > 0");
  }
  if (max_cg_iterations < 1 || max_cg_iterations > 10000) {
    return fail("max_cg_iterations", max_cg_iterations, "must be in [1, 10000]");
  }
  return true;
}

bool EstimateTrajectoryWithCamera(const ImuRecording& imu, const CameraTracks& tracks,
                                  const CameraRigOptions& rig, const EstimatorOptions& options_in,
                                  const EstimatorResult& imu_only, EstimatorResult* result,
                                  CameraSolution* camera, std::string* error,
                                  const ProgressCallback& on_iteration) {
  if (!options_in.IsValid(error) || !rig.IsValid(error)) return false;
  if (options_in.solver.backend != Backend::kCeresLm &&
      options_in.solver.backend != Backend::kCeresDogleg) {
    *error = std::string("camera terms need a Ceres back-end (ceres_lm or ceres_dogleg), not ") +
             BackendName(options_in.solver.backend);
    return false;
  }
  if (options_in.model.cost_model != CostModel::kWeighted) {
    *error = "camera terms need the weighted cost";
    return false;
  }
  if (!detail::CheckImu(imu, error) || !detail::CheckCameraTracks(tracks, error)) return false;
  if (imu_only.trajectory.size() != imu.size()) {
    *error = "the IMU-only result does not belong to this recording";
    return false;
  }
  // The IMU-only solve's gyro error model carries over: a fit its check rejected stays held at
  // the device's here too (the check itself needs the IMU-only fit, so it is not repeated).
  EstimatorOptions options = options_in;
  if (imu_only.gyro_error_model.model == "device" &&
      options.model.gyro_error_check_mean.size() == 9) {
    options.model.gyro_error_prior_mean = options.model.gyro_error_check_mean;
    options.model.gyro_error_prior_sigma.assign(9, 0.0);
  }
  options.model.gyro_error_check_mean.clear();
  const auto start = Clock::now();
  *result = EstimatorResult();
  *camera = CameraSolution();
  result->gyro_error_model = imu_only.gyro_error_model;
  result->backend = BackendName(options.solver.backend);
  result->cost_model = CostModelName(options.model.cost_model);

  // The capture instants become nodes (the camera orientation is then a node's, not the gyro
  // integrated across part of a segment, whose scale errors the vision would otherwise absorb);
  // re-made every round as the time offset moves.
  auto capture_samples = [&imu, &tracks](double time_offset_s) {
    std::vector<size_t> samples;
    const auto& t = imu.timestamp_s;
    for (const double t_frame : tracks.frame_timestamp_s) {
      const double t_capture = t_frame - time_offset_s;
      if (!(t_capture > t.front() && t_capture < t.back())) continue;
      const size_t after = static_cast<size_t>(std::lower_bound(t.begin(), t.end(), t_capture) -
                                               t.begin());
      samples.push_back(after > 0 && t_capture - t[after - 1] < t[after] - t_capture ? after - 1
                                                                                      : after);
    }
    return samples;
  };
  Trajectory body = imu_only.trajectory;  // the current estimate at every sample
  std::vector<Eigen::Vector3d> bias = imu_only.gyro_bias_knots_rad_s;
  Eigen::Matrix<double, 9, 1> theta = imu_only.gyro_error_theta;
  CameraState state;
  Eigen::Map<Eigen::Quaterniond>(state.q_body_camera.data()) =
      Exp<double>(rig.initial_camera_rotation_rad.value_or(rig.camera_rotation_prior_rad));
  state.time_offset_s = rig.StartTimeOffsetS();
  state.landmarks.assign(tracks.num_tracks, {0.0, 0.0, 0.0});
  state.observation_active.assign(tracks.observations.size(), 1);

  result->iteration_costs.clear();
  int iterations = 0;
  std::unique_ptr<PreparedImu> prepared;
  std::vector<Eigen::Quaterniond> q_nodes;
  for (int round = 0; round < rig.relinearisations; ++round) {
    prepared = std::make_unique<PreparedImu>();
    detail::Prepare(imu, options, prepared.get(), capture_samples(state.time_offset_s));
    const ImuRecording& data = *prepared->data;
    const std::vector<NodeSegment>& nodes = prepared->nodes;
    result->gyro_dropouts = prepared->num_dropouts;
    result->blind_intervals_s = prepared->blind_intervals_s;
    result->nodes = nodes.size();
    result->rest_periods = prepared->rests.size();
    result->bias_knot_spacing_s = options.model.bias_knot_spacing_s;
    if (nodes.size() < 2) {
      *error = "camera terms need at least two trajectory nodes";
      return false;
    }
    q_nodes.assign(nodes.size(), Eigen::Quaterniond::Identity());
    for (size_t k = 0; k < nodes.size(); ++k) q_nodes[k] = body.q_world_body[nodes[k].begin];
    bias.resize(prepared->num_knots, bias.empty() ? Eigen::Vector3d::Zero() : bias.back());
    const FrameAnchors anchors = detail::AnchorFrames(data, nodes, bias, GyroErrorMatrix(theta),
                                                      tracks, state.time_offset_s);
    if (round == 0) {
      // Track directions from the IMU-only camera orientations: the mean world ray.
      std::vector<Eigen::Vector3d> sum(tracks.num_tracks, Eigen::Vector3d::Zero());
      const Eigen::Quaterniond q_bc = QuaternionOfBlock(state.q_body_camera);
      for (const TrackObservation& o : tracks.observations) {
        const long k = anchors.node[o.frame];
        if (k < 0) continue;
        const Eigen::Quaterniond q_wc =
            BodyOrientationAt(anchors.anchor[o.frame], q_nodes[k], q_nodes[k + 1]) * q_bc;
        sum[o.track] += q_wc * o.bearing_camera.normalized();
      }
      for (int t = 0; t < tracks.num_tracks; ++t) {
        if (sum[t].norm() > 1e-9) {
          Eigen::Map<Eigen::Vector3d>(state.landmarks[t].data()) = sum[t].normalized();
        }
      }
    }
    const std::vector<int> count =
        detail::ObservationsPerTrack(tracks, anchors, 0, nodes.size(), state);
    TrajectoryProblem problem(options, nodes, prepared->rests, data, prepared->num_knots, q_nodes,
                              /*use_manifold=*/true);
    problem.WarmStart(bias, theta);
    detail::AddCameraRigPriors(rig, &state, &problem);
    detail::LandmarkElimination landmarks;
    landmarks.ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    landmarks.max_cg_iterations = rig.max_cg_iterations;
    ceres::ParameterBlockOrdering* ordering = landmarks.ordering.get();
    ceres::LossFunction* loss = new ceres::CauchyLoss(rig.robust_loss_sigmas);
    if (!detail::AddCameraBearingTerms(tracks, anchors, 0, nodes.size(), loss, &state, &problem,
                               ordering)) {
      delete loss;
      landmarks.ordering.reset();
    } else {
      std::vector<double*> all;
      problem.problem().GetParameterBlocks(&all);
      for (double* block : all) {
        if (!ordering->IsMember(block)) ordering->AddElementToGroup(block, 1);
      }
    }
    EstimatorResult round_result;
    round_result.iteration_costs.push_back(problem.Cost());
    if (round == 0) result->initial_cost = round_result.iteration_costs.front();
    EstimatorOptions round_options = options;
    if (round > 0 || rig.start_near_solution) {
      round_options.solver.initial_trust_region_radius = std::min(
          options.solver.initial_trust_region_radius, rig.refine_initial_trust_region_radius);
    }
    // The orientation-tolerance stop also waits for R_body_camera and the time offset, which
    // move while the nodes hardly do.
    if (!detail::SolveWithCeres(round_options, &problem, &round_result, error, on_iteration,
                                landmarks, {state.q_body_camera.data()},
                                {{&state.time_offset_s, detail::kTimeOffsetToleranceS}})) {
      return false;
    }
    iterations += round_result.iterations;
    result->iteration_costs.insert(result->iteration_costs.end(),
                                   round_result.iteration_costs.begin(),
                                   round_result.iteration_costs.end());
    result->final_cost = round_result.final_cost;
    result->termination = round_result.termination;
    result->hit_iteration_limit = round_result.hit_iteration_limit;
    q_nodes = problem.Nodes();
    bias = problem.bias();
    theta = problem.GyroErrorTheta();
    body = InterpolateSamples(data, nodes, q_nodes, bias, GyroErrorMatrix(theta));
    result->accel_bias_g = problem.AccelError().head<3>();
    result->accel_scale_error = problem.AccelError().tail<3>();
    // Converged when this solve moved the time offset little from where its anchors were made;
    // at least two solves, so that outliers are dropped once.
    const double anchored_offset_s = camera->time_offset_history_s.empty()
                                         ? rig.StartTimeOffsetS()
                                         : camera->time_offset_history_s.back();
    camera->time_offset_history_s.push_back(state.time_offset_s);
    const bool last_round =
        round + 1 == rig.relinearisations ||
        (round > 0 && std::abs(state.time_offset_s - anchored_offset_s) <
                          rig.time_offset_convergence_s);
    if (last_round) {
      // The rig's uncertainty at the solution, with everything else marginalised.
      Eigen::MatrixXd covariance;
      std::string covariance_error;
      if (detail::ComputeBlockCovariance(&problem.problem(),
                                         {state.q_body_camera.data(), &state.time_offset_s},
                                         &covariance, &covariance_error)) {
        camera->camera_rotation_sigma_rad = covariance.diagonal().head<3>().cwiseSqrt();
        camera->time_offset_sigma_s = std::sqrt(covariance(3, 3));
      }
    }

    // Bearing errors at the solution (same anchors: the model just solved); outliers leave.
    const Eigen::Quaterniond q_bc = QuaternionOfBlock(state.q_body_camera);
    double sum_sq = 0.0;
    size_t used = 0, rejected = 0, tracks_used = 0;
    for (int t = 0; t < tracks.num_tracks; ++t) tracks_used += count[t] >= 2 ? 1 : 0;
    for (size_t i = 0; i < tracks.observations.size(); ++i) {
      const TrackObservation& o = tracks.observations[i];
      const long k = anchors.node[o.frame];
      if (!state.observation_active[i] || k < 0 || count[o.track] < 2) continue;
      // The residual as the solve saw it, shift included.
      const CameraFrameAnchor& a = anchors.anchor[o.frame];
      const double shift_s = state.time_offset_s - a.dt0_s;
      CameraFrameAnchor shifted = a;
      shifted.fraction = a.fraction - shift_s / a.duration_s;
      const Eigen::Quaterniond q_wb = BodyOrientationAt(shifted, q_nodes[k], q_nodes[k + 1]) *
                                      Exp<double>(-shift_s * a.rate_body_rad_s);
      const Eigen::Vector3d l = Eigen::Map<const Eigen::Vector3d>(state.landmarks[o.track].data());
      const Eigen::Vector3d predicted = ((q_wb * q_bc).conjugate() * l).normalized();
      const double angle_rad =
          std::atan2(predicted.cross(o.bearing_camera.normalized()).norm(),
                     predicted.dot(o.bearing_camera.normalized()));
      if (!last_round && angle_rad > rig.outlier_sigmas * tracks.bearing_sigma_rad) {
        state.observation_active[i] = 0;
        ++rejected;
        continue;
      }
      sum_sq += angle_rad * angle_rad;
      ++used;
    }
    camera->observations_rejected += rejected;
    camera->observations_used = used;
    camera->tracks_used = tracks_used;
    camera->bearing_rms_rad = used > 0 ? std::sqrt(sum_sq / static_cast<double>(used)) : 0.0;
    if (last_round) break;
  }
  result->iterations = iterations;

  const Eigen::Matrix3d m = GyroErrorMatrix(theta);
  result->gyro_bias_knots_rad_s = bias;
  result->gyro_error_matrix = m;
  result->gyro_error_theta = theta;
  const ImuRecording& data = *prepared->data;
  const std::vector<NodeSegment>& nodes = prepared->nodes;
  result->trajectory = body;

  camera->q_body_camera = QuaternionOfBlock(state.q_body_camera);
  camera->time_offset_s = state.time_offset_s;
  const FrameAnchors anchors =
      detail::AnchorFrames(data, nodes, bias, m, tracks, state.time_offset_s);
  for (size_t j = 0; j < tracks.frame_timestamp_s.size(); ++j) {
    const long k = anchors.node[j];
    if (k < 0) {
      camera->frames_outside_imu.push_back(static_cast<int>(j));
      continue;
    }
    camera->frames_used.push_back(static_cast<int>(j));
    camera->camera_trajectory.timestamp_s.push_back(tracks.frame_timestamp_s[j]);
    camera->camera_trajectory.q_world_body.push_back(
        BodyOrientationAt(anchors.anchor[j], q_nodes[k], q_nodes[k + 1]) * camera->q_body_camera);
  }
  result->solve_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  return true;
}

}  // namespace orientrack
