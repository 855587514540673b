#include "rheobed/fits/sqrt_j.hpp"

#include <ceres/ceres.h>

#include <glog/logging.h>

#include "ceres_loss.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>

#include "rheobed/base/constants.hpp"

namespace rheobed::fits {
namespace {

using rheobed::base::kNaN;

// All residuals of a line fit in one block: r_i = sqrt(w_i) (f_i - c0 - c1 x_i). One block keeps the Ceres
// set-up cost independent of N, which matters for thousands of bootstrap replicates.
struct LineResiduals {
  const double* x;
  const double* f;
  const double* sqrt_w;
  int n;
  template <typename T>
  bool operator()(const T* c, T* r) const {
    for (int i = 0; i < n; ++i) r[i] = sqrt_w[i] * (T(f[i]) - c[0] - c[1] * x[i]);
    return true;
  }
};

// One point, for robust losses (a Ceres loss acts on a whole residual block).
struct PointResidual {
  double x, f;
  template <typename T>
  bool operator()(const T* c, T* r) const {
    r[0] = T(f) - c[0] - c[1] * x;
    return true;
  }
};

ceres::Solver::Options solver_options(bool single_step) {
  ceres::Solver::Options o;
  // Two parameters: the 2x2 normal equations are well conditioned for [1, sqrt(J)] columns and cheaper
  // than a QR factorisation of the N x 2 Jacobian.
  o.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  // The model is linear in its parameters: with an effectively unbounded trust region the first
  // Levenberg-Marquardt step is the exact Gauss-Newton solution, and the second iteration only confirms it.
  // Tolerances tighter than round-off make Ceres reject the confirming steps as invalid, so they stay at
  // 1e-12: the answer is already exact to round-off after the first step.
  o.initial_trust_region_radius = 1e16;
  o.max_trust_region_radius = 1e32;
  o.max_num_iterations = 20;
  o.function_tolerance = 1e-12;
  o.gradient_tolerance = 1e-14;
  o.parameter_tolerance = 1e-12;
  o.num_threads = 1;
  // Bootstrap replicates without a robust loss stop after the exact first step (a linear problem needs
  // no confirming iteration); the main fit always iterates to a reported convergence.
  if (single_step) o.max_num_iterations = 1;
  return o;
}

}  // namespace

LossKind parse_loss(const std::string& name) {
  if (name == "none") return LossKind::kNone;
  if (name == "huber") return LossKind::kHuber;
  if (name == "cauchy") return LossKind::kCauchy;
  if (name == "soft_l1") return LossKind::kSoftL1;
  throw std::invalid_argument("loss '" + name + "': expected none, huber, cauchy or soft_l1");
}

std::string to_string(LossKind kind) {
  switch (kind) {
    case LossKind::kHuber:
      return "huber";
    case LossKind::kCauchy:
      return "cauchy";
    case LossKind::kSoftL1:
      return "soft_l1";
    case LossKind::kNone:
      break;
  }
  return "none";
}

LineFit fit_line(std::span<const double> x, std::span<const double> f, std::span<const double> weights,
                 const RobustLoss& loss, bool with_stderr) {
  const std::size_t n = x.size();
  if (f.size() != n || (!weights.empty() && weights.size() != n))
    throw std::invalid_argument("fit_line: x, f and weights differ in length");
  if (loss.kind != LossKind::kNone && !(loss.scale > 0.0))
    throw std::invalid_argument("fit_line: a robust loss needs a scale > 0");
  // Weighted points only; start from the weighted mean (the problem is linear: one Gauss-Newton step).
  std::vector<double> xs, fs, sw;
  double sum_w = 0, mean_f = 0, x_min = INFINITY, x_max = -INFINITY;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!(w > 0.0)) continue;
    xs.push_back(x[i]);
    fs.push_back(f[i]);
    sw.push_back(std::sqrt(w));
    sum_w += w;
    mean_f += w * f[i];
    x_min = std::min(x_min, x[i]);
    x_max = std::max(x_max, x[i]);
  }
  if (xs.size() < 2 || !(x_max > x_min))
    throw std::invalid_argument("fit_line: needs at least 2 distinct abscissae");
  mean_f /= sum_w;

  double c[2] = {mean_f, 0.0};
  ceres::Problem problem;
  if (loss.kind == LossKind::kNone) {
    auto* cost = new ceres::AutoDiffCostFunction<LineResiduals, ceres::DYNAMIC, 2>(
        new LineResiduals{xs.data(), fs.data(), sw.data(), static_cast<int>(xs.size())},
        static_cast<int>(xs.size()));
    problem.AddResidualBlock(cost, nullptr, c);
  } else {
    for (std::size_t i = 0; i < xs.size(); ++i) {
      auto* cost = new ceres::AutoDiffCostFunction<PointResidual, 1, 2>(new PointResidual{xs[i], fs[i]});
      ceres::LossFunction* base = make_loss(loss);
      const double w = sw[i] * sw[i];
      problem.AddResidualBlock(cost, w == 1.0 ? base : new ceres::ScaledLoss(base, w, ceres::TAKE_OWNERSHIP),
                               c);
    }
  }
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options(!with_stderr && loss.kind == LossKind::kNone), &problem, &summary);

  LineFit out;
  out.intercept = c[0];
  out.slope = c[1];
  out.converged = summary.IsSolutionUsable();
  out.effective_n = sum_w;
  double ss = 0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const double r = fs[i] - c[0] - c[1] * xs[i];
    ss += sw[i] * sw[i] * r * r;
  }
  out.residual_rms = std::sqrt(ss / sum_w);
  if (!with_stderr) return out;
  const double dof = sum_w - 2.0;
  if (!(dof > 0.5)) {
    out.stderr_note =
        "undefined: " + std::to_string(xs.size()) + " points leave no degrees of freedom for 2 parameters";
    return out;
  }
  const NormalCovariance nc = normal_covariance(problem, {c});
  if (!nc.finite) {
    out.stderr_note = "undefined: the Jacobian is not finite at the solution";
    return out;
  }
  if (!nc.full_rank) {
    out.stderr_note = "undefined: the Jacobian is rank deficient (J values too close together)";
    return out;
  }
  const double cov[4] = {nc.at(0, 0), nc.at(0, 1), nc.at(1, 0), nc.at(1, 1)};
  // Ceres returns (J^T J)^-1 of the (loss-scaled) residuals; scale by the residual variance.
  const double s2 = ss / dof;
  out.intercept_stderr = std::sqrt(s2 * cov[0]);
  out.slope_stderr = std::sqrt(s2 * cov[3]);
  out.correlation = cov[1] / std::sqrt(cov[0] * cov[3]);
  out.stderr_defined = std::isfinite(out.intercept_stderr) && std::isfinite(out.slope_stderr);
  if (!out.stderr_defined) out.stderr_note = "undefined: non-finite covariance";
  return out;
}

