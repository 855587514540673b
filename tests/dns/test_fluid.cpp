// The fluid solver against exact solutions: steady Poiseuille (discrete-exact), start-up Poiseuille
// (temporal order against the semi-discrete modal solution), decaying shear wave and Taylor-Green vortex
// (spatial order), Couette (exact), Stokes-limit stability, projection, flow-rate driving.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "rheobed/base/constants.hpp"
#include "rheobed/dns/fluid.hpp"

using namespace rheobed::dns;

namespace {
using rheobed::base::kPi;

Domain channel(int ny, int nxz = 4) {
  Domain d;
  d.cells = {nxz, ny, nxz};
  d.spacing = 1.0 / ny;  // L_y = 1
  d.boundary = {Boundary::kPeriodic, Boundary::kWall, Boundary::kPeriodic};
  return d;
}

FluidOptions unit_fluid(Diffusion diffusion, double force = 1.0) {
  FluidOptions o;
  o.density = 1.0;
  o.viscosity = 1.0;
  o.diffusion = diffusion;
  o.body_force = force;
  return o;
}

double y_centre(const Domain& d, int j) {
  return (j + 0.5) * d.spacing;
}

// Discrete steady Poiseuille with mirror-ghost walls: the parabola plus F lambda^2/(8 eta) (DESIGN.md §5).
double discrete_poiseuille(const Domain& d, const FluidOptions& o, int j) {
  const double y = y_centre(d, j), L = d.length(1);
  return o.body_force / (2 * o.viscosity) * y * (L - y) +
         o.body_force * d.spacing * d.spacing / (8 * o.viscosity);
}

double max_error_u(const Fluid& f, const std::function<double(int, int, int)>& exact) {
  double e = 0;
  for (int k = 0; k < f.u[0].nz(); ++k)
    for (int j = 0; j < f.u[0].ny(); ++j)
      for (int i = 0; i < f.u[0].nx(); ++i) e = std::max(e, std::abs(f.u[0](i, j, k) - exact(i, j, k)));
  return e;
}
}  // namespace

TEST(Fluid, SteadyPoiseuilleIsTheParabolaPlusConstant) {
  std::vector<double> errors;
  for (int ny : {8, 16, 32}) {
    const Domain d = channel(ny);
    const FluidOptions o = unit_fluid(Diffusion::kCrankNicolson);
    Fluid f(d, decompose(d, MPI_COMM_SELF), o);
    for (int n = 0; n < 1500; ++n) f.step(0.02);
    const double umax = 1.0 / 8;
    EXPECT_LT(max_error_u(f, [&](int, int j, int) { return discrete_poiseuille(d, o, j); }), 1e-12 * umax)
        << ny;
    errors.push_back(max_error_u(f, [&](int, int j, int) {
      const double y = y_centre(d, j);
      return 0.5 * y * (1 - y);
    }));
    EXPECT_LT(f.diagnostics().max_divergence, 1e-12);
    // Wall shear: eta du/dy at the walls -> +-F L/2 (second order).
    EXPECT_NEAR(f.diagnostics().wall_shear_lower, 0.5, 0.6 * d.spacing * d.spacing + 1e-12) << ny;
  }
  for (std::size_t i = 1; i < errors.size(); ++i)
    EXPECT_NEAR(std::log2(errors[i - 1] / errors[i]), 2.0, 1e-6);
}

namespace {
// Semi-discrete start-up Poiseuille from rest: u_j(t) = s_j - sum_m b_m exp(mu_m nu t) sin(pi m (j+1/2)/N),
// with s the discrete steady solution, mu_m = -(4/l^2) sin^2(pi m/2N) and b_m its DST-II coefficients.
double modal_startup(const Domain& d, const FluidOptions& o, int j, double t) {
  const int N = d.cells[1];
  const double nu = o.viscosity / o.density, l2 = d.spacing * d.spacing;
  double u = discrete_poiseuille(d, o, j);
  for (int m = 1; m <= N; ++m) {
    double b = 0;
    for (int jj = 0; jj < N; ++jj) b += discrete_poiseuille(d, o, jj) * std::sin(kPi * m * (jj + 0.5) / N);
    b *= (m == N ? 1.0 : 2.0) / N;
    const double mu = -4.0 / l2 * std::pow(std::sin(kPi * m / (2.0 * N)), 2);
    u -= b * std::exp(mu * nu * t) * std::sin(kPi * m * (j + 0.5) / N);
  }
  return u;
}

double startup_error(Diffusion diffusion, int steps, double T) {
  const Domain d = channel(16);
  const FluidOptions o = unit_fluid(diffusion);
  Fluid f(d, decompose(d, MPI_COMM_SELF), o);
  for (int n = 0; n < steps; ++n) f.step(T / steps);
  return max_error_u(f, [&](int, int j, int) { return modal_startup(d, o, j, T); });
}
}  // namespace

