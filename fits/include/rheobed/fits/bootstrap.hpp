// Bootstrap confidence intervals for the sqrt(J) regression that respect the correlations of profile data
// (DESIGN.md §4): mu = tau/p_p and J = eta_f gamma_dot/p_p share p_p's error, and neighbouring bins are
// correlated (coarse-graining windows of ~3 d_p, overlapping PIV windows), so ceres::Covariance's
// independent-error intervals are too narrow.
//
// Schemes:
//   kMovingBlock  circular moving blocks (Kuensch 1989; Politis & Romano 1992) within each run, over its rows
//   below J_max in y order: blocks of L
//                 consecutive rows, L = ceil(block length / bin spacing) with the block length 3 d_p by
//                 default (d_p from the Profile scalar d_p_m; without it L = ceil(n^(1/3)) rows, noted);
//   kIid          ordinary resampling of rows (runs without y: the rows are independent samples);
//   kReplicates   whole runs resampled (time-block replicates of one DNS run: one Profile per time block);
//   kAuto         kMovingBlock when every run has y, kIid otherwise.
// Each replicate refits with the same options (robust loss included) through the same Ceres code, with
// the resampling expressed as row multiplicities. Replicate b uses its own generator seeded from
// (seed, b), so results are reproducible and independent of the thread count.
// Intervals: expanded percentile (Hesterberg 2015) with the number of independent blocks as the sample
// size, which corrects the narrowness of plain percentile intervals when there are few blocks; with fewer
// than kMinPercentileBlocks blocks, the regression's t interval instead (stated); defined only when the
// data allow >= 2 blocks and >= 3 rows (else flagged).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rheobed/base/constants.hpp"
#include "rheobed/fits/sqrt_j.hpp"

namespace rheobed::fits {

enum class BootstrapScheme { kAuto, kMovingBlock, kIid, kReplicates };
BootstrapScheme parse_scheme(const std::string& name);  // auto, block, iid, replicates
std::string to_string(BootstrapScheme s);

struct BootstrapOptions {
  int replicates = 1000;
  std::uint64_t seed = 20261214;
  BootstrapScheme scheme = BootstrapScheme::kAuto;
  double block_length_m = 0.0;  // 0: 3 d_p (or n^(1/3) rows without d_p)
  double confidence = 0.95;
  int threads = 0;  // 0: std::thread::hardware_concurrency()
};

struct Interval {
  double lo = base::kNaN;
  double hi = base::kNaN;
  bool defined = false;
};

// Below this many independent blocks the expanded percentile interval degenerates (its tail probability
// vanishes): the intervals are then the regression's t intervals, interval_method "t", with a note.
inline constexpr int kMinPercentileBlocks = 5;

struct BootstrapResult {
  Interval mu_c, phi_c, mu_slope, phi_slope;
  double mu_c_std = base::kNaN;  // spread of the replicates
  double phi_c_std = base::kNaN;
  int replicates = 0;                               // replicates that gave a fit
  BootstrapScheme scheme = BootstrapScheme::kAuto;  // the scheme used (never kAuto)
  std::vector<int> block_rows;                      // block length in rows, per run (1 for iid)
  int effective_blocks = 0;  // k: independent blocks resampled (rows for iid, runs for replicates)
  std::string note;          // why the intervals are undefined, how L was chosen, or the t fallback
  std::string interval_method = "expanded percentile";  // or "t" (fewer than kMinPercentileBlocks blocks)
  std::vector<double> mu_c_samples, phi_c_samples;      // the replicate estimates
  // kReplicates only: each run fitted alone (its rows below J_max, the pooled fit's options; NaN where
  // its rows cannot be fitted), and the t interval of their mean (k - 1 degrees of freedom). The pooled
  // intervals assume the runs are replicates of one steady state; time blocks of a run still drifting
  // through its window (a bed slowing down) spread here while the pooled regression's t interval does not
  // see it. stationarity_warning is set (and the note extended) when the per-run estimates of mu_c or
  // phi_c spread more than the reported standard error allows: (k - 1) s^2 / (k sigma^2) against
  // chi^2_{k-1} at kStationarityLevel, sigma the regression's standard error of the intercept (the t
  // interval, k < kMinPercentileBlocks) or the bootstrap's spread (which already holds the runs' spread).
  std::vector<double> per_run_mu_c, per_run_phi_c;
  Interval per_run_mu_c_mean, per_run_phi_c_mean;
  bool stationarity_warning = false;
};

inline constexpr double kStationarityLevel = 0.01;

BootstrapResult bootstrap_sqrt_j(const FitData& data, const SqrtJFit& fit, const SqrtJOptions& fit_options,
                                 const BootstrapOptions& options);

// Type-7 (linear interpolation) quantile of unsorted values; NaN for an empty set.
double quantile(std::vector<double> values, double p);

}  // namespace rheobed::fits
