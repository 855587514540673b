// Particle contact laws of the DEM (Biegert et al. 2017; the paper's eqs particle_forces-lin_tan;
// DESIGN.md §5), as small pure functions: the kernels that interactions.hpp composes into a contact law.
//
//   normal      F_n = -k_n zeta^{3/2} n - d_n g_n   (Hertzian spring, linear dashpot)
//   tangential  F_t = -k_t xi - d_t g_t, capped at mu_f |F_n|, spring xi kept in the tangent plane
//   lubrication F_l = -6 pi eta_f R_eff^2 g_n / max(zeta_gap, zeta_min),  0 < zeta_gap <= 2 lambda
//
// Conventions: n is the unit vector from particle p to particle q (or to the wall), zeta > 0 the overlap,
// g = u_p - u_q (+ rotation at the contact point) the relative velocity, g_n = (g . n) n > 0 when
// approaching; forces are those on p. SI units throughout.
#pragma once

#include "rheobed/base/constants.hpp"

#include <cmath>

namespace rheobed::dns {

struct Vec3 {
  double x = 0, y = 0, z = 0;
  // Component `axis` (0: x, 1: y, 2: z), and the vector s e_axis.
  double operator[](int axis) const { return axis == 0 ? x : (axis == 1 ? y : z); }
  static Vec3 along(int axis, double s) {
    return axis == 0 ? Vec3{s, 0, 0} : (axis == 1 ? Vec3{0, s, 0} : Vec3{0, 0, s});
  }
  friend Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  friend Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  friend Vec3 operator*(double s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }
  friend double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
  friend double norm(Vec3 a) { return std::sqrt(dot(a, a)); }
  friend Vec3 cross(Vec3 a, Vec3 b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
  }
  Vec3& operator+=(Vec3 b) { return *this = *this + b; }
  Vec3& operator-=(Vec3 b) { return *this = *this - b; }
};

// Adaptive collision time model (Kempe & Froehlich 2012), closed form of Ray, Kempe & Froehlich (2015):
// the k_n, d_n that give restitution e and contact duration T_c for the normal impact speed u_in:
//   nu = ln^2 e, lam = (-C nu/2 + sqrt(C^2 nu^2/4 + a^2 tau0^2 nu))/(a^2 tau0^2),
//   t* = sqrt(1 - A lam - B lam^2) T_c/tau0, d_n = 2 lam m_eff/t*, k_n = m_eff/sqrt(u_in t*^5),
// A = 0.716, B = 0.830, C = 0.744, a = 1.111, tau0 = 3.218 (within 0.1 % of e for e >= 0.8).
struct NormalCoefficients {
  double stiffness;  // k_n [N/m^{3/2}]
  double damping;    // d_n [kg/s]
};
NormalCoefficients adaptive_normal_coefficients(double restitution, double collision_time,
                                                double effective_mass, double impact_speed);

// The floors that keep enduring contacts finite (DESIGN.md §5): the impact speed is at least the Stokes
// number St_crit speed 9 St_crit eta_f/(rho_p d_p), and k_n at least the stiffness for which the weight
// `load` [N] overlaps by overlap_fraction R: k_n >= load (overlap_fraction R)^{-3/2}.
double critical_impact_speed(double fluid_viscosity, double particle_density, double diameter,
                             double st_crit = 5.0);
double minimum_stiffness(double load, double radius, double overlap_fraction = 1e-3);

// Material Hertz law (peer comparisons, stiff tests): k_n = (4/3) E* sqrt(R_eff), with
// 1/E* = (1 - nu_p^2)/E_p + (1 - nu_q^2)/E_q.
double hertz_stiffness(double youngs_modulus, double poisson_ratio, double effective_radius);
// The dashpot for restitution e with the stiffness given: the same closed form, whose Hertz time scale
// t* = (m_eff^2/(k_n^2 u_in))^{1/5} the stiffness fixes, so d_n = 2 lam(e) m_eff/t*. (Handing the closed
// form the undamped Hertz time as T_c instead over-damps: e = 0.7953 for a requested 0.8.)
NormalCoefficients hertz_normal_coefficients(double restitution, double stiffness, double effective_mass,
                                             double impact_speed);
// Undamped Hertz contact duration 3.218 (m_eff^2/(k_n^2 u_in))^{1/5} for stiffness k_n and speed u_in.
double hertz_contact_time(double stiffness, double effective_mass, double impact_speed);
// The duration of the damped contact for restitution e: hertz_contact_time / sqrt(1 - A lam - B lam^2).
double damped_contact_time(double restitution, double stiffness, double effective_mass, double impact_speed);

// F_n on p for overlap zeta > 0 along n and normal relative velocity g_n (a vector along n).
inline Vec3 normal_force(const NormalCoefficients& c, double overlap, Vec3 n, Vec3 g_n) {
  return -1.0 * (c.stiffness * overlap * std::sqrt(overlap)) * n - c.damping * g_n;
}

// Tangential linear spring-dashpot with Coulomb cap (Thornton et al. 2011, 2013).
struct TangentialCoefficients {
  double stiffness;  // k_t = kappa m_eff pi^2/T_c^2, kappa = 2(1 - nu_P)/(2 - nu_P) [N/m]
  double damping;    // d_t = 2 [-ln e/sqrt(pi^2 + ln^2 e)] sqrt(m_eff k_t) [kg/s]
};
TangentialCoefficients tangential_coefficients(double restitution, double collision_time,
                                               double effective_mass, double poisson_ratio);

struct TangentialSpring {
  Vec3 xi;               // accumulated tangential displacement [m]
  bool sliding = false;  // the last force was at the Coulomb cap
};
// Advances the spring over dt with the tangential relative velocity g_t, rotated into the current tangent
// plane (normal n), and returns F_t on p, capped at mu |F_n|; on sliding the spring is reset to the
// length that carries exactly the capped force. mu is the kinetic `friction` while the contact slides and
// `static_friction` while it sticks (PARTIES' mu_k and mu_s, its "sticking coefficient" 0.8: a contact
// that stuck at the previous step slides only beyond mu_s |F_n|, and one that slid sticks again once the
// spring force falls below mu_k |F_n|). Equal coefficients: plain Coulomb. Inline: it runs once per
// contact and step.
inline Vec3 tangential_force(TangentialSpring& s, const TangentialCoefficients& c, double friction,
                             double static_friction, double normal_force_magnitude, Vec3 n, Vec3 g_t,
                             double dt) {
  // Rotate the stored spring into the current tangent plane, keeping its length: xi - (xi.n) n, scaled by
  // sqrt(1 + e), e = (xi.n)^2/|xi - (xi.n) n|^2. The normal turns little per step, so e is tiny; below
  // 1e-5 the series 1 + e/2 - e^2/8 is exact to round-off (next term e^3/16 < 1e-16) and saves a square
  // root on the critical path. A spring already in the plane (a new contact, a normal that did not turn)
  // is kept as it is.
  Vec3 xi = s.xi;
  const double xn = dot(xi, n);
  if (xn != 0) {
    xi = xi - xn * n;
    const double plane2 = dot(xi, xi);
    if (plane2 > 0) {
      const double e = xn * xn / plane2;
      xi = (e < 1e-5 ? 1.0 + e * (0.5 - 0.125 * e) : std::sqrt(1.0 + e)) * xi;
    }
  }
  xi = xi + dt * g_t;
  Vec3 f = -1.0 * (c.stiffness * xi) - c.damping * g_t;
  const double cap = (s.sliding ? friction : static_friction) * std::abs(normal_force_magnitude),
               fm2 = dot(f, f);
  s.sliding = fm2 > cap * cap;
  if (s.sliding) {
    const double fm = std::sqrt(fm2);
    f = (fm > 0 ? cap / fm : 0.0) * f;
    // Reset: the spring that alone would carry the capped force (the dashpot part is not stored).
    xi = (-1.0 / c.stiffness) * (f + c.damping * g_t);
  }
  s.xi = xi;
  return f;
}

// Lubrication (Cox & Brenner) for a gap zeta_gap > 0 [m] within 2 lambda, limited at zeta_min
// (3e-3 R_p, the surface roughness); zero outside (0, range]. Finite as the gap -> 0.
// With `subtract_range` the force at the range is taken off (Breugem 2010's correction of the film the grid
// already resolves in part): -6 pi eta R^2 (1/max(zeta, zeta_min) - 1/range) g_n, which rises from zero at
// the range instead of switching on at its full value.
inline Vec3 lubrication_force(double fluid_viscosity, double effective_radius, double gap, double min_gap,
                              double range, Vec3 g_n, bool subtract_range = false) {
  if (!(gap > 0.0) || gap > range) return {};
  const double coefficient = 6.0 * base::kPi * fluid_viscosity * effective_radius * effective_radius;
  if (subtract_range) return -1.0 * (coefficient * (1.0 / std::max(gap, min_gap) - 1.0 / range)) * g_n;
  return -1.0 * (coefficient / std::max(gap, min_gap)) * g_n;  // (the paper's law, its bits as before)
}

}  // namespace rheobed::dns
