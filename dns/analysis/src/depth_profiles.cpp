#include "rheobed/dns/analysis/depth_profiles.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <tuple>

#include "rheobed/base/atomic_file.hpp"
#include "rheobed/base/config.hpp"
#include "rheobed/base/constants.hpp"
#include "rheobed/base/error.hpp"
#include "rheobed/base/h5.hpp"
#include "rheobed/base/text_file.hpp"
#include "rheobed/rheology/quantities.hpp"

namespace rheobed::dns::analysis {
namespace h5 = base::h5;
namespace fs = std::filesystem;
using base::kNaN;

namespace {

constexpr double kPi = std::numbers::pi;

// Index of the first grid value >= y (the grid is uniform: y_i = (i + 1/2) L/n).
std::size_t first_at_or_above(const std::vector<double>& grid, double y) {
  return static_cast<std::size_t>(std::lower_bound(grid.begin(), grid.end(), y) - grid.begin());
}

// The rows [first, last) where a source spanning [lo, hi] (a point: lo = hi) changes a profile through the
// kernel of half width w. Its wall images need no extension: the bottom image of s >= 0 reaches up to
// w - s <= s + w, the top one (non-empty only for s >= L - w) covers [2L - s - w, L] within [s - w, s + w].
// Below the range an integral from y to the top is constant (1 per source), above it 0.
std::pair<std::size_t, std::size_t> reach(const std::vector<double>& grid, double lo, double hi, double w) {
  return {first_at_or_above(grid, lo - w), first_at_or_above(grid, hi + w)};
}

void require_finite(const std::vector<double>& values, const std::string& source, const std::string& field) {
  for (double x : values)
    if (!std::isfinite(x)) throw base::InputError(source, field, "expected finite values");
}

std::string describe(double x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

}  // namespace

Snapshot read_snapshot(const fs::path& path) {
  h5::QuietErrors quiet;
  const std::string source = path.string();
  if (!h5::is_hdf5(path)) throw base::InputError(source, "", "expected a run-dns snapshot (an HDF5 file)");
  Snapshot s;
  s.path = path;
  h5::Handle file = [&] {
    try {
      return h5::open_file_readonly(path);
    } catch (const h5::Error& e) {
      throw base::InputError(source, "", std::string("expected a run-dns snapshot (") + e.what() + ")");
    }
  }();
  s.header = base::read_snapshot_header(file, source);
  if (h5::exists(file, "particles")) {
    s.particles = base::read_particle_records(file, source);
    s.contacts = base::read_contact_records(file, source);
  }
  if (h5::exists(file, "fluid")) {
    FluidField f;
    f.cells = s.header.cells;
    for (int a = 0; a < 3; ++a) {
      if (f.cells[a] < 1) throw base::InputError(source, "cells", "expected 3 positive cell counts");
      f.spacing[a] = s.header.domain_m[a] / static_cast<double>(f.cells[a]);
    }
    const std::size_t n = static_cast<std::size_t>(f.cells[0] * f.cells[1] * f.cells[2]);
    try {
      h5::Handle g = h5::open_group(file, "fluid");
      for (auto [name, to] : {std::pair{"u", &f.u}, {"v", &f.v}}) {
        std::vector<hsize_t> dims;
        *to = h5::read_dataset<double>(g, name, &dims);
        const std::vector<hsize_t> want = {static_cast<hsize_t>(f.cells[2]), static_cast<hsize_t>(f.cells[1]),
                                           static_cast<hsize_t>(f.cells[0])};
        if (dims != want || to->size() != n)
          throw base::InputError(source, std::string("/fluid/") + name,
                                 "expected cells[2] x cells[1] x cells[0] values (x fastest)");
        require_finite(*to, source, std::string("/fluid/") + name);
      }
    } catch (const h5::Error& e) {
      throw base::InputError(source, "/fluid",
                             std::string("expected the fluid's u and v (") + e.what() + ")");
    }
    s.fluid = std::move(f);
  } else if (h5::exists(file, "fluid_planes")) {
    const auto ny = static_cast<std::size_t>(s.header.cells[1]);
    FluidPlanes f;
    try {
      h5::Handle g = h5::open_group(file, "fluid_planes");
      for (auto [name, to, n] : {std::tuple{"gamma", &f.gamma, ny},
                                 {"gamma_u", &f.gamma_u, ny},
                                 {"u", &f.u, ny},
                                 {"shear_all", &f.shear_all, ny + 1},
                                 {"shear_fluid", &f.shear_fluid, ny + 1},
                                 {"uv", &f.uv, ny + 1}}) {
        *to = h5::read_vector(g, name);
        if (to->size() != n)
          throw base::InputError(
              source, std::string("/fluid_planes/") + name,
              "expected " + std::to_string(n) + " values (cells[1]" + (n > ny ? " + 1)" : ")"));
        require_finite(*to, source, std::string("/fluid_planes/") + name);
      }
    } catch (const h5::Error& e) {
      throw base::InputError(source, "/fluid_planes",
                             std::string("expected the fluid's plane averages (") + e.what() + ")");
    }
    s.planes = std::move(f);
  }
  return s;
}

void write_reduced_snapshot(const fs::path& path, const Snapshot& s) {
  const std::optional<FluidPlanes> planes =
      s.planes ? s.planes : (s.fluid ? std::optional(fluid_planes(*s.fluid, s.particles)) : std::nullopt);
  base::write_hdf5_atomically(path, [&](hid_t file) {
    base::write_snapshot_header(file, s.header);
    if (s.particles.size() > 0) base::write_particle_records(file, s.particles);
    if (s.contacts) base::write_contact_records(file, *s.contacts);
    if (planes) {
      h5::Handle g = h5::create_group(file, "fluid_planes");
      h5::write_attribute(g, "about",
                          "plane averages of the fluid (dns-profiles, depth_profiles.hpp FluidPlanes): rows "
                          "(cells[1]) gamma, gamma_u, u; faces (cells[1] + 1) shear_all, shear_fluid, uv");
      h5::write_vector(g, "gamma", planes->gamma, "1");
      h5::write_vector(g, "gamma_u", planes->gamma_u, "m/s");
      h5::write_vector(g, "u", planes->u, "m/s");
      h5::write_vector(g, "shear_all", planes->shear_all, "1/s");
      h5::write_vector(g, "shear_fluid", planes->shear_fluid, "1/s");
      h5::write_vector(g, "uv", planes->uv, "m^2/s^2");
    }
  });
}

std::vector<SnapshotEntry> list_snapshots(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec) || !fs::is_regular_file(dir / "scene.toml", ec) ||
      !fs::is_directory(dir / "snapshots", ec))
    throw base::InputError(dir.string(), "",
                           "expected a run-dns output directory (with scene.toml and snapshots/)");
  std::vector<SnapshotEntry> out;
  for (const auto& e : fs::directory_iterator(dir / "snapshots")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("snap_", 0) != 0 || e.path().extension() != ".h5") continue;
    h5::QuietErrors quiet;
    if (!h5::is_hdf5(e.path()))
      throw base::InputError(e.path().string(), "", "expected a run-dns snapshot (an HDF5 file)");
    try {
      h5::Handle file = h5::open_file_readonly(e.path());
      const base::SnapshotHeader h = base::read_snapshot_header(file, e.path().string());
      out.push_back({e.path(), h.time_s, h.step});
    } catch (const h5::Error& err) {
      throw base::InputError(e.path().string(), "",
                             std::string("expected a run-dns snapshot (") + err.what() + ")");
    }
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.step < b.step; });
  return out;
}

