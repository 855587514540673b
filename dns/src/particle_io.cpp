#include "rheobed/dns/particle_io.hpp"

#include <unistd.h>

#include "atomic.hpp"
#include "h5.hpp"

namespace rheobed::dns {
namespace {

// An HDF5 file written atomically: `write(file)` fills it, then it is flushed, closed and renamed.
template <typename F>
void atomic_h5(const std::filesystem::path& target, F&& write) {
  atomic_write(target, [&](const std::filesystem::path& tmp) {
    h5::Id file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
                "create " + tmp.string());
    write(static_cast<hid_t>(file));
    h5::check(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush");
  });
}

void unit(hid_t loc, const std::string& name, const std::string& u) {
  h5::Id set(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose, "open " + name);
  h5::write_attribute(set, "unit", u);
}

void write_vec3(hid_t loc, const std::string& name, const std::vector<Vec3>& v, const std::string& u) {
  std::vector<double> flat;
  flat.reserve(3 * v.size());
  for (const Vec3& a : v) flat.insert(flat.end(), {a.x, a.y, a.z});
  h5::write_dataset(loc, name, {static_cast<hsize_t>(v.size()), 3}, flat.data());
  unit(loc, name, u);
}

void write_scalars(hid_t loc, const std::string& name, const std::vector<double>& v, const std::string& u) {
  h5::write_dataset(loc, name, {static_cast<hsize_t>(v.size())}, v.data());
  unit(loc, name, u);
}

void write_int64(hid_t loc, const std::string& name, const std::vector<std::int64_t>& v,
                 const std::string& u) {
  const hsize_t n = v.size();
  h5::Id space(H5Screate_simple(1, &n, nullptr), H5Sclose, "space " + name);
  h5::Id set(H5Dcreate2(loc, name.c_str(), H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
             H5Dclose, "create " + name);
  if (n) h5::check(H5Dwrite(set, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "write " + name);
  h5::write_attribute(set, "unit", u);
}

void write_uint8(hid_t loc, const std::string& name, const std::vector<unsigned char>& v) {
  const hsize_t n = v.size();
  h5::Id space(H5Screate_simple(1, &n, nullptr), H5Sclose, "space " + name);
  h5::Id set(H5Dcreate2(loc, name.c_str(), H5T_STD_U8LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
             H5Dclose, "create " + name);
  if (n) h5::check(H5Dwrite(set, H5T_NATIVE_UCHAR, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "write " + name);
  h5::write_attribute(set, "unit", std::string("1"));
}

std::vector<std::int64_t> read_int64(hid_t loc, const std::string& name, std::size_t n) {
  h5::Id set(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose, "missing dataset " + name);
  std::vector<std::int64_t> v(n);
  if (n) h5::check(H5Dread(set, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "read " + name);
  return v;
}

std::vector<Vec3> read_vec3(hid_t loc, const std::string& name, std::size_t n) {
  std::vector<hsize_t> dims;
  const auto flat = h5::read_dataset(loc, name, &dims);
  if (flat.size() != 3 * n)
    throw std::runtime_error("HDF5: " + name + " must be " + std::to_string(n) + " x 3");
  std::vector<Vec3> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = {flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]};
  return v;
}

void write_particles(hid_t file, const ParticleSet& p) {
  h5::Id g(H5Gcreate2(file, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, "group particles");
  write_int64(g, "id", p.id, "1");
  write_uint8(g, "fixed", p.fixed);
  write_scalars(g, "radius", p.radius, "m");
  write_scalars(g, "density", p.density, "kg/m^3");
  write_vec3(g, "x", p.x, "m");
  write_vec3(g, "u", p.u, "m/s");
  write_vec3(g, "omega", p.omega, "1/s");
  write_vec3(g, "F_hydro", p.f_hydro, "N");
  write_vec3(g, "F_contact_normal", p.f_normal, "N");
  write_vec3(g, "F_contact_tangential", p.f_tangential, "N");
  write_vec3(g, "F_lubrication", p.f_lubrication, "N");
  write_vec3(g, "F_gravity", p.f_gravity, "N");
  write_vec3(g, "T_hydro", p.t_hydro, "N m");
  write_vec3(g, "T_contact", p.t_contact, "N m");
}

void write_info(hid_t file, const SnapshotInfo& info) {
  h5::write_attribute(file, "schema_version", 1LL);
  h5::write_attribute(file, "time_s", info.time);
  h5::write_attribute(file, "step", static_cast<long long>(info.step));
  h5::write_attribute(file, "domain_m", std::vector<double>(info.domain.begin(), info.domain.end()));
  h5::write_attribute(file, "cells", std::vector<long long>(info.cells.begin(), info.cells.end()));
  h5::write_attribute(file, "periodic", std::vector<long long>(info.periodic.begin(), info.periodic.end()));
  h5::write_attribute(file, "gravity_m_s2",
                      std::vector<double>{info.gravity.x, info.gravity.y, info.gravity.z});
  h5::write_attribute(file, "fluid_density", info.fluid_density);
  h5::write_attribute(file, "fluid_viscosity", info.fluid_viscosity);
  h5::write_attribute(file, "body_force_x", info.body_force_x);
  h5::write_attribute(file, "provenance", info.provenance);
}

ParticleSet read_particles_from(hid_t file, const std::string& where) {
  ParticleSet p;
  try {
    h5::Id g(H5Gopen2(file, "particles", H5P_DEFAULT), H5Gclose, "missing group /particles");
    std::vector<hsize_t> dims;
    p.radius = h5::read_dataset(g, "radius", &dims);
    const std::size_t n = p.radius.size();
    p.density = h5::read_dataset(g, "density");
    if (p.density.size() != n)
      throw std::runtime_error("HDF5: density must have " + std::to_string(n) + " rows");
    p.id = read_int64(g, "id", n);
    {
      h5::Id set(H5Dopen2(g, "fixed", H5P_DEFAULT), H5Dclose, "missing dataset fixed");
      p.fixed.resize(n);
      if (n)
        h5::check(H5Dread(set, H5T_NATIVE_UCHAR, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.fixed.data()),
                  "read fixed");
    }
    p.x = read_vec3(g, "x", n);
    p.u = read_vec3(g, "u", n);
    p.omega = read_vec3(g, "omega", n);
    p.f_hydro = read_vec3(g, "F_hydro", n);
    p.f_normal = read_vec3(g, "F_contact_normal", n);
    p.f_tangential = read_vec3(g, "F_contact_tangential", n);
    p.f_lubrication = read_vec3(g, "F_lubrication", n);
    p.f_gravity = read_vec3(g, "F_gravity", n);
    p.t_hydro = read_vec3(g, "T_hydro", n);
    p.t_contact = read_vec3(g, "T_contact", n);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(where + ": " + e.what());
  }
  return p;
}

}  // namespace

void write_particle_snapshot(const std::filesystem::path& path, const ParticleSet& particles,
                             const SnapshotInfo& info) {
  atomic_h5(path, [&](hid_t file) {
    write_info(file, info);
    write_particles(file, particles);
  });
}

ParticleSet read_particles(const std::filesystem::path& path) {
  if (H5Fis_hdf5(path.c_str()) <= 0) throw std::runtime_error(path.string() + ": not a readable HDF5 file");
  h5::Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "open " + path.string());
  return read_particles_from(file, path.string());
}

void write_dem_checkpoint(const std::filesystem::path& path, const DemState& s, const SnapshotInfo& info) {
  atomic_h5(path, [&](hid_t file) {
    write_info(file, info);
    write_particles(file, s.particles);
    h5::Id g(H5Gcreate2(file, "dem", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, "group dem");
    write_vec3(g, "x_at_build", s.x_at_build, "m");
    std::vector<std::int64_t> first, second;
    std::vector<double> kn, dn, kt, dt, sliding;
    std::vector<Vec3> xi;
    for (const auto& c : s.contacts) {
      first.push_back(c.first), second.push_back(c.second);
      kn.push_back(c.normal.stiffness), dn.push_back(c.normal.damping);
      kt.push_back(c.tangential.stiffness), dt.push_back(c.tangential.damping);
      xi.push_back(c.spring.xi), sliding.push_back(c.spring.sliding ? 1.0 : 0.0);
    }
    write_int64(g, "first", first, "1");
    write_int64(g, "second", second, "1");
    write_scalars(g, "normal_k", kn, "N/m^1.5");
    write_scalars(g, "normal_d", dn, "kg/s");
    write_scalars(g, "tangential_k", kt, "N/m");
    write_scalars(g, "tangential_d", dt, "kg/s");
    write_vec3(g, "xi", xi, "m");
    write_scalars(g, "sliding", sliding, "1");
    h5::write_attribute(g, "evaluation", static_cast<long long>(s.evaluation));
    if (!s.rank_counts.empty())
      h5::write_attribute(g, "rank_counts",
                          std::vector<long long>(s.rank_counts.begin(), s.rank_counts.end()));
  });
}

bool has_contact_history(const std::filesystem::path& path) {
  if (H5Fis_hdf5(path.c_str()) <= 0) return false;
  h5::Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "open " + path.string());
  return H5Lexists(file, "dem", H5P_DEFAULT) > 0;
}

DemState read_dem_checkpoint(const std::filesystem::path& path, std::int64_t& step, double& time) {
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw std::runtime_error(path.string() + ": not a readable HDF5 checkpoint");
  h5::Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "open " + path.string());
  DemState s;
  s.particles = read_particles_from(file, path.string());
  try {
    step = h5::read_attribute<long long>(file, "step").at(0);
    time = h5::read_attribute<double>(file, "time_s").at(0);
    h5::Id g(H5Gopen2(file, "dem", H5P_DEFAULT), H5Gclose, "missing group /dem (not a particle checkpoint)");
    s.x_at_build = read_vec3(g, "x_at_build", s.particles.size());
    s.evaluation = static_cast<std::uint64_t>(h5::read_attribute<long long>(g, "evaluation").at(0));
    if (H5Aexists(g, "rank_counts") > 0)
      for (long long c : h5::read_attribute<long long>(g, "rank_counts")) s.rank_counts.push_back(c);
    const auto kn = h5::read_dataset(g, "normal_k");
    const std::size_t m = kn.size();
    const auto first = read_int64(g, "first", m), second = read_int64(g, "second", m);
    const auto dn = h5::read_dataset(g, "normal_d"), kt = h5::read_dataset(g, "tangential_k"),
               dt = h5::read_dataset(g, "tangential_d"), sl = h5::read_dataset(g, "sliding");
    const auto xi = read_vec3(g, "xi", m);
    for (std::size_t i = 0; i < m; ++i)
      s.contacts.push_back({first[i], second[i], {kn[i], dn[i]}, {kt[i], dt[i]}, {xi[i], sl[i] != 0}});
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path.string() + ": " + e.what());
  }
  return s;
}

}  // namespace rheobed::dns
