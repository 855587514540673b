// The DEM core: normal impacts (restitution and duration against steps per collision), oblique impacts
// (sliding regime and angular momentum about the contact point), wet impacts, a particle resting on a
// wall for 1e5 steps, and the refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "rheobed/dns/dem.hpp"
#include "rheobed/dns/particle_io.hpp"

using namespace rheobed::dns;

namespace {
constexpr double kR = 5e-4, kRho = 2500, kU = 0.1, kTc = 1e-3;

DemOptions dry_box() {
  DemOptions o;
  o.length_x = o.length_z = 0.02;
  o.height = 0.02;
  o.gravity = {0, 0, 0};
  o.collision_time = kTc;
  return o;
}

struct Measured {
  double restitution, duration;
};

// Two spheres (or a sphere and the bottom wall) approaching head-on at relative speed kU, the contact
// starting at a random phase within a step; steps_per_collision = T_c/dt.
Measured normal_impact(bool wall, double e, double steps_per_collision, double phase) {
  DemOptions o = dry_box();
  o.restitution = e;
  const double dt = kTc / steps_per_collision;
  ParticleSet p;
  const double gap = (10.0 + phase) * kU * dt;  // reached after 10 + phase steps
  if (wall) {
    p.add(0, {0.01, kR + gap, 0.01}, kR, kRho, false, {0, -kU, 0});
  } else {
    p.add(0, {0.01 - kR - gap / 2, 0.01, 0.01}, kR, kRho, false, {kU / 2, 0, 0});
    p.add(1, {0.01 + kR + gap / 2, 0.01, 0.01}, kR, kRho, false, {-kU / 2, 0, 0});
  }
  Dem dem(std::move(p), o);
  double t = 0, start = -1, end = -1;
  for (int s = 0; s < 100000 && end < 0; ++s) {
    dem.step(dt);
    t += dt;
    if (start < 0 && dem.contacts() > 0) start = t;
    if (start >= 0 && dem.contacts() == 0) end = t;
  }
  const auto& q = dem.particles();
  const double v_out = wall ? q.u[0].y : q.u[1].x - q.u[0].x;
  return {v_out / kU, end - start};
}
}  // namespace

TEST(Dem, NormalImpactRestitutionAndDurationConverge) {
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> phase(0, 1);
  std::printf("steps/collision  e_dry   e/e_dry range (8 phases)      T/T_c range\n");
  for (bool wall : {false, true})
    for (double e : {0.97, 0.9, 0.8})
      for (double spc : {20.0, 50.0, 100.0, 200.0}) {
        double emin = 9, emax = 0, tmin = 9, tmax = 0;
        for (int k = 0; k < 8; ++k) {
          const Measured m = normal_impact(wall, e, spc, phase(rng));
          emin = std::min(emin, m.restitution / e);
          emax = std::max(emax, m.restitution / e);
          tmin = std::min(tmin, m.duration / kTc);
          tmax = std::max(tmax, m.duration / kTc);
        }
        std::printf("%s %5.0f  %.2f  [%.4f, %.4f]  [%.4f, %.4f]\n", wall ? "wall    " : "particle", spc, e,
                    emin, emax, tmin, tmax);
        if (spc >= 100) {
          EXPECT_NEAR(emin, 1.0, 0.005) << "e " << e << " steps " << spc << (wall ? " wall" : "");
          EXPECT_NEAR(emax, 1.0, 0.005) << "e " << e << " steps " << spc << (wall ? " wall" : "");
          EXPECT_NEAR(tmin, 1.0, 0.02 + 1.0 / spc);  // the duration is resolved to one step
          EXPECT_NEAR(tmax, 1.0, 0.02 + 1.0 / spc);
        }
      }
}

// Oblique impacts on the bottom wall. Sliding (large tangential speed): v_t' = v_t - mu (1 + e) v_n.
// Always: the angular momentum about the contact point, I w_z - m R v_x, is kept (the contact forces act
// there), and the energy does not grow.
TEST(Dem, ObliqueImpactsOnAWall) {
  for (double vt : {0.01, 0.03, 0.3, 1.0}) {  // sticking ... sliding
    DemOptions o = dry_box();
    const double dt = kTc / 200;
    ParticleSet p;
    p.add(0, {0.01, kR + 5 * kU * dt, 0.01}, kR, kRho, false, {vt, -kU, 0});
    Dem dem(std::move(p), o);
    const double m = dem.particles().mass(0), I = dem.particles().inertia(0);
    auto L = [&] { return I * dem.particles().omega[0].z - m * kR * dem.particles().u[0].x; };
    const double L0 = L(), E0 = dem.energy().kinetic;
    bool touched = false;
    for (int s = 0; s < 5000; ++s) {
      dem.step(dt);
      touched = touched || dem.contacts() > 0;
      EXPECT_LE(dem.energy().kinetic, E0 * (1 + 1e-9));
      if (touched && dem.contacts() == 0) break;
    }
    const auto& q = dem.particles();
    EXPECT_NEAR(L(), L0, 1e-3 * std::abs(L0)) << "v_t " << vt;
    const double e = q.u[0].y / kU;
    EXPECT_NEAR(e, 0.97, 0.01);
    if (vt >= 0.3) {  // sliding through the whole contact
      EXPECT_NEAR(q.u[0].x, vt - 0.15 * (1 + e) * kU, 0.02 * vt) << "v_t " << vt;
    } else {  // sticking: the contact point ends (nearly) rolling
      EXPECT_LT(std::abs(q.u[0].x + q.omega[0].z * kR), 0.5 * vt) << "v_t " << vt;
    }
  }
}