std::vector<double> trapezoid_weights(const std::vector<double>& t) {
  std::vector<double> w(t.size(), 0.0);
  if (t.empty()) return w;
  for (std::size_t i = 0; i + 1 < t.size(); ++i) {
    const double h = 0.5 * (t[i + 1] - t[i]);
    w[i] += h, w[i + 1] += h;
  }
  if (!(t.back() > t.front())) std::fill(w.begin(), w.end(), 1.0);
  return w;
}

WindowAverage::WindowAverage(const Snapshot& first, const AnalysisOptions& options)
    : options_(options), header_(first.header), kernel_([&] {
        const std::string source = first.path.string();
        if (first.header.periodic[1] != 0)
          throw base::InputError(source, "periodic", "expected walls at y = 0 and y = L_y (a channel)");
        double sum = 0;
        std::size_t n = 0;
        for (std::size_t i = 0; i < first.particles.size(); ++i)
          if (!first.particles.fixed[i]) sum += 2 * first.particles.radius[i], ++n;
        if (n == 0)
          for (double r : first.particles.radius) sum += 2 * r, ++n;
        // A run without particles (a fluid scene) still has a length scale for the kernel: 8 cells.
        d_p_ = n ? sum / static_cast<double>(n)
                 : 8 * first.header.domain_m[1] / static_cast<double>(first.header.cells[1]);
        const double w = options.kernel_width_d_p * d_p_;
        if (!(options.kernel_width_d_p > 0) || !(w < 0.5 * first.header.domain_m[1]))
          throw base::UsageError("--kernel-width-d-p", "expected a number > 0 whose kernel (" + describe(w) +
                                                           " m) fits half the channel height");
        if (!(options.dy_d_p > 0)) throw base::UsageError("--dy-d-p", "expected a number > 0");
        return DepthKernel(w, first.header.domain_m[1]);
      }()) {
  length_ = header_.domain_m[1];
  area_ = header_.domain_m[0] * header_.domain_m[2];
  y_ = depth_grid(length_, options.dy_d_p * d_p_);
  const std::size_t n = y_.size();
  phi_.assign(n, 0), phi_slice_.assign(n, 0), phi_u_.assign(n, 0);
  tau_branch_.assign(n, 0), p_branch_.assign(n, 0), dipole_.assign(n, 0);
  for (auto& a : above_) a.assign(n, 0);
  fluid_ = first.fluid || first.planes;
  if (fluid_) {
    ny_ = first.header.cells[1];
    dy_grid_ = first.header.domain_m[1] / static_cast<double>(ny_);
    const auto rows = static_cast<std::size_t>(ny_);
    rows_gamma_.assign(rows, 0), rows_gamma_u_.assign(rows, 0);
    faces_shear_fluid_.assign(rows + 1, 0), faces_shear_all_.assign(rows + 1, 0),
        faces_uv_.assign(rows + 1, 0);
  }
}