LineFit fit_line_york(std::span<const double> x, std::span<const double> f, std::span<const double> sx,
                      std::span<const double> sf, std::span<const double> weights, bool with_stderr) {
  const std::size_t n = x.size();
  if (f.size() != n || sx.size() != n || sf.size() != n || (!weights.empty() && weights.size() != n))
    throw std::invalid_argument("fit_line_york: x, f, their errors and weights differ in length");
  // The weighted points: m_i, and York's omega(X) = 1/sx^2, omega(Y) = 1/sf^2.
  std::vector<double> X, Y, wX, wY, m;
  double x_min = INFINITY, x_max = -INFINITY, sum_m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!(w > 0.0)) continue;
    if (!(sx[i] > 0.0 && sf[i] > 0.0 && std::isfinite(sx[i]) && std::isfinite(sf[i])))
      throw std::invalid_argument("fit_line_york: every error must be finite and > 0");
    X.push_back(x[i]), Y.push_back(f[i]), m.push_back(w);
    wX.push_back(1 / (sx[i] * sx[i])), wY.push_back(1 / (sf[i] * sf[i]));
    x_min = std::min(x_min, x[i]), x_max = std::max(x_max, x[i]);
    sum_m += w;
  }
  const std::size_t k = X.size();
  if (k < 2 || !(x_max > x_min))
    throw std::invalid_argument("fit_line_york: needs at least 2 distinct abscissae");
  // Ordinary least squares (weights m/sf^2) for the starting slope.
  double b = 0;
  {
    double sw = 0, sxw = 0, syw = 0;
    for (std::size_t i = 0; i < k; ++i)
      sw += m[i] * wY[i], sxw += m[i] * wY[i] * X[i], syw += m[i] * wY[i] * Y[i];
    const double xm = sxw / sw, ym = syw / sw;
    double sxx = 0, sxy = 0;
    for (std::size_t i = 0; i < k; ++i)
      sxx += m[i] * wY[i] * (X[i] - xm) * (X[i] - xm), sxy += m[i] * wY[i] * (X[i] - xm) * (Y[i] - ym);
    b = sxy / sxx;
  }
  std::vector<double> W(k), beta(k);
  double Xbar = 0, Ybar = 0, sumW = 0;
  bool converged = false;
  auto step = [&] {  // W, the weighted means and beta at the current slope (York's steps 3-5)
    sumW = 0, Xbar = 0, Ybar = 0;
    for (std::size_t i = 0; i < k; ++i) {
      W[i] = m[i] * wX[i] * wY[i] / (wX[i] + b * b * wY[i]);
      sumW += W[i], Xbar += W[i] * X[i], Ybar += W[i] * Y[i];
    }
    Xbar /= sumW, Ybar /= sumW;
    for (std::size_t i = 0; i < k; ++i) {
      const double U = X[i] - Xbar, V = Y[i] - Ybar;
      beta[i] = W[i] / m[i] * (U / wY[i] + b * V / wX[i]);
    }
  };
  for (int it = 0; it < 200; ++it) {
    step();
    double num = 0, den = 0;
    for (std::size_t i = 0; i < k; ++i) {
      const double U = X[i] - Xbar, V = Y[i] - Ybar;
      num += W[i] * beta[i] * V, den += W[i] * beta[i] * U;
    }
    const double b_new = num / den;
    const bool done = std::abs(b_new - b) <= 1e-12 * std::abs(b_new) || b_new == b;
    b = b_new;
    if (done) {
      converged = true;
      break;
    }
  }
  step();  // W, the means and beta at the final slope
  LineFit out;
  out.slope = b;
  out.intercept = Ybar - b * Xbar;
  out.converged = converged && std::isfinite(out.intercept) && std::isfinite(b);
  out.effective_n = sum_m;
  double S = 0, ss = 0;
  for (std::size_t i = 0; i < k; ++i) {
    const double r = Y[i] - out.intercept - b * X[i];
    S += W[i] * r * r, ss += m[i] * r * r;
  }
  out.residual_rms = std::sqrt(ss / sum_m);
  if (!with_stderr) return out;
  const double dof = sum_m - 2.0;
  if (!(dof > 0.5)) {
    out.stderr_note =
        "undefined: " + std::to_string(k) + " points leave no degrees of freedom for 2 parameters";
    return out;
  }
  // York's errors from the adjusted abscissae x_i = Xbar + beta_i.
  double xbar = 0;
  for (std::size_t i = 0; i < k; ++i) xbar += W[i] * (Xbar + beta[i]);
  xbar /= sumW;
  double su = 0;
  for (std::size_t i = 0; i < k; ++i) su += W[i] * (Xbar + beta[i] - xbar) * (Xbar + beta[i] - xbar);
  const double var_b = 1 / su, var_a = 1 / sumW + xbar * xbar * var_b;
  const double birge2 = S / dof;
  out.slope_stderr = std::sqrt(birge2 * var_b);
  out.intercept_stderr = std::sqrt(birge2 * var_a);
  out.correlation = -xbar * var_b / std::sqrt(var_a * var_b);
  out.stderr_defined = std::isfinite(out.intercept_stderr) && std::isfinite(out.slope_stderr);
  if (!out.stderr_defined) out.stderr_note = "undefined: non-finite York covariance";
  return out;
}

