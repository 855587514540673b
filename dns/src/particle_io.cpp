#include "rheobed/dns/particle_io.hpp"

#include <tuple>
#include <utility>

#include "rheobed/base/atomic_file.hpp"
#include "rheobed/base/error.hpp"
#include "rheobed/base/h5.hpp"

namespace rheobed::dns {
namespace h5 = base::h5;
namespace {

base::Vec3Column to_column(const std::vector<Vec3>& v) {
  base::Vec3Column out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = {v[i].x, v[i].y, v[i].z};
  return out;
}

void assign(std::vector<Vec3>& to, const base::Vec3Column& from) {
  to.resize(from.size());
  for (std::size_t i = 0; i < from.size(); ++i) to[i] = {from[i][0], from[i][1], from[i][2]};
}
void assign(base::Vec3Column& to, const std::vector<Vec3>& from) {
  to = to_column(from);
}
template <class T>
void assign(std::vector<T>& to, const std::vector<T>& from) {
  to = from;
}

// Each entry of ParticleSet's field table (particle_set.hpp) beside the column of the schema that holds it
// (base/particle_snapshot.hpp): snapshots, beds and checkpoints all go through it. A list of its own (the
// schema's names differ), held to the table's length.
constexpr auto kColumns =
    std::make_tuple(std::pair{&ParticleSet::id, &base::ParticleRecords::id},
                    std::pair{&ParticleSet::fixed, &base::ParticleRecords::fixed},
                    std::pair{&ParticleSet::radius, &base::ParticleRecords::radius},
                    std::pair{&ParticleSet::density, &base::ParticleRecords::density},
                    std::pair{&ParticleSet::x, &base::ParticleRecords::x},
                    std::pair{&ParticleSet::u, &base::ParticleRecords::u},
                    std::pair{&ParticleSet::omega, &base::ParticleRecords::omega},
                    std::pair{&ParticleSet::f_hydro, &base::ParticleRecords::f_hydro},
                    std::pair{&ParticleSet::f_normal, &base::ParticleRecords::f_contact_normal},
                    std::pair{&ParticleSet::f_tangential, &base::ParticleRecords::f_contact_tangential},
                    std::pair{&ParticleSet::f_lubrication, &base::ParticleRecords::f_lubrication},
                    std::pair{&ParticleSet::f_gravity, &base::ParticleRecords::f_gravity},
                    std::pair{&ParticleSet::t_hydro, &base::ParticleRecords::t_hydro},
                    std::pair{&ParticleSet::t_contact, &base::ParticleRecords::t_contact});
static_assert(std::tuple_size_v<decltype(kColumns)> == ParticleSet::field_count(),
              "every field of ParticleSet::fields() needs its column of the particle schema");

// f(set member, record member) for every column.
template <class Set, class Records, class F>
void for_each_pair(Set& p, Records& r, F&& f) {
  std::apply([&](auto... column) { (f(p.*column.first, r.*column.second), ...); }, kColumns);
}

base::ParticleRecords to_records(const ParticleSet& p) {
  base::ParticleRecords r;
  for_each_pair(p, r, [](const auto& from, auto& to) { assign(to, from); });
  return r;
}

ParticleSet from_records(const base::ParticleRecords& r) {
  ParticleSet p;
  for_each_pair(p, r, [](auto& to, const auto& from) { assign(to, from); });
  return p;
}

void write_vec3(hid_t loc, const std::string& name, const std::vector<Vec3>& v, const std::string& unit) {
  const base::Vec3Column c = to_column(v);
  h5::write_dataset(loc, name, {static_cast<hsize_t>(c.size()), 3}, c.empty() ? nullptr : c.front().data(),
                    unit);
}

std::vector<Vec3> read_vec3(hid_t loc, const std::string& name, std::size_t n) {
  std::vector<hsize_t> dims;
  const auto flat = h5::read_dataset<double>(loc, name, &dims);
  if (flat.size() != 3 * n) throw h5::Error(name + " must be " + std::to_string(n) + " x 3");
  std::vector<Vec3> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = {flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]};
  return v;
}

// Opens a particle file for reading: an InputError naming it when it is not one.
h5::Handle open(const std::filesystem::path& path, const char* what) {
  if (!h5::is_hdf5(path))
    throw base::InputError(path.string(), "", std::string("expected ") + what + " (an HDF5 file)");
  try {
    return h5::open_file_readonly(path);
  } catch (const h5::Error& e) {
    throw base::InputError(path.string(), "", std::string("expected ") + what + " (" + e.what() + ")");
  }
}

// The schema's contact records of the DEM's.
base::ContactRecords to_contact_records(const std::vector<Dem::ContactForce>& contacts) {
  base::ContactRecords r;
  for (const Dem::ContactForce& c : contacts) {
    r.first.push_back(c.first), r.second.push_back(c.second);
    r.branch.push_back({c.branch.x, c.branch.y, c.branch.z});
    r.f_normal.push_back({c.normal.x, c.normal.y, c.normal.z});
    r.f_tangential.push_back({c.tangential.x, c.tangential.y, c.tangential.z});
    r.f_lubrication.push_back({c.lubrication.x, c.lubrication.y, c.lubrication.z});
  }
  return r;
}

}  // namespace

