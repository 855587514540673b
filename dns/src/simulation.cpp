#include "rheobed/dns/simulation.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>

#include "rheobed/base/atomic_file.hpp"
#include "rheobed/base/constants.hpp"
#include "rheobed/base/h5.hpp"
#include "rheobed/base/particle_snapshot.hpp"
#include "rheobed/base/xdmf.hpp"
#include "rheobed/dns/ibm.hpp"
#include "rheobed/version.hpp"

#include "collective.hpp"

namespace rheobed::dns {
namespace {

namespace h5 = base::h5;
using base::kPi;

volatile std::sig_atomic_t g_stop_requested = 0;
volatile std::sig_atomic_t g_stop_signal = 0;

std::vector<base::TimeSeries::Column> series_columns(bool particles) {
  std::vector<base::TimeSeries::Column> c = {{"step", "1"},
                                             {"time_s", "s"},
                                             {"dt_s", "s"},
                                             {"flow_rate_m2_s", "m^2/s"},
                                             {"wall_shear_lower_pa", "Pa"},
                                             {"wall_shear_upper_pa", "Pa"},
                                             {"kinetic_energy_j", "J"},
                                             {"max_divergence_1_s", "1/s"},
                                             {"body_force_n_m3", "N/m^3"}};
  if (particles)
    c.insert(c.end(), {{"particle_kinetic_energy_j", "J"},
                       {"contacts", "1"},
                       {"max_particle_speed_m_s", "m/s"},
                       {"dem_substeps", "1"}});
  return c;
}

std::string snap_name(std::int64_t step) {
  char b[40];
  std::snprintf(b, sizeof b, "snap_%08lld.h5", static_cast<long long>(step));
  return b;
}

const char* variable_name(Variable v) {
  return v == kPressure ? "p" : (v == 0 ? "u" : (v == 1 ? "v" : "w"));
}

}  // namespace

void request_stop(int signal) {
  g_stop_requested = 1;
  g_stop_signal = signal;
}

int stop_signal() {
  return g_stop_signal;
}

bool stop_requested() {
  return g_stop_requested != 0;
}

Simulation::Simulation(const Scene& scene, MPI_Comm comm, std::filesystem::path out_dir,
                       base::Reporter& reporter, const std::filesystem::path& wisdom,
                       const std::filesystem::path& scene_dir)
    : scene_(scene),
      comm_(comm),
      slab_(decompose(scene.domain, comm, scene.source)),
      out_(std::move(out_dir)),
      reporter_(reporter),
      tracks_(scene.track),
      series_(series_columns(scene.coupled())) {
  validate(scene_, scene_.source);
  if (scene_.particles && !scene_.has_fluid)
    throw SceneError(scene_.source, "fluid", "a dry particle scene runs in DemRun (dem_run.hpp)");
  // Measured FFT plans come from stored wisdom when there is some, so restarts reuse the same plans.
  const bool measure = scene_.fluid.fft_planning == FftPlanning::kMeasure;
  const std::filesystem::path stored = wisdom.empty() ? out_ / "fftw_wisdom" : wisdom;
  if (measure && std::filesystem::exists(stored)) load_fft_wisdom(stored.string(), comm_);
  fluid_ = std::make_unique<Fluid>(scene_.domain, slab_, scene_.fluid);
  // Initial condition (cell-face values of u; v = w = 0).
  const Domain& d = scene_.domain;
  const double L = d.length(1), eta = scene_.fluid.viscosity;
  for (int k = 0; k < slab_.nz; ++k)
    for (int j = 0; j < d.cells[1]; ++j) {
      const double y = (j + 0.5) * d.spacing;
      double u = 0;
      switch (scene_.initial) {
        case InitialKind::kRest:
          break;
        case InitialKind::kPoiseuille:
          u = scene_.fluid.body_force / (2 * eta) * y * (L - y);
          break;
        case InitialKind::kCouette:
          u = d.lower_wall_velocity[0] + (d.upper_wall_velocity[0] - d.lower_wall_velocity[0]) * y / L;
          break;
        case InitialKind::kShearWave:
          u = scene_.amplitude * std::sin(2 * kPi * scene_.periods * y / L);
          break;
      }
      for (int i = 0; i < d.cells[0]; ++i) fluid_->u[0](i, j, k) = u;
    }
  fluid_->fill_all_ghosts();
  if (scene_.coupled()) build_particles(scene_dir);
  if (scene_.paper_run) drive_paper_run();
}

void Simulation::drive_paper_run() {
  // Match "Sh" takes the submerged weight of the mobile spheres: one density and one diameter (scene.hpp).
  std::optional<double> density, diameter;
  double gravity = 0;
  if (dem_) {
    const ParticleSet& p = dem_->particles();
    bool uniform = true;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.fixed[i]) continue;
      if (!density) density = p.density[i], diameter = 2 * p.radius[i];
      uniform = uniform && std::abs(p.density[i] - *density) <= 1e-9 * *density &&
                std::abs(2 * p.radius[i] - *diameter) <= 1e-9 * *diameter;
    }
    if (!uniform) {
      if (scene_.paper_run->match == PaperMatch::kShields)
        throw SceneError(scene_.source, "paper_run.match",
                         "\"Sh\" needs mobile spheres of one density and one diameter; use \"Re\"");
      density.reset(), diameter.reset();
    }
    const Vec3 g = dem_->options().gravity;
    gravity = std::sqrt(g.x * g.x + g.y * g.y + g.z * g.z);
  }
  paper_ = paper_driving(scene_, density, diameter, gravity);
  fluid_->set_forcing(paper_->body_force);
  std::ostringstream line;
  const PaperRunRow& row = paper_run_row(scene_.paper_run->run);
  line << "paper run " << row.name << " (match "
       << (scene_.paper_run->match == PaperMatch::kReynolds ? "Re" : "Sh")
       << "): F_x = " << paper_->body_force << " N/m^3, Re_ref = " << paper_->reynolds
       << ", Sh_ref = " << paper_->shields << ", y_ref = " << paper_->y_ref << " m, u_ref = " << paper_->u_ref
       << " m/s, t_base = " << paper_->t_base << " s (the run spans t/t_base " << row.t_start << "-"
       << row.t_end;
  if (row.t_avg_end > row.t_avg_start) line << ", averaged over " << row.t_avg_start << "-" << row.t_avg_end;
  line << ")";
  if (slab_.rank == 0) reporter_.progress(line.str());
}

