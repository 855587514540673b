// The DEM on 2 (and 3) MPI ranks (label mpi, mpirun -np 2 and -np 3; z-slabs, dem.hpp): spheres that collide
// and slide across the slab faces while migrating match the 1-rank run (rank-local MPI_COMM_SELF) to
// round-off; a bed generated on 2 ranks has the 1-rank bed's statistics and is bit-identical when repeated; a
// run on 2 ranks continues bit for bit from its state; the refusals reach every rank.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "rheobed/dns/bed.hpp"
#include "rheobed/dns/dem.hpp"

using namespace rheobed::dns;

namespace {
constexpr double kD = 1e-3, kR = 0.5e-3, kRho = 2100;

int world_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

// A box of 6 x 6 x 8 d_p (periodic x, z; walls in y), slab faces at z = 0 and 4 d_p.
DemOptions box() {
  DemOptions o;
  o.length_x = 6 * kD;
  o.height = 6 * kD;
  o.length_z = 8 * kD;
  o.collision_time = 2e-4;
  o.friction = 0.15;
  return o;
}

// 60 spheres on a jittered lattice with random velocities of 0.2 m/s, mostly along z: they cross the slab
// faces (and the periodic face) many times, collide, slide and rest on the bottom wall.
ParticleSet gas(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(-1, 1);
  ParticleSet p;
  std::int64_t id = 0;
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) {
        const Vec3 x{(i + 0.5) * 1.5 * kD + 0.1 * kD * uni(rng), (j + 0.6) * 1.6 * kD + 0.1 * kD * uni(rng),
                     (k + 0.5) * 1.6 * kD + 0.1 * kD * uni(rng)};
        p.add(id++, x, kR * (1 + 0.1 * uni(rng)), kRho, false,
              {0.05 * uni(rng), 0.05 * uni(rng), 0.2 * uni(rng)});
      }
  return p;
}

double max_difference(const ParticleSet& a, const ParticleSet& b, double lz) {
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    Vec3 e = a.x[i] - b.x[i];
    e.z -= lz * std::round(e.z / lz);
    d = std::max(d, norm(e));
  }
  return d;
}
}  // namespace

