#include "rheobed/dns/simulation.hpp"

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "rheobed/base/atomic_file.hpp"
#include "rheobed/base/constants.hpp"
#include "rheobed/base/h5.hpp"
#include "rheobed/base/particle_snapshot.hpp"
#include "rheobed/base/xdmf.hpp"
#include "rheobed/dns/bed.hpp"
#include "rheobed/dns/particle_io.hpp"
#include "rheobed/version.hpp"

#include "collective.hpp"

namespace rheobed::dns {
namespace {

namespace h5 = base::h5;
volatile std::sig_atomic_t g_stop_requested = 0;
volatile std::sig_atomic_t g_stop_signal = 0;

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
      out_(std::move(out_dir)),
      reporter_(reporter),
      model_(scene, comm, scene_dir, wisdom.empty() ? out_ / "fftw_wisdom" : wisdom),
      tracks_(scene.track),
      series_(series_columns()) {
  if (model_.dem() && !tracks_.empty())
    if (const std::int64_t id = tracks_.missing(model_.dem()->gather()); id >= 0)
      throw SceneError(scene_.source, "output.track",
                       "particle " + std::to_string(id) + " is not in the scene");
  if (const auto& paper = model_.paper_driving(); paper && model_.rank() == 0) {
    std::ostringstream line;
    const PaperRunRow& row = paper_run_row(scene_.paper_run->run);
    line << "paper run " << row.name << " (match "
         << (scene_.paper_run->match == PaperMatch::kReynolds ? "Re" : "Sh")
         << "): F_x = " << paper->body_force << " N/m^3, Re_ref = " << paper->reynolds
         << ", Sh_ref = " << paper->shields << ", y_ref = " << paper->y_ref << " m, u_ref = " << paper->u_ref
         << " m/s, t_base = " << paper->t_base << " s (the run spans t/t_base " << row.t_start << "-"
         << row.t_end;
    if (row.t_avg_end > row.t_avg_start)
      line << ", averaged over " << row.t_avg_start << "-" << row.t_avg_end;
    line << ")";
    reporter_.progress(line.str());
  }
}

Simulation::~Simulation() = default;

Fluid& Simulation::fluid() {
  if (!model_.fluid()) throw std::logic_error("Simulation::fluid: a dry scene has no fluid");
  return *model_.fluid();
}

std::vector<base::TimeSeries::Column> Simulation::series_columns() const {
  std::vector<base::TimeSeries::Column> c = {{"step", "1"}, {"time_s", "s"}};
  if (scene_.has_fluid)
    c.insert(c.end(), {{"dt_s", "s"},
                       {"flow_rate_m2_s", "m^2/s"},
                       {"wall_shear_lower_pa", "Pa"},
                       {"wall_shear_upper_pa", "Pa"},
                       {"kinetic_energy_j", "J"},
                       {"max_divergence_1_s", "1/s"},
                       {"body_force_n_m3", "N/m^3"}});
  if (scene_.particles && scene_.has_fluid)
    c.insert(c.end(), {{"particle_kinetic_energy_j", "J"},
                       {"contacts", "1"},
                       {"max_particle_speed_m_s", "m/s"},
                       {"dem_substeps", "1"}});
  if (scene_.particles && !scene_.has_fluid)
    c.insert(c.end(), {{"kinetic_energy_j", "J"},
                       {"potential_energy_j", "J"},
                       {"contacts", "1"},
                       {"max_speed_m_s", "m/s"}});
  return c;
}

SnapshotInfo Simulation::snapshot_info() const {
  SnapshotInfo info;
  const Domain& d = scene_.domain;
  info.time_s = model_.time();
  info.step = model_.step();
  info.domain_m = {d.length(0), d.length(1), d.length(2)};
  info.cells = {d.cells[0], d.cells[1], d.cells[2]};
  info.periodic = {!d.wall(0), !d.wall(1), !d.wall(2)};
  info.gravity_m_s2 = {0, 0, 0};  // a flow without particles has none (the header's default is Earth's)
  if (const Dem* dem = model_.dem()) {
    const Vec3 g = dem->options().gravity;
    info.gravity_m_s2 = {g.x, g.y, g.z};
    info.fluid_density = dem->options().fluid_density;
  }
  if (const Fluid* fluid = model_.fluid()) {
    info.fluid_density = scene_.fluid.density;
    info.fluid_viscosity = scene_.fluid.viscosity;
    info.body_force_x = fluid->forcing();
  }
  info.provenance = provenance();
  return info;
}

void Simulation::open_outputs() {
  open_run_directory(out_, to_toml(scene_), model_.rank(), model_.comm());
  if (model_.fluid() && scene_.fluid.fft_planning == FftPlanning::kMeasure)
    save_fft_wisdom((out_ / "fftw_wisdom").string(), model_.comm());
}

std::string Simulation::provenance() const {
  std::ostringstream s;
  s << "rheobed " << kVersion << " (" << kGitSha << "); MPI ranks " << model_.ranks();
  if (const Fluid* fluid = model_.fluid()) s << ", z-slabs of " << fluid->slab().nz << " planes";
  if (scene_.particles)
    s << (model_.fluid()
              ? ", the DEM replicated"
              : (scene_.particles->dem.split_axis == 0 ? ", DEM slabs along x" : ", DEM slabs along z"));
  return s.str();
}

std::vector<double> Simulation::gather(Variable var) const {
  if (!model_.fluid()) throw std::logic_error("Simulation::gather: a dry scene has no fluid");
  const Fluid& fluid = *model_.fluid();
  const Slab& slab = fluid.slab();
  const Field& f = var == kPressure ? fluid.p : fluid.u[var];
  const Domain& d = scene_.domain;
  const int nx = d.cells[0], ny = d.cells[1], nz = slab.nz;
  std::vector<double> local(static_cast<std::size_t>(nx) * ny * nz);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) local[(static_cast<std::size_t>(k) * ny + j) * nx + i] = f(i, j, k);
  std::vector<double> global(slab.rank == 0 ? local.size() * slab.ranks : 0);
  MPI_Gather(local.data(), static_cast<int>(local.size()), MPI_DOUBLE, global.data(),
             static_cast<int>(local.size()), MPI_DOUBLE, 0, slab.comm);
  return global;
}

void Simulation::scatter(Variable var, const std::vector<double>& global) {
  Fluid& fluid = *model_.fluid();
  const Slab& slab = fluid.slab();
  Field& f = var == kPressure ? fluid.p : fluid.u[var];
  const Domain& d = scene_.domain;
  const int nx = d.cells[0], ny = d.cells[1], nz = slab.nz;
  std::vector<double> local(static_cast<std::size_t>(nx) * ny * nz);
  MPI_Scatter(global.data(), static_cast<int>(local.size()), MPI_DOUBLE, local.data(),
              static_cast<int>(local.size()), MPI_DOUBLE, 0, slab.comm);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) f(i, j, k) = local[(static_cast<std::size_t>(k) * ny + j) * nx + i];
}

