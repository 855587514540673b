#include "rheobed/base/particle_snapshot.hpp"

#include <cmath>
#include <tuple>

#include "rheobed/base/atomic_file.hpp"
#include "rheobed/base/error.hpp"
#include "rheobed/base/h5.hpp"

namespace rheobed::base {
namespace {

// Visits the columns of kParticleColumns in order with the member that holds each.
template <class Records, class F>
void for_each_column(Records& p, F&& f) {
  f(kParticleColumns[0], p.id);
  f(kParticleColumns[1], p.fixed);
  f(kParticleColumns[2], p.radius);
  f(kParticleColumns[3], p.density);
  f(kParticleColumns[4], p.x);
  f(kParticleColumns[5], p.u);
  f(kParticleColumns[6], p.omega);
  f(kParticleColumns[7], p.f_hydro);
  f(kParticleColumns[8], p.f_contact_normal);
  f(kParticleColumns[9], p.f_contact_tangential);
  f(kParticleColumns[10], p.f_lubrication);
  f(kParticleColumns[11], p.f_gravity);
  f(kParticleColumns[12], p.t_hydro);
  f(kParticleColumns[13], p.t_contact);
}

template <class T>
std::array<T, 3> attribute3(hid_t file, const char* name, const std::string& source) {
  std::vector<T> v;
  try {
    if constexpr (std::is_same_v<T, double>)
      v = h5::read_double_attributes(file, name);
    else {
      const auto w = h5::read_int_attributes(file, name);
      v.assign(w.begin(), w.end());
    }
  } catch (const h5::Error& e) {
    throw InputError(source, name,
                     std::string("expected a root attribute of 3 ") +
                         (std::is_same_v<T, double> ? "numbers" : "integers") + " (" + e.what() + ")");
  }
  if (v.size() != 3) throw InputError(source, name, "expected 3 values, got " + std::to_string(v.size()));
  return {v[0], v[1], v[2]};
}

// The optional N x K datasets of /particles (D_hydro, Q_hydro_yy): written when not empty, read when present.
template <std::size_t K>
void write_optional_rows(hid_t group, const char* name, const std::vector<std::array<double, K>>& rows,
                         std::size_t n, const char* unit) {
  if (rows.empty()) return;
  if (rows.size() != n)
    throw std::invalid_argument(std::string("particle column ") + name + " has " +
                                std::to_string(rows.size()) + " rows, id has " + std::to_string(n));
  h5::write_dataset(group, name, {static_cast<hsize_t>(n), K}, rows.front().data(), unit);
}

template <std::size_t K>
void read_optional_rows(hid_t group, const char* name, std::vector<std::array<double, K>>& rows,
                        std::size_t n, const std::string& source) {
  if (!h5::exists(group, name)) return;
  const std::string field = std::string("/particles/") + name;
  std::vector<hsize_t> dims;
  std::vector<double> flat;
  try {
    flat = h5::read_dataset<double>(group, name, &dims);
  } catch (const h5::Error& e) {
    throw InputError(source, field, std::string("expected a numeric dataset (") + e.what() + ")");
  }
  if (dims.size() != 2 || dims[0] != n || dims[1] != K)
    throw InputError(source, field,
                     "expected an N x " + std::to_string(K) + " dataset (N = " + std::to_string(n) + ")");
  rows.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < K; ++k) {
      rows[i][k] = flat[K * i + k];
      if (!std::isfinite(rows[i][k])) throw InputError(source, field, "expected finite values");
    }
}

}  // namespace

void ParticleRecords::resize(std::size_t n) {
  for_each_column(*this, [n](const ParticleColumn&, auto& column) { column.resize(n); });
}

