#include "estimator/uncertainty.h"

#include <ceres/ceres.h>

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <thread>
#include <unordered_map>
#include <utility>

namespace orientrack {
namespace detail {
namespace {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

// Entries of the inverse of H = L L^T on the pattern of L (Takahashi's recursion): the filled
// graph of a Cholesky factor is chordal, so every entry the recursion needs is on the pattern.
// About sum_j |column j|^2 operations: for the estimator's chain of nodes (plus a few global
// blocks), linear in the length of the recording.
class SelectedInverse {
 public:
  explicit SelectedInverse(const SparseMatrix& l) : l_(l), z_(l) {
    const int n = static_cast<int>(l_.cols());
    const int* outer = l_.outerIndexPtr();
    const int* inner = l_.innerIndexPtr();
    const double* lv = l_.valuePtr();
    double* zv = z_.valuePtr();
    for (int j = n - 1; j >= 0; --j) {
      const int begin = outer[j], end = outer[j + 1];  // begin: the diagonal
      const double ljj = lv[begin];
      for (int p = begin + 1; p < end; ++p) {
        const int i = inner[p];
        double s = 0.0;
        for (int q = begin + 1; q < end; ++q)
          s += lv[q] * At(std::max(i, inner[q]), std::min(i, inner[q]));
        zv[p] = -s / ljj;
      }
      double s = 0.0;
      for (int q = begin + 1; q < end; ++q) s += lv[q] * zv[q];
      zv[begin] = (1.0 / ljj - s) / ljj;
    }
  }

  // Sigma(row, col), row >= col, on the pattern (0 elsewhere: not computed).
  double At(int row, int col) const {
    const int* inner = z_.innerIndexPtr();
    const int* first = inner + z_.outerIndexPtr()[col];
    const int* last = inner + z_.outerIndexPtr()[col + 1];
    const int* found = std::lower_bound(first, last, row);
    return found != last && *found == row ? z_.valuePtr()[found - inner] : 0.0;
  }

 private:
  const SparseMatrix& l_;
  SparseMatrix z_;
};

// J^T J at the current values over the free parameter blocks (tangent coordinates), lower
// triangle; column_of: each free block's first column.
// also_constant: a constant block taken as free too (its columns included).
bool NormalMatrix(ceres::Problem* problem, SparseMatrix* h,
                  std::unordered_map<const double*, int>* column_of, std::string* error,
                  const double* also_constant = nullptr) {
  std::vector<double*> all_blocks;
  problem->GetParameterBlocks(&all_blocks);
  ceres::Problem::EvaluateOptions evaluate;
  // Each residual block's Jacobian is its own: evaluated on every core, the same matrix (on the
  // demo's vision solve, 89k rows: 0.20 s on one thread of the 0.44 s the rig's covariance took).
  evaluate.num_threads = static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1u, 64u));
  int columns = 0;
  for (double* block : all_blocks) {
    if (problem->IsParameterBlockConstant(block) && block != also_constant) continue;
    evaluate.parameter_blocks.push_back(block);
    (*column_of)[block] = columns;
    columns += problem->ParameterBlockTangentSize(block);
  }
  ceres::CRSMatrix jacobian;
  // Ceres evaluates Jacobians for the variable blocks only: a constant block asked for is made
  // variable for the evaluation and constant again after it.
  double* unheld = also_constant != nullptr && problem->IsParameterBlockConstant(also_constant)
                       ? const_cast<double*>(also_constant)
                       : nullptr;
  if (unheld != nullptr) problem->SetParameterBlockVariable(unheld);
  const bool evaluated = problem->Evaluate(evaluate, nullptr, nullptr, nullptr, &jacobian);
  if (unheld != nullptr) problem->SetParameterBlockConstant(unheld);
  if (!evaluated) {
    *error = "the trajectory's Jacobian could not be evaluated";
    return false;
  }
  // The CRS arrays as a row-major sparse matrix, without a copy.
  const Eigen::Map<const Eigen::SparseMatrix<double, Eigen::RowMajor, int>> j(
      jacobian.num_rows, jacobian.num_cols, static_cast<int>(jacobian.values.size()),
      jacobian.rows.data(), jacobian.cols.data(), jacobian.values.data());
  *h = SparseMatrix(j.transpose() * j).triangularView<Eigen::Lower>();
  return true;
}

constexpr char kRankDeficient[] =
    "the trajectory's covariance could not be computed (the problem is rank deficient: some "
    "parameter is not observed)";

// The free entries of theta, in tangent order.
std::vector<int> FreeThetaEntries(TrajectoryProblem* problem) {
  std::vector<int> entries;
  const Eigen::Matrix<double, 9, 1>& prior_sigma = problem->errors().gyro_sigma();
  for (int k = 0; k < 9; ++k) {
    if (prior_sigma[k] > 0) entries.push_back(k);
  }
  return entries;
}

}  // namespace

