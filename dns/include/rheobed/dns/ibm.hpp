// Immersed boundaries (DESIGN.md §5): Uhlmann (2005) direct forcing with the Roma et al. (1999) three-point
// delta on the staggered grid, multi-direct forcing (Kempe & Froehlich 2012; Breugem 2012), optional marker
// retraction into the sphere (Breugem 2012).
//
// Markers: N_l quasi-uniform points on a sphere of radius R_m = R - retraction lambda (a Fibonacci lattice),
// N_l = round(V_shell/lambda^3) with V_shell = (pi lambda/3)(12 R_m^2 + lambda^2) the shell of thickness
// lambda, each carrying dV_l = V_shell/N_l (~ lambda^3, Uhlmann's choice).
//
// Interpolation and spreading, per velocity component c at its faces (face index i along c's own axis is at
// i lambda, other axes at (j + 1/2) lambda): the 3 x 3 x 3 points around the marker, weights
// delta_h = phi(r_x) phi(r_y) phi(r_z) (r in cells). Points beyond the domain follow the fluid's boundary
// conditions without ghost storage: periodic axes wrap; on a wall axis the wall-normal component is zero on
// the wall faces and odd about them, a tangential component is mirrored about the wall value (2 U_w - u).
// Spreading adds only into unknowns (wrapped points included); what falls on walls or mirror points is
// absorbed by the wall, so near a wall spreading is not the exact adjoint of interpolation.
//
// One direct forcing of component c with time weight w = 2 alpha_k dt (the weight the stage gives a
// force): f_l = (U_l - I[v]_l)/w at the markers, with U_l = u_p + omega_p x (x_l - x_p) the body's velocity,
// then target += w S[f] (S spreads f_l dV_l/lambda^3 with delta_h). The per-body sums of w f_l dV_l over a
// step (the impulse per unit fluid density) give the force the fluid exerts through the markers,
// F_IBM = -rho_f impulse/dt (the hydrodynamic force of a body at rest in a steady flow; a moving body adds
// the rate of change of the fluid inside it, Kempe & Froehlich 2012: not yet here).
//
// MPI (the fluid's z slabs, domain.hpp): every rank is given every body; a marker's component c belongs to
// the rank whose slab holds the stencil's centre plane round(q_z) (q_z the marker's z in c's index space),
// so its three planes lie within the slab's one ghost layer on each side. Interpolation first copies the
// neighbours' edge planes of the source field into its z ghost planes; spreading adds the points that fall
// on ghost planes into the neighbours' edge planes (a reverse halo; the ghost planes' content is kept).
// Impulses are partial sums over this rank's markers until sum_impulses(); max_slip() is collective. The
// derivation of the one-layer depth: q_z in [k - 1/2, k + 1/2) has the points k - 1, k, k + 1.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "rheobed/base/roma_delta.hpp"
#include "rheobed/dns/contact.hpp"
#include "rheobed/dns/domain.hpp"
#include "rheobed/dns/field.hpp"

namespace rheobed::dns {

// Roma et al. (1999), r in cells: base/roma_delta.hpp (shared with the analysis' coarse graining).
using base::roma_delta;

// Marker directions (unit vectors) and the volume dV_l each marker carries, for a sphere of radius `radius`
// [m] on a grid of spacing [m], markers retracted by `retraction` cells.
struct MarkerShell {
  std::vector<Vec3> directions;
  double radius = 0;  // R_m [m], where the markers sit
  double volume = 0;  // dV_l [m^3]
};
MarkerShell sphere_markers(double radius, double spacing, double retraction = 0.0);

// The IBM's view of a body: a sphere in prescribed motion (fixed: u = omega = 0).
struct ImmersedBody {
  Vec3 x, u, omega;  // centre [m], velocity [m/s], angular velocity [1/s]
  double radius = 0;
};

struct IbmOptions {
  int forcing_iterations = 3;  // direct forcings per RK stage (1: Uhlmann; 3: DESIGN.md's default)
  double retraction = 0.0;     // markers at R - retraction lambda (Breugem 2012 uses 0.3)
};

class ImmersedBoundary {
 public:
  ImmersedBoundary(const Domain& domain, const Slab& slab, const IbmOptions& options);

  // Places the markers of the bodies and their stencils (step 1 of a stage; bodies in prescribed motion may
  // be placed once). Clears nothing: the impulse accumulates until clear_impulse().
  // `close`: pairs of bodies (indices into `bodies`) whose surfaces are closer than the resolved gap (2
  // lambda; the DEM's lubrication range, coupling.hpp). Each leaves out its markers within 1.5 lambda (the
  // delta's half support) of the other's surface: there the stencils of the two shells share velocity
  // unknowns and would force them towards two different rigid motions; the gap's flow is the lubrication
  // force's. A design choice (DESIGN.md §5 names the rule, not the distance): the smallest distance at
  // which no stencil of one shell reaches a point the other's reaches on the line of centres.
  // `wall_gap` [m]: a body whose surface is closer than this to a wall leaves out, by the same rule, its
  // markers within 1.5 lambda of that wall, where their stencils reach the wall's fixed values (PARTIES'
  // LAG_MARKER_FLAG does the same; docs/ibm.md "Gondret's sphere-wall rebound"). -inf (the default): no
  // body leaves out markers for a wall.
  void place(const std::vector<ImmersedBody>& bodies,
             const std::vector<std::pair<std::uint32_t, std::uint32_t>>& close = {},
             double wall_gap = -std::numeric_limits<double>::infinity());

