#include "rheobed/dns/integrator.hpp"

#include <algorithm>
#include <cmath>

#include "rheobed/base/constants.hpp"
#include "rheobed/dns/dem.hpp"

namespace rheobed::dns {

void VelocityVerlet::prepare(ParticleSet& p, std::size_t owned, const DemOptions& o) {
  inverse_mass_.resize(owned);
  inverse_inertia_.resize(owned);
  for (std::size_t i = 0; i < owned; ++i) {
    const double volume = 4.0 / 3.0 * base::kPi * p.radius[i] * p.radius[i] * p.radius[i];
    const double added = o.virtual_mass * o.fluid_density * volume;  // C_v m_f (0 without fluid)
    inverse_mass_[i] = 1.0 / (p.mass(i) + added);
    inverse_inertia_[i] = 1.0 / (p.inertia(i) * (1.0 + added / p.mass(i)));
    p.f_gravity[i] = p.fixed[i] ? Vec3{} : ((p.density[i] - o.fluid_density) * volume) * o.gravity;
  }
}

VelocityVerlet::Drift VelocityVerlet::kick_and_drift(ParticleSet& p, std::size_t owned, double dt,
                                                     bool pending, const PeriodicBox& box,
                                                     const std::vector<Vec3>& x_at_build) const {
  const double h = 0.5 * dt;
  Drift drift;
  for (std::size_t i = 0; i < owned; ++i) {
    if (p.fixed[i]) {  // fixed spheres collect the reactions (reported, never applied)
      p.f_normal[i] = p.f_tangential[i] = p.f_lubrication[i] = p.t_contact[i] = {};
      continue;
    }
    const Vec3 f = p.f_normal[i] + p.f_tangential[i] + p.f_lubrication[i] + p.f_hydro[i] + p.f_gravity[i];
    const Vec3 t = p.t_contact[i] + p.t_hydro[i];
    const double cu = h * inverse_mass_[i], cw = h * inverse_inertia_[i];
    Vec3& u = p.u[i];
    Vec3& w = p.omega[i];
    if (pending) {
      u += cu * f;
      w += cw * t;
    }
    u += cu * f;
    w += cw * t;
    p.f_normal[i] = p.f_tangential[i] = p.f_lubrication[i] = p.t_contact[i] = {};
    Vec3& x = p.x[i];
    x += dt * u;
    // Back into [0, L): a step moves a sphere by far less than a period (std::floor was a libm call).
    if (x.x >= box.length_x)
      x.x -= box.length_x;
    else if (x.x < 0 && (x.x += box.length_x) >= box.length_x)
      x.x = 0;  // -tiny + L rounds to L
    if (x.z >= box.length_z)
      x.z -= box.length_z;
    else if (x.z < 0 && (x.z += box.length_z) >= box.length_z)
      x.z = 0;
    const Vec3 d = box.minimum_image(x - x_at_build[i]);
    drift.moved2 = std::max(drift.moved2, dot(d, d));
    drift.outside = drift.outside || !(x.y >= 0 && x.y <= box.height) || !std::isfinite(x.x + x.z);
  }
  return drift;
}

void VelocityVerlet::final_kick(ParticleSet& p, std::size_t owned, double dt) const {
  const double h = 0.5 * dt;
  for (std::size_t i = 0; i < owned; ++i) {
    if (p.fixed[i]) continue;
    const Vec3 f = p.f_normal[i] + p.f_tangential[i] + p.f_lubrication[i] + p.f_hydro[i] + p.f_gravity[i];
    const Vec3 t = p.t_contact[i] + p.t_hydro[i];
    p.u[i] += (h * inverse_mass_[i]) * f;
    p.omega[i] += (h * inverse_inertia_[i]) * t;
  }
}

}  // namespace rheobed::dns