void WindowAverage::add(const Snapshot& s, double weight) {
  const std::string source = s.path.string();
  for (int a = 0; a < 3; ++a)
    if (s.header.domain_m[a] != header_.domain_m[a] || s.header.cells[a] != header_.cells[a])
      throw base::InputError(source, "domain_m", "expected the window's domain and cells (another run?)");
  if ((s.fluid || s.planes) != fluid_)
    throw base::InputError(source, "/fluid",
                           fluid_ ? "expected /fluid (or /fluid_planes) as the window's first snapshot has"
                                  : "expected no /fluid, as the window's first snapshot");
  if (!(weight > 0) || !std::isfinite(weight))
    throw std::invalid_argument("WindowAverage::add: expected a finite weight > 0");
  w_ = weight;
  add_particles(s.particles);
  if (!s.particles.d_hydro.empty()) ++with_dipoles_;
  if (s.contacts) add_contacts(*s.contacts, s.particles, source), ++with_contacts_;
  if (fluid_) add_fluid(s.planes ? *s.planes : fluid_planes(*s.fluid, s.particles));
  body_force_sum_ += w_ * s.header.body_force_x;
  weight_sum_ += w_;
  t_last_ = s.header.time_s;
  if (count_ == 0) t_first_ = s.header.time_s;
  ++count_;
}

void WindowAverage::add_particles(const base::ParticleRecords& p) {
  const double w = kernel_.half_width();
  const std::size_t n = y_.size();
  std::array<std::vector<double>, kIntegrals> below;  // difference arrays: +F on [0, i_lo)
  std::array<double, kIntegrals> q{};
  double mass = 0, volume = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double ys = p.x[i][1], R = p.radius[i], V = 4.0 / 3.0 * kPi * R * R * R;
    const bool fixed = p.fixed[i] != 0;
    const auto& fh = p.f_hydro[i];
    const auto& fn = p.f_contact_normal[i];
    const auto& ft = p.f_contact_tangential[i];
    const auto& fl = p.f_lubrication[i];
    const double rho_f = header_.fluid_density, rho_p = p.density[i];
    q.fill(0);
    const double V_w = w_ * V;  // the snapshot's weight in the window's time average
    if (fixed) {
      q[kFixedHydroX] = fh[0];
    } else {
      q[kWeight] = -p.f_gravity[i][1];
      q[kContactX] = -(fn[0] + ft[0]);
      q[kLubX] = -fl[0];
      q[kAccelX] = (1.0 - rho_f / rho_p) * (fh[0] + fn[0] + ft[0] + fl[0]);
      q[kContactY] = fn[1] + ft[1];
      q[kHydroY] = fh[1];
      q[kLubY] = fl[1];
      mass += rho_p * V, volume += V;
    }
    for (double& x : q) x *= w_;
    // Point kernel and slices.
    const auto [lo, hi] = reach(y_, ys - R, ys + R, w);
    for (std::size_t j = lo; j < hi; ++j) {
      const double W = kernel_.weight(y_[j], ys);
      phi_[j] += V_w * W;
      phi_u_[j] += V_w * p.u[i][0] * W;
      phi_slice_[j] += w_ * kernel_.slice(y_[j], ys, R);
    }
    if (!p.d_hydro.empty()) {  // the markers' force moments: D_xy (row x, column y), then Q_yy,x
      const double dxy = p.d_hydro[i][1], qx = p.q_hydro_yy.empty() ? 0.0 : p.q_hydro_yy[i][0];
      const auto [d_lo, d_hi] = reach(y_, ys, ys, w);
      for (std::size_t j = d_lo; j < d_hi; ++j)
        dipole_[j] +=
            w_ * (dxy * kernel_.above_slope(y_[j], ys) + 0.5 * qx * kernel_.above_curvature(y_[j], ys));
    }
    // Integrals from y to the top: 1 below the kernel, exact across it, 0 above it (up to the top image).
    const auto [a_lo, a_hi] = reach(y_, ys, ys, w);
    for (int k = 0; k < kIntegrals; ++k) {
      if (q[k] == 0) continue;
      if (below[k].empty()) below[k].assign(n + 1, 0);
      below[k][0] += q[k];
      below[k][a_lo] -= q[k];
    }
    for (std::size_t j = a_lo; j < a_hi; ++j) {
      const double f = kernel_.above(y_[j], ys);
      for (int k = 0; k < kIntegrals; ++k) above_[k][j] += q[k] * f;
    }
  }
  for (int k = 0; k < kIntegrals; ++k) {
    if (below[k].empty()) continue;
    double run = 0;
    for (std::size_t j = 0; j < n; ++j) above_[k][j] += (run += below[k][j]);
  }
  if (volume > 0 && rho_p_ == 0) rho_p_ = mass / volume;
}

