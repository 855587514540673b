// Ceres helpers shared by the sqrt(J) and correlation fits (private): the loss of a RobustLoss, and the
// parameters' covariance from the normal matrix.
#pragma once

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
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

// With `nuisance` (blocks each in a single residual block: the errors-in-variables fits' latent J_i), each
// residual block's nuisance columns are eliminated from its contribution (the Schur complement
// J_w^T J_w - J_w^T J_n (J_n^T J_n)^-1 J_n^T J_w), so the covariance is the wanted blocks' marginal one.
inline NormalCovariance normal_covariance(ceres::Problem& problem, const std::vector<double*>& blocks,
                                          const std::set<const double*>* nuisance = nullptr) {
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
  std::vector<char> is_nuisance;
  for (const ceres::ResidualBlockId id : ids) {
    problem.GetParameterBlocksForResidualBlock(id, &params);
    const int nres = problem.GetCostFunctionForResidualBlock(id)->num_residuals();
    residuals.resize(static_cast<std::size_t>(nres));
    jac.resize(params.size());
    jac_ptr.assign(params.size(), nullptr);
    col0.assign(params.size(), -1);
    width.assign(params.size(), 0);
    is_nuisance.assign(params.size(), 0);
    int local_w = 0, local_n = 0;
    for (std::size_t k = 0; k < params.size(); ++k) {
      const auto it = column.find(params[k]);
      const bool nu = nuisance && nuisance->count(params[k]) && !problem.IsParameterBlockConstant(params[k]);
      if (it == column.end() && !nu) continue;
      col0[k] = it == column.end() ? -1 : it->second;
      is_nuisance[k] = nu ? 1 : 0;
      width[k] = problem.ParameterBlockSize(params[k]);
      (nu ? local_n : local_w) += width[k];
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
    // The block's Jacobian: wanted columns (global indices in `at`) and nuisance columns.
    Eigen::MatrixXd Jw(nres, local_w), Jn(nres, local_n);
    std::vector<int> at;
    int cw = 0, cn = 0;
    for (std::size_t k = 0; k < params.size(); ++k) {
      if (!jac_ptr[k]) continue;
      for (int i = 0; i < width[k]; ++i) {
        Eigen::MatrixXd& M = is_nuisance[k] ? Jn : Jw;
        const int c = is_nuisance[k] ? cn++ : cw++;
        for (int r = 0; r < nres; ++r) M(r, c) = jac[k][static_cast<std::size_t>(r * width[k] + i)];
        if (!is_nuisance[k]) at.push_back(col0[k] + i);
      }
    }
    Eigen::MatrixXd info = Jw.transpose() * Jw;
    if (local_n > 0) {
      const Eigen::MatrixXd nn = Jn.transpose() * Jn, nw = Jn.transpose() * Jw;
      info -= nw.transpose() * nn.ldlt().solve(nw);
    }
    for (int a = 0; a < local_w; ++a)
      for (int b = 0; b < local_w; ++b)
        N(at[static_cast<std::size_t>(a)], at[static_cast<std::size_t>(b)]) += info(a, b);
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
