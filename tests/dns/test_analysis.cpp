// dns/analysis: the coarse-graining kernel, lattices with exact answers, a sphere's slices, the dry settled
// bed's y-balance and a manufactured channel flow's x-balance (issue 14 "Tests it must have"). The truths
// are exact (closed-form integrals checked against GSL's adaptive quadrature, lattice volume fractions,
// the Roma delta's partition of unity, the discrete steady solution of the channel) or the bundled DEM
// bed's own force balance, never the analysis itself.
#include <gsl/gsl_integration.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

#include "rheobed/base/constants.hpp"
#include "rheobed/base/roma_delta.hpp"
#include "rheobed/dns/analysis/depth_profiles.hpp"
#include "rheobed/dns/dem.hpp"
#include "rheobed/dns/particle_io.hpp"

namespace {

using namespace rheobed::dns::analysis;
using rheobed::base::kNaN;
using rheobed::base::roma_delta;
using rheobed::base::roma_delta_cdf;
constexpr double kPi = std::numbers::pi;

double quad(const std::function<double(double)>& f, double a, double b) {
  gsl_integration_workspace* w = gsl_integration_workspace_alloc(1000);
  gsl_function F;
  F.function = [](double x, void* p) { return (*static_cast<const std::function<double(double)>*>(p))(x); };
  F.params = const_cast<std::function<double(double)>*>(&f);
  double result = 0, error = 0;
  gsl_integration_qags(&F, a, b, 1e-14, 1e-13, 1000, w, &result, &error);
  gsl_integration_workspace_free(w);
  return result;
}

// A snapshot of spheres in a channel L_x x L_y x L_z (walls in y), no fluid, at rest, no forces.
Snapshot spheres(std::array<double, 3> box, const std::vector<std::array<double, 3>>& x, double radius,
                 double density = 2100, double gravity = 9.81) {
  Snapshot s;
  s.path = "<test>";
  s.header.domain_m = box;
  s.header.cells = {8, 8, 8};
  s.header.periodic = {1, 0, 1};
  s.header.gravity_m_s2 = {0, -gravity, 0};
  rheobed::base::ParticleRecords& p = s.particles;
  p.resize(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    p.id[i] = static_cast<std::int64_t>(i);
    p.fixed[i] = 0;
    p.radius[i] = radius;
    p.density[i] = density;
    p.x[i] = x[i];
    p.f_gravity[i] = {0, -4.0 / 3.0 * kPi * radius * radius * radius * density * gravity, 0};
  }
  return s;
}

TEST(DepthKernel, CdfIsTheIntegralOfTheRomaDelta) {
  // Against GSL's adaptive quadrature of the delta itself; the kernel's total is 1.
  for (double r = -1.6; r <= 1.6; r += 0.0371) {
    const double q = quad([](double s) { return roma_delta(s); }, -1.5, std::clamp(r, -1.5, 1.5));
    EXPECT_NEAR(roma_delta_cdf(r), q, 1e-10) << r;
  }
  EXPECT_EQ(roma_delta_cdf(-1.5), 0.0);
  EXPECT_EQ(roma_delta_cdf(1.5), 1.0);
  EXPECT_NEAR(quad([](double s) { return roma_delta(s); }, -1.5, 1.5), 1.0, 1e-13);
}

TEST(DepthKernel, MirroredKernelIntegratesToOneOverTheChannel) {
  const double L = 0.01, w = 1.5e-3;
  const DepthKernel k(w, L);
  for (double s : {0.0, 2e-4, 9e-4, 1.4e-3, 5e-3, 9.3e-3, L}) {
    const double q = quad([&](double y) { return k.weight(y, s); }, 0, L);
    EXPECT_NEAR(q, 1.0, 1e-12) << s;  // mutation tried: no bottom image -> fails
    EXPECT_NEAR(k.above(0, s), 1.0, 1e-14) << s;
    EXPECT_NEAR(k.above(L, s), 0.0, 1e-14) << s;
    for (double y : {3e-4, 1.1e-3, 4.9e-3, 9.9e-3}) {
      EXPECT_NEAR(k.above(y, s), quad([&](double t) { return k.weight(t, s); }, y, L), 1e-12)
          << s << " " << y;
      // The source derivatives of the multipole terms, against central differences (mutation tried: the
      // bottom image's sign in above_slope -> fails).
      const double e = 1e-7;
      if (s < e || s > L - e) continue;
      EXPECT_NEAR(k.above_slope(y, s), (k.above(y, s + e) - k.above(y, s - e)) / (2 * e), 1e-4 / w)
          << s << " " << y;
      const double curvature = k.above_curvature(y, s);
      EXPECT_NEAR(curvature, (k.above_slope(y, s + e) - k.above_slope(y, s - e)) / (2 * e),
                  1e-3 * std::abs(curvature) + 1e-4 / (w * w))
          << s << " " << y;
    }
  }
}

TEST(DepthProfiles, SimpleCubicLatticeHasItsVolumeFractionEverywhere) {
  // Touching spheres on a simple cubic lattice of spacing a = d_p; the kernel's h = d_p/1.5 * 1.5 = a, so the
  // Roma delta's partition of unity (with the wall images continuing the layers) gives phi = pi/6 at every
  // height, not only on average.
  const double d = 1e-3, R = 0.5 * d;
  std::vector<std::array<double, 3>> x;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 10; ++j)
      for (int k = 0; k < 3; ++k) x.push_back({(i + 0.5) * d, (j + 0.5) * d, (k + 0.5) * d});
  const Snapshot s = spheres({4 * d, 10 * d, 3 * d}, x, R);
  AnalysisOptions o;
  o.exclude_below_y_ref = 0;
  WindowAverage avg(s, o);
  avg.add(s);
  const auto p = avg.full_profile();
  const auto phi = p.column("phi"), phi_slice = p.column("phi_slice");
  for (std::size_t j = 0; j < phi.size(); ++j)
    EXPECT_NEAR(phi[j], kPi / 6, 1e-12) << j;  // mutation tried: no bottom image -> fails
  double mean = 0;
  for (double v : phi_slice) mean += v / static_cast<double>(phi_slice.size());
  EXPECT_NEAR(mean, kPi / 6, 1e-4);
  // The bed weight at the bottom is the whole submerged weight per area; p_p falls linearly to 0 at the top.
  const double weight = 4.0 / 3.0 * kPi * R * R * R * 2100 * 9.81 * 120 / (12 * d * d);
  const auto p_p = p.column("p_p_pa"), y = p.column("y_m");
  for (std::size_t j = 0; j < y.size(); ++j)
    EXPECT_NEAR(p_p[j], weight * (1 - y[j] / (10 * d)), 1e-12 * weight);
}

