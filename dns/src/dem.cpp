#include "rheobed/dns/dem.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace rheobed::dns {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

void ParticleSet::add(std::int64_t pid, Vec3 pos, double r, double rho, bool is_fixed, Vec3 vel) {
  if (!(r > 0 && rho > 0))
    throw std::invalid_argument("particle " + std::to_string(pid) + ": radius and density must be > 0");
  id.push_back(pid);
  fixed.push_back(is_fixed ? 1 : 0);
  radius.push_back(r);
  density.push_back(rho);
  x.push_back(pos);
  u.push_back(is_fixed ? Vec3{} : vel);
  omega.push_back({});
  for (auto* f : {&f_normal, &f_tangential, &f_lubrication, &f_hydro, &f_gravity, &t_contact, &t_hydro})
    f->push_back({});
}

double ParticleSet::mass(std::size_t i) const {
  return density[i] * 4.0 / 3.0 * kPi * radius[i] * radius[i] * radius[i];
}
double ParticleSet::inertia(std::size_t i) const {
  return 0.4 * mass(i) * radius[i] * radius[i];
}

void Dem::init() {
  if (!(o_.length_x > 0 && o_.height > 0 && o_.length_z > 0))
    throw std::invalid_argument("dem: domain lengths must be > 0");
  if (!(o_.restitution > 0 && o_.restitution <= 1))
    throw std::invalid_argument("dem: restitution must lie in (0, 1]");
  double r_max = 0;
  for (double r : p_.radius) r_max = std::max(r_max, r);
  if (o_.skin <= 0) o_.skin = 0.1 * r_max;
  reach_ = 2 * r_max + o_.skin + (o_.lubrication_viscosity ? o_.lubrication_range : 0.0);
  for (auto& w : wall_contacts_) w.assign(p_.size(), Contact{});
  check_inside();
}

Dem::Dem(const DemState& state, const DemOptions& options) : p_(state.particles), o_(options) {
  init();
  restore(state);
}

Dem::Dem(ParticleSet particles, const DemOptions& options) : p_(std::move(particles)), o_(options) {
  init();
  build_neighbours();
  for (const auto& [a, b] : pairs_) {  // initially overlapping particles are refused, naming them
    const double gap = norm(minimum_image(p_.x[b] - p_.x[a])) - p_.radius[a] - p_.radius[b];
    // Resting contacts of a settled bed overlap by at most ~1e-3 R (the stiffness floor): those load fine;
    // deeper overlaps are not a physical start.
    if (gap < -1e-2 * std::min(p_.radius[a], p_.radius[b]))
      throw std::invalid_argument("particles " + std::to_string(p_.id[a]) + " and " +
                                  std::to_string(p_.id[b]) + " overlap by " + std::to_string(-gap) +
                                  " m at the start");
  }
  compute_forces(0.0);
}

void Dem::check_inside() const {
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (!(p_.x[i].y >= 0 && p_.x[i].y <= o_.height) || !std::isfinite(p_.x[i].x) || !std::isfinite(p_.x[i].z))
      throw std::runtime_error("particle " + std::to_string(p_.id[i]) +
                               " left the domain through a wall (y = " + std::to_string(p_.x[i].y) + " m)");
}

Vec3 Dem::minimum_image(Vec3 d) const {
  // Positions are wrapped into [0, L) every step, so one period at most (std::round was a libm call in
  // the hottest loop).
  if (d.x > 0.5 * o_.length_x)
    d.x -= o_.length_x;
  else if (d.x < -0.5 * o_.length_x)
    d.x += o_.length_x;
  if (d.z > 0.5 * o_.length_z)
    d.z -= o_.length_z;
  else if (d.z < -0.5 * o_.length_z)
    d.z += o_.length_z;
  return d;
}

