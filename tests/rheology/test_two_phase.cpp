// The two-phase model and the Couette-Poiseuille reconstruction against exact solutions.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "rheobed/rheology/two_phase.hpp"

using namespace rheobed::rheology;

namespace {
double rel(double a, double b) {
  return std::abs(a - b) / std::abs(b);
}

// A bed like the paper's run 1 (SI units).
constexpr double kEta = 0.39, kLy = 0.065, kHp = 0.0213, kG = -120.0, kUin = 2.0e-3;
constexpr double kYs = 0.015;                      // motion starts here; phi kinks here
constexpr double kPhiBed = 0.585, kPhiTop = 0.30;  // phi at y_s and its linear continuation to h_p

// phi and u_p linear on [y_s, 0.025] through (y_s, phi_bed/0) and (h_p, phi_top/u_in); constant/zero below.
double phi_of(double y) {
  return y < kYs ? kPhiBed : kPhiBed + (kPhiTop - kPhiBed) * (y - kYs) / (kHp - kYs);
}
double u_of(double y) {
  return y < kYs ? 0.0 : kUin * (y - kYs) / (kHp - kYs);
}

struct Bed {
  std::vector<double> y, phi, u;
};
Bed sample_bed() {
  Bed b;
  for (int k = 0; k <= 10; ++k) {  // step 2.5 mm: y_s = 15 mm is a knot, h_p = 21.3 mm is not
    const double y = 0.0025 * k;
    b.y.push_back(y);
    b.phi.push_back(phi_of(y));
    b.u.push_back(u_of(y));
  }
  return b;
}
}  // namespace

TEST(CouettePoiseuille, BoundaryValuesFluxAndStress) {
  const CouettePoiseuille f{kG, kUin, kHp, kLy, kEta};
  const double hf = kLy - kHp;
  EXPECT_NEAR(f.velocity(kHp), kUin, 1e-18);
  EXPECT_NEAR(f.velocity(kLy), 0.0, 1e-18);
  // Flux: Simpson's rule is exact for the quadratic u_f.
  const double simpson = hf / 6.0 * (f.velocity(kHp) + 4.0 * f.velocity(0.5 * (kHp + kLy)) + f.velocity(kLy));
  EXPECT_LT(rel(f.flux(), simpson), 1e-13);
  // tau_f(h_p) = eta_f du_f/dy: the three-point one-sided difference is exact for a quadratic.
  const double d = 1e-4;
  const double dudy =
      (-3.0 * f.velocity(kHp) + 4.0 * f.velocity(kHp + d) - f.velocity(kHp + 2 * d)) / (2 * d);
  EXPECT_LT(rel(f.interface_stress(), kEta * dudy), 1e-9);
  EXPECT_LT(rel(f.interface_stress(), kEta * f.shear_rate(kHp)), 1e-14);
  // ... and it is not the paper's printed 0.5 G h_f - eta u_in/h_f (the sign slip of DESIGN.md §4).
  const double printed = 0.5 * kG * hf - kEta * kUin / hf;
  EXPECT_GT(rel(printed, f.interface_stress()), 0.5);
}

TEST(CouettePoiseuille, FromFluxInvertsFlux) {
  const CouettePoiseuille f{kG, kUin, kHp, kLy, kEta};
  const CouettePoiseuille g = CouettePoiseuille::from_flux(f.flux(), kUin, kHp, kLy, kEta);
  EXPECT_LT(rel(g.pressure_gradient, kG), 1e-12);
  EXPECT_THROW(CouettePoiseuille::from_flux(1e-6, kUin, kLy, kLy, kEta), std::invalid_argument);  // h_f = 0
  EXPECT_THROW(CouettePoiseuille::from_flux(1e-6, kUin, kHp, kLy, -1.0), std::invalid_argument);
}

