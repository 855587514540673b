// A DNS run of any scene (issue 13 §1: one driver): it owns the Model (model.hpp: the fluid, the particles
// and their coupling, each present only when the scene has it), the time loop, the step policy (a fixed
// time.dt_s, or CFL-limited with time.max_dt_s as its cap; T_c = N_c dt follows the step taken), the stop
// conditions (max_steps, end_time_s, a stop request) and every output writer (DESIGN.md §3 "DNS snapshot",
// §5 "Output"): in DIR,
//   series.h5            time series, one dataset each with units: step, time_s, dt_s, and
//                        a flow's: flow_rate_m2_s, wall shear at both walls, kinetic_energy_j,
//                          max_divergence_1_s, body_force_n_m3;
//                        particles in a flow: particle_kinetic_energy_j, contacts, max_particle_speed_m_s,
//                          dem_substeps;
//                        dry particles: kinetic_energy_j, potential_energy_j, contacts, max_speed_m_s
//   snapshots/snap_NNNNNNNN.h5   one file per output time under the particle schema's header
//                        (base/particle_snapshot.hpp): /fluid (u, v, w, p on their staggered positions,
//                        attribute offset_cells, stored x fastest) and /particles (+ /contacts); a coupled
//                        scene's particles carry the hydrodynamic force and torque averaged over the
//                        step's stages and the contact forces over its sub-steps (the stress balances')
//   snapshots.xmf        the fields' XDMF (a flow), particles.xmf the particles' (every per-particle
//                        dataset), both with Time = the physical time: ParaView opens them
//   checkpoint.h5        one format for every scene: the header, the resolved scene, the series and the
//                        snapshot list so far, and whichever of these the scene has: the fields (u, v, w,
//                        p), the particles with their forces and contact history (/particles, /dem;
//                        particle_io.hpp), the coupling's last-stage inner-fluid integrals (/coupling), the
//                        tracks. A restart continues bit for bit (FFTW_ESTIMATE plans, deterministic
//                        reductions at a fixed rank count; a flow's does not depend on the rank count)
//   scene.toml           the resolved scene
//   tracks.h5            with [output] track = [ids]: those particles every step (tracks.hpp)
//   bed.h5               a [bed] scene: the settled bed, the initial condition later scenes load
// Every file is written atomically (temporary file, then rename) on rank 0 after a gather, and carries
// provenance: rheobed version and git SHA, the resolved scene, the MPI layout.
// A checkpoint is written every `checkpoint_every` steps, every `checkpoint_wall_s` of wall time, at the
// end, and when request_stop() was called (SIGTERM/SIGINT handlers of run-dns).
// Nothing is written before run(): the constructor and restart() validate everything first (the scene, the
// particles file, the checkpoint, its scene against this one), so a bad input leaves no output behind.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rheobed/base/reporter.hpp"
#include "rheobed/base/time_series.hpp"
#include "rheobed/dns/coupling.hpp"
#include "rheobed/dns/dem.hpp"
#include "rheobed/dns/fluid.hpp"
#include "rheobed/dns/model.hpp"
#include "rheobed/dns/particle_io.hpp"
#include "rheobed/dns/scene.hpp"
#include "rheobed/dns/tracks.hpp"

namespace rheobed::dns {

// Async-signal-safe: makes the running Simulation checkpoint and return at the end of the current step;
// `signal` is remembered for the exit code (base/program.hpp: 128 + signal).
void request_stop(int signal = 0);
// The signal passed to request_stop() (0 if none).
int stop_signal();
// Whether request_stop() was called.
bool stop_requested();

class Simulation {
 public:
  // `wisdom`: stored FFT plans to start from (default DIR/fftw_wisdom; a restart into another directory
  // passes the first run's, so the plans and the bits stay the same). `scene_dir` resolves a relative
  // particles.initial. Throws what Model's constructor throws (model.hpp).
  Simulation(const Scene& scene, MPI_Comm comm, std::filesystem::path out_dir,
             base::Reporter& reporter = base::silent_reporter(), const std::filesystem::path& wisdom = {},
             const std::filesystem::path& scene_dir = {});
  ~Simulation();

  // Loads a checkpoint (collective); its grid must match the scene's, its particles the scene's count,
  // and its scene's physics this one's unless accept_scene_changes() was called (InputError naming the
  // first changed key). A [bed] scene cannot restart (it writes bed.h5 in one go).
  void restart(const std::filesystem::path& checkpoint);
  void accept_scene_changes() { accept_scene_changes_ = true; }
  enum class Outcome { kFinished, kStopped };
  Outcome run();  // collective
  // One step of the physics without any output: what run() does per step, and what the benchmarks time.
  void advance(double dt) { model_.advance(dt); }

  const Model& model() const { return model_; }
  Fluid& fluid();                                                         // std::logic_error in a dry scene
  const Dem* dem() const { return model_.dem(); }                         // nullptr without particles
  const ParticleCoupling* coupling() const { return model_.coupling(); }  // nullptr unless coupled
  std::int64_t step() const { return model_.step(); }
  double time() const { return model_.time(); }
  // Gathers a component (0-2, or -1 for p) to rank 0 as [N_z][N_y][N_x] (empty on other ranks). A flow's.
  std::vector<double> gather(Variable var) const;
  void write_checkpoint(const std::filesystem::path& path);
  void write_snapshot();

 private:
  Outcome generate();  // a [bed] scene: bed generation (bed.hpp), then bed.h5
  void open_outputs();
  SnapshotInfo snapshot_info() const;
  std::vector<base::TimeSeries::Column> series_columns() const;
  void record_series(double dt, const FluidDiagnostics* flow);
  void write_series() const;
  void write_xdmf() const;
  void scatter(Variable var, const std::vector<double>& global);
  std::string provenance() const;

  Scene scene_;
  std::filesystem::path out_;
  base::Reporter& reporter_;
  Model model_;
  bool accept_scene_changes_ = false;
  ParticleTracks tracks_;    // [output] track
  base::TimeSeries series_;  // rows (rank 0)
  struct Output {
    std::int64_t step;
    double time_s;
    std::size_t particles;
  };
  std::vector<Output> snapshots_;  // written so far (every rank keeps the same list)
};

}  // namespace rheobed::dns