void WindowAverage::add_contacts(const base::ContactRecords& c, const base::ParticleRecords& p,
                                 const std::string& source) {
  // The particles are sorted by id in snapshots; look the contacts' first spheres up by id.
  std::vector<std::pair<std::int64_t, std::size_t>> by_id(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) by_id[i] = {p.id[i], i};
  std::sort(by_id.begin(), by_id.end());
  const double w = kernel_.half_width();
  for (std::size_t k = 0; k < c.size(); ++k) {
    const auto it = std::lower_bound(by_id.begin(), by_id.end(), std::pair{c.first[k], std::size_t{0}});
    if (it == by_id.end() || it->first != c.first[k])
      throw base::InputError(source, "/contacts/first",
                             "expected ids of /particles/id (" + std::to_string(c.first[k]) + " is not)");
    const double ya = p.x[it->second][1], ye = ya + c.branch[k][1];
    const double fx = c.f_normal[k][0] + c.f_tangential[k][0], fy = c.f_normal[k][1] + c.f_tangential[k][1];
    if (fx == 0 && fy == 0) continue;
    const auto [j0, j1] = reach(y_, std::min(ya, ye), std::max(ya, ye), w);
    for (std::size_t j = j0; j < j1; ++j) {
      const double dc = kernel_.above(y_[j], ya) - kernel_.above(y_[j], ye);
      tau_branch_[j] -= w_ * fx * dc;
      p_branch_[j] += w_ * fy * dc;
    }
  }
}

