#include "rheobed/dns/coupling.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "rheobed/base/constants.hpp"
#include "rheobed/dns/inner_fluid.hpp"

namespace rheobed::dns {
namespace {
using base::kPi;
constexpr double kAlpha[3] = {4.0 / 15.0, 1.0 / 15.0, 1.0 / 6.0};  // Wray's RK3 (fluid.hpp)
}  // namespace

std::array<int, 3> stage_substeps(int substeps, double dt, double limit) {
  if (substeps < 1) throw std::invalid_argument("DEM sub-steps per fluid step: expected an integer >= 1");
  std::array<int, 3> n{};
  for (int k = 0; k < 3; ++k) {
    n[k] = std::max(1, static_cast<int>(std::lround(substeps * 2.0 * kAlpha[k])));
    if (limit < std::numeric_limits<double>::infinity() && dt > 0)
      n[k] = std::max(n[k], static_cast<int>(std::ceil(2.0 * kAlpha[k] * dt / limit)));
  }
  return n;
}

ParticleCoupling::ParticleCoupling(Fluid& fluid, ImmersedBoundary& ibm, Dem& dem,
                                   const CouplingOptions& options)
    : fluid_(fluid),
      ibm_(ibm),
      dem_(dem),
      options_(options),
      substeps_(stage_substeps(options.substeps)),
      lubrication_limit_(dem.lubrication_step_limit()) {
  if (dem.ranks() > 1)
    throw std::invalid_argument(
        "particle coupling: one MPI rank (the IBM across z slabs is not implemented yet)");
  if (!(options.exclusion_gap_cells >= 0))
    throw std::invalid_argument("particle coupling: the marker exclusion gap must be >= 0");
  const std::size_t n = dem.owned();
  state_.increment.assign(n, {});
  state_.angular_increment.assign(n, {});
  hydro_force_.assign(n, {});
  hydro_torque_.assign(n, {});
  hydro_moment_.assign(n, {});
  contacts_.clear(n);
  ParticleSet& p = dem_.particles();
  for (std::size_t i = 0; i < n; ++i) p.f_hydro[i] = p.t_hydro[i] = {};
  place();
  inner_fluid_integrals(fluid_, ibm_.bodies(), state_.linear, state_.angular);
  fluid_.set_immersed_boundary(&ibm_);
  fluid_.set_stage_observer(this);
}

ParticleCoupling::~ParticleCoupling() {
  fluid_.set_immersed_boundary(nullptr);
  fluid_.set_stage_observer(nullptr);
}

std::vector<ImmersedBody> ParticleCoupling::views() const {
  const ParticleSet& p = dem_.particles();
  std::vector<ImmersedBody> v(dem_.owned());
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = {p.x[i], p.u[i], p.omega[i], p.radius[i]};
  return v;
}

void ParticleCoupling::place() {
  ibm_.clear_impulse();
  const double gap = options_.exclusion_gap_cells * fluid_.domain().spacing;
  ibm_.place(views(), dem_.close_pairs(gap),
             options_.wall_exclusion ? gap : -std::numeric_limits<double>::infinity());
}

void ParticleCoupling::end_of_stage(int stage, double alpha, double dt) {
  const double rho_f = fluid_.options().density, w = 2.0 * alpha * dt;
  const double c_v = dem_.options().virtual_mass;
  std::vector<Vec3> linear, angular;
  inner_fluid_integrals(fluid_, ibm_.bodies(), linear, angular);
  ibm_.sum_impulses();
  ParticleSet& p = dem_.particles();
  const std::size_t n = dem_.owned();
  if (stage == 0) {
    std::fill(hydro_force_.begin(), hydro_force_.end(), Vec3{});
    std::fill(hydro_torque_.begin(), hydro_torque_.end(), Vec3{});
    std::fill(hydro_moment_.begin(), hydro_moment_.end(), std::array<double, 12>{});
    contacts_.clear(n);
    evaluations_ = 0;
  }
  std::vector<Vec3> before_u(n), before_w(n), force(n), torque(n);
  for (std::size_t i = 0; i < n; ++i) {
    force[i] = (rho_f / w) * ((linear[i] - state_.linear[i]) - ibm_.impulse()[i]);
    torque[i] = (rho_f / w) * ((angular[i] - state_.angular[i]) - ibm_.angular_impulse()[i]);
    const double m_f = rho_f * 4.0 / 3.0 * kPi * p.radius[i] * p.radius[i] * p.radius[i];
    const double i_f = 0.4 * m_f * p.radius[i] * p.radius[i];
    p.f_hydro[i] = force[i] + (c_v * m_f / w) * state_.increment[i];
    p.t_hydro[i] = torque[i] + (c_v * i_f / w) * state_.angular_increment[i];
    before_u[i] = p.u[i];
    before_w[i] = p.omega[i];
  }
  if (stage == 0) substeps_ = stage_substeps(options_.substeps, dt, lubrication_limit_);
  const int steps = substeps_[static_cast<std::size_t>(stage)];
  // The share of the stage's sub-steps in which each sphere felt F_h (1 without dry collisions).
  std::vector<double> wet(n, 1.0);
  if (!options_.dry_collisions) {
    dem_.advance(w / steps, steps, contacts_);
  } else {
    // One sub-step at a time: a sphere gets no F_h in the sub-steps that begin while it is in a dry
    // collision (the contacts as the last force evaluation left them), so the fluid's force is off for the
    // contact's duration to a sub-step, not to a stage.
    const std::vector<Vec3> f_stage(p.f_hydro.begin(), p.f_hydro.begin() + static_cast<std::ptrdiff_t>(n)),
        t_stage(p.t_hydro.begin(), p.t_hydro.begin() + static_cast<std::ptrdiff_t>(n));
    std::vector<int> wet_steps(n, 0);
    for (int k = 0; k < steps; ++k) {
      dem_.dry_collisions(dry_);
      for (std::size_t i = 0; i < n; ++i) {
        const bool on = dry_[i] == 0;
        p.f_hydro[i] = on ? f_stage[i] : Vec3{};
        p.t_hydro[i] = on ? t_stage[i] : Vec3{};
        wet_steps[i] += on ? 1 : 0;
      }
      dem_.advance(w / steps, 1, contacts_);
    }
    for (std::size_t i = 0; i < n; ++i) wet[i] = static_cast<double>(wet_steps[i]) / steps;
  }
  evaluations_ += steps;
  for (std::size_t i = 0; i < n; ++i) {
    // The force applied, averaged: the stages' weights 2 alpha_k sum to 1.
    const double weight = 2.0 * alpha * wet[i];
    hydro_force_[i] += weight * force[i];
    hydro_torque_[i] += weight * torque[i];
    // The markers' force on the sphere is -rho_f impulse/w.
    const double c = weight * rho_f / w;
    for (std::size_t k = 0; k < 9; ++k) hydro_moment_[i][k] -= c * ibm_.moment_impulse()[i][k];
    const Vec3& q = ibm_.moment_yy_impulse()[i];
    hydro_moment_[i][9] -= c * q.x, hydro_moment_[i][10] -= c * q.y, hydro_moment_[i][11] -= c * q.z;
  }
  for (std::size_t i = 0; i < n; ++i) {
    state_.increment[i] = p.u[i] - before_u[i];
    state_.angular_increment[i] = p.omega[i] - before_w[i];
  }
  state_.linear = std::move(linear);
  state_.angular = std::move(angular);
  place();
}

ParticleSet ParticleCoupling::step_averaged() const {
  const ParticleSet& p = dem_.particles();
  const std::size_t n = dem_.owned();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  ParticleSet out;
  const double inv = evaluations_ > 0 ? 1.0 / evaluations_ : 0.0;
  for (std::size_t i : order) {
    out.push(p, i);
    const std::size_t o = out.size() - 1;
    out.f_hydro[o] = hydro_force_[i];
    out.t_hydro[o] = hydro_torque_[i];
    out.f_normal[o] = inv * contacts_.normal[i];
    out.f_tangential[o] = inv * contacts_.tangential[i];
    out.f_lubrication[o] = inv * contacts_.lubrication[i];
    out.t_contact[o] = inv * contacts_.torque[i];
  }
  return out;
}

std::vector<std::array<double, 12>> ParticleCoupling::step_averaged_moments() const {
  const ParticleSet& p = dem_.particles();
  const std::size_t n = dem_.owned();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  std::vector<std::array<double, 12>> out;
  out.reserve(n);
  for (std::size_t i : order) out.push_back(hydro_moment_[i]);
  return out;
}

void ParticleCoupling::restore(const CouplingState& state) {
  const std::size_t n = dem_.owned();
  for (const auto* v : {&state.linear, &state.angular, &state.increment, &state.angular_increment})
    if (v->size() != n) throw std::invalid_argument("particle coupling: the saved state holds other spheres");
  state_ = state;
  place();
}

}  // namespace rheobed::dns