EivErrors eiv_errors(const FitData& data, std::span<const std::size_t> rows) {
  EivErrors e;
  for (const std::size_t i : rows) {
    const char* missing = missing_standard_error(data, i);
    if (missing)
      throw base::InputError(data.runs[data.run[i]].name, missing,
                             "a finite standard error > 0 on every row with 0 < J < J_max for the "
                             "errors-in-variables fit (--errors-in-variables), found none or 0 at J = " +
                                 std::to_string(data.J[i]));
    e.sqrt_j.push_back(data.J_std[i] / (2 * std::sqrt(data.J[i])));
    e.mu.push_back(data.mu_std[i]);
    e.phi.push_back(data.phi_std[i]);
  }
  return e;
}

void quiet_solver_logging() {
  static const bool done = [] {
    FLAGS_logtostderr = true;  // never log files in /tmp
    FLAGS_minloglevel = google::GLOG_FATAL;
    google::InitGoogleLogging("rheobed");
    return true;
  }();
  (void)done;
}

NoPointsBelowJmax::NoPointsBelowJmax(double jmax, double smallest)
    : base::InputError(
          "", "--j-max",
          [&] {
            std::ostringstream s;
            if (std::isfinite(smallest))
              s << "no flowing point has J < J_max = " << jmax << " (smallest J > 0 is " << smallest
                << "); raise --j-max or provide data closer to jamming";
            else
              s << "no flowing point: every usable row has J = 0 (a static bed); the fit needs rows with "
                   "0 < J < J_max = "
                << jmax;
            return s.str();
          }()),
      j_max(jmax),
      smallest_j(smallest) {}