FluidPlanes fluid_planes(const FluidField& f, const base::ParticleRecords& p) {
  const std::int64_t nx = f.cells[0], ny = f.cells[1], nz = f.cells[2];
  const double dx = f.spacing[0], dy = f.spacing[1], dz = f.spacing[2];
  auto at = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return static_cast<std::size_t>((k * ny + j) * nx + i);
  };
  // The indicator at the u points (i dx, (j+1/2) dy, (k+1/2) dz) and the xy-edges (i dx, j dy, (k+1/2) dz),
  // j = 0..ny: 0 inside a sphere (periodic in x and z).
  std::vector<unsigned char> in_u(f.u.size(), 0), in_e(static_cast<std::size_t>(nx * (ny + 1) * nz), 0);
  auto edge = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return static_cast<std::size_t>((k * (ny + 1) + j) * nx + i);
  };
  for (std::size_t n = 0; n < p.size(); ++n) {
    const double R = p.radius[n], R2 = R * R;
    const auto& c = p.x[n];
    const auto i0 = static_cast<std::int64_t>(std::floor((c[0] - R) / dx)) - 1,
               i1 = static_cast<std::int64_t>(std::ceil((c[0] + R) / dx)) + 1;
    const auto k0 = static_cast<std::int64_t>(std::floor((c[2] - R) / dz)) - 1,
               k1 = static_cast<std::int64_t>(std::ceil((c[2] + R) / dz)) + 1;
    const auto j0 = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor((c[1] - R) / dy)) - 1),
               j1 = std::min<std::int64_t>(ny, static_cast<std::int64_t>(std::ceil((c[1] + R) / dy)) + 1);
    for (std::int64_t k = k0; k <= k1; ++k) {
      const double rz = (static_cast<double>(k) + 0.5) * dz - c[2];
      const std::int64_t kk = ((k % nz) + nz) % nz;
      for (std::int64_t i = i0; i <= i1; ++i) {
        const double rx = static_cast<double>(i) * dx - c[0];
        const std::int64_t ii = ((i % nx) + nx) % nx;
        if (rx * rx + rz * rz >= R2) continue;
        for (std::int64_t j = j0; j <= j1; ++j) {
          const double ru = (static_cast<double>(j) + 0.5) * dy - c[1],
                       re = static_cast<double>(j) * dy - c[1];
          if (j < ny && rx * rx + ru * ru + rz * rz < R2) in_u[at(ii, j, kk)] = 1;
          if (rx * rx + re * re + rz * rz < R2) in_e[edge(ii, j, kk)] = 1;
        }
      }
    }
  }
  const double plane = static_cast<double>(nx * nz);
  FluidPlanes out;
  const auto rows = static_cast<std::size_t>(ny);
  out.gamma.assign(rows, 0), out.gamma_u.assign(rows, 0), out.u.assign(rows, 0);
  out.shear_all.assign(rows + 1, 0), out.shear_fluid.assign(rows + 1, 0), out.uv.assign(rows + 1, 0);
  for (std::int64_t j = 0; j < ny; ++j) {
    double g = 0, gu = 0, um = 0;
    for (std::int64_t k = 0; k < nz; ++k)
      for (std::int64_t i = 0; i < nx; ++i) {
        const double u = f.u[at(i, j, k)];
        um += u;
        if (!in_u[at(i, j, k)]) g += 1, gu += u;
      }
    out.gamma[static_cast<std::size_t>(j)] = g / plane;
    out.gamma_u[static_cast<std::size_t>(j)] = gu / plane;
    out.u[static_cast<std::size_t>(j)] = um / plane;
  }
  for (std::int64_t j = 0; j <= ny; ++j) {
    double sf = 0, sa = 0, uv = 0;
    for (std::int64_t k = 0; k < nz; ++k)
      for (std::int64_t i = 0; i < nx; ++i) {
        // du/dy at the edge, no slip at the walls (the wall value 0 half a cell from the first row).
        double dudy;
        if (j == 0)
          dudy = f.u[at(i, 0, k)] / (0.5 * dy);
        else if (j == ny)
          dudy = -f.u[at(i, ny - 1, k)] / (0.5 * dy);
        else
          dudy = (f.u[at(i, j, k)] - f.u[at(i, j - 1, k)]) / dy;
        double dvdx = 0, uvp = 0;
        if (j > 0 && j < ny) {
          const std::int64_t im = (i + nx - 1) % nx, ip = (i + 1) % nx;
          dvdx = (f.v[at(i, j, k)] - f.v[at(im, j, k)]) / dx;
          // u v at the v point ((i+1/2) dx, j dy): u averaged over its four neighbours.
          uvp = f.v[at(i, j, k)] * 0.25 *
                (f.u[at(i, j, k)] + f.u[at(ip, j, k)] + f.u[at(i, j - 1, k)] + f.u[at(ip, j - 1, k)]);
        }
        const double s = dudy + dvdx;
        sa += s;
        if (!in_e[edge(i, j, k)]) sf += s;
        uv += uvp;
      }
    out.shear_all[static_cast<std::size_t>(j)] = sa / plane;
    out.shear_fluid[static_cast<std::size_t>(j)] = sf / plane;
    out.uv[static_cast<std::size_t>(j)] = uv / plane;
  }
  return out;
}

void WindowAverage::add_fluid(const FluidPlanes& f) {
  for (std::size_t r = 0; r < rows_gamma_.size(); ++r)
    rows_gamma_[r] += w_ * f.gamma[r], rows_gamma_u_[r] += w_ * f.gamma_u[r];
  for (std::size_t r = 0; r < faces_uv_.size(); ++r)
    faces_shear_all_[r] += w_ * f.shear_all[r], faces_shear_fluid_[r] += w_ * f.shear_fluid[r],
        faces_uv_[r] += w_ * f.uv[r];
  if (count_ == 0) first_u_ = f.u;
  last_u_ = f.u;
}

