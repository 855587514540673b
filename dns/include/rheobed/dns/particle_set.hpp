// The DEM's spheres (dem.hpp): one struct of arrays, its per-particle fields declared once in a table
// that drives every copy of them (resize, push, the MPI records of dem.cpp, the particle files of
// particle_io.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <tuple>
#include <type_traits>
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

  // Every per-particle field, declared once: resize, push, the MPI records of migration, ghosts and
  // gathers (dem.cpp) walk this table, and the particle files map each entry onto a column of their
  // schema (particle_io.cpp, which does not compile while an entry lacks its column). A new field is one
  // member above and one entry here (a member left out of the table fails the size check in particle_set.cpp,
  // an entry listed twice the check beside it). `id` comes first: the MPI records are sorted by it.
  static constexpr auto fields() {
    return std::make_tuple(&ParticleSet::id, &ParticleSet::fixed, &ParticleSet::radius, &ParticleSet::density,
                           &ParticleSet::x, &ParticleSet::u, &ParticleSet::omega, &ParticleSet::f_normal,
                           &ParticleSet::f_tangential, &ParticleSet::f_lubrication, &ParticleSet::f_hydro,
                           &ParticleSet::f_gravity, &ParticleSet::t_contact, &ParticleSet::t_hydro);
  }
  static constexpr std::size_t field_count() { return std::tuple_size_v<decltype(fields())>; }
  // f(member pointer) for every entry of the table, in its order.
  template <class F>
  static constexpr void for_each_field(F&& f) {
    std::apply([&](auto... member) { (f(member), ...); }, fields());
  }

  std::size_t size() const { return id.size(); }
  void resize(std::size_t n);                         // every field
  void push(const ParticleSet& from, std::size_t i);  // appends sphere i of `from`, every field
  void add(std::int64_t id, Vec3 x, double radius, double density, bool fixed = false, Vec3 u = {});
  double mass(std::size_t i) const;
  double inertia(std::size_t i) const;  // 2/5 m R^2
};

// The element type of a field of the table (a member pointer's vector's value_type).
template <class Member>
using FieldElement =
    typename std::remove_reference_t<decltype(std::declval<ParticleSet&>().*Member{})>::value_type;

}  // namespace rheobed::dns