TEST(Fluid, StartupPoiseuilleTemporalOrder) {
  const double T = 0.05;
  // Crank-Nicolson: second order.
  std::vector<double> cn;
  for (int n : {10, 20, 40, 80}) cn.push_back(startup_error(Diffusion::kCrankNicolson, n, T));
  for (std::size_t i = 1; i < cn.size(); ++i) EXPECT_NEAR(std::log2(cn[i - 1] / cn[i]), 2.0, 0.1) << i;
  // Explicit RK3: third order (steps within the viscous limit 1.65 l^2/(12 nu) = 5.4e-4).
  std::vector<double> ex;
  for (int n : {100, 200, 400}) ex.push_back(startup_error(Diffusion::kExplicit, n, T));
  for (std::size_t i = 1; i < ex.size(); ++i) EXPECT_NEAR(std::log2(ex[i - 1] / ex[i]), 3.0, 0.2) << i;
  std::printf("start-up Poiseuille errors: CN %.2e %.2e %.2e %.2e; explicit %.2e %.2e %.2e\n", cn[0], cn[1],
              cn[2], cn[3], ex[0], ex[1], ex[2]);
}

TEST(Fluid, DecayingShearWaveSpatialOrder) {
  std::vector<double> err;
  const double T = 0.01, k = 2 * kPi;
  for (int n : {8, 16, 32}) {
    Domain d;
    d.cells = {4, n, 4};
    d.spacing = 1.0 / n;
    d.boundary = {Boundary::kPeriodic, Boundary::kPeriodic, Boundary::kPeriodic};
    const FluidOptions o = unit_fluid(Diffusion::kExplicit, 0.0);
    Fluid f(d, decompose(d, MPI_COMM_SELF), o);
    for (int kk = 0; kk < d.cells[2]; ++kk)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < 4; ++i) f.u[0](i, j, kk) = std::sin(k * y_centre(d, j));
    const int steps = 200;
    for (int s = 0; s < steps; ++s) f.step(T / steps);
    err.push_back(
        max_error_u(f, [&](int, int j, int) { return std::sin(k * y_centre(d, j)) * std::exp(-k * k * T); }));
  }
  for (std::size_t i = 1; i < err.size(); ++i) EXPECT_NEAR(std::log2(err[i - 1] / err[i]), 2.0, 0.1);
}

// The Taylor-Green vortex exercises convection and the pressure: u = sin x cos y, v = -cos x sin y decays
// as exp(-2 nu t) with the nonlinear term balanced by the pressure.
namespace {
// A periodic n x n x 2 box of side 2 pi holding the Taylor-Green vortex u = sin x cos y, v = -cos x sin y
// plus `shear` sin(2 y) in u (which makes convection act: the vortex alone is an exact
// balance of convection and pressure).
Fluid taylor_green(int n, double nu, Diffusion diffusion, double shear = 0.0) {
  Domain d;
  d.cells = {n, n, 2};
  d.spacing = 2 * kPi / n;
  d.boundary = {Boundary::kPeriodic, Boundary::kPeriodic, Boundary::kPeriodic};
  FluidOptions o = unit_fluid(diffusion, 0.0);
  o.viscosity = nu;
  Fluid f(d, decompose(d, MPI_COMM_SELF), o);
  const double l = d.spacing;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        f.u[0](i, j, k) = std::sin(i * l) * std::cos((j + 0.5) * l) + shear * std::sin(2 * (j + 0.5) * l);
        f.u[1](i, j, k) = -std::cos((i + 0.5) * l) * std::sin(j * l);
      }
  return f;
}
}  // namespace

TEST(Fluid, TaylorGreenVortexSpatialOrderAndDivergence) {
  std::vector<double> err;
  const double nu = 0.1, T = 0.5;
  for (int n : {16, 32}) {
    Fluid f = taylor_green(n, nu, Diffusion::kCrankNicolson);
    const double l = f.domain().spacing;
    const int steps = 10 * n / 16 * 8;
    for (int s = 0; s < steps; ++s) f.step(T / steps);
    EXPECT_LT(f.diagnostics().max_divergence, 1e-12);
    err.push_back(max_error_u(f, [&](int i, int j, int) {
      return std::sin(i * l) * std::cos((j + 0.5) * l) * std::exp(-2 * nu * T);
    }));
  }
  EXPECT_NEAR(std::log2(err[0] / err[1]), 2.0, 0.15);
}