// Wet impacts on a wall with lubrication only (no resolved fluid), against the exact solution of the model:
// m dv = 6 pi eta R^2 dzeta/zeta from the range zeta_0 = 2 lambda down to zeta_min, then zeta_min in place of
// zeta down to contact, so the approach loses dv = v_0 a/St, a = ln(zeta_0/zeta_min) + 1, with
// St = rho_p v_0 d/(9 eta); the dry contact keeps e of what is left and the rebound through the same film
// loses dv again: e_wet/e_dry = (e (1 - a/St) - a/St)/e. (Derived by hand, not from the code.) Lubrication
// alone dissipates less than the resolved-fluid experiments' fit exp(-35/St) (Legendre et al. 2005, printed
// beside): the rest comes from the resolved fluid in a coupled run.
// Mutations tried: lubrication removed (ratio 1 everywhere) and zeta_min ignored (the ratio falls to 0.40 at
// St 30, 0.72 at St 100) both fail by far.
TEST(Dem, WetImpactRestitutionMatchesTheLubricationFilm) {
  const double e = 0.97;
  std::printf("St    e_wet/e_dry   exact   exp(-35/St)\n");
  for (double st : {10.0, 30.0, 100.0, 300.0, 1000.0}) {
    DemOptions o = dry_box();
    o.restitution = e;
    o.lubrication_viscosity = kRho * kU * 2 * kR / (9 * st);
    o.lubrication_range = 2 * (2 * kR / 10);  // 2 lambda at d_p/lambda = 10
    const double dt = kTc / 200;
    ParticleSet p;
    p.add(0, {0.01, kR + 3 * o.lubrication_range, 0.01}, kR, kRho, false, {0, -kU, 0});
    Dem dem(std::move(p), o);
    bool bounced = false;
    for (int s = 0; s < 40000; ++s) {
      dem.step(dt);
      if (dem.particles().u[0].y > 0) bounced = true;
      if (bounced && dem.particles().x[0].y > kR + o.lubrication_range) break;
    }
    const double ratio = bounced ? std::max(0.0, dem.particles().u[0].y) / kU / e : 0.0;
    const double a = std::log(o.lubrication_range / (o.min_gap_fraction * kR)) + 1;
    const double exact = std::max(0.0, (e * (1 - a / st) - a / st) / e);
    std::printf("%5.0f  %.4f  %.4f  %.3f\n", st, ratio, exact, std::exp(-35 / st));
    // The film is crossed in ~60-600 steps and the Verlet kicks lag the 1/zeta force by half a step.
    EXPECT_NEAR(ratio, exact, 0.002) << "St " << st;
  }
}

// A particle settling on the wall and resting for 1e5 steps: no drift, no energy gain, and the contact force
// balances the weight to 1e-6.
TEST(Dem, ParticleRestingOnAWall) {
  DemOptions o = dry_box();
  o.gravity = {0, -9.81, 0};
  const double dt = kTc / 100;
  ParticleSet p;
  p.add(0, {0.01, kR, 0.01}, kR, kRho);
  Dem dem(std::move(p), o);
  const double W = dem.particles().mass(0) * 9.81;
  double ke_early = 0, ke_late = 0, y_max = 0;
  for (int s = 0; s < 100000; ++s) {
    dem.step(dt);
    const double ke = dem.energy().kinetic;
    (s < 1000 ? ke_early : ke_late) =
        std::max(s < 1000 ? ke_early : ke_late, s < 50000 && s >= 1000 ? 0.0 : ke);
    y_max = std::max(y_max, dem.particles().x[0].y);
  }
  EXPECT_LE(y_max, kR);                 // never rises above where it was put: no energy gain
  EXPECT_LT(ke_late, 1e-9 * ke_early);  // the settling oscillation has died out (speeds ~ 1e-9 m/s)
  const auto& q = dem.particles();
  EXPECT_NEAR(q.f_normal[0].y, W, 1e-6 * W);
  EXPECT_EQ(q.x[0].x, 0.01);
  EXPECT_EQ(q.x[0].z, 0.01);
  EXPECT_LT(kR - q.x[0].y, 1.001e-3 * kR);  // the k_n floor: the weight overlaps at most 1e-3 R
}

TEST(Dem, Refusals) {
  DemOptions o = dry_box();
  ParticleSet p;
  p.add(3, {0.01, 0.01, 0.01}, kR, kRho);
  p.add(7, {0.01 + 1.5 * kR, 0.01, 0.01}, kR, kRho);
  try {
    Dem dem(p, o);
    FAIL() << "overlap accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("particles 3 and 7 overlap"), std::string::npos) << e.what();
  }
  ParticleSet q;
  q.add(5, {0.01, o.height - 2 * kR, 0.01}, kR, kRho, false, {0, 100.0, 0});  // tunnels through the top wall
  Dem dem(q, o);
  try {
    dem.step(1e-4);
    FAIL() << "escape accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("particle 5 left the domain"), std::string::npos) << e.what();
  }
}

// One impact on the bottom wall at kU, resolved with `steps_per_contact` steps of the expected duration:
// the restitution (rebound over impact speed, both taken at the contact's start and end) and the duration.
Measured wall_impact(const DemOptions& o, double expected_duration, double steps_per_contact) {
  const double dt = expected_duration / steps_per_contact;
  ParticleSet p;
  p.add(0, {0.01, kR + 3.5 * kU * dt, 0.01}, kR, kRho, false, {0, -kU, 0});
  Dem dem(std::move(p), o);
  double t = 0, start = -1, v_in = 0;
  for (int s = 0; s < 100 * static_cast<int>(steps_per_contact); ++s) {
    const double v = dem.particles().u[0].y;
    dem.step(dt);
    t += dt;
    if (start < 0 && dem.contacts() > 0) start = t, v_in = -v;
    if (start >= 0 && dem.contacts() == 0) return {dem.particles().u[0].y / v_in, t - start};
  }
  ADD_FAILURE() << "the contact did not end";
  return {0, 0};
}

// Unstretched glass (material Hertz, E = 63 GPa): the Hertz contact time T_H = 3.218 (m_eff^2/(k_n^2
// u_in))^{1/5} is microseconds; resolved by 200 steps, e is the requested one within 0.5 % and the duration
// that of Hertz (exact for e = 1; at 0.97 the dashpot lengthens it by 0.3 %) within 2 %, or of the damped
// closed form (Ray, Kempe & Froehlich 2015) at e = 0.8.
// Mutation tried: handing the closed form T_H as the collision time (the old code) gives e = 0.7953 for 0.8
// (-0.6 %: fails here) and 0.9699 for 0.97.
TEST(Dem, StiffMaterialHertzContact) {
  DemOptions o = dry_box();
  o.normal = NormalLaw::kMaterialHertz;
  o.youngs_modulus = 63e9;
  const double m = kRho * 4.0 / 3.0 * M_PI * kR * kR * kR;
  const double k = hertz_stiffness(63e9, 0.22, kR);
  const double th = hertz_contact_time(k, m, kU);
  EXPECT_GT(th, 1e-6);
  EXPECT_LT(th, 1e-5);  // microseconds: 1000x below the stretched T_c
  for (double e : {0.97, 0.8}) {
    o.restitution = e;
    const double damped = damped_contact_time(e, k, m, kU);
    const Measured got = wall_impact(o, damped, 200);
    std::printf("Hertz e = %.2f: e measured %.5f, duration %.4f T_H, %.4f of the damped closed form\n", e,
                got.restitution, got.duration / th, got.duration / damped);
    EXPECT_NEAR(got.restitution / e, 1.0, 0.005) << e;
    EXPECT_NEAR(got.duration / (e > 0.9 ? th : damped), 1.0, 0.02) << e;
  }
}

