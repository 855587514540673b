#include "rheobed/dns/particle_set.hpp"

#include <stdexcept>
#include <string>
#include <type_traits>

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
static_assert(std::get<0>(ParticleSet::fields()) == &ParticleSet::id,
              "id must come first (records sort by it)");

void ParticleSet::resize(std::size_t n) {
  for_each_field([&](auto member) { (this->*member).resize(n); });
}

void ParticleSet::push(const ParticleSet& from, std::size_t i) {
  for_each_field([&](auto member) { (this->*member).push_back((from.*member)[i]); });
}

}  // namespace rheobed::dns
