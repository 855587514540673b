// Correlations against independently computed values (exact rational arithmetic, see comments), their
// limits, asymptotes and the stability contract of correlations.hpp.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "rheobed/rheology/correlations.hpp"

using namespace rheobed::rheology;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
double rel(double a, double b) {
  return std::abs(a - b) / std::abs(b);
}
}  // namespace

// Reference values from exact rational arithmetic (Python fractions) on the printed formulas.
TEST(Boyer2011, ViscositiesMatchIndependentValues) {
  const Boyer2011 b;
  EXPECT_LT(rel(b.eta_n(0.45), 11.111111111111111), 1e-14);
  EXPECT_LT(rel(b.eta_s(0.45), 13.430555555555555), 1e-14);
  EXPECT_LT(rel(b.eta_s(0.55), 144.99341860031683), 1e-14);
  EXPECT_LT(rel(b.eta_n(0.55), 246.9387755102041), 1e-14);
  EXPECT_LT(rel(b.eta_s(0.30), 3.3127771036987861), 1e-14);
  // The rounded figures.
  EXPECT_NEAR(b.eta_n(0.45), 11.11, 0.005);
  EXPECT_NEAR(b.eta_s(0.45), 13.43, 0.005);
  EXPECT_NEAR(b.eta_s(0.55), 145.0, 0.05);
}

TEST(Boyer2011, ClosedFormShearViscosityEqualsMuOverJ) {
  const Boyer2011 b;
  double worst = 0;
  for (int i = 1; i < 2000; ++i) {
    const double phi = b.phi_c * i / 2000.0;
    const double J = b.viscous_number(phi);
    worst = std::max(worst, rel(b.eta_s(phi), b.mu(J) / J));
    EXPECT_LT(rel(b.eta_n(phi), 1.0 / J), 1e-13) << phi;
    EXPECT_LT(rel(b.phi(J), phi), 1e-13) << phi;  // phi(J(phi)) = phi
    EXPECT_LT(rel(b.eta_s_hydro(phi) + b.eta_s_contact(phi), b.eta_s(phi)), 1e-15);
    EXPECT_LT(rel(b.eta_s_contact(phi), b.mu_contact(J) / J), 1e-12) << phi;
  }
  EXPECT_LT(worst, 1e-12);
}

TEST(Boyer2011, SmallJAsymptote) {
  const Boyer2011 b;
  EXPECT_DOUBLE_EQ(b.mu(0.0), b.mu1);
  EXPECT_DOUBLE_EQ(b.phi(0.0), b.phi_c);
  // mu - mu_1 -> (5/2) phi_c sqrt(J) + (mu_2 - mu_1) J/I_0: the ratio to the leading term -> 1 like sqrt(J).
  for (double J : {1e-8, 1e-10, 1e-12}) {
    const double lead = 2.5 * b.phi_c * std::sqrt(J);
    const double next = ((b.mu2 - b.mu1) / b.i0 + 1.0) * J;  // contact slope plus the J term
    EXPECT_LT(rel(b.mu(J) - b.mu1, lead + next), 1e-6) << J;
    EXPECT_LT(rel((b.phi_c - b.phi(J)) / std::sqrt(J), b.phi_c), 2 * std::sqrt(J)) << J;
  }
}

TEST(Boyer2011, LargeJAsymptote) {
  const Boyer2011 b;
  for (double J : {1e6, 1e10, 1e14}) {
    EXPECT_LT(rel(b.mu(J) / J, 1.0), 3.0 / std::sqrt(J)) << J;  // mu ~ J + (5/2) phi_c sqrt(J)
    EXPECT_LT(rel(b.phi(J) * std::sqrt(J), b.phi_c), 1.0 / std::sqrt(J)) << J;  // phi ~ phi_c/sqrt(J)
  }
  EXPECT_EQ(b.mu(kInf), kInf);
  EXPECT_EQ(b.phi(kInf), 0.0);
}

TEST(Boyer2011, JammingIsInfiniteAndBeyondIsNaN) {
  const Boyer2011 b;
  EXPECT_EQ(b.eta_n(b.phi_c), kInf);
  EXPECT_EQ(b.eta_s(b.phi_c), kInf);
  EXPECT_EQ(b.viscous_number(b.phi_c), 0.0);
  EXPECT_DOUBLE_EQ(b.mu_c(b.phi_c), b.mu1);
  EXPECT_TRUE(std::isnan(b.eta_n(0.6)));
  EXPECT_TRUE(std::isnan(b.eta_s(0.6)));
  EXPECT_TRUE(std::isnan(b.eta_s(-0.1)));
  EXPECT_TRUE(std::isnan(b.mu(-1e-3)));
  EXPECT_TRUE(std::isnan(b.mu(std::nan(""))));
  EXPECT_TRUE(std::isnan(b.phi(-1.0)));
  // One ulp below phi_c: a large but finite value of the right size, never overflow or cancellation garbage.
  const double below = std::nextafter(b.phi_c, 0.0);
  const double eps = 1.0 - below / b.phi_c;
  ASSERT_GT(eps, 0.0);
  EXPECT_TRUE(std::isfinite(b.eta_n(below)));
  EXPECT_LT(rel(b.eta_n(below), std::pow(below / b.phi_c / eps, 2)), 1e-12);
  // phi = 0: pure fluid.
  EXPECT_DOUBLE_EQ(b.eta_s(0.0), 1.0);
  EXPECT_DOUBLE_EQ(b.eta_n(0.0), 0.0);
  EXPECT_EQ(b.viscous_number(0.0), kInf);
}

