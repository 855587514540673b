// Constitutive correlations of dense non-Brownian suspensions, in both views:
//   pressure-imposed  mu(J), phi(J)        (J = eta_f gamma_dot / p_p, the viscous number)
//   volume-imposed    eta_s(phi), eta_n(phi) (relative shear and normal viscosities)
// with their hydrodynamic and contact parts (DESIGN.md §4; the paper's §1 and §5).
//
// Numerical contract, for every correlation:
//   * the divergences at phi -> phi_c are evaluated in eps = 1 - phi/phi_c, so they return +inf exactly at
//     eps = 0 and never a huge finite number from cancellation;
//   * outside the domain (phi < 0, phi > phi_c, J < 0, NaN input) the result is NaN;
//   * J = 0 and J = +inf give the limits (mu(0) = mu_1, phi(0) = phi_c; mu(inf) = inf, phi(inf) = 0).
// All quantities are dimensionless.
#pragma once

#include <string_view>

namespace rheobed::rheology {

// Boyer, Guazzelli & Pouliquen (2011), PRL 107, 188301:
//   mu(J)  = mu_1 + (mu_2 - mu_1)/(1 + I_0/J) + J + (5/2) phi_c J^(1/2)
//   phi(J) = phi_c / (1 + J^(1/2))
// The first two terms are the contact part, the last two the hydrodynamic part (which reduces to the
// Einstein viscosity at low phi).
struct Boyer2011 {
  double mu1 = 0.32;     // static friction coefficient mu_c
  double mu2 = 0.7;      // friction coefficient at large J
  double i0 = 0.005;     // J scale of the contact friction
  double phi_c = 0.585;  // jamming volume fraction

  // Pressure-imposed view.
  double mu(double J) const;
  double mu_contact(double J) const;  // mu_1 + (mu_2 - mu_1)/(1 + I_0/J)
  double mu_hydro(double J) const;    // J + (5/2) phi_c sqrt(J)
  double phi(double J) const;

  // Volume-imposed view. J(phi) = ((phi_c - phi)/phi)^2 inverts phi(J).
  double viscous_number(double phi) const;
  double eta_n(double phi) const;          // phi^2 (phi_c - phi)^-2 = 1/J(phi)
  double eta_s(double phi) const;          // eta_s_hydro + eta_s_contact = mu(J(phi)) / J(phi)
  double eta_s_hydro(double phi) const;    // 1 + (5/2) phi (1 - phi/phi_c)^-1
  double eta_s_contact(double phi) const;  // mu_c(phi) eta_n(phi)
  double mu_c(double phi) const;           // mu_1 + (mu_2 - mu_1)/(1 + I_0 eta_n(phi)): mu_contact(J(phi))

  // The critical friction coefficient (J -> 0 limit of mu).
  double critical_friction() const { return mu1; }
};

// Which normal stress Morris & Boulay's eta_n stands for. Their eta_n is the trace-like normalisation of
// the anisotropic particle stress with Q = diag(1, lambda_2, lambda_3). Our p_p is the vertical
// (gradient-direction) normal stress, so kGradientDirection (lambda_2 = 0.8) is the consistent choice and
// the default: it gives mu_c = K_s/(lambda_2 K_n) = 0.167, the paper's "0.17". kPlain uses eta_n as
// printed (mu_c = K_s/K_n = 0.133). Every figure states which one it used.
enum class MorrisNormalisation { kGradientDirection, kPlain };
std::string_view to_string(MorrisNormalisation n);

// Morris & Boulay (1999), J. Rheol. 43, 1213:
//   eta_s = 1 + (5/2) phi (1 - phi/phi_m)^-1 + K_s (phi/phi_m)^2 (1 - phi/phi_m)^-2
//   eta_n = lambda K_n (phi/phi_m)^2 (1 - phi/phi_m)^-2,    lambda = lambda_2 or 1 (see above)
// and, with J = 1/eta_n, the pressure-imposed view in closed form:
//   phi(J) = phi_m / (1 + sqrt(lambda K_n J)),   mu(J) = K_s/(lambda K_n) + J + (5/2) phi_m sqrt(J/(lambda
//   K_n)).
struct MorrisBoulay1999 {
  double k_s = 0.1;
  double k_n = 0.75;
  double phi_m = 0.68;
  double lambda2 = 0.8;  // gradient-direction entry of the anisotropy tensor Q = diag(1, 0.8, 0.5)
  MorrisNormalisation normalisation = MorrisNormalisation::kGradientDirection;

  // The factor multiplying K_n in eta_n: lambda_2 or 1.
  double normal_factor() const { return normalisation == MorrisNormalisation::kPlain ? 1.0 : lambda2; }

  double mu(double J) const;
  double mu_contact(double J) const;  // K_s/(lambda K_n): the contact part is J-independent
  double mu_hydro(double J) const;    // J + (5/2) phi_m sqrt(J/(lambda K_n))
  double phi(double J) const;

  double viscous_number(double phi) const;  // 1/eta_n(phi)
  double eta_n(double phi) const;
  double eta_s(double phi) const;
  double eta_s_hydro(double phi) const;    // 1 + (5/2) phi (1 - phi/phi_m)^-1
  double eta_s_contact(double phi) const;  // K_s (phi/phi_m)^2 (1 - phi/phi_m)^-2

  double critical_friction() const { return k_s / (normal_factor() * k_n); }
};

// Einstein (1906/1911): the dilute shear viscosity eta_s = 1 + (5/2) phi. NaN for phi outside [0, 1].
double einstein_eta_s(double phi);

}  // namespace rheobed::rheology
