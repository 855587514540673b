// Block bootstrap on profiles with propagated, correlated noise; reproducibility.
#include <gtest/gtest.h>

#include <gsl/gsl_cdf.h>

#include <cmath>

#include "fit_test_util.hpp"
#include "rheobed/fits/bootstrap.hpp"
#include "rheobed/fits/synthetic.hpp"

using namespace rheobed;
using namespace rheobed::fits;

namespace {
constexpr double kMuC = 0.30, kA = 2.0, kPhiC = 0.585, kB = -0.5;
double mu_law(double J) {
  return kMuC + kA * std::sqrt(J);
}
double phi_law(double J) {
  return kPhiC + kB * std::sqrt(J);
}

ManufacturedSetup manufactured() {
  ManufacturedSetup s;
  s.rows = 240;
  s.height = 0.024;  // bins of 0.1 mm
  s.j_top = 3e-2;
  s.j_decay_length = 0.006;
  s.particle_diameter = 0.5e-3;  // blocks of 3 d_p = 15 bins
  return s;
}
}  // namespace

// Noise injected in tau, gamma_dot and p_p (so J is noisy and mu, J share p_p's error), correlated over
// ~0.3 mm (3 bins), 200 replicates: the moving-block bootstrap intervals must cover >= 85 %.
TEST(BlockBootstrap, CoverageWithPropagatedCorrelatedNoise) {
  const rheology::Profile truth = law_profile(manufactured(), mu_law, phi_law);
  const int R = 200;
  int cover_mu = 0, cover_phi = 0, cover_mu_cov = 0, cover_mu_iid = 0;
  for (int rep = 0; rep < R; ++rep) {
    const NoiseModel noise{.tau = 0.03,
                           .gamma_dot = 0.05,
                           .p_p = 0.03,
                           .phi = 0.004,
                           .correlation_length = 0.3e-3,
                           .seed = 5000u + rep};
    const FitData d = collect({add_noise(truth, noise, 0.39)});
    const SqrtJOptions o{.j_max = 1e-2};
    const SqrtJFit f = fit_sqrt_j(d, o);
    const BootstrapResult bs = bootstrap_sqrt_j(d, f, o, {.replicates = 300, .seed = 9u + rep, .threads = 2});
    ASSERT_EQ(bs.scheme, BootstrapScheme::kMovingBlock);
    ASSERT_EQ(bs.block_rows[0], 15);
    const BootstrapResult iid = bootstrap_sqrt_j(
        d, f, o, {.replicates = 300, .seed = 9u + rep, .scheme = BootstrapScheme::kIid, .threads = 2});
    cover_mu += bs.mu_c.lo <= kMuC && kMuC <= bs.mu_c.hi;
    cover_phi += bs.phi_c.lo <= kPhiC && kPhiC <= bs.phi_c.hi;
    cover_mu_iid += iid.mu_c.lo <= kMuC && kMuC <= iid.mu_c.hi;
    cover_mu_cov += std::abs(f.mu.intercept - kMuC) <= 1.96 * f.mu.intercept_stderr;
  }
  std::printf(
      "propagated correlated noise, %d replicates: 95%% coverage of mu_c: block bootstrap %.3f, "
      "iid bootstrap %.3f, ceres covariance %.3f; phi_c block bootstrap %.3f\n",
      R, cover_mu / double(R), cover_mu_iid / double(R), cover_mu_cov / double(R), cover_phi / double(R));
  EXPECT_GE(cover_mu, 0.85 * R);
  EXPECT_GE(cover_phi, 0.85 * R);
  EXPECT_LE(cover_mu, 0.995 * R);
}

TEST(BlockBootstrap, ReproducibleAndIndependentOfThreads) {
  const rheology::Profile truth = law_profile(manufactured(), mu_law, phi_law);
  const FitData d = collect({add_noise(truth, {.tau = 0.03, .p_p = 0.03, .seed = 3}, 0.39)});
  const SqrtJFit f = fit_sqrt_j(d, {});
  const BootstrapResult a = bootstrap_sqrt_j(d, f, {}, {.replicates = 200, .seed = 42, .threads = 1});
  const BootstrapResult b = bootstrap_sqrt_j(d, f, {}, {.replicates = 200, .seed = 42, .threads = 2});
  const BootstrapResult c = bootstrap_sqrt_j(d, f, {}, {.replicates = 200, .seed = 43, .threads = 2});
  EXPECT_EQ(a.mu_c_samples, b.mu_c_samples);
  EXPECT_EQ(a.mu_c.lo, b.mu_c.lo);
  EXPECT_NE(a.mu_c_samples, c.mu_c_samples);
}

