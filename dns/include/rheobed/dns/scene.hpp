// Scenes: the strict TOML description of one DNS run (DESIGN.md §5). Every key has a unit in its name and
// a documented default (the comments below are the reference; `run-dns --print-scene` prints the resolved
// scene). Unknown keys are errors with a "did you mean" hint; bad values are errors naming the key.
//
//   name = "poiseuille"                        # free text
//   [domain]
//   cells = [8, 32, 4]                         # cells per axis (required)
//   spacing_m = 0.03125                        # cubic cell size lambda (required)
//   boundaries = ["periodic", "wall", "periodic"]   # per axis: "periodic" or "wall" (default shown)
//   [walls]                                    # the y walls (optional)
//   lower_velocity_m_s = [0, 0, 0]             # tangential (x, z) components only
//   upper_velocity_m_s = [0, 0, 0]
//   [fluid]
//   density_kg_m3 = 1000.0                     # rho_f (default 1000)
//   viscosity_pa_s = 1e-3                      # eta_f (default 1e-3)
//   [driving]                                  # at most one of the two (default: no driving)
//   body_force_n_m3 = 0.0                      # F_x, > 0 drives +x
//   flow_rate_m2_s = 1e-4                      # held flux per unit width <int u dy> (needs y walls)
//   [time]
//   diffusion = "crank-nicolson"               # or "explicit"
//   cfl = 0.5                                  # convective CFL number
//   dt_s = 1e-3                                # fixed step (default: from the CFL number, and with
//                                              #   explicit diffusion the viscous limit 1.65 l^2/(12 nu))
//   max_dt_s = 1e-2                            # cap of the CFL step (default: 0.1 L_y^2/nu)
//   end_time_s = 1.0                           # required unless max_steps is given
//   max_steps = 1000                           # optional
//   [solver]
//   fft_planning = "estimate"                  # or "measure": faster plans (30 vs 44 ms per Poisson solve
//                                              #   on 128x192x64), stored as DIR/fftw_wisdom and reused on
//                                              #   restart so that restarts stay bit for bit
//   [initial]
//   kind = "rest"                              # rest | poiseuille | couette | shear_wave
//   amplitude_m_s = 1.0                        # shear_wave: u = A sin(2 pi n y/L_y)
//   periods = 1                                # shear_wave: n
//   [output]
//   series_every = 10                          # time-series row every N steps (and the last step)
//   snapshot_every = 0                         # field snapshot every N steps (0: only the last step)
//   checkpoint_every = 0                       # checkpoint every N steps (0: only at the end)
//   checkpoint_wall_s = 0                      # and/or every S seconds of wall time (0: off)
//   progress_every = 100                       # progress line every N steps
//
// Particle scenes (dry: no [fluid] table, so no fluid is built; on any number of MPI ranks: z-slabs,
// dem.hpp). The box is the domain: L_x = cells[0] spacing, L_y, L_z likewise, boundaries periodic,
// wall, periodic; time.dt_s is the DEM step (required); outputs: snapshots/snap_NNNNNNNN.h5 (/particles,
// particle_io.hpp) + particles.xmf, series.h5, checkpoint.h5 with the contact history, scene.toml.
//   [particles]
//   initial = "bed.h5"                         # the particles: a snapshot or bed file, relative to the scene
//   relax_overlaps = false                     # true: push initially overlapping spheres apart (else
//   refused) [bed]                                      # ... or generate a bed (bed.hpp) and write
//   DIR/bed.h5 mobile = 400                               # mobile spheres fixed = 40 # spheres of the rough
//   bottom layer diameter_m = 1e-3 density_kg_m3 = 2100 drag_rate_1_s = 50                         # settling
//   drag (generation only; 0: none) kinetic_energy_j = 1e-15                   # settled below this mean
//   kinetic energy per sphere max_time_s = 5                             # give up after this simulated time
//   seed = 1
//   [dem]                                      # contact laws (dem.hpp DemOptions; defaults shown)
//   normal = "adaptive"                        # or "hertz" (material law from E, nu)
//   restitution = 0.97                         # e_dry
//   collision_time_s = 1e-3                    # T_c (adaptive law)
//   min_impact_speed_m_s = 1e-3                # impact-speed floor of dry contacts
//   overlap_fraction = 1e-3                    # k_n floor: the weight overlaps at most this x R
//   youngs_modulus_pa = 63e9
//   poisson_ratio = 0.22
//   tangential = true                          # false: no tangential law
//   friction = 0.15                            # mu_f
//   lubrication_viscosity_pa_s = 0             # > 0: lubrication on, for gaps in (0, lubrication_range_m]
//   lubrication_range_m = 0
//   min_gap_fraction = 3e-3                    # zeta_min / R
//   skin_m = 0                                 # Verlet skin (0: 0.1 R_max)
//   split_axis = "z"                           # MPI slabs along z (the fluid's) or "x" (dry scenes)
//   gravity_m_s2 = [0, -9.81, 0]
//   fluid_density_kg_m3 = 0                    # buoyancy of a dry scene (0: none)
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include "rheobed/dns/bed.hpp"
#include "rheobed/dns/dem.hpp"
#include "rheobed/dns/domain.hpp"
#include "rheobed/dns/fluid.hpp"

namespace rheobed::dns {

class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class InitialKind { kRest, kPoiseuille, kCouette, kShearWave };

struct Scene {
  std::string name = "scene";
  Domain domain;
  FluidOptions fluid;
  double cfl = 0.5;
  std::optional<double> dt;  // fixed step [s]
  double max_dt = 0;         // [s] (0 -> 0.1 L_y^2/nu)
  std::optional<double> end_time;
  std::optional<std::int64_t> max_steps;
  InitialKind initial = InitialKind::kRest;
  double amplitude = 1.0;
  int periods = 1;
  int series_every = 10, snapshot_every = 0, checkpoint_every = 0, progress_every = 100;
  double checkpoint_wall_s = 0;
  // Particles (a dry DEM scene when has_fluid is false).
  bool has_fluid = true;
  struct Particles {
    DemOptions dem;                      // box lengths filled from the domain
    std::optional<std::string> initial;  // particles file, as written in the scene
    std::optional<BedOptions> bed;       // or generate a bed
  };
  std::optional<Particles> particles;
};

// Parses and validates a scene; `source` names the file in messages ("SOURCE: key 'a.b': ...").
Scene parse_scene(const std::string& text, const std::string& source);
// The resolved scene as TOML (every key, defaults filled in); parse_scene(to_toml(s)) == s.
std::string to_toml(const Scene& scene);

}  // namespace rheobed::dns
