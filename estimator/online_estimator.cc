#include "estimator/online_estimator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include <ceres/ceres.h>

#include "core/calibration.h"
#include "core/quaternion.h"
#include "core/units.h"
#include "estimator/preintegration.h"
#include "estimator/trajectory_problem.h"
#include "manifold/so3_manifold.h"
#include "residuals/diagonal_prior_residual.h"
#include "residuals/marginal_prior_residual.h"

namespace orientrack {
namespace {

using Clock = std::chrono::steady_clock;
using detail::AddBiasRandomWalk;
using detail::AddDirectionTerm;
using detail::AddHeadingGauge;
using detail::AddMotionTerm;
using detail::AddPrior3;
using detail::AddVelocityTerm;
using detail::EstimatorProblemOptions;
using detail::MotionSqrtInfo;
using detail::VelocityChangeSqrtInfo;
using detail::VelocityPriorSqrtInfo;

// Update times are kept as a histogram (memory constant in the log's length): log-spaced bins
// from 1 us to 10 s, 100 per decade.
constexpr int kBinsPerDecade = 100;
constexpr int kNumBins = 7 * kBinsPerDecade;
constexpr double kFirstBinMs = 1e-3;
// After a gap the new node's tilt is turned towards the accelerometer's by duration / this [s] (at
// most fully): the batch's start rule (estimator/trajectory_problem.cc, InitialNodes).
constexpr double kGapTiltTimeConstantS = 10.0;

struct Sample {
  double t_s = 0.0;
  Eigen::Vector3d gyro_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_g = Eigen::Vector3d::Zero();
};

struct Node {
  size_t sample = 0;  // global sample index
  int knot = 0;
  bool complete = false;  // segment to the next node preintegrated
  bool at_rest = false;
  NodeSegment segment;    // begin / end unused: see `sample`
  std::array<double, 4> q = {0, 0, 0, 1};  // xyzw, world <- body
  Eigen::Vector3d v = Eigen::Vector3d::Zero();  // body frame [m/s]
};

struct Knot {
  int index = 0;
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
};

struct Rest {
  size_t begin = 0;  // global samples [begin, end)
  size_t end = 0;
  double t_begin_s = 0.0;
  double t_last_s = 0.0;
  Eigen::Vector3d gyro_sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_first_g = Eigen::Vector3d::Zero();
  bool counted = false;  // in stats().rests
};

struct FrozenRun {
  size_t begin = 0;  // global samples [begin, end)
  size_t end = 0;
  double t_begin_s = 0.0;
  Eigen::Vector3d rate = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_min = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_max = Eigen::Vector3d::Zero();
  size_t next_check_end = 0;  // the mismatch is tested again once `end` reaches this
  bool declared = false;      // a dropout
};

struct Prior {
  std::vector<double*> blocks;
  std::vector<MarginalPriorResidual::Block> linearisation;
  Eigen::MatrixXd sqrt_information;
  Eigen::VectorXd offset;
};


// The normal equations 1/2 |r|^2 ~ 1/2 dx^T H dx + g^T dx + cost of residual blocks over an
// ordered list of parameter blocks (tangent coordinates: each manifold's PlusJacobian applied;
// blocks not listed are held), evaluated through the blocks' own cost functions. A window
// update is small (tens of blocks): going through ceres::Solve or Problem::Evaluate built a
// program each time and cost twice the solve itself (bench/online_bench).
struct NormalEquations {
  Eigen::MatrixXd h;
  Eigen::VectorXd g;
  double cost = 0.0;
};

class Linearisation {
 public:
  // The terms and the blocks (in this order) of the next Evaluate calls; the problem must not
  // change in between.
  void Prepare(const ceres::Problem& problem, const std::vector<ceres::ResidualBlockId>& terms,
               const std::vector<double*>& blocks) {
    std::map<const double*, int> offsets;
    n_ = 0;
    for (double* block : blocks) {
      offsets[block] = n_;
      n_ += problem.ParameterBlockTangentSize(block);
    }
    terms_.resize(terms.size());
    for (size_t t = 0; t < terms.size(); ++t) {
      Term& term = terms_[t];
      term.cost = problem.GetCostFunctionForResidualBlock(terms[t]);
      term.parameters.clear();
      problem.GetParameterBlocksForResidualBlock(terms[t], &term.parameters);
      const size_t k = term.parameters.size();
      term.offset.assign(k, -1);
      term.manifold.assign(k, nullptr);
      term.jacobians.resize(k);
      term.pointers.assign(k, nullptr);
      for (size_t b = 0; b < k; ++b) {
        auto found = offsets.find(term.parameters[b]);
        if (found == offsets.end()) continue;
        term.offset[b] = found->second;
        term.manifold[b] = problem.GetManifold(term.parameters[b]);
        term.jacobians[b].resize(static_cast<size_t>(term.cost->num_residuals()) *
                                 term.cost->parameter_block_sizes()[b]);
        term.pointers[b] = term.jacobians[b].data();
      }
    }
  }

  // At the blocks' current values. False when a cost function fails or gives a non-finite value.
  bool Evaluate(bool with_jacobians, NormalEquations* out) {
    if (with_jacobians) {
      out->h.setZero(n_, n_);
      out->g.setZero(n_);
    }
    out->cost = 0.0;
    for (Term& term : terms_) {
      const int m = term.cost->num_residuals();
      residuals_.resize(m);
      if (!term.cost->Evaluate(term.parameters.data(), residuals_.data(),
                               with_jacobians ? term.pointers.data() : nullptr)) {
        return false;
      }
      const Eigen::Map<const Eigen::VectorXd> r(residuals_.data(), m);
      if (!r.allFinite()) return false;
      out->cost += 0.5 * r.squaredNorm();
      if (!with_jacobians) continue;
      const std::vector<int32_t>& sizes = term.cost->parameter_block_sizes();
      const size_t k = term.parameters.size();
      tangent_.resize(k);
      for (size_t b = 0; b < k; ++b) {
        if (term.offset[b] < 0) continue;
        const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic,
                                             Eigen::RowMajor>>
            ambient(term.jacobians[b].data(), m, sizes[b]);
        if (term.manifold[b] == nullptr) {
          tangent_[b] = ambient;
        } else {
          plus_.resize(term.manifold[b]->AmbientSize(), term.manifold[b]->TangentSize());
          term.manifold[b]->PlusJacobian(term.parameters[b], plus_.data());
          tangent_[b].noalias() = ambient * plus_;
        }
        if (!tangent_[b].allFinite()) return false;
      }
      for (size_t a = 0; a < k; ++a) {
        if (term.offset[a] < 0) continue;
        const Eigen::Index ta = tangent_[a].cols();
        out->g.segment(term.offset[a], ta).noalias() += tangent_[a].transpose() * r;
        for (size_t b = a; b < k; ++b) {
          if (term.offset[b] < 0) continue;
          // Diagonal blocks at half weight: the matrix is made symmetric as U + U^T below.
          out->h.block(term.offset[a], term.offset[b], ta, tangent_[b].cols()).noalias() +=
              (b == a ? 0.5 : 1.0) * tangent_[a].transpose() * tangent_[b];
        }
      }
    }
    if (with_jacobians) {
      // Each term added its blocks (a, b >= a) in its own parameter order, so either triangle
      // may hold a part: U + U^T is the symmetric whole.
      const Eigen::MatrixXd upper = out->h;
      out->h = upper + upper.transpose();
    }
    return true;
  }

