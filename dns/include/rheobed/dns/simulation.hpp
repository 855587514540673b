// A DNS run: owns the fluid model, the time loop, Δt control, stopping, and every output writer
// (DESIGN.md §3 "DNS snapshot", §5 "Output"): in DIR,
//   series.h5            time series: step, t, dt, flow rate, wall shear at both walls, kinetic energy,
//                        max divergence, body force (one dataset each, with units)
//   snapshots/snap_NNNNNNNN.h5 + snapshots.xmf   fields u, v, w, p on their staggered positions
//                        (attribute offset_cells), arrays stored x fastest; the XDMF opens in ParaView
//   checkpoint.h5        fields, time, step, driving force and the series so far: a restart continues
//                        bit for bit (FFTW_ESTIMATE plans, deterministic reductions at fixed rank count)
//                        and does not depend on the rank count
//   scene.toml           the resolved scene
// With particles in the fluid (a coupled scene, scene.hpp; the DEM replicated on every rank) the DEM and the
// immersed boundaries join the fluid (coupling.hpp), and DIR also holds
//   the group /particles in each snapshot (base/particle_snapshot.hpp; DESIGN.md §3: one file per
//                        output time), with the hydrodynamic force and torque averaged over the step's
//                        stages and the contact forces over its sub-steps, and particles.xmf indexing them
//   tracks.h5            with [output] track = [ids]: those particles every step (tracks.hpp)
// the series gains particle_kinetic_energy_j, contacts, max_particle_speed_m_s and dem_substeps, and the
// checkpoint is a particle checkpoint (particle_io.hpp: the particles with their forces and contact
// history) that also holds the fields, the series and /coupling (the last stage's inner-fluid integrals and
// velocity changes): a restart continues bit for bit. The step is also held to cfl lambda/max |u_p|.
// Every file is written atomically (temporary file, then rename) on rank 0 after a gather, and carries
// provenance: rheobed version and git SHA, the resolved scene, the MPI layout.
// A checkpoint is written every `checkpoint_every` steps, every `checkpoint_wall_s` of wall time, at the
// end, and when request_stop() was called (SIGTERM/SIGINT handlers of run-dns).
// Nothing is written before run(): the constructor and restart() validate everything first (the scene, the
// checkpoint, its scene against this one), so a bad input leaves no output directory behind.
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
#include "rheobed/dns/particle_io.hpp"
#include "rheobed/dns/scene.hpp"
#include "rheobed/dns/tracks.hpp"

namespace rheobed::dns {

// Async-signal-safe: makes the running Simulation checkpoint and return at the end of the current step;
// `signal` is remembered for the exit code (base/program.hpp: 128 + signal).
void request_stop(int signal = 0);
// The signal passed to request_stop() (0 if none).
int stop_signal();
// Whether request_stop() was called (the particle run polls it once a step).
bool stop_requested();

class Simulation {
 public:
  // `wisdom`: stored FFTW plans to start from (default DIR/fftw_wisdom; a restart into another directory
  // passes the first run's, so the plans and the bits stay the same).
  // `scene_dir` resolves a relative particles.initial. Throws SceneError for an unreadable particles file
  // (naming it) and particles that do not fit the box or each other.
  Simulation(const Scene& scene, MPI_Comm comm, std::filesystem::path out_dir,
             base::Reporter& reporter = base::silent_reporter(), const std::filesystem::path& wisdom = {},
             const std::filesystem::path& scene_dir = {});
  ~Simulation();

  // Loads a checkpoint (collective); its grid must match the scene's, and its scene's physics too unless
  // accept_scene_changes() was called (InputError naming the first changed key).
  void restart(const std::filesystem::path& checkpoint);
  void accept_scene_changes() { accept_scene_changes_ = true; }
  enum class Outcome { kFinished, kStopped };
  Outcome run();  // collective
  // One step of the physics (the fluid, and with particles T_c = N_c dt, the coupled stages), without any
  // output: what run() does per step, and what the benchmarks time. Collective.
  void advance(double dt);

  Fluid& fluid() { return *fluid_; }
  const Dem* dem() const { return dem_.get(); }  // nullptr without particles
  const ParticleCoupling* coupling() const { return coupling_.get(); }
  std::int64_t step() const { return step_; }
  double time() const { return time_; }
  // Gathers a component (0-2, or -1 for p) to rank 0 as [N_z][N_y][N_x] (empty on other ranks).
  std::vector<double> gather(Variable var) const;
  void write_checkpoint(const std::filesystem::path& path);
  void write_snapshot();

 private:
  void open_outputs();
  void build_particles(const std::filesystem::path& scene_dir);
  void drive_paper_run();  // [paper_run]: F from the row and the mobile spheres
  SnapshotInfo snapshot_info() const;
  void write_particle_xdmf(std::size_t count) const;
  void record_series(double dt, const FluidDiagnostics& g);
  void write_series() const;
  void write_xdmf() const;
  void scatter(Variable var, const std::vector<double>& global);
  std::string provenance() const;

  Scene scene_;
  MPI_Comm comm_;
  Slab slab_;
  std::filesystem::path out_;
  base::Reporter& reporter_;
  bool accept_scene_changes_ = false;
  std::unique_ptr<Fluid> fluid_;
  std::unique_ptr<Dem> dem_;  // the coupled scene's particles (absent in a flow without them)
  std::unique_ptr<ImmersedBoundary> ibm_;
  std::unique_ptr<ParticleCoupling> coupling_;
  std::optional<PaperDrivingFigures> paper_;  // [paper_run]: its force and figures
  double collision_steps_ = 0;                // N_c
  ParticleTracks tracks_;                     // [output] track
  std::vector<int> side_walls_;  // x or z walls (the fluid's only): spheres must keep 2 lambda away
  void check_side_walls() const;
  std::int64_t step_ = 0;
  double time_ = 0;
  base::TimeSeries series_;                                 // rows (rank 0)
  std::vector<std::pair<std::int64_t, double>> snapshots_;  // (step, time) written so far
};

}  // namespace rheobed::dns
