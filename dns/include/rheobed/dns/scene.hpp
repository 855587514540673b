// Scenes: the strict TOML description of one DNS run (DESIGN.md §5). Every key is declared once, in the
// schema tables of scene.cpp (base/config.hpp), with its type, unit, bound, default and meaning: the same
// declaration parses, validates, prints (`run-dns --print-scene`: the resolved scene, every default) and
// documents it (`run-dns --scene-reference`, docs/scene-keys.md). Unknown keys are errors with a "did you
// mean" hint; bad values are InputErrors naming the file and the key ("scene.toml: field
// 'fluid.viscosity_pa_s': expected a finite number > 0, got -1").
//
// Tables: [domain] (required), [walls], [fluid], [driving], [time], [solver], [initial], [output] for
// flows; dry particle scenes (no [fluid]: no fluid is built; on any number of MPI ranks, dem.hpp) add
// [particles] (initial = a snapshot, bed or checkpoint file) or [bed] (generate one), and [dem] (contact
// laws). The particle box is the domain: L_x = cells[0] spacing, L_y, L_z likewise, boundaries periodic,
// wall, periodic; time.dt_s is the DEM step (required).
// Particles in a fluid ([fluid] and [particles]) are coupled by immersed boundaries (coupling.hpp), tuned by
// [ibm] (optional: its defaults otherwise). The fluid is the one source of its density and viscosity: the
// DEM's buoyancy and lubrication take them from [fluid] (dem.fluid_density_kg_m3 and
// dem.lubrication_viscosity_pa_s are refused there), the lubrication range defaults to 2 lambda, and the
// collision time is ibm.collision_steps x the step taken (dem.collision_time_s is refused).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rheobed/base/error.hpp"
#include "rheobed/dns/bed.hpp"
#include "rheobed/dns/coupling.hpp"
#include "rheobed/dns/dem.hpp"
#include "rheobed/dns/domain.hpp"
#include "rheobed/dns/fluid.hpp"