 private:
  struct Term {
    const ceres::CostFunction* cost = nullptr;
    std::vector<double*> parameters;
    std::vector<int> offset;  // tangent offset of each parameter block; -1: held
    std::vector<const ceres::Manifold*> manifold;
    std::vector<std::vector<double>> jacobians;
    std::vector<double*> pointers;
  };
  int n_ = 0;
  std::vector<Term> terms_;
  std::vector<double> residuals_;
  std::vector<Eigen::MatrixXd> tangent_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> plus_;
};

}  // namespace

bool OnlineOptions::IsValid(std::string* error) const {
  std::ostringstream message;
  if (!(lag_s >= 0.0) || !std::isfinite(lag_s)) {
    message << "OnlineOptions::lag_s = " << lag_s << ": must be >= 0";
  } else if (!(window_s > 0.0) || !std::isfinite(window_s)) {
    message << "OnlineOptions::window_s = " << window_s << ": must be > 0";
  } else if (nodes_per_update < 0 || nodes_per_update > 100) {
    message << "OnlineOptions::nodes_per_update = " << nodes_per_update
            << ": must be in [0, 100] (0: automatic)";
  } else if (max_iterations < 1 || max_iterations > 100) {
    message << "OnlineOptions::max_iterations = " << max_iterations << ": must be in [1, 100]";
  } else {
    return true;
  }
  *error = message.str();
  return false;
}

OnlineOptions OnlineOptions::ForSensor(const std::string& sensor_name) {
  OnlineOptions options;
  options.window_s = sensor_name == "ece276a" ? 2.0 : 0.6;
  return options;
}

struct OnlineEstimator::Impl {
  Impl(const EstimatorOptions& options_in, const OnlineOptions& online_in)
      : options(options_in), online(online_in), histogram(kNumBins, 0) {
    const ModelOptions& model = options.model;
    if (model.gyro_error_check_mean.size() == 9) {
      theta = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(model.gyro_error_check_mean.data());
    } else if (model.gyro_error_prior_mean.size() == 9) {
      theta = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(model.gyro_error_prior_mean.data());
    }
    if (model.accel_error_prior_mean.size() == 6) {
      accel_errors =
          Eigen::Map<const Eigen::Matrix<double, 6, 1>>(model.accel_error_prior_mean.data());
    }
    gyro_error_matrix = orientrack::GyroErrorMatrix(theta);
    theta_mean = theta;
    if (online.estimate_gyro_errors) {
      theta_sigma << Eigen::Vector3d::Constant(model.gyro_scale_prior_sigma),
          Eigen::Vector3d::Constant(model.gyro_misalignment_prior_sigma_rad),
          Eigen::Vector3d::Constant(model.gyro_rotation_prior_sigma_rad);
      std::vector<int> held;
      for (int k = 0; k < 9; ++k) {
        if (!(theta_sigma[k] > 0)) held.push_back(k);
      }
      if (held.size() < 9) {
        theta_manifold = std::make_unique<ceres::SubsetManifold>(9, held);
      }
    }
    velocity_model = model.accel_model == AccelModel::kVelocity;
  }

  bool Check(std::string* error) {
    if (checked) return true;
    if (!options.IsValid(error) || !online.IsValid(error)) return false;
    if (options.solver.backend != Backend::kCeresLm &&
        options.solver.backend != Backend::kCeresDogleg) {
      *error = std::string("the online estimator needs a Ceres back-end, not ") +
               BackendName(options.solver.backend);
      return false;
    }
    if (options.model.cost_model != CostModel::kWeighted) {
      *error = "the online estimator needs the weighted cost";
      return false;
    }
    checked = true;
    return true;
  }

  const Sample& SampleAt(size_t global) const { return samples[global - first_sample]; }

