// The sqrt(J) asymptotic regression (Tapia et al. 2019 practice, the paper's §5; DESIGN.md §4):
// for the points with 0 < J < J_max,
//   mu  = mu_c  + a sqrt(J)        phi = phi_c + b sqrt(J),
// each fitted as its own Ceres problem (automatic differentiation), optionally with a robust loss.
// Standard errors come from ceres::Covariance scaled by the residual variance s^2 = sum w r^2/(N_w - 2);
// they assume independent, homoscedastic errors in mu (phi) only, which profiles violate (mu and J share
// p_p; neighbouring bins are correlated): bootstrap.hpp gives the intervals to use.
//
// Known bias: on Boyer-shaped data the contact term adds ~ (mu_2 - mu_1) J/I_0 ~ 76 J at small J, so
// noise-free Boyer data give mu_c = 0.300 on J in [1e-5, 1e-2] for a true 0.32 (0.314 on [1e-6, 1e-3]);
// phi_c is nearly unbiased (0.5845 for 0.585). Always read it beside the J_max sensitivity table and the
// full Boyer fit (correlation_fit.hpp).
#pragma once

#include <cstddef>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "rheobed/base/constants.hpp"
#include "rheobed/base/error.hpp"
#include "rheobed/fits/fit_data.hpp"

namespace rheobed::fits {

enum class LossKind { kNone, kHuber, kCauchy, kSoftL1 };
struct RobustLoss {
  LossKind kind = LossKind::kNone;
  double scale = 0.0;  // residual scale where the loss turns robust (> 0 when kind != kNone)
};
// "none", "huber", "cauchy", "soft_l1" (std::invalid_argument otherwise).
LossKind parse_loss(const std::string& name);
std::string to_string(LossKind kind);

// f = c0 + c1 x fitted by Ceres; with its standard errors when asked and defined.
struct LineFit {
  double intercept = base::kNaN;
  double slope = base::kNaN;
  double intercept_stderr = base::kNaN;
  double slope_stderr = base::kNaN;
  double correlation = base::kNaN;  // of intercept and slope estimates
  bool stderr_defined = false;
  std::string stderr_note;  // why the standard errors are undefined, when they are
  double residual_rms = base::kNaN;
  double effective_n = 0;  // sum of the weights
  bool converged = false;
};

// Fits f = c0 + c1 x over the rows, with optional non-negative weights (bootstrap multiplicities; empty =
// all 1). Needs >= 2 distinct x with positive weight (std::invalid_argument otherwise).
LineFit fit_line(std::span<const double> x, std::span<const double> f, std::span<const double> weights,
                 const RobustLoss& loss, bool with_stderr);

// f = c0 + c1 x with errors in both variables (York et al. 2004, Am. J. Phys. 72, 367: the unified
// equations, uncorrelated errors): independent Gaussian errors sx_i in x and sf_i in f, by York's
// fixed-point iteration on the slope from the ordinary least-squares one (to |db| <= 1e-12 |b|, at most 200
// iterations; `converged` says whether it got there), each point's weight multiplied by weights_i
// (bootstrap multiplicities; empty = 1). Ordinary least squares on data with noise in x flattens the line
// (regression dilution) and so biases the intercept: with a rising line, upwards. Standard errors are
// York's, scaled by sqrt(S/(N_w - 2)) (the stated errors taken as relative, as fit_line scales by the
// residual variance). Needs >= 2 distinct x with positive weight and finite errors > 0
// (std::invalid_argument otherwise). No library at hand implements York's fit (Ceres could, with one
// latent x per point; the closed iteration is O(N) and keeps bootstrap replicates cheap).
LineFit fit_line_york(std::span<const double> x, std::span<const double> f, std::span<const double> sx,
                      std::span<const double> sf, std::span<const double> weights, bool with_stderr);

struct SqrtJOptions {
  double j_max = 1e-2;  // use points with 0 < J < j_max
  RobustLoss loss;
  // Errors in variables (fit-rheology --errors-in-variables): each line by fit_line_york with the rows'
  // J_std (as sqrt(J)'s error J_std/(2 sqrt(J))), mu_std and phi_std, which every row used must have
  // (finite, > 0; base::InputError naming the run and column otherwise). Not with a robust loss.
  bool errors_in_variables = false;
};

// The errors of sqrt(J), mu and phi on `rows` of `data` (J_std/(2 sqrt(J)), mu_std, phi_std), for
// fit_line_york; base::InputError naming the first run and column whose error is missing, non-finite or 0.
struct EivErrors {
  std::vector<double> sqrt_j, mu, phi;
};
EivErrors eiv_errors(const FitData& data, std::span<const std::size_t> rows);

struct SqrtJFit {
  LineFit mu;                     // intercept mu_c, slope a
  LineFit phi;                    // intercept phi_c, slope b
  std::vector<std::size_t> rows;  // rows of the FitData used
  double j_max = 0;               // the threshold
  double j_lo = 0, j_hi = 0;      // range of J actually used
};

// Keeps Ceres's own logging (glog: residual-block dumps, "covariance near rank deficient") off stderr for
// the whole process; the fits report their state in their results. Programs call it once (it changes
// global state; libraries never do).
void quiet_solver_logging();

// Thrown when no flowing point lies below J_max; the message names J_max and the smallest J.
class NoPointsBelowJmax : public base::InputError {
 public:
  NoPointsBelowJmax(double j_max, double smallest_j);
  double j_max, smallest_j;
};

// Rows of `data` with 0 < J < j_max, in data order.
std::vector<std::size_t> rows_below(const FitData& data, double j_max);

SqrtJFit fit_sqrt_j(const FitData& data, const SqrtJOptions& options);

// The fit at several thresholds (the sensitivity table); thresholds without points give n = 0 and NaN.
struct SensitivityRow {
  double j_max;
  std::size_t n;
  double mu_c, mu_c_stderr, phi_c, phi_c_stderr;
};
std::vector<SensitivityRow> sqrt_j_sensitivity(const FitData& data, const std::vector<double>& j_max_values,
                                               const RobustLoss& loss = {}, bool errors_in_variables = false);

}  // namespace rheobed::fits