namespace rheobed::dns {

// Every scene error names the file and the key (base/error.hpp): programs exit 2 with its one line.
using SceneError = base::InputError;

enum class InitialKind { kRest, kPoiseuille, kCouette, kShearWave };

// The driving of a row of the paper's tab:bed_runs ([paper_run]; DESIGN.md §5 "Reference runs"). The table's
// Re_ref and Sh_ref cannot both hold: both scale with F, and with Ga = 0.85 the printed definitions give
// Re_ref/Sh_ref = (y_ref/d_p)^2 Ga^2/6 = 12.0 at y_ref = 10 d_p, while the table has 6.0 (and its Sh of Re17
// and Re33 are swapped: forcing x1/4 has Sh 2.77). So the scene names the number the run keeps:
// clang-format off
//   match = "Re": F = 12 eta_f^2 Re_ref/(rho_f y_ref^3)       (then Sh_ref = Re_ref/12 at the paper's Ga)
//   match = "Sh": F = 2 Sh_ref (rho_p - rho_f)|g| d_p/y_ref    (then Re_ref = 12 Sh_ref)
// clang-format on
// with u_ref = F y_ref^2/(12 eta_f), sigma_ref = F y_ref/2 (F > 0 drives +x; the paper's f_b,x < 0 is the
// same force), and the run's times in t_base = y_ref/(1.5 u_base), u_base = u_ref of Re67 under the same
// match.
enum class PaperRun { kRe67, kRe17, kRe33, kRe8 };
enum class PaperMatch { kReynolds, kShields };
struct PaperDriving {
  PaperRun run = PaperRun::kRe67;
  PaperMatch match = PaperMatch::kReynolds;
  std::optional<double> reference_height;  // y_ref [m] (default L_y/3: the paper's 10 of 30 d_p)
};
// A row of tab:bed_runs: Re_ref, Sh_ref (the swap corrected), the forcing relative to Re67's, and the
// simulated and averaged intervals in t_base.
struct PaperRunRow {
  const char* name;
  double reynolds, shields, forcing_fraction;
  double t_start, t_end, t_avg_start, t_avg_end;  // [t_base]; Re67 (the initialisation) averages nothing
};
const PaperRunRow& paper_run_row(PaperRun run);

struct Scene {
  std::string source = "<memory>";  // the file it was parsed from (named in errors; not a key)
  std::string name = "scene";
  Domain domain;
  FluidOptions fluid;
  double cfl = 0.5;
  std::optional<double> dt;      // fixed step [s]
  std::optional<double> max_dt;  // [s] (default, filled by parse_scene: 0.1 L_y^2/nu)
  std::optional<double> end_time;
  std::optional<std::int64_t> max_steps;
  InitialKind initial = InitialKind::kRest;
  double amplitude = 1.0;
  int periods = 1;
  int series_every = 10, snapshot_every = 0, checkpoint_every = 0, progress_every = 100;
  double checkpoint_wall_s = 0;
  std::vector<std::int64_t> track;  // particle ids whose trajectories go to tracks.h5 every step
  // Particles (a dry DEM scene when has_fluid is false).
  bool has_fluid = true;
  struct Particles {
    DemOptions dem;                      // box lengths filled from the domain
    std::optional<std::string> initial;  // particles file, as written in the scene
    // or spheres given in the scene: [x, y, z, radius, density] [m, kg/m^3], a 6th entry 1 for fixed
    std::vector<std::array<double, 6>> spheres;
    std::optional<BedOptions> bed;  // or generate a bed
  };
  std::optional<Particles> particles;
  // The coupling of particles in a fluid: present exactly when both are.
  struct Ibm {
    IbmOptions ibm;
    CouplingOptions coupling;
    double virtual_mass = 0;      // C_v (DemOptions::virtual_mass)
    double collision_steps = 10;  // N_c: T_c = N_c dt of the step taken (DESIGN.md §5, PARTIES' 10)
  };
  std::optional<Ibm> ibm;
  std::optional<PaperDriving> paper_run;  // [paper_run]: the body force follows from a row of tab:bed_runs
  bool coupled() const { return has_fluid && particles.has_value(); }
};

// The figures of a [paper_run] scene: F [N/m^3], Re_ref, Sh_ref, u_ref [m/s], t_base [s], y_ref [m]. Match
// "Sh" needs the particles' submerged weight: one density and one diameter of the mobile spheres, and the
// gravity of the DEM (InputError naming `source` and particles.initial otherwise); match "Re" needs only the
// fluid (the Sh it reports then takes rho_p and d_p when given, else NaN).
struct PaperDrivingFigures {
  double body_force, reynolds, shields, u_ref, t_base, y_ref;
};
PaperDrivingFigures paper_driving(const Scene& scene, std::optional<double> particle_density,
                                  std::optional<double> particle_diameter, double gravity);

// The spheres given in the scene (particles.spheres), ids 0, 1, ... in their order.
ParticleSet scene_spheres(const Scene::Particles& particles);

// The DEM options of a scene with particles: [dem] as given, and in a fluid what follows from it (the fluid's
// density and viscosity, the lubrication range 2 lambda unless given, the virtual mass, T_c = N_c dt).
DemOptions dem_options(const Scene& scene, double dt);

// Parses and validates a scene; `source` names the file in messages ("SOURCE: key 'a.b': ...").
Scene parse_scene(const std::string& text, const std::string& source);
// The bounds of the keys of each options struct, from the same tables the parser uses (the engines'
// constructors call these: a bound is written once). InputError naming `source` and the key.
void validate(const Domain& domain, const std::string& source);
void validate(const FluidOptions& fluid, const std::string& source);
void validate(const DemOptions& dem, const std::string& source);
void validate(const BedOptions& bed, const std::string& source);
// The bounds of every key and the rules across them, on a scene however it was built (parse_scene calls
// it; so do the engines before they allocate anything).
void validate(const Scene& scene, const std::string& source);
// The resolved scene as TOML (every key, defaults filled in); parse_scene(to_toml(s)) == s.
std::string to_toml(const Scene& scene);
// The first physical difference between the scene of a checkpoint and the scene now ("fluid.viscosity_pa_s =
// 0.001 in the checkpoint, 0.002 now"), or "" when a restart may continue: only the name, the stop
// conditions (end_time_s, max_steps), the step control (cfl, dt_s, max_dt_s), the FFT planning and the
// outputs may change.
std::string scene_changes(const Scene& checkpoint, const Scene& now);
// The restart refusal for a checkpoint whose stored scene (its TOML text) differs in physics from `now`:
// "the scene changed the physics since the checkpoint (...); pass --accept-scene-changes ...", or "".
std::string restart_refusal(const std::string& stored_scene, const Scene& now, const std::string& checkpoint);
// Markdown reference of every table and key: type, unit, default, bound, meaning.
std::string scene_reference();

}  // namespace rheobed::dns
