// dem-settled-bed: throughput of the serial DEM core on a reduced settled bed (680 spheres, 8 x 8 d_p,
// Biegert contact model with tangential history, e = 0.97, mu_f = 0.15, T_c = 2e-4 s, dt = 1e-5 s).
// Not yet the bench/dem-bed.sh (paper's bed, LIGGGHTS side by side, MPI): see docs/dns.md.
#include <chrono>
#include <cstdio>
#include "rheobed/dns/bed.hpp"
using namespace rheobed::dns;
int main() {
  DemOptions o;
  const double d = 1e-3;
  o.length_x = o.length_z = 8 * d;
  o.height = 30 * d;
  o.collision_time = 2e-4;
  BedOptions b;
  b.mobile = 640;
  b.fixed = 40;
  b.diameter = d;
  b.dt = 1e-5;
  auto r = generate_bed(o, b);
  Dem dem(r.particles, o);
  const int steps = 5000;
  auto t0 = std::chrono::steady_clock::now();
  for (int s = 0; s < steps; ++s) dem.step(1e-5);
  double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double n = static_cast<double>(dem.particles().size());
  std::printf("settled bed of %zu spheres: %.3e particle-steps/s (%d steps in %.2f s), %zu contacts\n",
              dem.particles().size(), n * steps / sec, steps, sec, dem.contacts());
}
