// Double-averaged depth profiles and stress balances of a run-dns output (DESIGN.md §5 "Analysis"; the
// paper's §3-4: eq:cg_general, eq:averaging_operator, eq:fx_stress, eq:py_stress, eq:particle_pressure),
// turned into a rheology Profile (DESIGN.md §3) that fit-rheology reads.
//
// Particles (every snapshot): coarse grained with the mirrored Roma kernel of depth_kernel.hpp, averaged
// over x and z exactly (sums over particles of the 1-D kernel) and over the snapshots of the window with
// the weights add() is given (dns-profiles: the trapezoidal rule over their times):
//   phi        point-particle coarse graining sum_p V_p W(y - y_p)/(L_x L_z) (the paper's eq:cg_general):
//              the Profile's phi, the interface h_p (at phi = interface_phi, 0.05 after Biegert 2017) and
//              p_p use it, so that p_p = (rho_p - rho_f)|g| integral_y^L phi exactly;
//   phi_slice  the exact sphere slices pi(R^2 - (y - y_p)^2)/(L_x L_z) smoothed by the same kernel: the
//              same integral, a variance larger by R^2/5 per sphere (tests/dns/test_analysis.cpp);
//   u_p        <phi u_x>/<phi> (all particles, the fixed ones at rest included);
//   integrals  integral_y^L <F^cg> dy = sum_p F_p above(y; y_p)/(L_x L_z), in closed form.
// Fluid (snapshots with /fluid, on the staggered grid): plane averages on the grid's rows (u) and faces
// (the shear stress at the xy-edges, where du/dy and dv/dx both live), with the indicator gamma (1 outside
// every sphere, 0 inside) at those points; then smoothed onto the output grid by the same kernel (the
// paper smooths its grid data with the coarse-graining radius too), so that every term of the balance is
// filtered alike.
//
// x-balance (forces ON particles; control volume from y to the top wall; derived in docs/dns-profiles.md,
// the paper's signs corrected as DESIGN.md says):
//   tau_ext = eta <du/dy>|_L + f_x (L - y)                                        (tau_pa)
//           = tau_viscous + tau_viscous_interior + tau_convective + tau_fluid_acceleration
//             + tau_lubrication + tau_contact + tau_particle_acceleration + tau_fixed_hydro + tau_residual
//   tau_viscous            eta <gamma (du/dy + dv/dx)>           (the fluid phase; the paper's)
//   tau_viscous_interior   eta <(1 - gamma)(du/dy + dv/dx)>      (inside the spheres: the IBM interior term)
//   tau_convective         -rho_f <u v>
//   tau_fluid_acceleration rho_f d/dt integral_y^L <u> dy        (last minus first snapshot of the window)
//   tau_lubrication        -integral_y^L <F_l,x^cg>              (mobile particles)
//   tau_contact            -integral_y^L <(F_n + F_t)_x^cg>      (mobile particles)
//   tau_particle_acceleration  integral_y^L <((1 - rho_f/rho_p) m a_x)^cg>, m a = F_h + F_c + F_l from the
//                          snapshot's forces (the inner fluid moving with the sphere removed)
//   tau_fixed_hydro        integral_y^L <F_h,x^cg> over the fixed particles (momentum they take out)
//   tau_hydro_moments      sum_p (D_xy,p dC/dy_p + Q_yy,x,p/2 d2C/dy_p^2)/(L_x L_z) with the first moment
//                          D_xy = sum_l r_l,y F_l,x and the second Q_yy,x = sum_l r_l,y^2 F_l,x of the
//                          markers' force (snapshots with /particles/D_hydro, Q_hydro_yy; all particles): the
//                          markers act on the sphere's surface, not at its centre, and the top layer of a
//                          sheared bed takes its drag on its upper side. The next terms of the Taylor
//                          expansion of C(y; y_p + r) in r; without them the residual carries them
//                          (docs/dns-profiles.md)
//   tau_hydro_pa = tau_viscous + tau_lubrication (the paper's "hydrodynamic stress").
// y-balance (mobile particles): p_p = -integral_y^L <F_g,y^cg> (the submerged bed weight; F_g includes the
// buoyancy) = p_contact + p_hydro + p_lubrication + p_residual, with p_residual the particles' acceleration.
// Branch-vector cross-check (snapshots with /contacts): each contact's force f (normal + tangential, on
// `first`, at y_a) with its branch to y_e (the partner's centre or the wall's contact point) adds
// f [above(y; y_a) - above(y; y_e)]: the line integral of the kernel along the branch (Weinhart et al.
// 2012), in closed form. tau_contact_branch_pa and p_contact_branch_pa, in the balance's signs, equal
// tau_contact_pa and p_contact_pa above the fixed layer's kernel when the per-contact and the per-particle
// forces agree; they include the contacts with fixed spheres and walls, which the mobile-particle sums
// leave to the region below. (A coupled run records the last DEM sub-step's contacts, its particle forces
// are averaged over the step's sub-steps: there the two agree to the sub-steps' fluctuation.)
// A dry run (no /fluid) has no fluid terms: u_f is NaN, gamma_dot = du_p/dy, tau = tau_contact +
// tau_lubrication.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "rheobed/base/particle_snapshot.hpp"
#include "rheobed/dns/analysis/depth_kernel.hpp"
#include "rheobed/rheology/profile.hpp"