// The linear dashpot pulls at the end of a rebound (F_n = -k zeta^{3/2} - d g_n < 0 once the overlap is small
// and the sphere recedes): kept, not clipped, because the closed form of e (Ray, Kempe & Froehlich 2015) and
// PARTIES' contact law include it, so clipping would shift e. It is small and short: measured here at
// e = 0.8 (the most damped default) and 0.97.
TEST(Dem, DashpotPullAtTheEndOfAReboundIsSmall) {
  for (double e : {0.8, 0.97}) {
    DemOptions o = dry_box();
    o.restitution = e;
    const double dt = kTc / 400;
    ParticleSet p;
    p.add(0, {0.01, kR + 3.5 * kU * dt, 0.01}, kR, kRho, false, {0, -kU, 0});
    Dem dem(std::move(p), o);
    double peak = 0, pull = 0;
    int steps = 0, pulling = 0;
    bool touched = false;
    for (int s = 0; s < 4000; ++s) {
      dem.step(dt);
      const double f = dem.particles().f_normal[0].y;  // the wall pushes +y
      if (dem.contacts() > 0) {
        touched = true;
        ++steps;
        peak = std::max(peak, f);
        pull = std::min(pull, f);
        pulling += f < 0 ? 1 : 0;
      } else if (touched) {
        break;
      }
    }
    std::printf("e = %.2f: pull %.4f of the peak force over %.1f %% of the contact\n", e, -pull / peak,
                100.0 * pulling / steps);
    // Measured: 9.6 % of the peak over the last 8 % of the contact at e = 0.8; 1.5 % over 2 % at 0.97.
    // Mutation tried: clipping the wall's F_n at zero fails the first line (pull 0).
    EXPECT_GT(-pull, 0.005 * peak) << e;  // present: the law the closed form was fitted to
    EXPECT_LT(-pull, (e < 0.9 ? 0.1 : 0.02) * peak) << e;
    EXPECT_LT(pulling, steps / 10) << e;
  }
}

// A contact whose stretched k_n (T_c = 0.1 s) is far below the weight floor (k_n >= W (1e-3 R)^{-3/2}): the
// floored spring gets the dashpot for e at its own stiffness. Mutation tried: keeping the T_c dashpot with
// the floored spring gives e = 0.999 for a requested 0.8. And the floor takes the submerged weight: with
// rho_f = rho_p/2 the resting overlap under the submerged weight is still at most 1e-3 R.
TEST(Dem, FlooredStiffnessKeepsTheRestitution) {
  DemOptions o = dry_box();
  o.gravity = {0, -9.81, 0};
  o.collision_time = 0.1;
  o.restitution = 0.8;
  const double m = kRho * 4.0 / 3.0 * M_PI * kR * kR * kR;
  const double k_floor = minimum_stiffness(m * 9.81, kR, o.overlap_fraction);
  const double duration = damped_contact_time(0.8, k_floor, m, kU);
  ASSERT_LT(duration, 0.01 * o.collision_time);  // the floor binds
  const Measured got = wall_impact(o, duration, 200);
  std::printf("floored k_n: e = %.4f (requested 0.8), duration %.3g s (closed form %.3g s)\n",
              got.restitution, got.duration, duration);
  EXPECT_NEAR(got.restitution, 0.8, 0.01);  // gravity acts during the contact: 1e-4 of kU
  EXPECT_NEAR(got.duration / duration, 1.0, 0.03);

  // Resting in a fluid of half its density: the floor holds the submerged weight W/2 to an overlap of
  // 1e-3 R. Mutation tried: the full weight in the floor (the old code; with its undamped floored spring)
  // left 0.77e-3 R after the 20000 steps (2^{-2/3} = 0.63 once at rest): fails.
  o.fluid_density = 0.5 * kRho;
  const double dt = damped_contact_time(0.8, k_floor / 2, m, o.min_impact_speed) / 100;
  ParticleSet p;
  p.add(0, {0.01, kR, 0.01}, kR, kRho);
  Dem dem(std::move(p), o);
  for (int s = 0; s < 20000; ++s) dem.step(dt);
  const double overlap = kR - dem.particles().x[0].y;
  std::printf("resting submerged: overlap %.4f e-3 R\n", overlap / kR * 1e3);
  EXPECT_GT(overlap, 0.98e-3 * kR);
  EXPECT_LT(overlap, 1.001e-3 * kR);
  EXPECT_NEAR(dem.particles().f_normal[0].y, 0.5 * m * 9.81, 1e-6 * m * 9.81);
}

#include "rheobed/dns/bed.hpp"

// A reduced bed (8 x 8 d_p footprint, 10 layers): the solid fraction away from the bottom layer and the
// surface lies in the random packing range 0.57-0.62, and the same seed gives the same bed bit for bit.
TEST(Bed, GeneratedBedHasRandomPackingFraction) {
  DemOptions o;
  const double d = 1e-3;
  o.length_x = o.length_z = 8 * d;
  o.height = 30 * d;
  o.collision_time = 2e-4;
  o.friction = 0.15;
  BedOptions b;
  b.mobile = 640;
  b.fixed = 40;
  b.diameter = d;
  b.dt = 1e-5;  // 20 steps per stretched collision
  const BedResult r = generate_bed(o, b);
  ASSERT_TRUE(r.settled) << "time " << r.time;
  const double top = bed_top(r.particles);
  const double phi = slab_volume_fraction(r.particles, o.length_x, o.length_z, 2.5 * d, top - 2 * d);
  std::printf("bed: %d spheres settled in %.3f s (%lld steps), top %.2f d_p, phi = %.4f\n", b.mobile, r.time,
              static_cast<long long>(r.steps), top / d, phi);
  EXPECT_GT(phi, 0.57);
  EXPECT_LT(phi, 0.62);
  // The settled bed loads with its contact history as an initial condition and stays at rest (a rattler
  // that the settling drag held in its cage may fall: gravity alone gives it g t = 2 cm/s in these 200
  // steps); without the history its resting overlaps restart as new contacts and the bed pops.
  auto moving = [&](const ParticleSet& q) {
    int fast = 0;
    for (std::size_t i = 0; i < q.size(); ++i) fast += !q.fixed[i] && norm(q.u[i]) > 1e-3;
    return fast;
  };
  Dem loaded(r.state, o);
  for (int s = 0; s < 200; ++s) loaded.step(b.dt);
  Dem without_history(r.particles, o);
  for (int s = 0; s < 200; ++s) without_history.step(b.dt);
  std::printf("after 200 steps, spheres faster than 1 mm/s: %d with the contact history, %d without\n",
              moving(loaded.particles()), moving(without_history.particles()));
  EXPECT_LE(moving(loaded.particles()), b.mobile / 100);
  EXPECT_GT(moving(without_history.particles()), 3 * moving(loaded.particles()));
  const BedResult again = generate_bed(o, b);
  EXPECT_EQ(again.steps, r.steps);
  EXPECT_EQ(again.particles.x.back().y, r.particles.x.back().y);
}

