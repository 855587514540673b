// Fits of the full Boyer 2011 and Morris & Boulay 1999 correlations to rheology points, mu(J) and phi(J)
// together (so phi_c, or phi_m, is shared between the two), pooled over runs or with per-run parameters.
//
// Residuals are logarithmic, r_mu = (ln mu_i - ln mu(J_i))/s_mu and r_phi = (ln phi_i - ln phi(J_i))/s_phi,
// which suits data spanning decades of J (a relative noise model). s_mu and s_phi are estimated: a first
// fit with s = 1 gives the RMS of each kind of residual, and the final fit uses them (two-step weighted
// least squares), so neither mu nor phi dominates by its units. Standard errors from ceres::Covariance
// scaled by the final residual variance; a parameter that ends on a bound is flagged and its error is
// then not meaningful. Rows need J > 0, mu > 0, phi > 0 inside [j_min, j_max].
#pragma once

#include <limits>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "rheobed/base/constants.hpp"
#include "rheobed/fits/fit_data.hpp"
#include "rheobed/fits/sqrt_j.hpp"
#include "rheobed/rheology/correlations.hpp"

namespace rheobed::fits {

struct CorrelationFitOptions {
  std::map<std::string, double> fixed;  // parameter name -> value held fixed
  std::set<std::string> per_run;        // parameters fitted separately for each run (others shared)
  RobustLoss loss;                      // on each point's (r_mu, r_phi) pair, in units of s
  double j_min = 0.0;
  double j_max = std::numeric_limits<double>::infinity();
  // Errors in variables (fit-rheology --errors-in-variables): each row's J becomes a latent parameter
  // ln J_hat_i with a residual (ln J_i - ln J_hat_i)/(J_std/J), and the mu and phi residuals are weighted by
  // the stated errors mu_std/mu and phi_std/phi instead of the two-step scales (s_mu = s_phi = 1 then).
  // Every row used needs J_std, mu_std and phi_std (finite, > 0; base::InputError naming the run and the
  // column otherwise). Standard errors: the law's marginal covariance (the latent J eliminated row by row),
  // scaled by the residual variance. Not with a robust loss.
  bool errors_in_variables = false;
};

struct FittedParameter {
  std::string name;  // e.g. "mu1", or "mu1[run 2]" for a per-run parameter
  int run = -1;      // -1: shared
  double value = base::kNaN;
  double stderr_ = base::kNaN;
  bool fixed = false;
  bool at_bound = false;
};

struct CorrelationFit {
  std::string law;                               // "boyer2011" or "morris_boulay1999"
  std::vector<FittedParameter> parameters;       // shared first, then per-run
  std::vector<std::string> free_names;           // rows/columns of `correlation`
  std::vector<std::vector<double>> correlation;  // of the free parameters' estimates
  bool stderr_defined = false;
  std::string note;
  std::size_t n = 0;  // points used
  double rms_log_mu = base::kNaN;
  double rms_log_phi = base::kNaN;
  double s_mu = 1, s_phi = 1;  // residual scales of the final fit
  bool converged = false;

  const FittedParameter& parameter(const std::string& name) const;  // std::out_of_range if absent
};

// Parameters: mu1, mu2, i0, phi_c (start from `start`; bounds mu1 in [0, 2], mu2 in [0, 10],
// i0 in [1e-8, 10], phi_c in [0.3, 0.74]).
CorrelationFit fit_boyer(const FitData& data, const CorrelationFitOptions& options,
                         const rheology::Boyer2011& start = {});
// Parameters: k_s, k_n, phi_m with the normalisation of `start` held (bounds k_s in [1e-6, 10],
// k_n in [1e-6, 100], phi_m in [0.3, 0.9]).
CorrelationFit fit_morris(const FitData& data, const CorrelationFitOptions& options,
                          const rheology::MorrisBoulay1999& start = {});

// The laws with the shared (or run-r) fitted values.
rheology::Boyer2011 boyer_from(const CorrelationFit& fit, int run = -1);
rheology::MorrisBoulay1999 morris_from(const CorrelationFit& fit, rheology::MorrisNormalisation normalisation,
                                       int run = -1);

}  // namespace rheobed::fits
