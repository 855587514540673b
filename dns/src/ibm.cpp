#include "rheobed/dns/ibm.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "rheobed/base/constants.hpp"
#include "rheobed/base/error.hpp"

namespace rheobed::dns {
namespace {
using base::kPi;

// Where point index i along `axis` lives for component c: the unknown it reads, and the value rule
// v = sign u[index] + offset. `unknown` is false for mirror points and wall faces (spreading skips them);
// a wall face of the normal component has sign 0 (its value is the wall's, zero).
struct Mapped {
  int index;
  double sign, offset;
  bool unknown;
};

Mapped map_index(const Domain& d, int i, int axis, int c) {
  const int n = d.cells[axis];
  if (!d.wall(axis)) {  // wrapped; the two integer divisions only where a point is beyond a face (rare)
    const int w = i >= 0 && i < n ? i : ((i % n) + n) % n;
    return {w, 1.0, 0.0, true};
  }
  if (axis == c) {  // normal component: faces 0 .. n, unknowns 1 .. n-1, odd about the walls
    if (i == 0 || i == n) return {0, 0.0, 0.0, false};
    if (i < 0) return {-i, -1.0, 0.0, false};
    if (i > n) return {2 * n - i, -1.0, 0.0, false};
    return {i, 1.0, 0.0, true};
  }
  // Tangential: cells 0 .. n-1, mirrored about the wall value (only the y walls move).
  const double lo = axis == 1 ? d.lower_wall_velocity[c] : 0.0;
  const double hi = axis == 1 ? d.upper_wall_velocity[c] : 0.0;
  if (i < 0) return {-1 - i, -1.0, 2.0 * lo, false};
  if (i >= n) return {2 * n - 1 - i, -1.0, 2.0 * hi, false};
  return {i, 1.0, 0.0, true};
}

}  // namespace

MarkerShell sphere_markers(double radius, double spacing, double retraction) {
  MarkerShell s;
  s.radius = radius - retraction * spacing;
  if (!(s.radius > 0 && spacing > 0))
    throw std::invalid_argument("sphere_markers: the retracted radius and the spacing must be > 0");
  const double shell = kPi * spacing / 3.0 * (12.0 * s.radius * s.radius + spacing * spacing);
  const auto n = static_cast<std::size_t>(std::max(1.0, std::round(shell / (spacing * spacing * spacing))));
  s.volume = shell / static_cast<double>(n);
  // Fibonacci lattice: equal-area bands in the polar coordinate, the azimuth advancing by the golden angle.
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  s.directions.reserve(n);
  for (std::size_t l = 0; l < n; ++l) {
    const double y = 1.0 - (2.0 * static_cast<double>(l) + 1.0) / static_cast<double>(n);
    const double r = std::sqrt(std::max(0.0, 1.0 - y * y));
    const double a = golden * static_cast<double>(l);
    s.directions.push_back({r * std::cos(a), y, r * std::sin(a)});
  }
  return s;
}

ImmersedBoundary::ImmersedBoundary(const Domain& domain, const Slab& slab, const IbmOptions& options)
    : domain_(domain), options_(options), slab_(slab), split_(slab.ranks > 1) {
  if (split_ && domain.wall(2))
    throw base::InputError("immersed boundaries", "domain.boundaries", "a periodic z across MPI slabs");
  if (options.forcing_iterations < 1 || options.forcing_iterations > 10)
    throw base::InputError("immersed boundaries", "ibm.forcing_iterations", "an integer in [1, 10]");
  if (!(options.retraction >= 0 && options.retraction < 1))
    throw base::InputError("immersed boundaries", "ibm.retraction_cells", "a number in [0, 1)");
  for (int a = 0; a < 3; ++a)
    if (domain.cells[a] < 4)
      throw base::InputError("immersed boundaries", "domain.cells", "at least 4 cells per axis");
  // The stencils hold 32-bit storage offsets: a rank's field (ghosts included) must index within them.
  if (static_cast<double>(domain.cells[0] + 2) * (domain.cells[1] + 2) * (slab.nz + 2) >
      static_cast<double>(std::numeric_limits<std::int32_t>::max()))
    throw base::InputError("immersed boundaries", "domain.cells",
                           "at most 2^31 values per rank's field (more ranks along z)");
}

const MarkerShell& ImmersedBoundary::shell(double radius) {
  for (const MarkerShell& s : shells_)
    if (s.radius == radius - options_.retraction * domain_.spacing) return s;
  shells_.push_back(sphere_markers(radius, domain_.spacing, options_.retraction));
  return shells_.back();
}

void ImmersedBoundary::place(const std::vector<ImmersedBody>& bodies,
                             const std::vector<std::pair<std::uint32_t, std::uint32_t>>& close,
                             double wall_gap) {
  bodies_ = bodies;
  excluded_ = 0;
  // The partners of each body (few: a sphere touches ~6 others in a bed).
  std::vector<std::vector<std::uint32_t>> partners(close.empty() ? 0 : bodies.size());
  for (const auto& [a, b] : close) {
    if (a >= bodies.size() || b >= bodies.size())
      throw std::invalid_argument("immersed boundaries: a close pair names a body that is not placed");
    partners[a].push_back(b);
    partners[b].push_back(a);
  }
  const double reach = 1.5 * domain_.spacing;
  auto minimum_image = [&](Vec3 r) {
    for (int a = 0; a < 3; ++a)
      if (!domain_.wall(a)) {
        double& q = a == 0 ? r.x : (a == 1 ? r.y : r.z);
        q -= domain_.length(a) * std::round(q / domain_.length(a));
      }
    return r;
  };
  marker_x_.clear();
  marker_volume_.clear();
  marker_body_.clear();
  stencils_.clear();
  rules_.clear();
  for (auto& o : owned_) o.clear();
  const int nz_global = domain_.cells[2];
  impulse_.resize(bodies.size());
  angular_impulse_.resize(bodies.size());
  moment_impulse_.resize(bodies.size());
  moment_yy_impulse_.resize(bodies.size());
  const double l = domain_.spacing;
  // Storage strides of a Field of this slab's shape (one ghost layer: index (i + 1) + (j + 1) s_y + ...).
  const std::ptrdiff_t stride[3] = {
      1, domain_.cells[0] + 2, static_cast<std::ptrdiff_t>(domain_.cells[0] + 2) * (domain_.cells[1] + 2)};
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    for (int a = 0; a < 3; ++a) {  // a body beyond a wall (or not finite) has no stencil on this grid
      const double x = bodies[b].x[a];
      if (!std::isfinite(x) || (domain_.wall(a) && (x < 0 || x > domain_.length(a))))
        throw std::runtime_error("immersed boundaries: body " + std::to_string(b) +
                                 " left the domain (its centre is beyond a wall or not finite)");
    }
    if (split_) {  // a body whose stencils cannot reach this slab (periodic z) has no markers here
      const double l0 = slab_.z_begin * domain_.spacing, l1 = (slab_.z_begin + slab_.nz) * domain_.spacing;
      const double Lz = domain_.length(2), reach_z = bodies[b].radius + 2.5 * domain_.spacing;
      double z = bodies[b].x.z - Lz * std::floor(bodies[b].x.z / Lz);
      bool near_slab = false;
      for (double shift : {-Lz, 0.0, Lz})
        near_slab = near_slab || (z + shift + reach_z > l0 && z + shift - reach_z < l1);
      if (!near_slab) continue;
    }
    const MarkerShell& sh = shell(bodies[b].radius);
    // Each partner's centre from this body's (minimum image), once: a marker at R d from the centre is
    // then at R d - offset from the partner's, which rules out most markers (the far side) with a dot
    // product. The margin (1e-6 lambda) is far beyond the two expressions' round-off, so the markers it
    // does not rule out are decided by the exact test as before: the same markers, bit for bit. (The offset
    // is to the partner's copy nearest this body's centre, the exact test's to the copy nearest the marker:
    // they are one copy while every periodic length exceeds 2 (R_b + R_q) + 3.5 lambda; the reduced bed's
    // shortest is 40 lambda, about twice that.)
    near_.clear();
    if (!partners.empty())
      for (std::uint32_t q : partners[b]) {
        const double cut = bodies[q].radius + reach + 1e-6 * l;
        near_.push_back({minimum_image(bodies[q].x - bodies[b].x), cut * cut, q});
      }
    // The walls this body's surface is within wall_gap of: its markers within the reach of one are left
    // out. Per axis, the lower (bit 0) and upper (bit 1) wall.
    unsigned near_wall[3] = {0, 0, 0};
    bool any_wall = false;
    for (int a = 0; a < 3; ++a)
      if (domain_.wall(a)) {
        const double xa = bodies[b].x[a];
        near_wall[a] = (xa - bodies[b].radius < wall_gap ? 1u : 0u) |
                       (domain_.length(a) - xa - bodies[b].radius < wall_gap ? 2u : 0u);
        any_wall = any_wall || near_wall[a] != 0;
      }
    for (const Vec3& d : sh.directions) {
      const Vec3 x = bodies[b].x + sh.radius * d;
      if (any_wall) {
        bool near = false;
        for (int a = 0; a < 3; ++a)
          near = near || ((near_wall[a] & 1u) && x[a] < reach) ||
                 ((near_wall[a] & 2u) && domain_.length(a) - x[a] < reach);
        if (near) {
          ++excluded_;
          continue;
        }
      }
      if (!partners.empty()) {
        bool near = false;
        for (const NearPartner& p : near_) {
          const Vec3 r = sh.radius * d - p.offset;
          if (dot(r, r) >= p.cut2) continue;  // certainly beyond the reach
          near = near || norm(minimum_image(x - bodies[p.body].x)) - bodies[p.body].radius < reach;
        }
        if (near) {
          ++excluded_;
          continue;
        }
      }
      const double pos[3] = {x.x / l, x.y / l, x.z / l};
      // Which components' stencils this rank owns (all of them on one rank).
      bool owns[3] = {true, true, true};
      int centre_local[3] = {0, 0, 0};
      if (split_) {
        bool any = false;
        for (int c = 0; c < 3; ++c) {
          const int centre = static_cast<int>(std::floor(pos[2] - (c == 2 ? 0.0 : 0.5) + 0.5));
          const int wrapped = ((centre % nz_global) + nz_global) % nz_global;
          owns[c] = wrapped >= slab_.z_begin && wrapped < slab_.z_begin + slab_.nz;
          centre_local[c] = wrapped - slab_.z_begin;
          any = any || owns[c];
        }
        if (!any) continue;
      }
      const auto marker = static_cast<std::uint32_t>(marker_x_.size());
      marker_x_.push_back(x);
      marker_volume_.push_back(sh.volume);
      marker_body_.push_back(static_cast<std::uint32_t>(b));
      // Along axis a a component sits on the faces (its own axis: no shift) or at the centres (shift 1/2):
      // two weight triples per axis serve the three components (18 deltas instead of 27).
      int bases[3][2];
      double weights[3][2][3];
      for (int a = 0; a < 3; ++a)
        for (int v = 0; v < 2; ++v) {
          const double q = pos[a] - (v == 0 ? 0.0 : 0.5);  // in the index space of the component
          bases[a][v] = base::roma_delta_triple(q, weights[a][v]);
        }
      for (int c = 0; c < 3; ++c) {
        Stencil s;          // every member is written below (a zeroing rep stos was 1/8 of placement)
        WallRule rule;      // likewise; its constant only where it is kept
        bool plain = true;  // every point an unknown read as it is (sign 1, no wall value)
        if (owns[c]) owned_[c].push_back(marker);
        double weight_sum[3] = {0, 0, 0}, wall_value = 0;
        for (int a = 0; a < 3; ++a) {
          const int v = a == c ? 0 : 1, base = bases[a][v];
          for (int n = 0; n < 3; ++n) {
            const double w = weights[a][v][n];
            // Across slabs z is periodic: the local planes centre - 1 .. centre + 1, ghosts included.
            const Mapped m = split_ && a == 2 ? Mapped{centre_local[c] - 1 + n, 1.0, 0.0, true}
                                              : map_index(domain_, base + n, a, c);
            s.offset[a][n] = static_cast<std::int32_t>((m.index + 1) * stride[a]);
            s.weight[a][n] = w;
            rule.interpolation[a][n] = w * m.sign;
            rule.spreading[a][n] = m.unknown ? w : 0.0;
            plain = plain && m.unknown && m.sign == 1.0 && m.offset == 0.0;
            weight_sum[a] += w;
            if (a == 1) wall_value += w * m.offset;
          }
        }
        if (plain) {
          s.rule = -1;
        } else {
          // The y rule's value 2 U_w, weighted over the whole stencil: (sum w_x)(sum w_z) sum w_y offset_y.
          rule.constant = weight_sum[0] * weight_sum[2] * wall_value;
          s.rule = static_cast<std::int32_t>(rules_.size());
          rules_.push_back(rule);
        }
        stencils_.push_back(s);
      }
    }
  }
}

