// The IBM-DEM coupling (coupling.hpp) against truths that do not come from it: FreeBodies' stage-wise
// update (validated against ten Cate's settling sphere, docs/ibm.md) where no contact acts; statics (a
// sphere at rest on a wall carries its submerged weight through the contact alone); the geometry of the
// marker exclusion.
#include <gtest/gtest.h>

#include <cmath>

#include "rheobed/base/constants.hpp"
#include "rheobed/dns/coupling.hpp"
#include "rheobed/dns/free_bodies.hpp"

using namespace rheobed::dns;
using rheobed::base::kPi;

namespace {

Domain channel(int nx, int ny, int nz, double spacing) {
  Domain d;
  d.cells = {nx, ny, nz};
  d.spacing = spacing;
  d.boundary = {Boundary::kPeriodic, Boundary::kWall, Boundary::kPeriodic};
  return d;
}

// The DEM of a coupled scene on this domain: walls at y = 0 and L_y, lubrication from the fluid below the
// resolved gap 2 lambda, T_c = 10 dt.
DemOptions coupled_dem(const Domain& d, const FluidOptions& f, double dt, double virtual_mass) {
  DemOptions o;
  o.length_x = d.length(0);
  o.height = d.length(1);
  o.length_z = d.length(2);
  o.fluid_density = f.density;
  o.lubrication_viscosity = f.viscosity;
  o.lubrication_range = 2 * d.spacing;
  o.collision_time = 10 * dt;
  o.virtual_mass = virtual_mass;
  return o;
}

}  // namespace

// 15 sub-steps per step are PARTIES' 8, 2, 5 (all of dt/15); any other count is rounded per stage.
// Mutation tried: 2 alpha_k replaced by alpha_k gives 4, 1, 3.
TEST(Coupling, StageSubStepsFollowTheStageWeights) {
  EXPECT_EQ(stage_substeps(15), (std::array<int, 3>{8, 2, 5}));
  EXPECT_EQ(stage_substeps(30), (std::array<int, 3>{16, 4, 10}));
  EXPECT_EQ(stage_substeps(1), (std::array<int, 3>{1, 1, 1}));
  EXPECT_THROW(stage_substeps(0), std::invalid_argument);
}

// A sphere settling far from the walls touches nothing: the DEM's velocity-Verlet sub-steps with the force
// frozen within a stage must move it exactly as FreeBodies' stage update (the same force, weight and
// trapezoidal drift), with and without the virtual mass, to round-off. Mutations tried: the sub-steps of
// w/n_k replaced by dt/n_k (u_y half of FreeBodies'); the virtual-mass term left out of the frozen force with
// C_v = 0.5 (u_y off by 2e-4, x_y by 7e-8 m).
TEST(Coupling, WithoutContactsMovesASphereAsFreeBodiesDoes) {
  const Domain d = channel(16, 32, 16, 1e-4);
  FluidOptions f;
  f.density = 1000;
  f.viscosity = 0.1;
  const Slab slab = decompose(d, MPI_COMM_SELF);
  const double dt = 0.5 * d.spacing * d.spacing / (f.viscosity / f.density);
  const Vec3 centre{0.5 * d.length(0), 0.5 * d.length(1), 0.5 * d.length(2)}, g{0, -9.81, 0};
  const double radius = 4 * d.spacing, density = 2100;
  for (double c_v : {0.0, 0.5}) {
    Fluid free_fluid(d, slab, f), dem_fluid(d, slab, f);
    ImmersedBoundary free_ibm(d, slab, {3, 0.3}), dem_ibm(d, slab, {3, 0.3});
    FreeBody body;
    body.x = centre;
    body.radius = radius;
    body.density = density;
    FreeBodies free(free_fluid, free_ibm, {body}, g, c_v);
    ParticleSet p;
    p.add(7, centre, radius, density);
    Dem dem(p, coupled_dem(d, f, dt, c_v));
    ParticleCoupling coupling(dem_fluid, dem_ibm, dem);
    for (int n = 0; n < 100; ++n) {
      free_fluid.step(dt);
      dem_fluid.step(dt);
    }
    const FreeBody& a = free.bodies()[0];
    const ParticleSet& b = dem.particles();
    ASSERT_LT(a.u.y, -1e-4);  // it does settle
    EXPECT_NEAR(b.u[0].y, a.u.y, 1e-9 * std::abs(a.u.y)) << c_v;
    EXPECT_NEAR(b.x[0].y, a.x.y, 1e-9 * radius) << c_v;
    EXPECT_NEAR(norm(b.u[0] - a.u), 0.0, 1e-9 * std::abs(a.u.y)) << c_v;
    // The step-averaged hydrodynamic force is FreeBodies' too.
    const ParticleSet avg = coupling.step_averaged();
    EXPECT_NEAR(avg.f_hydro[0].y, free.hydrodynamic()[0].force.y,
                1e-8 * std::abs(free.hydrodynamic()[0].force.y));
  }
}

