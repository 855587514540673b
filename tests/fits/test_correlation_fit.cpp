// Full correlation fits, comparisons, the jamming exponent, the hydro/contact split and data cleaning.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fit_test_util.hpp"
#include "rheobed/fits/correlation_fit.hpp"
#include "rheobed/fits/diagnostics.hpp"
#include "rheobed/fits/synthetic.hpp"
#include "rheobed/rheology/two_phase.hpp"

using namespace rheobed;
using namespace rheobed::fits;
using fits::testing::log_uniform;
using fits::testing::points;

namespace {
// Boyer data with multiplicative (log-normal) noise: ln mu and ln phi perturbed by s_mu, s_phi.
FitData boyer_data(const rheology::Boyer2011& law, int n, double lo, double hi, double s_mu, double s_phi,
                   unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0, 1);
  const auto J = log_uniform(lo, hi, n);
  std::vector<double> mu, phi;
  for (double j : J) {
    mu.push_back(law.mu(j) * std::exp(s_mu * n01(rng)));
    phi.push_back(law.phi(j) * std::exp(s_phi * n01(rng)));
  }
  return points(J, mu, phi);
}
}  // namespace

TEST(BoyerFit, RecoversParametersWithinReportedErrors) {
  const rheology::Boyer2011 truth{0.28, 0.75, 0.004, 0.59};
  const rheology::Boyer2011 start{};  // the paper's constants as the starting point
  int within = 0, total = 0;
  for (unsigned seed = 1; seed <= 40; ++seed) {
    const FitData d = boyer_data(truth, 300, 1e-5, 1.0, 0.03, 0.01, seed);
    const CorrelationFit f = fit_boyer(d, {}, start);
    ASSERT_TRUE(f.converged) << f.note;
    ASSERT_TRUE(f.stderr_defined) << f.note;
    const double values[] = {truth.mu1, truth.mu2, truth.i0, truth.phi_c};
    const char* names[] = {"mu1", "mu2", "i0", "phi_c"};
    for (int k = 0; k < 4; ++k) {
      const auto& p = f.parameter(names[k]);
      if (seed == 1) {
        EXPECT_LT(std::abs(p.value - values[k]), 3.0 * p.stderr_) << names[k];
      }
      within += std::abs(p.value - values[k]) <= 1.96 * p.stderr_;
      ++total;
    }
    if (seed == 1) {
      EXPECT_NEAR(f.s_mu, 0.03, 0.006);  // the estimated residual scales are the noise levels
      EXPECT_NEAR(f.s_phi, 0.01, 0.002);
      EXPECT_EQ(f.correlation.size(), 4u);
      EXPECT_NEAR(f.correlation[0][0], 1.0, 1e-12);
    }
  }
  std::printf("Boyer fit: %d of %d parameter estimates within 1.96 reported errors\n", within, total);
  EXPECT_GE(within, 0.88 * total);
}

TEST(BoyerFit, NoiseFreeDataSpanningTenDecades) {
  const rheology::Boyer2011 truth{0.3, 0.7, 0.005, 0.585};
  const FitData d = boyer_data(truth, 200, 1e-6, 1e4, 0.0, 0.0, 1);
  const CorrelationFit f = fit_boyer(d, {}, {0.35, 0.6, 0.01, 0.6});
  EXPECT_NEAR(f.parameter("mu1").value, 0.3, 1e-6);
  EXPECT_NEAR(f.parameter("mu2").value, 0.7, 1e-6);
  EXPECT_NEAR(f.parameter("i0").value, 0.005, 1e-8);
  EXPECT_NEAR(f.parameter("phi_c").value, 0.585, 1e-8);
  EXPECT_LT(f.rms_log_mu, 1e-8);
}

TEST(BoyerFit, FixedAndPerRunParameters) {
  const rheology::Boyer2011 a{0.28, 0.7, 0.005, 0.59}, b{0.34, 0.7, 0.005, 0.59};
  const FitData da = boyer_data(a, 150, 1e-5, 1.0, 0.02, 0.01, 3);
  const FitData db = boyer_data(b, 150, 1e-5, 1.0, 0.02, 0.01, 4);
  rheology::Profile pa, pb;
  for (auto [d, p] : {std::pair{&da, &pa}, std::pair{&db, &pb}}) {
    p->set_column("J", d->J);
    p->set_column("mu", d->mu);
    p->set_column("phi", d->phi);
  }
  const FitData both = collect({pa, pb}, {"A", "B"});
  const CorrelationFit f = fit_boyer(both, {.fixed = {{"mu2", 0.7}}, .per_run = {"mu1"}});
  EXPECT_TRUE(f.parameter("mu2").fixed);
  EXPECT_DOUBLE_EQ(f.parameter("mu2").value, 0.7);
  EXPECT_NEAR(f.parameter("mu1[A]").value, 0.28, 4 * f.parameter("mu1[A]").stderr_);
  EXPECT_NEAR(f.parameter("mu1[B]").value, 0.34, 4 * f.parameter("mu1[B]").stderr_);
  EXPECT_EQ(f.free_names.size(), 4u);  // mu1[A], mu1[B], i0, phi_c (phi_c shared across runs)
  EXPECT_NEAR(boyer_from(f, 1).mu1, f.parameter("mu1[B]").value, 0);
  EXPECT_THROW(fit_boyer(both, {.fixed = {{"mu3", 1.0}}}), std::invalid_argument);
}