// The pressure against the exact one of the Taylor-Green vortex, p = (cos 2x + cos 2y)/4 e^{-4 nu t}
// (kinematic, at the cell centres, both with their means removed), with Crank-Nicolson:
//  - in space, at a step small enough for the temporal error not to count: second order (measured 1.91);
//  - in time, on a fixed grid at diffusion numbers nu dt/lambda^2 of 1.3-5, where the -alpha nu dt lap phi
//    term of p^k = p^{k-1} + phi - alpha nu dt lap phi matters: the differences between the pressures at
//    dt, dt/2, dt/4 and a run of 256 steps, each taken at its time level t + 5/6 dt (fluid.hpp), fall at
//    about second order (measured 3.1e-4, 9.0e-5, 2.8e-5 of the amplitude: orders 1.79, 1.67). Mutation
//    tried: the lap phi term left out (1.7e-3, 4.3e-4, 1.1e-4: still second order, but 5x larger, and the
//    bound on the largest step's error fails).
TEST(Fluid, TaylorGreenPressureAgainstTheExactSolution) {
  const double nu = 0.5, T = 0.2;
  auto run = [&](int n, int steps) {
    Fluid f = taylor_green(n, nu, Diffusion::kCrankNicolson);
    for (int s = 0; s < steps; ++s) f.step(T / steps);
    return f;
  };
  auto pressure_error = [&](const Fluid& f) {
    const int n = f.domain().cells[0];
    const double l = f.domain().spacing, decay = std::exp(-4 * nu * T);
    auto exact = [&](int i, int j) {
      return 0.25 * (std::cos(2 * (i + 0.5) * l) + std::cos(2 * (j + 0.5) * l)) * decay;
    };
    double mean_num = 0, mean_exact = 0;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) mean_num += f.p(i, j, 0), mean_exact += exact(i, j);
    mean_num /= n * n, mean_exact /= n * n;
    double e = 0;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        e = std::max(e, std::abs((f.p(i, j, 0) - mean_num) - (exact(i, j) - mean_exact)));
    return e / (0.5 * decay);  // relative to the pressure's amplitude
  };
  const double s16 = pressure_error(run(16, 400)), s32 = pressure_error(run(32, 800));
  std::vector<Fluid> runs;
  for (int steps : {4, 8, 16, 256}) runs.push_back(run(32, steps));  // the last: the temporal reference
  // The pressure after a step belongs to the last RK stage, which spans [t + 2/3 dt, t + dt]: its midpoint
  // t + 5/6 dt. Each run's pressure is carried to the end time with the exact decay e^{-4 nu dt/6}
  // (measured without it: first order, 2.7e-3 and 1.35e-3; with it 7.5e-5 and 2.1e-5).
  constexpr double shift = 1.0 / 6.0;
  auto diff = [&](const Fluid& a, const Fluid& b, double dta, double dtb) {
    double ma = 0, mb = 0, e = 0;
    const double fa = std::exp(-4 * nu * shift * dta), fb = std::exp(-4 * nu * shift * dtb);
    for (int j = 0; j < 32; ++j)
      for (int i = 0; i < 32; ++i) ma += a.p(i, j, 0), mb += b.p(i, j, 0);
    ma /= 1024, mb /= 1024;
    for (int j = 0; j < 32; ++j)
      for (int i = 0; i < 32; ++i)
        e = std::max(e, std::abs(fa * (a.p(i, j, 0) - ma) - fb * (b.p(i, j, 0) - mb)));
    return e;
  };
  const double amplitude = 0.5 * std::exp(-4 * nu * T);
  const double e4 = diff(runs[0], runs[3], T / 4, T / 256) / amplitude,
               e8 = diff(runs[1], runs[3], T / 8, T / 256) / amplitude,
               e16 = diff(runs[2], runs[3], T / 16, T / 256) / amplitude;
  std::printf(
      "Taylor-Green pressure: spatial errors %.2e, %.2e (order %.2f); temporal errors at dt = T/4, T/8, T/16 "
      "%.2e, %.2e, %.2e (orders %.2f, %.2f)\n",
      s16, s32, std::log2(s16 / s32), e4, e8, e16, std::log2(e4 / e8), std::log2(e8 / e16));
  EXPECT_NEAR(std::log2(s16 / s32), 2.0, 0.2);
  EXPECT_LT(s32, 0.01);
  EXPECT_GT(std::log2(e4 / e8), 1.5);
  EXPECT_GT(std::log2(e8 / e16), 1.5);
  EXPECT_LT(e4, 6e-4);  // measured 3.1e-4; without the lap phi term 1.7e-3
}

