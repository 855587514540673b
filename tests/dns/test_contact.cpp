// Contact-law kernels: the adaptive collision time model's closed form against the integrated contact
// ODE, the tangential spring with its Coulomb cap, lubrication, and the floors.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rheobed/dns/contact.hpp"

using namespace rheobed::dns;

namespace {
// m zeta'' = -k zeta^{3/2} - d zeta' from zeta = 0, zeta' = u_in (RK4, fine steps): restitution and the
// contact duration (until the overlap returns to zero).
struct Impact {
  double restitution, duration;
};
Impact integrate_impact(const NormalCoefficients& c, double m, double u_in, double t_guess) {
  auto acc = [&](double z, double v) {
    return (-c.stiffness * std::pow(std::max(z, 0.0), 1.5) - c.damping * v) / m;
  };
  const int steps = 200000;
  const double h = 2.0 * t_guess / steps;
  double z = 0, v = u_in, t = 0;
  for (int n = 0; n < steps; ++n) {
    const double k1z = v, k1v = acc(z, v);
    const double k2z = v + 0.5 * h * k1v, k2v = acc(z + 0.5 * h * k1z, v + 0.5 * h * k1v);
    const double k3z = v + 0.5 * h * k2v, k3v = acc(z + 0.5 * h * k2z, v + 0.5 * h * k2v);
    const double k4z = v + h * k3v, k4v = acc(z + h * k3z, v + h * k3v);
    const double z1 = z + h / 6 * (k1z + 2 * k2z + 2 * k3z + k4z),
                 v1 = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (n > 0 && z1 < 0) {  // linear interpolation of the exit
      const double f = z / (z - z1);
      return {-(v + f * (v1 - v)) / u_in, t + f * h};
    }
    z = z1;
    v = v1;
    t += h;
  }
  return {NAN, NAN};
}
}  // namespace

TEST(Contact, AdaptiveCollisionTimeClosedFormMatchesTheContactOde) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> logu(-3, 0), logm(-9, -3);
  for (double e : {0.97, 0.9, 0.8}) {
    for (int trial = 0; trial < 5; ++trial) {
      const double u_in = std::pow(10.0, logu(rng)), m = std::pow(10.0, logm(rng)), tc = 1e-4;
      const NormalCoefficients c = adaptive_normal_coefficients(e, tc, m, u_in);
      const Impact imp = integrate_impact(c, m, u_in, tc);
      EXPECT_NEAR(imp.restitution / e, 1.0, 1e-3) << "e " << e << " u " << u_in;
      EXPECT_NEAR(imp.duration / tc, 1.0, 0.02) << "e " << e << " u " << u_in;
    }
  }
  // Elastic limit: no damping, the undamped Hertz duration.
  const NormalCoefficients el = adaptive_normal_coefficients(1.0, 1e-4, 1e-6, 0.1);
  EXPECT_EQ(el.damping, 0.0);
  EXPECT_NEAR(hertz_contact_time(el.stiffness, 1e-6, 0.1), 1e-4, 1e-9);
  EXPECT_THROW(adaptive_normal_coefficients(0.9, 1e-4, 1e-6, 0.0), std::invalid_argument);
}

TEST(Contact, FloorsForEnduringContacts) {
  // St = rho_p u d/(9 eta) = 5 at the critical speed.
  const double u = critical_impact_speed(1e-3, 2500, 1e-3);
  EXPECT_NEAR(2500 * u * 1e-3 / (9 * 1e-3), 5.0, 1e-12);
  // The weight W overlaps by 1e-3 R at the floor stiffness: k zeta^{3/2} = W.
  const double W = 1e-5, R = 5e-4, k = minimum_stiffness(W, R);
  EXPECT_NEAR(k * std::pow(1e-3 * R, 1.5), W, 1e-15);
}

TEST(Contact, TangentialSpringSticksThenSlidesAtTheCoulombCap) {
  const TangentialCoefficients c = tangential_coefficients(0.97, 1e-4, 1e-6, 0.22);
  EXPECT_NEAR(c.stiffness, 2 * (1 - 0.22) / (2 - 0.22) * 1e-6 * M_PI * M_PI / 1e-8, 1e-9 * c.stiffness);
  const Vec3 n{0, 1, 0};
  TangentialSpring s;
  const double dt = 1e-6, fn = 1e-3, mu = 0.15;
  // Sticking: a small slip velocity builds a linear spring.
  Vec3 f = tangential_force(s, c, mu, mu, fn, n, {1e-4, 0, 0}, dt);
  EXPECT_FALSE(s.sliding);
  EXPECT_NEAR(s.xi.x, 1e-10, 1e-22);
  EXPECT_NEAR(f.x, -c.stiffness * 1e-10 - c.damping * 1e-4, 1e-15);
  // Sliding: a large velocity hits the cap, the force magnitude is mu |F_n|, opposing the slip.
  for (int k = 0; k < 100; ++k) f = tangential_force(s, c, mu, mu, fn, n, {1.0, 0, 0}, dt);
  EXPECT_TRUE(s.sliding);
  EXPECT_NEAR(norm(f), mu * fn, 1e-15);
  EXPECT_LT(f.x, 0);
  // The spring stays in the tangent plane when the normal turns, keeping its length.
  TangentialSpring r;
  r.xi = {1e-9, 0, 0};
  tangential_force(r, c, 1e9, 1e9, 1.0, Vec3{std::sqrt(0.5), std::sqrt(0.5), 0}, {0, 0, 0}, dt);
  EXPECT_NEAR(dot(r.xi, Vec3{std::sqrt(0.5), std::sqrt(0.5), 0}), 0.0, 1e-24);
  EXPECT_NEAR(norm(r.xi), 1e-9, 1e-21);
}

TEST(Contact, LubricationIsLimitedAndLocal) {
  const double eta = 1e-3, R = 2.5e-4, zmin = 3e-3 * 5e-4, range = 2 * 4e-5;
  const Vec3 g{0, 0.1, 0};
  const Vec3 near = lubrication_force(eta, R, 1e-300, zmin, range, g);  // gap -> 0: the limiter, finite
  EXPECT_TRUE(std::isfinite(near.y));
  EXPECT_DOUBLE_EQ(near.y, -6 * M_PI * eta * R * R / zmin * 0.1);
  EXPECT_DOUBLE_EQ(lubrication_force(eta, R, 2 * zmin, zmin, range, g).y, 0.5 * near.y);
  EXPECT_EQ(lubrication_force(eta, R, 1.01 * range, zmin, range, g).y, 0.0);  // beyond 2 lambda
  EXPECT_EQ(lubrication_force(eta, R, -1e-6, zmin, range, g).y, 0.0);         // in contact: none
  // Breugem's correction takes the force at the range off: zero there (mutation tried: the flag ignored,
  // then the force at the range is the full one and this fails), the full force less that one inside.
  EXPECT_NEAR(lubrication_force(eta, R, range, zmin, range, g, true).y, 0.0, 1e-15 * std::abs(near.y));
  const double full_at_range = lubrication_force(eta, R, range, zmin, range, g).y;
  EXPECT_NEAR(lubrication_force(eta, R, 0.5 * range, zmin, range, g, true).y,
              lubrication_force(eta, R, 0.5 * range, zmin, range, g).y - full_at_range,
              1e-12 * std::abs(full_at_range));
  EXPECT_NEAR(lubrication_force(eta, R, 1e-300, zmin, range, g, true).y, near.y - full_at_range,
              1e-12 * std::abs(near.y));
}