  bool Add(double t_s, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel,
           const std::string& source, Trajectory* rows, std::string* error) {
    const std::string name = source.empty() ? std::string("IMU stream") : source;
    if (failed) {
      *error = name + ": the online estimator stopped at an earlier error";
      return false;
    }
    if (finished) {
      *error = name + ": sample after the end of input";
      return false;
    }
    if (!Check(error)) {
      failed = true;
      return false;
    }
    const size_t input_index = input_samples++;
    if (!std::isfinite(t_s) || !gyro.allFinite() || !accel.allFinite()) {
      std::ostringstream message;
      message << name << ": sample " << input_index << " is not finite";
      *error = message.str();
      failed = true;
      return false;
    }
    // Beyond any sensor's range (core/calibration.h): a corrupt sample, or other units; the
    // solver cannot take it.
    Eigen::Index gyro_axis = 0, accel_axis = 0;
    const double rate = gyro.cwiseAbs().maxCoeff(&gyro_axis);
    const double force = accel.cwiseAbs().maxCoeff(&accel_axis);
    if (rate > kMaxPlausibleGyroRadS || force > kMaxPlausibleAccelG) {
      std::ostringstream message;
      message << name << ": sample " << input_index << ": ";
      if (rate > kMaxPlausibleGyroRadS) {
        message << 'g' << "xyz"[gyro_axis] << " " << gyro[gyro_axis]
                << " rad/s is beyond any gyro's range (" << kMaxPlausibleGyroRadS
                << " rad/s; gyro in deg/s?)";
      } else {
        message << 'a' << "xyz"[accel_axis] << " " << accel[accel_axis] * kStandardGravityMS2
                << " m/s^2 is beyond any accelerometer's range ("
                << kMaxPlausibleAccelG * kStandardGravityMS2 << " m/s^2)";
      }
      *error = message.str();
      failed = true;
      return false;
    }
    if (have_sample) {
      if (t_s == last_t_s) {
        ++stats.duplicates_dropped;
        return true;
      }
      if (t_s < last_t_s) {
        std::ostringstream message;
        message.precision(6);
        message << std::fixed << name << ": time goes backwards at sample " << input_index << " ("
                << t_s - t0_s << " s after " << last_t_s - t0_s << " s)";
        *error = message.str();
        failed = true;
        return false;
      }
      if (t_s - last_t_s > kMaxSampleIntervalS) {
        *error = name + ": " + SampleIntervalTooLong(input_index, t_s - last_t_s);
        failed = true;
        return false;
      }
    }
    const auto start = Clock::now();
    const double previous_t_s = last_t_s;
    if (!have_sample) t0_s = t_s;
    have_sample = true;
    last_t_s = t_s;
    samples.push_back({t_s, gyro, accel});
    const size_t i = stats.samples++;
    UpdateDropout(i);
    UpdateRest(i);
    bool solve = false;
    if (nodes.empty()) {
      Node node;
      node.sample = i;
      Eigen::Map<Eigen::Quaterniond>(node.q.data()) = TiltFromAccelerometer(accel);
      nodes.push_back(node);
      ++stats.nodes;
      knots.push_back(Knot());
      ++stats.knots;
      gauge_reference = TiltFromAccelerometer(accel);
      ResetPropagation();
    } else {
      const double dt_s = t_s - previous_t_s;
      // A gap ends the segment across it and starts a node (MakeNodeSegments' rule).
      const bool gap = dt_s > options.model.max_gap_s;
      if (gap || t_s - SampleAt(nodes.back().sample).t_s >=
                     options.model.node_spacing_s - 0.5 * dt_s) {
        AddNode(i, gap);
        solve = ++nodes_since_update >= online.NodesPerUpdate();
      }
    }
    bool ok = true;
    if (solve) {
      nodes_since_update = 0;
      ok = Update(error);
    }
    if (ok) {
      Propagate(i);
      EmitRows(/*all=*/false, rows);
    } else {
      failed = true;
    }
    stats.solve_time_s += std::chrono::duration<double>(Clock::now() - start).count();
    return ok;
  }

  // The gyro dropout detector of DetectGyroDropouts run forward: a run of readings within
  // gyro_dropout_tolerance_rad_s of its first, at a rate of at least gyro_dropout_min_rate_rad_s,
  // while the accelerometer moves and disagrees with the frozen rate, becomes a dropout once it
  // lasts gyro_dropout_min_s: its readings (those still held, and the rest of the run as it
  // comes) are replaced by zero and the segments over it get the gap treatment, as in the batch.
  void UpdateDropout(size_t i) {
    const ModelOptions& model = options.model;
    if (!model.detect_gyro_dropouts) return;
    Sample& s = samples.back();
    if (frozen && (s.gyro_rad_s - frozen->rate).cwiseAbs().maxCoeff() <=
                      model.gyro_dropout_tolerance_rad_s) {
      frozen->accel_min = frozen->accel_min.cwiseMin(s.accel_g);
      frozen->accel_max = frozen->accel_max.cwiseMax(s.accel_g);
      frozen->end = i + 1;
      if (frozen->declared) {
        s.gyro_rad_s.setZero();
        return;
      }
      const double duration_s = s.t_s - frozen->t_begin_s;
      if (duration_s < model.gyro_dropout_min_s ||
          frozen->rate.norm() < model.gyro_dropout_min_rate_rad_s ||
          (frozen->accel_max - frozen->accel_min).maxCoeff() <= model.gyro_dropout_accel_g ||
          frozen->begin < first_sample || frozen->end < frozen->next_check_end) {
        return;
      }
      // The mismatch test reads the whole run: repeated as the run grows by a fiftieth, so a long
      // steady rotation costs linear time, not quadratic.
      frozen->next_check_end = frozen->end + std::max<size_t>(1, (frozen->end - frozen->begin) / 50);
      const ImuRecording samples_of_run = RecordingOf(frozen->begin, i);
      if (!GyroContradictsAccelerometer(samples_of_run, 0, samples_of_run.size(),
                                        model.gyro_dropout_mismatch_rad)) {
        return;
      }
      frozen->declared = true;
      ++stats.gyro_dropouts;
      for (size_t k = frozen->begin; k <= i; ++k) samples[k - first_sample].gyro_rad_s.setZero();
      for (size_t k = 0; k + 1 < nodes.size(); ++k) {
        Node& node = nodes[k];
        if (nodes[k + 1].sample <= frozen->begin) continue;
        if (node.sample >= frozen->begin) node.segment.in_gyro_dropout = true;
        PreintegrateSegment(&node, nodes[k + 1].sample);
      }
      if (nodes.back().sample >= frozen->begin) nodes.back().segment.in_gyro_dropout = true;
      return;
    }
    frozen = FrozenRun();
    frozen->begin = i;
    frozen->end = i + 1;
    frozen->t_begin_s = s.t_s;
    frozen->rate = s.gyro_rad_s;
    frozen->accel_min = frozen->accel_max = s.accel_g;
  }

  // The rest detector of DetectRestPeriods run forward: a run of samples whose gyro stays
  // small and whose accelerometer stays near the run's mean; a rest once it lasts
  // rest_min_duration_s.
  void UpdateRest(size_t i) {
    const ModelOptions& model = options.model;
    if (!model.use_rest_periods) return;
    const Sample& s = SampleAt(i);
    const bool gap = i > 0 && run && s.t_s - run->t_last_s > model.max_gap_s;
    bool still = s.gyro_rad_s.cwiseAbs().maxCoeff() <= model.rest_max_gyro_rad_s;
    if (still && run && !gap) {
      const size_t count = run->end - run->begin;
      const Eigen::Vector3d reference =
          count >= 8 ? Eigen::Vector3d(run->accel_sum / static_cast<double>(count))
                     : run->accel_first_g;
      still = (s.accel_g - reference).cwiseAbs().maxCoeff() <= model.rest_max_accel_g;
    }
    if (!still || gap) EndRun();
    if (!still) return;
    if (!run) {
      run = Rest();
      run->begin = i;
      run->t_begin_s = s.t_s;
      run->accel_first_g = s.accel_g;
    }
    run->end = i + 1;
    run->t_last_s = s.t_s;
    run->gyro_sum += s.gyro_rad_s;
    run->accel_sum += s.accel_g;
    if (IsRest(*run) && !run->counted) {
      run->counted = true;
      ++stats.rests;
    }
  }