void Dem::build_neighbours() {
  // The live pair contacts by key, to move them onto the new list.
  std::unordered_map<Key, Contact, KeyHash> old;
  for (std::size_t q = 0; q < pairs_.size(); ++q)
    if (pair_contacts_[q].active)
      old.emplace(std::minmax(p_.id[pairs_[q].first], p_.id[pairs_[q].second]), pair_contacts_[q]);
  pairs_.clear();
  const std::size_t n = p_.size();
  const int nx = std::max(1, static_cast<int>(o_.length_x / reach_));
  const int ny = std::max(1, static_cast<int>(o_.height / reach_));
  const int nz = std::max(1, static_cast<int>(o_.length_z / reach_));
  auto close = [&](std::size_t a, std::size_t b) {
    if (p_.fixed[a] && p_.fixed[b]) return false;
    const double cut =
        p_.radius[a] + p_.radius[b] + o_.skin + (o_.lubrication_viscosity ? o_.lubrication_range : 0.0);
    const Vec3 d = minimum_image(p_.x[b] - p_.x[a]);
    return dot(d, d) < cut * cut;
  };
  if (nx < 3 || ny < 3 || nz < 3) {  // too few cells for a periodic 27-cell stencil: all pairs
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b)
        if (close(a, b)) pairs_.emplace_back(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b));
  } else {  // linked cells, O(N)
    std::vector<std::vector<std::uint32_t>> cells(static_cast<std::size_t>(nx) * ny * nz);
    auto cell_of = [&](Vec3 x, int& i, int& j, int& k) {
      const double fx = x.x / o_.length_x - std::floor(x.x / o_.length_x),
                   fz = x.z / o_.length_z - std::floor(x.z / o_.length_z);
      i = std::min(nx - 1, static_cast<int>(fx * nx));
      j = std::clamp(static_cast<int>(x.y / o_.height * ny), 0, ny - 1);
      k = std::min(nz - 1, static_cast<int>(fz * nz));
    };
    for (std::size_t a = 0; a < n; ++a) {
      int i, j, k;
      cell_of(p_.x[a], i, j, k);
      cells[(static_cast<std::size_t>(k) * ny + j) * nx + i].push_back(static_cast<std::uint32_t>(a));
    }
    for (std::size_t a = 0; a < n; ++a) {
      int i, j, k;
      cell_of(p_.x[a], i, j, k);
      for (int dk = -1; dk <= 1; ++dk)
        for (int dj = -1; dj <= 1; ++dj) {
          const int jj = j + dj;
          if (jj < 0 || jj >= ny) continue;
          for (int di = -1; di <= 1; ++di) {
            const int ii = (i + di + nx) % nx, kk = (k + dk + nz) % nz;
            for (std::uint32_t b : cells[(static_cast<std::size_t>(kk) * ny + jj) * nx + ii])
              if (b > a && close(a, b)) pairs_.emplace_back(static_cast<std::uint32_t>(a), b);
          }
        }
    }
  }
  x_at_build_ = p_.x;
  pair_contacts_.assign(pairs_.size(), Contact{});
  if (!old.empty())
    for (std::size_t q = 0; q < pairs_.size(); ++q) {
      const auto it = old.find(std::minmax(p_.id[pairs_[q].first], p_.id[pairs_[q].second]));
      if (it != old.end()) pair_contacts_[q] = it->second;
    }
  // A contact whose pair left the list had no overlap (the list reaches beyond contact): it has ended.
  std::size_t live = 0;
  for (const auto& c : pair_contacts_) live += c.active;
  for (const auto& w : wall_contacts_)
    for (const auto& c : w) live += c.active;
  live_contacts_ = live;
}

Dem::Contact Dem::make_contact(double m_eff, double r_eff, double approach_speed, double load) const {
  Contact c;
  const double tc = o_.collision_time;
  if (o_.normal == NormalLaw::kMaterialHertz) {
    const double k = hertz_stiffness(o_.youngs_modulus, o_.poisson_ratio, r_eff);
    const double t_hertz = hertz_contact_time(k, m_eff, approach_speed);
    c.normal = {k, adaptive_normal_coefficients(o_.restitution, t_hertz, m_eff, approach_speed).damping};
    c.tangential = tangential_coefficients(o_.restitution, t_hertz, m_eff, o_.poisson_ratio);
  } else {
    c.normal = adaptive_normal_coefficients(o_.restitution, tc, m_eff, approach_speed);
    c.normal.stiffness = std::max(c.normal.stiffness, minimum_stiffness(load, r_eff, o_.overlap_fraction));
    c.tangential = tangential_coefficients(o_.restitution, tc, m_eff, o_.poisson_ratio);
  }
  return c;
}

