// The particle-snapshot schema (DESIGN.md §3 "DNS snapshot"), defined once: run-dns writes it, the frame
// renderer and dns-profiles read it, with this one writer and this one reader.
//
// File: root attributes schema_version (int64), time_s, step (int64), domain_m [3], cells [3] (int64),
// periodic [3] (int64), gravity_m_s2 [3], fluid_density, fluid_viscosity, body_force_x, provenance
// (string); group /particles with N rows, one dataset per column of kParticleColumns, each with its `unit`
// attribute: id (int64), fixed (uint8), radius, density (float64, N), and the N x 3 float64 vectors x, u,
// omega, the forces on each particle F_hydro, F_contact_normal, F_contact_tangential, F_lubrication,
// F_gravity (buoyancy included) and the torques T_hydro, T_contact. Optional group /contacts (M rows, the
// contacts and lubricated gaps of the last force evaluation, each once): first, second (int64 ids; second =
// -1 for the wall y = 0, -2 for the wall y = L_y), branch (M x 3: from first's centre to second's, minimum
// image, or to the contact point on the wall), F_normal, F_tangential, F_lubrication (M x 3, the forces on
// `first`; second takes the opposite). An optional group keeps schema_version 1: readers of version 1
// ignore it. Optional datasets /particles/D_hydro (N x 9, row-major (i, j), N m) and Q_hydro_yy (N x 3,
// N m^2): the first moment sum_l r_l,j F_l,i and the second moment in y sum_l r_l,y^2 F_l,i of the
// immersed-boundary markers' force on each sphere about its centre (coupled runs; ParticleRecords::d_hydro,
// q_hydro_yy; not columns of kParticleColumns, so files without them stay valid). Other groups (/dem of a
// checkpoint, /fluid) may follow; the reader ignores them.
//
// Reading fails with an InputError naming the file and the field: not an HDF5 file, another
// schema_version, a missing attribute or dataset, wrong shapes or lengths, non-finite values, radius <= 0.
#pragma once

#include <hdf5.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace rheobed::base {

inline constexpr long long kParticleSnapshotSchemaVersion = 1;

struct SnapshotHeader {
  double time_s = 0;
  std::int64_t step = 0;
  std::array<double, 3> domain_m{0, 0, 0};
  std::array<std::int64_t, 3> cells{0, 0, 0};
  std::array<std::int64_t, 3> periodic{1, 0, 1};
  std::array<double, 3> gravity_m_s2{0, -9.81, 0};
  double fluid_density = 0, fluid_viscosity = 0, body_force_x = 0;  // [kg/m^3], [Pa s], [N/m^3]
  std::string provenance;
};

using Vec3Column = std::vector<std::array<double, 3>>;

// One row per particle, in the schema's units.
struct ParticleRecords {
  std::vector<std::int64_t> id;
  std::vector<unsigned char> fixed;
  std::vector<double> radius, density;                                                   // [m], [kg/m^3]
  Vec3Column x, u, omega;                                                                // [m], [m/s], [1/s]
  Vec3Column f_hydro, f_contact_normal, f_contact_tangential, f_lubrication, f_gravity;  // [N]
  Vec3Column t_hydro, t_contact;                                                         // [N m]
  // Optional dataset D_hydro (N x 9, row-major (i, j)): the first moment sum_l r_l,j F_l,i of the
  // immersed-boundary markers' force on each sphere about its centre [N m] (coupled runs; empty: absent).
  // Not a column of kParticleColumns: files without it stay valid.
  std::vector<std::array<double, 9>> d_hydro;
  // Optional dataset Q_hydro_yy (N x 3): the second moment in y, sum_l r_l,y^2 F_l,i [N m^2] (with D_hydro).
  Vec3Column q_hydro_yy;

  std::size_t size() const { return id.size(); }
  void resize(std::size_t n);
};

// The columns, in file order: name, unit, components, element type.
struct ParticleColumn {
  std::string_view name, unit;
  int components;         // 1 or 3
  std::string_view type;  // "int64", "uint8", "float64"
};
inline constexpr ParticleColumn kParticleColumns[] = {
    {"id", "1", 1, "int64"},
    {"fixed", "1", 1, "uint8"},
    {"radius", "m", 1, "float64"},
    {"density", "kg/m^3", 1, "float64"},
    {"x", "m", 3, "float64"},
    {"u", "m/s", 3, "float64"},
    {"omega", "1/s", 3, "float64"},
    {"F_hydro", "N", 3, "float64"},
    {"F_contact_normal", "N", 3, "float64"},
    {"F_contact_tangential", "N", 3, "float64"},
    {"F_lubrication", "N", 3, "float64"},
    {"F_gravity", "N", 3, "float64"},
    {"T_hydro", "N m", 3, "float64"},
    {"T_contact", "N m", 3, "float64"},
};

// The optional /contacts group: one row per contact (or lubricated gap) of the last force evaluation.
struct ContactRecords {
  std::vector<std::int64_t> first, second;                   // ids; second = -1 - wall (0: y = 0, 1: y = L_y)
  Vec3Column branch, f_normal, f_tangential, f_lubrication;  // [m], [N] on `first`
  std::size_t size() const { return first.size(); }
};
inline constexpr long long kBottomWall = -1, kTopWall = -2;  // `second` of a wall contact

// Into an open file (checkpoints add their own groups after these).
void write_snapshot_header(hid_t file, const SnapshotHeader& header);
void write_particle_records(hid_t file, const ParticleRecords& particles);
// A whole snapshot, atomically.
void write_particle_snapshot(const std::filesystem::path& path, const SnapshotHeader& header,
                             const ParticleRecords& particles);

struct ParticleSnapshot {
  SnapshotHeader header;
  ParticleRecords particles;
};
// From an open file; `source` names it in errors.
SnapshotHeader read_snapshot_header(hid_t file, const std::string& source);
ParticleRecords read_particle_records(hid_t file, const std::string& source);
void write_contact_records(hid_t file, const ContactRecords& contacts);
// The /contacts group, or an empty optional when the file has none.
std::optional<ContactRecords> read_contact_records(hid_t file, const std::string& source);
ParticleSnapshot read_particle_snapshot(const std::filesystem::path& path);
// The flow rate per unit width q = integral_0^L_y <u> dy [m^2/s] of a snapshot with its fluid (/fluid/u, or a
// reduced snapshot's /fluid_planes/u: dns-profiles --reduced-run); empty without either. Its own read, so
// that the particle readers above do not load the fluid. <u> averages every cell, the spheres' interiors
// included (their immersed-boundary fluid moves with them): q is the mixture's flux, the fluid's plus the
// spheres' volume flux.
std::optional<double> read_flow_rate_per_width(const std::filesystem::path& path);

}  // namespace rheobed::base