TEST(DepthProfiles, FccLatticeHasItsMeanVolumeFraction) {
  // Face-centred cubic, cube a = sqrt(2) d (touching along the face diagonals): phi = pi/(3 sqrt 2). The
  // layers (a/2 apart) do not match the kernel's width, so phi(y) oscillates; its mean over the channel is
  // exact. The layers sit at a/4 + m a/2, so the wall images continue them.
  const double d = 1e-3, R = 0.5 * d, a = std::sqrt(2.0) * d;
  const int n = 3, ny = 5;
  std::vector<std::array<double, 3>> x;
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < n; ++k)
        for (const auto& b : basis) x.push_back({(i + b[0]) * a, (j + b[1] + 0.25) * a, (k + b[2]) * a});
  const Snapshot s = spheres({n * a, ny * a, n * a}, x, R);
  AnalysisOptions o;
  o.dy_d_p = 0.005;
  WindowAverage avg(s, o);
  avg.add(s);
  const auto p = avg.full_profile();
  for (const char* name : {"phi", "phi_slice"}) {
    double mean = 0;
    for (double v : p.column(name)) mean += v / static_cast<double>(p.size());
    EXPECT_NEAR(mean, kPi / (3 * std::sqrt(2.0)), 2e-6)
        << name;  // mutation tried: pi out of the slice -> fails
  }
}

