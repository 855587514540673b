// The Roma, Peskin & Berger (1999) three-point delta function, defined once for the immersed boundaries
// (dns/ibm.hpp: interpolation and spreading over a 3-cell stencil) and the coarse graining of the analysis
// (dns/analysis: the kernel W of Goldhirsch 2010 / Weinhart et al. 2012, DESIGN.md §5 "Analysis").
//
//   delta(r) = (1 + sqrt(1 - 3 r^2))/3                      |r| <= 1/2
//            = (5 - 3|r| - sqrt(1 - 3 (1 - |r|)^2))/6        1/2 < |r| <= 3/2
//            = 0                                            beyond,            r in units of the width h.
// Its moments: integral 1, first moment 0, and the partition of unity sum_j delta(r - j) = 1 for every r.
//
// roma_delta_cdf(r) = integral_{-inf}^{r} delta(s) ds in closed form, with
//   G(t) = integral_0^t sqrt(1 - 3 s^2) ds = t sqrt(1 - 3 t^2)/2 + asin(sqrt(3) t)/(2 sqrt(3)):
//   for 0 <= a <= 1/2:   integral_0^a delta = a/3 + G(a)/3
//   for 1/2 < a <= 3/2:  integral_0^a delta = I(1/2) + [5(a - 1/2) - 3/2 (a^2 - 1/4) - G(1/2) + G(1 - a)]/6
// (the outer piece with t = 1 - s), and cdf(r) = 1/2 + sign(r) integral_0^|r| delta by symmetry. The
// analysis integrates coarse-grained force densities from y to the top wall with it, exactly (no
// quadrature of the kernel): tests/dns/test_analysis.cpp checks it against GSL's adaptive quadrature.
#pragma once

#include <algorithm>
#include <cmath>

namespace rheobed::base {

inline double roma_delta(double r) {
  r = std::abs(r);
  if (r <= 0.5) return (1.0 + std::sqrt(1.0 - 3.0 * r * r)) / 3.0;
  if (r <= 1.5) {
    const double q = 1.0 - r;
    return (5.0 - 3.0 * r - std::sqrt(std::max(0.0, 1.0 - 3.0 * q * q))) / 6.0;
  }
  return 0.0;
}

// The three weights of a stencil at once: the points base, base + 1, base + 2 around q (in cells), with
// base = floor(q + 1/2) - 1, so that r_1 = q - (base + 1) lies in [-1/2, 1/2) and the outer points sit at
// r_1 + 1 and r_1 - 1. The three share one square root, sqrt(1 - 3 r_1^2), bit for bit: 1 - |r_0| = -r_1
// and 1 - |r_2| = r_1 exactly. (For 2 <= q < 2^52 the differences q - k, k an integer, are exact, q's last
// bit being coarser than that of any |q - k| <= 3/2, and 1 - |r| is exact for |r| in [1/2, 3/2] by
// Sterbenz's lemma; below q = 2 each weight takes its own square root, as roma_delta.) The weights equal
// roma_delta(q - (base + n)) bit for bit (tests/dns/test_ibm.cpp) at a third of the square roots: the
// immersed boundaries place 18 weights per marker at every stage.
inline int roma_delta_triple(double q, double weights[3]) {
  const int base = static_cast<int>(std::floor(q + 0.5)) - 1;
  if (!(q >= 2.0)) {  // below 2 the differences q - k need bits q lacks (the grid's first cells): one each
    for (int n = 0; n < 3; ++n) weights[n] = roma_delta(q - (base + n));
    return base;
  }
  const double r0 = q - base, r1 = q - (base + 1), r2 = -(q - (base + 2));  // r0, |r1| <= 1/2, r2 > 0
  const double a1 = std::abs(r1);
  const double root = std::sqrt(1.0 - 3.0 * a1 * a1);
  // r0 = 1/2 exactly (r1 = -1/2) is roma_delta's inner branch; both branches give 1/2 there, exactly.
  weights[0] = r0 <= 0.5 ? (1.0 + root) / 3.0 : (5.0 - 3.0 * r0 - root) / 6.0;
  weights[1] = (1.0 + root) / 3.0;
  weights[2] = (5.0 - 3.0 * r2 - root) / 6.0;
  return base;
}

// d delta/dr: -r/sqrt(1 - 3 r^2) for |r| <= 1/2, sign(r) (-3 - 3 (1 - |r|)/sqrt(1 - 3 (1 - |r|)^2))/6 for
// 1/2 < |r| <= 3/2 (continuous: -1 at |r| = 1/2 from both sides, 0 at 3/2), 0 beyond.
inline double roma_delta_derivative(double r) {
  const double a = std::abs(r), sign = r < 0 ? -1.0 : 1.0;
  if (a <= 0.5) return -r / std::sqrt(1.0 - 3.0 * r * r);
  if (a <= 1.5) {
    const double q = 1.0 - a;
    return sign * (-3.0 - 3.0 * q / std::sqrt(std::max(1e-300, 1.0 - 3.0 * q * q))) / 6.0;
  }
  return 0.0;
}

namespace detail {
// integral_0^t sqrt(1 - 3 s^2) ds for |t| <= 1/sqrt(3).
inline double roma_g(double t) {
  const double s3 = std::sqrt(3.0);
  const double u = std::clamp(s3 * t, -1.0, 1.0);
  return 0.5 * t * std::sqrt(std::max(0.0, 1.0 - 3.0 * t * t)) + std::asin(u) / (2.0 * s3);
}
// integral_0^a delta for a >= 0.
inline double roma_half_integral(double a) {
  if (a <= 0.5) return a / 3.0 + roma_g(a) / 3.0;
  const double inner = 0.5 / 3.0 + roma_g(0.5) / 3.0;
  if (a >= 1.5) return 0.5;
  return inner + (5.0 * (a - 0.5) - 1.5 * (a * a - 0.25) - roma_g(0.5) + roma_g(1.0 - a)) / 6.0;
}
}  // namespace detail

inline double roma_delta_cdf(double r) {
  if (r <= -1.5) return 0.0;
  if (r >= 1.5) return 1.0;
  const double half = detail::roma_half_integral(std::abs(r));
  return r >= 0 ? 0.5 + half : 0.5 - half;
}

}  // namespace rheobed::base
