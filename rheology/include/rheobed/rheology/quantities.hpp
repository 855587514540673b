// The rheological quantities of one point of a depth-resolved profile (DESIGN.md §4):
//   mu = |tau|/p_p,  J = eta_f |gamma_dot|/p_p,  eta_s = |tau|/(eta_f |gamma_dot|) = mu/J,
//   eta_n = p_p/(eta_f |gamma_dot|) = 1/J.
// A quantity whose denominator vanishes, is negative (p_p < 0) or is not finite is NaN: J and mu are NaN
// where p_p = 0 (the top of the bed), eta_s and eta_n where gamma_dot = 0 (the immobile bed). This is the
// "NaN where undefined" rule of the Profile format; fits drop such rows and count them.
#pragma once

#include <span>
#include <vector>

namespace rheobed::rheology {

struct RheologyPoint {
  double mu;     // effective friction coefficient [-]
  double J;      // viscous number [-]
  double eta_s;  // relative shear viscosity [-]
  double eta_n;  // relative normal viscosity [-]
};

// One point. shear_stress [Pa], shear_rate [1/s], particle_pressure [Pa], fluid_viscosity [Pa s] (> 0).
RheologyPoint rheology_point(double shear_stress, double shear_rate, double particle_pressure,
                             double fluid_viscosity);

// Column-wise version for profiles; all spans have the same length (std::invalid_argument otherwise).
struct RheologyColumns {
  std::vector<double> mu, J, eta_s, eta_n;
};
RheologyColumns rheology_columns(std::span<const double> shear_stress, std::span<const double> shear_rate,
                                 std::span<const double> particle_pressure, double fluid_viscosity);

}  // namespace rheobed::rheology