TEST(DepthProfiles, OneSphereSlicesHoldItsVolumeAndWidenTheKernelByRSquaredOverFive) {
  // phi_slice integrates to V/(L_x L_z) as phi does; its second moment about y_p exceeds phi's by
  // V R^2/(5 L_x L_z): the variance of the sphere's cross-section pi (R^2 - t^2) over t is R^2/5.
  const double d = 1e-3, R = 0.5 * d, Lx = 4 * d, Lz = 3 * d, yp = 5.3 * d;
  const Snapshot s = spheres({Lx, 12 * d, Lz}, {{d, yp, d}}, R);
  AnalysisOptions o;
  o.dy_d_p = 0.002;
  WindowAverage avg(s, o);
  avg.add(s);
  const auto p = avg.full_profile();
  const auto y = p.column("y_m"), phi = p.column("phi"), sl = p.column("phi_slice");
  const double dy = y[1] - y[0], V = 4.0 / 3.0 * kPi * R * R * R;
  double m0p = 0, m0s = 0, m2p = 0, m2s = 0;
  for (std::size_t j = 0; j < y.size(); ++j) {
    const double t2 = (y[j] - yp) * (y[j] - yp);
    m0p += phi[j] * dy, m0s += sl[j] * dy, m2p += phi[j] * t2 * dy, m2s += sl[j] * t2 * dy;
  }
  EXPECT_NEAR(m0p * Lx * Lz / V, 1.0, 1e-7);
  EXPECT_NEAR(m0s * Lx * Lz / V, 1.0, 1e-7);  // mutation tried: pi out of the slice -> fails
  EXPECT_NEAR((m2s - m2p) * Lx * Lz / V / (R * R / 5), 1.0, 1e-5);
}

TEST(DepthProfiles, DrySettledBedCarriesItsWeightByContacts) {
  // The bundled DEM bed (datasets/scenes/bed_reduced.h5, settled dry): the bed weight p_p and the contact
  // (+ lubrication + hydrodynamic) integral differ by the integral of the particles' net vertical force, so
  // by no more than sum_p |F_net,y|/(L_x L_z) (the bed's own equilibrium, 5e-3 of a weight per sphere). The
  // slope of p_p is -(rho_p - rho_f) g phi (the weight integral and phi share one kernel).
  const Snapshot s = read_snapshot(std::string(RHEOBED_SOURCE_DIR) + "/datasets/scenes/bed_reduced.h5");
  AnalysisOptions o;
  o.exclude_below_y_ref = 0;
  WindowAverage avg(s, o);
  avg.add(s);
  const auto p = avg.full_profile();
  const auto& r = s.particles;
  const double area = s.header.domain_m[0] * s.header.domain_m[2];
  double net = 0, weight = 0;
  for (std::size_t i = 0; i < r.size(); ++i)
    if (!r.fixed[i]) {
      net += std::abs(r.f_gravity[i][1] + r.f_contact_normal[i][1] + r.f_contact_tangential[i][1] +
                      r.f_lubrication[i][1] + r.f_hydro[i][1]);
      weight -= r.f_gravity[i][1];
    }
  net /= area, weight /= area;
  const auto p_p = p.column("p_p_pa"), pc = p.column("p_contact_pa");
  double worst = 0;
  for (std::size_t j = 0; j < p_p.size(); ++j) worst = std::max(worst, std::abs(p_p[j] - pc[j]));
  EXPECT_LE(worst, net * (1 + 1e-9));  // mutation tried: tangential forces left out of p_contact -> fails
  EXPECT_LT(net, 1e-2 * weight);
  EXPECT_GT(p_p.front(), 0.9 * weight);
  // dp_p/dy = -(rho_p - rho_f) g phi (central differences on the output grid) above the fixed layer's
  // kernel (phi counts the fixed spheres, the bed weight does not).
  const auto y = p.column("y_m"), phi = p.column("phi");
  const double drho_g = 2100 * 9.81;
  double top_fixed = 0;
  for (std::size_t i = 0; i < r.size(); ++i)
    if (r.fixed[i]) top_fixed = std::max(top_fixed, r.x[i][1] + r.radius[i]);
  for (std::size_t j = 1; j + 1 < y.size(); ++j) {
    if (y[j] < top_fixed + avg.kernel().half_width()) continue;
    const double slope = (p_p[j + 1] - p_p[j - 1]) / (y[j + 1] - y[j - 1]);
    EXPECT_NEAR(slope, -drho_g * phi[j], 2e-3 * drho_g) << y[j];
  }
}