namespace rheobed::dns::analysis {

// The /fluid group of a snapshot: u at (i dx, (j+1/2) dy, (k+1/2) dz), v at ((i+1/2) dx, j dy, (k+1/2) dz),
// arrays of cells[2] x cells[1] x cells[0] values, x fastest; v at j = 0 is the bottom wall.
struct FluidField {
  std::array<std::int64_t, 3> cells{0, 0, 0};
  std::array<double, 3> spacing{0, 0, 0};
  std::vector<double> u, v;
};

// What the balances take from one snapshot's fluid: plane averages over x and z on the grid's rows (cells[1]
// values at the u points) and faces (cells[1] + 1 at the xy-edges, j = 0 the bottom wall), with the
// indicator gamma (0 inside a sphere) from the snapshot's particles:
//   rows   gamma = <gamma>, gamma_u = <gamma u>, u = <u>
//   faces  shear_all = <du/dy + dv/dx>, shear_fluid = <gamma (du/dy + dv/dx)>, uv = <u v>
// A snapshot's /fluid reduces to these; a reduced snapshot (write_reduced_snapshot: /fluid_planes instead
// of /fluid) gives the same profile, bit for bit, at a thousandth of the size: datasets/dns bundles them.
struct FluidPlanes {
  std::vector<double> gamma, gamma_u, u;
  std::vector<double> shear_all, shear_fluid, uv;
};
FluidPlanes fluid_planes(const FluidField& f, const base::ParticleRecords& p);

struct Snapshot {
  std::filesystem::path path;
  base::SnapshotHeader header;
  base::ParticleRecords particles;               // empty when the snapshot has no /particles
  std::optional<base::ContactRecords> contacts;  // /contacts, when the snapshot has them
  std::optional<FluidField> fluid;               // /fluid
  std::optional<FluidPlanes> planes;             // or /fluid_planes (a reduced snapshot)
};
// InputError naming the file and the field for anything that does not follow the schema.
Snapshot read_snapshot(const std::filesystem::path& path);
// The snapshot with its fluid reduced to /fluid_planes (header, /particles and /contacts as they are),
// written atomically.
void write_reduced_snapshot(const std::filesystem::path& path, const Snapshot& snapshot);

struct AnalysisOptions {
  double kernel_width_d_p = 1.5;      // the kernel's half support in particle diameters (the paper's |r|)
  double dy_d_p = 0.1;                // output spacing in particle diameters
  double interface_phi = 0.05;        // h_p where phi crosses it from above (Biegert 2017)
  double exclude_below_y_ref = 0.68;  // Profile rows below this times y_ref are left out (the paper)
  double y_ref_m = 0.0;               // reference length; 0: L_y/3 (the paper's y_ref = 10 d_p = L_y/3)
  bool keep_above_interface = false;  // profile(): also the rows above h_p (the clear fluid: mu, J -> inf)
  // The static base: the rows from the bottom up whose particles' shear strain over the window,
  // |gamma_dot_p| (t1 - t0) with gamma_dot_p = du_p/dy (column gamma_dot_p_1_s),
  // stays below this (column static_bed = 1, scalar h_s_m its top; see static_base_top). 0: no column.
  double static_strain = 0.01;
  // The rate of the rheology columns (gamma_dot_1_s, and J, eta_s, eta_n from it): the fluid's
  // d<u_f>/dy (the paper's, §4: "gamma_dot = d<u_f>/dy") or the particles' du_p/dy. The Profile carries
  // both beside it (gamma_dot_f_1_s with a fluid, gamma_dot_p_1_s). Why a choice: the immersed boundary
  // leaks, and in a bed slower than its leak the pore fluid's rate is the leak's, not the bed's (the
  // reduced bed's static base: pore fluid 0.32 mm/s, 26 times Darcy's, over spheres at 0.008 mm/s;
  // docs/closed-loop.md "The pore flow"). The image method measures only the particles' rate. A dry run
  // has the particles' rate either way.
  enum class Rate { fluid, particles };
  Rate rate = Rate::fluid;
};

// The top of the static base: the highest y of the contiguous rows from the bottom whose accumulated shear
// strain |gamma_dot| window_s (the particles' rate: full_profile passes du_p/dy) is below `strain`, or NaN
// when the bottom row already exceeds it (or is not finite). A bed at rest there carries a solid's stress
// state, any tau/p_p below its yield, and its gamma_dot is creep and sampling noise, not a flow's rate: the
// image method flags the same rows (reconstruct's static_bed below h_s) and fit-rheology leaves them out. Why
// a strain and not a rate: a granular contact network rearranges after a strain of order 0.1 to 1, so a row
// strained by less than 1 % over the window has not flowed in it, whatever the window's length; a longer
// window lets slower rows count as flowing, as the quasi-static limit J -> 0 asks. Why contiguous from the
// bottom: the bed's shear rate grows with height, and a row of the clear fluid or the interface with a zero
// crossing of gamma_dot is no base.
double static_base_top(std::span<const double> y, std::span<const double> gamma_dot, double window_s,
                       double strain);
// Sets the Profile's column static_bed (1 at and below h_s, 0 above; all 0 for a NaN h_s) and its scalars
// h_s_m and static_strain. dns-profiles flags each time block by the whole window's h_s: a block is a
// replicate of the window, and its own quarter of the window's strain would call more rows static.
void flag_static_base(rheology::Profile& profile, double h_s, double strain);

// paper_run.reference_height_m of a run's resolved scene.toml, or 0 when the scene has none (a scene
// without [paper_run], or one that leaves y_ref at L_y/3); InputError naming the file for unreadable TOML
// and the key for a value that is not a finite length > 0.
double scene_reference_height(const std::filesystem::path& scene_toml);

// Averages the snapshots of one window. The first snapshot fixes the domain; every later one must match it
// (and have /fluid if the first has it).
class WindowAverage {
 public:
  WindowAverage(const Snapshot& first, const AnalysisOptions& options);
  // `weight`: the snapshot's share of the window's time (dns-profiles: the trapezoidal rule over the
  // snapshots' times; see trapezoid_weights). Every sum is weighted by it and the profile divides by their
  // total, so that the time means of the terms agree with the fluid acceleration term
  // rho_f [integral <u>(t_last) - integral <u>(t_first)]/(t_last - t_first), which is exact for the time
  // integral: with equal weights a window that starts in a transient does not close (the narrowed bed's
  // Re17 window: 15 % of sigma_ref against 1.0 % with the trapezoidal rule, docs/dns-profiles.md).
  void add(const Snapshot& snapshot, double weight = 1.0);
  std::size_t snapshots() const { return count_; }
  // The full-depth profile: every column and scalar above, every row of the output grid.
  rheology::Profile full_profile() const;
  // full_profile() without the rows below exclude_below_y_ref y_ref and, unless keep_above_interface, those
  // above h_p: the Profile fit-rheology reads.
  rheology::Profile profile() const;
  const DepthKernel& kernel() const { return kernel_; }
  const std::vector<double>& y() const { return y_; }

