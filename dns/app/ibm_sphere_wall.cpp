// ibm-sphere-wall: Gondret, Lance & Petit (2002)'s steel sphere falling onto a wall in a viscous liquid
// (St 27 and 152), by the coupled IBM-DEM engine (coupling.hpp: immersed boundaries, the adaptive collision
// model, lubrication below 2 lambda), against the measured rebound (gondret2002_rebound_trajectories.csv)
// and Biegert et al. (2017)'s simulation of it (biegert2017_gondret_simulated_trajectories.csv).
//   ibm-sphere-wall --case St27 [--cells-per-diameter 10] [--reference DIR] [--out F]
// The box (walls on every side) is reduced from the experiment's tank: --width-diameters (default 10) and a
// release gap of --release-diameters (default 12, PARTIES' St 27 set-up: 0.075 m above the wall); the
// impact Stokes number reached is printed beside the case's. --startup-gap-diameters G prescribes the
// case's velocity until the gap is G D, as PARTIES' Gondret cases do (startup_init, startup_velocity).
// Last line: sphere_wall case=C dp_cells=N st_impact=<St> peak_gap_over_d=<h/D> peak_exp_over_d=<h/D>
//            peak_error=<rel> peak_biegert_over_d=<h/D> seconds=<wall>
#include <mpi.h>
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "rheobed/base/atomic_file.hpp"
#include "rheobed/base/error.hpp"
#include "rheobed/base/program.hpp"
#include "rheobed/dns/coupling.hpp"
#include "rheobed/dns/spectral_solver.hpp"

namespace {
using namespace rheobed::dns;

// ../shared/reference/gondret2002_case_parameters.csv (waLBerla's encoding of Gondret et al. 2002): impact
// Reynolds number, fluid density and viscosity, sphere density and diameter; t_ref of PARTIES' plots
// (the time unit of Biegert's curves).
struct Case {
  double re, rho_f, mu, rho_p, d, t_ref;
};
const std::map<std::string, Case> kCases = {{"St27", {30, 965, 100e-3, 7800, 6e-3, 0.024731}},
                                            {"St152", {164, 935, 10e-3, 7800, 3e-3, 0.017487424}}};

// Rows (t, gap/D) of `label` from a reference CSV whose columns are case, t, gap; t and gap scaled.
std::vector<std::pair<double, double>> read_curve(const std::string& path, const std::string& label,
                                                  double t_scale, double gap_scale) {
  std::ifstream in(path);
  if (!in) throw rheobed::base::InputError(path, "file", "a readable CSV (case,t,gap)");
  std::vector<std::pair<double, double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("case", 0) == 0) continue;
    std::stringstream s(line);
    std::string c, t, g;
    std::getline(s, c, ',');
    std::getline(s, t, ',');
    std::getline(s, g, ',');
    if (c == label) rows.emplace_back(std::stod(t) * t_scale, std::stod(g) * gap_scale);
  }
  if (rows.empty()) throw rheobed::base::InputError(path, "case", "rows of case " + label);
  return rows;
}