TEST(DepthProfiles, BranchVectorContactStressEqualsTheParticleForceIntegrals) {
  // The bundled bed with its contact history, one DEM step with per-contact recording: the records sum to
  // every sphere's contact and lubrication forces (Newton's third law and the bookkeeping of the DEM), and
  // the branch-vector integrals of the contacts equal the mobile spheres' force integrals above the fixed
  // layer's kernel -- two data paths, one answer.
  using namespace rheobed::dns;
  const std::string file = std::string(RHEOBED_SOURCE_DIR) + "/datasets/scenes/bed_reduced.h5";
  std::int64_t step = 0;
  double time = 0;
  DemState state = read_dem_checkpoint(file, step, time);
  DemOptions o;
  o.length_x = 0.01, o.height = 0.04, o.length_z = 0.005;
  o.collision_time = 4e-4;
  Dem dem(state, o);
  dem.record_contacts(true);
  dem.advance(2e-5, 1);
  const ParticleSet all = dem.gather();
  const std::vector<Dem::ContactForce> contacts = dem.gather_contacts();
  ASSERT_GT(contacts.size(), all.size());
  std::vector<Vec3> fn(all.size()), ft(all.size());
  for (const auto& c : contacts) {
    fn[static_cast<std::size_t>(c.first)] += c.normal, ft[static_cast<std::size_t>(c.first)] += c.tangential;
    if (c.second >= 0)
      fn[static_cast<std::size_t>(c.second)] -= c.normal,
          ft[static_cast<std::size_t>(c.second)] -= c.tangential;
  }
  double scale = 0;
  for (std::size_t i = 0; i < all.size(); ++i) scale = std::max(scale, norm(all.f_gravity[i]));
  for (std::size_t i = 0; i < all.size(); ++i) {
    ASSERT_EQ(all.id[i], static_cast<std::int64_t>(i));
    if (all.fixed[i]) continue;  // the DEM computes no forces on fixed spheres
    EXPECT_NEAR(norm(fn[i] - all.f_normal[i]), 0.0, 1e-12 * scale)
        << i;  // mutation tried: pair records with -F_n -> fails
    EXPECT_NEAR(norm(ft[i] - all.f_tangential[i]), 0.0, 1e-12 * scale) << i;
  }
  Snapshot s = read_snapshot(file);
  const auto tmp = std::filesystem::temp_directory_path() / "rheobed_branch_snapshot.h5";
  SnapshotInfo info = s.header;
  write_particle_snapshot(tmp, all, info, &contacts);
  s = read_snapshot(tmp);
  std::filesystem::remove(tmp);
  ASSERT_TRUE(s.contacts.has_value());
  ASSERT_EQ(s.contacts->size(), contacts.size());
  AnalysisOptions opt;
  opt.exclude_below_y_ref = 0;
  WindowAverage avg(s, opt);
  avg.add(s);
  const auto p = avg.full_profile();
  const auto y = p.column("y_m"), pc = p.column("p_contact_pa"), pb = p.column("p_contact_branch_pa"),
             tc = p.column("tau_contact_pa"), tb = p.column("tau_contact_branch_pa"), pp = p.column("p_p_pa");
  double top_fixed = 0;
  for (std::size_t i = 0; i < all.size(); ++i)
    if (all.fixed[i]) top_fixed = std::max(top_fixed, all.x[i].y);
  int checked = 0;
  for (std::size_t j = 0; j < y.size(); ++j) {
    if (y[j] < top_fixed + avg.kernel().half_width()) continue;
    ++checked;
    EXPECT_NEAR(pb[j], pc[j], 1e-9 * pp.front()) << y[j];  // mutation tried: branch sign flipped -> fails
    EXPECT_NEAR(tb[j], tc[j], 1e-9 * pp.front()) << y[j];
  }
  EXPECT_GT(checked, 100);
}

