// The immersed-boundary kernels against exact properties: the Roma delta's moments, the marker shell,
// interpolation exact for linear fields (also through the periodic wrap and the wall mirrors), spreading
// that conserves the total force and is the adjoint of interpolation; and the coupled solver on Zick &
// Homsy's simple cubic array (published data, ../shared/reference/zick_homsy1982_simple_cubic_K.csv).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rheobed/base/constants.hpp"
#include "rheobed/dns/array_drag.hpp"
#include "rheobed/dns/ibm.hpp"

using namespace rheobed::dns;
using rheobed::base::kPi;

namespace {
Domain box(Boundary y = Boundary::kPeriodic, Boundary z = Boundary::kPeriodic) {
  Domain d;
  d.cells = {12, 10, 8};
  d.spacing = 0.5;
  d.boundary = {Boundary::kPeriodic, y, z};
  return d;
}

// Position of the unknown (i, j, k) of component c.
Vec3 face(const Domain& d, int c, int i, int j, int k) {
  const double l = d.spacing;
  return {(i + (c == 0 ? 0.0 : 0.5)) * l, (j + (c == 1 ? 0.0 : 0.5)) * l, (k + (c == 2 ? 0.0 : 0.5)) * l};
}

template <class F>
Field sample(const Domain& d, int c, F&& f) {
  Field out(d.cells[0], d.cells[1], d.cells[2]);
  for (int k = 0; k < d.cells[2]; ++k)
    for (int j = 0; j < d.cells[1]; ++j)
      for (int i = 0; i < d.cells[0]; ++i) out(i, j, k) = f(face(d, c, i, j, k));
  return out;
}
}  // namespace

// Roma et al. (1999): for every shift r the weights sum to 1, their first moment is 0 and their squares sum
// to 1/2; support 3/2. Mutation tried: (5 - 3r + sqrt(...))/6 in the outer branch breaks all three.
TEST(Ibm, RomaDeltaMoments) {
  for (double r = 0; r < 1; r += 0.0137) {
    double m0 = 0, m1 = 0, sq = 0;
    for (int i = -2; i <= 3; ++i) {
      const double w = roma_delta(r - i);
      m0 += w;
      m1 += (r - i) * w;
      sq += w * w;
    }
    EXPECT_NEAR(m0, 1.0, 1e-14) << r;
    EXPECT_NEAR(m1, 0.0, 1e-14) << r;
    EXPECT_NEAR(sq, 0.5, 1e-14) << r;
  }
  EXPECT_EQ(roma_delta(1.5), 0.0);
  EXPECT_EQ(roma_delta(-1.6), 0.0);
  EXPECT_NEAR(roma_delta(0.0), 2.0 / 3.0, 1e-15);
}

// The stencil's three weights with one shared square root (roma_delta_triple, what placement uses) are
// roma_delta's bit for bit: at scattered positions, on the half-integers where the middle point's
// neighbour switches branch, on the integers, below q = 2 (where it falls back to roma_delta) and far from
// it. Mutation tried: the shared root from 1 - 3 (r_1 r_1) instead of 1 - (3 r_1) r_1 (one rounding
// moved) differs in the last bit at 10 391 of the ~100 k positions' weights; dropping the r_0 = 1/2 branch
// does not (both branches are exact there). Without the fallback below 2, five weights differ near q = 0.5
// (q - k inexact; one weight -5.6e-17 where roma_delta gives 0).
TEST(Ibm, RomaDeltaTripleIsRomaDeltaBitForBit) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> any(-3.0, 1000.0);
  std::vector<double> qs;
  for (int n = 0; n < 100000; ++n) qs.push_back(any(rng));
  for (int k = -3; k <= 40; ++k) {
    qs.push_back(k);
    qs.push_back(k + 0.5);
    qs.push_back(std::nextafter(k + 0.5, -10.0));
    qs.push_back(std::nextafter(k + 0.5, 10.0));
  }
  int mismatches = 0;
  for (const double q : qs) {
    double w[3];
    const int base = rheobed::base::roma_delta_triple(q, w);
    EXPECT_EQ(base, static_cast<int>(std::floor(q + 0.5)) - 1);
    for (int n = 0; n < 3; ++n)
      if (w[n] != roma_delta(q - (base + n)) ||
          std::signbit(w[n]) != std::signbit(roma_delta(q - (base + n))))
        ++mismatches;
  }
  EXPECT_EQ(mismatches, 0);
}