namespace {
// The coupling's state in /coupling of a checkpoint (n spheres, in the order of the DEM's particles).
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
  // Collective first: the fields, the particles' state and the coupling's.
  const Fluid* fluid = model_.fluid();
  const Dem* dem = model_.dem();
  std::vector<double> fields[4];
  if (fluid)
    for (Variable v : {0, 1, 2, kPressure}) fields[v + 1] = gather(v);
  DemState dem_state;
  if (dem) dem_state = dem->state();
  const CouplingState coupling_state = model_.coupling() ? model_.coupling()->state() : CouplingState{};
  if (model_.rank() == 0) {
    const Domain& d = scene_.domain;
    const std::vector<hsize_t> dims = {static_cast<hsize_t>(d.cells[2]), static_cast<hsize_t>(d.cells[1]),
                                       static_cast<hsize_t>(d.cells[0])};
    // One format: what every run has, then what this scene has (the particle part's writer adds
    // /particles and /dem under the same header).
    auto parts = [&](hid_t file) {
      h5::write_attribute(file, "scene", to_toml(scene_));
      // A dry run's clock origin (model.hpp): a restart at the same step continues its time bit for bit.
      h5::write_attribute(file, "clock_origin_step", static_cast<long long>(model_.clock_origin().first));
      h5::write_attribute(file, "clock_origin_time_s", model_.clock_origin().second);
      h5::write_attribute(file, "clock_dt_s", scene_.dt.value_or(0.0));
      series_.store(file, "series");
      std::vector<double> snaps;
      for (const Output& o : snapshots_)
        snaps.insert(snaps.end(), {static_cast<double>(o.step), o.time_s, static_cast<double>(o.particles)});
      h5::write_dataset(file, "snapshots", {static_cast<hsize_t>(snapshots_.size()), 3}, snaps.data());
      tracks_.store(file);
      if (fluid)
        for (Variable v : {0, 1, 2, kPressure})
          h5::write_dataset(file, variable_name(v), dims, fields[v + 1].data());
      if (model_.coupling()) {
        h5::Handle g = h5::create_group(file, "coupling");
        write_vec3s(g, "inner_linear", coupling_state.linear, "m^4/s");
        write_vec3s(g, "inner_angular", coupling_state.angular, "m^5/s");
        write_vec3s(g, "increment", coupling_state.increment, "m/s");
        write_vec3s(g, "angular_increment", coupling_state.angular_increment, "1/s");
      }
    };
    const SnapshotInfo info = snapshot_info();
    if (dem)
      write_dem_checkpoint(path, dem_state, info, parts);
    else
      base::write_hdf5_atomically(path, [&](hid_t file) {
        base::write_snapshot_header(file, info);
        parts(file);
      });
    if (!tracks_.empty()) tracks_.write(out_ / "tracks.h5", provenance());
  }
  write_series();
}