// A heavy sphere (rho_p/rho_f = 2.1, the paper's) and a PMMA-like one (1.1) just above the bottom wall
// settle onto it through the lubrication film and come to rest: statics then says the contact carries the
// submerged weight alone (the fluid has no hydrostatic pressure: F_h -> 0 at rest). The step-averaged normal
// contact force equals (rho_p - rho_f) V g within 1 % (measured 1.0000) and the overlap is the k_n floor's
// 1e-3 R. Mutations tried: the contact sums divided by the stage's sub-steps instead of the step's (3 times
// too large); the lubrication step limit off (stage_substeps: the 2.1 sphere levitates at 0.009 R on a
// two-step oscillation of its half-step velocity, the film force 2.7 W).
// A light sphere (0.5, virtual mass 0.5) under the top wall does not come to rest: once in contact it rattles
// at ~1 cm/s (1.6 x its Stokes velocity) with F_h swinging by several W. The k_n floor's contact period,
// 2 pi (delta/(1.5 g'))^1/2 ~ 1 ms with g' = |1 - rho_f/rho_p| g = g, is 1.5 fluid steps, which the
// stage-wise virtual mass cannot follow (a known limit, docs/ibm.md; measured: without the lagged
// virtual-mass force, or with C_v = 0, it comes to rest like the heavy ones). Asserted: it stays finite,
// bounded (< 3 x its Stokes velocity) and against the wall. Mutation tried: the lubrication step limit off
// (it levitates at 0.019 R).
TEST(Coupling, SpheresComeToRestOnTheWallsCarriedByTheContact) {
  const Domain d = channel(16, 20, 16, 1e-4);
  FluidOptions f;
  f.density = 1000;
  f.viscosity = 0.02;  // the film drains in tau = 6 pi eta R^2/W ~ 20 steps (tau/dt ~ eta^2)
  const Slab slab = decompose(d, MPI_COMM_SELF);
  const double dt = 2 * d.spacing * d.spacing / (f.viscosity / f.density);  // nu dt/lambda^2 = 2
  const double radius = 4 * d.spacing, volume = 4.0 / 3.0 * kPi * radius * radius * radius;
  for (const auto& [ratio, steps] : {std::pair{2.1, 600}, {1.1, 1800}, {0.5, 600}}) {
    Fluid fluid(d, slab, f);
    ImmersedBoundary ibm(d, slab, {3, 0.3});
    const bool heavy = ratio > 1;
    const double y = heavy ? radius + 0.3 * d.spacing : d.length(1) - radius - 0.3 * d.spacing;
    ParticleSet p;
    p.add(0, {0.5 * d.length(0), y, 0.5 * d.length(2)}, radius, ratio * f.density);
    Dem dem(p, coupled_dem(d, f, dt, heavy ? 0.0 : 0.5));
    ParticleCoupling coupling(fluid, ibm, dem);
    double fastest = 0;
    for (int n = 0; n < steps; ++n) {
      fluid.step(dt);
      ASSERT_TRUE(std::isfinite(dem.particles().u[0].y)) << ratio << " step " << n;
      if (n > steps / 2) fastest = std::max(fastest, norm(dem.particles().u[0]));
    }
    const ParticleSet avg = coupling.step_averaged();
    const double weight = (ratio - 1) * f.density * volume * 9.81;  // > 0: downwards
    const double gap = heavy ? avg.x[0].y - radius : d.length(1) - avg.x[0].y - radius;
    std::printf(
        "rho_p/rho_f %.1f at rest: gap %.3g R, u %.3g m/s, F_n,y %.5g W, F_h,y %.3g W, F_l,y %.3g W\n", ratio,
        gap / radius, avg.u[0].y, avg.f_normal[0].y / weight, avg.f_hydro[0].y / weight,
        avg.f_lubrication[0].y / weight);
    const double stokes = std::abs(weight) / (6 * kPi * f.viscosity * radius);
    if (!heavy) {
      EXPECT_LT(fastest, 3 * stokes);
      EXPECT_LT(gap, 0.01 * radius);
      continue;
    }
    EXPECT_NEAR(avg.f_normal[0].y, weight, 1e-2 * std::abs(weight)) << ratio;
    EXPECT_LT(std::abs(avg.f_hydro[0].y), 1e-2 * std::abs(weight)) << ratio;
    EXPECT_LT(gap, 0.0) << ratio;  // in contact
    EXPECT_GT(gap, -1.01e-3 * radius) << ratio;
    EXPECT_LT(std::abs(avg.u[0].y), 1e-6) << ratio;
  }
}