Simulation::~Simulation() = default;

void Simulation::build_particles(const std::filesystem::path& scene_dir) {
  // The DEM is replicated: every rank runs the same one on MPI_COMM_SELF (coupling.hpp), reading the file.
  // The first step's T_c: a fixed step, or the cap (run() sets N_c dt before every step).
  collision_steps_ = scene_.ibm->collision_steps;
  const DemOptions options = dem_options(scene_, scene_.dt ? *scene_.dt : *scene_.max_dt);
  std::filesystem::path file = scene_.particles->initial.value_or(std::string());
  if (!scene_.particles->initial) {  // spheres given in the scene
    try {
      dem_ = std::make_unique<Dem>(scene_spheres(*scene_.particles), options, MPI_COMM_SELF);
    } catch (const std::invalid_argument& e) {
      throw SceneError(scene_.source, "particles.spheres", e.what());
    }
  }
  if (file.is_relative() && !file.empty()) file = scene_dir / file;
  if (std::error_code ec; !dem_ && !std::filesystem::is_regular_file(file, ec))
    throw SceneError(scene_.source, "particles.initial",
                     "expected a particles file (a snapshot, bed or checkpoint .h5): " + file.string() +
                         " does not exist");
  if (!dem_) try {
      if (has_contact_history(file)) {  // a bed keeps its resting contacts (dem_run.cpp)
        std::int64_t ignored_step = 0;
        double ignored_time = 0;
        dem_ = std::make_unique<Dem>(read_dem_checkpoint(file, ignored_step, ignored_time), options,
                                     MPI_COMM_SELF);
      } else {
        dem_ = std::make_unique<Dem>(read_particles(file), options, MPI_COMM_SELF);
      }
    } catch (const std::invalid_argument& e) {  // the particles do not fit the box or each other
      throw SceneError(file.string(), "particles.initial", e.what());
    }
  if (dem_->global_size() == 0) throw SceneError(file.string(), "particles.initial", "holds no particles");
  if (const std::int64_t id = tracks_.missing(dem_->particles()); id >= 0)
    throw SceneError(scene_.source, "output.track",
                     "particle " + std::to_string(id) + " is not in the scene");
  // Walls in x or z are the fluid's and the IBM's, not the DEM's: spheres must keep away from them.
  for (int a : {0, 2})
    if (scene_.domain.wall(a)) side_walls_.push_back(a);
  check_side_walls();
  dem_->record_contacts(true);  // /contacts in the snapshots (the last DEM sub-step's)
  ibm_ = std::make_unique<ImmersedBoundary>(scene_.domain, slab_, scene_.ibm->ibm);
  coupling_ = std::make_unique<ParticleCoupling>(*fluid_, *ibm_, *dem_, scene_.ibm->coupling);
}