std::vector<std::size_t> rows_below(const FitData& data, double j_max) {
  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < data.size(); ++i)
    if (data.J[i] > 0.0 && data.J[i] < j_max) rows.push_back(i);
  return rows;
}

SqrtJFit fit_sqrt_j(const FitData& data, const SqrtJOptions& options) {
  SqrtJFit fit;
  fit.j_max = options.j_max;
  fit.rows = rows_below(data, options.j_max);
  if (fit.rows.empty()) {
    double smallest = INFINITY;
    for (double J : data.J)
      if (J > 0.0) smallest = std::min(smallest, J);
    throw NoPointsBelowJmax(options.j_max, smallest);
  }
  std::vector<double> s, mu, phi;
  fit.j_lo = INFINITY;
  fit.j_hi = 0;
  for (std::size_t i : fit.rows) {
    s.push_back(std::sqrt(data.J[i]));
    mu.push_back(data.mu[i]);
    phi.push_back(data.phi[i]);
    fit.j_lo = std::min(fit.j_lo, data.J[i]);
    fit.j_hi = std::max(fit.j_hi, data.J[i]);
  }
  if (fit.rows.size() < 2 || !(fit.j_hi > fit.j_lo)) {
    // One point (or one J): the line is undetermined; report the point, never a fake uncertainty.
    fit.mu.intercept = kNaN;
    fit.phi.intercept = kNaN;
    fit.mu.stderr_note = fit.phi.stderr_note = "undefined: fewer than 2 distinct J below J_max";
    return fit;
  }
  if (options.errors_in_variables) {
    if (options.loss.kind != LossKind::kNone)
      throw std::invalid_argument("errors in variables: not with a robust loss");
    const EivErrors sd = eiv_errors(data, fit.rows);
    fit.mu = fit_line_york(s, mu, sd.sqrt_j, sd.mu, {}, true);
    fit.phi = fit_line_york(s, phi, sd.sqrt_j, sd.phi, {}, true);
    return fit;
  }
  fit.mu = fit_line(s, mu, {}, options.loss, true);
  fit.phi = fit_line(s, phi, {}, options.loss, true);
  return fit;
}

std::vector<SensitivityRow> sqrt_j_sensitivity(const FitData& data, const std::vector<double>& j_max_values,
                                               const RobustLoss& loss, bool errors_in_variables) {
  std::vector<SensitivityRow> table;
  for (double jm : j_max_values) {
    SensitivityRow row{jm, 0, kNaN, kNaN, kNaN, kNaN};
    try {
      const SqrtJFit f =
          fit_sqrt_j(data, {.j_max = jm, .loss = loss, .errors_in_variables = errors_in_variables});
      row.n = f.rows.size();
      row.mu_c = f.mu.intercept;
      row.mu_c_stderr = f.mu.intercept_stderr;
      row.phi_c = f.phi.intercept;
      row.phi_c_stderr = f.phi.intercept_stderr;
    } catch (const NoPointsBelowJmax&) {
    }
    table.push_back(row);
  }
  return table;
}

}  // namespace rheobed::fits