rheology::Profile WindowAverage::full_profile() const {
  const std::size_t n = y_.size();
  const double c = weight_sum_ > 0 ? 1.0 / weight_sum_ : 0.0;
  const double inv = c / area_;
  const double eta = header_.fluid_viscosity, rho_f = header_.fluid_density;
  std::vector<double> phi(n), phi_slice(n), u_p(n);
  for (std::size_t j = 0; j < n; ++j) {
    phi[j] = phi_[j] * inv;
    phi_slice[j] = phi_slice_[j] * inv;
    u_p[j] = phi_[j] > 0 ? phi_u_[j] / phi_[j] : kNaN;
  }
  auto integral = [&](Integral k) {
    std::vector<double> v(n);
    for (std::size_t j = 0; j < n; ++j) v[j] = above_[k][j] * inv;
    return v;
  };
  const std::vector<double> p_p = integral(kWeight), tau_contact = integral(kContactX),
                            tau_lub = integral(kLubX), tau_accel = integral(kAccelX),
                            tau_fixed = integral(kFixedHydroX), p_contact = integral(kContactY),
                            p_hydro = integral(kHydroY), p_lub = integral(kLubY);
  std::vector<double> p_res(n);
  for (std::size_t j = 0; j < n; ++j) p_res[j] = p_p[j] - p_contact[j] - p_hydro[j] - p_lub[j];

  // Fluid: the time-averaged plane averages smoothed onto the output grid by the kernel.
  std::vector<double> u_f(n, kNaN), gamma_dot(n, kNaN), tau(n), visc(n), visc_in(n), conv(n), facc(n);
  const double f_x = c * body_force_sum_;
  if (fluid_) {
    const auto rows = static_cast<std::size_t>(ny_);
    auto smooth = [&](const std::vector<double>& v, bool faces, double yj) {
      double s = 0;
      const std::size_t m = faces ? rows + 1 : rows;
      for (std::size_t r = 0; r < m; ++r) {
        const double ys =
            faces ? static_cast<double>(r) * dy_grid_ : (static_cast<double>(r) + 0.5) * dy_grid_;
        const double w = faces && (r == 0 || r == rows) ? 0.5 * dy_grid_ : dy_grid_;
        s += w * v[r] * kernel_.weight(yj, ys);
      }
      return s;
    };
    const double top = c * faces_shear_all_[rows];
    for (std::size_t j = 0; j < n; ++j) {
      const double g = smooth(rows_gamma_, false, y_[j]), gu = smooth(rows_gamma_u_, false, y_[j]);
      u_f[j] = g > 0 ? gu / g : kNaN;
      visc[j] = eta * c * smooth(faces_shear_fluid_, true, y_[j]);
      visc_in[j] = eta * c * (smooth(faces_shear_all_, true, y_[j])) - visc[j];
      conv[j] = -rho_f * c * smooth(faces_uv_, true, y_[j]);
      tau[j] = eta * top + f_x * (length_ - y_[j]);
      if (count_ > 1 && t_last_ > t_first_) {
        double m = 0;
        for (std::size_t r = 0; r < rows; ++r)
          m += dy_grid_ * (last_u_[r] - first_u_[r]) *
               kernel_.above(y_[j], (static_cast<double>(r) + 0.5) * dy_grid_);
        facc[j] = rho_f * m / (t_last_ - t_first_);
      } else {
        facc[j] = 0;
      }
    }
  }
  // gamma_dot: central differences of the smoothed velocity on the output grid (one-sided at the ends).
  // gamma_dot_p: the same of u_p, the granular phase's rate, which decides the static base: in a bed at
  // rest the pore flow's u_f varies with the packing (the reduced bed's base: du_f/dy of both signs up to
  // 0.04 1/s where du_p/dy is 0.006 1/s), but the contact network strains only with the particles.
  std::vector<double> gamma_dot_p(n, kNaN), gamma_dot_f(n, kNaN);
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t a = j == 0 ? 0 : j - 1, b = j + 1 < n ? j + 1 : j;
    if (b == a) continue;
    gamma_dot_p[j] = (u_p[b] - u_p[a]) / (y_[b] - y_[a]);
    if (fluid_) gamma_dot_f[j] = (u_f[b] - u_f[a]) / (y_[b] - y_[a]);
  }
  const bool fluid_rate = fluid_ && options_.rate == AnalysisOptions::Rate::fluid;
  gamma_dot = fluid_rate ? gamma_dot_f : gamma_dot_p;
  const bool dipoles = fluid_ && with_dipoles_ == count_ && count_ > 0;
  std::vector<double> dipole(n, 0.0);
  if (dipoles)
    for (std::size_t j = 0; j < n; ++j) dipole[j] = dipole_[j] * inv;
  std::vector<double> tau_hydro(n), residual(n);
  for (std::size_t j = 0; j < n; ++j) {
    if (!fluid_) tau[j] = tau_contact[j] + tau_lub[j];
    tau_hydro[j] = (fluid_ ? visc[j] : 0.0) + tau_lub[j];
    residual[j] = tau[j] - (fluid_ ? visc[j] + visc_in[j] + conv[j] + facc[j] : 0.0) - tau_lub[j] -
                  tau_contact[j] - tau_accel[j] - tau_fixed[j] - dipole[j];
  }
  const rheology::RheologyColumns rh =
      eta > 0 ? rheology::rheology_columns(tau, gamma_dot, p_p, eta)
              : rheology::RheologyColumns{std::vector<double>(n, kNaN), std::vector<double>(n, kNaN),
                                          std::vector<double>(n, kNaN), std::vector<double>(n, kNaN)};
  std::vector<double> mu = rh.mu;
  if (!(eta > 0))  // a dry run: mu is still tau/p_p
    for (std::size_t j = 0; j < n; ++j) mu[j] = p_p[j] > 0 ? std::abs(tau[j]) / p_p[j] : kNaN;

  rheology::Profile out;
  out.set_column("y_m", y_);
  out.set_column("phi", phi);
  out.set_column("u_p_m_s", u_p);
  out.set_column("u_f_m_s", u_f);
  out.set_column("gamma_dot_1_s", gamma_dot);
  if (fluid_) out.set_column("gamma_dot_f_1_s", gamma_dot_f, "1/s");
  out.set_column("gamma_dot_p_1_s", gamma_dot_p, "1/s");
  out.set_column("tau_pa", tau);
  out.set_column("p_p_pa", p_p);
  out.set_column("J", rh.J);
  out.set_column("mu", mu);
  out.set_column("eta_s", rh.eta_s);
  out.set_column("eta_n", rh.eta_n);
  out.set_column("tau_hydro_pa", tau_hydro);
  out.set_column("tau_contact_pa", tau_contact);
  out.set_column("phi_slice", phi_slice, "1");
  if (fluid_) {
    out.set_column("tau_viscous_pa", visc, "Pa");
    out.set_column("tau_viscous_interior_pa", visc_in, "Pa");
    out.set_column("tau_convective_pa", conv, "Pa");
    out.set_column("tau_fluid_acceleration_pa", facc, "Pa");
  }
  out.set_column("tau_lubrication_pa", tau_lub, "Pa");
  out.set_column("tau_particle_acceleration_pa", tau_accel, "Pa");
  out.set_column("tau_fixed_hydro_pa", tau_fixed, "Pa");
  if (dipoles) out.set_column("tau_hydro_moments_pa", dipole, "Pa");
  out.set_column("tau_residual_pa", residual, "Pa");
  out.set_column("p_contact_pa", p_contact, "Pa");
  out.set_column("p_hydro_pa", p_hydro, "Pa");
  out.set_column("p_lubrication_pa", p_lub, "Pa");
  out.set_column("p_residual_pa", p_res, "Pa");
  if (with_contacts_ == count_ && count_ > 0) {
    std::vector<double> tb(n), pb(n);
    for (std::size_t j = 0; j < n; ++j) tb[j] = tau_branch_[j] * inv, pb[j] = p_branch_[j] * inv;
    out.set_column("tau_contact_branch_pa", tb, "Pa");
    out.set_column("p_contact_branch_pa", pb, "Pa");
  }

  // Scalars.
  auto& s = out.scalars;
  const double y_ref = options_.y_ref_m > 0 ? options_.y_ref_m : length_ / 3.0;
  const double g = std::abs(header_.gravity_m_s2[1]);
  s["t0"] = t_first_;
  s["t1"] = t_last_;
  s["snapshots"] = static_cast<double>(count_);
  s["d_p_m"] = d_p_;
  s["kernel_half_width_m"] = kernel_.half_width();
  s["dy_m"] = n > 1 ? y_[1] - y_[0] : length_;
  s["y_ref_m"] = y_ref;
  s["interface_phi"] = options_.interface_phi;
  // 1 when gamma_dot_1_s (and J, eta_s, eta_n) is the particles' rate, 0 the fluid's (AnalysisOptions::rate).
  s["rate_particles"] = fluid_rate ? 0.0 : 1.0;
  s["body_force_x_n_m3"] = f_x;
  s["fluid_viscosity_pa_s"] = eta;
  s["fluid_density_kg_m3"] = rho_f;
  s["particle_density_kg_m3"] = rho_p_ > 0 ? rho_p_ : kNaN;
  // h_p: the highest crossing of phi (point coarse graining) through interface_phi from above.
  double h_p = kNaN;
  for (std::size_t j = n; j-- > 1;)
    if (phi[j - 1] >= options_.interface_phi && phi[j] < options_.interface_phi) {
      h_p = y_[j - 1] + (options_.interface_phi - phi[j - 1]) / (phi[j] - phi[j - 1]) * (y_[j] - y_[j - 1]);
      break;
    }
  s["h_p_m"] = h_p;
  const double sigma_ref = 0.5 * y_ref * std::abs(f_x);
  const double u_ref = eta > 0 ? y_ref * y_ref * std::abs(f_x) / (12 * eta) : kNaN;
  s["sigma_ref_pa"] = sigma_ref;
  s["u_ref_m_s"] = u_ref;
  s["Re_ref"] = eta > 0 ? rho_f * u_ref * y_ref / eta : kNaN;
  s["Sh_ref"] = rho_p_ > 0 && g > 0 ? sigma_ref / ((rho_p_ - rho_f) * g * d_p_) : kNaN;
  // The closure residual where the kernel is away from both walls and above the excluded bottom.
  double worst = 0;
  const double lo = std::max(kernel_.half_width(), options_.exclude_below_y_ref * y_ref),
               hi = length_ - kernel_.half_width();
  for (std::size_t j = 0; j < n; ++j)
    if (y_[j] >= lo && y_[j] <= hi) worst = std::max(worst, std::abs(residual[j]));
  s["tau_residual_max_pa"] = worst;
  s["tau_residual_max_over_sigma_ref"] = sigma_ref > 0 ? worst / sigma_ref : kNaN;
  s["closure_y_min_m"] = lo;
  s["y_min_m"] = options_.exclude_below_y_ref * y_ref;
  s["closure_y_max_m"] = hi;
  // The static base needs a window: one snapshot (or two at one time) strains nothing.
  if (options_.static_strain > 0 && t_last_ > t_first_)
    flag_static_base(out, static_base_top(y_, gamma_dot_p, t_last_ - t_first_, options_.static_strain),
                     options_.static_strain);
  return out;
}

