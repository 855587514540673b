// The sqrt(J) regression: exactness, the Boyer bias, uncertainty calibration and extreme inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fit_test_util.hpp"
#include "rheobed/fits/bootstrap.hpp"
#include "rheobed/fits/sqrt_j.hpp"
#include "rheobed/rheology/correlations.hpp"

using namespace rheobed;
using namespace rheobed::fits;
using fits::testing::log_uniform;
using fits::testing::points;

TEST(SqrtJ, NoiseFreeLawIsRecoveredToRoundOff) {
  const double mu_c = 0.27, a = 1.7, phi_c = 0.59, b = -0.45;
  const auto J = log_uniform(1e-6, 5e-2, 80);
  std::vector<double> mu, phi;
  for (double j : J) {
    mu.push_back(mu_c + a * std::sqrt(j));
    phi.push_back(phi_c + b * std::sqrt(j));
  }
  const SqrtJFit f = fit_sqrt_j(points(J, mu, phi), {.j_max = 1e-2});
  // >= 6 correct digits is the requirement; the problem is linear, so expect ~12.
  EXPECT_NEAR(f.mu.intercept, mu_c, 1e-12);
  EXPECT_NEAR(f.mu.slope, a, 1e-10);
  EXPECT_NEAR(f.phi.intercept, phi_c, 1e-12);
  EXPECT_NEAR(f.phi.slope, b, 1e-10);
  EXPECT_LT(f.j_hi, 1e-2);
  EXPECT_GT(f.rows.size(), 50u);
  EXPECT_TRUE(f.mu.stderr_defined);
  EXPECT_LT(f.mu.intercept_stderr, 1e-12);
  // The robust path (one residual block per point) gives the same answer.
  const SqrtJFit r = fit_sqrt_j(points(J, mu, phi), {.j_max = 1e-2, .loss = {LossKind::kHuber, 0.01}});
  EXPECT_NEAR(r.mu.intercept, mu_c, 1e-10);
}

// DESIGN.md §4: on noise-free Boyer data the asymptote is biased low in mu_c, not in phi_c.
TEST(SqrtJ, BiasOnBoyerShapedDataIsAsDocumented) {
  const rheology::Boyer2011 boyer;
  auto fit_on = [&](double lo, double hi) {
    const auto J = log_uniform(lo, hi, 400);
    std::vector<double> mu, phi;
    for (double j : J) {
      mu.push_back(boyer.mu(j));
      phi.push_back(boyer.phi(j));
    }
    return fit_sqrt_j(points(J, mu, phi), {.j_max = hi * 1.0001});
  };
  const SqrtJFit wide = fit_on(1e-5, 1e-2);
  EXPECT_NEAR(wide.mu.intercept, 0.300, 0.0025);
  EXPECT_NEAR(wide.phi.intercept, 0.5845, 0.0005);
  const SqrtJFit narrow = fit_on(1e-6, 1e-3);
  EXPECT_NEAR(narrow.mu.intercept, 0.314, 0.002);
  EXPECT_LT(narrow.mu.intercept, boyer.mu1);
}

