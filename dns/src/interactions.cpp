#include "rheobed/dns/interactions.hpp"

#include "rheobed/base/constants.hpp"
#include "rheobed/dns/dem.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <type_traits>

namespace rheobed::dns {
namespace {
using rheobed::base::kPi;
}

NormalCoefficients NormalPart::start(double m_eff, double r_eff, double u_in, double load, double radius,
                                     double& duration) const {
  if (law == NormalLaw::kMaterialHertz) {
    const double k = hertz_stiffness(youngs_modulus, poisson_ratio, r_eff);
    duration = damped_contact_time(restitution, k, m_eff, u_in);
    return hertz_normal_coefficients(restitution, k, m_eff, u_in);
  }
  duration = collision_time;
  const NormalCoefficients c = adaptive_normal_coefficients(restitution, collision_time, m_eff, u_in);
  // The floor of DESIGN.md §5: the submerged weight of the particle (radius R) overlaps by at most
  // overlap_fraction R. A floored k_n gets the dashpot that keeps e at that stiffness (the contact is then
  // shorter than T_c); keeping the T_c dashpot with a stiffer spring would change e.
  const double k_min = minimum_stiffness(load, radius, overlap_fraction);
  if (!(k_min > c.stiffness)) return c;
  duration = damped_contact_time(restitution, k_min, m_eff, u_in);
  return hertz_normal_coefficients(restitution, k_min, m_eff, u_in);
}

double LubricationPart::largest_damping(double r_eff, double r_min) const {
  return 6.0 * kPi * viscosity * r_eff * r_eff / (min_gap_fraction * r_min);
}

Vec3 RollingPart::torque(double r_eff, double normal_force, Vec3 n, Vec3 relative_omega,
                         double inverse_inertia, double dt) const {
  const Vec3 w = relative_omega - dot(relative_omega, n) * n;  // rolling, not twisting
  const double wm = norm(w);
  if (!(wm > 0)) return {};
  double m = coefficient * r_eff * std::abs(normal_force);
  if (inverse_inertia > 0 && dt > 0) m = std::min(m, wm / (dt * inverse_inertia));  // stop, never reverse
  return (-m / wm) * w;
}

ContactLaw ContactLaw::from(const DemOptions& o) {
  ContactLaw law;
  law.normal = {o.normal,           o.restitution,      o.collision_time, o.st_crit,
                o.min_impact_speed, o.overlap_fraction, o.youngs_modulus, o.poisson_ratio};
  if (o.friction)
    law.tangential = TangentialPart{*o.friction, o.static_friction.value_or(*o.friction), o.poisson_ratio,
                                    o.tangential_stiffness};
  if (o.lubrication_viscosity)
    law.lubrication = LubricationPart{*o.lubrication_viscosity, o.lubrication_range, o.min_gap_fraction,
                                      o.lubrication_subtract_range};
  if (o.rolling_friction) law.rolling = RollingPart{*o.rolling_friction};
  return law;
}

Interactions::Interactions(const DemOptions& o)
    : law_(ContactLaw::from(o)),
      height_(o.height),
      gravity_magnitude_(norm(o.gravity)),
      fluid_density_(o.fluid_density) {}

void Interactions::adopt(const NeighbourList& list, const ParticleSet& p, const HistoryMap& old) {
  pairs_.assign(list.size(), ContactHistory{});
  if (old.empty()) return;
  for (std::size_t q = 0; q < list.size(); ++q) {
    const auto it = old.find(Key{p.id[list[q].first], p.id[list[q].second]});
    if (it != old.end()) pairs_[q] = it->second;
  }
}

Interactions::HistoryMap Interactions::live_pairs(const NeighbourList& list, const ParticleSet& p) const {
  HistoryMap live;
  for (std::size_t q = 0; q < list.size(); ++q)
    if (pairs_[q].active) live.emplace(Key{p.id[list[q].first], p.id[list[q].second]}, pairs_[q]);
  return live;
}

std::vector<ContactRecord> Interactions::records(const NeighbourList& list, const ParticleSet& p,
                                                 std::size_t owned) const {
  std::vector<ContactRecord> records;
  for (std::size_t q = 0; q < list.size(); ++q)
    if (const ContactHistory& c = pairs_[q]; c.active)
      records.push_back({p.id[list[q].first], p.id[list[q].second], c.normal, c.tangential, c.spring, c.dry});
  for (int w = 0; w < 2; ++w)
    for (std::size_t i = 0; i < owned; ++i)
      if (const ContactHistory& c = walls_[w][i]; c.active)
        records.push_back({p.id[i], -1 - w, c.normal, c.tangential, c.spring, c.dry});
  return records;
}

double Interactions::submerged_weight(const ParticleSet& p, std::size_t i) const {
  if (p.fixed[i]) return 0.0;
  const double r = p.radius[i];
  return std::abs(p.density[i] - fluid_density_) * (4.0 / 3.0 * kPi * r * r * r) * gravity_magnitude_;
}

double Interactions::impact_speed_floor(double density, double diameter) const {
  // Wet: the St_crit speed; dry: the floor that keeps an enduring contact's k_n finite.
  return law_.lubrication
             ? critical_impact_speed(law_.lubrication->viscosity, density, diameter, law_.normal.st_crit)
             : law_.normal.min_impact_speed;
}

ContactHistory* Interactions::find_or_start(ContactHistory& slot, bool start, double m_eff, double r_eff,
                                            double speed, double speed_floor, double load, double radius,
                                            double dt) {
  if (!slot.active) {
    if (!start) return nullptr;
    ContactHistory c;
    double duration = 0;
    c.normal = law_.normal.start(m_eff, r_eff, std::max(speed, speed_floor), load, radius, duration);
    // The explicit step's stability (velocity Verlet, omega dt < 2): the Hertz spring at its deepest overlap
    // has omega = 4.03/T (T its duration), the tangential spring with the rotation it drives
    // sqrt(3.5 k_t/m_eff) = 5.35/T_t; so dt < 0.50 T and 0.37 T_t, taken here with a margin (0.45, 0.35).
    // A floored k_n shortens T below T_c, which the scene's dt <= T_c/10 does not see.
    double limit = 0.45 * duration;
    if (law_.tangential) {
      // The tangential spring follows the normal one (Thornton's k_t/k_n = kappa in the linear equivalent
      // m_eff pi^2/T^2): its duration, which a floored k_n makes shorter than T_c. `collision-time` keeps T_c
      // there (the literal k_t = kappa m_eff pi^2/T_c^2; the rule before 2026-12-24).
      const double t_tangential = nominal_tangential_time(duration);
      c.tangential = law_.tangential->start(law_.normal.restitution, t_tangential, m_eff);
      limit = std::min(limit, 0.35 * t_tangential);
    }
    if (dt > limit) note_unstable(duration, dt, limit);
    c.active = true;
    // Wet scenes only: there the floor is the St_crit speed, so "above the floor" is "St above St_crit".
    c.dry = law_.lubrication.has_value() && speed > speed_floor;
    slot = c;
  }
  return &slot;
}

void Interactions::start_pair(const ParticleSet& p, ContactHistory& slot, std::size_t a, std::size_t b,
                              double approach_speed, double dt) {
  const double ra = p.radius[a], rb = p.radius[b];
  const double ma = p.mass(a), mb = p.mass(b);
  const double m_eff = p.fixed[a] ? mb : (p.fixed[b] ? ma : ma * mb / (ma + mb));
  // The floor's load and radius: the heavier submerged weight of the two, over the smaller radius (for
  // equal spheres: the sphere's weight and R, DESIGN.md §5; for unequal ones the stricter bound).
  const double load = std::max(submerged_weight(p, a), submerged_weight(p, b)), radius = std::min(ra, rb);
  const double floor = impact_speed_floor(std::max(p.density[a], p.density[b]), 2 * std::min(ra, rb));
  find_or_start(slot, true, m_eff, ra * rb / (ra + rb), approach_speed, floor, load, radius, dt);
}

double Interactions::nominal_tangential_time(double duration) const {
  const bool nominal = law_.tangential && law_.tangential->stiffness == TangentialStiffness::kCollisionTime &&
                       law_.normal.law == NormalLaw::kAdaptive;
  return nominal ? law_.normal.collision_time : duration;
}

void Interactions::note_unstable(double duration, double dt, double limit) {
  if (!pending_error_.empty()) return;
  char what[240];
  std::snprintf(what, sizeof what,
                "%s%.3g s for a contact of duration %.3g s (k_n at the submerged-weight floor, shorter than "
                "dem.collision_time_s; or raise dem.overlap_fraction); the step was %.3g s",
                kUnstableStep, limit, duration, dt);
  pending_error_ = what;
}

void Interactions::note_coincident(std::int64_t a, std::int64_t b) {
  if (pending_error_.empty())
    pending_error_ = "particles " + std::to_string(a) + " and " + std::to_string(b) + " coincide";
}

void Interactions::record_force(const ContactForce& f) {
  forces_.push_back(f);
}

void Interactions::evaluate(ParticleSet& p, std::size_t owned, const NeighbourList& list,
                            const PeriodicBox& box, double dt) {
  if (record_) forces_.clear();
  if (law_.rolling) {
    rolling_.clear();
    contact_count_.assign(p.size(), 0);
  }
  // One instantiation per combination of the parts present: each optional part's presence becomes a
  // compile-time flag.
  const auto present = [](bool on, auto&& next) { on ? next(std::true_type{}) : next(std::false_type{}); };
  present(law_.lubrication.has_value(), [&](auto lubrication) {
    present(law_.tangential.has_value(), [&](auto friction) {
      present(law_.rolling.has_value(), [&](auto rolling) {
        pair_forces<decltype(lubrication)::value, decltype(friction)::value, decltype(rolling)::value>(
            p, owned, list, box, dt);
      });
    });
  });
  const double near = range();
  for (std::size_t i = 0; i < owned; ++i) {
    if (p.fixed[i]) continue;
    for (int w = 0; w < 2; ++w) {
      const bool close = w == 0 ? p.x[i].y - p.radius[i] <= near : p.x[i].y + p.radius[i] >= height_ - near;
      if (!close)
        release(walls_[w][i]);
      else
        law_.rolling ? wall_force<true>(p, i, w, dt) : wall_force<false>(p, i, w, dt);
    }
  }
  if (law_.rolling) apply_rolling(p, dt);
}

void Interactions::apply_rolling(ParticleSet& p, double dt) const {
  // Each side's limit shares the stop among its own contacts: with one limit per contact, a sphere at rest
  // on k contacts would have its rolling stopped k times over in a step (on three fixed spheres of a bed,
  // omega -> -1.5 omega, the chatter the limit is there to prevent). An owned sphere's contacts are all
  // computed on its rank, so its count, and so its torque, does not depend on the decomposition.
  const RollingPart& rolling = *law_.rolling;
  for (const RollingContact& c : rolling_) {
    const bool wall = c.b == kWall;
    const Vec3 relative = wall ? p.omega[c.a] : p.omega[c.a] - p.omega[c.b];
    const double inverse_inertia =
        (p.fixed[c.a] ? 0.0 : 1.0 / p.inertia(c.a)) + (wall || p.fixed[c.b] ? 0.0 : 1.0 / p.inertia(c.b));
    p.t_contact[c.a] +=
        rolling.torque(c.r_eff, c.normal_force, c.n, relative, inverse_inertia * contact_count_[c.a], dt);
    if (!wall)
      p.t_contact[c.b] -=
          rolling.torque(c.r_eff, c.normal_force, c.n, relative, inverse_inertia * contact_count_[c.b], dt);
  }
}

// The pair loop, compiled once per combination of the optional parts (no per-pair tests of the options).
template <bool kLubrication, bool kFriction, bool kRolling>
void Interactions::pair_forces(ParticleSet& p, std::size_t owned, const NeighbourList& list,
                               const PeriodicBox& box, double dt) {
  const LubricationPart lubrication = kLubrication ? *law_.lubrication : LubricationPart{};
  const TangentialPart tangential = kFriction ? *law_.tangential : TangentialPart{};
  const Vec3* x = p.x.data();
  const Vec3* u = p.u.data();
  const Vec3* om = p.omega.data();
  const double* radius = p.radius.data();
  Vec3* fnorm = p.f_normal.data();
  Vec3* ftan = p.f_tangential.data();
  Vec3* flub = p.f_lubrication.data();
  Vec3* torque = p.t_contact.data();
  const std::size_t pairs = list.size();
  const NeighbourList::Pair* listed = list.pairs().data();
  ContactHistory* slots = pairs_.data();
  for (std::size_t q = 0; q < pairs; ++q) {
    const std::size_t a = listed[q].first, b = listed[q].second;
    const Vec3 d = box.minimum_image(x[b] - x[a]);
    const double ra = radius[a], rb = radius[b], touch = ra + rb;
    const double dist2 = dot(d, d);
    ContactHistory& slot = slots[q];
    // Most listed pairs are apart (the list reaches a skin beyond contact, and beyond the film's range):
    // they have no force and need no square root. Without lubrication: not touching. With it: beyond the
    // range, where lubrication_force is zero (gap > range); the margin 1e-12 keeps the pairs whose
    // rounded gap may still read <= range on the exact path, so the forces are the same bit for bit.
    const double reach = touch + lubrication.range;
    if (kLubrication ? dist2 > reach * reach * (1.0 + 1e-12) : dist2 >= touch * touch) {
      release(slot);
      continue;
    }
    const double dist = std::sqrt(dist2);
    if (!(dist > 0)) {  // reported on every rank at the next reduction (Dem::update() or its advance())
      note_coincident(p.id[a], p.id[b]);
      continue;
    }
    const Vec3 n = (1.0 / dist) * d;
    const double overlap = touch - dist;
    // g = u_a - u_b + omega_a x (R_a n) + omega_b x (R_b n), one cross product.
    const Vec3 g = (u[a] - u[b]) + cross(ra * om[a] + rb * om[b], n);
    const double gn = dot(g, n);  // > 0: approaching
    Vec3 fl{};
    if (kLubrication) {
      fl = lubrication.force(ra * rb / touch, -overlap, std::min(ra, rb), gn * n);
      flub[a] += fl;
      flub[b] -= fl;
    }
    const bool record = record_ && a < owned;
    if (overlap <= 0 || (!slot.active && !(gn > 0))) {
      if (overlap <= 0) release(slot);  // the contact (if any) has ended; a touching, receding pair waits
      if (record && (fl.x != 0 || fl.y != 0 || fl.z != 0))
        record_force({p.id[a], p.id[b], d, Vec3{}, Vec3{}, fl});
      continue;
    }
    if (!slot.active) start_pair(p, slot, a, b, gn, dt);  // a contact starts only while approaching
    // Along n: fn = -(k delta^3/2 + d g_n) n, so |fn| needs no square root.
    const double fn_along = slot.normal.stiffness * overlap * std::sqrt(overlap) + slot.normal.damping * gn;
    const Vec3 fn = -fn_along * n;
    fnorm[a] += fn;
    fnorm[b] -= fn;
    Vec3 ft{};
    if (kFriction) {
      ft = tangential.force(slot.spring, slot.tangential, fn_along, n, g - gn * n, dt);
      ftan[a] += ft;
      ftan[b] -= ft;
      const Vec3 nxf = cross(n, ft);  // R n x F_t on both spheres
      torque[a] += ra * nxf;
      torque[b] += rb * nxf;
    }
    if (kRolling) {  // applied once every contact is counted (apply_rolling)
      rolling_.push_back(
          {static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b), ra * rb / touch, fn_along, n});
      ++contact_count_[a];
      ++contact_count_[b];
    }
    if (record) record_force({p.id[a], p.id[b], d, fn, ft, fl});
  }
}