void ImmersedBoundary::interpolate(const Field& v, int c, std::vector<double>& out) const {
  out.resize(marker_x_.size());  // entries of markers not owned for c here are never read
  const double* data = v.data();
  for (const std::uint32_t m : owned_[c]) {
    const Stencil& s = stencil(m, c);
    // A plain stencil's weights are its interpolation weights (the rule's sign is 1 there: w x 1 = w).
    const auto& w = s.rule < 0 ? s.weight : rules_[static_cast<std::size_t>(s.rule)].interpolation;
    double sum = 0;
    for (int nk = 0; nk < 3; ++nk)
      for (int nj = 0; nj < 3; ++nj) {
        const double* row = data + s.offset[2][nk] + s.offset[1][nj];
        const double wyz = w[2][nk] * w[1][nj];
        sum += wyz * (w[0][0] * row[s.offset[0][0]] + w[0][1] * row[s.offset[0][1]] +
                      w[0][2] * row[s.offset[0][2]]);
      }
    out[m] = s.rule < 0 ? sum : sum + rules_[static_cast<std::size_t>(s.rule)].constant;
  }
}

void ImmersedBoundary::spread(const std::vector<double>& values, int c, double scale, Field& target) const {
  const double inv_cell = 1.0 / (domain_.spacing * domain_.spacing * domain_.spacing);
  const std::ptrdiff_t plane = target.stride_z();
  const int nz = target.nz();
  if (split_) {  // the ghost planes collect what falls on the neighbours' planes: keep what they held
    plane_[2].assign(target.data(), target.data() + plane);
    plane_[3].assign(target.data() + (nz + 1) * plane, target.data() + (nz + 2) * plane);
    std::fill(target.data(), target.data() + plane, 0.0);
    std::fill(target.data() + (nz + 1) * plane, target.data() + (nz + 2) * plane, 0.0);
  }
  double* data = target.data();
  for (const std::uint32_t m : owned_[c]) {
    const Stencil& s = stencil(m, c);
    // A plain stencil's weights are its spreading weights (every point an unknown).
    const auto& w = s.rule < 0 ? s.weight : rules_[static_cast<std::size_t>(s.rule)].spreading;
    const double amount = scale * values[m] * marker_volume_[m] * inv_cell;
    for (int nk = 0; nk < 3; ++nk)
      for (int nj = 0; nj < 3; ++nj) {
        const double wyz = amount * w[2][nk] * w[1][nj];
        if (wyz == 0.0) continue;
        double* row = data + s.offset[2][nk] + s.offset[1][nj];
        for (int ni = 0; ni < 3; ++ni) row[s.offset[0][ni]] += wyz * w[0][ni];
      }
  }
  if (split_) {
    add_z_ghosts(target);
    std::copy(plane_[2].begin(), plane_[2].end(), target.data());
    std::copy(plane_[3].begin(), plane_[3].end(), target.data() + (nz + 1) * plane);
  }
}