  bool IsRest(const Rest& rest) const {
    return rest.end > rest.begin + 1 &&
           rest.t_last_s - rest.t_begin_s >= options.model.rest_min_duration_s;
  }

  static double MiddleS(const Rest& rest) { return 0.5 * (rest.t_begin_s + rest.t_last_s); }

  void EndRun() {
    if (run && IsRest(*run)) rests.push_back(*run);
    run.reset();
  }

  int KnotOfTime(double t_s) const {
    const double knot_s = options.model.bias_knot_spacing_s;
    // Clamped where an int ends (Add refuses jumps of over kMaxSampleIntervalS, not a long log).
    return knot_s > 0 ? static_cast<int>(std::min((t_s - t0_s) / knot_s, 1e9)) : 0;
  }

  // Global samples [begin, last] as a recording, for the batch's functions.
  ImuRecording RecordingOf(size_t begin, size_t last) const {
    ImuRecording recording;
    for (size_t s = begin; s <= last; ++s) {
      const Sample& sample = SampleAt(s);
      recording.timestamp_s.push_back(sample.t_s);
      recording.gyro_rad_s.push_back(sample.gyro_rad_s);
      recording.accel_g.push_back(sample.accel_g);
    }
    return recording;
  }

  // The two-node segment list of global samples [begin, end] (a node at each end).
  static std::vector<NodeSegment> SegmentOf(size_t begin, size_t end) {
    std::vector<NodeSegment> two(2);
    two[0].end = end - begin;
    two[1].begin = two[1].end = two[0].end;
    return two;
  }

  // The node's segment to global sample `end` (the next node's sample) preintegrated, with the
  // bias linearised at zero as in the batch.
  void PreintegrateSegment(Node* node, size_t end) {
    const ImuRecording segment = RecordingOf(node->sample, end);
    std::vector<NodeSegment> two = SegmentOf(node->sample, end);
    Preintegrate(segment, options.model, {Eigen::Vector3d::Zero()}, &two);
    const bool in_dropout = node->segment.in_gyro_dropout;
    node->segment = two[0];
    node->segment.in_gyro_dropout = in_dropout;
    node->complete = true;
  }

  // Closes the newest node's segment at global sample j and starts a node there, predicted
  // from the previous one with the gyro; after a gap (`after_gap`) its tilt is turned towards
  // the accelerometer's as the batch's start does (InitialNodes: gain duration / 10 s, at most
  // 1), for the gyro says nothing of the turn across the gap.
  void AddNode(size_t j, bool after_gap = false) {
    Node& previous = nodes.back();
    PreintegrateSegment(&previous, j);
    Node next;
    next.sample = j;
    next.segment.in_gyro_dropout = frozen && frozen->declared && j >= frozen->begin;
    next.knot = std::max(nodes.back().knot, KnotOfTime(SampleAt(j).t_s));
    // One knot per node's interval: the knots a gap spans without a node are left out (the walk
    // term across them is one, over their intervals), so a long gap costs one knot.
    if (knots.back().index < next.knot) {
      Knot knot;
      knot.index = next.knot;
      knot.bias = knots.back().bias;
      knots.push_back(knot);
      ++stats.knots;
    }
    const Eigen::Vector3d& bias = KnotBias(previous.knot);
    const NodeSegment& seg = previous.segment;
    const Eigen::Quaterniond q_previous = QuaternionOfBlock(previous.q);
    Eigen::Quaterniond q_next =
        (q_previous * seg.delta_q * Exp<double>(Eigen::Vector3d(seg.j_bias * bias))).normalized();
    const Eigen::Vector3d& accel = SampleAt(j).accel_g;
    if (after_gap && accel.norm() > 1e-6) {
      // Turned in the body frame so that the predicted up (q_next^-1 z) moves onto the
      // accelerometer's, by `gain` of the way.
      const double gain = std::min(1.0, seg.duration_s / kGapTiltTimeConstantS);
      const Eigen::Vector3d up_predicted = q_next.conjugate() * Eigen::Vector3d::UnitZ();
      const Eigen::Quaterniond turn = Eigen::Quaterniond::FromTwoVectors(accel, up_predicted);
      q_next = (q_next * Eigen::Quaterniond::Identity().slerp(gain, turn)).normalized();
      // The motion term across the gap (relaxed: GyroBlindIntervalS) predicts that turn, not
      // the gyro's: until the accelerometer has spoken in the new segments it is the only term
      // on the new node, and the gyro's prediction across an hour's gap is the tilt before it.
      previous.segment.delta_q =
          (q_previous.conjugate() * q_next * Exp<double>(Eigen::Vector3d(-seg.j_bias * bias)))
              .normalized();
    }
    Eigen::Map<Eigen::Quaterniond>(next.q.data()) = q_next;
    const Eigen::Vector3d v_world =
        q_previous * (previous.v + seg.delta_v_imu_m_s) -
        Eigen::Vector3d(0.0, 0.0, kStandardGravityMS2 * seg.duration_s);
    // Across a gap the accelerometer was not summed (its one sample stands for a median
    // interval): the velocity is not predicted through it.
    next.v = after_gap ? Eigen::Vector3d::Zero() : Eigen::Vector3d(q_next.conjugate() * v_world);
    nodes.push_back(next);
    ++stats.nodes;
  }

  // The knot in effect at `index`: the last one at or before it (knots are in index order).
  Eigen::Vector3d& KnotBias(int index) {
    auto after = std::upper_bound(knots.begin(), knots.end(), index,
                                  [](int i, const Knot& knot) { return i < knot.index; });
    return (after == knots.begin() ? *after : *std::prev(after)).bias;
  }

  // The node's bias knot's block.
  double* KnotBlock(int index) { return KnotBias(index).data(); }