void write_snapshot_header(hid_t file, const SnapshotHeader& h) {
  h5::write_attribute(file, "schema_version", kParticleSnapshotSchemaVersion);
  h5::write_attribute(file, "time_s", h.time_s);
  h5::write_attribute(file, "step", static_cast<long long>(h.step));
  h5::write_attribute(file, "domain_m", std::vector<double>(h.domain_m.begin(), h.domain_m.end()));
  h5::write_attribute(file, "cells", std::vector<long long>(h.cells.begin(), h.cells.end()));
  h5::write_attribute(file, "periodic", std::vector<long long>(h.periodic.begin(), h.periodic.end()));
  h5::write_attribute(file, "gravity_m_s2",
                      std::vector<double>(h.gravity_m_s2.begin(), h.gravity_m_s2.end()));
  h5::write_attribute(file, "fluid_density", h.fluid_density);
  h5::write_attribute(file, "fluid_viscosity", h.fluid_viscosity);
  h5::write_attribute(file, "body_force_x", h.body_force_x);
  h5::write_attribute(file, "provenance", h.provenance);
}

void write_particle_records(hid_t file, const ParticleRecords& p) {
  const std::size_t n = p.size();
  for_each_column(p, [&](const ParticleColumn& c, const auto& column) {
    if (column.size() != n)
      throw std::invalid_argument("particle column " + std::string(c.name) + " has " +
                                  std::to_string(column.size()) + " rows, id has " + std::to_string(n));
  });
  h5::Handle g = h5::create_group(file, "particles");
  write_optional_rows(g, "D_hydro", p.d_hydro, n, "N m");
  write_optional_rows(g, "Q_hydro_yy", p.q_hydro_yy, n, "N m^2");
  for_each_column(p, [&](const ParticleColumn& c, const auto& column) {
    using V = typename std::decay_t<decltype(column)>::value_type;
    const std::string name(c.name), unit(c.unit);
    if constexpr (std::is_same_v<V, std::array<double, 3>>)
      h5::write_dataset(g, name, {static_cast<hsize_t>(n), 3},
                        column.empty() ? nullptr : column.front().data(), unit);
    else
      h5::write_dataset(g, name, {static_cast<hsize_t>(n)}, column.data(), unit);
  });
}

void write_particle_snapshot(const std::filesystem::path& path, const SnapshotHeader& header,
                             const ParticleRecords& particles) {
  write_hdf5_atomically(path, [&](hid_t file) {
    write_snapshot_header(file, header);
    write_particle_records(file, particles);
  });
}

SnapshotHeader read_snapshot_header(hid_t file, const std::string& source) {
  SnapshotHeader h;
  auto number = [&](const char* name) {
    try {
      const double v = h5::read_double_attribute(file, name);
      if (!std::isfinite(v)) throw InputError(source, name, "expected a finite number");
      return v;
    } catch (const h5::Error& e) {
      throw InputError(source, name, std::string("expected a numeric root attribute (") + e.what() + ")");
    }
  };
  try {
    const long long version = h5::read_int_attribute(file, "schema_version");
    if (version != kParticleSnapshotSchemaVersion)
      throw InputError(source, "schema_version",
                       "expected " + std::to_string(kParticleSnapshotSchemaVersion) + ", got " +
                           std::to_string(version) + " (a snapshot of another rheobed version)");
    h.step = h5::read_int_attribute(file, "step");
  } catch (const h5::Error& e) {
    throw InputError(source, "schema_version",
                     std::string("expected integer root attributes schema_version and step (") + e.what() +
                         "): not a rheobed particle snapshot");
  }
  h.time_s = number("time_s");
  h.domain_m = attribute3<double>(file, "domain_m", source);
  for (double L : h.domain_m)
    if (!(L > 0) || !std::isfinite(L)) throw InputError(source, "domain_m", "expected 3 lengths > 0 [m]");
  h.cells = attribute3<std::int64_t>(file, "cells", source);
  h.periodic = attribute3<std::int64_t>(file, "periodic", source);
  h.gravity_m_s2 = attribute3<double>(file, "gravity_m_s2", source);
  for (double g : h.gravity_m_s2)
    if (!std::isfinite(g)) throw InputError(source, "gravity_m_s2", "expected 3 finite numbers [m/s^2]");
  h.fluid_density = number("fluid_density");
  h.fluid_viscosity = number("fluid_viscosity");
  h.body_force_x = number("body_force_x");
  try {
    h.provenance = h5::read_string_attribute(file, "provenance");
  } catch (const h5::Error& e) {
    throw InputError(source, "provenance",
                     std::string("expected a string root attribute (") + e.what() + ")");
  }
  return h;
}

