// dem-scaling: the DEM's cost per particle-step against N (issue 6: linear in N from 1e3 to 1e5; 3e5 shows
// where the out-of-cache cost levels off).
//   dem-scaling [--steps S] [--sizes N...]
// Each N is a box of spheres released from a jittered simple-cubic lattice at spacing 1.05 d_p with random
// velocities of a few cm/s (contacts form and break, every sphere has neighbours in its Verlet list),
// 1 mm spheres of 2100 kg/m^3, adaptive Hertz law with tangential history, dt = 2e-6 s.
// The footprint grows with N at a fixed lattice height (20 layers). Prints N, s per step, ns per
// particle-step (constant for O(N)), contacts.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "rheobed/dns/dem.hpp"

using namespace rheobed::dns;

int main(int argc, char** argv) {
  CLI::App app{"dem-scaling: DEM cost per particle-step against the number of spheres"};
  int steps = 200;
  app.add_option("--steps", steps, "steps per size (after 100 warm-up steps)")->check(CLI::PositiveNumber);
  std::vector<int> sizes{1000, 3000, 10000, 30000, 100000, 300000};
  app.add_option("--sizes", sizes, "target numbers of spheres")->check(CLI::Range(20, 100000000));
  CLI11_PARSE(app, argc, argv);
  const double d = 1e-3, a = 1.05 * d;
  std::printf("%10s %12s %14s %10s\n", "N", "s_per_step", "ns_per_p_step", "contacts");
  for (int target : sizes) {
    const int layers = 20;
    const int side = static_cast<int>(std::lround(std::sqrt(target / static_cast<double>(layers))));
    DemOptions o;
    o.length_x = side * a;
    o.length_z = side * a;
    o.height = (layers + 4) * a;
    o.collision_time = 4e-4;
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> jitter(-0.02 * d, 0.02 * d), v(-0.05, 0.05);
    ParticleSet p;
    std::int64_t id = 0;
    for (int j = 0; j < layers; ++j)
      for (int k = 0; k < side; ++k)
        for (int i = 0; i < side; ++i)
          p.add(id++, {(i + 0.5) * a + jitter(rng), (j + 0.6) * a + jitter(rng), (k + 0.5) * a + jitter(rng)},
                0.5 * d, 2100, false, {v(rng), v(rng), v(rng)});
    Dem dem(std::move(p), o);
    for (int s = 0; s < 100; ++s) dem.step(2e-6);
    const auto t0 = std::chrono::steady_clock::now();
    for (int s = 0; s < steps; ++s) dem.step(2e-6);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / steps;
    const double n = static_cast<double>(dem.particles().size());
    std::printf("%10.0f %12.4e %14.1f %10zu\n", n, sec, 1e9 * sec / n, dem.contacts());
  }
  return 0;
}
