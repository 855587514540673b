// Shared helpers for the fits tests: FitData from plain arrays.
#pragma once

#include <vector>

#include "rheobed/fits/fit_data.hpp"

namespace rheobed::fits::testing {

// One run of independent samples (no y) from J, mu, phi.
inline FitData points(const std::vector<double>& J, const std::vector<double>& mu,
                      const std::vector<double>& phi) {
  rheology::Profile p;
  p.set_column("J", J);
  p.set_column("mu", mu);
  p.set_column("phi", phi);
  return collect({p});
}

// Log-uniform J in [lo, hi], n points.
inline std::vector<double> log_uniform(double lo, double hi, int n) {
  std::vector<double> J(n);
  for (int i = 0; i < n; ++i) J[i] = lo * std::pow(hi / lo, (i + 0.5) / n);
  return J;
}

}  // namespace rheobed::fits::testing
