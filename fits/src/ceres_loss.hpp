// Ceres helpers shared by the sqrt(J) and correlation fits (private): the loss of a RobustLoss, and the
// parameters' covariance from the normal matrix.
#pragma once

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <vector>

#include "rheobed/fits/sqrt_j.hpp"

namespace rheobed::fits {

inline ceres::LossFunction* make_loss(const RobustLoss& loss) {
  switch (loss.kind) {
    case LossKind::kHuber:
      return new ceres::HuberLoss(loss.scale);
    case LossKind::kCauchy:
      return new ceres::CauchyLoss(loss.scale);
    case LossKind::kSoftL1:
      return new ceres::SoftLOneLoss(loss.scale);
    case LossKind::kNone:
      break;
  }
  return nullptr;
}

// The covariance (J^T J)^-1 of the parameters in `blocks` at their current values, from one evaluation of
// the problem: the Jacobian's columns of those blocks (CRS), their m x m normal matrix, inverted through its
// symmetric eigen-decomposition. `finite` is false when a residual or a Jacobian entry is not finite (data
// with subnormal J make I0/J overflow), `full_rank` false when the normal matrix's eigenvalue ratio is below
// 1e-14 (ceres::Covariance's min_reciprocal_condition_number). It replaces ceres::Covariance's DENSE_SVD,
// whose dense copies of the 2n x m Jacobian took ~400 B per row (measured: 10^6 rows, 750 MB -> see
// docs/performance.md).
struct NormalCovariance {
  bool finite = false;
  bool full_rank = false;
  double cost = 0;
  std::vector<double> cov;  // m x m, row-major, over the blocks' entries in order
  int m = 0;
  double at(int a, int b) const { return cov[static_cast<std::size_t>(a * m + b)]; }
};

inline NormalCovariance normal_covariance(ceres::Problem& problem, const std::vector<double*>& blocks) {
  NormalCovariance out;
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  std::vector<double> residuals;
  ceres::CRSMatrix J;
  if (!problem.Evaluate(eo, &out.cost, &residuals, nullptr, &J)) return out;
  if (!std::isfinite(out.cost)) return out;
  for (double r : residuals)
    if (!std::isfinite(r)) return out;
  for (double v : J.values)
    if (!std::isfinite(v)) return out;
  out.finite = true;
  const int m = J.num_cols;
  out.m = m;
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(m, m);
  for (int r = 0; r < J.num_rows; ++r)
    for (int i = J.rows[r]; i < J.rows[r + 1]; ++i)
      for (int k = J.rows[r]; k < J.rows[r + 1]; ++k) N(J.cols[i], J.cols[k]) += J.values[i] * J.values[k];
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(N);
  if (eig.info() != Eigen::Success || m == 0) return out;
  // Explicit loops: Eigen's reductions over dynamic sizes trip GCC's -Wnull-dereference.
  double lo = HUGE_VAL, hi = 0;
  for (int k = 0; k < m; ++k)
    lo = std::min(lo, eig.eigenvalues()(k)), hi = std::max(hi, eig.eigenvalues()(k));
  if (!(lo > 1e-14 * hi)) return out;
  out.full_rank = true;
  out.cov.assign(static_cast<std::size_t>(m * m), 0.0);
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b) {
      double sum = 0;
      for (int k = 0; k < m; ++k)
        sum += eig.eigenvectors()(a, k) * eig.eigenvectors()(b, k) / eig.eigenvalues()(k);
      out.cov[static_cast<std::size_t>(a * m + b)] = sum;
    }
  return out;
}

}  // namespace rheobed::fits