// The steady discrete channel flow of the solver's scheme (second differences, no slip by a ghost value
// -u at the top wall) above a porous layer held at rest: rows j < j_b are 0, the first fluid row j_b has
// the layer's 0 below it. Solved by the Thomas algorithm.
std::vector<double> discrete_channel(int ny, int jb, double dy, double f, double eta) {
  const int m = ny - jb;
  std::vector<double> a(m, 1), b(m, -2), c(m, 1), r(m, -f * dy * dy / eta), u(ny, 0);
  b[m - 1] = -3;  // the ghost -u at the top wall
  for (int i = 1; i < m; ++i) {
    const double w = a[i] / b[i - 1];
    b[i] -= w * c[i - 1], r[i] -= w * r[i - 1];
  }
  std::vector<double> x(m);
  x[m - 1] = r[m - 1] / b[m - 1];
  for (int i = m - 2; i >= 0; --i) x[i] = (r[i] - c[i] * x[i + 1]) / b[i];
  for (int i = 0; i < m; ++i) u[jb + i] = x[i];
  return u;
}

TEST(DepthProfiles, ManufacturedChannelFlowClosesTheXBalanceAboveTheLayer) {
  // The exact discrete steady flow above a porous layer of fixed spheres at rest: above the layer (and a
  // kernel away from it and from the top wall) the viscous stress is the external stress eta du/dy|_L +
  // f (L - y) to round-off, every particle term vanishes and the residual is 0. With h/dy an integer the
  // smoothing of the linear face stress is exact (the Roma delta's partition of unity and first moment).
  const int nx = 8, ny = 96, nz = 8, jb = 24;
  const double dy = 1.25e-4, d = 8 * dy, L = ny * dy, f = 675, eta = 0.122;
  std::vector<std::array<double, 3>> x;
  for (int i = 0; i < 1; ++i)
    for (int j = 0; j < 2; ++j) x.push_back({0.5 * d, (j + 0.5) * d * 1.2, 0.5 * d});
  Snapshot s = spheres({nx * dy, L, nz * dy}, x, 0.5 * d);
  for (auto& v : s.particles.fixed) v = 1;
  s.header.cells = {nx, ny, nz};
  s.header.fluid_viscosity = eta;
  s.header.fluid_density = 1000;
  s.header.body_force_x = f;
  FluidField fl;
  fl.cells = {nx, ny, nz};
  fl.spacing = {dy, dy, dy};
  const std::vector<double> u = discrete_channel(ny, jb, dy, f, eta);
  fl.u.assign(static_cast<std::size_t>(nx * ny * nz), 0);
  fl.v.assign(fl.u.size(), 0);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) fl.u[static_cast<std::size_t>((k * ny + j) * nx + i)] = u[j];
  s.fluid = fl;
  AnalysisOptions o;
  o.exclude_below_y_ref = 0;
  WindowAverage avg(s, o);
  avg.add(s);
  const auto p = avg.full_profile();
  const auto y = p.column("y_m"), tau = p.column("tau_pa"), visc = p.column("tau_viscous_pa"),
             res = p.column("tau_residual_pa"), uf = p.column("u_f_m_s");
  const double w = avg.kernel().half_width(), scale = f * L;
  int checked = 0;
  for (std::size_t j = 0; j < y.size(); ++j) {
    if (y[j] < jb * dy + w || y[j] > L - w) continue;
    ++checked;
    // mutation tried: the top wall's shear from the full cell (u/dy, not u/(dy/2)) -> fails
    EXPECT_NEAR(visc[j], tau[j], 1e-11 * scale) << y[j];
    EXPECT_NEAR(res[j], 0.0, 1e-11 * scale) << y[j];
    EXPECT_GT(uf[j], 0.0);
  }
  EXPECT_GT(checked, 30);
  // The stress is f(y_0 - y) with the slope of the body force.
  std::size_t a = 0, b = 0;
  for (std::size_t j = 0; j < y.size(); ++j)
    if (y[j] >= jb * dy + w && y[j] <= L - w) (a == 0 ? a : b) = j;
  EXPECT_NEAR((visc[b] - visc[a]) / (y[b] - y[a]), -f, 1e-9 * f);
}

