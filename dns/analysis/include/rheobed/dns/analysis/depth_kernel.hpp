// The coarse-graining kernel of the depth profiles (DESIGN.md §5 "Analysis"; Goldhirsch 2010, Weinhart et
// al. 2012; the paper's eq:cg_general). In 3-D, W(r) = prod_a delta(r_a/h)/h with the Roma delta
// (base/roma_delta.hpp) and h = half_width/1.5, so that W's support reaches half_width (the paper's
// |r| = 1.5 d_p) from the particle in each direction; its integral is 1. Averaged over x and z (the
// paper's eq:averaging_operator), a particle at height y_s contributes delta((y - y_s)/h)/(h L_x L_z): only
// the 1-D kernel in y is ever needed, and the profiles are exact sums over particles, independent of the
// output grid.
//
// Walls: dns-profiles analyses channels with walls at y = 0 and y = L. The kernel is mirrored at both
// (images at -y_s and 2L - y_s), so that it integrates to 1 over [0, L] for every source: mass, momentum and
// force are conserved by the coarse graining, p_p at the bottom equals the whole submerged weight, and the
// integrals from y to the top wall are exact. Within half_width of a wall the images bias the profile
// (a linear profile is not reproduced there); away from the walls the kernel is symmetric and reproduces
// linear profiles exactly.
#pragma once

#include <vector>

namespace rheobed::dns::analysis {

class DepthKernel {
 public:
  // half_width [m] > 0 and < length/2; length = L_y [m].
  DepthKernel(double half_width, double length);

  double half_width() const { return 1.5 * h_; }
  double length() const { return length_; }
  // W_m(y; y_s) [1/m]: the mirrored 1-D kernel at y of a source at y_s.
  double weight(double y, double source) const;
  // integral_y^L W_m(t; y_s) dt: the fraction of a source's coarse-grained density above y (1 at y = 0,
  // 0 at y = L), in closed form.
  double above(double y, double source) const;
  // d above(y; y_s)/d y_s [1/m]: how the integral above y changes when the source moves up; W_m(y; y_s)
  // away from the walls (the images enter with their signs). A force dipole D (a force f at y_s + r and -f at
  // y_s, D = f r) adds D times this to an integral from y to the top.
  double above_slope(double y, double source) const;
  // d^2 above(y; y_s)/d y_s^2 [1/m^2]: a second moment Q = sum f r^2 adds Q/2 times this.
  double above_curvature(double y, double source) const;
  // integral_{-R}^{R} pi (R^2 - t^2) W_m(y; y_s + t) dt [m^2]: the sphere's exact cross-section pi(R^2 - t^2)
  // at height y_s + t smoothed by the same kernel (Gauss-Legendre, 8 points on each smooth piece of the
  // Roma delta: exact to round-off for this integrand). Divided by L_x L_z it is the sphere's share of the
  // volume fraction; its integral over y is the sphere's volume.
  double slice(double y, double source, double radius) const;

 private:
  double slice_term(double c, double radius) const;  // integral pi (R^2 - t^2) delta((t - c)/h)/h dt
  double h_, length_;
};

// The output grid: n = max(1, round(L/dy)) cells of equal height on [0, L], values at their centres.
std::vector<double> depth_grid(double length, double dy);

}  // namespace rheobed::dns::analysis