bool ComputeGyroErrorCovariance(TrajectoryProblem* problem, Eigen::Matrix<double, 9, 9>* covariance,
                                std::string* error) {
  covariance->setZero();
  ceres::Problem& ceres_problem = problem->problem();
  double* theta = problem->errors().gyro_theta().data();
  if (!ceres_problem.HasParameterBlock(theta) || ceres_problem.IsParameterBlockConstant(theta)) {
    return true;
  }
  SparseMatrix h;
  std::unordered_map<const double*, int> column_of;
  if (!NormalMatrix(&ceres_problem, &h, &column_of, error)) return false;
  const std::vector<int> entries = FreeThetaEntries(problem);
  const int m = static_cast<int>(entries.size());
  const int begin = column_of.at(theta);
  // Theta's block of H^-1: H solved for theta's unit columns (one factorisation, m solves).
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt(h);
  if (ldlt.info() != Eigen::Success) {
    *error = kRankDeficient;
    return false;
  }
  Eigen::MatrixXd unit = Eigen::MatrixXd::Zero(h.cols(), m);
  for (int a = 0; a < m; ++a) unit(begin + a, a) = 1.0;
  const Eigen::MatrixXd columns = ldlt.solve(unit);
  if (ldlt.info() != Eigen::Success || !columns.allFinite()) {
    *error = kRankDeficient;
    return false;
  }
  const Eigen::MatrixXd block = columns.middleRows(begin, m);
  const Eigen::MatrixXd inverse = 0.5 * (block + block.transpose());
  for (int a = 0; a < m; ++a) {
    for (int b = 0; b < m; ++b) (*covariance)(entries[a], entries[b]) = inverse(a, b);
  }
  return true;
}

bool ComputeBlockCovariance(ceres::Problem* problem, const std::vector<const double*>& blocks,
                            Eigen::MatrixXd* covariance, std::string* error) {
  SparseMatrix h;
  std::unordered_map<const double*, int> column_of;
  if (!NormalMatrix(problem, &h, &column_of, error)) return false;
  std::vector<int> columns;
  for (const double* block : blocks) {
    const auto it = column_of.find(block);
    if (it == column_of.end()) {
      *error = "covariance of a block that is not a free parameter of the problem";
      return false;
    }
    const int size = problem->ParameterBlockTangentSize(const_cast<double*>(block));
    for (int k = 0; k < size; ++k) columns.push_back(it->second + k);
  }
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt(h);
  if (ldlt.info() != Eigen::Success) {
    *error = kRankDeficient;
    return false;
  }
  const int m = static_cast<int>(columns.size());
  Eigen::MatrixXd unit = Eigen::MatrixXd::Zero(h.cols(), m);
  for (int a = 0; a < m; ++a) unit(columns[a], a) = 1.0;
  const Eigen::MatrixXd solved = ldlt.solve(unit);
  if (ldlt.info() != Eigen::Success || !solved.allFinite()) {
    *error = kRankDeficient;
    return false;
  }
  covariance->resize(m, m);
  for (int a = 0; a < m; ++a) {
    for (int b = 0; b < m; ++b) (*covariance)(a, b) = 0.5 * (solved(columns[a], b) + solved(columns[b], a));
  }
  for (int a = 0; a < m; ++a) {
    if (!((*covariance)(a, a) > 0.0)) {
      *error = kRankDeficient;
      return false;
    }
  }
  return true;
}