ParticleRecords read_particle_records(hid_t file, const std::string& source) {
  if (!h5::exists(file, "particles"))
    throw InputError(source, "/particles", "missing group: not a particle file");
  h5::Handle g;
  try {
    g = h5::open_group(file, "particles");
  } catch (const h5::Error& e) {
    throw InputError(source, "/particles", std::string("expected a group (") + e.what() + ")");
  }
  ParticleRecords p;
  std::size_t n = 0;
  bool first = true;
  for_each_column(p, [&](const ParticleColumn& c, auto& column) {
    using V = typename std::decay_t<decltype(column)>::value_type;
    const std::string field = "/particles/" + std::string(c.name);
    std::vector<hsize_t> dims;
    try {
      if constexpr (std::is_same_v<V, std::array<double, 3>>) {
        const std::vector<double> flat = h5::read_dataset<double>(g, std::string(c.name), &dims);
        if (dims.size() != 2 || dims[1] != 3) throw InputError(source, field, "expected an N x 3 dataset");
        column.resize(dims[0]);
        for (std::size_t i = 0; i < column.size(); ++i)
          column[i] = {flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]};
        for (double v : flat)
          if (!std::isfinite(v)) throw InputError(source, field, "expected finite values");
      } else {
        column = h5::read_dataset<V>(g, std::string(c.name), &dims);
        if (!(dims.size() == 1 || (dims.size() == 2 && dims[1] == 1)))
          throw InputError(source, field, "expected a dataset of N values");
        if constexpr (std::is_same_v<V, double>)
          for (double v : column)
            if (!std::isfinite(v)) throw InputError(source, field, "expected finite values");
      }
    } catch (const h5::Error& e) {
      throw InputError(source, field, std::string("expected a numeric dataset (") + e.what() + ")");
    }
    if (first) n = column.size(), first = false;
    if (column.size() != n)
      throw InputError(
          source, field,
          "expected " + std::to_string(n) + " rows (as /particles/id), got " + std::to_string(column.size()));
  });
  read_optional_rows(g, "D_hydro", p.d_hydro, n, source);
  read_optional_rows(g, "Q_hydro_yy", p.q_hydro_yy, n, source);
  for (double r : p.radius)
    if (!(r > 0)) throw InputError(source, "/particles/radius", "expected radii > 0 [m]");
  for (double d : p.density)
    if (!(d > 0)) throw InputError(source, "/particles/density", "expected densities > 0 [kg/m^3]");
  return p;
}

void write_contact_records(hid_t file, const ContactRecords& c) {
  const std::size_t m = c.size();
  for (const auto* v : {&c.branch, &c.f_normal, &c.f_tangential, &c.f_lubrication})
    if (v->size() != m) throw std::invalid_argument("contact records differ in length");
  if (c.second.size() != m) throw std::invalid_argument("contact records differ in length");
  h5::Handle g = h5::create_group(file, "contacts");
  h5::write_dataset(g, "first", {static_cast<hsize_t>(m)}, c.first.data(), "1");
  h5::write_dataset(g, "second", {static_cast<hsize_t>(m)}, c.second.data(), "1");
  for (auto [name, v, unit] : {std::tuple{"branch", &c.branch, "m"},
                               {"F_normal", &c.f_normal, "N"},
                               {"F_tangential", &c.f_tangential, "N"},
                               {"F_lubrication", &c.f_lubrication, "N"}})
    h5::write_dataset(g, name, {static_cast<hsize_t>(m), 3}, v->empty() ? nullptr : v->front().data(), unit);
}