rheology::Profile WindowAverage::profile() const {
  rheology::Profile full = full_profile();
  const double cut = options_.exclude_below_y_ref * full.scalars.at("y_ref_m");
  const auto y = full.column("y_m");
  std::size_t first = 0, last = y.size();
  while (first < y.size() && y[first] < cut) ++first;
  // Above the interface phi < interface_phi: p_p -> 0 and mu, J -> infinity in the clear fluid, which is no
  // rheology (the image method's profile stops at its h_p too); the balances there stay in full_profile().
  const double h_p = full.scalars.at("h_p_m");
  if (!options_.keep_above_interface && std::isfinite(h_p))
    while (last > first && y[last - 1] > h_p) --last;
  rheology::Profile out;
  out.scalars = full.scalars;
  for (const rheology::Column& col : full.columns())
    out.set_column(col.name,
                   std::vector<double>(col.values.begin() + static_cast<std::ptrdiff_t>(first),
                                       col.values.begin() + static_cast<std::ptrdiff_t>(last)),
                   col.unit);
  return out;
}

double static_base_top(std::span<const double> y, std::span<const double> gamma_dot, double window_s,
                       double strain) {
  double top = kNaN;
  for (std::size_t j = 0; j < y.size() && j < gamma_dot.size(); ++j) {
    // NaN fails the comparison too: a row without a rate ends the base.
    if (!(std::abs(gamma_dot[j]) * window_s < strain)) break;
    top = y[j];
  }
  return top;
}

void flag_static_base(rheology::Profile& profile, double h_s, double strain) {
  const auto y = profile.column("y_m");
  std::vector<double> still(y.size(), 0.0);
  for (std::size_t j = 0; j < y.size(); ++j) still[j] = y[j] <= h_s ? 1.0 : 0.0;  // NaN h_s: none
  profile.set_column("static_bed", std::move(still), std::string("1"));
  profile.scalars["h_s_m"] = h_s;
  profile.scalars["static_strain"] = strain;
}

double scene_reference_height(const fs::path& scene_toml) {
  const toml::table t =
      base::config::parse_toml(base::read_text_file(scene_toml, "a run's scene.toml"), scene_toml.string());
  const auto key = t["paper_run"]["reference_height_m"];
  if (!key) return 0.0;
  // run-dns validates the scenes it writes; a hand-edited one gets the same bound here.
  const std::optional<double> v = key.value<double>();
  if (!v || !std::isfinite(*v) || !(*v > 0))
    throw base::InputError(scene_toml.string(), "paper_run.reference_height_m",
                           "expected a finite length > 0 [m]");
  return *v;
}

}  // namespace rheobed::dns::analysis
