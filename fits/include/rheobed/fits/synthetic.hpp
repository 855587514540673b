// Synthetic rheology profiles with certified parameters, for tests, the bundled datasets and the studies.
//
// bed_profile(): a physically consistent bed under the two-phase model of the paper's §2 (DESIGN.md §4).
//   The mixture stress is tau(y) = tau_f - G (h_p - y); the particle pressure obeys
//   dp_p/dy = -delta_rho g phi(J) with J solving mu(J) = tau/p_p, integrated downward from p_p(h_p) = 0 by
//   RK4 on a fine sub-grid (started from the exact near-surface asymptote p_p ~ (delta_rho g phi_c d)^2/(4
//   tau_f), where phi ~ phi_c/sqrt(J) and mu ~ J). Where tau/p_p < mu(0) the bed is static (J = 0, gamma_dot
//   = 0). Then gamma_dot = J p_p/eta_f, u_p = int gamma_dot dy from the bottom, and every Profile column
//   follows. The law must have mu increasing in J (Boyer and Morris & Boulay do).
// law_profile(): a manufactured profile lying exactly on given mu(J), phi(J) over a prescribed J(y)
//   (J = J_top exp(-(h - y)/l)) and p_p(y) = p_scale (h - y)/h + p_floor: it tests estimators, not physics.
// add_noise(): multiplicative Gaussian noise on tau, gamma_dot and p_p (and additive on phi), each
//   correlated over neighbouring bins by a Gaussian kernel of the stated correlation length and
//   normalised to the stated standard deviation, then propagated: mu, J, eta_s, eta_n are recomputed
//   from the noisy tau, gamma_dot, p_p, so mu and J share p_p's error as in real profiles.
#pragma once

#include <cstdint>
#include <functional>

#include "rheobed/rheology/profile.hpp"

namespace rheobed::fits {

struct BedSetup {
  double fluid_viscosity = 0.39;      // eta_f [Pa s]
  double density_difference = 1210;   // rho_p - rho_f [kg/m^3]
  double gravity = 9.81;              // |g| [m/s^2]
  double particle_diameter = 1.1e-3;  // d_p [m]
  double bed_height = 0.02;           // h_p [m]
  double interface_stress = 2.0;      // tau_f(h_p) [Pa]
  double pressure_gradient = -100.0;  // G [Pa/m]
  double bin_spacing = 0.25e-3;       // output bin spacing [m]
  double bottom = 0.0;                // lowest bin [m]
};

using Law = std::function<double(double)>;  // of J

// A bed on the law (mu_of_j, phi_of_j) under the given tau_f(h_p) and G: rheology/bed_flow.hpp's bed column
// (bed_under_stress; no flux condition). Rows from `bottom` up to h_p (the top row has p_p = 0, so J and mu
// are NaN there, as in real profiles). Scalars: h_p_m, d_p_m, dpdx_pa_m, tau_f_hp_pa, h_c_m (top of the
// static bed, or the lowest row if all flows).
rheology::Profile bed_profile(const BedSetup& setup, const Law& mu_of_j, const Law& phi_of_j);

struct ManufacturedSetup {
  int rows = 300;
  double height = 0.03;           // h [m], rows uniformly in (0, h)
  double j_top = 3e-2;            // J at the top row
  double j_decay_length = 0.006;  // l [m]
  double pressure_scale = 50;     // [Pa]
  double pressure_floor = 1;      // [Pa]
  double fluid_viscosity = 0.39;
  double particle_diameter = 1e-3;  // d_p [m], recorded as the scalar d_p_m
};
rheology::Profile law_profile(const ManufacturedSetup& setup, const Law& mu_of_j, const Law& phi_of_j);

struct NoiseModel {
  double tau = 0.0;                 // relative standard deviation of tau
  double gamma_dot = 0.0;           // relative standard deviation of gamma_dot
  double p_p = 0.0;                 // relative standard deviation of p_p
  double phi = 0.0;                 // absolute standard deviation of phi
  double correlation_length = 0.0;  // [m]; 0 = independent bins
  std::uint64_t seed = 1;
};
// Needs y_m, phi, tau_pa, gamma_dot_1_s, p_p_pa; rewrites those and mu, J, eta_s, eta_n.
rheology::Profile add_noise(const rheology::Profile& profile, const NoiseModel& noise,
                            double fluid_viscosity);

}  // namespace rheobed::fits
