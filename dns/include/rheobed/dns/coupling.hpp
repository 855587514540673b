// Fluid and DEM particles coupled by immersed boundaries (DESIGN.md §5, "Order of one RK stage with
// particles"): the StageObserver of a Fluid that, after each RK stage k of weight w = 2 alpha_k dt,
//   6. integrates the fluid inside each sphere (inner_fluid.hpp),
//   7. takes the hydrodynamic force and torque on it,
//        F_h = rho_f ((I_k - I_{k-1}) - J_k)/w   (J_k the stage's IBM impulse, ibm.hpp),
//   8. runs the stage's DEM sub-steps with F_h frozen (contacts, lubrication, submerged weight: dem.hpp),
//      n_k = round(N 2 alpha_k) of them of w/n_k each (N = 15: 8, 2, 5, all of dt/15; more where the
//      lubrication damper needs them, stage_substeps), so that the time weight of F_h in the particles'
//      update is w, its weight in the fluid's,
//   1. and places the markers at the new positions for the next stage, leaving out those between surfaces
//      closer than the resolved gap (ibm.hpp place()).
// With a virtual mass C_v (DemOptions::virtual_mass) the frozen force also carries C_v m_f du^{k-1}/w, the
// previous stage's velocity change, and the DEM integrates with the inertia m_p + C_v m_f: together
//   (m_p + C_v m_f) du^k = w (F_h + (m_p - m_f) g + <F_c>) + C_v m_f du^{k-1},
// FreeBodies' stabilisation of light spheres (free_bodies.hpp) with contacts.
// Fixed spheres are immobile boundaries: their markers force u = 0 and the force on them is reported.
// MPI: the DEM is replicated (every rank of the fluid's slabs runs the same Dem on MPI_COMM_SELF with the
// same spheres); the IBM's markers and the inner-fluid integrals are split by slab and their per-sphere sums
// reduced so that every rank gets the same bits, so every copy of the DEM takes the same steps. The DEM's
// spheres are the IBM's bodies in the same order. Why replicated: the paper's bed is L_z = 10 d_p, so DEM
// slabs one interaction reach wide allow at most 8 ranks, while its grid needs 64-256 (docs/dns.md).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "rheobed/dns/dem.hpp"
#include "rheobed/dns/fluid.hpp"
#include "rheobed/dns/ibm.hpp"