void ImmersedBoundary::exchange_z_ghosts(Field& f) {
  const int plane = static_cast<int>(f.stride_z()), nz = f.nz();
  MPI_Sendrecv(&f(-1, -1, nz - 1), plane, MPI_DOUBLE, slab_.upper, 21, &f(-1, -1, -1), plane, MPI_DOUBLE,
               slab_.lower, 21, slab_.comm, MPI_STATUS_IGNORE);
  MPI_Sendrecv(&f(-1, -1, 0), plane, MPI_DOUBLE, slab_.lower, 22, &f(-1, -1, nz), plane, MPI_DOUBLE,
               slab_.upper, 22, slab_.comm, MPI_STATUS_IGNORE);
}

void ImmersedBoundary::add_z_ghosts(Field& f) const {
  const int plane = static_cast<int>(f.stride_z()), nz = f.nz();
  plane_[0].resize(static_cast<std::size_t>(plane));
  plane_[1].resize(static_cast<std::size_t>(plane));
  // Plane -1 belongs to the lower rank's plane nz - 1, plane nz to the upper rank's plane 0.
  MPI_Sendrecv(&f(-1, -1, -1), plane, MPI_DOUBLE, slab_.lower, 23, plane_[0].data(), plane, MPI_DOUBLE,
               slab_.upper, 23, slab_.comm, MPI_STATUS_IGNORE);
  MPI_Sendrecv(&f(-1, -1, nz), plane, MPI_DOUBLE, slab_.upper, 24, plane_[1].data(), plane, MPI_DOUBLE,
               slab_.lower, 24, slab_.comm, MPI_STATUS_IGNORE);
  double* top = &f(-1, -1, nz - 1);
  double* bottom = &f(-1, -1, 0);
  for (int i = 0; i < plane; ++i) {
    top[i] += plane_[0][static_cast<std::size_t>(i)];
    bottom[i] += plane_[1][static_cast<std::size_t>(i)];
  }
}