// Independent Gaussian noise in mu and phi, 200 replicates: the 95 % intervals cover the truth in 90-99 %
// of them, and the Ceres standard error matches the spread of the estimates within 20 %.
TEST(SqrtJ, UncertaintyIsCalibratedOnIndependentNoise) {
  const double mu_c = 0.3, a = 2.0, phi_c = 0.585, b = -0.5, s_mu = 0.01, s_phi = 0.004;
  const auto J = log_uniform(1e-5, 1e-2, 60);
  const int R = 200;
  int cover_mu = 0, cover_phi = 0, cover_mu_cov = 0;
  std::vector<double> est_mu, est_phi;
  double se_mu = 0, se_phi = 0;
  for (int rep = 0; rep < R; ++rep) {
    std::mt19937_64 rng(1000 + rep);
    std::normal_distribution<double> n01(0, 1);
    std::vector<double> mu, phi;
    for (double j : J) {
      mu.push_back(mu_c + a * std::sqrt(j) + s_mu * n01(rng));
      phi.push_back(phi_c + b * std::sqrt(j) + s_phi * n01(rng));
    }
    const FitData d = points(J, mu, phi);
    const SqrtJOptions o{.j_max = 1e-2};
    const SqrtJFit f = fit_sqrt_j(d, o);
    const BootstrapResult bs =
        bootstrap_sqrt_j(d, f, o, {.replicates = 400, .seed = 77u + rep, .threads = 2});
    ASSERT_EQ(bs.scheme, BootstrapScheme::kIid);
    cover_mu += bs.mu_c.lo <= mu_c && mu_c <= bs.mu_c.hi;
    cover_phi += bs.phi_c.lo <= phi_c && phi_c <= bs.phi_c.hi;
    cover_mu_cov += std::abs(f.mu.intercept - mu_c) <= 1.96 * f.mu.intercept_stderr;
    est_mu.push_back(f.mu.intercept);
    est_phi.push_back(f.phi.intercept);
    se_mu += f.mu.intercept_stderr / R;
    se_phi += f.phi.intercept_stderr / R;
  }
  auto spread = [](const std::vector<double>& v) {
    double m = 0, s = 0;
    const auto n = static_cast<double>(v.size());
    for (double x : v) m += x / n;
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / (n - 1));
  };
  std::printf(
      "iid noise, %d replicates: bootstrap 95%% coverage mu_c %.3f phi_c %.3f, covariance %.3f; "
      "stderr/spread mu_c %.3f phi_c %.3f\n",
      R, cover_mu / double(R), cover_phi / double(R), cover_mu_cov / double(R), se_mu / spread(est_mu),
      se_phi / spread(est_phi));
  EXPECT_GE(cover_mu, 0.90 * R);
  EXPECT_LE(cover_mu, 0.99 * R);
  EXPECT_GE(cover_phi, 0.90 * R);
  EXPECT_LE(cover_phi, 0.99 * R);
  EXPECT_NEAR(se_mu / spread(est_mu), 1.0, 0.2);
  EXPECT_NEAR(se_phi / spread(est_phi), 1.0, 0.2);
}

TEST(SqrtJ, NoPointBelowJmaxNamesBoth) {
  const FitData d = points({0.02, 0.05, 0.3}, {0.5, 0.6, 0.9}, {0.5, 0.45, 0.3});
  try {
    fit_sqrt_j(d, {.j_max = 1e-2});
    FAIL() << "expected NoPointsBelowJmax";
  } catch (const NoPointsBelowJmax& e) {
    EXPECT_DOUBLE_EQ(e.j_max, 1e-2);
    EXPECT_DOUBLE_EQ(e.smallest_j, 0.02);
    const std::string m = e.what();
    EXPECT_NE(m.find("0.01"), std::string::npos) << m;
    EXPECT_NE(m.find("0.02"), std::string::npos) << m;
  }
}

TEST(SqrtJ, TwoPointsGiveAnExactLineWithUndefinedUncertainty) {
  const FitData d = points({1e-4, 4e-4}, {0.31, 0.32}, {0.58, 0.575});
  const SqrtJFit f = fit_sqrt_j(d, {});
  EXPECT_NEAR(f.mu.intercept, 0.30, 1e-12);  // 0.31 = c + a 0.01, 0.32 = c + a 0.02
  EXPECT_FALSE(f.mu.stderr_defined);
  EXPECT_TRUE(std::isnan(f.mu.intercept_stderr));
  EXPECT_NE(f.mu.stderr_note.find("undefined"), std::string::npos);
  const BootstrapResult bs = bootstrap_sqrt_j(d, f, {}, {.replicates = 50});
  EXPECT_FALSE(bs.mu_c.defined);
  EXPECT_TRUE(std::isnan(bs.mu_c.lo));
  // One point: no line at all.
  const SqrtJFit one = fit_sqrt_j(points({1e-4}, {0.31}, {0.58}), {});
  EXPECT_TRUE(std::isnan(one.mu.intercept));
}

