#include "rheobed/fits/bootstrap.hpp"

#include <gsl/gsl_cdf.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <thread>
#include <utility>

#include "rheobed/base/constants.hpp"
#include "rheobed/base/random.hpp"

namespace rheobed::fits {
namespace {

using base::splitmix64;  // decorrelates the per-replicate seeds derived from (seed, b)

double sample_std(const std::vector<double>& v) {
  if (v.size() < 2) return base::kNaN;
  double m = 0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

std::vector<double> finite(const std::vector<double>& v) {
  std::vector<double> out;
  for (double x : v)
    if (std::isfinite(x)) out.push_back(x);
  return out;
}

// The lines of mu and phi against sqrt(J) on the rows weighted by w, fitted as the pooled fit is.
std::pair<LineFit, LineFit> fit_lines(const std::vector<double>& s, const std::vector<double>& mu,
                                      const std::vector<double>& phi, const EivErrors& sd,
                                      const std::vector<double>& w, const SqrtJOptions& fit_options) {
  if (fit_options.errors_in_variables)
    return {fit_line_york(s, mu, sd.sqrt_j, sd.mu, w, false),
            fit_line_york(s, phi, sd.sqrt_j, sd.phi, w, false)};
  return {fit_line(s, mu, w, fit_options.loss, false), fit_line(s, phi, w, fit_options.loss, false)};
}

// Each run of the replicate scheme fitted alone, the t interval of their mean, and the flag when that
// spread is more than the reported standard error allows (BootstrapResult::stationarity_warning).
void per_run_fits(const std::vector<double>& s, const std::vector<double>& mu, const std::vector<double>& phi,
                  const EivErrors& sd, const std::vector<std::vector<std::size_t>>& groups,
                  const SqrtJFit& fit, const SqrtJOptions& fit_options, const BootstrapOptions& options,
                  BootstrapResult& result) {
  for (const auto& g : groups) {
    if (g.empty()) continue;
    std::vector<double> w(s.size(), 0.0);
    for (std::size_t pos : g) w[pos] = 1.0;
    double mc = base::kNaN, pc = base::kNaN;
    try {
      const auto [fm, fp] = fit_lines(s, mu, phi, sd, w, fit_options);
      mc = fm.intercept, pc = fp.intercept;
    } catch (const std::invalid_argument&) {
      // A run with a single distinct J below J_max: no line of its own.
    }
    result.per_run_mu_c.push_back(mc);
    result.per_run_phi_c.push_back(pc);
  }
  auto mean_interval = [&](const std::vector<double>& all) {
    const std::vector<double> v = finite(all);
    Interval iv;
    if (v.size() < 2) return iv;
    double m = 0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    const double k = static_cast<double>(v.size());
    const double half =
        gsl_cdf_tdist_Pinv(0.5 * (1.0 + options.confidence), k - 1.0) * sample_std(v) / std::sqrt(k);
    iv.lo = m - half, iv.hi = m + half, iv.defined = true;
    return iv;
  };
  result.per_run_mu_c_mean = mean_interval(result.per_run_mu_c);
  result.per_run_phi_c_mean = mean_interval(result.per_run_phi_c);
  // The chi^2 test of the per-run spread against the reported standard error (bootstrap.hpp).
  const bool t_method = result.interval_method == "t";
  auto too_spread = [&](const std::vector<double>& all, double sigma) {
    const std::vector<double> v = finite(all);
    if (v.size() < 2 || !(sigma > 0) || !std::isfinite(sigma)) return false;
    const double k = static_cast<double>(v.size());
    const double sdev = sample_std(v);
    const double stat = (k - 1.0) * sdev * sdev / (k * sigma * sigma);
    return gsl_cdf_chisq_Q(stat, k - 1.0) < kStationarityLevel;
  };
  const double sigma_mu = t_method ? fit.mu.intercept_stderr : result.mu_c_std;
  const double sigma_phi = t_method ? fit.phi.intercept_stderr : result.phi_c_std;
  if (too_spread(result.per_run_mu_c, sigma_mu) || too_spread(result.per_run_phi_c, sigma_phi)) {
    result.stationarity_warning = true;
    auto range = [](const std::vector<double>& all) {
      const std::vector<double> v = finite(all);
      if (v.empty()) return std::string("none");
      const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.4g to %.4g", *lo, *hi);
      return std::string(buf);
    };
    result.note =
        (result.note.empty() ? "" : result.note + "; ") + "the " +
        std::to_string(result.per_run_mu_c.size()) + " replicates fitted one by one give mu_c " +
        range(result.per_run_mu_c) + " and phi_c " + range(result.per_run_phi_c) +
        ", more than the interval allows: they may not be replicates of one steady state (time "
        "blocks of a run still drifting through its window), or their rows are more correlated than "
        "the interval assumes; per_replicate's mean interval is the safer one";
  }
}

}  // namespace

BootstrapScheme parse_scheme(const std::string& name) {
  if (name == "auto") return BootstrapScheme::kAuto;
  if (name == "block") return BootstrapScheme::kMovingBlock;
  if (name == "iid") return BootstrapScheme::kIid;
  if (name == "replicates") return BootstrapScheme::kReplicates;
  throw std::invalid_argument("bootstrap scheme '" + name + "': expected auto, block, iid or replicates");
}

std::string to_string(BootstrapScheme s) {
  switch (s) {
    case BootstrapScheme::kMovingBlock:
      return "moving-block";
    case BootstrapScheme::kIid:
      return "iid";
    case BootstrapScheme::kReplicates:
      return "replicates";
    case BootstrapScheme::kAuto:
      break;
  }
  return "auto";
}

double quantile(std::vector<double> values, double p) {
  if (values.empty()) return base::kNaN;
  std::sort(values.begin(), values.end());
  const double h = (static_cast<double>(values.size()) - 1.0) * p;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (h - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

BootstrapResult bootstrap_sqrt_j(const FitData& data, const SqrtJFit& fit, const SqrtJOptions& fit_options,
                                 const BootstrapOptions& options) {
  BootstrapResult result;
  if (options.replicates < 1) throw std::invalid_argument("bootstrap: replicates must be >= 1");
  if (!(options.confidence > 0.0 && options.confidence < 1.0))
    throw std::invalid_argument("bootstrap: confidence must lie in (0, 1)");

  // The rows below J_max, grouped by run, each group in y order (FitData keeps runs sorted by y).
  const int n_runs = static_cast<int>(data.runs.size());
  std::vector<std::vector<std::size_t>> groups(n_runs);
  for (std::size_t k = 0; k < fit.rows.size(); ++k)
    groups[data.run[fit.rows[k]]].push_back(k);  // positions in fit.rows

  BootstrapScheme scheme = options.scheme;
  if (scheme == BootstrapScheme::kAuto) {
    const bool all_y =
        std::all_of(data.runs.begin(), data.runs.end(), [](const RunInfo& r) { return r.has_y; });
    scheme = all_y ? BootstrapScheme::kMovingBlock : BootstrapScheme::kIid;
  }
  result.scheme = scheme;
  const std::size_t n = fit.rows.size();

  // Block length in rows, per run.
  result.block_rows.assign(n_runs, 1);
  int blocks_available = 0;
  if (scheme == BootstrapScheme::kMovingBlock) {
    for (int r = 0; r < n_runs; ++r) {
      const RunInfo& info = data.runs[r];
      const auto nr = static_cast<double>(groups[r].size());
      if (groups[r].empty()) continue;
      if (!info.has_y)
        throw std::invalid_argument("bootstrap: moving-block scheme needs y_m in run '" + info.name + "'");
      double length = options.block_length_m > 0 ? options.block_length_m : 3.0 * info.d_p;
      int rows;
      if (length > 0 && info.bin_spacing > 0) {
        rows = static_cast<int>(std::ceil(length / info.bin_spacing - 1e-9));
      } else {
        rows = static_cast<int>(std::ceil(std::cbrt(nr)));
        result.note = "block length ceil(n^(1/3)) rows: no d_p_m scalar and no --block-length given";
      }
      result.block_rows[r] = std::clamp(rows, 1, static_cast<int>(nr));
      blocks_available += static_cast<int>(std::ceil(nr / result.block_rows[r]));
    }
  } else if (scheme == BootstrapScheme::kIid) {
    blocks_available = static_cast<int>(n);
  } else {
    for (int r = 0; r < n_runs; ++r) blocks_available += groups[r].empty() ? 0 : 1;
  }
  if (n < 3 || blocks_available < 2 || !(fit.j_hi > fit.j_lo)) {
    result.note = "undefined: " + std::to_string(n) + " rows in " + std::to_string(blocks_available) +
                  " independent blocks are too few to resample";
    return result;
  }

  std::vector<double> s(n), mu(n), phi(n);
  for (std::size_t k = 0; k < n; ++k) {
    s[k] = std::sqrt(data.J[fit.rows[k]]);
    mu[k] = data.mu[fit.rows[k]];
    phi[k] = data.phi[fit.rows[k]];
  }
  const EivErrors sd = fit_options.errors_in_variables ? eiv_errors(data, fit.rows) : EivErrors{};

  const int B = options.replicates;
  std::vector<double> mu_c(B, NAN), phi_c(B, NAN), mu_a(B, NAN), phi_b(B, NAN);
  auto replicate = [&](int b) {
    std::mt19937_64 rng(splitmix64(options.seed ^ splitmix64(static_cast<std::uint64_t>(b))));
    std::vector<double> w(n, 0.0);
    if (scheme == BootstrapScheme::kIid) {
      std::uniform_int_distribution<std::size_t> pick(0, n - 1);
      for (std::size_t k = 0; k < n; ++k) w[pick(rng)] += 1.0;
    } else if (scheme == BootstrapScheme::kMovingBlock) {
      for (int r = 0; r < n_runs; ++r) {
        const auto& g = groups[r];
        if (g.empty()) continue;
        const std::size_t L = static_cast<std::size_t>(result.block_rows[r]);
        // Circular blocks (Politis & Romano 1992): a block may wrap from the top row to the bottom one, so
        // every row is drawn equally often. Plain moving blocks under-sample the first and last L - 1
        // rows, and the deepest rows (smallest J) carry the most leverage on the intercept.
        std::uniform_int_distribution<std::size_t> start(0, g.size() - 1);
        std::size_t filled = 0;
        while (filled < g.size()) {
          const std::size_t s0 = start(rng);
          for (std::size_t j = 0; j < L && filled < g.size(); ++j, ++filled) w[g[(s0 + j) % g.size()]] += 1.0;
        }
      }
    } else {  // whole runs
      std::vector<int> nonempty;
      for (int r = 0; r < n_runs; ++r)
        if (!groups[r].empty()) nonempty.push_back(r);
      std::uniform_int_distribution<std::size_t> pick(0, nonempty.size() - 1);
      for (std::size_t k = 0; k < nonempty.size(); ++k)
        for (std::size_t pos : groups[nonempty[pick(rng)]]) w[pos] += 1.0;
    }
    try {
      const auto [fm, fp] = fit_lines(s, mu, phi, sd, w, fit_options);
      mu_c[b] = fm.intercept;
      mu_a[b] = fm.slope;
      phi_c[b] = fp.intercept;
      phi_b[b] = fp.slope;
    } catch (const std::invalid_argument&) {
      // A resample with a single distinct J cannot be fitted; it is left out and counted.
    }
  };
  int threads = options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::clamp(threads, 1, B);
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      for (int b = t; b < B; b += threads) replicate(b);
    });
  for (auto& th : pool) th.join();

  result.mu_c_samples = finite(mu_c);
  result.phi_c_samples = finite(phi_c);
  result.replicates = static_cast<int>(result.mu_c_samples.size());
  // Expanded percentile interval (Hesterberg 2015): plain percentile intervals are too narrow for small
  // samples, here the number k of independent blocks (rows for iid, runs for replicates). The tail
  // probability is replaced by Phi(-sqrt(k/(k-1)) t_{k-1, 1-alpha/2}), which reproduces the t interval for
  // a mean; with many blocks it tends to the plain percentile.
  const double k = static_cast<double>(blocks_available);
  const double t = gsl_cdf_tdist_Pinv(0.5 * (1.0 + options.confidence), k - 1.0);
  const double a = gsl_cdf_ugaussian_P(-std::sqrt(k / (k - 1.0)) * t);
  result.effective_blocks = blocks_available;
  auto interval = [&](const std::vector<double>& v) {
    Interval iv;
    if (v.size() < 2) return iv;
    iv.lo = quantile(v, a);
    iv.hi = quantile(v, 1.0 - a);
    iv.defined = true;
    return iv;
  };
  result.mu_c = interval(result.mu_c_samples);
  result.phi_c = interval(result.phi_c_samples);
  result.mu_slope = interval(finite(mu_a));
  result.phi_slope = interval(finite(phi_b));
  result.mu_c_std = sample_std(result.mu_c_samples);
  result.phi_c_std = sample_std(result.phi_c_samples);
  if (blocks_available < kMinPercentileBlocks) {
    // With k < 5 blocks the expanded tail probability a is ~0 (k = 2: 1e-30), so the interval is the
    // replicates' min-max, which collapses onto the estimate when the few blocks allow few distinct
    // resamples. Fall back to the regression's t interval (n - 2 degrees of freedom): stated, and narrower
    // than the truth for correlated rows.
    const double tq = gsl_cdf_tdist_Pinv(0.5 * (1.0 + options.confidence), static_cast<double>(n) - 2.0);
    auto t_interval = [&](const LineFit& f, double value, double stderr_) {
      Interval iv;
      if (!f.stderr_defined || !std::isfinite(stderr_) || n < 3) return iv;
      iv.lo = value - tq * stderr_, iv.hi = value + tq * stderr_, iv.defined = true;
      return iv;
    };
    result.mu_c = t_interval(fit.mu, fit.mu.intercept, fit.mu.intercept_stderr);
    result.phi_c = t_interval(fit.phi, fit.phi.intercept, fit.phi.intercept_stderr);
    result.mu_slope = t_interval(fit.mu, fit.mu.slope, fit.mu.slope_stderr);
    result.phi_slope = t_interval(fit.phi, fit.phi.slope, fit.phi.slope_stderr);
    result.interval_method = "t";
    result.note = (result.note.empty() ? "" : result.note + "; ") + std::to_string(blocks_available) +
                  " independent blocks (< " + std::to_string(kMinPercentileBlocks) +
                  "): the bootstrap's expanded percentile interval would be the replicates' range; the "
                  "interval is the regression's t interval (" +
                  std::to_string(n - 2) + " degrees of freedom), which ignores the rows' correlation";
  }
  if (scheme == BootstrapScheme::kReplicates)
    per_run_fits(s, mu, phi, sd, groups, fit, fit_options, options, result);
  return result;
}

}  // namespace rheobed::fits