SnapshotInfo Simulation::snapshot_info() const {
  SnapshotInfo info;
  const Domain& d = scene_.domain;
  info.time_s = time_;
  info.step = step_;
  info.domain_m = {d.length(0), d.length(1), d.length(2)};
  info.cells = {d.cells[0], d.cells[1], d.cells[2]};
  info.periodic = {!d.wall(0), !d.wall(1), !d.wall(2)};
  const Vec3 g = dem_ ? dem_->options().gravity : Vec3{};
  info.gravity_m_s2 = {g.x, g.y, g.z};
  info.fluid_density = scene_.fluid.density;
  info.fluid_viscosity = scene_.fluid.viscosity;
  info.body_force_x = fluid_->forcing();
  info.provenance = provenance();
  return info;
}

void Simulation::open_outputs() {
  open_run_directory(out_, to_toml(scene_), slab_.rank, comm_);
  if (scene_.fluid.fft_planning == FftPlanning::kMeasure)
    save_fft_wisdom((out_ / "fftw_wisdom").string(), comm_);
}

std::string Simulation::provenance() const {
  std::ostringstream s;
  s << "rheobed " << kVersion << " (" << kGitSha << "); MPI ranks " << slab_.ranks << ", z-slabs of "
    << slab_.nz << " planes";
  return s.str();
}

std::vector<double> Simulation::gather(Variable var) const {
  const Field& f = var == kPressure ? fluid_->p : fluid_->u[var];
  const Domain& d = scene_.domain;
  const int nx = d.cells[0], ny = d.cells[1], nz = slab_.nz;
  std::vector<double> local(static_cast<std::size_t>(nx) * ny * nz);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) local[(static_cast<std::size_t>(k) * ny + j) * nx + i] = f(i, j, k);
  std::vector<double> global(slab_.rank == 0 ? local.size() * slab_.ranks : 0);
  MPI_Gather(local.data(), static_cast<int>(local.size()), MPI_DOUBLE, global.data(),
             static_cast<int>(local.size()), MPI_DOUBLE, 0, comm_);
  return global;
}

void Simulation::scatter(Variable var, const std::vector<double>& global) {
  Field& f = var == kPressure ? fluid_->p : fluid_->u[var];
  const Domain& d = scene_.domain;
  const int nx = d.cells[0], ny = d.cells[1], nz = slab_.nz;
  std::vector<double> local(static_cast<std::size_t>(nx) * ny * nz);
  MPI_Scatter(global.data(), static_cast<int>(local.size()), MPI_DOUBLE, local.data(),
              static_cast<int>(local.size()), MPI_DOUBLE, 0, comm_);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) f(i, j, k) = local[(static_cast<std::size_t>(k) * ny + j) * nx + i];
}

