#include "rheobed/dns/particle_set.hpp"

#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>

#include "rheobed/base/constants.hpp"

namespace rheobed::dns {
namespace {
using rheobed::base::kPi;
}

void ParticleSet::add(std::int64_t pid, Vec3 pos, double r, double rho, bool is_fixed, Vec3 vel) {
  if (!(r > 0 && rho > 0))
    throw std::invalid_argument("particle " + std::to_string(pid) + ": radius and density must be > 0");
  const std::size_t i = size();
  resize(i + 1);  // every field, zero: no velocity of rotation, no forces yet
  id[i] = pid;
  fixed[i] = is_fixed ? 1 : 0;
  radius[i] = r;
  density[i] = rho;
  x[i] = pos;
  if (!is_fixed) u[i] = vel;
}

double ParticleSet::mass(std::size_t i) const {
  return density[i] * 4.0 / 3.0 * kPi * radius[i] * radius[i] * radius[i];
}
double ParticleSet::inertia(std::size_t i) const {
  return 0.4 * mass(i) * radius[i] * radius[i];
}

// Every field is in the table: the set is exactly its vectors (all of one size in this library).
static_assert(sizeof(ParticleSet) == ParticleSet::field_count() * sizeof(std::vector<double>),
              "a ParticleSet member is missing from ParticleSet::fields()");
// No entry listed twice (push and unpack would append twice to one vector and never to another): the
// entries of one type differ pairwise.
template <std::size_t I, std::size_t J>
constexpr bool entries_differ() {
  constexpr auto f = ParticleSet::fields();
  if constexpr (std::is_same_v<std::tuple_element_t<I, decltype(f)>, std::tuple_element_t<J, decltype(f)>>)
    return std::get<I>(f) != std::get<J>(f);
  else
    return true;
}
template <std::size_t I, std::size_t... J>
constexpr bool differs_from_later(std::index_sequence<J...>) {
  return ((J <= I || entries_differ<I, J>()) && ...);
}
template <std::size_t... I>
constexpr bool all_entries_differ(std::index_sequence<I...> all) {
  return (differs_from_later<I>(all) && ...);
}
static_assert(all_entries_differ(std::make_index_sequence<ParticleSet::field_count()>{}),
              "an entry of ParticleSet::fields() is listed twice");
static_assert(std::get<0>(ParticleSet::fields()) == &ParticleSet::id,
              "id must come first (records sort by it)");

void ParticleSet::resize(std::size_t n) {
  for_each_field([&](auto member) { (this->*member).resize(n); });
}

void ParticleSet::push(const ParticleSet& from, std::size_t i) {
  for_each_field([&](auto member) { (this->*member).push_back((from.*member)[i]); });
}

}  // namespace rheobed::dns