TEST(DepthProfiles, IndicatorLeavesTheSpheresOutOfTheFluidAverage) {
  // u = 1 at the u points outside a sphere and 5 inside it (the IBM's interior fluid is not the fluid
  // phase): the fluid-phase velocity is 1 at every height. The inside test here is the test's own.
  const int n = 32;
  const double dy = 1e-4, d = 16 * dy, L = n * dy, c = 0.5 * L, R = 0.5 * d;
  Snapshot s = spheres({L, L, L}, {{c, c, c}}, R);
  s.header.cells = {n, n, n};
  s.header.fluid_viscosity = 1;
  s.header.fluid_density = 1000;
  FluidField fl;
  fl.cells = {n, n, n};
  fl.spacing = {dy, dy, dy};
  fl.u.assign(static_cast<std::size_t>(n * n * n), 1.0);
  fl.v.assign(fl.u.size(), 0.0);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double rx = i * dy - c, ry = (j + 0.5) * dy - c, rz = (k + 0.5) * dy - c;
        if (rx * rx + ry * ry + rz * rz < R * R) fl.u[static_cast<std::size_t>((k * n + j) * n + i)] = 5.0;
      }
  s.fluid = fl;
  AnalysisOptions o;
  o.kernel_width_d_p = 0.4;
  o.exclude_below_y_ref = 0;
  WindowAverage avg(s, o);
  avg.add(s);
  const auto p = avg.full_profile();
  for (double v : p.column("u_f_m_s")) EXPECT_NEAR(v, 1.0, 1e-12);  // mutation tried: no indicator -> fails
}

// A shear band over a bed at rest, manufactured: touching spheres on a simple cubic lattice (a = d_p =
// 1 mm, 20 layers), the layer at y_j moving at a (y_j - y_s) above y_s = 8 mm and at rest below it
// (a = 0.05 1/s), the same at t = 0 and t = T. The truth is the lattice's own strain a T, not the analysis:
// with T = 1 s the layers above y_s are strained by 0.05 > 0.01 and those more than a kernel and a radius
// below it by exactly 0, so the static base ends within a kernel and a radius of y_s; with T = 0.1 s no row
// reaches 0.01 and the base extends far above y_s. The fluid's rate is not the criterion: a pore flow
// sheared everywhere (u_f = a y) changes nothing. One snapshot strains nothing: no column.
Snapshot shear_band(double time_s, double y_s, double a) {
  const double d = 1e-3;
  const int nx = 4, ny = 20, nz = 3;
  std::vector<std::array<double, 3>> x;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k) x.push_back({(i + 0.5) * d, (j + 0.5) * d, (k + 0.5) * d});
  Snapshot s = spheres({nx * d, ny * d, nz * d}, x, 0.5 * d);
  for (std::size_t n = 0; n < x.size(); ++n) s.particles.u[n] = {a * std::max(0.0, x[n][1] - y_s), 0, 0};
  s.header.time_s = time_s;
  // A fluid sheared at the same rate a over the whole depth, the bed's base included.
  const int m = 8;
  s.header.cells = {nx * m, ny * m, nz * m};
  s.header.fluid_viscosity = 0.122;
  s.header.fluid_density = 1000;
  FluidField fl;
  fl.cells = s.header.cells;
  fl.spacing = {d / m, d / m, d / m};
  fl.u.assign(static_cast<std::size_t>(nx * m * ny * m * nz * m), 0);
  fl.v.assign(fl.u.size(), 0);
  for (int k = 0; k < nz * m; ++k)
    for (int j = 0; j < ny * m; ++j)
      for (int i = 0; i < nx * m; ++i)
        fl.u[static_cast<std::size_t>((k * ny * m + j) * nx * m + i)] = a * (j + 0.5) * d / m;
  s.fluid = fl;
  return s;
}