  // Interpolates component c of `v` at every marker (values at the unknowns; see above for the rest).
  void interpolate(const Field& v, int c, std::vector<double>& out) const;
  // target += scale * S[values] for component c: values_l dV_l delta_h(x - x_l)/lambda^3 summed over markers.
  void spread(const std::vector<double>& values, int c, double scale, Field& target) const;
  // One direct forcing of component c: f = (U - I[source])/weight at the markers, target += weight S[f],
  // impulse += weight f dV per body. source and target may be the same field. Collective with more than one
  // rank (the source's z ghost planes are refreshed; spreading's reverse halo).
  void force(Field& source, int c, double weight, Field& target);

  // The largest |U_l - I[u]_l| over the markers and components [m/s]: the no-slip error of a velocity field.
  // Collective (refreshes the z ghost planes of u).
  double max_slip(std::array<Field, 3>& u);
  // Sums the per-body impulses over the ranks (collective; every rank gets the same bits). Call once after a
  // stage's forcings, before reading impulse().
  void sum_impulses();

  int forcing_iterations() const { return options_.forcing_iterations; }
  std::size_t markers() const { return marker_x_.size(); }  // on this rank (any component owned here)
  std::size_t excluded() const { return excluded_; }        // markers left out by the last place()
  const std::vector<ImmersedBody>& bodies() const { return bodies_; }
  // Per body: sum of weight f_l dV_l over the forcings since clear_impulse() [m^4/s]; torque likewise about
  // the centre [m^5/s].
  const std::vector<Vec3>& impulse() const { return impulse_; }
  const std::vector<Vec3>& angular_impulse() const { return angular_impulse_; }
  // Per body: the first moment sum of weight f_l,i r_l,j dV_l about the centre [m^5/s], row-major (i, j): the
  // dipole of the markers' force distribution, which the stress balances of dns-profiles need (the torque is
  // its antisymmetric part).
  const std::vector<std::array<double, 9>>& moment_impulse() const { return moment_impulse_; }
  // Per body: the second moment in y, sum of weight f_l,i r_l,y^2 dV_l [m^6/s] (i = x, y, z): the next term
  // of the depth profiles' multipole expansion of the markers' force.
  const std::vector<Vec3>& moment_yy_impulse() const { return moment_yy_impulse_; }
  void clear_impulse();

 private:
  // Per marker and component, resolved once in place(): for each axis the 3 points' storage offsets (into
  // a Field of the slab's shape, boundary rules applied) and their delta weights. Where every point is an
  // unknown read as it is (periodic axes, interior points of wall axes: nearly every marker of a bed) the
  // interpolation and spreading weights are both the delta and the constant is zero, so the stencil holds
  // one set (112 bytes; interpolation and spreading stream the stencils of ~10^5 markers 27 times a step,
  // and the two sets and 64-bit offsets were twice that). A stencil that reaches a wall or a mirror point
  // names its entry in `rules_`: the interpolation weights (delta x the rule's sign), the spreading weights
  // (delta, 0 off the unknowns) and the constant the moving walls add.
  struct Stencil {
    std::int32_t offset[3][3];
    std::int32_t rule;  // index into rules_, or -1: interpolation = spreading = weight, no constant
    double weight[3][3];
  };
  struct WallRule {
    double interpolation[3][3], spreading[3][3];
    double constant;
  };
  const Stencil& stencil(std::size_t marker, int c) const { return stencils_[marker * 3 + c]; }

  Domain domain_;
  IbmOptions options_;
  std::vector<ImmersedBody> bodies_;
  std::vector<Vec3> marker_x_;         // positions [m]
  std::vector<double> marker_volume_;  // dV_l [m^3]
  std::vector<std::uint32_t> marker_body_;
  std::vector<Stencil> stencils_;        // 3 per marker (components)
  std::vector<WallRule> rules_;          // the stencils that reach a wall's or a mirror's values
  std::vector<std::uint32_t> owned_[3];  // per component: the markers whose stencil centre plane is here
  Slab slab_;
  bool split_ = false;                    // more than one rank: z planes across slabs
  mutable std::vector<double> plane_[4];  // z-plane buffers of the halos
  struct NearPartner {                    // place(): a close partner of the body being placed
    Vec3 offset;                          // its centre from the body's (minimum image)
    double cut2;                          // (its radius + the exclusion reach + a margin)^2
    std::uint32_t body;
  };
  std::vector<NearPartner> near_;
  void exchange_z_ghosts(Field& f);   // ghost planes -1 and nz from the neighbours' edge planes
  void add_z_ghosts(Field& f) const;  // ghost planes added into the neighbours' edge planes, then zeroed
  std::vector<Vec3> impulse_, angular_impulse_;
  std::vector<std::array<double, 9>> moment_impulse_;
  std::vector<Vec3> moment_yy_impulse_;
  mutable std::vector<double> scratch_;
  std::vector<MarkerShell> shells_;  // by radius, reused across place() calls (a bed has few radii)
  std::size_t excluded_ = 0;
  const MarkerShell& shell(double radius);
};

}  // namespace rheobed::dns