TEST(SqrtJ, SensitivityTableCoversThresholds) {
  const rheology::Boyer2011 boyer;
  const auto J = log_uniform(1e-5, 3e-2, 200);
  std::vector<double> mu, phi;
  for (double j : J) {
    mu.push_back(boyer.mu(j));
    phi.push_back(boyer.phi(j));
  }
  const auto table = sqrt_j_sensitivity(points(J, mu, phi), {1e-6, 1e-3, 3e-3, 1e-2, 3e-2});
  ASSERT_EQ(table.size(), 5u);
  EXPECT_EQ(table[0].n, 0u);
  EXPECT_TRUE(std::isnan(table[0].mu_c));
  // Up to J_max = 1e-2 the bias grows with the window (mu_c falls); beyond it the contact term saturates
  // (J ~ I_0) and the trend turns, which is why the table is shown beside the full Boyer fit.
  EXPECT_GT(table[1].mu_c, table[2].mu_c);
  EXPECT_GT(table[2].mu_c, table[3].mu_c);
  EXPECT_EQ(table[4].n, 200u);
}

// York's line on the Pearson (1901) data with York's (1966) weights, the benchmark of York et al. (2004,
// Table I; Cantrell 2008): slope -0.4805, intercept 5.4799 (uncorrelated errors). Mutation (tried): W_i
// without the b^2 term (ordinary weighted least squares in y) gives slope -0.61.
TEST(York, PearsonYorkBenchmark) {
  const std::vector<double> X = {0.0, 0.9, 1.8, 2.6, 3.3, 4.4, 5.2, 6.1, 6.5, 7.4};
  const std::vector<double> Y = {5.9, 5.4, 4.4, 4.6, 3.5, 3.7, 2.8, 2.8, 2.4, 1.5};
  const std::vector<double> wX = {1000, 1000, 500, 800, 200, 80, 60, 20, 1.8, 1};
  const std::vector<double> wY = {1, 1.8, 4, 8, 20, 20, 70, 70, 100, 500};
  std::vector<double> sx, sy;
  for (std::size_t i = 0; i < X.size(); ++i)
    sx.push_back(1 / std::sqrt(wX[i])), sy.push_back(1 / std::sqrt(wY[i]));
  const LineFit f = fit_line_york(X, Y, sx, sy, {}, true);
  EXPECT_TRUE(f.converged);
  EXPECT_NEAR(f.slope, -0.4805, 5e-5);
  EXPECT_NEAR(f.intercept, 5.4799, 5e-5);
  EXPECT_TRUE(f.stderr_defined);
  // Multiplicities are duplicated points: each point twice gives the same line.
  std::vector<double> X2, Y2, sx2, sy2;
  for (int rep = 0; rep < 2; ++rep)
    for (std::size_t i = 0; i < X.size(); ++i)
      X2.push_back(X[i]), Y2.push_back(Y[i]), sx2.push_back(sx[i]), sy2.push_back(sy[i]);
  const LineFit d = fit_line_york(X2, Y2, sx2, sy2, {}, false);
  const LineFit w = fit_line_york(X, Y, sx, sy, std::vector<double>(X.size(), 2.0), false);
  EXPECT_NEAR(d.slope, w.slope, 1e-12);
  EXPECT_NEAR(d.intercept, w.intercept, 1e-12);
  EXPECT_THROW(fit_line_york(X, Y, std::vector<double>(X.size(), 0.0), sy, {}, false), std::invalid_argument);
}