// Manufactured case: choose G and u_p,in, build q_f,exp = q_bed + q_f, recover G and tau_f(h_p).
TEST(ReconstructFluid, ManufacturedCaseIsExact) {
  const Bed b = sample_bed();
  // q_bed by hand: on [y_s, h_p], (1 - phi) = 0.415 + 0.285 s and u = u_in s with s in [0, 1]:
  // int = (h_p - y_s) u_in (0.415/2 + 0.285/3).
  const double q_bed = (kHp - kYs) * kUin * ((1 - kPhiBed) / 2.0 + (kPhiBed - kPhiTop) / 3.0);
  EXPECT_LT(rel(bed_flux(b.y, b.phi, b.u, kHp), q_bed), 1e-13);
  const CouettePoiseuille truth{kG, kUin, kHp, kLy, kEta};
  const ChannelFlow channel{kHp, kLy, q_bed + truth.flux(), kEta};
  const FluidReconstruction r = reconstruct_fluid(b.y, b.phi, b.u, channel);
  EXPECT_LT(rel(r.interface_velocity, kUin), 1e-13);
  EXPECT_LT(rel(r.interface_phi, kPhiTop), 1e-13);
  EXPECT_LT(rel(r.flow.pressure_gradient, kG), 1e-12);
  EXPECT_LT(rel(r.interface_stress, truth.interface_stress()), 1e-12);
  EXPECT_LT(rel(r.clear_fluid_flux, truth.flux()), 1e-12);
}

TEST(ReconstructFluid, RejectsBadInput) {
  Bed b = sample_bed();
  EXPECT_THROW(reconstruct_fluid(b.y, b.phi, b.u, {0.03, kLy, 1e-4, kEta}),
               std::invalid_argument);  // h_p > data
  EXPECT_THROW(reconstruct_fluid(b.y, b.phi, b.u, {kHp, kHp, 1e-4, kEta}),
               std::invalid_argument);  // L_y = h_p
  std::swap(b.y[2], b.y[3]);
  EXPECT_THROW(reconstruct_fluid(b.y, b.phi, b.u, {kHp, kLy, 1e-4, kEta}),
               std::invalid_argument);  // unsorted
  b = sample_bed();
  b.u.pop_back();
  EXPECT_THROW(reconstruct_fluid(b.y, b.phi, b.u, {kHp, kLy, 1e-4, kEta}), std::invalid_argument);  // lengths
}

TEST(MixtureShearStress, LinearAndContinuousWithTheFluid) {
  const CouettePoiseuille f{kG, kUin, kHp, kLy, kEta};
  const std::vector<double> y{0.0, 0.01, kHp, 0.03, 0.05};
  const auto tau = mixture_shear_stress(y, f.interface_stress(), kG, kHp);
  EXPECT_DOUBLE_EQ(tau[2], f.interface_stress());
  EXPECT_GT(tau[0], tau[1]);  // grows with depth for G < 0
  EXPECT_LT(rel(tau[0] - tau[1], -kG * 0.01), 1e-12);
  for (std::size_t i = 3; i < y.size(); ++i)  // above h_p it is the clear-fluid stress eta_f du_f/dy
    EXPECT_LT(std::abs(tau[i] - kEta * f.shear_rate(y[i])), 1e-12 * std::abs(f.interface_stress()));
}

// p_p of a piecewise-linear phi against its exact integral; p_p grows downward (DESIGN.md §4).
TEST(ParticlePressure, PiecewiseLinearPhiIsExact) {
  const double drho = 1210.0, g = 9.81, y1 = 0.01, top = 0.02, phi0 = 0.58;
  std::vector<double> y, phi;
  for (int k = 0; k <= 30; ++k) {  // knots at 0, 1/1.5 mm, ...; y1 and top are knots
    const double yy = 0.025 * k / 30.0;
    y.push_back(yy);
    phi.push_back(yy <= y1 ? phi0 : (yy >= top ? 0.0 : phi0 * (top - yy) / (top - y1)));
  }
  const auto p = particle_pressure(y, phi, drho, g, top);
  for (std::size_t i = 0; i < y.size(); ++i) {
    double exact;
    if (y[i] >= top)
      exact = 0.0;
    else if (y[i] >= y1)
      exact = phi0 * std::pow(top - y[i], 2) / (2.0 * (top - y1));
    else
      exact = phi0 * (y1 - y[i]) + 0.5 * phi0 * (top - y1);
    exact *= drho * g;
    EXPECT_NEAR(p[i], exact, 1e-12 * drho * g * phi0 * top) << y[i];
    if (i > 0 && y[i] < top) {
      EXPECT_LT(p[i], p[i - 1]);  // decreasing upward
    }
  }
  // The top of integration between knots.
  const auto q = particle_pressure(y, phi, drho, g, 0.015);
  EXPECT_NEAR(q[0],
              drho * g * (phi0 * y1 + (phi0 * 0.5 * (top - y1) - phi0 * std::pow(0.005, 2) / (2 * 0.01))),
              1e-12 * drho * g);
  EXPECT_THROW(particle_pressure(y, phi, drho, g, 0.03), std::invalid_argument);
}

