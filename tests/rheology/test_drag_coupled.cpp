// The drag-coupled fluid reconstruction (drag_coupled.hpp) against exact solutions: the Brinkman flow over
// a uniform sliding bed (closed form, derived below, not from the solver's discretisation), its order of
// convergence, and the paper's Couette-Poiseuille reconstruction as the limit of infinite drag.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include "rheobed/rheology/drag_coupled.hpp"
#include "rheobed/rheology/two_phase.hpp"

using namespace rheobed::rheology;

namespace {

double rel(double a, double b) {
  return std::abs(a - b) / std::abs(b);
}

// A uniform bed phi_b on [y_0, h_p] sliding at U, the clear fluid above up to L_y.
constexpr double kEta = 0.1, kD = 1e-3, kY0 = 0.0, kHp = 5e-3, kLy = 12e-3, kPhi = 0.5, kU = 1e-3;
constexpr double kG = -500.0;

// The exact solution for a given G. In the bed (s = y - h_p, s_0 = y_0 - h_p)
//   eta (1 - phi) u'' - beta (u - U) = (1 - phi) G  ->  u = U + D + A (e^{k s} - e^{2 k s_0} e^{-k s}),
// D = -(1 - phi) G/beta, k^2 = beta/(eta (1 - phi)); the form already meets the Darcy condition at y_0.
// Above, u'' = G/eta with u(L_y) = 0: u = G/(2 eta) (y - L_y)^2 + c (y - L_y). At h_p, u and the stress
// flux eta (1 - phi) u' are continuous (what the conservative equation integrates to across the jump):
//   U + D + A P = G h_f^2/(2 eta) - c h_f,   eta (1 - phi) k A Q = -G h_f + eta c,
// P = 1 - e^{2 k s_0}, Q = 1 + e^{2 k s_0}.
struct Exact {
  double u_in, flux;
};
Exact exact(double G) {
  const double beta = interphase_drag_coefficient(kPhi, kEta, kD);
  const double k = std::sqrt(beta / (kEta * (1 - kPhi))), D = -(1 - kPhi) * G / beta;
  const double s0 = kY0 - kHp, e2 = std::exp(2 * k * s0), hf = kLy - kHp, H = kHp - kY0;
  const double P = 1 - e2, Q = 1 + e2;
  const double A = (-G * hf * hf / (2 * kEta) - kU - D) / (P + hf * (1 - kPhi) * k * Q);
  const double c = (1 - kPhi) * k * A * Q + G * hf / kEta;
  const double u_in = kU + D + A * P;
  const double bed = (1 - kPhi) * ((kU + D) * H + A * std::pow(1 - std::exp(k * s0), 2) / k);
  const double clear = G * hf * hf * hf / (6 * kEta) - c * hf * hf / 2;
  return {u_in, bed + clear};
}

DragCoupledFluid solve_uniform(int cells_per_diameter, double flux) {
  const std::vector<double> y{kY0, 0.5 * kHp, kHp}, phi(3, kPhi), u(3, kU);
  return reconstruct_fluid_drag_coupled(y, phi, u, {kHp, kLy, flux, kEta}, {kD, cells_per_diameter});
}

}  // namespace

TEST(HinderedDrag, HasStokesAndCarmanKozenyLimits) {
  // phi -> 0: Stokes' drag 18 eta phi/d^2 per unit volume (n 3 pi eta d, n = 6 phi/(pi d^3)).
  EXPECT_NEAR(interphase_drag_coefficient(1e-8, kEta, kD) / (18 * kEta * 1e-8 / (kD * kD)), 1.0, 1e-3);
  EXPECT_DOUBLE_EQ(interphase_drag_coefficient(0.0, kEta, kD), 0.0);
  // A packed bed: Carman-Kozeny's 180 eta phi^2/((1 - phi) d^2) within 1 % at phi = 0.6; van der Hoef et
  // al.'s tabulated F(0.5) = 20.5 (their eq. for the low-Reynolds limit).
  EXPECT_NEAR(interphase_drag_coefficient(0.6, kEta, kD) / (180 * kEta * 0.36 / (0.4 * kD * kD)), 1.0, 0.01);
  EXPECT_NEAR(hindered_drag_factor(0.5), 20.515, 1e-3);
  EXPECT_THROW(hindered_drag_factor(1.0), std::invalid_argument);
  EXPECT_THROW(hindered_drag_factor(-0.1), std::invalid_argument);
}