  // The window's problem: every term of the nodes, knots and rests it holds, the heading
  // gauge and bias prior while the first node and knot are in it, the marginal prior.
  void BuildProblem(ceres::Problem* problem) {
    const ModelOptions& model = options.model;
    if (EstimatingTheta()) {
      // The log's gyro errors estimated in the window, around the device's with the preset's
      // group priors; carried by the marginal prior as the window slides.
      problem->AddParameterBlock(theta.data(), 9, theta_manifold.get());
      Eigen::Matrix<double, 9, 1> sqrt_info = Eigen::Matrix<double, 9, 1>::Zero();
      for (int k = 0; k < 9; ++k) {
        if (theta_sigma[k] > 0) sqrt_info[k] = 1.0 / theta_sigma[k];
      }
      problem->AddResidualBlock(DiagonalPriorResidual<9>::Create(theta_mean, sqrt_info), nullptr,
                                theta.data());
    } else {
      problem->AddParameterBlock(theta.data(), 9);
      problem->SetParameterBlockConstant(theta.data());
    }
    if (velocity_model) {
      problem->AddParameterBlock(accel_errors.data(), 6);
      problem->SetParameterBlockConstant(accel_errors.data());
    }
    for (Node& node : nodes) {
      problem->AddParameterBlock(node.q.data(), 4, &manifold);
      if (velocity_model) problem->AddParameterBlock(node.v.data(), 3);
    }
    for (Knot& knot : knots) {
      problem->AddParameterBlock(knot.bias.data(), 3);
      if (!model.estimate_gyro_bias) problem->SetParameterBlockConstant(knot.bias.data());
    }
    const bool analytic = options.solver.analytic_jacobians;
    for (size_t k = 0; k + 1 < nodes.size(); ++k) {
      Node& node = nodes[k];
      Node& next = nodes[k + 1];
      const NodeSegment& seg = node.segment;
      AddMotionTerm(problem, seg, MotionSqrtInfo(model, seg), analytic, node.q.data(),
                    next.q.data(), KnotBlock(node.knot), theta.data());
      if (velocity_model) {
        AddVelocityTerm(problem, seg, VelocityChangeSqrtInfo(model, seg), analytic, node.q.data(),
                        next.q.data(), node.v.data(), next.v.data(), accel_errors.data());
      } else if (seg.accel_weight_s > 0) {
        AddDirectionTerm(problem, seg, std::sqrt(seg.accel_weight_s) / model.accel_noise_rad_sqrt_s,
                         node.q.data());
      }
    }
    if (velocity_model) {
      for (size_t k = 0; k < nodes.size(); ++k) {
        double duration_s = model.node_spacing_s;
        if (nodes[k].complete) {
          duration_s = nodes[k].segment.duration_s;
        } else if (k > 0) {
          duration_s = nodes[k - 1].segment.duration_s;
        }
        AddPrior3(problem, Eigen::Vector3d::Zero(),
                  VelocityPriorSqrtInfo(model, nodes[k].at_rest, duration_s), nodes[k].v.data());
      }
    }
    if (model.estimate_gyro_bias) {
      if (knots.front().index == 0 && !bias_prior_folded) {
        AddPrior3(problem, Eigen::Vector3d::Zero(), 1.0 / model.bias_prior_sigma_rad_s,
                  knots.front().bias.data());
      }
      for (size_t j = 0; j + 1 < knots.size(); ++j) {
        AddBiasRandomWalk(problem, model, knots[j].bias.data(), knots[j + 1].bias.data(),
                          knots[j + 1].index - knots[j].index);
      }
      auto add_rest = [&](const Rest& rest) {
        const int knot = std::clamp(KnotOfTime(MiddleS(rest)), knots.front().index,
                                    knots.back().index);
        AddPrior3(problem, rest.gyro_sum / static_cast<double>(rest.end - rest.begin),
                  1.0 / model.rest_bias_sigma_rad_s, KnotBlock(knot));
      };
      for (const Rest& rest : rests) add_rest(rest);
      if (run && IsRest(*run)) add_rest(*run);
    }
    if (nodes.front().sample == 0 && !gauge_folded) {
      AddHeadingGauge(problem, gauge_reference, nodes.front().q.data());
    }
    if (prior) {
      problem->AddResidualBlock(MarginalPriorResidual::Create(prior->linearisation,
                                                             prior->sqrt_information,
                                                             prior->offset),
                               nullptr, prior->blocks);
    }
  }

  bool Update(std::string* error) {
    const auto start = Clock::now();
    for (Node& node : nodes) {
      node.at_rest = false;
      for (const Rest& rest : rests) {
        node.at_rest |= node.sample >= rest.begin && node.sample < rest.end;
      }
      if (run && IsRest(*run)) node.at_rest |= node.sample >= run->begin;
    }
    ceres::Problem problem(EstimatorProblemOptions());
    BuildProblem(&problem);
    if (!Solve(problem, error)) return false;
    // A rejected fit changes theta and the prior: the solved problem no longer describes them.
    const bool rejected = EstimatingTheta() && CheckGyroErrors();
    for (Node& node : nodes) {
      Eigen::Map<Eigen::Quaterniond>(node.q.data()).normalize();
    }
    ++stats.updates;
    for (bool first = !rejected; CanMarginalise(); first = false) {
      if (first) {
        if (!Marginalise(&problem, error)) return false;
        continue;
      }
      // The solved problem still holds the terms just folded: build it anew.
      ceres::Problem next(EstimatorProblemOptions());
      BuildProblem(&next);
      if (!Marginalise(&next, error)) return false;
    }
    if (EstimatingTheta()) gyro_error_matrix = orientrack::GyroErrorMatrix(theta);
    forward_cache.clear();
    ResetPropagation();
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    const int bin = static_cast<int>(std::floor(std::log10(std::max(ms, kFirstBinMs) / kFirstBinMs) *
                                                kBinsPerDecade));
    ++histogram[std::clamp(bin, 0, kNumBins - 1)];
    return true;
  }