namespace {
// The coupling's state in /coupling of a checkpoint (n spheres, in the order of /particles... of the DEM's
// owned set, which a one-rank run keeps).
void write_vec3s(hid_t group, const char* name, const std::vector<Vec3>& v, const char* unit) {
  std::vector<double> flat;
  flat.reserve(3 * v.size());
  for (const Vec3& x : v) flat.insert(flat.end(), {x.x, x.y, x.z});
  h5::write_dataset(group, name, {static_cast<hsize_t>(v.size()), 3}, flat.data(), unit);
}
std::vector<Vec3> read_vec3s(hid_t group, const char* name, std::size_t n) {
  const auto flat = h5::read_dataset<double>(group, name);
  if (flat.size() != 3 * n) throw h5::Error(std::string("/coupling/") + name + " has the wrong size");
  std::vector<Vec3> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = {flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]};
  return v;
}
}  // namespace

void Simulation::write_checkpoint(const std::filesystem::path& path) {
  std::vector<double> fields[4];
  for (Variable v : {0, 1, 2, kPressure}) fields[v + 1] = gather(v);
  DemState dem_state;
  CouplingState coupling_state;
  if (dem_) {
    dem_state = dem_->state();
    coupling_state = coupling_->state();
  }
  if (slab_.rank != 0) return;
  const Domain& d = scene_.domain;
  const std::vector<hsize_t> dims = {static_cast<hsize_t>(d.cells[2]), static_cast<hsize_t>(d.cells[1]),
                                     static_cast<hsize_t>(d.cells[0])};
  // The fluid's part; with particles the particle checkpoint's header already holds time_s, step,
  // body_force_x, cells and provenance.
  auto fluid_part = [&](hid_t file, bool header) {
    if (header) {
      h5::write_attribute(file, "schema_version", 1LL);
      h5::write_attribute(file, "time_s", time_);
      h5::write_attribute(file, "step", static_cast<long long>(step_));
      h5::write_attribute(file, "body_force_x", fluid_->forcing());
      h5::write_attribute(file, "cells", std::vector<long long>{d.cells[0], d.cells[1], d.cells[2]});
      h5::write_attribute(file, "provenance", provenance());
    }
    h5::write_attribute(file, "scene", to_toml(scene_));
    for (Variable v : {0, 1, 2, kPressure})
      h5::write_dataset(file, variable_name(v), dims, fields[v + 1].data());
    series_.store(file, "series");
    std::vector<double> snaps;
    for (const auto& [s, t] : snapshots_) {
      snaps.push_back(static_cast<double>(s));
      snaps.push_back(t);
    }
    h5::write_dataset(file, "snapshots", {snapshots_.size(), 2}, snaps.data());
    tracks_.store(file);
  };
  if (dem_) {
    write_dem_checkpoint(path, dem_state, snapshot_info(), [&](hid_t file) {
      fluid_part(file, false);
      h5::Handle g = h5::create_group(file, "coupling");
      write_vec3s(g, "inner_linear", coupling_state.linear, "m^4/s");
      write_vec3s(g, "inner_angular", coupling_state.angular, "m^5/s");
      write_vec3s(g, "increment", coupling_state.increment, "m/s");
      write_vec3s(g, "angular_increment", coupling_state.angular_increment, "1/s");
    });
  } else {
    base::write_hdf5_atomically(path, [&](hid_t file) { fluid_part(file, true); });
  }
  write_series();
  if (!tracks_.empty() && slab_.rank == 0) tracks_.write(out_ / "tracks.h5", provenance());
}

