// Particle files of the DNS (DESIGN.md §3 "DNS snapshot"): the particle-snapshot schema of
// base/particle_snapshot.hpp (one writer, one reader for run-dns, render-frames and dns-profiles) filled from
// and read into the DEM's ParticleSet. A bed written by bed generation is such a snapshot; later scenes
// load it ([particles] initial = "...").
// A DEM checkpoint adds /dem: x_at_build (N x 3), the contact history (first, second: int64; normal_k,
// normal_d, tangential_k, tangential_d; xi (M x 3); sliding) and the attributes evaluation and
// rank_counts (spheres per MPI rank, in the order of /particles: a restart on as many ranks is bit for bit).
// Every file is written atomically (base/atomic_file.hpp). Reading fails with an InputError naming the file
// and the dataset.
#pragma once

#include <hdf5.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <vector>

#include "rheobed/base/particle_snapshot.hpp"
#include "rheobed/base/xdmf.hpp"
#include "rheobed/dns/dem.hpp"

namespace rheobed::dns {

// Root attributes of a particle file (time, step, domain, gravity, fluid, provenance).
using SnapshotInfo = base::SnapshotHeader;

// With `contacts`, the snapshot also holds /contacts (base/particle_snapshot.hpp).
void write_particle_snapshot(const std::filesystem::path& path, const ParticleSet& particles,
                             const SnapshotInfo& info,
                             const std::vector<Dem::ContactForce>* contacts = nullptr);
// The group /particles of the schema (and /contacts) into an open file (a coupled snapshot adds /fluid).
// `moments` (coupled runs, ParticleCoupling::step_averaged_moments(), in the order of `particles`) become
// /particles/D_hydro (the first 9) and /particles/Q_hydro_yy (the last 3).
void write_particle_group(hid_t file, const ParticleSet& particles,
                          const std::vector<Dem::ContactForce>* contacts = nullptr,
                          const std::vector<std::array<double, 12>>* moments = nullptr);
// Reads /particles of a snapshot, bed or checkpoint.
ParticleSet read_particles(const std::filesystem::path& path);

// `extra(file)` writes (or reads) what the caller keeps beside the state (the run's series).
void write_dem_checkpoint(const std::filesystem::path& path, const DemState& state, const SnapshotInfo& info,
                          const std::function<void(hid_t)>& extra = {});
DemState read_dem_checkpoint(const std::filesystem::path& path, std::int64_t& step, double& time,
                             const std::function<void(hid_t)>& extra = {});
// Every per-particle dataset of the schema as an XDMF attribute (ParaView shows them all; x is the geometry);
// `moments`: also a coupled run's D_hydro (a tensor) and Q_hydro_yy (write_particle_group).
std::vector<base::xdmf::Field> particle_xdmf_fields(bool moments = false);

// Whether the file has the /dem group (a bed written by bed generation, or a checkpoint).
bool has_contact_history(const std::filesystem::path& path);

}  // namespace rheobed::dns