void Simulation::restart(const std::filesystem::path& path) {
  if (model_.awaits_bed())
    throw SceneError(path.string(), "--restart",
                     "a bed-generation scene cannot restart: it writes bed.h5 in one go");
  Fluid* fluid = model_.fluid();
  Dem* dem = model_.dem();
  std::vector<double> fields[4];
  double header[6] = {0, 0, 0, 0, 0, -1};  // time, step, forcing, clock origin step and time, its dt
  std::vector<double> snaps;               // (step, time, particles) per snapshot
  std::string error;
  if (model_.rank() == 0) {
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
      if (h5::has_attribute(file, "clock_dt_s")) {
        header[3] = static_cast<double>(h5::read_int_attribute(file, "clock_origin_step"));
        header[4] = h5::read_double_attribute(file, "clock_origin_time_s");
        header[5] = h5::read_double_attribute(file, "clock_dt_s");
      }
      if (fluid) {
        const std::size_t n = static_cast<std::size_t>(d.total_cells());
        for (Variable v : {0, 1, 2, kPressure}) {
          fields[v + 1] = h5::read_dataset<double>(file, variable_name(v));
          if (fields[v + 1].size() != n)
            throw h5::Error(std::string("dataset ") + variable_name(v) + " has the wrong size");
        }
      }
      series_.load(file, "series");
      tracks_.load(file);
      // Checkpoints written before one format for every scene list a flow's snapshots as (step, time).
      std::vector<hsize_t> sd;
      const auto stored = h5::read_dataset<double>(file, "snapshots", &sd);
      const std::size_t columns = sd.size() == 2 ? sd[1] : 3;
      const double count = dem ? static_cast<double>(dem->global_size()) : 0;
      for (std::size_t r = 0; columns >= 2 && columns * r + columns - 1 < stored.size(); ++r)
        snaps.insert(snaps.end(), {stored[columns * r], stored[columns * r + 1],
                                   columns >= 3 ? stored[columns * r + 2] : count});
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
  if (error = broadcast_error(error, model_.comm()); !error.empty())
    throw base::InputError(path.string(), "--restart", "cannot restart from it: " + error);
  if (dem) {  // every rank: the particles, their contacts and (coupled) the coupling's integrals
    std::int64_t step = 0;
    double time = 0;
    CouplingState cs;
    DemState state;
    try {
      state = read_dem_checkpoint(path, step, time, [&](hid_t file) {
        if (!model_.coupling()) return;
        if (!h5::exists(file, "coupling")) throw h5::Error("missing group /coupling (not a coupled run's)");
        h5::Handle g = h5::open_group(file, "coupling");
        const std::size_t n = dem->owned();
        cs.linear = read_vec3s(g, "inner_linear", n);
        cs.angular = read_vec3s(g, "inner_angular", n);
        cs.increment = read_vec3s(g, "increment", n);
        cs.angular_increment = read_vec3s(g, "angular_increment", n);
      });
    } catch (const h5::Error& e) {
      throw base::InputError(path.string(), "--restart", std::string("cannot restart from it: ") + e.what());
    }
    if (state.particles.size() != dem->global_size())
      throw base::InputError(path.string(), "--restart",
                             "the checkpoint holds " + std::to_string(state.particles.size()) +
                                 " particles, the scene's initial file " +
                                 std::to_string(dem->global_size()));
    dem->restore(state);
    if (model_.coupling()) model_.restore_coupling(cs);
  }
  // Every rank gets the clock and the snapshot list (run() decides from it whether the last step still
  // needs a snapshot: a list on rank 0 alone would leave the other ranks in a gather rank 0 never joins).
  unsigned long long n = snaps.size();
  if (model_.ranks() > 1) {
    MPI_Bcast(header, 6, MPI_DOUBLE, 0, model_.comm());
    MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, model_.comm());
    snaps.resize(n);
    if (n > 0) MPI_Bcast(snaps.data(), static_cast<int>(n), MPI_DOUBLE, 0, model_.comm());
  }
  snapshots_.clear();
  for (std::size_t r = 0; 3 * r + 2 < snaps.size(); ++r)
    snapshots_.push_back({static_cast<std::int64_t>(snaps[3 * r]), snaps[3 * r + 1],
                          static_cast<std::size_t>(snaps[3 * r + 2])});
  model_.set_clock(static_cast<std::int64_t>(header[1]), header[0]);
  // A dry run that keeps its step keeps its clock's origin: t = t_0 + (n - n_0) dt as if never stopped
  // (checkpoints from before the origin was stored: the origin (0, 0), as they counted). With a new step
  // the clock starts afresh from the checkpoint's time.
  if (!fluid) {
    if (header[5] < 0)
      model_.set_clock_origin(0, 0.0);
    else if (scene_.dt && header[5] == *scene_.dt)
      model_.set_clock_origin(static_cast<std::int64_t>(header[3]), header[4]);
  }
  if (fluid) {
    // The forcing a flow rate had reached; a body force is the scene's (a restart that accepts a new force
    // takes it: before 2026-12-23 the checkpoint's force was kept, so a run chain never changed its forcing).
    if (scene_.fluid.flow_rate) fluid->set_forcing(header[2]);
    for (Variable v : {0, 1, 2, kPressure}) scatter(v, fields[v + 1]);
    fluid->fill_all_ghosts();
  }
}