// The granular gas is chaotic: the two runs sum forces in different orders, and a round-off difference
// (first seen near step 10^4 here) then grows about 100-fold every 1000 steps. Before that they must agree
// to round-off, through many collisions across the slab faces and migrations.
TEST(DemMpi, CollisionsAcrossSlabFacesMatchOneRank) {
  // dry; lubricated (it widens the ghost layers); slabs in x; with rolling resistance (its limit shares the
  // stop among a sphere's contacts, and a sphere's owner sees them all). Mutation tried: the torque on the
  // pair's second sphere limited by the first's count (which a ghost's rank knows only in part) still
  // passes here: the gas's contacts are single, so the counts are 1; the shared limit is held by
  // Dem.RollingResistanceBringsASphereOnSeveralContactsToRest.
  for (const int variant : {0, 1, 2, 3}) {
    const bool lubricated = variant == 1;
    DemOptions o = box();
    if (variant == 2) o.split_axis = 0;
    if (variant == 3) o.rolling_friction = 0.1;
    if (lubricated) {
      o.lubrication_viscosity = 1e-3;
      o.lubrication_range = 0.1 * kD;
    }
    const double dt = 1e-5;  // 20 steps per collision
    Dem two(gas(3), o, MPI_COMM_WORLD);
    Dem one(gas(3), o, MPI_COMM_SELF);
    ASSERT_GE(two.ranks(), 2);
    ASSERT_GT(two.owned(), 0U);
    ASSERT_LT(two.owned(), two.global_size());
    long long collisions = 0, migrations = 0;
    std::size_t contacts = 0, owned = two.owned();
    // 0.1 s dry: each sphere crosses a face about twice. Lubrication couples every close pair and the
    // round-off
    // difference appears sooner (step ~3000): 0.03 s.
    // Rolling resistance's torque direction w/|w| amplifies round-off where |w| is small but above the
    // limit's reach: 2 ranks against 1 differ by 1e-19 m at 3000 steps, 2e-14 at 6000, 9e-7 at 10 000 (the
    // same gas without it stays at 3e-17): 3000 steps.
    const int steps = (lubricated || variant == 3) ? 3000 : 10000;
    for (int s = 0; s < steps; ++s) {
      two.step(dt);
      one.step(dt);
      const std::size_t c = two.contacts();
      collisions += c > contacts ? static_cast<long long>(c - contacts) : 0;
      contacts = c;
      migrations += std::abs(static_cast<long long>(two.owned()) - static_cast<long long>(owned));
      owned = two.owned();
    }
    MPI_Allreduce(MPI_IN_PLACE, &migrations, 1, MPI_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
    const ParticleSet a = two.gather(), b = one.gather();
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a.id[i], b.id[i]);
    const double dx = max_difference(a, b, o.length_z);
    double du = 0;
    for (std::size_t i = 0; i < a.size(); ++i) du = std::max(du, norm(a.u[i] - b.u[i]));
    if (world_rank() == 0)
      std::printf(
          "%s%s60 spheres, %d steps: %lld contacts started, >= %lld migrations (net ownership changes); "
          "%d ranks vs 1: |dx| <= %.2e m, |du| <= %.2e m/s\n",
          lubricated ? "lubricated: " : "", variant == 2 ? "x-slabs: " : (variant == 3 ? "rolling: " : ""),
          steps, collisions, migrations / 2, two.ranks(), dx, du);
    EXPECT_GE(collisions, 20);
    EXPECT_GE(migrations / 2, variant == 0 ? 20 : 5);
    EXPECT_EQ(two.contacts(), one.contacts());
    EXPECT_LT(dx, 1e-15);  // 1e-12 d_p
    EXPECT_LT(du, 1e-12);
    const DemEnergy e2 = two.energy(), e1 = one.energy();
    EXPECT_NEAR(e2.kinetic, e1.kinetic, 1e-12 * e1.kinetic);
    // After a step every ghost holds its owner's end-of-step state (the IBM reads ghosts' velocities).
    // Mutation tried: without the forward_ghosts() after the last half kick a ghost's u differs from its
    // owner's by the last half kick (5e-5 m/s here): fails.
    const ParticleSet& local = two.particles();
    std::size_t ghosts_checked = 0;
    for (std::size_t g = two.owned(); g < local.size(); ++g) {
      std::size_t i = 0;
      while (i < a.size() && a.id[i] != local.id[g]) ++i;
      ASSERT_LT(i, a.size());
      ASSERT_EQ(local.u[g].x, a.u[i].x) << "ghost " << local.id[g];
      ASSERT_EQ(local.u[g].y, a.u[i].y) << "ghost " << local.id[g];
      ASSERT_EQ(local.u[g].z, a.u[i].z) << "ghost " << local.id[g];
      ASSERT_EQ(local.omega[g].x, a.omega[i].x) << "ghost " << local.id[g];
      ++ghosts_checked;
    }
    unsigned long long total_ghosts = ghosts_checked;
    MPI_Allreduce(MPI_IN_PLACE, &total_ghosts, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
    EXPECT_GT(total_ghosts, 0U);
  }
}

// The test: bed generation on 1 and 2 ranks agrees within statistical tolerance and is
// bit-identical on the same rank count.
TEST(DemMpi, BedOnTwoRanks) {
  DemOptions o;
  o.length_x = 8 * kD;
  o.length_z = 8 * kD;
  o.height = 30 * kD;
  o.collision_time = 2e-4;
  BedOptions b;
  b.mobile = 480;
  b.fixed = 40;
  b.diameter = kD;
  b.dt = 1e-5;
  const BedResult two = generate_bed(o, b, {}, MPI_COMM_WORLD);
  const BedResult again = generate_bed(o, b, {}, MPI_COMM_WORLD);
  const BedResult one = generate_bed(o, b, {}, MPI_COMM_SELF);
  ASSERT_TRUE(two.settled);
  ASSERT_TRUE(one.settled);
  EXPECT_EQ(again.steps, two.steps);
  for (std::size_t i = 0; i < two.particles.size(); ++i) {
    ASSERT_EQ(again.particles.x[i].x, two.particles.x[i].x);
    ASSERT_EQ(again.particles.x[i].y, two.particles.x[i].y);
    ASSERT_EQ(again.particles.x[i].z, two.particles.x[i].z);
  }
  auto phi = [&](const BedResult& r) {
    return slab_volume_fraction(r.particles, o.length_x, o.length_z, 2.5 * kD, bed_top(r.particles) - 2 * kD);
  };
  const double phi2 = phi(two), phi1 = phi(one);
  if (world_rank() == 0)
    std::printf(
        "bed of %d: 1 rank phi = %.4f top %.3f d_p (%lld steps); N ranks phi = %.4f top %.3f d_p "
        "(%lld steps)\n",
        b.mobile, phi1, bed_top(one.particles) / kD, static_cast<long long>(one.steps), phi2,
        bed_top(two.particles) / kD, static_cast<long long>(two.steps));
  EXPECT_GT(phi2, 0.57);
  EXPECT_LT(phi2, 0.62);
  // Two random packings of ~500 spheres: phi within 0.01, the mean height of the mobile spheres within
  // 0.15 d_p (the highest sphere is a single rattler: no statistic).
  EXPECT_NEAR(phi2, phi1, 0.01);
  auto mean_height = [](const ParticleSet& q) {
    double sum = 0;
    int n = 0;
    for (std::size_t i = 0; i < q.size(); ++i)
      if (!q.fixed[i]) sum += q.x[i].y, ++n;
    return sum / n;
  };
  if (world_rank() == 0)
    std::printf("mean height of the mobile spheres: 1 rank %.4f d_p, %d ranks %.4f d_p\n",
                mean_height(one.particles) / kD, static_cast<int>(two.state.rank_counts.size()),
                mean_height(two.particles) / kD);
  EXPECT_NEAR(mean_height(two.particles), mean_height(one.particles), 0.15 * kD);
  // The state holds each rank's share, and the bed rests on 2 ranks loaded from it.
  int ranks = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  ASSERT_EQ(two.state.rank_counts.size(), static_cast<std::size_t>(ranks));
  std::int64_t total = 0;
  for (std::int64_t c : two.state.rank_counts) total += c;
  EXPECT_EQ(total, b.mobile + b.fixed);
  Dem rest(two.state, o, MPI_COMM_WORLD);
  for (int s = 0; s < 500; ++s) rest.step(b.dt);
  EXPECT_LT(rest.max_speed(), 1e-2);
}

TEST(DemMpi, RestartOnTwoRanksIsBitForBit) {
  const DemOptions o = box();
  const double dt = 1e-5;
  Dem full(gas(5), o, MPI_COMM_WORLD);
  Dem half(gas(5), o, MPI_COMM_WORLD);
  for (int s = 0; s < 1500; ++s) {
    full.step(dt);
    half.step(dt);
  }
  const DemState saved = half.state();
  Dem resumed(saved, o, MPI_COMM_WORLD);
  // Restart on another rank count: distributed by z; valid (not bit for bit).
  Dem on_one(saved, o, MPI_COMM_SELF);
  for (int s = 0; s < 1500; ++s) {
    full.step(dt);
    resumed.step(dt);
    on_one.step(dt);
  }
  const ParticleSet a = full.gather(), b = resumed.gather(), c = on_one.gather();
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.x[i].x, b.x[i].x) << "particle " << a.id[i];
    ASSERT_EQ(a.x[i].y, b.x[i].y);
    ASSERT_EQ(a.x[i].z, b.x[i].z);
    ASSERT_EQ(a.u[i].z, b.u[i].z);
    ASSERT_EQ(a.omega[i].x, b.omega[i].x);
  }
  EXPECT_EQ(full.contacts(), resumed.contacts());
  EXPECT_LT(max_difference(a, c, o.length_z), 1e-12);
}