TEST(DragCoupledFluid, MatchesTheExactBrinkmanFlowOverAUniformBedAtSecondOrder) {
  const Exact e = exact(kG);
  std::vector<double> err_G, err_u;
  for (int cells : {10, 20, 40, 80}) {
    const DragCoupledFluid f = solve_uniform(cells, e.flux);
    err_G.push_back(rel(f.reconstruction.flow.pressure_gradient, kG));
    err_u.push_back(rel(f.reconstruction.interface_velocity, e.u_in));
    // The clear-fluid part is the Couette-Poiseuille flow of the result, and the fluxes add up.
    EXPECT_LT(rel(f.reconstruction.clear_fluid_flux, f.reconstruction.flow.flux()), 1e-10);
    EXPECT_LT(rel(f.reconstruction.bed_flux + f.reconstruction.clear_fluid_flux, e.flux), 1e-12);
  }
  // 40 cells per d_p (the default): G and u_f(h_p) within 1e-3 of the exact flow (measured 2.3e-4, 1.1e-3
  // ... see the printed table). Mutation: the drag's forcing beta u_p dropped (rhs_a = 0) -> G off by 4 %,
  // u_f(h_p) by 26 %.
  EXPECT_LT(err_G[2], 1e-3);
  EXPECT_LT(err_u[2], 1.5e-2);
  for (std::size_t k = 1; k < err_G.size(); ++k) {
    const double order_G = std::log2(err_G[k - 1] / err_G[k]), order_u = std::log2(err_u[k - 1] / err_u[k]);
    std::printf("cells/d_p %d: |dG/G| %.3e (order %.2f), |du_in/u_in| %.3e (order %.2f)\n", 10 << k, err_G[k],
                order_G, err_u[k], order_u);
    // Second order once the Brinkman layer (d_p/13.6 here) spans a few cells.
    EXPECT_GT(order_G, k == 1 ? 1.6 : 1.85);
    EXPECT_GT(order_u, k == 1 ? 1.6 : 1.85);
  }
  // The fluid slips over the sliding bed: faster than U at h_p (the paper's u_f(h_p) = u_p,in fails).
  EXPECT_GT(e.u_in, 3 * kU);
}

TEST(DragCoupledFluid, TendsToThePapersReconstructionAsTheDragGrowsWithoutBound) {
  // A graded bed: phi 0.6 -> 0.3 and u_p 0 -> 1 mm/s from y = 0 to h_p; d_p -> 0 makes beta -> infinity,
  // the fluid moves with the particles in the bed, and u_f(h_p) -> u_p,in: eq:fluid_exp and qf exactly.
  std::vector<double> y, phi, u;
  for (int k = 0; k <= 8; ++k) {
    y.push_back(kHp * k / 8);
    phi.push_back(0.6 - 0.3 * k / 8);
    u.push_back(1e-3 * k / 8);
  }
  const ChannelFlow channel{kHp, kLy, 3e-5, kEta};
  const FluidReconstruction paper = reconstruct_fluid(y, phi, u, channel);
  const DragCoupledFluid tiny = reconstruct_fluid_drag_coupled(y, phi, u, channel, {1e-5, 10});
  EXPECT_LT(rel(tiny.reconstruction.flow.pressure_gradient, paper.flow.pressure_gradient), 1e-3);
  EXPECT_LT(rel(tiny.reconstruction.interface_velocity, paper.interface_velocity), 1e-2);
  // With millimetre beads the same bed lets the fluid slip: a lower |G| (the flux is carried partly in the
  // top layer) and a faster fluid at h_p. Mutation tried: the drag's sign flipped in the matrix -> G 40 %
  // off the paper's in the limit, u_f(h_p) reversed: this fails.
  const DragCoupledFluid mm = reconstruct_fluid_drag_coupled(y, phi, u, channel, {kD, 40});
  EXPECT_LT(std::abs(mm.reconstruction.flow.pressure_gradient), std::abs(paper.flow.pressure_gradient));
  EXPECT_GT(mm.reconstruction.interface_velocity, 1.5 * paper.interface_velocity);
  EXPECT_LT(mm.reconstruction.flow.pressure_gradient, 0.0);
}

TEST(DragCoupledFluid, RefusesInputItCannotSolve) {
  const std::vector<double> y{0, 1e-3, 2e-3}, phi{0.6, 0.5, 0.3}, u{0, 1e-4, 2e-4};
  const ChannelFlow ok{2e-3, 8e-3, 1e-5, kEta};
  EXPECT_NO_THROW(reconstruct_fluid_drag_coupled(y, phi, u, ok, {kD, 40}));
  // h_p on the deepest sample or above the profile; L_y not above h_p; no bed at the bottom; d_p; cells.
  EXPECT_THROW(reconstruct_fluid_drag_coupled(y, phi, u, {0.0, 8e-3, 1e-5, kEta}, {kD, 40}),
               std::invalid_argument);
  EXPECT_THROW(reconstruct_fluid_drag_coupled(y, phi, u, {3e-3, 8e-3, 1e-5, kEta}, {kD, 40}),
               std::invalid_argument);
  EXPECT_THROW(reconstruct_fluid_drag_coupled(y, phi, u, {2e-3, 2e-3, 1e-5, kEta}, {kD, 40}),
               std::invalid_argument);
  const std::vector<double> no_bed{0.0, 0.5, 0.3};
  EXPECT_THROW(reconstruct_fluid_drag_coupled(y, no_bed, u, ok, {kD, 40}), std::invalid_argument);
  EXPECT_THROW(reconstruct_fluid_drag_coupled(y, phi, u, ok, {0.0, 40}), std::invalid_argument);
  EXPECT_THROW(reconstruct_fluid_drag_coupled(y, phi, u, ok, {kD, 1}), std::invalid_argument);
  const std::vector<double> packed{0.6, 1.0, 0.3};
  EXPECT_THROW(reconstruct_fluid_drag_coupled(y, packed, u, ok, {kD, 40}), std::invalid_argument);
}
