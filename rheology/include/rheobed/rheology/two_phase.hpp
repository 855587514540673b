// The two-phase model of a sheared bed in a pressure-driven channel and the Couette-Poiseuille
// reconstruction of the clear-fluid flow above it (the paper's §2: eqqdmp2D, eqpp, eq:fluid_exp, qf;
// DESIGN.md §4, which corrects two sign slips of the printed paper).
//
// Coordinates: x streamwise, y up from the bottom wall, top wall at L_y, bed surface h_p, clear-fluid
// height h_f = L_y - h_p, G = dp_f/dx (G < 0 drives flow in +x). Shear stress tau = tau_xy.
//
// Use: given profiles phi(y), u_p(y) inside the bed, the bed height h_p, the channel height L_y, the flow
// rate per unit width q_f,exp = Q_f/L_z and eta_f, reconstruct_fluid() returns G and tau_f(h_p); then
// mixture_shear_stress() and particle_pressure() give tau(y) and p_p(y), and shear_rate() gives
// gamma_dot(y) = du_p/dy. Every function validates its input and throws std::invalid_argument with the
// offending quantity named.
#pragma once

#include <span>
#include <vector>

namespace rheobed::rheology {

// Couette-Poiseuille flow in h_p < y < L_y with u_f(h_p) = u_p,in and u_f(L_y) = 0 (eq:fluid_exp):
//   u_f(y) = G/(2 eta_f) (y^2 - L_y^2) - [u_p,in/h_f + G/(2 eta_f)(h_p + L_y)] (y - L_y).
struct CouettePoiseuille {
  double pressure_gradient;   // G = dp_f/dx [Pa/m]
  double interface_velocity;  // u_p,in [m/s]
  double bed_height;          // h_p [m]
  double channel_height;      // L_y [m]
  double fluid_viscosity;     // eta_f [Pa s]

  // The flow whose clear-fluid flux is q_f [m^2/s]: G = (6 eta_f/h_f^3)(h_f u_p,in - 2 q_f).
  static CouettePoiseuille from_flux(double clear_fluid_flux, double interface_velocity, double bed_height,
                                     double channel_height, double fluid_viscosity);

  double clear_height() const { return channel_height - bed_height; }  // h_f [m]
  double velocity(double y) const;                                     // u_f(y) [m/s]
  double shear_rate(double y) const;                                   // du_f/dy [1/s]
  // q_f = int_{h_p}^{L_y} u_f dy = u_p,in h_f/2 - G h_f^3/(12 eta_f)   [m^2/s]
  double flux() const;
  // tau_f(h_p) = eta_f du_f/dy|_{h_p} = -G h_f/2 - eta_f u_p,in/h_f   [Pa]
  // (the paper prints +G h_f/2: a sign slip; this is the derivative of eq:fluid_exp).
  double interface_stress() const;
};

// Bed flux q_bed = int_{y_0}^{h_p} (1 - phi) u_p dy [m^2/s], exact for the piecewise-linear interpolants of
// phi and u_p. Below the first sample y_0 the bed is taken as immobile (u_p = 0), so the integral starts
// there. h_p must lie within [y_0, y_last].
double bed_flux(std::span<const double> y, std::span<const double> phi, std::span<const double> u_p,
                double bed_height);

struct ChannelFlow {
  double bed_height;       // h_p [m]
  double channel_height;   // L_y [m]
  double flux_per_width;   // q_f,exp = Q_f/L_z [m^2/s]
  double fluid_viscosity;  // eta_f [Pa s]
};

struct FluidReconstruction {
  double interface_velocity;  // u_p,in: u_p interpolated linearly at h_p [m/s]
  double interface_phi;       // phi_in: phi interpolated linearly at h_p [-]
  double bed_flux;            // q_bed [m^2/s]
  double clear_fluid_flux;    // q_f = q_f,exp - q_bed [m^2/s]
  CouettePoiseuille flow;     // the reconstructed clear-fluid flow (G, u_f(y))
  double interface_stress;    // tau_f(h_p) [Pa]
};

// The paper's §2 reconstruction: u_p,in and phi_in at h_p, q_bed, q_f, G, tau_f(h_p).
FluidReconstruction reconstruct_fluid(std::span<const double> y, std::span<const double> phi,
                                      std::span<const double> u_p, const ChannelFlow& channel);

// Mixture shear stress (eqqdmp2D): tau(y) = tau_f(h_p) - G (h_p - y) [Pa]; grows with depth for G < 0 and
// equals eta_f du_f/dy of the Couette-Poiseuille flow above h_p.
std::vector<double> mixture_shear_stress(std::span<const double> y, double interface_stress,
                                         double pressure_gradient, double bed_height);

// Particle pressure (eqpp with the sign corrected: dp_p/dy = -phi delta_rho g, p_p grows downward):
//   p_p(y) = delta_rho g int_y^{y_top} phi dy'   for y < y_top, and 0 for y >= y_top   [Pa],
// exact for the piecewise-linear interpolant of phi. y_top is h_p for the image method and L_y (or the top
// of the data) for DNS; it must lie within the table. delta_rho = rho_p - rho_f [kg/m^3], g = |g| [m/s^2].
std::vector<double> particle_pressure(std::span<const double> y, std::span<const double> phi,
                                      double density_difference, double gravity, double y_top);

// gamma_dot = du/dy by second-order finite differences on a possibly non-uniform grid: the three-point
// central formula inside, the three-point one-sided formulas at both ends. Needs >= 3 points.
std::vector<double> shear_rate(std::span<const double> y, std::span<const double> u);

// Side-wall correction for a duct of width L_z (DESIGN.md §4): the ratio of the laminar flow rate of a
// rectangular duct h_f x L_z to the 2-D channel estimate L_z h_f^3 (-G)/(12 eta_f) at the same G, from the
// exact series (Shah & London 1978); ~ 1 - 0.630 h_f/L_z for h_f <= L_z (0.89 for the paper's run 1,
// 0.73 for run 12). The image method applies it, when asked, to the clear-fluid flux.
double side_wall_flux_factor(double clear_height, double channel_width);

}  // namespace rheobed::rheology