TEST(DepthProfiles, TheStaticBaseIsTheRowsStrainedLessThanTheThresholdOverTheWindow) {
  const double y_s = 8e-3, a = 0.05;
  AnalysisOptions o;
  o.exclude_below_y_ref = 0;
  auto window = [&](double T) {
    const Snapshot s0 = shear_band(0.0, y_s, a), s1 = shear_band(T, y_s, a);
    WindowAverage avg(s0, o);
    avg.add(s0);
    avg.add(s1);
    return std::make_pair(avg.full_profile(), avg.kernel().half_width());
  };
  const auto [p1, w] = window(1.0);
  ASSERT_TRUE(p1.has_column("static_bed"));
  const double h1 = p1.scalars.at("h_s_m"), R = 0.5e-3;
  // Mutation tried: the fluid's rate as the criterion: h_s = 0.15 mm and this fails.
  EXPECT_GT(h1, y_s - w - R);
  EXPECT_LT(h1, y_s + w + R);
  const auto y = p1.column("y_m"), still = p1.column("static_bed");
  for (std::size_t j = 0; j < y.size(); ++j) EXPECT_EQ(still[j], y[j] <= h1 ? 1.0 : 0.0) << y[j];
  // A tenth of the window: the same rates, a tenth of the strain. Mutation tried: the criterion on the rate
  // |gamma_dot| < strain (window_s left out): h_s stays at y_s and this fails.
  const auto [p01, w01] = window(0.1);
  EXPECT_GT(p01.scalars.at("h_s_m"), y_s + 2 * w01);
  // One snapshot: no window, no column.
  const Snapshot s0 = shear_band(0.0, y_s, a);
  WindowAverage one(s0, o);
  one.add(s0);
  EXPECT_FALSE(one.full_profile().has_column("static_bed"));
  EXPECT_FALSE(one.full_profile().scalars.contains("h_s_m"));
  // Two snapshots at one time: a window of zero length strains nothing either (mutation tried: the guard on
  // the snapshot count instead of the span: every row's strain is 0, the whole bed is flagged static and
  // this fails).
  WindowAverage twice(s0, o);
  twice.add(s0);
  twice.add(s0);
  EXPECT_FALSE(twice.full_profile().has_column("static_bed"));
  EXPECT_FALSE(twice.full_profile().scalars.contains("h_s_m"));
}

// The rheology columns' rate: the fluid's by default (the paper's), the particles' with Rate::particles; both
// rates are written beside it. The truth is the construction: the fluid shears at a everywhere, the spheres
// at a above y_s and not at all below.
TEST(DepthProfiles, TheRheologyRateIsTheFluidsOrTheParticlesAsAsked) {
  const double y_s = 8e-3, a = 0.05, eta = 0.122;
  auto profile = [&](AnalysisOptions::Rate rate) {
    AnalysisOptions o;
    o.exclude_below_y_ref = 0;
    o.rate = rate;
    const Snapshot s0 = shear_band(0.0, y_s, a), s1 = shear_band(1.0, y_s, a);
    WindowAverage avg(s0, o);
    avg.add(s0);
    avg.add(s1);
    return std::make_pair(avg.full_profile(), avg.kernel().half_width());
  };
  const auto [fluid, w] = profile(AnalysisOptions::Rate::fluid);
  const auto [particles, w2] = profile(AnalysisOptions::Rate::particles);
  EXPECT_EQ(fluid.scalars.at("rate_particles"), 0.0);
  EXPECT_EQ(particles.scalars.at("rate_particles"), 1.0);
  const double R = 0.5e-3, top = 20e-3;
  const auto y = fluid.column("y_m");
  int base = 0, flowing = 0;
  for (std::size_t j = 0; j < y.size(); ++j) {
    const bool in_base = (y[j] > w + R) && (y[j] < y_s - w - R);
    const bool in_flow = (y[j] > y_s + w + R) && (y[j] < top - w - R);
    if (!in_base && !in_flow) continue;
    base += in_base, flowing += in_flow;
    // Mutation tried: options.rate ignored (the fluid's rate always): the particles' base rows read a and
    // this fails.
    EXPECT_NEAR(particles.column("gamma_dot_1_s")[j], in_base ? 0.0 : a, 1e-6 * a) << y[j];
    EXPECT_NEAR(fluid.column("gamma_dot_1_s")[j], a, 1e-3 * a) << y[j];
    for (const auto* p : {&fluid, &particles}) {
      EXPECT_EQ(p->column("gamma_dot_f_1_s")[j], fluid.column("gamma_dot_1_s")[j]) << y[j];
      EXPECT_EQ(p->column("gamma_dot_p_1_s")[j], particles.column("gamma_dot_1_s")[j]) << y[j];
      // J follows the chosen rate (mutation tried: J from the fluid's rate whatever the option: fails).
      const double g = p->column("gamma_dot_1_s")[j], pp = p->column("p_p_pa")[j];
      ASSERT_GT(pp, 0) << y[j];
      if (g != 0) {
        EXPECT_NEAR(p->column("J")[j], eta * std::abs(g) / pp, 1e-12) << y[j];
      } else {
        EXPECT_FALSE(p->column("J")[j] > 0) << y[j];  // no rate, no J (NaN)
      }
    }
  }
  EXPECT_GT(base, 10);
  EXPECT_GT(flowing, 10);
}