void Dem::pair_force(std::size_t q, double dt) {
  const std::size_t a = pairs_[q].first, b = pairs_[q].second;
  const Vec3 d = minimum_image(p_.x[b] - p_.x[a]);
  const double ra = p_.radius[a], rb = p_.radius[b];
  const double dist2 = dot(d, d);
  // Most listed pairs are apart (the list reaches a skin beyond contact): without lubrication they need
  // no square root.
  if (!o_.lubrication_viscosity && dist2 >= (ra + rb) * (ra + rb)) {
    release(pair_contacts_[q]);
    return;
  }
  const double dist = std::sqrt(dist2);
  if (!(dist > 0))
    throw std::runtime_error("particles " + std::to_string(p_.id[a]) + " and " + std::to_string(p_.id[b]) +
                             " coincide");
  const Vec3 n = (1.0 / dist) * d;
  const double overlap = ra + rb - dist;
  const Vec3 g = p_.u[a] - p_.u[b] + cross(p_.omega[a], ra * n) + cross(p_.omega[b], rb * n);
  const double gn = dot(g, n);  // > 0: approaching
  const Vec3 g_n = gn * n, g_t = g - g_n;
  const double r_eff = ra * rb / (ra + rb);
  if (o_.lubrication_viscosity) {
    const Vec3 fl = lubrication_force(*o_.lubrication_viscosity, r_eff, -overlap,
                                      o_.min_gap_fraction * std::min(ra, rb), o_.lubrication_range, g_n);
    p_.f_lubrication[a] += fl;
    p_.f_lubrication[b] -= fl;
  }
  if (overlap <= 0) {
    release(pair_contacts_[q]);  // the contact (if any) has ended
    return;
  }
  Contact& slot = pair_contacts_[q];
  if (!slot.active) {  // a contact starts only while approaching
    if (!(gn > 0)) return;
    const double ma = p_.mass(a), mb = p_.mass(b);
    const double m_eff = p_.fixed[a] ? mb : (p_.fixed[b] ? ma : ma * mb / (ma + mb));
    const double weight = std::max(p_.fixed[a] ? 0.0 : ma, p_.fixed[b] ? 0.0 : mb) * norm(o_.gravity);
    const double floor =
        o_.lubrication_viscosity
            ? critical_impact_speed(*o_.lubrication_viscosity, std::max(p_.density[a], p_.density[b]),
                                    2 * std::min(ra, rb), o_.st_crit)
            : o_.min_impact_speed;
    find_or_start(slot, true, m_eff, r_eff, std::max(gn, floor), weight);
  }
  const Contact& c = slot;
  // Along n: fn = -(k delta^3/2 + d g_n) n, so |fn| needs no square root.
  const double fn_along = c.normal.stiffness * overlap * std::sqrt(overlap) + c.normal.damping * gn;
  const Vec3 fn = -fn_along * n;
  p_.f_normal[a] += fn;
  p_.f_normal[b] -= fn;
  if (o_.friction) {
    const Vec3 ft = tangential_force(slot.spring, c.tangential, *o_.friction, std::abs(fn_along), n, g_t, dt);
    p_.f_tangential[a] += ft;
    p_.f_tangential[b] -= ft;
    p_.t_contact[a] += cross(ra * n, ft);
    p_.t_contact[b] += cross(rb * n, ft);
  }
}

