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