// Noise in J as well as in mu and phi (sqrt(J) scattered by 30 % of itself, the stated J_std): ordinary
// least squares flattens the line, lifting mu_c (a rising line) and lowering phi_c (a falling one):
// regression dilution. The errors-in-variables fit is unbiased and its 95 % intervals (covariance and
// bootstrap) cover the truth. 200 replicates of 60 points. Measured: mu_c bias OLS +0.0088, York +0.0001;
// coverage OLS 0.440, York 0.935, York bootstrap 0.945; phi_c OLS bias -0.0021 and coverage 0.575, York
// 0.940. Mutation (tried): fit_sqrt_j ignoring errors_in_variables puts York's coverage at the OLS's.
TEST(SqrtJ, ErrorsInVariablesRemoveTheDilutionAndCover) {
  const double mu_c = 0.3, a = 2.0, phi_c = 0.585, b = -0.5, s_mu = 0.01, s_phi = 0.004, rel = 0.3;
  const auto J = log_uniform(1e-5, 1e-2, 60);
  const int R = 200;
  int cover_ols = 0, cover_york = 0, cover_boot = 0, cover_phi = 0, cover_phi_ols = 0;
  double bias_ols = 0, bias_york = 0, bias_phi_ols = 0;
  for (int rep = 0; rep < R; ++rep) {
    std::mt19937_64 rng(5000 + rep);
    std::normal_distribution<double> n01(0, 1);
    std::vector<double> Jo, mu, phi, Jsd, musd, phisd;
    for (double j : J) {
      const double x = std::sqrt(j), xo = x * (1 + rel * n01(rng));
      if (!(xo > 0)) continue;
      Jo.push_back(xo * xo);
      Jsd.push_back(2 * xo * rel * x);  // sqrt(J)'s error rel x, as J's: 2 sqrt(J) s_x
      mu.push_back(mu_c + a * x + s_mu * n01(rng));
      phi.push_back(phi_c + b * x + s_phi * n01(rng));
      musd.push_back(s_mu), phisd.push_back(s_phi);
    }
    rheology::Profile p;
    p.set_column("J", Jo), p.set_column("mu", mu), p.set_column("phi", phi);
    p.set_column("J_std", Jsd), p.set_column("mu_std", musd), p.set_column("phi_std", phisd);
    const FitData d = collect({p});
    const SqrtJFit ols = fit_sqrt_j(d, {.j_max = 1.0});
    const SqrtJOptions o{.j_max = 1.0, .errors_in_variables = true};
    const SqrtJFit f = fit_sqrt_j(d, o);
    const BootstrapResult bs =
        bootstrap_sqrt_j(d, f, o, {.replicates = 300, .seed = 91u + rep, .threads = 2});
    bias_ols += (ols.mu.intercept - mu_c) / R;
    bias_york += (f.mu.intercept - mu_c) / R;
    bias_phi_ols += (ols.phi.intercept - phi_c) / R;
    cover_ols += std::abs(ols.mu.intercept - mu_c) <= 1.96 * ols.mu.intercept_stderr;
    cover_york += std::abs(f.mu.intercept - mu_c) <= 1.96 * f.mu.intercept_stderr;
    cover_boot += bs.mu_c.lo <= mu_c && mu_c <= bs.mu_c.hi;
    cover_phi += std::abs(f.phi.intercept - phi_c) <= 1.96 * f.phi.intercept_stderr;
    cover_phi_ols += std::abs(ols.phi.intercept - phi_c) <= 1.96 * ols.phi.intercept_stderr;
  }
  std::printf(
      "noise in J (%.0f %% of sqrt J): mu_c bias OLS %+.4f York %+.4f; coverage OLS %.3f, York %.3f, "
      "York bootstrap %.3f; phi_c OLS bias %+.4f coverage %.3f, York %.3f\n",
      100 * rel, bias_ols, bias_york, cover_ols / double(R), cover_york / double(R), cover_boot / double(R),
      bias_phi_ols, cover_phi_ols / double(R), cover_phi / double(R));
  EXPECT_GT(bias_ols, 0.006);
  EXPECT_LT(bias_phi_ols, -0.0012);
  EXPECT_LT(std::abs(bias_york), 0.002);
  EXPECT_LT(cover_ols, 0.6 * R);
  EXPECT_LT(cover_phi_ols, 0.75 * R);
  EXPECT_GE(cover_york, 0.90 * R);
  EXPECT_LE(cover_york, 0.99 * R);
  EXPECT_GE(cover_boot, 0.88 * R);
  EXPECT_LE(cover_boot, 0.99 * R);
  EXPECT_GE(cover_phi, 0.90 * R);
  // Rows without the errors: one line naming the column.
  try {
    fit_sqrt_j(points(J, std::vector<double>(J.size(), 0.3), std::vector<double>(J.size(), 0.58)),
               {.j_max = 1.0, .errors_in_variables = true});
    ADD_FAILURE() << "expected an error naming J_std";
  } catch (const base::InputError& e) {
    EXPECT_EQ(e.field(), "J_std") << e.what();
  }
}