TEST(BlockBootstrap, BlockLengthFromOptionOrFallback) {
  ManufacturedSetup s = manufactured();
  rheology::Profile p = law_profile(s, mu_law, phi_law);
  const FitData d = collect({p});
  const SqrtJFit f = fit_sqrt_j(d, {});
  const BootstrapResult custom = bootstrap_sqrt_j(d, f, {}, {.replicates = 20, .block_length_m = 1e-3});
  EXPECT_EQ(custom.block_rows[0], 10);
  p.scalars.erase("d_p_m");
  const FitData nd = collect({p});
  const BootstrapResult fallback = bootstrap_sqrt_j(nd, fit_sqrt_j(nd, {}), {}, {.replicates = 20});
  // Without d_p the block is n^(1/3) rows, rounded up: 174 rows below J_max, 5.58^3 = 174, so 6 rows (the
  // number worked by hand, not by the formula under test; mutation: rounding down gives 5, n^(1/2) 14).
  ASSERT_EQ(f.rows.size(), 174u);
  EXPECT_EQ(fallback.block_rows[0], 6);
  EXPECT_NE(fallback.note.find("n^(1/3)"), std::string::npos);
}

// Time-block replicates: whole runs are resampled.
TEST(BlockBootstrap, ReplicateScheme) {
  const rheology::Profile truth = law_profile(manufactured(), mu_law, phi_law);
  std::vector<rheology::Profile> runs;
  for (int k = 0; k < 8; ++k)
    runs.push_back(add_noise(truth, {.tau = 0.02, .p_p = 0.02, .seed = 100u + k}, 0.39));
  const FitData d = collect(runs);
  const SqrtJFit f = fit_sqrt_j(d, {});
  const BootstrapResult bs =
      bootstrap_sqrt_j(d, f, {}, {.replicates = 300, .seed = 1, .scheme = BootstrapScheme::kReplicates});
  EXPECT_EQ(bs.scheme, BootstrapScheme::kReplicates);
  EXPECT_TRUE(bs.mu_c.defined);
  EXPECT_LT(bs.mu_c.lo, f.mu.intercept);
  EXPECT_GT(bs.mu_c.hi, f.mu.intercept);
  // A single run cannot be resampled as replicates.
  const FitData one = collect({runs[0]});
  EXPECT_FALSE(bootstrap_sqrt_j(one, fit_sqrt_j(one, {}), {},
                                {.replicates = 10, .scheme = BootstrapScheme::kReplicates})
                   .mu_c.defined);
}

// Fewer than kMinPercentileBlocks independent blocks (here 3 replicate runs): the expanded percentile
// interval would be the replicates' min-max, so the regression's t interval is reported instead, stated.
// Mutation (tried): without the fallback, interval_method stays "expanded percentile" and the interval is
// the 3-run replicates' range.
TEST(BlockBootstrap, FewBlocksFallBackToTheStatedTInterval) {
  const rheology::Profile truth = law_profile(manufactured(), mu_law, phi_law);
  std::vector<rheology::Profile> runs;
  for (int k = 0; k < 3; ++k)
    runs.push_back(add_noise(truth, {.tau = 0.02, .p_p = 0.02, .seed = 200u + k}, 0.39));
  const FitData d = collect(runs);
  const SqrtJFit f = fit_sqrt_j(d, {});
  const BootstrapResult bs =
      bootstrap_sqrt_j(d, f, {}, {.replicates = 200, .seed = 1, .scheme = BootstrapScheme::kReplicates});
  EXPECT_EQ(bs.effective_blocks, 3);
  EXPECT_EQ(bs.interval_method, "t");
  EXPECT_NE(bs.note.find("t interval"), std::string::npos) << bs.note;
  ASSERT_TRUE(bs.mu_c.defined);
  const double n = static_cast<double>(f.rows.size());
  const double half = 0.5 * (bs.mu_c.hi - bs.mu_c.lo);
  EXPECT_NEAR(0.5 * (bs.mu_c.hi + bs.mu_c.lo), f.mu.intercept, 1e-12);
  EXPECT_NEAR(half / f.mu.intercept_stderr, gsl_cdf_tdist_Pinv(0.975, n - 2), 1e-9);
  // With 8 runs the bootstrap interval stands.
  for (int k = 3; k < 8; ++k)
    runs.push_back(add_noise(truth, {.tau = 0.02, .p_p = 0.02, .seed = 200u + k}, 0.39));
  const FitData d8 = collect(runs);
  EXPECT_EQ(bootstrap_sqrt_j(d8, fit_sqrt_j(d8, {}), {},
                             {.replicates = 50, .seed = 1, .scheme = BootstrapScheme::kReplicates})
                .interval_method,
            "expanded percentile");
}