std::optional<ContactRecords> read_contact_records(hid_t file, const std::string& source) {
  if (!h5::exists(file, "contacts")) return std::nullopt;
  ContactRecords c;
  try {
    h5::Handle g = h5::open_group(file, "contacts");
    std::vector<hsize_t> dims;
    c.first = h5::read_dataset<std::int64_t>(g, "first", &dims);
    c.second = h5::read_dataset<std::int64_t>(g, "second", &dims);
    const std::size_t m = c.first.size();
    if (c.second.size() != m)
      throw InputError(source, "/contacts/second", "expected as many rows as /contacts/first");
    for (auto [name, v] : {std::pair{"branch", &c.branch},
                           {"F_normal", &c.f_normal},
                           {"F_tangential", &c.f_tangential},
                           {"F_lubrication", &c.f_lubrication}}) {
      const std::vector<double> flat = h5::read_dataset<double>(g, name, &dims);
      if (flat.size() != 3 * m)
        throw InputError(source, std::string("/contacts/") + name,
                         "expected " + std::to_string(m) + " x 3 values");
      v->resize(m);
      for (std::size_t i = 0; i < m; ++i) {
        (*v)[i] = {flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]};
        for (double x : (*v)[i])
          if (!std::isfinite(x))
            throw InputError(source, std::string("/contacts/") + name, "expected finite values");
      }
    }
  } catch (const h5::Error& e) {
    throw InputError(source, "/contacts", std::string("expected the contact records (") + e.what() + ")");
  }
  return c;
}

namespace {

// A snapshot file opened for reading (InputError naming it when it is not a readable HDF5 file).
h5::Handle open_snapshot(const std::filesystem::path& path, const std::string& source) {
  if (!h5::is_hdf5(path))
    throw InputError(source, "", "expected an HDF5 particle snapshot (no such HDF5 file)");
  try {
    return h5::open_file_readonly(path);
  } catch (const h5::Error& e) {
    throw InputError(source, "", std::string("expected a readable HDF5 file (") + e.what() + ")");
  }
}

}  // namespace

ParticleSnapshot read_particle_snapshot(const std::filesystem::path& path) {
  const std::string source = path.string();
  h5::QuietErrors quiet;
  h5::Handle file = open_snapshot(path, source);
  ParticleSnapshot s;
  s.header = read_snapshot_header(file, source);
  s.particles = read_particle_records(file, source);
  return s;
}

std::optional<double> read_flow_rate_per_width(const std::filesystem::path& path) {
  const std::string source = path.string();
  h5::QuietErrors quiet;
  h5::Handle file = open_snapshot(path, source);
  const SnapshotHeader header = read_snapshot_header(file, source);
  std::optional<double> flow_rate;
  // <u>(y) on the rows: u of /fluid (cells[2] x cells[1] x cells[0], x fastest) averaged over x and z, or
  // /fluid_planes/u as it is; q = sum over rows of <u> dy.
  const auto ny = static_cast<std::size_t>(header.cells[1]);
  const double dy = header.domain_m[1] / static_cast<double>(header.cells[1]);
  try {
    std::vector<double> u;
    std::string field;
    if (h5::exists(file, "fluid_planes/u")) {
      field = "/fluid_planes/u";
      u = h5::read_vector(h5::open_group(file, "fluid_planes"), "u");
      if (u.size() != ny) throw InputError(source, field, "expected cells[1] values");
    } else if (h5::exists(file, "fluid/u")) {
      field = "/fluid/u";
      u = h5::read_dataset<double>(h5::open_group(file, "fluid"), "u");
      const std::size_t plane = static_cast<std::size_t>(header.cells[0] * header.cells[2]);
      if (u.size() != plane * ny)
        throw InputError(source, field, "expected cells[2] x cells[1] x cells[0] values");
    }
    if (!field.empty()) {
      double q = 0;
      for (double x : u) q += x;
      q *= dy / static_cast<double>(u.size() / ny);
      if (!std::isfinite(q)) throw InputError(source, field, "expected finite values");
      flow_rate = q;
    }
  } catch (const h5::Error& e) {
    throw InputError(source, "/fluid", std::string("expected the fluid's u (") + e.what() + ")");
  }
  return flow_rate;
}

}  // namespace rheobed::base