template <bool kRolling>
void Interactions::wall_force(ParticleSet& p, std::size_t a, int wall, double dt) {
  const double r = p.radius[a], y = p.x[a].y;
  const Vec3 n = wall == 0 ? Vec3{0, -1, 0} : Vec3{0, 1, 0};
  const double overlap = wall == 0 ? r - y : y + r - height_;
  const Vec3 g = p.u[a] + cross(p.omega[a], r * n);
  const double gn = dot(g, n);
  const Vec3 g_n = gn * n, g_t = g - g_n;
  const double m = p.mass(a);
  Vec3 fl{}, fn{}, ft{};
  if (law_.lubrication) {
    fl = law_.lubrication->force(r, -overlap, r, g_n);
    p.f_lubrication[a] += fl;
  }
  if (overlap <= 0) {
    release(walls_[wall][a]);
  } else {
    const double floor = impact_speed_floor(p.density[a], 2 * r);
    if (ContactHistory* found =
            find_or_start(walls_[wall][a], gn > 0, m, r, gn, floor, submerged_weight(p, a), r, dt)) {
      ContactHistory& c = *found;
      fn = normal_force(c.normal, overlap, n, g_n);
      p.f_normal[a] += fn;
      if (law_.tangential) {
        ft = law_.tangential->force(c.spring, c.tangential, norm(fn), n, g_t, dt);
        p.f_tangential[a] += ft;
        p.t_contact[a] += cross(r * n, ft);
      }
      if (kRolling) {
        rolling_.push_back({static_cast<std::uint32_t>(a), kWall, r, norm(fn), n});
        ++contact_count_[a];
      }
    }
  }
  if (record_ && (overlap > 0 || fl.x != 0 || fl.y != 0 || fl.z != 0)) {
    const Vec3 branch = wall == 0 ? Vec3{0, -y, 0} : Vec3{0, height_ - y, 0};
    forces_.push_back({p.id[a], -1 - wall, branch, fn, ft, fl});
  }
}

void Interactions::dry_collisions(const NeighbourList& list, std::size_t owned,
                                  std::vector<unsigned char>& flags) const {
  flags.assign(owned, 0);
  for (std::size_t q = 0; q < list.size(); ++q)
    if (const ContactHistory& c = pairs_[q]; c.active && c.dry)
      for (const std::uint32_t end : {list[q].first, list[q].second})
        if (end < owned) flags[end] = 1;
  for (const auto& walls : walls_)
    for (std::size_t i = 0; i < owned; ++i)
      if (walls[i].active && walls[i].dry) flags[i] = 1;
}

long long Interactions::twice_contacts(const NeighbourList& list, std::size_t owned) const {
  long long twice = 0;
  for (std::size_t q = 0; q < list.size(); ++q)
    if (pairs_[q].active) twice += (list[q].first < owned && list[q].second < owned) ? 2 : 1;
  for (const auto& w : walls_)
    for (std::size_t i = 0; i < owned; ++i) twice += w[i].active ? 2 : 0;
  return twice;
}

}  // namespace rheobed::dns