  // Levenberg-Marquardt from the last solution, max_iterations steps near Gauss-Newton (the
  // batch's initial trust region: damping diag(H) / 1e8); a step that raises the cost is undone.
  bool Solve(const ceres::Problem& problem, std::string* error) {
    std::vector<ceres::ResidualBlockId> terms;
    problem.GetResidualBlocks(&terms);
    std::vector<double*> blocks;
    problem.GetParameterBlocks(&blocks);
    blocks.erase(std::remove_if(blocks.begin(), blocks.end(),
                                [&](double* block) { return problem.IsParameterBlockConstant(block); }),
                 blocks.end());
    NormalEquations& at_x = last_normal_equations;
    NormalEquations at_candidate;
    std::vector<double> saved;
    linearisation.Prepare(problem, terms, blocks);
    theta_offset = -1;
    int tangent = 0;
    for (double* block : blocks) {
      if (block == theta.data()) theta_offset = tangent;
      tangent += problem.ParameterBlockTangentSize(block);
    }
    for (int iteration = 0; iteration < online.max_iterations; ++iteration) {
      if (!linearisation.Evaluate(/*with_jacobians=*/true, &at_x)) {
        *error = "online window: a term could not be evaluated";
        return false;
      }
      // Dense: a window holds tens of blocks (a sparse factorisation's analysis cost more).
      Eigen::MatrixXd damped = at_x.h;
      damped.diagonal() += at_x.h.diagonal() * 1e-8 + Eigen::VectorXd::Constant(at_x.h.rows(), 1e-12);
      const Eigen::VectorXd dx = -damped.llt().solve(at_x.g);
      if (!dx.allFinite()) break;
      saved.clear();
      int offset = 0;
      for (double* block : blocks) {
        const int size = problem.ParameterBlockSize(block);
        saved.insert(saved.end(), block, block + size);
        std::vector<double> moved(size);
        const ceres::Manifold* manifold = problem.GetManifold(block);
        if (manifold != nullptr) {
          manifold->Plus(block, dx.data() + offset, moved.data());
        } else {
          for (int k = 0; k < size; ++k) moved[k] = block[k] + dx[offset + k];
        }
        std::copy(moved.begin(), moved.end(), block);
        offset += problem.ParameterBlockTangentSize(block);
      }
      if (!linearisation.Evaluate(/*with_jacobians=*/false, &at_candidate) ||
          !(at_candidate.cost <= at_x.cost)) {
        size_t k = 0;
        for (double* block : blocks) {
          const int size = problem.ParameterBlockSize(block);
          std::copy(saved.begin() + k, saved.begin() + k + size, block);
          k += size;
        }
        break;
      }
    }
    return true;
  }

  // The batch's check of a fitted gyro error model (ModelOptions::gyro_error_check_mean and
  // _chi2), run after each window solve: the fit's distance from the device's in its posterior
  // covariance (the window's normal equations, which hold the marginal prior: everything seen
  // so far). Above the threshold the log's data pull theta further than they can support (on
  // BROAD trial 15 linear acceleration read as gyro error): theta is held at the device's from
  // here on, the marginal prior conditioned on it.
  // True when it rejected the fit.
  bool CheckGyroErrors() {
    const ModelOptions& model = options.model;
    if (model.gyro_error_check_mean.size() != 9 || !(model.gyro_error_check_chi2 > 0) ||
        theta_offset < 0) {
      return false;
    }
    std::vector<int> free;
    for (int k = 0; k < 9; ++k) {
      if (theta_sigma[k] > 0) free.push_back(k);
    }
    const int m = static_cast<int>(free.size());
    const Eigen::MatrixXd& h = last_normal_equations.h;
    const Eigen::LLT<Eigen::MatrixXd> llt(h);
    if (llt.info() != Eigen::Success) return false;
    Eigen::MatrixXd unit = Eigen::MatrixXd::Zero(h.rows(), m);
    for (int a = 0; a < m; ++a) unit(theta_offset + a, a) = 1.0;
    const Eigen::MatrixXd covariance = llt.solve(unit).middleRows(theta_offset, m);
    Eigen::VectorXd d(m);
    for (int a = 0; a < m; ++a) d[a] = theta[free[a]] - model.gyro_error_check_mean[free[a]];
    gyro_check_chi2 = d.dot(covariance.ldlt().solve(d));
    if (gyro_check_chi2 <= model.gyro_error_check_chi2) return false;
    // Rejected: condition the prior on theta = the device's and hold it.
    ++stats.gyro_error_rejections;
    stats.gyro_error_rejected_at_s = last_t_s - t0_s;
    stats.gyro_error_rejected_chi2 = gyro_check_chi2;
    for (int k = 0; k < 9; ++k) theta[k] = model.gyro_error_check_mean[k];
    if (prior) ConditionPriorOnTheta();
    theta_rejected = true;  // the manifold stays: the solved problem still points to it
    gyro_error_matrix = orientrack::GyroErrorMatrix(theta);
    return true;
  }

  bool EstimatingTheta() const { return theta_manifold != nullptr && !theta_rejected; }

  // The marginal prior with theta's columns replaced by their value at the held theta.
  void ConditionPriorOnTheta() {
    Prior& p = *prior;
    int offset = 0;
    for (size_t b = 0; b < p.blocks.size(); ++b) {
      const int size = p.linearisation[b].TangentSize();
      if (p.blocks[b] == theta.data()) {
        Eigen::VectorXd dx(size);
        for (int k = 0; k < size; ++k) {
          const int entry = p.linearisation[b].free[k];
          dx[k] = theta[entry] - p.linearisation[b].x_lin[entry];
        }
        p.offset += p.sqrt_information.middleCols(offset, size) * dx;
        const Eigen::Index cols = p.sqrt_information.cols();
        Eigen::MatrixXd rest(p.sqrt_information.rows(), cols - size);
        rest << p.sqrt_information.leftCols(offset),
            p.sqrt_information.rightCols(cols - offset - size);
        p.sqrt_information = rest;
        p.blocks.erase(p.blocks.begin() + static_cast<long>(b));
        p.linearisation.erase(p.linearisation.begin() + static_cast<long>(b));
        return;
      }
      offset += size;
    }
  }

  bool CanMarginalise() const {
    if (nodes.size() < 3) return false;
    const double keep_s =
        std::max(online.window_s, online.lag_s + options.model.node_spacing_s);
    const double newest_t_s = SampleAt(nodes.back().sample).t_s;
    // Node 0 is needed while a row before node 1 is still to be emitted.
    return newest_t_s - SampleAt(nodes[1].sample).t_s >= keep_s && next_row >= nodes[1].sample;
  }