// The highest gap of the first rebound: after t >= 0 (the first contact), until the gap falls back to zero.
double first_rebound_peak(const std::vector<std::pair<double, double>>& curve) {
  double peak = 0;
  bool rising = false;
  for (const auto& [t, g] : curve) {
    if (t < 0) continue;
    if (g > 0.02) rising = true;
    if (rising && g <= 0) break;
    peak = std::max(peak, g);
  }
  return peak;
}
}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  std::string name = "St27", reference, out;
  double cells_per_diameter = 10, width = 10, release = 12, cfl = 0.4, retraction = 0.3;
  int substeps = 15;
  double collision_steps = 10, restitution = 0.97, lubrication_cells = 2, startup_gap = 0;
  bool dry_collisions = false, subtract_range = false, wall_exclusion = false;
  CLI::App app{"Gondret's sphere-wall rebound by the coupled IBM-DEM engine (one rank)"};
  app.add_option("--case", name, "St27 or St152")->check(CLI::IsMember({"St27", "St152"}));
  app.add_option("--cells-per-diameter", cells_per_diameter, "d_p/lambda")->check(CLI::Range(4.0, 40.0));
  app.add_option("--width-diameters", width, "box width in D (walls)")->check(CLI::Range(3.0, 40.0));
  app.add_option("--release-diameters", release, "release gap above the wall in D")
      ->check(CLI::Range(1.0, 40.0));
  app.add_option("--cfl", cfl, "u_impact dt/lambda")->check(CLI::Range(0.01, 1.0));
  app.add_option("--retraction", retraction, "markers retracted by this many cells")
      ->check(CLI::Range(0.0, 0.99));
  app.add_option("--substeps", substeps, "DEM sub-steps per fluid step")->check(CLI::Range(1, 1000));
  app.add_option("--collision-steps", collision_steps, "N_c: T_c = N_c dt")->check(CLI::Range(1.0, 100.0));
  app.add_option("--restitution", restitution, "e_dry")->check(CLI::Range(0.1, 1.0));
  app.add_option("--lubrication-range-cells", lubrication_cells,
                 "lubrication below this gap x lambda (0: off)")
      ->check(CLI::Range(0.0, 10.0));
  app.add_option("--startup-gap-diameters", startup_gap,
                 "hold the sphere at the case's impact velocity until its gap falls below this x D (PARTIES' "
                 "startup_init for these cases; 0: free fall from rest)")
      ->check(CLI::Range(0.0, 40.0));
  app.add_flag(
      "--lubrication-subtract-range", subtract_range,
      "the film minus its value at the range (Breugem 2010; dem.lubrication_model = \"subtract-range\")");
  app.add_flag("--dry-collisions", dry_collisions,
               "no hydrodynamic force on the sphere while a contact that started above St_crit lasts "
               "(PARTIES' DRY_COLLISION)");
  app.add_flag("--wall-exclusion", wall_exclusion,
               "leave out the markers within 1.5 lambda of the wall once the gap is below 2 lambda (PARTIES' "
               "LAG_MARKER_FLAG; [ibm] wall_exclusion)");
  app.add_option("--reference", reference, "directory holding the two reference CSVs");
  app.add_option("--out", out, "write t_s (from the first contact),gap_over_d,u_m_s here");
  const int code = rheobed::base::run_program("ibm-sphere-wall", app, argc, argv, [&] {
    const Case c = kCases.at(name);
    const double t0 = MPI_Wtime();
    Domain d;
    d.spacing = c.d / cells_per_diameter;
    const int across = fft_friendly_cells(width * cells_per_diameter);
    d.cells = {across, fft_friendly_cells((release + 4) * cells_per_diameter), across};
    d.boundary = {Boundary::kWall, Boundary::kWall, Boundary::kWall};
    FluidOptions fo;
    fo.density = c.rho_f;
    fo.viscosity = c.mu;
    const Slab slab = decompose(d, MPI_COMM_SELF);
    Fluid fluid(d, slab, fo);
    IbmOptions io;
    io.retraction = retraction;
    ImmersedBoundary ibm(d, slab, io);
    const double u_impact = c.re * c.mu / (c.rho_f * c.d), dt = cfl * d.spacing / u_impact;
    DemOptions dem_options;
    dem_options.length_x = d.length(0);
    dem_options.height = d.length(1);
    dem_options.length_z = d.length(2);
    dem_options.fluid_density = c.rho_f;
    dem_options.restitution = restitution;
    dem_options.collision_time = collision_steps * dt;
    dem_options.lubrication_viscosity = c.mu;
    dem_options.lubrication_range = lubrication_cells * d.spacing;
    dem_options.lubrication_subtract_range = subtract_range;
    dem_options.friction.reset();  // a normal impact
    ParticleSet sphere;
    const double R = 0.5 * c.d;
    sphere.add(0, {0.5 * d.length(0), R + release * c.d, 0.5 * d.length(2)}, R, c.rho_p);
    Dem dem(sphere, dem_options);
    CouplingOptions co;
    co.substeps = substeps;
    co.dry_collisions = dry_collisions;
    co.wall_exclusion = wall_exclusion;
    ParticleCoupling coupling(fluid, ibm, dem, co);
    std::vector<std::pair<double, double>> exp_curve, sim_curve;
    double peak_exp = std::nan(""), peak_biegert = std::nan(""), rebound_time = 0.05;
    if (!reference.empty()) {
      exp_curve = read_curve(reference + "/gondret2002_rebound_trajectories.csv", name, 1.0, 1.0 / c.d);
      sim_curve =
          read_curve(reference + "/biegert2017_gondret_simulated_trajectories.csv", name, c.t_ref, 1.0);
      peak_exp = first_rebound_peak(exp_curve);
      peak_biegert = first_rebound_peak(sim_curve);
      for (const auto& [t, g] : exp_curve)
        if (g == peak_exp) rebound_time = 2 * t;  // the rebound lasts about twice its rise
    }
    std::vector<std::pair<double, double>> curve;  // (t, gap/D)
    double t = 0, t_contact = std::nan(""), u_in = 0;
    const double t_max = 2 * (release * c.d) / (0.3 * u_impact);  // a sphere slower than 0.3 u: stop anyway
    std::vector<std::pair<double, double>> raw;
    std::vector<double> raw_u;  // the sphere's vertical velocity at the end of each step [m/s]
    bool prescribed = startup_gap > 0;
    if (prescribed) dem.particles().u[0] = {0, -u_impact, 0};
    while (t < t_max) {
      const double u_before = dem.particles().u[0].y;
      fluid.step(dt);
      t += dt;
      ParticleSet& p = dem.particles();
      // The prescribed approach (the force is unused), until the gap first falls below startup_gap: only
      // then (a sphere rebounding above it, St152, must not be pushed down again).
      if (prescribed && (p.x[0].y - R) / c.d > startup_gap) {
        p.u[0] = {0, -u_impact, 0};
        p.omega[0] = {};
      } else {
        prescribed = false;
      }
      const double gap = (p.x[0].y - R) / c.d;
      if (std::isnan(t_contact) && gap <= 0) {
        t_contact = t;
        u_in = -u_before;
      }
      raw.emplace_back(t, gap);
      raw_u.push_back(p.u[0].y);
      if (!std::isnan(t_contact) && t - t_contact > rebound_time) break;
    }
    for (const auto& [tt, g] : raw) curve.emplace_back(tt - (std::isnan(t_contact) ? 0 : t_contact), g);
    if (!out.empty()) {  // t from the first contact, as the references' (from the release before 2026-12-24)
      std::ostringstream csv;
      csv << "t_s,gap_over_d,u_m_s\n";
      for (std::size_t k = 0; k < curve.size(); ++k)
        csv << curve[k].first << ',' << curve[k].second << ',' << raw_u[k] << '\n';
      rheobed::base::write_text_atomically(out, csv.str());
    }
    const double peak = std::isnan(t_contact) ? std::nan("") : first_rebound_peak(curve);
    const double st = c.rho_p * u_in * c.d / (9 * c.mu);
    std::printf(
        "box %d x %d x %d cells (%.1f x %.1f x %.1f mm), dt %.3g s, %zu markers, %zu steps, sub-steps "
        "%d/%d/%d\n",
        d.cells[0], d.cells[1], d.cells[2], 1e3 * d.length(0), 1e3 * d.length(1), 1e3 * d.length(2), dt,
        ibm.markers(), raw.size(), coupling.substeps()[0], coupling.substeps()[1], coupling.substeps()[2]);
    std::printf("impact at t = %.4g s, u_in = %.4g m/s (the case's %.4g), St %.1f\n", t_contact, u_in,
                u_impact, st);
    std::printf(
        "sphere_wall case=%s dp_cells=%.4g st_impact=%.4g peak_gap_over_d=%.4f peak_exp_over_d=%.4f "
        "peak_error=%.4f peak_biegert_over_d=%.4f seconds=%.3g\n",
        name.c_str(), c.d / d.spacing, st, peak, peak_exp, peak / peak_exp - 1, peak_biegert,
        MPI_Wtime() - t0);
    return 0;
  });
  MPI_Finalize();
  return code;
}