namespace rheobed::dns {

struct CouplingOptions {
  int substeps = 15;               // DEM sub-steps per fluid step (PARTIES' default)
  double exclusion_gap_cells = 2;  // markers are left out between surfaces closer than this x lambda
  // Dry collisions (PARTIES' DRY_COLLISION, Lagrangian.c): a sphere in a contact that started above St_crit
  // (Dem::dry_collisions) gets no hydrodynamic force or torque during the DEM sub-steps that begin while the
  // contact lasts (PARTIES: the stages; measured on the test's impact, stages give u_out/u_in = 0.917 for
  // e_dry 0.97); the markers still force the fluid to follow it. Why: the adaptive law stretches the
  // contact to T_c = N_c dt (~10 steps instead of microseconds), and over that time the resolved fluid,
  // which in reality has no time to act, decelerates the reversing sphere; the rebound then loses what the
  // film takes on the approach and again on separation, plus a share of the contact (docs/ibm.md,
  // Gondret). Enduring contacts start below St_crit (their impact speed is floored), so a resting bed keeps
  // its fluid forces. The snapshots' F_h is the force applied (zero during a dry collision). With a virtual
  // mass the DEM keeps its added inertia during the collision (the lag term is part of F_h and is dropped).
  // Off by default (the paper's method as DESIGN.md states it).
  bool dry_collisions = false;
  // The same exclusion for the walls (ImmersedBoundary::place's wall_gap): a sphere whose surface is closer
  // than exclusion_gap_cells lambda to a wall leaves out its markers within 1.5 lambda of it, as PARTIES'
  // LAG_MARKER_FLAG does. Why: there the stencils reach the wall's no-slip values and would squeeze the gap
  // a second time on top of the lubrication force (docs/ibm.md, Gondret: St27's rebound 0.2345 -> 0.2722 D,
  // St152's 2.647 -> 2.774 D at d_p/lambda = 8). Off by default: a light sphere (rho_p/rho_f = 0.5,
  // C_v = 0.5) resting under a wall then rattles at 10 times its Stokes velocity instead of 1.6 times
  // (Coupling.SpheresComeToRestOnTheWallsCarriedByTheContact; the open contact/virtual-mass limit of
  // docs/ibm.md), and the paper's method as DESIGN.md states it names particle partners only.
  bool wall_exclusion = false;
};

// The sub-steps of each stage of a step dt: round(N 2 alpha_k), at least 1, and at least 2 alpha_k dt over
// `limit` [s] (Dem::lubrication_step_limit(): the lubrication damper resolved; without it a sphere in the
// film levitates on a growing two-step oscillation of the half-step velocity, tests/dns/test_coupling.cpp).
std::array<int, 3> stage_substeps(int substeps, double dt = 0,
                                  double limit = std::numeric_limits<double>::infinity());

// What a restart needs beyond the fluid and the DEM state: the last stage's inner-fluid integrals and
// velocity changes, per sphere in the order of the DEM's particles.
struct CouplingState {
  std::vector<Vec3> linear, angular, increment, angular_increment;
};

class ParticleCoupling : public StageObserver {
 public:
  // Registers itself and `ibm` with `fluid`, places the markers and integrates the inner fluid. The objects
  // must outlive the coupling. Throws std::invalid_argument when the DEM runs on more than one rank.
  ParticleCoupling(Fluid& fluid, ImmersedBoundary& ibm, Dem& dem, const CouplingOptions& options = {});
  ~ParticleCoupling() override;
  ParticleCoupling(const ParticleCoupling&) = delete;
  ParticleCoupling& operator=(const ParticleCoupling&) = delete;

  void end_of_stage(int stage, double alpha, double dt) override;

  // Every sphere (sorted by id) with, instead of the last evaluation's forces, the hydrodynamic force and
  // torque averaged over the last step's stages (weights 2 alpha_k) and the contact forces and torque
  // averaged over its sub-steps: what snapshots carry for the stress balances.
  ParticleSet step_averaged() const;
  // The first moment of the markers' force on each sphere, D_ij = sum_l r_l,j F_l,i [N m] (row-major, the
  // spheres sorted by id as step_averaged()), averaged over the last step's stages like F_h: the force
  // dipole the x-balance of dns-profiles needs (the inner fluid's moment is not included).
  // The first moment D (9 entries, row-major) and then the second moment in y, sum_l r_l,y^2 F_l,i [N m^2]
  // (3 entries): 12 per sphere.
  std::vector<std::array<double, 12>> step_averaged_moments() const;
  CouplingState state() const { return state_; }
  void restore(const CouplingState& state);  // the same spheres, in the same order
  // The sub-steps of each stage of the last step (more than the options' when the lubrication limit binds).
  const std::array<int, 3>& substeps() const { return substeps_; }

 private:
  std::vector<ImmersedBody> views() const;
  void place();

  Fluid& fluid_;
  ImmersedBoundary& ibm_;
  Dem& dem_;
  CouplingOptions options_;
  std::array<int, 3> substeps_{};
  double lubrication_limit_;  // [s], Dem::lubrication_step_limit()
  CouplingState state_;
  std::vector<Vec3> hydro_force_, hydro_torque_;  // averaged over the stages of the current step
  std::vector<std::array<double, 12>> hydro_moment_;
  Dem::ContactSums contacts_;       // summed over the sub-steps of the current step
  std::vector<unsigned char> dry_;  // Dem::dry_collisions() before a sub-step
  int evaluations_ = 0;             // sub-steps summed in contacts_
};

}  // namespace rheobed::dns