  // Eliminates the oldest node (and the bias knots no remaining node uses) from the linearised
  // terms that touch it: the Schur complement onto the states those terms share with the rest,
  // a new MarginalPriorResidual in place of the old one (which is among those terms).
  bool Marginalise(ceres::Problem* problem, std::string* error) {
    const Node& oldest = nodes.front();
    std::vector<double*> dropped = {const_cast<double*>(oldest.q.data())};
    if (velocity_model) dropped.push_back(const_cast<double*>(oldest.v.data()));
    const int new_first_knot = nodes[1].knot;
    size_t dropped_knots = 0;
    for (const Knot& knot : knots) {
      if (knot.index >= new_first_knot) break;
      ++dropped_knots;
      if (options.model.estimate_gyro_bias) {
        dropped.push_back(const_cast<double*>(knot.bias.data()));
      }
    }
    std::vector<ceres::ResidualBlockId> terms;
    std::set<ceres::ResidualBlockId> seen;
    std::set<double*> dropped_set(dropped.begin(), dropped.end());
    std::vector<double*> kept;
    std::set<double*> kept_set;
    for (double* block : dropped) {
      std::vector<ceres::ResidualBlockId> blocks;
      problem->GetResidualBlocksForParameterBlock(block, &blocks);
      for (ceres::ResidualBlockId id : blocks) {
        if (!seen.insert(id).second) continue;
        terms.push_back(id);
        std::vector<double*> parameters;
        problem->GetParameterBlocksForResidualBlock(id, &parameters);
        for (double* parameter : parameters) {
          if (dropped_set.count(parameter) || kept_set.count(parameter) ||
              problem->IsParameterBlockConstant(parameter)) {
            continue;
          }
          kept_set.insert(parameter);
          kept.push_back(parameter);
        }
      }
    }
    std::vector<double*> order = dropped;
    order.insert(order.end(), kept.begin(), kept.end());
    NormalEquations linear;
    linearisation.Prepare(*problem, terms, order);
    if (!linearisation.Evaluate(/*with_jacobians=*/true, &linear)) {
      *error = "online marginalisation: the terms could not be evaluated";
      return false;
    }
    int nd = 0, nk = 0;
    for (double* block : dropped) nd += problem->ParameterBlockTangentSize(block);
    for (double* block : kept) nk += problem->ParameterBlockTangentSize(block);
    const Eigen::MatrixXd& h = linear.h;
    const Eigen::VectorXd& g = linear.g;
    const Eigen::LDLT<Eigen::MatrixXd> hdd(h.topLeftCorner(nd, nd));
    Eigen::MatrixXd hk = h.bottomRightCorner(nk, nk);
    Eigen::VectorXd gk = g.tail(nk);
    if (nk > 0) {
      hk -= h.bottomLeftCorner(nk, nd) * hdd.solve(h.topRightCorner(nd, nk));
      gk -= h.bottomLeftCorner(nk, nd) * hdd.solve(g.head(nd));
    }
    prior.reset();
    if (nk > 0) {
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(0.5 * (hk + hk.transpose()));
      const Eigen::VectorXd& values = eigen.eigenvalues();
      const double floor = std::max(values.maxCoeff(), 0.0) * 1e-12;
      std::vector<int> rank;
      for (int k = 0; k < nk; ++k) {
        if (values[k] > floor && values[k] > 0) rank.push_back(k);
      }
      Prior next;
      next.sqrt_information.resize(static_cast<Eigen::Index>(rank.size()), nk);
      next.offset.resize(static_cast<Eigen::Index>(rank.size()));
      for (size_t a = 0; a < rank.size(); ++a) {
        const double s = std::sqrt(values[rank[a]]);
        const Eigen::VectorXd u = eigen.eigenvectors().col(rank[a]);
        next.sqrt_information.row(static_cast<Eigen::Index>(a)) = s * u.transpose();
        next.offset[static_cast<Eigen::Index>(a)] = u.dot(gk) / s;
      }
      for (double* block : kept) {
        MarginalPriorResidual::Block lin;
        lin.quaternion = IsQuaternionBlock(block);
        if (lin.quaternion) {
          lin.q_lin = Eigen::Map<const Eigen::Quaterniond>(block);
        } else {
          const int size = problem->ParameterBlockSize(block);
          lin.x_lin = Eigen::Map<const Eigen::VectorXd>(block, size);
          // The free entries: all, or those the theta block's SubsetManifold leaves.
          for (int k = 0; k < size; ++k) {
            if (block != theta.data() || theta_sigma[k] > 0) lin.free.push_back(k);
          }
        }
        next.linearisation.push_back(lin);
      }
      next.blocks = kept;
      if (!rank.empty()) prior = std::move(next);
    }
    if (oldest.sample == 0) gauge_folded = true;
    for (size_t k = 0; k < dropped_knots; ++k) {
      if (knots.front().index == 0) bias_prior_folded = true;
      // Rests whose prior sat on this knot are folded in with it.
      const int index = knots.front().index;
      auto folded = [&](const Rest& rest) {
        return std::max(KnotOfTime(MiddleS(rest)), index) == index;
      };
      rests.erase(std::remove_if(rests.begin(), rests.end(), folded), rests.end());
      // A rest that goes on is measured afresh from here.
      if (run && IsRest(*run) && folded(*run)) run.reset();
      knots.pop_front();
    }
    nodes.pop_front();
    ++stats.marginalised_nodes;
    // Samples before the oldest node are no longer needed: rows before it are emitted and rests
    // keep their sums and times.
    TrimSamples();
    return true;
  }

  bool IsQuaternionBlock(const double* block) const {
    for (const Node& node : nodes) {
      if (block == node.q.data()) return true;
    }
    return false;
  }

  void TrimSamples() {
    const size_t keep = std::min(nodes.front().sample, next_row);
    while (first_sample < keep) {
      samples.pop_front();
      ++first_sample;
    }
  }

  // The newest node's state propagated with the gyro to global sample i.
  void ResetPropagation() {
    const Node& newest = nodes.back();
    propagated_q = QuaternionOfBlock(newest.q);
    propagated_sample = newest.sample;
  }

  Eigen::Vector3d CorrectedRate(size_t i, int knot) {
    const Eigen::Vector3d rate = SampleAt(i).gyro_rad_s - KnotBias(knot);
    return rate - gyro_error_matrix * rate;
  }

  void Propagate(size_t i) {
    const int knot = nodes.back().knot;
    while (propagated_sample < i) {
      const size_t s = propagated_sample + 1;
      const double dt_s = SampleAt(s).t_s - SampleAt(propagated_sample).t_s;
      propagated_q = (propagated_q * Exp<double>(CorrectedRate(s, knot) * dt_s)).normalized();
      propagated_sample = s;
    }
  }

  // Orientation at global sample i from the window: inside a closed segment the node integrated
  // forward with the mismatch at the next node spread over time (InterpolateSamples), after the
  // newest node the propagation.
  Eigen::Quaterniond RowAt(size_t i) {
    if (i >= nodes.back().sample) {
      if (i == propagated_sample) return propagated_q;
      const int knot = nodes.back().knot;
      Eigen::Quaterniond q = QuaternionOfBlock(nodes.back().q);
      for (size_t s = nodes.back().sample + 1; s <= i; ++s) {
        const double dt_s = SampleAt(s).t_s - SampleAt(s - 1).t_s;
        q = (q * Exp<double>(CorrectedRate(s, knot) * dt_s)).normalized();
      }
      return q;
    }
    size_t k = 0;
    while (k + 1 < nodes.size() && nodes[k + 1].sample <= i) ++k;
    const Node& node = nodes[k];
    auto cached = forward_cache.find(node.sample);
    if (cached == forward_cache.end()) {
      const size_t end = nodes[k + 1].sample;
      cached = forward_cache
                   .emplace(node.sample,
                            InterpolateSamples(RecordingOf(node.sample, end),
                                               SegmentOf(node.sample, end),
                                               {QuaternionOfBlock(node.q), QuaternionOfBlock(nodes[k + 1].q)},
                                               {KnotBias(node.knot)}, gyro_error_matrix)
                                .q_world_body)
                   .first;
    }
    return cached->second[i - node.sample];
  }