// DEM sub-steps within a fluid step: advance(dt, n) holds f_hydro and t_hydro over the n steps (a free
// sphere under a constant force follows x0 + F t^2/(2 m) to round-off: velocity Verlet is exact for
// constant acceleration) and is bit for bit n calls of step() (here with collisions, friction and walls).
TEST(Dem, SubStepsHoldTheHydrodynamicForce) {
  DemOptions o = dry_box();
  ParticleSet p;
  p.add(0, {0.01, 0.01, 0.01}, kR, kRho);
  Dem free(p, o);
  const Vec3 F{2e-6, -1e-6, 5e-7}, T{0, 0, 1e-10};
  free.particles().f_hydro[0] = F;
  free.particles().t_hydro[0] = T;
  const double dt = 1e-5, t = 50 * dt;
  free.advance(dt, 50);
  const double m = free.particles().mass(0), I = free.particles().inertia(0);
  const Vec3 x = free.particles().x[0];
  EXPECT_NEAR(x.x, 0.01 + F.x / (2 * m) * t * t, 1e-15);
  EXPECT_NEAR(x.y, 0.01 + F.y / (2 * m) * t * t, 1e-15);
  EXPECT_NEAR(free.particles().u[0].z, F.z / m * t, 1e-12 * std::abs(F.z / m * t));
  EXPECT_NEAR(free.particles().omega[0].z, T.z / I * t, 1e-12 * std::abs(T.z / I * t));

  o.gravity = {0, -9.81, 0};
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> uni(-1, 1);
  ParticleSet gas;
  for (int i = 0; i < 40; ++i)
    gas.add(i, {0.0025 * (i % 8) + 0.001, 0.002 + 0.0025 * (i / 8), 0.01 + 0.002 * uni(rng)}, kR, kRho, false,
            {0.1 * uni(rng), 0.1 * uni(rng), 0.1 * uni(rng)});
  Dem one(gas, o), many(gas, o);
  for (Dem* d : {&one, &many})
    for (std::size_t i = 0; i < 40; ++i) d->particles().f_hydro[i] = {1e-7 * uni(rng), 0, 0};
  many.particles().f_hydro = one.particles().f_hydro;
  std::size_t most_contacts = 0;
  for (int s = 0; s < 3000; ++s) {
    one.step(dt);
    most_contacts = std::max(most_contacts, one.contacts());
  }
  for (int s = 0; s < 3000 / 64; ++s) many.advance(dt, 64);
  many.advance(dt, 3000 % 64);
  EXPECT_GT(most_contacts, 0U);  // on the bottom wall and with each other
  for (std::size_t i = 0; i < 40; ++i) {
    ASSERT_EQ(one.particles().x[i].x, many.particles().x[i].x) << i;
    ASSERT_EQ(one.particles().u[i].y, many.particles().u[i].y) << i;
    ASSERT_EQ(one.particles().omega[i].z, many.particles().omega[i].z) << i;
    ASSERT_EQ(one.particles().f_tangential[i].x, many.particles().f_tangential[i].x) << i;
  }
}

// Checkpoints and beds written before the MPI particles (no rank_counts) stored a pair's tangential
// spring in the orientation of the file's particle order; now it is lower id first. Such a file, with its
// particles in reverse id order, continues exactly as the run it came from.
TEST(Dem, LegacyCheckpointSpringOrientation) {
  DemOptions o = dry_box();
  o.gravity = {0, -9.81, 0};
  ParticleSet p;  // a sphere sliding over a resting one: a tangential spring that matters
  p.add(3, {0.01, kR, 0.01}, kR, kRho);
  p.add(5, {0.01 + 0.3 * kR, kR + std::sqrt(4 - 0.09) * kR + 1e-7, 0.01}, kR, kRho, false, {0.05, -0.02, 0});
  const double dt = 2e-5;
  Dem run(p, o);
  for (int s = 0; s < 5; ++s) run.step(dt);  // mid-collision (it lasts ~14 steps)
  DemState saved = run.state();
  bool pair = false;
  for (const auto& c : saved.contacts) pair = pair || (c.first == 3 && c.second == 5);
  ASSERT_TRUE(pair);
  DemState legacy = saved;  // as the old code wrote it: order (5, 3), spring 5 -> 3
  legacy.rank_counts.clear();
  legacy.particles = ParticleSet{};
  legacy.x_at_build.clear();
  for (std::size_t i : {1U, 0U}) {
    legacy.particles.push(saved.particles, i);
    legacy.x_at_build.push_back(saved.x_at_build[i]);
  }
  for (auto& c : legacy.contacts)
    if (c.second >= 0) c.spring.xi = -1.0 * c.spring.xi;
  Dem from_legacy(legacy, o);
  Dem from_new(saved, o);
  for (int s = 0; s < 200; ++s) {
    from_legacy.step(dt);
    from_new.step(dt);
  }
  const ParticleSet a = from_new.gather(), b = from_legacy.gather();
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR(a.x[i].x, b.x[i].x, 1e-15);
    EXPECT_NEAR(a.omega[i].z, b.omega[i].z, 1e-9 * std::abs(a.omega[i].z) + 1e-12);
  }
  EXPECT_GT(std::abs(a.omega[1].z), 1e-3);  // the spring (and friction) acted
}

