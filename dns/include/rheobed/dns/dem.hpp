// The discrete-element core (Biegert et al. 2017; DESIGN.md §5): spheres, contact laws composed of parts
// (contact.hpp), walls at y = 0 and y = L_y, periodic x and z, linked cells plus Verlet lists with a skin,
// and velocity-Verlet sub-steps. Serial for now (one rank owns every particle); the MPI ownership by centre,
// ghosts and migration of the coming particle module build on this class.
//
// Contact history is keyed by the ordered pair of particle ids (and (id, wall) for walls): k_n, d_n are set
// once, when a contact starts while approaching, from the adaptive collision time model with the impact
// speed floored at the St_crit speed and k_n floored by the weight (enduring contacts), or from the
// material Hertz law; the tangential spring lives as long as the contact.
#pragma once

#include <cstdint>
#include <optional>
#include <unordered_map>
#include <utility>
#include <vector>

#include "rheobed/dns/contact.hpp"

namespace rheobed::dns {

struct ParticleSet {
  std::vector<std::int64_t> id;
  std::vector<unsigned char> fixed;     // 1: never moves, acts as a wall
  std::vector<double> radius, density;  // [m], [kg/m^3]
  std::vector<Vec3> x, u, omega;        // position [m], velocity [m/s], angular velocity [1/s]
  // Forces on each particle [N], split by origin, and torques [N m].
  std::vector<Vec3> f_normal, f_tangential, f_lubrication, f_hydro, f_gravity, t_contact, t_hydro;

  std::size_t size() const { return id.size(); }
  void add(std::int64_t id, Vec3 x, double radius, double density, bool fixed = false, Vec3 u = {});
  double mass(std::size_t i) const;
  double inertia(std::size_t i) const;  // 2/5 m R^2
};

enum class NormalLaw { kAdaptive, kMaterialHertz };

struct DemOptions {
  // Geometry: periodic in x and z with these lengths, walls at y = 0 and y = height.
  double length_x = 1, height = 1, length_z = 1;  // [m]
  Vec3 gravity{0, -9.81, 0};                      // [m/s^2]
  double fluid_density = 0;                       // buoyancy: gravity force (rho_p - rho_f) V g
  // Normal law.
  NormalLaw normal = NormalLaw::kAdaptive;
  double restitution = 0.97;       // e_dry
  double collision_time = 1e-3;    // T_c = N_c dt_fluid [s] (adaptive law)
  double st_crit = 5.0;            // impact-speed floor (adaptive law, wet): 9 St_crit eta_f/(rho_p d_p)
  double min_impact_speed = 1e-3;  // [m/s] impact-speed floor of dry contacts (enduring contacts start
                                   //   from rest; u_in -> 0 would make k_n infinite)
  double overlap_fraction = 1e-3;  // k_n floor: the weight overlaps at most this fraction of R
  double youngs_modulus = 63e9, poisson_ratio = 0.22;  // material Hertz law; nu_P also sets k_t
  // Tangential law (absent when friction is nullopt).
  std::optional<double> friction = 0.15;  // mu_f
  // Lubrication (absent when nullopt): eta_f [Pa s], active for gaps in (0, range].
  std::optional<double> lubrication_viscosity;
  double lubrication_range = 0;    // 2 lambda [m]
  double min_gap_fraction = 3e-3;  // zeta_min = this x R_p
  double skin = 0;                 // Verlet skin [m] (0: 0.1 R_max)
};

// One contact's history, for checkpoints: the pair (id, id) or (id, -1 - wall), the coefficients set when
// it started and the tangential spring.
struct ContactRecord {
  std::int64_t first = 0, second = 0;
  NormalCoefficients normal{};
  TangentialCoefficients tangential{};
  TangentialSpring spring{};
};

// Everything a step depends on, so that a restart continues bit for bit: the particles with their forces
// (velocity Verlet starts from the last forces), the positions the Verlet list was built from (the list,
// and so the order of the force sums, is rebuilt identically), the contact history and the evaluation
// counter.
struct DemState {
  ParticleSet particles;
  std::vector<Vec3> x_at_build;
  std::vector<ContactRecord> contacts;  // sorted by (first, second)
  std::uint64_t evaluation = 0;
};

struct DemEnergy {
  double kinetic = 0, potential = 0;  // [J] translational + rotational kinetic; gravitational
};

class Dem {
 public:
  Dem(ParticleSet particles, const DemOptions& options);
  // One velocity-Verlet step of dt [s] (forces: contacts, lubrication, gravity; f_hydro held as given).
  void step(double dt);
  // Continues a saved state exactly (a checkpoint, or a bed with its contact history): its overlaps are
  // known contacts, so they are not refused as the first constructor refuses unknown ones.
  Dem(const DemState& state, const DemOptions& options);
  const ParticleSet& particles() const { return p_; }
  ParticleSet& particles() { return p_; }
  DemEnergy energy() const;
  std::size_t contacts() const { return live_contacts_; }
  const DemOptions& options() const { return o_; }
  DemState state() const;
  // Replaces the whole state by a checkpointed one (same particle count and options as at the save).
  void restore(const DemState& state);
  // Throws std::runtime_error naming the particle if one has left the domain through a wall.
  void check_inside() const;

 private:
  struct Contact {
    NormalCoefficients normal;
    TangentialCoefficients tangential;
    TangentialSpring spring;
    bool active = false;
  };
  using Key = std::pair<std::int64_t, std::int64_t>;  // (id, id) or (id, -1 - wall)
  struct KeyHash {
    std::size_t operator()(const Key& k) const {
      return std::hash<std::int64_t>()(k.first * 1000003 ^ (k.second + 0x9E3779B97F4A7C15LL));
    }
  };
  void init();
  // The contact of a pair or wall slot: the existing one, or a new one when `start`; nullptr otherwise.
  Contact* find_or_start(Contact& slot, bool start, double m_eff, double r_eff, double speed, double load);
  void release(Contact& slot);
  void compute_forces(double dt);
  // Rebuilds the Verlet list; the contacts of pairs that stay in it move along with them.
  void build_neighbours();
  Vec3 minimum_image(Vec3 d) const;
  void pair_force(std::size_t q, double dt);
  void wall_force(std::size_t a, int wall, double dt);
  Contact make_contact(double m_eff, double r_eff, double approach_speed, double load) const;

  ParticleSet p_;
  DemOptions o_;
  // The contact history lives beside the Verlet list (one slot per listed pair, two wall slots per
  // particle): an index instead of a hash lookup per pair and step. Keyed by particle ids only in
  // checkpoints (state/restore) and when the list is rebuilt.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs_;  // Verlet list
  std::vector<Contact> pair_contacts_;                          // beside pairs_
  std::vector<Contact> wall_contacts_[2];                       // per particle, walls y = 0 and y = L_y
  std::size_t live_contacts_ = 0;
  std::vector<Vec3> x_at_build_;
  double reach_ = 0;
  std::uint64_t evaluation_ = 0;
};

}  // namespace rheobed::dns