TEST(DemMpi, RefusalsReachEveryRank) {
  DemOptions o = box();
  o.length_z = 3 * kD;  // 1.5 d_p slabs on 2 ranks (1 d_p on 3): narrower than the reach they need
  try {
    Dem dem(gas(1), o, MPI_COMM_WORLD);
    FAIL() << "narrow slabs accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("use fewer ranks"), std::string::npos) << e.what();
  }
  o = box();
  ParticleSet p;
  p.add(1, {kD, kD, kD}, kR, kRho);
  p.add(2, {kD, kD, 1.5 * kD}, kR, kRho);  // overlap by half a diameter, both on rank 0
  p.add(3, {kD, kD, 6 * kD}, kR, kRho);    // rank 1 has nothing wrong
  try {
    Dem dem(p, o, MPI_COMM_WORLD);
    FAIL() << "overlap accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("particles 1 and 2 overlap"), std::string::npos) << e.what();
  }
  ParticleSet q;
  q.add(4, {kD, kD, kD}, kR, kRho);
  q.add(5, {kD, o.height - 2 * kR, 6 * kD}, kR, kRho, false, {0, 100.0, 0});  // rank 1's tunnels out
  Dem dem(q, o, MPI_COMM_WORLD);
  try {
    dem.step(1e-4);
    FAIL() << "escape accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("particle 5 left the domain"), std::string::npos) << e.what();
  }
}
