// The DEM's integrator (dem.hpp): velocity Verlet on the owned spheres, with the integrator's inertia
// m_p + C_v m_f (DemOptions::virtual_mass). A step is half kick, drift, forces at the half-step velocity,
// half kick; the second half kick of a step and the first of the next use the same forces, so one pass
// does both (the same operations in the same order as separate passes: n steps are bit for bit n single
// steps), then the drift, and clears the contact forces for the next evaluation. Fixed spheres never
// move: their contact forces are the reactions, reported and cleared.
#pragma once

#include <cstddef>
#include <vector>

#include "rheobed/dns/contact.hpp"
#include "rheobed/dns/neighbour_list.hpp"
#include "rheobed/dns/particle_set.hpp"

namespace rheobed::dns {

struct DemOptions;

class VelocityVerlet {
 public:
  // The per-sphere constants of the hot loop for the first `owned` spheres (after every change of the
  // owned set): inverse mass and inertia, and each sphere's submerged weight into p.f_gravity.
  void prepare(ParticleSet& p, std::size_t owned, const DemOptions& options);
  // The largest squared displacement since the list was built, and whether a sphere left the walls
  // (y outside [0, height]) or is not finite.
  struct Drift {
    double moved2 = 0;
    bool outside = false;
  };
  // One step's kicks and drift: with `pending` the previous step's second half kick first (the same
  // forces), then this step's first half kick and the drift by dt, wrapped into the box.
  Drift kick_and_drift(ParticleSet& p, std::size_t owned, double dt, bool pending, const PeriodicBox& box,
                       const std::vector<Vec3>& x_at_build) const;
  // The last step's second half kick.
  void final_kick(ParticleSet& p, std::size_t owned, double dt) const;
  double mass(std::size_t i) const { return 1.0 / inverse_mass_[i]; }  // the integrator's, owned sphere i

 private:
  std::vector<double> inverse_mass_, inverse_inertia_;  // owned spheres
};

}  // namespace rheobed::dns
