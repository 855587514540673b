// Bed generation (the paper's §3): N mobile spheres settle under gravity, without fluid, onto a layer of
// fixed spheres whose centres vary randomly within d_p above the bottom wall, until the kinetic energy
// falls below a threshold. An optional linear drag (-c m u, and -c I omega on the spin) settles the bed
// faster; it acts only during generation. The result is the initial condition later scenes load.
#pragma once

#include <cstdint>
#include <functional>

#include "rheobed/dns/dem.hpp"

namespace rheobed::dns {

struct BedOptions {
  int mobile = 400;        // N mobile spheres
  int fixed = 40;          // spheres of the rough bottom layer
  double diameter = 1e-3;  // d_p [m]
  double density = 2100;   // rho_p [kg/m^3]
  double dt = 2e-5;        // DEM step [s]
  double drag_rate = 50;   // c [1/s] of the optional settling drag (0: none)
  double kinetic_energy_per_particle =
      1e-15;            // stop below this mean kinetic energy [J] (~ 4e-5 m/s for 1 mm glass)
  double max_time = 5;  // give up after this much simulated time [s]
  std::uint64_t seed = 1;
};

struct BedResult {
  ParticleSet particles;  // sorted by id
  DemState state;         // the DEM's final state with its contact history (what a checkpoint holds)
  double time = 0;        // simulated settling time [s]
  std::int64_t steps = 0;
  bool settled = false;
};

// Settles a bed in the box of `dem` (periodic x, z; walls in y); the mobile spheres start on a jittered
// loose lattice above the fixed layer. `progress` (may be empty) is called every 1000 steps. Collective
// over `comm` (dem.hpp): every rank gets the same result; `particles` is sorted by id, `state` in the
// ranks' order.
BedResult generate_bed(const DemOptions& dem, const BedOptions& bed,
                       const std::function<void(std::int64_t, double)>& progress = {},
                       MPI_Comm comm = MPI_COMM_SELF);

// Solid volume fraction of the exact sphere slices pi (R^2 - (y - y_p)^2)/(L_x L_z), averaged over
// [y0, y1] (mobile and fixed spheres alike).
double slab_volume_fraction(const ParticleSet& p, double length_x, double length_z, double y0, double y1);
// Height below which the spheres' volume is `fraction` of the whole (e.g. the bed top at 0.99).
double bed_top(const ParticleSet& p);

}  // namespace rheobed::dns