  void EmitRows(bool all, Trajectory* rows) {
    const size_t newest = stats.samples;
    while (next_row < newest) {
      const double t_s = SampleAt(next_row).t_s;
      if (!all && last_t_s - t_s < online.lag_s) break;
      rows->timestamp_s.push_back(t_s);
      rows->q_world_body.push_back(RowAt(next_row));
      ++next_row;
      ++stats.rows;
    }
  }

  bool Finish(Trajectory* rows, std::string* error) {
    if (failed) {
      *error = "the online estimator stopped at an earlier error";
      return false;
    }
    if (finished) return true;
    finished = true;
    if (stats.samples == 0) return true;
    const auto start = Clock::now();
    bool ok = true;
    if (nodes.back().sample + 1 < stats.samples) {
      AddNode(stats.samples - 1);
      ok = Update(error);
    }
    if (ok) EmitRows(/*all=*/true, rows);
    stats.solve_time_s += std::chrono::duration<double>(Clock::now() - start).count();
    return ok;
  }

  double Percentile(double percentile) const {
    size_t total = 0;
    for (const size_t count : histogram) total += count;
    if (total == 0) return 0.0;
    const double target = std::clamp(percentile, 0.0, 100.0) / 100.0 * static_cast<double>(total);
    size_t cumulative = 0;
    for (int bin = 0; bin < kNumBins; ++bin) {
      cumulative += histogram[bin];
      if (static_cast<double>(cumulative) >= target) {
        return kFirstBinMs * std::pow(10.0, (bin + 1.0) / kBinsPerDecade);  // bin's upper edge
      }
    }
    return kFirstBinMs * std::pow(10.0, 7.0);
  }

  EstimatorOptions options;
  OnlineOptions online;
  bool checked = false;
  bool failed = false;
  bool finished = false;
  bool velocity_model = true;
  Eigen::Matrix<double, 9, 1> theta = Eigen::Matrix<double, 9, 1>::Zero();
  Eigen::Matrix<double, 9, 1> theta_mean = Eigen::Matrix<double, 9, 1>::Zero();
  Eigen::Matrix<double, 9, 1> theta_sigma = Eigen::Matrix<double, 9, 1>::Zero();  // 0: held
  std::unique_ptr<ceres::SubsetManifold> theta_manifold;  // null: theta held at the device's
  NormalEquations last_normal_equations;  // of the last window solve
  int theta_offset = -1;                  // theta's tangent offset in them (-1: held)
  double gyro_check_chi2 = 0.0;
  bool theta_rejected = false;
  Eigen::Matrix<double, 6, 1> accel_errors = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix3d gyro_error_matrix = Eigen::Matrix3d::Zero();
  RightQuaternionManifold manifold;
  Linearisation linearisation;  // scratch of the window's normal equations

  std::deque<Sample> samples;
  size_t first_sample = 0;  // global index of samples.front()
  size_t input_samples = 0;  // every sample given, duplicates included (for messages)
  bool have_sample = false;
  double t0_s = 0.0;
  double last_t_s = 0.0;
  std::deque<Node> nodes;  // deque: references stay valid as nodes come and go at the ends
  std::deque<Knot> knots;
  std::vector<Rest> rests;  // finished rests whose knot the window still holds
  std::optional<Rest> run;  // the current run of still samples
  std::optional<FrozenRun> frozen;  // the current run of gyro readings that do not change
  std::optional<Prior> prior;
  bool gauge_folded = false;
  bool bias_prior_folded = false;
  Eigen::Quaterniond gauge_reference = Eigen::Quaterniond::Identity();
  int nodes_since_update = 0;
  size_t next_row = 0;  // global index of the next row to emit
  Eigen::Quaterniond propagated_q = Eigen::Quaterniond::Identity();
  size_t propagated_sample = 0;
  std::map<size_t, QuaternionVector> forward_cache;  // a segment's rows by its node's sample
  OnlineStats stats;
  std::vector<size_t> histogram;
};

OnlineEstimator::OnlineEstimator(const EstimatorOptions& options, const OnlineOptions& online)
    : impl_(std::make_unique<Impl>(options, online)) {}

OnlineEstimator::~OnlineEstimator() = default;

bool OnlineEstimator::Add(double t_s, const Eigen::Vector3d& gyro_rad_s,
                          const Eigen::Vector3d& accel_g, Trajectory* rows, std::string* error) {
  return impl_->Add(t_s, gyro_rad_s, accel_g, std::string(), rows, error);
}

bool OnlineEstimator::Add(const ImuRecording& chunk, Trajectory* rows, std::string* error) {
  if (chunk.gyro_rad_s.size() != chunk.size() || chunk.accel_g.size() != chunk.size()) {
    *error = (chunk.source.empty() ? std::string("IMU chunk") : chunk.source) +
             ": gyro, accel and timestamp counts differ";
    return false;
  }
  for (size_t i = 0; i < chunk.size(); ++i) {
    if (!impl_->Add(chunk.timestamp_s[i], chunk.gyro_rad_s[i], chunk.accel_g[i], chunk.source,
                    rows, error)) {
      return false;
    }
  }
  return true;
}

bool OnlineEstimator::Finish(Trajectory* rows, std::string* error) {
  return impl_->Finish(rows, error);
}

bool OnlineEstimator::Current(double* t_s, Eigen::Quaterniond* q_world_body) const {
  if (!impl_->have_sample || impl_->nodes.empty()) return false;
  *t_s = impl_->last_t_s;
  *q_world_body = impl_->propagated_q;
  return true;
}

const OnlineStats& OnlineEstimator::stats() const { return impl_->stats; }

Eigen::Matrix3d OnlineEstimator::GyroErrorMatrix() const { return impl_->gyro_error_matrix; }

double OnlineEstimator::UpdatePercentileMs(double percentile) const {
  return impl_->Percentile(percentile);
}

}  // namespace orientrack