bool ComputeNodeUncertainty(TrajectoryProblem* problem, NodeUncertainty* out, std::string* error,
                            const std::vector<double>& held_theta_sigma) {
  ceres::Problem& ceres_problem = problem->problem();
  const std::vector<double*> node_blocks = problem->NodeBlocks();
  const std::vector<Eigen::Quaterniond> nodes = problem->Nodes();
  double* theta = problem->errors().gyro_theta().data();
  const bool theta_held = ceres_problem.HasParameterBlock(theta) &&
                          ceres_problem.IsParameterBlockConstant(theta) &&
                          held_theta_sigma.size() == 9 &&
                          std::any_of(held_theta_sigma.begin(), held_theta_sigma.end(),
                                      [](double sigma) { return sigma > 0; });
  SparseMatrix h;
  std::unordered_map<const double*, int> column_of;
  if (!NormalMatrix(&ceres_problem, &h, &column_of, error, theta_held ? theta : nullptr)) {
    return false;
  }
  if (theta_held) {
    // The held entries' prior information; those without a sigma pinned (1e-6, far below any).
    const int begin = column_of.at(theta);
    for (int k = 0; k < 9; ++k) {
      const double sigma = held_theta_sigma[k] > 0 ? held_theta_sigma[k] : 1e-6;
      h.coeffRef(begin + k, begin + k) += 1.0 / (sigma * sigma);
    }
  }
  Eigen::SimplicialLLT<SparseMatrix, Eigen::Lower, Eigen::AMDOrdering<int>> llt(h);
  if (llt.info() != Eigen::Success) {
    *error = kRankDeficient;
    return false;
  }
  const SparseMatrix l = llt.matrixL();
  const SelectedInverse inverse(l);
  const Eigen::VectorXi& permuted = llt.permutationP().indices();  // original -> factor index
  auto sigma = [&](int a, int b) {
    const int pa = permuted[a], pb = permuted[b];
    return inverse.At(std::max(pa, pb), std::min(pa, pb));
  };

  out->covariance_world.resize(node_blocks.size());
  for (size_t k = 0; k < node_blocks.size(); ++k) {
    Eigen::Matrix3d tangent = Eigen::Matrix3d::Zero();
    const auto found = column_of.find(node_blocks[k]);
    if (found != column_of.end()) {
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) tangent(a, b) = sigma(found->second + a, found->second + b);
      }
    }
    // Right perturbation q exp(delta): delta is in the body frame, R delta in the world frame.
    const Eigen::Matrix3d r = nodes[k].toRotationMatrix();
    out->covariance_world[k] = r * tangent * r.transpose();
  }
  out->gyro_error_covariance.setZero();
  const auto theta_column = column_of.find(theta);
  if (theta_column != column_of.end()) {
    // The tangent coordinates of a partly held block are its free entries, in order; a held
    // block taken as uncertain has all 9 (those without a sigma pinned).
    std::vector<int> entries = FreeThetaEntries(problem);
    std::vector<int> column(entries.size());  // each entry's tangent coordinate
    for (size_t a = 0; a < entries.size(); ++a) column[a] = static_cast<int>(a);
    if (theta_held) {
      entries.clear();
      column.clear();
      for (int k = 0; k < 9; ++k) {
        if (held_theta_sigma[k] > 0) {
          entries.push_back(k);
          column.push_back(k);
        }
      }
    }
    for (size_t a = 0; a < entries.size(); ++a) {
      for (size_t b = 0; b < entries.size(); ++b) {
        out->gyro_error_covariance(entries[a], entries[b]) =
            sigma(theta_column->second + column[a], theta_column->second + column[b]);
      }
    }
  }
  return true;
}

void SampleSigmas(const ImuRecording& imu, const std::vector<NodeSegment>& nodes,
                  const NodeUncertainty& uncertainty, std::vector<double>* tilt_sigma_rad,
                  std::vector<double>* heading_sigma_rad) {
  const size_t n = imu.size();
  tilt_sigma_rad->assign(n, 0.0);
  heading_sigma_rad->assign(n, 0.0);
  if (nodes.empty() || uncertainty.covariance_world.size() != nodes.size()) return;
  auto sigmas = [&](const Eigen::Matrix3d& c, size_t i) {
    (*tilt_sigma_rad)[i] = std::sqrt(std::max(0.0, c(0, 0) + c(1, 1)));
    (*heading_sigma_rad)[i] = std::sqrt(std::max(0.0, c(2, 2)));
  };
  size_t k = 0;
  for (size_t i = 0; i < n; ++i) {
    while (k + 1 < nodes.size() && nodes[k + 1].begin <= i) ++k;
    if (k + 1 >= nodes.size() || i <= nodes[k].begin) {
      sigmas(uncertainty.covariance_world[k], i);
      continue;
    }
    const double t0 = imu.timestamp_s[nodes[k].begin];
    const double t1 = imu.timestamp_s[nodes[k + 1].begin];
    const double a = t1 > t0 ? std::clamp((imu.timestamp_s[i] - t0) / (t1 - t0), 0.0, 1.0) : 0.0;
    sigmas((1.0 - a) * uncertainty.covariance_world[k] + a * uncertainty.covariance_world[k + 1],
           i);
  }
}

}  // namespace detail
}  // namespace orientrack