// Temporal order with convection (issue 13 §4): the Taylor-Green vortex with a shear wave across it, so that
// the convective term does not cancel against the pressure, on a fixed 32 x 32 grid; the differences between
// solutions at dt, dt/2, dt/4, dt/8 fall at the scheme's order (self-convergence: the semi-discrete solution
// is the reference, so the spatial error does not enter). Crank-Nicolson and RK3 convection: second order.
// Measured orders 2.30, 2.17. Mutation tried: the second RK3 stage's convective weight gamma_2 = 5/12 -> 1/2
// (orders 1.15, 1.07).
TEST(Fluid, TemporalOrderWithConvection) {
  const double nu = 0.05, T = 0.5;
  std::vector<Fluid> runs;
  for (int steps : {10, 20, 40, 80}) {
    Fluid f = taylor_green(32, nu, Diffusion::kCrankNicolson, 0.5);
    for (int s = 0; s < steps; ++s) f.step(T / steps);
    runs.push_back(std::move(f));
  }
  std::vector<double> diff;
  for (std::size_t r = 1; r < runs.size(); ++r) {
    double e = 0;
    for (int c = 0; c < 2; ++c)
      for (int j = 0; j < 32; ++j)
        for (int i = 0; i < 32; ++i)
          e = std::max(e, std::abs(runs[r].u[c](i, j, 0) - runs[r - 1].u[c](i, j, 0)));
    diff.push_back(e);
  }
  const double o1 = std::log2(diff[0] / diff[1]), o2 = std::log2(diff[1] / diff[2]);
  std::printf(
      "Taylor-Green with shear, differences between dt halvings: %.2e %.2e %.2e (orders %.2f, %.2f)\n",
      diff[0], diff[1], diff[2], o1, o2);
  EXPECT_NEAR(o1, 2.0, 0.4);  // the largest steps still carry some of RK3's third-order part
  EXPECT_NEAR(o2, 2.0, 0.2);
}

TEST(Fluid, CouetteIsExact) {
  Domain d = channel(16);
  d.upper_wall_velocity = {1.0, 0, 0};
  const FluidOptions o = unit_fluid(Diffusion::kCrankNicolson, 0.0);
  Fluid f(d, decompose(d, MPI_COMM_SELF), o);
  for (int n = 0; n < 1500; ++n) f.step(0.02);
  EXPECT_LT(max_error_u(f, [&](int, int j, int) { return y_centre(d, j); }), 1e-12);
  EXPECT_NEAR(f.diagnostics().wall_shear_lower, 1.0, 1e-12);
  EXPECT_NEAR(f.diagnostics().wall_shear_upper, 1.0, 1e-12);
}

// A lid-driven cavity in the y-z plane: walls in y and z, the upper y wall moving in z. The steady state
// is the discrete steady solution of the same equations, whatever the time scheme, so Crank-Nicolson
// (which lifts the moving wall into its right-hand side) and explicit diffusion (which sees it through the
// mirror ghosts) must reach the same field. Mutation tried: the lift loop over the z-planes starting at 0
// instead of w's first unknown (fluid.cpp before this fix) writes one plane before the Helmholtz input:
// AddressSanitizer stops it (heap-buffer-overflow) in the debug preset.
TEST(Fluid, MovingWallWithZWallsSameSteadyStateCrankNicolsonAndExplicit) {
  Domain d;
  d.cells = {4, 8, 8};
  d.spacing = 1.0 / 8;
  d.boundary = {Boundary::kPeriodic, Boundary::kWall, Boundary::kWall};
  d.upper_wall_velocity = {0, 0, 0.05};  // Re = U L/nu = 0.05
  std::array<Field, 3> w;
  for (Diffusion diffusion : {Diffusion::kCrankNicolson, Diffusion::kExplicit}) {
    Fluid f(d, decompose(d, MPI_COMM_SELF), unit_fluid(diffusion, 0.0));
    const double dt = 0.9 * viscous_step_limit(d.spacing, 1.0);
    for (int n = 0; n < 3000; ++n) f.step(dt);  // ~30 viscous times L^2/(pi^2 nu)
    EXPECT_LT(f.diagnostics().max_divergence, 1e-10);
    if (diffusion == Diffusion::kCrankNicolson) {
      w = f.u;
      continue;
    }
    double diff = 0, peak = 0;
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 8; ++k)
        for (int j = 0; j < 8; ++j)
          for (int i = 0; i < 4; ++i) {
            diff = std::max(diff, std::abs(f.u[c](i, j, k) - w[c](i, j, k)));
            peak = std::max(peak, std::abs(f.u[c](i, j, k)));
          }
    EXPECT_GT(peak, 0.01);  // the lid drives a vortex
    EXPECT_LT(diff, 1e-10 * peak);
  }
}