TEST(MorrisBoulay1999, CriticalFrictionBothNormalisations) {
  MorrisBoulay1999 m;
  EXPECT_NEAR(m.critical_friction(), 0.1 / (0.8 * 0.75), 1e-15);  // 0.1667, the paper's "0.17"
  m.normalisation = MorrisNormalisation::kPlain;
  EXPECT_NEAR(m.critical_friction(), 0.1 / 0.75, 1e-15);  // 0.1333
}

// mu -> mu_c linearly in eps = 1 - phi/phi_m with slope (5/2) phi_m/(lambda K_n): 2.83 (lambda_2 = 0.8).
// Test the rate itself, at values of mu - mu_c far above round-off.
TEST(MorrisBoulay1999, FrictionConvergesLinearlyToCriticalValue) {
  for (auto norm : {MorrisNormalisation::kGradientDirection, MorrisNormalisation::kPlain}) {
    MorrisBoulay1999 m;
    m.normalisation = norm;
    const double slope = 2.5 * m.phi_m / (m.normal_factor() * m.k_n);
    for (double eps : {1e-2, 1e-3, 1e-4, 1e-5}) {
      const double phi = m.phi_m * (1.0 - eps);
      const double e = 1.0 - phi / m.phi_m;  // the eps actually represented
      const double excess = m.eta_s(phi) / m.eta_n(phi) - m.critical_friction();
      EXPECT_GT(excess, 1e4 * std::numeric_limits<double>::epsilon());
      // (mu - mu_c)/eps = slope (1 - eps) + eps^2/(lambda K_n (1-eps)^2) * ... : within 2 eps of the slope.
      EXPECT_LT(rel(excess / e, slope), 2.0 * eps + 1e-9) << eps;
    }
    if (norm == MorrisNormalisation::kGradientDirection) {
      EXPECT_NEAR(slope, 2.8333333, 1e-6);
    }
  }
}

TEST(MorrisBoulay1999, PressureImposedViewInvertsVolumeImposedView) {
  for (auto norm : {MorrisNormalisation::kGradientDirection, MorrisNormalisation::kPlain}) {
    MorrisBoulay1999 m;
    m.normalisation = norm;
    for (int i = 1; i < 1000; ++i) {
      const double phi = m.phi_m * i / 1000.0;
      const double J = m.viscous_number(phi);
      EXPECT_LT(rel(m.phi(J), phi), 1e-13) << phi;
      EXPECT_LT(rel(m.mu(J), m.eta_s(phi) / m.eta_n(phi)), 1e-12) << phi;
      EXPECT_LT(rel(m.mu_hydro(J) + m.mu_contact(J), m.mu(J)), 1e-15);
    }
    EXPECT_DOUBLE_EQ(m.mu(0.0), m.critical_friction());
    EXPECT_DOUBLE_EQ(m.phi(0.0), m.phi_m);
    EXPECT_EQ(m.eta_n(m.phi_m), kInf);
    EXPECT_EQ(m.eta_s(m.phi_m), kInf);
    EXPECT_TRUE(std::isnan(m.eta_s(0.7)));
    EXPECT_TRUE(std::isnan(m.mu(-1.0)));
    EXPECT_LT(rel(m.mu(1e12) / 1e12, 1.0), 1e-5);
  }
}

TEST(Einstein, DiluteLimitOfBothCorrelations) {
  EXPECT_DOUBLE_EQ(einstein_eta_s(0.1), 1.25);
  EXPECT_TRUE(std::isnan(einstein_eta_s(-0.1)));
  // The hydrodynamic parts reduce to Einstein as phi -> 0: (eta_s_hydro - 1)/(2.5 phi) -> 1.
  const Boyer2011 b;
  const MorrisBoulay1999 m;
  for (double phi : {1e-3, 1e-5}) {
    EXPECT_LT(rel(b.eta_s_hydro(phi) - 1.0, 2.5 * phi), 2 * phi / b.phi_c);
    EXPECT_LT(rel(m.eta_s_hydro(phi) - 1.0, 2.5 * phi), 2 * phi / m.phi_m);
  }
}