void ImmersedBoundary::sum_impulses() {
  if (!split_) return;
  // Reduce then broadcast: every rank gets rank 0's bits (an all-reduce need not give all ranks the same).
  constexpr std::size_t kWords = 18;  // impulse, angular impulse, first moment, second moment in y
  std::vector<double> flat;
  flat.reserve(kWords * impulse_.size());
  for (std::size_t b = 0; b < impulse_.size(); ++b) {
    flat.insert(flat.end(), {impulse_[b].x, impulse_[b].y, impulse_[b].z, angular_impulse_[b].x,
                             angular_impulse_[b].y, angular_impulse_[b].z});
    flat.insert(flat.end(), moment_impulse_[b].begin(), moment_impulse_[b].end());
    flat.insert(flat.end(), {moment_yy_impulse_[b].x, moment_yy_impulse_[b].y, moment_yy_impulse_[b].z});
  }
  std::vector<double> sum(flat.size());
  MPI_Reduce(flat.data(), sum.data(), static_cast<int>(flat.size()), MPI_DOUBLE, MPI_SUM, 0, slab_.comm);
  MPI_Bcast(sum.data(), static_cast<int>(sum.size()), MPI_DOUBLE, 0, slab_.comm);
  for (std::size_t b = 0; b < impulse_.size(); ++b) {
    const double* s = sum.data() + kWords * b;
    impulse_[b] = {s[0], s[1], s[2]};
    angular_impulse_[b] = {s[3], s[4], s[5]};
    std::copy(s + 6, s + 15, moment_impulse_[b].begin());
    moment_yy_impulse_[b] = {s[15], s[16], s[17]};
  }
}

