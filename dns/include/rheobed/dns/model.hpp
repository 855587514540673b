// What a scene simulates (issue 13 §1): its domain and, each optional, a fluid ([fluid]), particles
// ([particles] or [bed]) and the immersed-boundary coupling, which exists exactly when both do. Absent
// physics is absent: a dry scene builds no grid, no FFT plans and no IBM; a flow without particles no DEM.
// One Model serves every scene kind; Simulation (simulation.hpp) drives it and writes its outputs.
//
// advance(dt) is DESIGN.md §5's step:
//   a flow:               the RK3 step of fluid.hpp (convection, diffusion, projection per stage);
//   particles in a flow:  the same stages with, inside each, the IBM forcing of the predictor and its
//                         corrections (stage order 2-4, ibm.hpp), and after each stage's projection the
//                         coupling (6. inner fluid, 7. F_h, 8. the stage's DEM sub-steps with F_h frozen,
//                         1. the markers placed for the next stage: coupling.hpp); T_c = N_c dt of the step
//                         taken; then the spheres are checked against x and z walls;
//   dry particles:        `steps` velocity-Verlet steps of the DEM (dem.hpp), on the communicator's slabs.
// Decomposition: the fluid's z-slabs (domain.hpp). The DEM of a coupled scene is replicated on every rank
// (MPI_COMM_SELF; coupling.hpp says why); a dry scene's DEM is split into slabs over the communicator.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <utility>

#include "rheobed/dns/coupling.hpp"
#include "rheobed/dns/dem.hpp"
#include "rheobed/dns/fluid.hpp"
#include "rheobed/dns/ibm.hpp"
#include "rheobed/dns/scene.hpp"

namespace rheobed::dns {

class Model {
 public:
  // Validates the scene and builds what it has. `scene_dir` resolves a relative particles.initial;
  // `wisdom`: stored FFTW plans to start from (measured planning). Throws SceneError for an unreadable
  // particles file (naming it), particles that do not fit the box, each other or the ranks' slabs, and a
  // dry DEM step too long for the contact law. Collective.
  Model(const Scene& scene, MPI_Comm comm, const std::filesystem::path& scene_dir = {},
        const std::filesystem::path& wisdom = {});
  ~Model();
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  // `steps` steps of dt [s] (more than one only without a fluid: a flow's step may change every step).
  // Collective. Throws SceneError when a sphere of a coupled scene comes within 2 lambda of an x or z wall
  // (the DEM has walls in y only).
  void advance(double dt, std::int64_t steps = 1);
  // The state's clock: steps taken and the physical time [s]. A dry run's time is t_0 + (n - n_0) dt from
  // the origin (n_0, t_0) where its step dt began (not accumulated: chunks of steps give the same bits, and
  // a restart that keeps dt and the origin continues them); a flow's accumulates the steps taken (they may
  // differ). set_clock (a restart's, or bed generation's end) makes that point the origin too.
  std::int64_t step() const { return step_; }
  double time() const { return time_; }
  void set_clock(std::int64_t step, double time) { step_ = origin_step_ = step, time_ = origin_time_ = time; }
  void set_clock_origin(std::int64_t step, double time) { origin_step_ = step, origin_time_ = time; }
  std::pair<std::int64_t, double> clock_origin() const { return {origin_step_, origin_time_}; }

  // The step the scene allows now: time.dt_s, or (CFL-limited) cfl lambda/max(|u|+|v|+|w|) of the flow
  // (`flow`: its diagnostics at hand) and cfl lambda/max |u_p| of the spheres, capped by time.max_dt_s.
  double step_limit(const FluidDiagnostics* flow) const;

  // Absent physics is nullptr.
  Fluid* fluid() { return fluid_.get(); }
  const Fluid* fluid() const { return fluid_.get(); }
  Dem* dem() { return dem_.get(); }
  const Dem* dem() const { return dem_.get(); }
  const ParticleCoupling* coupling() const { return coupling_.get(); }
  void restore_coupling(const CouplingState& state) { coupling_->restore(state); }  // a coupled scene's
  // A scene with [bed] and no particles file: the particles come from bed generation (bed.hpp), which
  // the Simulation runs and hands over here (a dry DEM on the model's communicator).
  bool awaits_bed() const { return scene_.particles && !dem_; }
  void adopt_bed(const DemState& bed);

  // Every sphere sorted by id, as the outputs carry them (collective): a coupled scene's with the
  // hydrodynamic force and torque averaged over the last step's stages and the contact forces over its
  // sub-steps (ParticleCoupling::step_averaged), a dry scene's with its last forces. Empty without particles.
  ParticleSet output_particles() const;
  // [paper_run]: the figures of its driving (the force is already applied to the fluid).
  const std::optional<PaperDrivingFigures>& paper_driving() const { return paper_; }
  MPI_Comm comm() const { return comm_; }
  int rank() const { return rank_; }
  int ranks() const { return ranks_; }
  const Scene& scene() const { return scene_; }

 private:
  void build_fluid(const std::filesystem::path& wisdom);
  void build_particles(const std::filesystem::path& scene_dir);
  void couple();
  void drive_paper_run();
  void check_dry_step(const ParticleSet& particles) const;   // the DEM step against the shortest collision
  void check_dry_slabs(const ParticleSet& particles) const;  // the DEM's slabs against the interaction reach
  void check_side_walls() const;

  Scene scene_;
  MPI_Comm comm_;
  int rank_ = 0, ranks_ = 1;
  std::unique_ptr<Fluid> fluid_;
  std::unique_ptr<Dem> dem_;
  std::unique_ptr<ImmersedBoundary> ibm_;  // with coupling_: both or neither
  std::unique_ptr<ParticleCoupling> coupling_;
  std::optional<PaperDrivingFigures> paper_;
  std::vector<int> side_walls_;  // x or z walls of a coupled scene (the fluid's only)
  std::int64_t step_ = 0, origin_step_ = 0;
  double time_ = 0, origin_time_ = 0;
};

}  // namespace rheobed::dns
