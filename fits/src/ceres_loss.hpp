// Ceres helpers shared by the sqrt(J) and correlation fits (private): the loss of a RobustLoss, and the
// parameters' covariance from the normal matrix.
#pragma once

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <map>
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

// The covariance (J^T J)^-1 of the parameters in `blocks` at their current values: the m x m normal matrix
// summed over the residual blocks one at a time (their Jacobians with respect to those blocks, the loss
// applied as in Problem::Evaluate), inverted through its symmetric eigen-decomposition. `finite` is false
// when a residual or a Jacobian entry is not finite (data with subnormal J make I0/J overflow), `full_rank`
// false when the normal matrix's eigenvalue ratio is below 1e-14 (ceres::Covariance's
// min_reciprocal_condition_number). It replaces ceres::Covariance's DENSE_SVD, whose dense copies of the 2n x
// m Jacobian took ~400 B per row (docs/performance.md).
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
  // Columns: the blocks' entries in order.
  std::map<const double*, int> column;
  int m = 0;
  for (double* b : blocks) column[b] = m, m += problem.ParameterBlockSize(b);
  out.m = m;
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(m, m);
  // One residual block at a time (no copy of the whole Jacobian): cost, finiteness, and J_b^T J_b summed.
  std::vector<ceres::ResidualBlockId> ids;
  problem.GetResidualBlocks(&ids);
  std::vector<double*> params;
  std::vector<double> residuals;
  std::vector<std::vector<double>> jac;
  std::vector<double*> jac_ptr;
  std::vector<int> col0, width;
  for (const ceres::ResidualBlockId id : ids) {
    problem.GetParameterBlocksForResidualBlock(id, &params);
    const int nres = problem.GetCostFunctionForResidualBlock(id)->num_residuals();
    residuals.resize(static_cast<std::size_t>(nres));
    jac.resize(params.size());
    jac_ptr.assign(params.size(), nullptr);
    col0.assign(params.size(), -1);
    width.assign(params.size(), 0);
    for (std::size_t k = 0; k < params.size(); ++k) {
      const auto it = column.find(params[k]);
      if (it == column.end()) continue;
      col0[k] = it->second;
      width[k] = problem.ParameterBlockSize(params[k]);
      jac[k].resize(static_cast<std::size_t>(nres * width[k]));
      jac_ptr[k] = jac[k].data();
    }
    double cost = 0;
    if (!problem.EvaluateResidualBlock(id, true, &cost, residuals.data(), jac_ptr.data())) return out;
    if (!std::isfinite(cost)) return out;
    out.cost += cost;
    for (double r : residuals)
      if (!std::isfinite(r)) return out;
    for (std::size_t k = 0; k < params.size(); ++k)
      for (double v : jac[k])
        if (jac_ptr[k] && !std::isfinite(v)) return out;
    for (std::size_t a = 0; a < params.size(); ++a) {
      if (!jac_ptr[a]) continue;
      for (std::size_t b = 0; b < params.size(); ++b) {
        if (!jac_ptr[b]) continue;
        for (int i = 0; i < width[a]; ++i)
          for (int j = 0; j < width[b]; ++j) {
            double sum = 0;
            for (int r = 0; r < nres; ++r) sum += jac[a][r * width[a] + i] * jac[b][r * width[b] + j];
            N(col0[a] + i, col0[b] + j) += sum;
          }
      }
    }
  }
  out.finite = true;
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