TEST(DepthProfiles, AStaticBaseStartsAtTheBottomRow) {
  const std::vector<double> y = {0, 1, 2, 3, 4}, rest = {0, 0, 0, 1, 1}, moving = {1, 0, 0, 0, 0},
                            gap = {0, kNaN, 0, 0, 1};
  EXPECT_EQ(static_base_top(y, rest, 0.05, 0.01), 2.0);
  // The bottom row strained: no base, even with rows at rest above it (mutation tried: skipping strained
  // rows instead of stopping at the first -> 4 here).
  EXPECT_TRUE(std::isnan(static_base_top(y, moving, 0.05, 0.01)));
  EXPECT_EQ(static_base_top(y, gap, 0.05, 0.01), 0.0);  // a row without a rate ends the base
  rheobed::rheology::Profile p;
  p.set_column("y_m", y);
  flag_static_base(p, kNaN, 0.01);
  for (double v : p.column("static_bed")) EXPECT_EQ(v, 0.0);
  flag_static_base(p, 2.5, 0.01);
  EXPECT_EQ(std::vector<double>(p.column("static_bed").begin(), p.column("static_bed").end()),
            (std::vector<double>{1, 1, 1, 0, 0}));
}

}  // namespace

// The window's time weights (dns-profiles): the trapezoidal rule over uneven times sums to the span and
// integrates a linear function exactly; a single sample, or samples at one time, weigh 1 each. Mutation
// tried: equal weights (the linear integral's EXPECT fails: 0.5 * (t_0 + t_n) != the mean of the samples
// for uneven times).
TEST(Analysis, TrapezoidWeightsIntegrateLinearFunctionsOverUnevenTimes) {
  const std::vector<double> t = {0.1, 0.15, 0.3, 0.32, 0.5};
  const std::vector<double> w = rheobed::dns::analysis::trapezoid_weights(t);
  ASSERT_EQ(w.size(), t.size());
  double sum = 0, integral = 0;
  for (std::size_t i = 0; i < t.size(); ++i) sum += w[i], integral += w[i] * (2 * t[i] + 1);
  EXPECT_NEAR(sum, 0.4, 1e-15);
  EXPECT_NEAR(integral, (0.5 * 0.5 + 0.5) - (0.1 * 0.1 + 0.1), 1e-15);  // integral of 2t + 1
  EXPECT_EQ(rheobed::dns::analysis::trapezoid_weights({0.2}), std::vector<double>{1.0});
  EXPECT_EQ(rheobed::dns::analysis::trapezoid_weights({0.2, 0.2}), (std::vector<double>{1.0, 1.0}));
  EXPECT_TRUE(rheobed::dns::analysis::trapezoid_weights({}).empty());
}
