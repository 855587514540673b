// A dry particle run (no fluid is built): the DEM of dem.hpp driven by a scene (scene.hpp, "Particle
// scenes"), with the run machinery's outputs in DIR:
//   snapshots/snap_NNNNNNNN.h5 (+ particles.xmf: ParaView shows points with radius and velocity)
//   series.h5       step, time_s, kinetic_energy_j, potential_energy_j, contacts, max_speed_m_s
//   checkpoint.h5   particles with their forces, the Verlet-list positions, the contact history and the
//                   series so far: a restart continues bit for bit
//   scene.toml      the resolved scene
//   bed.h5          (bed scenes) the settled bed, the initial condition later scenes load
// On any number of MPI ranks (the DEM's z-slabs, dem.hpp): every rank reads the inputs, rank 0 writes the
// files from gathered data.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "rheobed/dns/dem.hpp"
#include "rheobed/dns/particle_io.hpp"
#include "rheobed/dns/scene.hpp"

namespace rheobed::dns {

class DemRun {
 public:
  // `scene_dir` resolves a relative particles.initial. Throws SceneError for an unreadable or
  // inconsistent particles file (naming it), std::invalid_argument for overlapping particles.
  DemRun(const Scene& scene, const std::filesystem::path& scene_dir, std::filesystem::path out_dir,
         bool quiet = false, MPI_Comm comm = MPI_COMM_SELF);
  ~DemRun();
  void restart(const std::filesystem::path& checkpoint);
  enum class Outcome { kFinished, kStopped };
  Outcome run();
  std::int64_t step() const { return step_; }
  double time() const { return time_; }
  const Dem* dem() const { return dem_.get(); }
  void write_snapshot();
  void write_checkpoint(const std::filesystem::path& path) const;

 private:
  Outcome generate();
  void record_series();
  void write_series() const;
  void write_xdmf() const;
  std::string provenance() const;
  SnapshotInfo snapshot_info() const;  // root attributes of the particle files at the current step
  Scene scene_;
  MPI_Comm comm_;
  int rank_ = 0, ranks_ = 1;
  std::filesystem::path out_;
  bool quiet_;
  std::unique_ptr<Dem> dem_;
  std::int64_t step_ = 0;
  double time_ = 0;
  std::vector<std::vector<double>> series_;
  std::vector<std::pair<std::int64_t, std::size_t>> snapshots_;  // (step, particles)
};

}  // namespace rheobed::dns