// Dry collisions (CouplingOptions::dry_collisions, PARTIES' DRY_COLLISION): a steel sphere (rho_p/rho_f =
// 7.8) hits the bottom wall at St ~ 30 with T_c = 10 dt. Without the film (lubrication range 0) the contact
// alone sets the rebound: with dry collisions the sphere gets no fluid force while the contact lasts (the
// step-averaged F_h of every step inside the contact is exactly zero), so its speed after the contact over
// its speed before is e_dry, up to the parts of the steps before and after the contact that the fluid still
// acts in. The truth is the DEM's own restitution (Dem.NormalImpactRestitutionAndDurationConverge: within
// 0.1 % at T_c = 10 steps). Without dry collisions the resolved fluid acts on the reversing sphere through
// the stretched contact and takes half of the rebound. Mutation tried: dry_collisions ignored in
// end_of_stage (F_h inside the contact 0.37 W, the ratio the wet one's).
TEST(Coupling, DryCollisionsLeaveTheContactToTheDem) {
  const Domain d = channel(16, 24, 16, 1e-4);
  FluidOptions f;
  f.density = 1000;
  const double radius = 4 * d.spacing, density = 7800, speed = 0.05;
  f.viscosity = density * speed * 2 * radius / (9 * 30.0);  // St 30 at the release speed
  const Slab slab = decompose(d, MPI_COMM_SELF);
  const double dt = 0.4 * d.spacing / speed, e_dry = 0.97;
  const double weight = (density - f.density) * 4.0 / 3.0 * kPi * radius * radius * radius * 9.81;
  double ratio[2] = {0, 0};
  for (const bool dry : {true, false}) {
    Fluid fluid(d, slab, f);
    ImmersedBoundary ibm(d, slab, {3, 0.3});
    DemOptions o = coupled_dem(d, f, dt, 0.0);
    o.lubrication_range = 0;  // the contact alone
    o.restitution = e_dry;
    o.gravity = {0, 0, 0};
    ParticleSet p;
    p.add(0, {0.5 * d.length(0), radius + 6 * d.spacing, 0.5 * d.length(2)}, radius, density, false,
          {0, -speed, 0});
    Dem dem(p, o);
    CouplingOptions co;
    co.dry_collisions = dry;
    ParticleCoupling coupling(fluid, ibm, dem, co);
    double u_in = 0, u_out = 0, largest_inside = 0;  // |F_h| of the steps wholly inside the contact [N]
    bool touched = false;
    for (int n = 0; n < 200; ++n) {
      const double before = dem.particles().u[0].y;
      fluid.step(dt);
      if (touched && dem.contacts() > 0)  // in contact at the start and at the end of the step
        largest_inside = std::max(largest_inside, norm(coupling.step_averaged().f_hydro[0]));
      if (!touched && dem.contacts() > 0) touched = true, u_in = -before;
      if (touched && dem.contacts() == 0) {
        u_out = dem.particles().u[0].y;
        break;
      }
    }
    ASSERT_TRUE(touched && u_out > 0) << dry;
    ratio[dry ? 0 : 1] = u_out / u_in;
    std::printf(
        "dry collisions %d: u_in %.4g m/s, u_out %.4g m/s, u_out/u_in %.4f (e_dry %.2f), largest |F_h| "
        "within the contact %.3g W\n",
        dry, u_in, u_out, u_out / u_in, e_dry, largest_inside / weight);
    if (dry)
      EXPECT_EQ(largest_inside, 0.0);  // exactly: the sub-steps inside a dry collision get no F_h
    else
      EXPECT_GT(largest_inside, 0.1 * weight);  // measured 0.37 W
  }
  // Measured: 0.913 with dry collisions, 0.464 without. The dry run's ratio is below e_dry by what the fluid
  // takes in the parts of the steps before and after the contact (the wall's squeeze flow and the fluid's
  // inertia: the approach loses 1.5 % per step just before the contact, and at St 1000 the ratio is 0.936,
  // so the loss is mostly inertial, not viscous).
  EXPECT_GT(ratio[0], 0.90);
  EXPECT_LT(ratio[0], e_dry);
  EXPECT_LT(ratio[1], 0.6);
}