void write_particle_group(hid_t file, const ParticleSet& particles,
                          const std::vector<Dem::ContactForce>* contacts,
                          const std::vector<std::array<double, 12>>* moments) {
  base::ParticleRecords records = to_records(particles);
  if (moments)
    for (const auto& m : *moments) {
      records.d_hydro.push_back({m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8]});
      records.q_hydro_yy.push_back({m[9], m[10], m[11]});
    }
  base::write_particle_records(file, records);
  if (contacts) base::write_contact_records(file, to_contact_records(*contacts));
}

void write_particle_snapshot(const std::filesystem::path& path, const ParticleSet& particles,
                             const SnapshotInfo& info, const std::vector<Dem::ContactForce>* contacts) {
  base::write_hdf5_atomically(path, [&](hid_t file) {
    base::write_snapshot_header(file, info);
    write_particle_group(file, particles, contacts);
  });
}

ParticleSet read_particles(const std::filesystem::path& path) {
  h5::QuietErrors quiet;
  h5::Handle file = open(path, "a particle file");
  return from_records(base::read_particle_records(file, path.string()));
}

void write_dem_checkpoint(const std::filesystem::path& path, const DemState& s, const SnapshotInfo& info,
                          const std::function<void(hid_t)>& extra) {
  base::write_hdf5_atomically(path, [&](hid_t file) {
    base::write_snapshot_header(file, info);
    base::write_particle_records(file, to_records(s.particles));
    h5::Handle g = h5::create_group(file, "dem");
    write_vec3(g, "x_at_build", s.x_at_build, "m");
    std::vector<std::int64_t> first, second;
    std::vector<double> kn, dn, kt, dt, sliding, dry;
    std::vector<Vec3> xi;
    for (const auto& c : s.contacts) {
      first.push_back(c.first), second.push_back(c.second);
      kn.push_back(c.normal.stiffness), dn.push_back(c.normal.damping);
      kt.push_back(c.tangential.stiffness), dt.push_back(c.tangential.damping);
      xi.push_back(c.spring.xi), sliding.push_back(c.spring.sliding ? 1.0 : 0.0);
      dry.push_back(c.dry ? 1.0 : 0.0);
    }
    const std::vector<hsize_t> m = {static_cast<hsize_t>(first.size())};
    h5::write_dataset(g, "first", m, first.data(), "1");
    h5::write_dataset(g, "second", m, second.data(), "1");
    h5::write_vector(g, "normal_k", kn, "N/m^1.5");
    h5::write_vector(g, "normal_d", dn, "kg/s");
    h5::write_vector(g, "tangential_k", kt, "N/m");
    h5::write_vector(g, "tangential_d", dt, "kg/s");
    write_vec3(g, "xi", xi, "m");
    h5::write_vector(g, "sliding", sliding, "1");
    h5::write_vector(g, "dry", dry, "1");
    h5::write_attribute(g, "evaluation", static_cast<long long>(s.evaluation));
    if (!s.rank_counts.empty())
      h5::write_attribute(g, "rank_counts",
                          std::vector<long long>(s.rank_counts.begin(), s.rank_counts.end()));
    if (extra) extra(file);
  });
}