// Time blocks that are not replicates of one steady state: four runs on laws whose mu_c drifts 0.26 ->
// 0.32 (a bed still slowing down through its window, as the sticking DNS runs at d_p/lambda = 6 in
// docs/reference-runs.md "The time step at a fixed grid"), with small independent noise. Truth: each
// run's own law (manufactured). Each run fitted alone recovers its own mu_c, their mean's interval covers
// the mean 0.29 and the warning is raised; the pooled t interval does not cover the blocks' spread.
// Stationary replicates (the same law, independent noise) raise no warning.
// Mutation (tried): each run "fitted alone" on all rows (w = 1 everywhere) gives four equal estimates, no
// spread and no warning, and the per-run and warning assertions fail.
TEST(BlockBootstrap, ReplicatesThatDriftAreFlagged) {
  std::vector<rheology::Profile> drifting;
  for (int k = 0; k < 4; ++k) {
    const double muc = 0.26 + 0.02 * k;
    const auto mu = [muc](double J) { return muc + kA * std::sqrt(J); };
    drifting.push_back(
        add_noise(law_profile(manufactured(), mu, phi_law), {.tau = 0.005, .seed = 300u + k}, 0.39));
  }
  const FitData d = collect(drifting);
  const SqrtJFit f = fit_sqrt_j(d, {});
  const BootstrapResult bs =
      bootstrap_sqrt_j(d, f, {}, {.replicates = 200, .seed = 1, .scheme = BootstrapScheme::kReplicates});
  ASSERT_EQ(bs.per_run_mu_c.size(), 4u);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(bs.per_run_mu_c[k], 0.26 + 0.02 * k, 0.005) << k;
  ASSERT_TRUE(bs.per_run_mu_c_mean.defined);
  EXPECT_LT(bs.per_run_mu_c_mean.lo, 0.29);
  EXPECT_GT(bs.per_run_mu_c_mean.hi, 0.29);
  EXPECT_GT(bs.per_run_mu_c_mean.hi - bs.per_run_mu_c_mean.lo, 4 * (bs.mu_c.hi - bs.mu_c.lo));
  EXPECT_TRUE(bs.stationarity_warning);
  EXPECT_NE(bs.note.find("steady state"), std::string::npos) << bs.note;

  const rheology::Profile truth = law_profile(manufactured(), mu_law, phi_law);
  for (int runs : {4, 8}) {
    std::vector<rheology::Profile> steady;
    for (int k = 0; k < runs; ++k)
      steady.push_back(add_noise(truth, {.tau = 0.02, .p_p = 0.02, .seed = 400u + k}, 0.39));
    const FitData ds = collect(steady);
    const BootstrapResult bss = bootstrap_sqrt_j(
        ds, fit_sqrt_j(ds, {}), {}, {.replicates = 200, .seed = 1, .scheme = BootstrapScheme::kReplicates});
    EXPECT_EQ(bss.per_run_mu_c.size(), static_cast<std::size_t>(runs));
    EXPECT_FALSE(bss.stationarity_warning) << runs << " runs: " << bss.note;
  }
}

TEST(Quantile, Type7) {
  EXPECT_DOUBLE_EQ(quantile({3, 1, 2, 4}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile({3, 1, 2, 4}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile({3, 1, 2, 4}, 1.0), 4.0);
  EXPECT_TRUE(std::isnan(quantile({}, 0.5)));
}
