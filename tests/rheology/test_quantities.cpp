#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "rheobed/rheology/quantities.hpp"

using namespace rheobed::rheology;

TEST(RheologyPoint, DefinitionsAndIdentities) {
  // tau = 2 Pa, gamma_dot = 0.5 1/s, p_p = 40 Pa, eta_f = 0.39 Pa s.
  const RheologyPoint p = rheology_point(2.0, 0.5, 40.0, 0.39);
  EXPECT_DOUBLE_EQ(p.mu, 0.05);
  EXPECT_DOUBLE_EQ(p.J, 0.39 * 0.5 / 40.0);
  EXPECT_NEAR(p.eta_s, p.mu / p.J, 1e-12 * p.eta_s);
  EXPECT_NEAR(p.eta_n, 1.0 / p.J, 1e-12 * p.eta_n);
  // Signs do not matter: |tau|, |gamma_dot|.
  const RheologyPoint q = rheology_point(-2.0, -0.5, 40.0, 0.39);
  EXPECT_EQ(p.mu, q.mu);
  EXPECT_EQ(p.J, q.J);
}

TEST(RheologyPoint, UndefinedWhereDenominatorVanishes) {
  const RheologyPoint top = rheology_point(1.0, 2.0, 0.0, 0.39);  // p_p = 0 at the bed top
  EXPECT_TRUE(std::isnan(top.mu));
  EXPECT_TRUE(std::isnan(top.J));
  EXPECT_DOUBLE_EQ(top.eta_n, 0.0);
  EXPECT_DOUBLE_EQ(top.eta_s, 1.0 / (0.39 * 2.0));
  const RheologyPoint still = rheology_point(1.0, 0.0, 10.0, 0.39);  // immobile bed
  EXPECT_DOUBLE_EQ(still.J, 0.0);
  EXPECT_TRUE(std::isnan(still.eta_s));
  EXPECT_TRUE(std::isnan(still.eta_n));
  const RheologyPoint bad = rheology_point(1.0, 1.0, -1.0, 0.39);  // negative pressure: all undefined
  EXPECT_TRUE(std::isnan(bad.mu) && std::isnan(bad.J) && std::isnan(bad.eta_s) && std::isnan(bad.eta_n));
  EXPECT_THROW(rheology_point(1.0, 1.0, 1.0, 0.0), std::invalid_argument);
}

TEST(RheologyColumns, LengthsMustAgree) {
  const std::vector<double> tau{1, 2}, gd{1, 2}, pp{1};
  EXPECT_THROW(rheology_columns(tau, gd, pp, 1.0), std::invalid_argument);
  const auto c = rheology_columns(tau, gd, std::vector<double>{4, 8}, 1.0);
  EXPECT_DOUBLE_EQ(c.mu[1], 0.25);
  EXPECT_DOUBLE_EQ(c.J[0], 0.25);
}