// Uhlmann's shell: N_l = round(V_shell/lambda^3), dV_l N_l = V_shell; the Fibonacci lattice is quasi-uniform
// (centroid at the centre, nearest-neighbour distances within a factor 1.6 of each other).
TEST(Ibm, MarkerShellIsQuasiUniform) {
  for (double cells : {8.0, 16.0, 25.6}) {
    const double l = 1e-4, R = 0.5 * cells * l;
    for (double retraction : {0.0, 0.3}) {
      const MarkerShell s = sphere_markers(R, l, retraction);
      const double Rm = R - retraction * l;
      const double shell = kPi * l / 3 * (12 * Rm * Rm + l * l);
      EXPECT_NEAR(s.radius, Rm, 1e-15);
      EXPECT_EQ(s.directions.size(), static_cast<std::size_t>(std::lround(shell / (l * l * l))));
      EXPECT_NEAR(s.volume * static_cast<double>(s.directions.size()), shell, 1e-12 * shell);
      EXPECT_NEAR(s.volume, l * l * l, 0.01 * l * l * l);
      Vec3 centroid;
      double nearest_min = 1e9, nearest_max = 0;
      for (std::size_t a = 0; a < s.directions.size(); ++a) {
        centroid += s.directions[a];
        double nearest = 1e9;
        for (std::size_t b = 0; b < s.directions.size(); ++b)
          if (a != b) nearest = std::min(nearest, norm(s.directions[a] - s.directions[b]));
        nearest_min = std::min(nearest_min, nearest);
        nearest_max = std::max(nearest_max, nearest);
      }
      EXPECT_LT(norm(centroid) / static_cast<double>(s.directions.size()), 1e-3);
      EXPECT_LT(nearest_max / nearest_min, 1.6) << cells;
      EXPECT_NEAR(nearest_max * Rm, l, 0.3 * l);  // markers about lambda apart
    }
  }
}

// Interpolation is exact for fields linear within the stencil (zeroth and first moments): in the interior,
// through the periodic wrap, and next to walls, where the tangential mirror about a moving wall's velocity
// continues a Couette profile linearly. Mutation tried: a mirror
// without the wall velocity (-u instead of 2U - u) misses the Couette profile by ~U/3 at the wall; every
// stencil taken as plain (the compact stencils' wall rules ignored, 2026-12-24) fails it too.
TEST(Ibm, InterpolationExactForLinearFields) {
  Domain d = box(Boundary::kWall);  // y walls only: a Couette profile in u, w is not zero on z walls
  d.lower_wall_velocity = {0.3, 0, -0.2};
  d.upper_wall_velocity = {1.3, 0, 0.4};
  const double Ly = d.length(1), Lz = d.length(2);
  Slab slab;
  slab.nz = d.cells[2];
  ImmersedBoundary ibm(d, slab, {});
  std::vector<ImmersedBody> bodies;
  // A body whose markers sit everywhere: interior, across the periodic x and z faces, on both walls.
  bodies.push_back({{0.2 * d.length(0), 0.5 * Ly, 0.5 * Lz}, {}, {}, 0.5 * Ly - 1e-9});
  ibm.place(bodies);
  std::vector<double> got;
  // u and w: Couette in y between the moving walls (tangential to both wall pairs).
  auto couette = [&](int c, double y) {
    return d.lower_wall_velocity[c] + (d.upper_wall_velocity[c] - d.lower_wall_velocity[c]) * y / Ly;
  };
  for (int c : {0, 2}) {
    const Field f = sample(d, c, [&](Vec3 x) { return couette(c, x.y); });
    ibm.interpolate(f, c, got);
    double worst = 0;
    const MarkerShell s = sphere_markers(bodies[0].radius, d.spacing);  // the markers, in place()'s order
    for (std::size_t m = 0; m < got.size(); ++m) {
      const Vec3 x = bodies[0].x + s.radius * s.directions[m];
      worst = std::max(worst, std::abs(got[m] - couette(c, x.y)));
    }
    EXPECT_LT(worst, 1e-12) << "component " << c;
  }
  Domain p = box();
  ImmersedBoundary pi(p, slab, {});
  pi.place({{{0.05 * p.length(0), 0.5 * p.length(1), 0.5 * p.length(2)}, {}, {}, 1.2}});
  for (int c = 0; c < 3; ++c) {
    // Linear in x, y, z within the stencils: the markers stay 1.5 lambda away from where the sampled
    // field jumps (its periodic seam is placed opposite the body in y and z; in x the body straddles the
    // seam x = 0, so the x part is periodic: a constant).
    auto lin = [&](Vec3 x) { return 0.7 + 0.3 * x.y - 0.45 * x.z; };
    const Field f = sample(p, c, lin);
    pi.interpolate(f, c, got);
    const MarkerShell s = sphere_markers(1.2, p.spacing);
    double worst = 0;
    for (std::size_t m = 0; m < got.size(); ++m) {
      Vec3 x = pi.bodies()[0].x + s.radius * s.directions[m];
      worst = std::max(worst, std::abs(got[m] - lin(x)));
    }
    EXPECT_LT(worst, 1e-12) << "component " << c;
  }
}