// A sphere whose surface is closer than wall_gap to a wall drops exactly its markers within 1.5 lambda of
// that wall (the count from the shell's directions), at the lower and the upper wall alike; farther away, or
// without a wall_gap, none. Mutations tried: the upper wall's test dropped (the top case keeps every marker);
// the marker's distance taken from the body's centre instead of the marker (no marker is dropped).
TEST(Coupling, MarkersNearAWallAreLeftOut) {
  const Domain d = channel(32, 24, 24, 1.0);  // walls at y = 0 and y = 24 (lambda = 1)
  const Slab slab = decompose(d, MPI_COMM_SELF);
  const double radius = 5, l = d.spacing;
  const MarkerShell shell = sphere_markers(radius, l);
  for (bool upper : {false, true})
    for (double gap : {1.0, 3.0}) {
      const double y = upper ? d.length(1) - radius - gap : radius + gap;
      std::size_t within = 0;  // the shell's markers within 1.5 lambda of the wall
      for (const Vec3& dir : shell.directions) {
        const double ym = y + shell.radius * dir.y;
        within += (upper ? d.length(1) - ym : ym) < 1.5 * l ? 1 : 0;
      }
      ImmersedBoundary ibm(d, slab, {});
      ibm.place({{{16, y, 12}, {}, {}, radius}}, {}, 2 * l);
      if (gap < 2) {
        EXPECT_GT(within, 0u);
        EXPECT_EQ(ibm.excluded(), within) << upper;
      } else {
        EXPECT_EQ(ibm.excluded(), 0u) << upper;
      }
      EXPECT_EQ(ibm.markers() + ibm.excluded(), shell.directions.size());
      ImmersedBoundary keep(d, slab, {});
      keep.place({{{16, y, 12}, {}, {}, radius}});
      EXPECT_EQ(keep.excluded(), 0u);
    }
}

// Two spheres whose surfaces are closer than the resolved gap drop the markers within 1.5 lambda of the
// other's surface (ibm.hpp), and only those; the DEM names the pair only below the gap. Mutation tried:
// the partner's radius left out of the distance (no marker is dropped).
TEST(Coupling, MarkersBetweenCloseSurfacesAreLeftOut) {
  const Domain d = channel(32, 24, 24, 1.0);
  const Slab slab = decompose(d, MPI_COMM_SELF);
  const double radius = 5, l = d.spacing;
  for (double gap : {1.0, 3.0}) {
    ParticleSet p;
    p.add(0, {10, 12, 12}, radius, 2000);
    p.add(1, {10 + 2 * radius + gap, 12, 12}, radius, 2000);
    DemOptions o;
    o.length_x = d.length(0);
    o.height = d.length(1);
    o.length_z = d.length(2);
    o.lubrication_viscosity = 1e-3;
    o.lubrication_range = 2 * l;
    Dem dem(p, o);
    const auto close = dem.close_pairs(2 * l);
    ASSERT_EQ(close.size(), gap < 2 ? 1u : 0u) << gap;
    ImmersedBoundary ibm(d, slab, {});
    std::vector<ImmersedBody> bodies;
    for (std::size_t i = 0; i < 2; ++i) bodies.push_back({dem.particles().x[i], {}, {}, radius});
    ibm.place(bodies, close);
    const std::size_t all = 2 * sphere_markers(radius, l).directions.size();
    if (gap < 2) {
      // The cap of each shell within 1.5 lambda of the other sphere: about 2 pi R h/lambda^2 markers each,
      // with h the cap height (the chord geometry of two spheres).
      EXPECT_GT(ibm.excluded(), 0u);
      EXPECT_EQ(ibm.markers() + ibm.excluded(), all);
      EXPECT_LT(ibm.excluded(), all / 10);
    } else {
      EXPECT_EQ(ibm.excluded(), 0u);
      EXPECT_EQ(ibm.markers(), all);
    }
  }
}