TEST(MorrisFit, RecoversParameters) {
  rheology::MorrisBoulay1999 truth;
  truth.k_s = 0.12;
  truth.k_n = 0.9;
  truth.phi_m = 0.64;
  const auto J = log_uniform(1e-5, 1.0, 300);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01(0, 1);
  std::vector<double> mu, phi;
  for (double j : J) {
    mu.push_back(truth.mu(j) * std::exp(0.02 * n01(rng)));
    phi.push_back(truth.phi(j) * std::exp(0.01 * n01(rng)));
  }
  const CorrelationFit f = fit_morris(points(J, mu, phi), {});
  for (auto [name, v] : {std::pair{"k_s", 0.12}, std::pair{"k_n", 0.9}, std::pair{"phi_m", 0.64}})
    EXPECT_LT(std::abs(f.parameter(name).value - v), 3.5 * f.parameter(name).stderr_) << name;
  // The fitted law reproduces the data better than the paper's constants.
  const auto fitted = morris_from(f, rheology::MorrisNormalisation::kGradientDirection);
  const rheology::MorrisBoulay1999 paper;
  const FitData d = points(J, mu, phi);
  const LogRms rf = log_rms(
      d, [&](double j) { return fitted.mu(j); }, [&](double j) { return fitted.phi(j); });
  const LogRms rp = log_rms(
      d, [&](double j) { return paper.mu(j); }, [&](double j) { return paper.phi(j); });
  EXPECT_LT(rf.rms_log_mu, rp.rms_log_mu);
  EXPECT_NEAR(rf.rms_log_mu, 0.02, 0.004);
}

TEST(JammingExponent, BoyerDataGiveMinusTwo) {
  const rheology::Boyer2011 b;
  std::vector<double> J, mu, phi;
  for (int i = 1; i < 100; ++i) {  // phi/phi_c from 0.98 to ~1, plus a point beyond phi_c
    const double p = b.phi_c * (0.98 + 0.02 * i / 100.0 * 0.999);
    J.push_back(b.viscous_number(p));
    mu.push_back(b.mu(J.back()));
    phi.push_back(p);
  }
  J.push_back(1e-9);
  mu.push_back(0.32);
  phi.push_back(0.6);  // phi > phi_c: counted, not fitted
  const JammingExponent e = jamming_exponent(points(J, mu, phi), b.phi_c, 0.98);
  EXPECT_EQ(e.at_or_above_phi_c, 1u);
  // d ln eta_n / d ln eps = -2 - 2 eps/(1 - eps): the local slope tends to -2 as eps -> 0.
  EXPECT_NEAR(e.fit.slope, -2.0, 0.03);
  EXPECT_LT(e.fit.slope, -2.0);
}

TEST(HydroContact, CrossoverAndEinsteinDeviation) {
  // tau_hydro/tau = 1/(1 + (phi/0.3)^4): equal parts at phi = 0.3; eta_s = Einstein/fraction so that the
  // hydrodynamic part is exactly Einstein.
  rheology::Profile p;
  std::vector<double> y, J, mu, phi, tau, th, tc, es;
  for (int i = 0; i < 400; ++i) {
    const double ph = 0.05 + 0.5 * i / 400.0, frac = 1.0 / (1.0 + std::pow(ph / 0.3, 4));
    y.push_back(i * 1e-4);
    phi.push_back(ph);
    J.push_back(0.1);
    mu.push_back(0.5);
    tau.push_back(1.0);
    th.push_back(frac);
    tc.push_back(1.0 - frac);
    es.push_back(rheology::einstein_eta_s(ph) / frac);
  }
  p.set_column("y_m", y);
  p.set_column("J", J);
  p.set_column("mu", mu);
  p.set_column("phi", phi);
  p.set_column("tau_pa", tau);
  p.set_column("tau_hydro_pa", th);
  p.set_column("tau_contact_pa", tc);
  p.set_column("eta_s", es);
  const HydroContactSplit s = hydro_contact_split(collect({p}));
  ASSERT_TRUE(s.available);
  EXPECT_NEAR(s.crossover_phi, 0.3, 0.01);
  EXPECT_LT(s.einstein_rms_relative_deviation, 1e-12);
  EXPECT_GT(s.n_below, 100u);
  EXPECT_FALSE(hydro_contact_split(points({0.1}, {0.5}, {0.3})).available);
}