// Initially overlapping spheres are refused, or pushed apart when the scene asks (relax_overlaps): 300
// spheres dropped at random into a box (φ ≈ 0.3, most overlapping something, some through the walls and
// into fixed spheres) end with no overlap above 1e-4 R, the fixed ones unmoved, and then run calmly.
TEST(Dem, OverlapsRelaxedWhenAsked) {
  DemOptions o = dry_box();
  o.length_x = o.length_z = o.height = 8 * 2 * kR;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> uni(0, 1);
  ParticleSet p;
  for (int i = 0; i < 300; ++i)
    p.add(i, {uni(rng) * o.length_x, uni(rng) * o.height, uni(rng) * o.length_z}, kR, kRho, i < 10);
  EXPECT_THROW(Dem(p, o), std::invalid_argument);
  ParticleSet q = p;
  const int sweeps = relax_overlaps_apart(q, o);
  double worst = 0;
  for (std::size_t a = 0; a < q.size(); ++a) {
    if (!q.fixed[a]) {  // mobile spheres inside the walls
      EXPECT_GE(q.x[a].y, kR * (1 - 1e-12));
      EXPECT_LE(q.x[a].y, o.height - kR * (1 - 1e-12));
    }
    for (std::size_t b = a + 1; b < q.size(); ++b) {
      if (q.fixed[a] && q.fixed[b]) continue;
      Vec3 d = q.x[b] - q.x[a];
      d.x -= o.length_x * std::round(d.x / o.length_x);
      d.z -= o.length_z * std::round(d.z / o.length_z);
      worst = std::max(worst, (2 * kR - norm(d)) / kR);
    }
  }
  for (std::size_t a = 0; a < 10; ++a) EXPECT_EQ(q.x[a].y, p.x[a].y);  // fixed spheres stay
  std::printf("300 random spheres relaxed in %d sweeps: largest overlap %.2e R\n", sweeps, worst);
  EXPECT_LE(worst, 1e-4);
  o.relax_overlaps = true;
  Dem dem(p, o);  // the constructor relaxes the same way
  EXPECT_EQ(dem.particles().x[42].x, q.x[42].x);
  dem.advance(1e-5, 200);
  EXPECT_LT(dem.max_speed(), 0.05);  // resting contacts start from rest: no pop
}

// PARTIES' sticking coefficient (static friction mu_s while a contact sticks, kinetic mu_k while it slides)
// against rigid-body mechanics: a sphere resting on the floor pushed at its centre by F = W rolls without
// slipping if the friction it needs, (2/7) F = 0.29 W, is below mu_s W, accelerating at (5/7) F/m; with
// Coulomb's one coefficient 0.15 it slides, at (F - 0.15 W)/m. Mutation tried: the cap always mu_k (the
// mu_s = 0.8 case slides at 0.85 g instead of rolling at 0.714 g).
TEST(Dem, StaticFrictionHoldsARollingSphere) {
  for (const bool sticking : {false, true}) {
    DemOptions o = dry_box();
    o.gravity = {0, -9.81, 0};
    o.friction = 0.15;
    if (sticking) o.static_friction = 0.8;
    const double dt = kTc / 100;
    ParticleSet p;
    p.add(0, {0.005, kR, 0.01}, kR, kRho);
    Dem dem(std::move(p), o);
    for (int s = 0; s < 20000; ++s) dem.step(dt);  // settle onto the floor
    const double m = dem.particles().mass(0), W = m * 9.81;
    dem.particles().f_hydro[0] = {W, 0, 0};
    const double u0 = dem.particles().u[0].x;
    const int steps = 2000;
    for (int s = 0; s < steps; ++s) dem.step(dt);
    const double a = (dem.particles().u[0].x - u0) / (steps * dt);
    const double expected = sticking ? 5.0 / 7.0 * W / m : (W - 0.15 * W) / m;
    std::printf("%s: a = %.5f g (expected %.5f g), slip velocity %.3g m/s\n",
                sticking ? "mu_s 0.8" : "mu 0.15", a / 9.81, expected / 9.81,
                dem.particles().u[0].x - kR * dem.particles().omega[0].z * -1.0);
    EXPECT_NEAR(a, expected, 5e-3 * expected) << sticking;
  }
}

// Dry collisions (Dem::dry_collisions, PARTIES' DRY_COLLISION): a contact that starts above St_crit flags
// its spheres while it lasts; one that starts below (its impact speed floored: enduring contacts) does
// not, nor does any contact of a scene without a fluid; the flag survives a restart (in memory and through a
// checkpoint file). The truth is the
// impact Stokes number rho_p u_in d_p/(9 eta_f) against St_crit = 5, set here by the speed. Mutation
// tried: the flag set from the floored speed (every wet contact dry) fails the slow impacts.
TEST(Dem, DryCollisionsAreTheContactsThatStartAboveTheCriticalStokesNumber) {
  const double eta = kRho * kU * 2 * kR / (9 * 20.0);  // St 20 at kU
  for (const bool wall : {true, false})
    for (const double speed : {kU, 0.1 * kU}) {  // St 20 and 2
      for (const bool wet : {true, false}) {
        DemOptions o = dry_box();
        if (wet) o.lubrication_viscosity = eta;  // lubrication_range 0: no film, only the fluid's viscosity
        ParticleSet p;
        if (wall) {
          p.add(0, {0.01, kR + 0.2 * kR, 0.01}, kR, kRho, false, {0, -speed, 0});
        } else {
          p.add(0, {0.01 - 1.1 * kR, 0.01, 0.01}, kR, kRho, false, {speed / 2, 0, 0});
          p.add(1, {0.01 + 1.1 * kR, 0.01, 0.01}, kR, kRho, false, {-speed / 2, 0, 0});
        }
        Dem dem(std::move(p), o);
        const bool expected = wet && speed > 0.5 * kU;
        std::vector<unsigned char> flags;
        bool touched = false, checked_restart = false;
        for (int s = 0; s < 20000; ++s) {
          dem.step(kTc / 50);
          dem.dry_collisions(flags);
          ASSERT_EQ(flags.size(), wall ? 1U : 2U);
          const bool in_contact = dem.contacts() > 0;
          touched = touched || in_contact;
          for (const unsigned char f : flags)
            ASSERT_EQ(f != 0, in_contact && expected) << wall << ' ' << speed << ' ' << wet << " step " << s;
          if (in_contact && !checked_restart) {  // mid-contact: a restored copy carries the flag
            Dem copy(dem.state(), o);
            std::vector<unsigned char> restored;
            copy.dry_collisions(restored);
            EXPECT_EQ(restored, flags);
            // and so does a checkpoint file (particle_io: /dem/dry)
            const auto file = std::filesystem::temp_directory_path() / "rheobed_dem_dry_checkpoint.h5";
            write_dem_checkpoint(file, dem.state(), SnapshotInfo{});
            std::int64_t step = 0;
            double time = 0;
            Dem from_file(read_dem_checkpoint(file, step, time), o);
            std::filesystem::remove(file);
            from_file.dry_collisions(restored);
            EXPECT_EQ(restored, flags);
            checked_restart = true;
          }
          if (touched && !in_contact) break;
        }
        EXPECT_TRUE(touched) << wall << ' ' << speed;
      }
    }
}