namespace {
// Max error of shear_rate for u = tanh((y - 0.5)/0.2) on n+1 points of [0, 1], mapped by `map`.
template <typename Map>
double shear_rate_error(int n, Map map) {
  std::vector<double> y(n + 1), u(n + 1);
  for (int i = 0; i <= n; ++i) {
    y[i] = map(static_cast<double>(i) / n);
    u[i] = std::tanh((y[i] - 0.5) / 0.2);
  }
  const auto d = shear_rate(y, u);
  double e = 0;
  for (int i = 0; i <= n; ++i) {
    const double c = std::cosh((y[i] - 0.5) / 0.2);
    e = std::max(e, std::abs(d[i] - 1.0 / (0.2 * c * c)));
  }
  return e;
}
}  // namespace

TEST(ShearRate, SecondOrderOnUniformAndStretchedGrids) {
  auto uniform = [](double s) { return s; };
  auto stretched = [](double s) { return s + 0.15 * std::sin(M_PI * s); };  // smooth, non-uniform
  for (int grid = 0; grid < 2; ++grid) {
    double previous = 0;
    for (int n : {40, 80, 160, 320, 640}) {
      const double e = grid == 0 ? shear_rate_error(n, uniform) : shear_rate_error(n, stretched);
      if (n > 40) {
        const double order = std::log2(previous / e);
        EXPECT_NEAR(order, 2.0, 0.1) << "grid " << grid << " n " << n;
      }
      previous = e;
    }
  }
  // Exact for a quadratic, including the one-sided ends.
  const std::vector<double> y{0.0, 0.1, 0.3, 0.35, 0.7};
  std::vector<double> u;
  for (double v : y) u.push_back(3.0 * v * v - v + 2.0);
  const auto d = shear_rate(y, u);
  for (std::size_t i = 0; i < y.size(); ++i) EXPECT_NEAR(d[i], 6.0 * y[i] - 1.0, 1e-12);
  EXPECT_THROW(shear_rate(std::vector<double>{0, 1}, std::vector<double>{0, 1}), std::invalid_argument);
}

TEST(SideWall, PaperRunsAndSeriesLimit) {
  // DESIGN.md §4: ~0.89 for run 1 (h_f = 6.3 mm), ~0.73 for run 12 (h_f = 15.3 mm), L_z = 35 mm.
  EXPECT_NEAR(side_wall_flux_factor(6.3e-3, 0.035), 1.0 - 0.630 * 6.3 / 35.0, 2e-3);
  EXPECT_NEAR(side_wall_flux_factor(15.3e-3, 0.035), 0.725, 5e-3);
  EXPECT_NEAR(side_wall_flux_factor(1e-6, 1.0), 1.0, 1e-5);  // wide duct: the 2-D channel
  // Square duct: Q = 0.4217 a^4 (-G)/(12 eta) (Shah & London: 1 - 0.5783).
  EXPECT_NEAR(side_wall_flux_factor(1.0, 1.0), 0.42173, 2e-5);
  EXPECT_THROW(side_wall_flux_factor(0.0, 1.0), std::invalid_argument);
}