TEST(FitData, CleaningCountsEveryDroppedRow) {
  rheology::Profile p;
  const double nan = std::nan(""), inf = INFINITY;
  p.set_column("y_m", {0.3, 0.1, 0.2, 0.4, 0.5, 0.6, 0.2, 0.7});  // unsorted, y = 0.2 twice
  p.set_column("J", {1e-3, 2e-3, nan, -1e-3, 4e-3, inf, nan, 5e-3});
  p.set_column("mu", {0.3, 0.31, 0.32, 0.33, 0.34, 0.35, 0.32, 0.36});
  p.set_column("phi", {0.58, 0.57, 0.57, 0.56, 0.56, 0.55, 0.57, 0.55});
  p.set_column("p_p_pa", {10, 20, 15, 5, -1, 3, 15, 2});
  const FitData d = collect({p});
  const DropCounts c = d.dropped();
  EXPECT_EQ(c.non_finite, 3u);  // two NaN J (one of them a duplicate row), one inf J
  EXPECT_EQ(c.negative, 1u);
  EXPECT_EQ(c.bad_pressure, 1u);
  EXPECT_EQ(c.total(), 5u);
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d.y, (std::vector<double>{0.1, 0.3, 0.7}));  // sorted by y
  // An exact duplicate row (same y and values) is dropped as a duplicate.
  rheology::Profile q;
  q.set_column("y_m", {0.1, 0.1, 0.2});
  q.set_column("J", {1e-3, 1e-3, 2e-3});
  q.set_column("mu", {0.3, 0.3, 0.31});
  q.set_column("phi", {0.58, 0.58, 0.57});
  EXPECT_EQ(collect({q}).dropped().duplicate, 1u);
  // Rows flagged static_bed = 1 (the image method's bed at rest) are left out unless kept.
  // Mutation (tried): ignoring the column keeps all 3 rows and counts none.
  rheology::Profile r;
  r.set_column("y_m", {0.1, 0.2, 0.3});
  r.set_column("J", {1e-6, 1e-3, 2e-3});
  r.set_column("mu", {0.25, 0.33, 0.34});
  r.set_column("phi", {0.58, 0.57, 0.56});
  r.set_column("static_bed", {1, 0, 0});
  const FitData moving = collect({r});
  EXPECT_EQ(moving.size(), 2u);
  EXPECT_EQ(moving.dropped().static_bed, 1u);
  EXPECT_EQ(moving.y.front(), 0.2);
  CollectOptions keep;
  keep.keep_static = true;
  EXPECT_EQ(collect({r}, {}, keep).size(), 3u);
}

// The synthetic bed is consistent with the two-phase model of the rheology library.
TEST(SyntheticBed, ConsistentWithTwoPhaseModel) {
  const rheology::Boyer2011 b;
  BedSetup s;
  const rheology::Profile p = bed_profile(
      s, [&](double j) { return b.mu(j); }, [&](double j) { return b.phi(j); });
  const auto y = p.column("y_m"), phi = p.column("phi"), pp = p.column("p_p_pa");
  const auto integrated = rheology::particle_pressure(y, phi, s.density_difference, s.gravity, s.bed_height);
  double worst = 0;
  for (std::size_t i = 0; i + 1 < y.size(); ++i)
    worst = std::max(worst, std::abs(integrated[i] - pp[i]) / pp[0]);
  EXPECT_LT(worst, 2e-3);  // the trapezoid of the binned phi against the RK4 integral
  const auto J = p.column("J"), mu = p.column("mu");
  for (std::size_t i = 0; i + 1 < y.size(); ++i) {
    if (J[i] > 0) {
      EXPECT_NEAR(mu[i], b.mu(J[i]), 1e-9 * mu[i]) << y[i];
      EXPECT_NEAR(phi[i], b.phi(J[i]), 1e-12) << y[i];
    } else {
      EXPECT_LE(mu[i], b.mu1 + 1e-12);  // static: below the yield criterion
    }
  }
  EXPECT_TRUE(std::isnan(J.back()));  // p_p = 0 at h_p
  EXPECT_GT(p.scalars.at("h_c_m"), 0.0);
}