// Polydisperse pairs (issue 13 §4): spheres of radii R and 2R (masses 1:8) meeting head-on. Dry: the
// adaptive law's restitution (within 0.5 %) and duration T_c (within 2 %) hold for the pair's effective
// mass. Wet: the film on R_eff = 2R/3, ζ_min = 3e-3 x the smaller radius, gives the exact loss of the
// lubricated approach and rebound, e_wet/e_dry = (e(1 - a/St) - a/St)/e with a = ln(range/ζ_min) + 1 and
// St = m_eff g_in/(6 pi eta R_eff^2) (the wall formula of Dem.WetImpactRestitutionMatchesTheLubricationFilm
// with m_eff and R_eff; derived from m_eff dg = 6 pi eta R_eff^2 dζ/ζ). Measured: dry e 0.79955, contact
// 1.0000 T_c; wet 0.5577 (exact 0.5580) at St 30, 0.8658 (0.8674) at St 100. Mutation tried: ζ_min from the
// larger radius (0.6096 at St 30).
TEST(Dem, PolydispersePairsKeepTheLawsOfTheirEffectiveMassAndRadius) {
  const double ra = kR, rb = 2 * kR, e = 0.8;
  const double ma = 4.0 / 3.0 * M_PI * ra * ra * ra * kRho, mb = 8 * ma, m_eff = ma * mb / (ma + mb);
  const double r_eff = ra * rb / (ra + rb);
  for (const double st : {0.0, 30.0, 100.0}) {  // 0: dry
    DemOptions o = dry_box();
    o.restitution = e;
    if (st > 0) {
      o.lubrication_viscosity = m_eff * kU / (6 * M_PI * r_eff * r_eff * st);
      o.lubrication_range = 2 * (2 * ra / 10);
    }
    const double dt = kTc / 200;
    ParticleSet p;
    const double gap = st > 0 ? 2 * o.lubrication_range : 0.2 * kR;
    // Momentum zero: u_a = kU mb/(ma + mb), u_b = -kU ma/(ma + mb), relative speed kU.
    p.add(0, {0.01 - ra - gap / 2, 0.01, 0.01}, ra, kRho, false, {kU * mb / (ma + mb), 0, 0});
    p.add(1, {0.01 + rb + gap / 2, 0.01, 0.01}, rb, kRho, false, {-kU * ma / (ma + mb), 0, 0});
    Dem dem(std::move(p), o);
    double t = 0, start = -1, end = -1;
    for (int s = 0; s < 200000; ++s) {
      dem.step(dt);
      t += dt;
      if (start < 0 && dem.contacts() > 0) start = t;
      if (start >= 0 && end < 0 && dem.contacts() == 0) end = t;
      const auto& q = dem.particles();
      const double surface_gap = (q.x[1].x - q.x[0].x) - ra - rb;
      if (end > 0 && surface_gap > (st > 0 ? o.lubrication_range : 0.0)) break;
    }
    const auto& q = dem.particles();
    const double ratio = (q.u[1].x - q.u[0].x) / kU;
    if (st == 0) {
      std::printf("R:2R dry: e %.5f (asked %.2f), contact %.4f T_c\n", ratio, e, (end - start) / kTc);
      EXPECT_NEAR(ratio, e, 0.005 * e);
      EXPECT_NEAR(end - start, kTc, 0.02 * kTc);
      continue;
    }
    const double a = std::log(o.lubrication_range / (o.min_gap_fraction * ra)) + 1;
    const double exact = std::max(0.0, (e * (1 - a / st) - a / st) / e);
    std::printf("R:2R St %.0f: e_wet/e_dry %.4f, exact %.4f\n", st, ratio / e, exact);
    EXPECT_NEAR(ratio / e, exact, 0.003) << st;
  }
}

// A fixed sphere is an immobile boundary that reports its reactions: a mobile sphere settled on top of a
// fixed one (dry, gravity) is carried by the contact, whose force on the fixed sphere is the mobile one's
// weight downwards (Newton's third law, to 1e-6), while the fixed sphere does not move. Mutation tried:
// the pair force not added to a fixed sphere (its reaction reads 0).
TEST(Dem, FixedSphereReportsTheReaction) {
  DemOptions o = dry_box();
  o.gravity = {0, -9.81, 0};
  ParticleSet p;
  p.add(0, {0.01, kR, 0.01}, kR, kRho, true);              // fixed, on the floor
  p.add(1, {0.01, 3 * kR + 1e-6, 0.01}, kR, kRho, false);  // resting on it
  Dem dem(std::move(p), o);
  for (int s = 0; s < 100000; ++s) dem.step(kTc / 100);
  const auto& q = dem.particles();
  const double W = q.mass(1) * 9.81;
  EXPECT_EQ(q.x[0].y, kR);
  EXPECT_EQ(norm(q.u[0]), 0.0);
  EXPECT_NEAR(q.f_normal[1].y, W, 1e-6 * W);
  EXPECT_NEAR(q.f_normal[0].y, -W, 1e-6 * W);
}