// Spreading into a periodic box conserves the total force exactly (sum over the grid of the spread field
// times lambda^3 = sum of f_l dV_l), and it is the adjoint of interpolation: <I u, f>_markers(dV) =
// <u, S f>_grid(lambda^3) for any u and f. Mutation tried: spreading without the 1/lambda^3 fails both.
TEST(Ibm, SpreadingConservesAndIsTheAdjoint) {
  const Domain d = box();
  Slab slab;
  slab.nz = d.cells[2];
  ImmersedBoundary ibm(d, slab, {});
  ibm.place({{{0.1, 2.4, 3.9}, {}, {}, 1.3}, {{5.0, 0.3, 1.0}, {}, {}, 0.8}});  // both across seams
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  const double cell = d.spacing * d.spacing * d.spacing;
  for (int c = 0; c < 3; ++c) {
    std::vector<double> f(ibm.markers());
    for (double& v : f) v = U(rng);
    Field spread(d.cells[0], d.cells[1], d.cells[2]);
    ibm.spread(f, c, 1.0, spread);
    Field u = sample(d, c, [&](Vec3) { return U(rng); });
    std::vector<double> at;
    ibm.interpolate(u, c, at);
    const MarkerShell s1 = sphere_markers(1.3, d.spacing), s2 = sphere_markers(0.8, d.spacing);
    double total = 0, markers_side = 0, grid_side = 0, grid_total = 0;
    for (std::size_t m = 0; m < f.size(); ++m) {
      const double dv = m < s1.directions.size() ? s1.volume : s2.volume;
      total += f[m] * dv;
      markers_side += at[m] * f[m] * dv;
    }
    for (int k = 0; k < d.cells[2]; ++k)
      for (int j = 0; j < d.cells[1]; ++j)
        for (int i = 0; i < d.cells[0]; ++i) {
          grid_total += spread(i, j, k) * cell;
          grid_side += u(i, j, k) * spread(i, j, k) * cell;
        }
    EXPECT_NEAR(grid_total, total, 1e-12 * std::abs(total) + 1e-14) << c;
    EXPECT_NEAR(grid_side, markers_side, 1e-12 * std::abs(markers_side) + 1e-14) << c;
  }
}

// The markers' force moments (dns-profiles' multipole terms): the antisymmetric part of the first moment is
// the angular impulse, and for a sphere moving uniformly through fluid at rest (every marker forces the same
// velocity) the second moment in y is the shell's r_y^2 = R_m^2/3 times the impulse, up to the shell's
// quasi-uniformity. Mutation tried: r.x for r.y in the first moment -> fails.
TEST(Ibm, ForceMomentsMatchTheTorqueAndTheShell) {
  const Domain d = box();
  Slab slab;
  slab.nz = d.cells[2];
  ImmersedBoundary ibm(d, slab, {});
  const double R = 1.3;
  ibm.place({{{2.9, 2.4, 1.9}, {0.2, -0.1, 0.05}, {0.3, -0.2, 0.5}, R}});
  for (int c = 0; c < 3; ++c) {
    Field u(d.cells[0], d.cells[1], d.cells[2]), target(d.cells[0], d.cells[1], d.cells[2]);
    ibm.force(u, c, 1.0, target);
  }
  const Vec3 t = ibm.angular_impulse()[0];
  const auto& m = ibm.moment_impulse()[0];
  const double scale = norm(t);
  EXPECT_NEAR(m[7] - m[5], t.x, 1e-12 * scale);  // (r x j)_x = r_y j_z - r_z j_y
  EXPECT_NEAR(m[2] - m[6], t.y, 1e-12 * scale);
  EXPECT_NEAR(m[3] - m[1], t.z, 1e-12 * scale);
  ImmersedBoundary still(d, slab, {});
  still.place({{{2.9, 2.4, 1.9}, {0.2, 0, 0}, {}, R}});
  Field u(d.cells[0], d.cells[1], d.cells[2]), target(d.cells[0], d.cells[1], d.cells[2]);
  still.force(u, 0, 1.0, target);
  const double rm = sphere_markers(R, d.spacing).radius;
  EXPECT_NEAR(still.moment_yy_impulse()[0].x / still.impulse()[0].x, rm * rm / 3, 0.03 * rm * rm / 3);
}

