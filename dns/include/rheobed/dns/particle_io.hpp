// Particle files (DESIGN.md §3 "DNS snapshot"): group /particles with N rows, each dataset with a `unit`
// attribute: id (int64), fixed (uint8), radius, density, x, u, omega (N x 3), F_hydro, F_contact_normal,
// F_contact_tangential, F_lubrication, F_gravity (buoyancy included), T_hydro, T_contact (N x 3). Root
// attributes of a snapshot: schema_version, time_s, step, domain_m [3], cells [3], periodic [3],
// gravity_m_s2 [3], fluid_density, fluid_viscosity, body_force_x, provenance. A bed written by bed
// generation is such a snapshot; later scenes load it ([particles] initial = "...").
// A DEM checkpoint adds /dem: x_at_build (N x 3), the contact history (first, second: int64; normal_k,
// normal_d, tangential_k, tangential_d; xi (M x 3); sliding) and the attributes evaluation, step, time_s and
// rank_counts (spheres per MPI rank, in the order of /particles: a restart on as many ranks is bit for bit).
// Every file is written atomically (temporary file, then rename).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>

#include "rheobed/dns/dem.hpp"

namespace rheobed::dns {

struct SnapshotInfo {
  double time = 0;
  std::int64_t step = 0;
  std::array<double, 3> domain{0, 0, 0};
  std::array<int, 3> cells{0, 0, 0};
  std::array<int, 3> periodic{1, 0, 1};
  Vec3 gravity{0, -9.81, 0};
  double fluid_density = 0, fluid_viscosity = 0, body_force_x = 0;
  std::string provenance;
};

void write_particle_snapshot(const std::filesystem::path& path, const ParticleSet& particles,
                             const SnapshotInfo& info);
// Reads /particles of a snapshot, bed or checkpoint; std::runtime_error naming the file and dataset.
ParticleSet read_particles(const std::filesystem::path& path);

void write_dem_checkpoint(const std::filesystem::path& path, const DemState& state, const SnapshotInfo& info);
DemState read_dem_checkpoint(const std::filesystem::path& path, std::int64_t& step, double& time);
// Whether the file has the /dem group (a bed written by bed generation, or a checkpoint).
bool has_contact_history(const std::filesystem::path& path);

}  // namespace rheobed::dns