void Dem::wall_force(std::size_t a, int wall, double dt) {
  const double r = p_.radius[a], y = p_.x[a].y;
  const Vec3 n = wall == 0 ? Vec3{0, -1, 0} : Vec3{0, 1, 0};
  const double overlap = wall == 0 ? r - y : y + r - o_.height;
  const Vec3 g = p_.u[a] + cross(p_.omega[a], r * n);
  const double gn = dot(g, n);
  const Vec3 g_n = gn * n, g_t = g - g_n;
  const double m = p_.mass(a);
  if (o_.lubrication_viscosity)
    p_.f_lubrication[a] += lubrication_force(*o_.lubrication_viscosity, r, -overlap, o_.min_gap_fraction * r,
                                             o_.lubrication_range, g_n);
  if (overlap <= 0) {
    release(wall_contacts_[wall][a]);
    return;
  }
  const double floor = o_.lubrication_viscosity ? critical_impact_speed(*o_.lubrication_viscosity,
                                                                        p_.density[a], 2 * r, o_.st_crit)
                                                : o_.min_impact_speed;
  Contact* found =
      find_or_start(wall_contacts_[wall][a], gn > 0, m, r, std::max(gn, floor), m * norm(o_.gravity));
  if (!found) return;
  Contact& c = *found;
  const Vec3 fn = normal_force(c.normal, overlap, n, g_n);
  p_.f_normal[a] += fn;
  if (o_.friction) {
    const Vec3 ft = tangential_force(c.spring, c.tangential, *o_.friction, norm(fn), n, g_t, dt);
    p_.f_tangential[a] += ft;
    p_.t_contact[a] += cross(r * n, ft);
  }
}

Dem::Contact* Dem::find_or_start(Contact& slot, bool start, double m_eff, double r_eff, double speed,
                                 double load) {
  if (!slot.active) {
    if (!start) return nullptr;
    slot = make_contact(m_eff, r_eff, speed, load);
    slot.active = true;
    ++live_contacts_;
  }
  return &slot;
}

void Dem::release(Contact& slot) {
  if (!slot.active) return;
  slot.active = false;
  --live_contacts_;
}

void Dem::compute_forces(double dt) {
  const std::size_t n = p_.size();
  for (std::size_t i = 0; i < n; ++i) {
    p_.f_normal[i] = p_.f_tangential[i] = p_.f_lubrication[i] = p_.t_contact[i] = {};
    const double volume = 4.0 / 3.0 * kPi * p_.radius[i] * p_.radius[i] * p_.radius[i];
    p_.f_gravity[i] = p_.fixed[i] ? Vec3{} : ((p_.density[i] - o_.fluid_density) * volume) * o_.gravity;
  }
  double moved = 0;
  for (std::size_t i = 0; i < n; ++i) moved = std::max(moved, norm(minimum_image(p_.x[i] - x_at_build_[i])));
  if (2 * moved > o_.skin) build_neighbours();
  ++evaluation_;
  for (std::size_t q = 0; q < pairs_.size(); ++q) pair_force(q, dt);
  const double near = (o_.lubrication_viscosity ? o_.lubrication_range : 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    if (p_.fixed[i]) continue;
    if (p_.x[i].y - p_.radius[i] <= near)
      wall_force(i, 0, dt);
    else
      release(wall_contacts_[0][i]);
    if (p_.x[i].y + p_.radius[i] >= o_.height - near)
      wall_force(i, 1, dt);
    else
      release(wall_contacts_[1][i]);
  }
}

void Dem::step(double dt) {
  const std::size_t n = p_.size();
  auto accelerate = [&](double h) {
    for (std::size_t i = 0; i < n; ++i) {
      if (p_.fixed[i]) continue;
      const double m = p_.mass(i), I = p_.inertia(i);
      const Vec3 f =
          p_.f_normal[i] + p_.f_tangential[i] + p_.f_lubrication[i] + p_.f_hydro[i] + p_.f_gravity[i];
      p_.u[i] += (h / m) * f;
      p_.omega[i] += (h / I) * (p_.t_contact[i] + p_.t_hydro[i]);
    }
  };
  accelerate(0.5 * dt);  // half kick
  for (std::size_t i = 0; i < n; ++i) {
    if (p_.fixed[i]) continue;
    p_.x[i] += dt * p_.u[i];
    // Back into [0, L): a step moves a sphere by far less than a period (std::floor was a libm call).
    if (p_.x[i].x >= o_.length_x)
      p_.x[i].x -= o_.length_x;
    else if (p_.x[i].x < 0)
      p_.x[i].x += o_.length_x;
    if (p_.x[i].z >= o_.length_z)
      p_.x[i].z -= o_.length_z;
    else if (p_.x[i].z < 0)
      p_.x[i].z += o_.length_z;
  }
  check_inside();
  compute_forces(dt);    // velocity-dependent parts at the half-step velocity
  accelerate(0.5 * dt);  // second half kick
}