// Errors in variables: Boyer data with log-normal noise in J too (ln J scattered by 0.5), its J_std, mu_std,
// phi_std stated. The ordinary fit, which takes J as exact, biases I0 and mu2 (the noise in J blurs the
// transition) and phi_c; the fit with a latent J per row is unbiased and its intervals cover. 60 replicates
// of 400 points on J in [1e-5, 1]. Measured: relative bias (mu1, mu2, i0, phi_c) ordinary +0.005 -0.017
// -0.047 +0.0022, errors in variables -0.002 -0.001 +0.005 +0.0002; within 1.96 errors 214 and 226 of 240
// (the ordinary fit's own scale absorbs most of the noise in J into s_mu, so its coverage is still 89 %).
// Mutation (tried): the covariance without the latent J eliminated (normal_covariance without `nuisance`)
// under-states the errors: coverage falls to 179 of 240.
TEST(BoyerFit, ErrorsInVariablesCoverWithNoiseInJ) {
  const rheology::Boyer2011 truth{0.28, 0.75, 0.004, 0.59};
  const double s_J = 0.5, s_mu = 0.03, s_phi = 0.01;
  const char* names[] = {"mu1", "mu2", "i0", "phi_c"};
  const double values[] = {truth.mu1, truth.mu2, truth.i0, truth.phi_c};
  int within_eiv = 0, within_ols = 0, total = 0;
  double bias_eiv[4] = {}, bias_ols[4] = {};
  const int R = 60;
  for (int rep = 0; rep < R; ++rep) {
    std::mt19937_64 rng(700 + rep);
    std::normal_distribution<double> n01(0, 1);
    std::vector<double> J, mu, phi, Jsd, musd, phisd;
    for (double j : log_uniform(1e-5, 1.0, 400)) {
      J.push_back(j * std::exp(s_J * n01(rng)));
      mu.push_back(truth.mu(j) * std::exp(s_mu * n01(rng)));
      phi.push_back(truth.phi(j) * std::exp(s_phi * n01(rng)));
      Jsd.push_back(s_J * J.back()), musd.push_back(s_mu * mu.back()), phisd.push_back(s_phi * phi.back());
    }
    rheology::Profile p;
    p.set_column("J", J), p.set_column("mu", mu), p.set_column("phi", phi);
    p.set_column("J_std", Jsd), p.set_column("mu_std", musd), p.set_column("phi_std", phisd);
    const FitData d = collect({p});
    const CorrelationFit ols = fit_boyer(d, {});
    CorrelationFitOptions o;
    o.errors_in_variables = true;
    const CorrelationFit eiv = fit_boyer(d, o);
    ASSERT_TRUE(eiv.converged) << eiv.note;
    ASSERT_TRUE(eiv.stderr_defined) << eiv.note;
    for (int k = 0; k < 4; ++k) {
      const auto& a = eiv.parameter(names[k]);
      const auto& b = ols.parameter(names[k]);
      within_eiv += std::abs(a.value - values[k]) <= 1.96 * a.stderr_;
      within_ols += std::abs(b.value - values[k]) <= 1.96 * b.stderr_;
      bias_eiv[k] += (a.value - values[k]) / values[k] / R;
      bias_ols[k] += (b.value - values[k]) / values[k] / R;
      ++total;
    }
  }
  std::printf(
      "Boyer with noise in J: relative bias (mu1, mu2, i0, phi_c) OLS %+.3f %+.3f %+.3f %+.4f, "
      "errors in variables %+.3f %+.3f %+.3f %+.4f; within 1.96 errors OLS %d, EIV %d of %d\n",
      bias_ols[0], bias_ols[1], bias_ols[2], bias_ols[3], bias_eiv[0], bias_eiv[1], bias_eiv[2], bias_eiv[3],
      within_ols, within_eiv, total);
  EXPECT_GE(within_eiv, 0.88 * total);
  EXPECT_LE(within_eiv, 0.99 * total);
  EXPECT_LT(bias_ols[2], -0.03);  // I0
  EXPECT_LT(std::abs(bias_eiv[2]), 0.4 * std::abs(bias_ols[2]));
  EXPECT_LT(std::abs(bias_eiv[1]), 0.4 * std::abs(bias_ols[1]));  // mu2
  EXPECT_LT(std::abs(bias_eiv[3]), 0.4 * std::abs(bias_ols[3]));  // phi_c
  // Missing errors: a one-line error naming the column.
  CorrelationFitOptions o;
  o.errors_in_variables = true;
  EXPECT_THROW(fit_boyer(boyer_data(truth, 50, 1e-4, 1e-1, 0.01, 0.01, 3), o), base::InputError);
}