// Oblique sphere-sphere impacts (issue 13 §4), equal spheres in the centre-of-mass frame, normal speed kU
// and tangential speed v_t (friction 0.15): whatever the regime, linear and angular momentum about the
// centre of mass are conserved (the pair forces are equal and opposite, the torques those of the contact
// point; to the overlap's lever arm) and the normal restitution is e; sliding through the whole contact
// (large v_t), the tangential impulse is mu times the normal one (Coulomb), and each sphere spins up by
// R J_t/I, the same for both; sticking (small v_t), the contact points end nearly rolling. Measured
// (sliding): J_t/J_n 0.1501 at v_t 0.3 and 1.0, omega within 1e-3 of R J_t/I. Mutations tried: the torque on
// the second sphere with the opposite sign (fails); the Coulomb cap at 2 mu (J_t/J_n 0.300).
TEST(Dem, ObliqueImpactsBetweenSpheres) {
  const double mu = 0.15;
  for (double vt : {0.01, 0.03, 0.3, 1.0}) {  // relative tangential speed: sticking ... sliding
    DemOptions o = dry_box();
    o.friction = mu;
    // A short contact, so that the spheres slide past each other by little while it lasts (v_t T_c = 0.004 R
    // at the largest v_t).
    const double tc = 2e-6;
    o.collision_time = tc;
    const double dt = tc / 200;
    ParticleSet p;
    const double gap = 5 * kU * dt;
    p.add(0, {0.01 - kR - gap / 2, 0.01, 0.01}, kR, kRho, false, {kU / 2, -vt / 2, 0});
    p.add(1, {0.01 + kR + gap / 2, 0.01, 0.01}, kR, kRho, false, {-kU / 2, vt / 2, 0});
    Dem dem(std::move(p), o);
    const double m = dem.particles().mass(0), I = dem.particles().inertia(0);
    // L_z about the centre of mass (which stays at x = 0.01, y = 0.01): sum of r x m u + I omega.
    auto L = [&] {
      const auto& q = dem.particles();
      double l = 0;
      for (int i = 0; i < 2; ++i)
        l += m * ((q.x[i].x - 0.01) * q.u[i].y - (q.x[i].y - 0.01) * q.u[i].x) + I * q.omega[i].z;
      return l;
    };
    const double L0 = L();
    bool touched = false;
    for (int s = 0; s < 5000; ++s) {
      dem.step(dt);
      touched = touched || dem.contacts() > 0;
      if (touched && dem.contacts() == 0) break;
    }
    ASSERT_TRUE(touched);
    const auto& q = dem.particles();
    EXPECT_NEAR(q.u[0].x + q.u[1].x, 0.0, 1e-12);  // momentum
    EXPECT_NEAR(q.u[0].y + q.u[1].y, 0.0, 1e-12);
    EXPECT_NEAR(L(), L0, 1e-3 * std::abs(L0)) << "v_t " << vt;
    // The line of centres turns a little while the spheres slide past each other: normal and tangential
    // components along the mean of its first (x) and last directions.
    const Vec3 d_end = q.x[1] - q.x[0];
    const Vec3 n_end = (1.0 / norm(d_end)) * d_end;
    const Vec3 n_mid = (1.0 / norm(n_end + Vec3{1, 0, 0})) * (n_end + Vec3{1, 0, 0});
    const Vec3 t_mid{-n_mid.y, n_mid.x, 0};
    const double e = dot(q.u[1] - q.u[0], n_end) / kU;
    EXPECT_NEAR(e, 0.97, 0.01) << "v_t " << vt;
    const Vec3 impulse = m * (q.u[1] - Vec3{-kU / 2, vt / 2, 0});  // on sphere 1
    const double jn = dot(impulse, n_mid), jt = dot(impulse, t_mid);
    EXPECT_NEAR(q.omega[0].z, q.omega[1].z, 1e-9 * std::abs(q.omega[0].z) + 1e-12) << "v_t " << vt;
    if (vt >= 0.3) {
      std::printf("oblique pair, v_t %.2f: J_t/J_n %.4f (mu %.2f), omega %.4g (R J_t/I %.4g)\n", vt,
                  std::abs(jt / jn), mu, q.omega[1].z, kR * std::abs(jt) / I);
      EXPECT_NEAR(std::abs(jt / jn), mu, 0.01 * mu) << "v_t " << vt;
      EXPECT_NEAR(std::abs(q.omega[1].z), kR * std::abs(jt) / I, 1e-3 * kR * std::abs(jt) / I);
    } else {  // the contact points' relative tangential velocity nearly vanishes
      const double slip = (q.u[0].y - q.u[1].y) + kR * (q.omega[0].z + q.omega[1].z);
      EXPECT_LT(std::abs(slip), 0.5 * vt) << "v_t " << vt;
    }
  }
}

// A sphere settling onto the wall through the lubrication film (issue 13 §4), overdamped: its submerged
// weight W against the film force 6 pi eta R^2 v/ζ gives the analytic approach ζ(t) = ζ_0 exp(-t/t_s), t_s =
// 6 pi eta R^2/W (inertia neglected: its relaxation time m ζ/(6 pi eta R^2) is 1e-4 t_s here). Measured:
// ζ(t_s)/ζ_0 = 0.36787 and ζ(2 t_s)/ζ_0 = 0.13533 (exact 0.36788, 0.13534). Mutation tried: the wall's
// film with R_eff = R/2 (a quarter of the force: 0.018 at t_s).
TEST(Dem, SettlingThroughTheWallFilmFollowsTheOverdampedApproach) {
  DemOptions o = dry_box();
  o.gravity = {0, -9.81, 0};
  o.fluid_density = 1000;
  o.lubrication_viscosity = 1.0;
  o.lubrication_range = 2e-4;
  ParticleSet p;
  const double zeta0 = 1e-4;
  p.add(0, {0.01, kR + zeta0, 0.01}, kR, kRho);
  const double weight = (kRho - o.fluid_density) * 4.0 / 3.0 * M_PI * kR * kR * kR * 9.81;
  const double c = 6 * M_PI * *o.lubrication_viscosity * kR * kR, ts = c / weight;
  p.u[0] = {0, -weight * zeta0 / c, 0};  // the film's terminal velocity at zeta_0: no start-up transient
  Dem dem(std::move(p), o);
  const double dt = 1e-6;
  double t = 0;
  for (const double target : {1.0, 2.0}) {
    const auto steps = static_cast<std::int64_t>(std::lround(target * ts / dt)) -
                       static_cast<std::int64_t>(std::lround(t / dt));
    dem.advance(dt, steps);
    t += static_cast<double>(steps) * dt;
    const double zeta = dem.particles().x[0].y - kR;
    std::printf("film settling: zeta(%.0f t_s)/zeta_0 = %.5f (exact %.5f)\n", target, zeta / zeta0,
                std::exp(-t / ts));
    EXPECT_NEAR(zeta / zeta0, std::exp(-t / ts), 1e-4) << target;
  }
}