// Re << 1 with Crank-Nicolson at the CFL step: diffusion numbers of ~10^3 stay stable.
TEST(Fluid, StokesLimitStableWithCrankNicolsonAtTheCflStep) {
  const Domain d = channel(16);
  FluidOptions o = unit_fluid(Diffusion::kCrankNicolson, 800.0);
  o.viscosity = 100.0;  // u_max = F L^2/(8 eta) = 1, Re = 0.01
  Fluid f(d, decompose(d, MPI_COMM_SELF), o);
  // CN damps the stiffest modes only slowly (|amplification| ~ 0.985 per step here), but never amplifies.
  double peak = 0;
  for (int n = 0; n < 2000; ++n) {
    f.step(std::min(f.stable_dt(0.5), 0.5 * d.spacing / 1.0));
    peak = std::max(peak, f.diagnostics().max_velocity);
  }
  EXPECT_LT(peak, 1.5);  // the start-up overshoot of CN at huge diffusion numbers (1.16 here), bounded
  const double nu_dt_l2 = 100.0 * 0.5 * d.spacing / 1.0 / (d.spacing * d.spacing);
  EXPECT_GT(nu_dt_l2, 100.0);
  EXPECT_LT(max_error_u(f, [&](int, int j, int) { return discrete_poiseuille(d, o, j); }), 1e-9);
  EXPECT_LT(viscous_step_limit(d.spacing, 100.0), 0.5 * d.spacing);  // explicit would be bound by viscosity
}

TEST(Fluid, ProjectionLeavesRoundOffDivergence) {
  Domain d;
  d.cells = {8, 12, 6};
  d.spacing = 0.1;
  d.boundary = {Boundary::kWall, Boundary::kWall, Boundary::kPeriodic};
  const FluidOptions o = unit_fluid(Diffusion::kCrankNicolson, 0.0);
  Fluid f(d, decompose(d, MPI_COMM_SELF), o);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int c = 0; c < 3; ++c)
    for (double& v : f.u[c].storage()) v = U(rng);
  f.fill_all_ghosts();
  EXPECT_GT(f.diagnostics().max_divergence, 1.0);  // random: far from solenoidal
  f.step(1e-3);
  EXPECT_LT(f.diagnostics().max_divergence, 1e-11);
}

TEST(Fluid, FlowRateDrivingHoldsTheFlux) {
  const Domain d = channel(16);
  FluidOptions o = unit_fluid(Diffusion::kCrankNicolson, 0.0);
  o.flow_rate = 0.05;
  Fluid f(d, decompose(d, MPI_COMM_SELF), o);
  for (int n = 0; n < 1500; ++n) f.step(0.02);
  // The flux itself is held by construction (a uniform correction after each projection); what must come
  // out is the steady flow that carries it: the discrete Poiseuille profile of the equivalent force, at
  // every cell, and that force (mutation: a correction that is not uniform in y, or a forcing not fed back
  // into the next step, leaves a profile or a force off by far more than 1e-9).
  double q_per_unit_force = 0;
  for (int j = 0; j < 16; ++j)
    q_per_unit_force += discrete_poiseuille(d, unit_fluid(Diffusion::kCrankNicolson), j) * d.spacing;
  const double force = 0.05 / q_per_unit_force;
  EXPECT_NEAR(f.forcing(), force, 1e-9 * force);
  EXPECT_LT(max_error_u(f,
                        [&](int, int j, int) {
                          return force * discrete_poiseuille(d, unit_fluid(Diffusion::kCrankNicolson), j);
                        }),
            1e-9 * force * discrete_poiseuille(d, unit_fluid(Diffusion::kCrankNicolson), 8));
}
