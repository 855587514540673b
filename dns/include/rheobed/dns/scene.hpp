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
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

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
};

// Parses and validates a scene; `source` names the file in messages ("SOURCE: key 'a.b': ...").
Scene parse_scene(const std::string& text, const std::string& source);
// The resolved scene as TOML (every key, defaults filled in); parse_scene(to_toml(s)) == s.
std::string to_toml(const Scene& scene);

}  // namespace rheobed::dns