void Simulation::record_series(double dt, const FluidDiagnostics* flow) {
  std::vector<double> row = {static_cast<double>(model_.step()), model_.time()};
  if (flow)
    row.insert(row.end(), {dt, flow->flow_rate, flow->wall_shear_lower, flow->wall_shear_upper,
                           flow->kinetic_energy, flow->max_divergence, model_.fluid()->forcing()});
  if (const Dem* dem = model_.dem()) {  // collective for a dry DEM's slabs
    const DemEnergy energy = dem->energy();
    const double contacts = static_cast<double>(dem->contacts()), fastest = dem->max_speed();
    if (const ParticleCoupling* coupling = model_.coupling()) {
      const auto& n = coupling->substeps();
      row.insert(row.end(), {energy.kinetic, contacts, fastest, static_cast<double>(n[0] + n[1] + n[2])});
    } else {
      row.insert(row.end(), {energy.kinetic, energy.potential, contacts, fastest});
    }
  }
  if (model_.rank() == 0) series_.append(row);
}

void Simulation::write_series() const {
  if (model_.rank() == 0)
    series_.write(out_ / "series.h5", {{"scene", to_toml(scene_)}, {"provenance", provenance()}});
}

void Simulation::write_snapshot() {
  const Fluid* fluid = model_.fluid();
  const Dem* dem = model_.dem();
  std::vector<double> fields[4];
  if (fluid)
    for (Variable v : {0, 1, 2, kPressure}) fields[v + 1] = gather(v);
  // One file per output time (DESIGN.md §3): /particles (a coupled scene's forces averaged over the step)
  // beside /fluid, under the header of the particle schema.
  const ParticleSet particles = model_.output_particles();
  std::vector<Dem::ContactForce> contacts;
  std::vector<std::array<double, 12>> moments;
  if (dem) contacts = dem->gather_contacts();
  if (const ParticleCoupling* coupling = model_.coupling()) moments = coupling->step_averaged_moments();
  if (snapshots_.empty() || snapshots_.back().step != model_.step())
    snapshots_.push_back({model_.step(), model_.time(), particles.size()});
  if (model_.rank() != 0) return;
  const Domain& d = scene_.domain;
  const std::vector<hsize_t> dims = {static_cast<hsize_t>(d.cells[2]), static_cast<hsize_t>(d.cells[1]),
                                     static_cast<hsize_t>(d.cells[0])};
  const base::SnapshotHeader header = snapshot_info();
  base::write_hdf5_atomically(out_ / "snapshots" / snap_name(model_.step()), [&](hid_t file) {
    base::write_snapshot_header(file, header);
    h5::write_attribute(file, "scene", to_toml(scene_));
    if (dem) write_particle_group(file, particles, &contacts, model_.coupling() ? &moments : nullptr);
    if (!fluid) return;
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
}

void Simulation::write_xdmf() const {
  std::vector<base::xdmf::Step> steps;
  for (const Output& o : snapshots_) steps.push_back({o.step, o.time_s, "snapshots/" + snap_name(o.step), 0});
  if (model_.fluid()) {
    std::vector<base::xdmf::Field> fields;
    for (const char* v : {"u", "v", "w", "p"}) fields.push_back({v, std::string("/fluid/") + v, 1, "Float"});
    base::write_text_atomically(
        out_ / "snapshots.xmf",
        base::xdmf::grid_series(scene_.name, steps, scene_.domain.cells, scene_.domain.spacing, fields));
  }
  if (model_.dem()) {
    for (std::size_t s = 0; s < steps.size(); ++s) steps[s].points = snapshots_[s].particles;
    base::write_text_atomically(out_ / "particles.xmf",
                                base::xdmf::point_series("particles", steps, "/particles/x",
                                                         particle_xdmf_fields(model_.coupling() != nullptr)));
  }
}

Simulation::Outcome Simulation::generate() {
  const auto& p = *scene_.particles;
  const int rank = model_.rank();
  BedResult bed;
  try {
    bed = generate_bed(
        p.dem, *p.bed,
        [&](std::int64_t steps, double t) {
          if (rank == 0 && scene_.progress_every > 0 && steps % (10 * scene_.progress_every) == 0) {
            char line[96];
            std::snprintf(line, sizeof line, "bed generation step %lld, kinetic energy %.3g J",
                          static_cast<long long>(steps), t);
            reporter_.progress(line);
          }
        },
        model_.comm());
  } catch (const base::InputError& e) {  // the bed does not fit the scene's box
    throw SceneError(scene_.source, e.field(), e.expected());
  }
  open_outputs();  // only now: a bed that cannot be built leaves nothing behind
  // The bed with its contact history: the resting contacts of a settled bed must survive the load (a
  // contact starts only while approaching; without its history a resting overlap would pop).
  model_.adopt_bed(bed.state);
  model_.set_clock(bed.steps, bed.time);
  record_series(*scene_.dt, nullptr);
  write_series();
  write_snapshot();
  SnapshotInfo info = snapshot_info();
  info.provenance += bed.settled ? "; settled" : "; NOT settled within bed.max_time_s";
  const DemState state = model_.dem()->state();
  if (rank == 0) write_dem_checkpoint(out_ / "bed.h5", state, info);
  if (!bed.settled)
    throw SceneError(scene_.source, "bed.max_time_s",
                     "the bed did not settle within " + std::to_string(p.bed->max_time) +
                         " s (bed.h5 written anyway): raise it, or bed.drag_rate_1_s");
  return Outcome::kFinished;
}

Simulation::Outcome Simulation::run() {
  if (model_.awaits_bed()) return generate();
  open_outputs();
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  auto last_checkpoint = start;
  const std::int64_t start_step = model_.step();
  const double start_time = model_.time();
  Fluid* fluid = model_.fluid();
  std::optional<FluidDiagnostics> flow;  // refreshed once per step, used for dt, checks and series
  if (fluid) flow = fluid->diagnostics();
  // The series lives on rank 0 (a restart loads it there); whether it has its first row is rank 0's word,
  // since the row's particle figures are collective.
  int fresh = series_.empty() ? 1 : 0;
  if (model_.ranks() > 1) MPI_Bcast(&fresh, 1, MPI_INT, 0, model_.comm());
  if (fresh) record_series(0.0, flow ? &*flow : nullptr);
  // A flow's last step is shortened to end at end_time; the DEM's fixed step is not: a dry run ends at
  // the step nearest to it.
  const double end_tolerance = !scene_.end_time ? 0 : (fluid ? 1e-12 * *scene_.end_time : 0.5 * *scene_.dt);
  const std::int64_t max_steps = scene_.max_steps.value_or(INT64_MAX);
  auto done = [&] {
    if (model_.step() >= max_steps) return true;
    return scene_.end_time && model_.time() >= *scene_.end_time - end_tolerance;
  };
  // A dry run takes the steps to the next output event (series, snapshot, checkpoint, progress, the end)
  // at once, at most kChunk so that a stop request or the wall-time checkpoint is seen soon: Dem::advance
  // runs them with one pass less per step than one at a time.
  const std::int64_t kChunk = tracks_.empty() ? 64 : 1;
  auto steps_to_event = [&](double dt) {
    const std::int64_t step = model_.step();
    std::int64_t n = std::min<std::int64_t>(kChunk, max_steps - step);
    for (const int every :
         {scene_.series_every, scene_.snapshot_every, scene_.checkpoint_every, scene_.progress_every})
      if (every > 0) n = std::min<std::int64_t>(n, every - step % every);
    if (scene_.end_time)  // the first step count at which done() holds
      while (n > 1 && static_cast<double>(step + n - 1) * dt >= *scene_.end_time - end_tolerance) --n;
    return std::max<std::int64_t>(n, 1);
  };
  Outcome outcome = Outcome::kFinished;
  while (!done()) {
    double dt = model_.step_limit(flow ? &*flow : nullptr);
    std::int64_t n = 1;
    if (!fluid)
      n = steps_to_event(dt);
    else if (scene_.end_time)
      dt = std::min(dt, *scene_.end_time - model_.time());
    model_.advance(dt, n);
    const std::int64_t step = model_.step();
    if (!tracks_.empty()) {
      const ParticleSet particles = model_.output_particles();
      if (model_.rank() == 0) tracks_.record(step, model_.time(), particles);
    }
    if (fluid) {
      flow = fluid->diagnostics();
      if (!std::isfinite(
              flow->kinetic_energy))  // the scene's step or forcing is beyond what the flow resolves
        throw base::InputError(scene_.source, "time",
                               "the flow diverged at step " + std::to_string(step) +
                                   ": reduce time.cfl or time.dt_s, or refine the grid");
    }
    const bool last = done();
    if ((scene_.series_every > 0 && step % scene_.series_every == 0) || last)
      record_series(dt, flow ? &*flow : nullptr);
    if (scene_.snapshot_every > 0 && step % scene_.snapshot_every == 0) write_snapshot();
    // Stop requests and wall-clock checkpoints are decided together on every rank.
    int flags[2] = {g_stop_requested ? 1 : 0, 0};
    if (model_.rank() == 0 && scene_.checkpoint_wall_s > 0 &&
        std::chrono::duration<double>(Clock::now() - last_checkpoint).count() >= scene_.checkpoint_wall_s)
      flags[1] = 1;
    if (model_.ranks() > 1) MPI_Allreduce(MPI_IN_PLACE, flags, 2, MPI_INT, MPI_MAX, model_.comm());
    if ((scene_.checkpoint_every > 0 && step % scene_.checkpoint_every == 0) || flags[1]) {
      write_checkpoint(out_ / "checkpoint.h5");
      last_checkpoint = Clock::now();
    }
    if (scene_.progress_every > 0 && step % scene_.progress_every == 0) {
      const std::size_t contacts = model_.dem() ? model_.dem()->contacts() : 0;  // collective when dry
      if (model_.rank() == 0) {
        const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
        const double rate = static_cast<double>(step - start_step) / elapsed, t = model_.time();
        double eta = 0;
        if (scene_.end_time && t > start_time)
          eta = elapsed * (*scene_.end_time - t) / (t - start_time);
        else if (scene_.max_steps)
          eta = static_cast<double>(*scene_.max_steps - step) / rate;
        char line[200];
        int len = std::snprintf(line, sizeof line,
                                "step %lld  t = %.6g s  dt = %.3g s  %.1f steps/s  ETA %02d:%02d:%02d",
                                static_cast<long long>(step), t, dt, rate, static_cast<int>(eta / 3600),
                                static_cast<int>(eta / 60) % 60, static_cast<int>(eta) % 60);
        if (model_.dem() && len > 0 && static_cast<std::size_t>(len) < sizeof line)
          std::snprintf(line + len, sizeof line - static_cast<std::size_t>(len), "  %zu contacts", contacts);
        reporter_.progress(line);
      }
    }
    if (flags[0]) {
      outcome = Outcome::kStopped;
      break;
    }
  }
  if (snapshots_.empty() || snapshots_.back().step != model_.step()) write_snapshot();
  write_checkpoint(out_ / "checkpoint.h5");
  return outcome;
}

}  // namespace rheobed::dns