// The coupled solver on Zick & Homsy's simple cubic array at phi = 0.125 (K = 4.292): the drag from the
// body force equals the IBM's force sum (steady momentum balance), and the error falls at least linearly
// with d_p/lambda (measured at nu dt/lambda^2 = 2: +22.3 %, +11.1 %, +8.4 % at 7.4, 12.4, 15.5: order 1.3).
// The error is positive: markers at R and the delta's support outside them make the sphere's hydrodynamic
// radius larger than R (what retraction, Breugem 2012, compensates). Mutation tried: one forcing per stage
// instead of three leaves a leaky boundary, K = 3.511 at 7.4 (-18 %): fails K > K_ZH.
TEST(Ibm, ArrayDragConvergesToZickHomsy) {
  const double k_zh = 4.292;
  double previous_error = 1e9, previous_d = 0;
  for (double n : {8.0, 12.0, 16.0}) {
    ArrayDragOptions o;
    o.phi = 0.125;
    o.cells_per_diameter = n;
    o.diffusion_number = 2;  // 4x fewer steps than the accurate 0.5 (docs/ibm.md); the trend is the same
    const ArrayDragResult r = simple_cubic_array_drag(o);
    ASSERT_TRUE(r.converged) << n;
    std::printf("phi 0.125, d/lambda %.2f: K = %.4f (Zick & Homsy %.3f, %+.1f %%), %d steps, %.2f s\n",
                r.cells_per_diameter, r.K, k_zh, 100 * (r.K / k_zh - 1), r.steps, r.seconds);
    EXPECT_NEAR(r.K_ibm, r.K, 1e-4 * r.K);
    EXPECT_GT(r.K, k_zh) << n;
    const double error = std::abs(r.K / k_zh - 1);
    EXPECT_LT(error, 2.0 / r.cells_per_diameter) << n;  // first order, constant 2 (1.66 measured at 7.4)
    if (previous_d > 0) {
      const double order = std::log(previous_error / error) / std::log(r.cells_per_diameter / previous_d);
      EXPECT_GT(order, 0.9) << n;
    }
    previous_error = error;
    previous_d = r.cells_per_diameter;
  }
}

#include "rheobed/dns/free_bodies.hpp"

// A neutrally buoyant sphere held at the centre of a Couette flow, free to rotate, turns at half the shear
// rate (omega_z = -gamma/2; Stokes flow, Re_p = gamma d^2/nu = 0.064, walls 2 d away), within 2 %
// (measured -0.4965 gamma). The torque comes from the IBM's angular impulse and the rate of change of the
// fluid inside the sphere. Mutations tried: the angular impulse left out (non-finite within 100 steps);
// the inner-fluid term left out diverged before the virtual mass (free_bodies.hpp) and now leaves the steady
// rotation unchanged (it acts on transients only).
TEST(Ibm, NeutrallyBuoyantSphereInCouetteRotatesAtHalfTheShearRate) {
  Domain d;
  d.cells = {32, 32, 32};
  d.spacing = 1e-4;
  d.boundary = {Boundary::kPeriodic, Boundary::kWall, Boundary::kPeriodic};
  const double shear = 0.1, Ly = d.length(1);
  d.lower_wall_velocity = {-0.5 * shear * Ly, 0, 0};
  d.upper_wall_velocity = {0.5 * shear * Ly, 0, 0};
  FluidOptions o;
  o.density = 1000;
  o.viscosity = 1e-3;
  const Slab slab = decompose(d, MPI_COMM_SELF);
  Fluid fluid(d, slab, o);
  for (int k = 0; k < 32; ++k)
    for (int j = 0; j < 32; ++j)
      for (int i = 0; i < 32; ++i) fluid.u[0](i, j, k) = shear * ((j + 0.5) * d.spacing - 0.5 * Ly);
  fluid.fill_all_ghosts();
  ImmersedBoundary ibm(d, slab, {3, 0.3});
  FreeBody sphere;
  sphere.x = {0.5 * d.length(0), 0.5 * Ly, 0.5 * d.length(2)};
  sphere.radius = 4 * d.spacing;  // d_p/lambda = 8
  sphere.density = o.density;
  sphere.translates = false;
  FreeBodies bodies(fluid, ibm, {sphere}, {0, -9.81, 0});
  const double dt = 0.5 * d.spacing * d.spacing / 1e-6;  // nu dt/lambda^2 = 0.5
  double before = 0;
  for (int n = 1; n <= 1200; ++n) {
    fluid.step(dt);
    ASSERT_TRUE(std::isfinite(bodies.bodies()[0].omega.z)) << n;
    if (n == 1100) before = bodies.bodies()[0].omega.z;
  }
  const double omega = bodies.bodies()[0].omega.z;
  std::printf("sphere in Couette: omega_z = %.5f gamma (-0.5 expected), torque %.3g N m\n", omega / shear,
              bodies.hydrodynamic()[0].torque.z);
  EXPECT_NEAR(omega / shear, -0.5, 0.01);
  EXPECT_NEAR(omega, before, 1e-3 * std::abs(omega));          // settled
  EXPECT_NEAR(bodies.bodies()[0].omega.x, 0.0, 1e-3 * shear);  // the marker lattice is not symmetric: 1e-4
}