DemState Dem::state() const {
  DemState s;
  s.particles = p_;
  s.x_at_build = x_at_build_;
  s.evaluation = evaluation_;
  for (std::size_t q = 0; q < pairs_.size(); ++q)
    if (const Contact& c = pair_contacts_[q]; c.active) {
      const auto key = std::minmax(p_.id[pairs_[q].first], p_.id[pairs_[q].second]);
      s.contacts.push_back({key.first, key.second, c.normal, c.tangential, c.spring});
    }
  for (int w = 0; w < 2; ++w)
    for (std::size_t i = 0; i < p_.size(); ++i)
      if (const Contact& c = wall_contacts_[w][i]; c.active)
        s.contacts.push_back({p_.id[i], -1 - w, c.normal, c.tangential, c.spring});
  std::sort(s.contacts.begin(), s.contacts.end(), [](const ContactRecord& a, const ContactRecord& b) {
    return a.first != b.first ? a.first < b.first : a.second < b.second;
  });
  return s;
}

void Dem::restore(const DemState& s) {
  if (s.particles.size() != p_.size() || s.x_at_build.size() != p_.size())
    throw std::invalid_argument("dem: the checkpoint holds " + std::to_string(s.particles.size()) +
                                " particles, the scene " + std::to_string(p_.size()));
  // The Verlet list from the positions it was built from, in the same order as before the save.
  p_ = s.particles;
  pairs_.clear();
  pair_contacts_.clear();
  for (auto& w : wall_contacts_) w.assign(p_.size(), Contact{});
  p_.x = s.x_at_build;
  build_neighbours();
  p_.x = s.particles.x;
  x_at_build_ = s.x_at_build;
  evaluation_ = s.evaluation;
  std::unordered_map<Key, const ContactRecord*, KeyHash> records;
  for (const auto& r : s.contacts) records.emplace(Key{r.first, r.second}, &r);
  auto load = [&](Contact& slot, const Key& key) {
    const auto it = records.find(key);
    if (it == records.end()) return;
    slot.normal = it->second->normal;
    slot.tangential = it->second->tangential;
    slot.spring = it->second->spring;
    slot.active = true;
  };
  for (std::size_t q = 0; q < pairs_.size(); ++q)
    load(pair_contacts_[q], std::minmax(p_.id[pairs_[q].first], p_.id[pairs_[q].second]));
  std::unordered_map<std::int64_t, std::size_t> index;
  for (std::size_t i = 0; i < p_.size(); ++i) index.emplace(p_.id[i], i);
  for (const auto& r : s.contacts)
    if (r.second < 0) {
      const auto it = index.find(r.first);
      if (it != index.end()) load(wall_contacts_[-1 - r.second][it->second], Key{r.first, r.second});
    }
  std::size_t live = 0;
  for (const auto& c : pair_contacts_) live += c.active;
  for (const auto& w : wall_contacts_)
    for (const auto& c : w) live += c.active;
  live_contacts_ = live;
}

DemEnergy Dem::energy() const {
  DemEnergy e;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (p_.fixed[i]) continue;
    e.kinetic +=
        0.5 * p_.mass(i) * dot(p_.u[i], p_.u[i]) + 0.5 * p_.inertia(i) * dot(p_.omega[i], p_.omega[i]);
    const double m_sub =
        (p_.density[i] - o_.fluid_density) * 4.0 / 3.0 * kPi * p_.radius[i] * p_.radius[i] * p_.radius[i];
    e.potential -= m_sub * dot(o_.gravity, p_.x[i]);
  }
  return e;
}

}  // namespace rheobed::dns