void ImmersedBoundary::force(Field& source, int c, double weight, Field& target) {
  if (split_) exchange_z_ghosts(source);
  interpolate(source, c, scratch_);
  for (const std::uint32_t m : owned_[c]) {
    const ImmersedBody& b = bodies_[marker_body_[m]];
    const Vec3 r = marker_x_[m] - b.x;
    const double target_velocity = (b.u + cross(b.omega, r))[c];
    const double f = (target_velocity - scratch_[m]) / weight;
    scratch_[m] = f;
    const double j = weight * f * marker_volume_[m];
    const Vec3 dj = Vec3::along(c, j);
    impulse_[marker_body_[m]] += dj;
    angular_impulse_[marker_body_[m]] += cross(r, dj);
    double* moment = moment_impulse_[marker_body_[m]].data() + 3 * c;
    moment[0] += j * r.x, moment[1] += j * r.y, moment[2] += j * r.z;
    moment_yy_impulse_[marker_body_[m]] += (r.y * r.y) * dj;
  }
  spread(scratch_, c, weight, target);
}

double ImmersedBoundary::max_slip(std::array<Field, 3>& u) {
  double worst = 0;
  std::vector<double> at;
  for (int c = 0; c < 3; ++c) {
    if (split_) exchange_z_ghosts(u[c]);
    interpolate(u[c], c, at);
    for (const std::uint32_t m : owned_[c]) {
      const ImmersedBody& b = bodies_[marker_body_[m]];
      const Vec3 v = b.u + cross(b.omega, marker_x_[m] - b.x);
      worst = std::max(worst, std::abs(v[c] - at[m]));
    }
  }
  if (split_) MPI_Allreduce(MPI_IN_PLACE, &worst, 1, MPI_DOUBLE, MPI_MAX, slab_.comm);
  return worst;
}

void ImmersedBoundary::clear_impulse() {
  for (Vec3& v : impulse_) v = {};
  for (Vec3& v : angular_impulse_) v = {};
  for (auto& m : moment_impulse_) m = {};
  for (Vec3& v : moment_yy_impulse_) v = {};
}

}  // namespace rheobed::dns