void Simulation::restart(const std::filesystem::path& path) {
  std::vector<double> fields[4];
  double header[3] = {0, 0, 0};  // time, step, forcing
  std::string error;
  if (slab_.rank == 0) {
    try {
      if (!h5::is_hdf5(path)) throw h5::Error("not an HDF5 checkpoint");
      h5::Handle file = h5::open_file_readonly(path);
      const auto cells = h5::read_int_attributes(file, "cells");
      const Domain& d = scene_.domain;
      if (cells != std::vector<long long>{d.cells[0], d.cells[1], d.cells[2]})
        throw h5::Error("its grid differs from the scene's domain.cells");
      if (!accept_scene_changes_)
        if (const std::string refusal =
                restart_refusal(h5::read_string_attribute(file, "scene"), scene_, path.string());
            !refusal.empty())
          throw h5::Error(refusal);
      header[0] = h5::read_double_attribute(file, "time_s");
      header[1] = static_cast<double>(h5::read_int_attribute(file, "step"));
      header[2] = h5::read_double_attribute(file, "body_force_x");
      const std::size_t n = static_cast<std::size_t>(d.total_cells());
      for (Variable v : {0, 1, 2, kPressure}) {
        fields[v + 1] = h5::read_dataset<double>(file, variable_name(v));
        if (fields[v + 1].size() != n)
          throw h5::Error(std::string("dataset ") + variable_name(v) + " has the wrong size");
      }
      series_.load(file, "series");
      tracks_.load(file);
      std::vector<hsize_t> sd;
      const auto snaps = h5::read_dataset<double>(file, "snapshots", &sd);
      snapshots_.clear();
      for (std::size_t r = 0; 2 * r + 1 < snaps.size(); ++r)
        snapshots_.emplace_back(static_cast<std::int64_t>(snaps[2 * r]), snaps[2 * r + 1]);
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
  if (error = broadcast_error(error, comm_); !error.empty())
    throw base::InputError(path.string(), "--restart", "cannot restart from it: " + error);
  if (dem_) {  // one rank: the particles, their contacts and the coupling's integrals
    std::int64_t step = 0;
    double time = 0;
    CouplingState cs;
    DemState state;
    try {
      state = read_dem_checkpoint(path, step, time, [&](hid_t file) {
        if (!h5::exists(file, "coupling")) throw h5::Error("missing group /coupling (not a coupled run's)");
        h5::Handle g = h5::open_group(file, "coupling");
        const std::size_t n = dem_->owned();
        cs.linear = read_vec3s(g, "inner_linear", n);
        cs.angular = read_vec3s(g, "inner_angular", n);
        cs.increment = read_vec3s(g, "increment", n);
        cs.angular_increment = read_vec3s(g, "angular_increment", n);
      });
    } catch (const h5::Error& e) {
      throw base::InputError(path.string(), "--restart", std::string("cannot restart from it: ") + e.what());
    }
    if (state.particles.size() != dem_->global_size())
      throw base::InputError(path.string(), "--restart",
                             "the checkpoint holds " + std::to_string(state.particles.size()) +
                                 " particles, the scene's initial file " +
                                 std::to_string(dem_->global_size()));
    dem_->restore(state);
    coupling_->restore(cs);
  }
  MPI_Bcast(header, 3, MPI_DOUBLE, 0, comm_);
  time_ = header[0];
  step_ = static_cast<std::int64_t>(header[1]);
  // The forcing a flow rate had reached; a body force is the scene's (a restart that accepts a new force
  // takes it: before 2026-12-23 the checkpoint's force was kept, so a run chain never changed its forcing).
  if (scene_.fluid.flow_rate) fluid_->set_forcing(header[2]);
  for (Variable v : {0, 1, 2, kPressure}) scatter(v, fields[v + 1]);
  fluid_->fill_all_ghosts();
}

void Simulation::record_series(double dt, const FluidDiagnostics& g) {
  std::vector<double> row = {static_cast<double>(step_),
                             time_,
                             dt,
                             g.flow_rate,
                             g.wall_shear_lower,
                             g.wall_shear_upper,
                             g.kinetic_energy,
                             g.max_divergence,
                             fluid_->forcing()};
  if (dem_) {
    const auto& n = coupling_->substeps();
    row.insert(row.end(), {dem_->energy().kinetic, static_cast<double>(dem_->contacts()), dem_->max_speed(),
                           static_cast<double>(n[0] + n[1] + n[2])});
  }
  if (slab_.rank == 0) series_.append(row);
}

void Simulation::write_series() const {
  if (slab_.rank == 0)
    series_.write(out_ / "series.h5", {{"scene", to_toml(scene_)}, {"provenance", provenance()}});
}

void Simulation::write_snapshot() {
  std::vector<double> fields[4];
  for (Variable v : {0, 1, 2, kPressure}) fields[v + 1] = gather(v);
  // One file per output time (DESIGN.md §3): with particles, /particles (forces averaged over the step)
  // beside /fluid, under the header of the particle schema (gravity included).
  std::optional<ParticleSet> particles;
  std::vector<Dem::ContactForce> contacts;
  std::vector<std::array<double, 12>> moments;
  if (dem_)
    particles = coupling_->step_averaged(), contacts = dem_->gather_contacts(),
    moments = coupling_->step_averaged_moments();
  // Every rank keeps the list: run() decides from it whether the last step still needs a snapshot, and a
  // list on rank 0 alone left the other ranks in a gather rank 0 never joined (a hang at the end of a run
  // whose last step was a snapshot step).
  snapshots_.emplace_back(step_, time_);
  if (slab_.rank != 0) return;
  const Domain& d = scene_.domain;
  const std::string name = snap_name(step_);
  const std::vector<hsize_t> dims = {static_cast<hsize_t>(d.cells[2]), static_cast<hsize_t>(d.cells[1]),
                                     static_cast<hsize_t>(d.cells[0])};
  const base::SnapshotHeader header = snapshot_info();
  base::write_hdf5_atomically(out_ / "snapshots" / name, [&](hid_t file) {
    base::write_snapshot_header(file, header);
    h5::write_attribute(file, "scene", to_toml(scene_));
    if (particles) write_particle_group(file, *particles, &contacts, &moments);
    h5::Handle group = h5::create_group(file, "fluid");
    const std::vector<double> offsets[4] = {{0.5, 0.5, 0.5}, {0, 0.5, 0.5}, {0.5, 0, 0.5}, {0.5, 0.5, 0}};
    for (Variable v : {0, 1, 2, kPressure}) {
      // p is kinematic in the solver; snapshots store p_f = rho p [Pa].
      std::vector<double>& data = fields[v + 1];
      if (v == kPressure)
        for (double& x : data) x *= scene_.fluid.density;
      h5::write_dataset(group, variable_name(v), dims, data.data(), v == kPressure ? "Pa" : "m/s");
      h5::Handle set(H5Dopen2(group, variable_name(v), H5P_DEFAULT), H5Dclose);
      h5::write_attribute(set, "offset_cells", offsets[v + 1]);
    }
  });
  write_xdmf();
  if (particles) write_particle_xdmf(particles->size());
}

void Simulation::write_particle_xdmf(std::size_t count) const {
  std::vector<base::xdmf::Step> steps;
  for (const auto& [s, t] : snapshots_) steps.push_back({s, t, "snapshots/" + snap_name(s), count});
  base::write_text_atomically(
      out_ / "particles.xmf",
      base::xdmf::point_series("particles", steps, "/particles/x", particle_xdmf_fields()));
}

void Simulation::write_xdmf() const {
  std::vector<base::xdmf::Step> steps;
  for (const auto& [s, t] : snapshots_) {
    char name[64];
    std::snprintf(name, sizeof name, "snapshots/snap_%08lld.h5", static_cast<long long>(s));
    steps.push_back({s, t, name, 0});
  }
  std::vector<base::xdmf::Field> fields;
  for (const char* v : {"u", "v", "w", "p"}) fields.push_back({v, std::string("/fluid/") + v, 1, "Float"});
  base::write_text_atomically(
      out_ / "snapshots.xmf",
      base::xdmf::grid_series(scene_.name, steps, scene_.domain.cells, scene_.domain.spacing, fields));
}

void Simulation::advance(double dt) {
  if (dem_) dem_->set_collision_time(collision_steps_ * dt);  // T_c = N_c dt of the step taken
  fluid_->step(dt);
  time_ += dt;
  ++step_;
  if (!side_walls_.empty()) check_side_walls();
}

void Simulation::check_side_walls() const {
  const ParticleSet& p = dem_->particles();
  const double margin = 2 * scene_.domain.spacing;
  for (std::size_t i = 0; i < dem_->owned(); ++i)
    for (int a : side_walls_) {
      const double x = p.x[i][a], L = scene_.domain.length(a);
      if (x - p.radius[i] < margin || x + p.radius[i] > L - margin) {
        char what[200];
        std::snprintf(
            what, sizeof what,
            "sphere %lld came within 2 lambda of the %c wall at t = %.6g s (the DEM has walls in y only): "
            "enlarge the box or make %c periodic",
            static_cast<long long>(p.id[i]), "xyz"[a], time_, "xyz"[a]);
        throw SceneError(scene_.source, "domain.boundaries", what);
      }
    }
}

Simulation::Outcome Simulation::run() {
  open_outputs();
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  auto last_checkpoint = start;
  const std::int64_t start_step = step_;
  const double start_time = time_;
  FluidDiagnostics g = fluid_->diagnostics();  // refreshed once per step, used for dt, checks and series
  if (series_.empty()) record_series(0.0, g);
  auto done = [&] {
    if (scene_.max_steps && step_ >= *scene_.max_steps) return true;
    return scene_.end_time && time_ >= *scene_.end_time * (1 - 1e-12);
  };
  Outcome outcome = Outcome::kFinished;
  while (!done()) {
    double dt = scene_.dt ? *scene_.dt : std::min(fluid_->stable_dt(scene_.cfl, g), *scene_.max_dt);
    if (dem_ && !scene_.dt) {  // the particles obey the same CFL number
      const double fastest = dem_->max_speed();
      if (fastest > 0) dt = std::min(dt, scene_.cfl * scene_.domain.spacing / fastest);
    }
    if (scene_.end_time) dt = std::min(dt, *scene_.end_time - time_);
    advance(dt);
    if (!tracks_.empty()) tracks_.record(step_, time_, coupling_->step_averaged());
    g = fluid_->diagnostics();
    if (!std::isfinite(g.kinetic_energy))  // the scene's step or forcing is beyond what the flow resolves
      throw base::InputError(scene_.source, "time",
                             "the flow diverged at step " + std::to_string(step_) +
                                 ": reduce time.cfl or time.dt_s, or refine the grid");
    const bool last = done();
    if ((scene_.series_every > 0 && step_ % scene_.series_every == 0) || last) record_series(dt, g);
    if (scene_.snapshot_every > 0 && step_ % scene_.snapshot_every == 0) write_snapshot();
    // Stop requests and wall-clock checkpoints are decided together on every rank.
    int flags[2] = {g_stop_requested ? 1 : 0, 0};
    if (slab_.rank == 0 && scene_.checkpoint_wall_s > 0 &&
        std::chrono::duration<double>(Clock::now() - last_checkpoint).count() >= scene_.checkpoint_wall_s)
      flags[1] = 1;
    MPI_Allreduce(MPI_IN_PLACE, flags, 2, MPI_INT, MPI_MAX, comm_);
    if ((scene_.checkpoint_every > 0 && step_ % scene_.checkpoint_every == 0) || flags[1]) {
      write_checkpoint(out_ / "checkpoint.h5");
      last_checkpoint = Clock::now();
    }
    if (slab_.rank == 0 && scene_.progress_every > 0 && step_ % scene_.progress_every == 0) {
      const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
      const double rate = static_cast<double>(step_ - start_step) / elapsed;
      double eta = 0;
      if (scene_.end_time && time_ > start_time)
        eta = elapsed * (*scene_.end_time - time_) / (time_ - start_time);
      else if (scene_.max_steps)
        eta = static_cast<double>(*scene_.max_steps - step_) / rate;
      char line[160];
      std::snprintf(line, sizeof line, "step %lld  t = %.6g s  dt = %.3g s  %.1f steps/s  ETA %02d:%02d:%02d",
                    static_cast<long long>(step_), time_, dt, rate, static_cast<int>(eta / 3600),
                    static_cast<int>(eta / 60) % 60, static_cast<int>(eta) % 60);
      reporter_.progress(line);
    }
    if (flags[0]) {
      outcome = Outcome::kStopped;
      break;
    }
  }
  if (snapshots_.empty() || snapshots_.back().first != step_) write_snapshot();
  write_checkpoint(out_ / "checkpoint.h5");
  return outcome;
}

}  // namespace rheobed::dns