 private:
  void add_particles(const base::ParticleRecords& p);
  void add_fluid(const FluidPlanes& f);
  void add_contacts(const base::ContactRecords& c, const base::ParticleRecords& p, const std::string& source);

  AnalysisOptions options_;
  base::SnapshotHeader header_;
  double d_p_ = 0, area_ = 0, length_ = 0;
  DepthKernel kernel_;
  std::vector<double> y_;
  std::size_t count_ = 0;
  double t_first_ = 0, t_last_ = 0, body_force_sum_ = 0, rho_p_ = 0;
  double w_ = 1, weight_sum_ = 0;  // the current snapshot's weight, and the window's total
  // Particle sums over snapshots, on the output grid (not yet divided by area or count).
  std::vector<double> phi_, phi_slice_, phi_u_;
  enum Integral { kWeight, kContactX, kLubX, kAccelX, kFixedHydroX, kContactY, kHydroY, kLubY, kIntegrals };
  std::array<std::vector<double>, kIntegrals> above_;
  std::vector<double> tau_branch_, p_branch_;  // the branch-vector integrals (snapshots with /contacts)
  std::size_t with_contacts_ = 0;
  std::vector<double> dipole_;  // sum of D_xy dC/dy_p + Q/2 d2C/dy_p^2 (snapshots with D_hydro)
  std::size_t with_dipoles_ = 0;
  // Fluid sums over snapshots on the grid's rows (ny) and faces (ny + 1).
  bool fluid_ = false;
  std::vector<double> rows_gamma_, rows_gamma_u_, faces_shear_fluid_, faces_shear_all_, faces_uv_;
  std::vector<double> first_u_, last_u_;  // <u> on the rows at the window's first and last snapshots
  std::int64_t ny_ = 0;
  double dy_grid_ = 0;
};

// The snapshots of a run directory: DIR/snapshots/snap_*.h5 by step, with their times (InputError for a
// directory that is not a run: no scene.toml or no snapshots/).
struct SnapshotEntry {
  std::filesystem::path path;
  double time_s;
  std::int64_t step;
};
std::vector<SnapshotEntry> list_snapshots(const std::filesystem::path& run_dir);

// The trapezoidal rule's weights of samples at increasing times: (t_1 - t_0)/2, (t_2 - t_0)/2, ...,
// (t_n - t_{n-1})/2; one sample (or samples at one time) weighs 1.
std::vector<double> trapezoid_weights(const std::vector<double>& times);

}  // namespace rheobed::dns::analysis