// Rolling resistance (interactions.hpp RollingPart: M_r = -mu_r R_eff |F_n| w/|w|, w the rolling part of
// the relative rotation, limited to the torque that stops w within the step). The truth is rigid-body
// mechanics, not the law's code: a sphere rolling without slip on the floor under a torque mu_r R W about
// its centre decelerates, by the angular momentum about the contact point, at a = mu_r R W R/(I + m R^2) =
// (5/7) mu_r g, so it stops after t = 7 v0/(5 mu_r g) and s = v0 t/2; it then stays at rest (model A
// without the limit would reverse w every step and chatter); and a spin about the contact normal
// (twisting, not rolling) is not resisted at all.
// Measured: t 0.14272 s (0.14271), s 3.5680 mm (3.5678); at rest |omega| 1.9e-9 rad/s. Mutations tried: the
// torque left out of the wall kernel (rolls on: fails), the limit removed (|omega| 4.3e-3 rad/s at rest:
// fails), w not projected into the tangent plane (the twist stops: fails).
TEST(Dem, RollingResistanceStopsARollingSphereAndLeavesATwistAlone) {
  DemOptions o = dry_box();
  o.gravity = {0, -9.81, 0};
  o.friction = 0.5;  // sticks: rolls without slip
  const double mu_r = 0.05, g = 9.81, dt = kTc / 100;
  o.rolling_friction = mu_r;
  ParticleSet p;
  p.add(0, {0.005, kR, 0.01}, kR, kRho);
  Dem dem(std::move(p), o);
  for (int s = 0; s < 20000; ++s) dem.step(dt);  // settle onto the floor
  auto& q = dem.particles();
  const double v0 = 0.05, x0 = q.x[0].x;
  q.u[0] = {v0, q.u[0].y, 0};
  q.omega[0] = {0, 0, -v0 / kR};
  double t = 0;
  while (q.u[0].x > 1e-9 * v0 && t < 1.0) {
    dem.step(dt);
    t += dt;
  }
  const double t_stop = 7 * v0 / (5 * mu_r * g), s_stop = v0 * t_stop / 2;
  std::printf("rolling: stops after %.5f s (%.5f), %.4f mm (%.4f)\n", t, t_stop, 1e3 * (q.x[0].x - x0),
              1e3 * s_stop);
  EXPECT_NEAR(t, t_stop, 2e-3 * t_stop);
  EXPECT_NEAR(q.x[0].x - x0, s_stop, 2e-3 * s_stop);
  const double x_stop = q.x[0].x;
  for (int s = 0; s < 10000; ++s) dem.step(dt);  // at rest, and staying there
  std::printf("rolling: at rest |omega| = %.3g rad/s, drift %.3g m\n", norm(q.omega[0]), q.x[0].x - x_stop);
  EXPECT_LT(norm(q.omega[0]), 1e-6);
  EXPECT_LT(std::abs(q.x[0].x - x_stop), 1e-6);  // (4e-8 m: the spring's relaxation; rolling on: metres)
  // A twist about the contact normal: no rolling, no resistance.
  const double spin = 50;
  q.omega[0] = {0, spin, 0};
  for (int s = 0; s < 10000; ++s) dem.step(dt);
  EXPECT_NEAR(q.omega[0].y, spin, 1e-9 * spin);
}

// Rolling resistance between two spheres: a head-on impact (along x) of equal spheres spinning oppositely
// about z rolls their surfaces over each other without slip (no tangential force), so only the rolling
// torque changes the spins: each by -mu_r R_eff J_n/I with R_eff = R/2 and J_n the normal impulse (from
// the momentum change), equal and opposite (the total angular momentum stays zero). Measured: 175.3582
// against 175.3752 rad/s, 7e-4 of the change (the dashpot's pull at the end of the rebound, where |F_n| is
// not F_n . n). Mutations tried: the torque on the second sphere with the same sign (the spins' sum -3.5
// rad/s, slip: fails); R in place of R_eff (twice the change: fails).
TEST(Dem, RollingResistanceBetweenSpheresFollowsTheNormalImpulse) {
  DemOptions o = dry_box();
  const double mu_r = 0.1, spin = 200, dt = kTc / 100;
  o.rolling_friction = mu_r;
  ParticleSet p;
  const double gap = 10.5 * kU * dt;
  p.add(0, {0.01 - kR - gap / 2, 0.01, 0.01}, kR, kRho, false, {kU / 2, 0, 0});
  p.add(1, {0.01 + kR + gap / 2, 0.01, 0.01}, kR, kRho, false, {-kU / 2, 0, 0});
  p.omega[0] = {0, 0, spin};
  p.omega[1] = {0, 0, -spin};
  Dem dem(std::move(p), o);
  bool touched = false;
  for (int s = 0; s < 100000; ++s) {
    dem.step(dt);
    if (dem.contacts() > 0) touched = true;
    if (touched && dem.contacts() == 0) break;
  }
  ASSERT_TRUE(touched);
  const auto& q = dem.particles();
  const double m = q.mass(0), inertia = q.inertia(0);
  const double impulse = m * (kU / 2 - q.u[0].x);  // the normal impulse on sphere 0 (along -x)
  const double expected = spin - mu_r * (kR / 2) * impulse / inertia;
  std::printf("rolling pair: omega %.6f and %.6f rad/s (expected +-%.6f)\n", q.omega[0].z, q.omega[1].z,
              expected);
  EXPECT_NEAR(q.omega[0].z, expected, 2e-3 * (spin - expected));
  EXPECT_NEAR(q.omega[0].z + q.omega[1].z, 0.0, 1e-9 * spin);
  EXPECT_NEAR(q.omega[0].x, 0.0, 1e-12);
  EXPECT_NEAR(q.u[0].y, 0.0, 1e-12);  // no tangential force: no slip
}

// Rolling resistance on several contacts: a sphere resting in the pocket of three fixed spheres (contact
// normals 35.3 degrees off the vertical; no tangential law, so the rolling torque alone acts on the spin)
// and set spinning must come to rest and stay, as on one contact. The limit that stops w is shared among a
// sphere's contacts: a limit per contact would stop its rolling sum_c P_c = 2.5 times over in a step
// (horizontal spin -> -1.5 x itself), growing until model A's own torque caps it, the chatter the limit
// exists to prevent. Measured: |omega| 3e-162 rad/s after 0.1 s (from 20 rad/s). Mutation tried: the limit
// per contact (the count left out): |omega| 8.1e-4 rad/s at the end, fails.
TEST(Dem, RollingResistanceBringsASphereOnSeveralContactsToRest) {
  DemOptions o = dry_box();
  o.gravity = {0, -9.81, 0};
  o.friction.reset();  // no tangential law: the rolling torque alone stops the spin
  o.rolling_friction = 0.05;
  const double dt = kTc / 100;
  ParticleSet p;
  const double cx = 0.01, cz = 0.01, ring = 2 * kR / std::sqrt(3.0);
  for (int k = 0; k < 3; ++k) {
    const double angle = 2 * M_PI * k / 3;
    p.add(k, {cx + ring * std::cos(angle), kR, cz + ring * std::sin(angle)}, kR, kRho, true);
  }
  p.add(3, {cx, kR + 2 * kR * std::sqrt(2.0 / 3.0) + 1e-7, cz}, kR, kRho);
  Dem dem(std::move(p), o);
  for (int s = 0; s < 20000; ++s) dem.step(dt);  // settle into the pocket
  auto& q = dem.particles();
  ASSERT_EQ(dem.contacts(), 3U);
  q.omega[3] = {20, 0, 20};
  for (int s = 0; s < 10000; ++s) dem.step(dt);
  std::printf("pocket: |omega| %.3g rad/s after 0.1 s\n", norm(q.omega[3]));
  EXPECT_LT(norm(q.omega[3]), 1e-6);
  EXPECT_EQ(dem.contacts(), 3U);
}