bool has_contact_history(const std::filesystem::path& path) {
  h5::QuietErrors quiet;
  if (!h5::is_hdf5(path)) return false;
  try {
    h5::Handle file = h5::open_file_readonly(path);
    return h5::exists(file, "dem");
  } catch (const h5::Error&) {
    return false;
  }
}

DemState read_dem_checkpoint(const std::filesystem::path& path, std::int64_t& step, double& time,
                             const std::function<void(hid_t)>& extra) {
  h5::QuietErrors quiet;
  h5::Handle file = open(path, "a particle checkpoint or bed");
  const std::string source = path.string();
  DemState s;
  s.particles = from_records(base::read_particle_records(file, source));
  try {
    step = h5::read_int_attribute(file, "step");
    time = h5::read_double_attribute(file, "time_s");
    if (!h5::exists(file, "dem")) throw h5::Error("missing group /dem (not a particle checkpoint or bed)");
    h5::Handle g = h5::open_group(file, "dem");
    s.x_at_build = read_vec3(g, "x_at_build", s.particles.size());
    s.evaluation = static_cast<std::uint64_t>(h5::read_int_attribute(g, "evaluation"));
    if (h5::has_attribute(g, "rank_counts"))
      for (long long c : h5::read_int_attributes(g, "rank_counts")) s.rank_counts.push_back(c);
    const auto kn = h5::read_vector(g, "normal_k");
    const std::size_t m = kn.size();
    const auto first = h5::read_dataset<std::int64_t>(g, "first"),
               second = h5::read_dataset<std::int64_t>(g, "second");
    const auto dn = h5::read_vector(g, "normal_d"), kt = h5::read_vector(g, "tangential_k"),
               dt = h5::read_vector(g, "tangential_d"), sl = h5::read_vector(g, "sliding");
    const auto xi = read_vec3(g, "xi", m);
    // "dry" (dry collisions, CouplingOptions::dry_collisions) is absent from files written before it: their
    // contacts count as wet, the behaviour of those runs.
    const auto dry = h5::exists(g, "dry") ? h5::read_vector(g, "dry") : std::vector<double>(m, 0.0);
    for (const std::size_t len :
         {first.size(), second.size(), dn.size(), kt.size(), dt.size(), sl.size(), dry.size()})
      if (len != m) throw h5::Error("the /dem contact datasets differ in length");
    for (std::size_t i = 0; i < m; ++i)
      s.contacts.push_back(
          {first[i], second[i], {kn[i], dn[i]}, {kt[i], dt[i]}, {xi[i], sl[i] != 0}, dry[i] != 0});
    if (extra) extra(file);
  } catch (const h5::Error& e) {
    throw base::InputError(source, "/dem",
                           std::string("expected a particle checkpoint or bed (") + e.what() + ")");
  }
  return s;
}

std::vector<base::xdmf::Field> particle_xdmf_fields(bool moments) {
  std::vector<base::xdmf::Field> f;
  for (const base::ParticleColumn& c : base::kParticleColumns) {
    if (c.name == "x") continue;
    const std::string type = c.type == "int64" ? "Int" : (c.type == "uint8" ? "UChar" : "Float");
    f.push_back({std::string(c.name), "/particles/" + std::string(c.name), c.components, type});
  }
  if (moments) {
    f.push_back({"D_hydro", "/particles/D_hydro", 9, "Float"});
    f.push_back({"Q_hydro_yy", "/particles/Q_hydro_yy", 3, "Float"});
  }
  return f;
}

}  // namespace rheobed::dns