// Free spheres of density ratio 2.1 (the paper's), 1.1 (PMMA-like), 0.5 and 0.3 released at rest in a
// viscous fluid (Re < 0.3) between walls: stable, sinking or rising, never faster than the unbounded Stokes
// terminal velocity (rho_p - rho_f) g d^2/(18 eta) (the confining box only adds drag; Stokes drag is linear,
// so all four reach the same fraction of it, 0.32-0.33), and not spinning. The validation label runs 10^4
// steps; the unit suite 1000. Mutations tried: the IBM impulse left out of the force (the sphere falls
// freely and leaves the domain within the 1000 steps); no virtual mass (C_v = 0: 0.5 and 0.3 diverge within
// 100 steps, a rotation changing sign every step).
void free_sphere_is_stable(int steps) {
  Domain d;
  d.cells = {16, 40, 16};
  d.spacing = 1e-4;
  d.boundary = {Boundary::kPeriodic, Boundary::kWall, Boundary::kPeriodic};
  FluidOptions o;
  o.density = 1000;
  o.viscosity = 0.1;
  const Slab slab = decompose(d, MPI_COMM_SELF);
  for (double ratio : {2.1, 1.1, 0.5, 0.3}) {
    Fluid fluid(d, slab, o);
    ImmersedBoundary ibm(d, slab, {3, 0.3});
    FreeBody sphere;
    sphere.x = {0.5 * d.length(0), 0.5 * d.length(1), 0.5 * d.length(2)};
    sphere.radius = 4 * d.spacing;
    sphere.density = ratio * o.density;
    FreeBodies bodies(fluid, ibm, {sphere}, {0, -9.81, 0});
    const double dt = 0.5 * d.spacing * d.spacing / (o.viscosity / o.density);
    const double stokes =
        (ratio - 1) * o.density * 9.81 * std::pow(2 * sphere.radius, 2) / (18 * o.viscosity);
    double fastest = 0;
    for (int n = 0; n < steps; ++n) {
      fluid.step(dt);
      const FreeBody& b = bodies.bodies()[0];
      ASSERT_TRUE(std::isfinite(b.u.y) && std::isfinite(b.omega.z)) << ratio << " step " << n;
      fastest = std::max(fastest, norm(b.u));
    }
    const FreeBody& b = bodies.bodies()[0];
    std::printf(
        "rho_p/rho_f %.1f: u_y = %.3g m/s after %d steps (unbounded Stokes %.3g), moved %.2f lambda\n", ratio,
        b.u.y, steps, -stokes, (b.x.y - 0.5 * d.length(1)) / d.spacing);
    EXPECT_LT(b.u.y * (ratio - 1), 0.0) << ratio;                 // sinks when heavier, rises when lighter
    EXPECT_LT(fastest, std::abs(stokes)) << ratio;                // the box adds drag
    EXPECT_GT(std::abs(b.u.y), 0.1 * std::abs(stokes)) << ratio;  // and the sphere does move
    EXPECT_LT(std::abs(b.u.x) + std::abs(b.u.z), 1e-2 * std::abs(b.u.y)) << ratio;
    EXPECT_LT(norm(b.omega) * sphere.radius, 1e-2 * std::abs(b.u.y)) << ratio;
  }
}

TEST(Ibm, HeavyAndLightFreeSpheresAreStable) {
  free_sphere_is_stable(1000);
}
TEST(IbmValidation, HeavyAndLightFreeSpheresStableFor1e4Steps) {
  free_sphere_is_stable(10000);
}
