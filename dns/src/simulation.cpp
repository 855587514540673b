#include "rheobed/dns/simulation.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "atomic.hpp"
#include "h5.hpp"
#include "rheobed/version.hpp"

namespace rheobed::dns {
namespace {

volatile std::sig_atomic_t g_stop_requested = 0;
constexpr double kPi = 3.14159265358979323846;
const char* const kSeriesColumns[] = {"step",
                                      "time_s",
                                      "dt_s",
                                      "flow_rate_m2_s",
                                      "wall_shear_lower_pa",
                                      "wall_shear_upper_pa",
                                      "kinetic_energy_j",
                                      "max_divergence_1_s",
                                      "body_force_n_m3"};
const char* const kSeriesUnits[] = {"1", "s", "s", "m^2/s", "Pa", "Pa", "J", "1/s", "N/m^3"};
constexpr int kSeriesWidth = 9;

const char* variable_name(Variable v) {
  return v == kPressure ? "p" : (v == 0 ? "u" : (v == 1 ? "v" : "w"));
}

}  // namespace

void request_stop() {
  g_stop_requested = 1;
}

bool stop_requested() {
  return g_stop_requested != 0;
}

Simulation::Simulation(const Scene& scene, MPI_Comm comm, std::filesystem::path out_dir, bool quiet)
    : scene_(scene),
      comm_(comm),
      slab_(decompose(scene.domain, comm)),
      out_(std::move(out_dir)),
      quiet_(quiet) {
  if (slab_.rank == 0) std::filesystem::create_directories(out_ / "snapshots");
  // Measured FFT plans come from stored wisdom when there is some, so restarts reuse the same plans.
  const bool measure = scene_.fluid.fft_planning == FftPlanning::kMeasure;
  if (measure) load_fft_wisdom((out_ / "fftw_wisdom").string(), comm_);
  fluid_ = std::make_unique<Fluid>(scene_.domain, slab_, scene_.fluid);
  if (measure) save_fft_wisdom((out_ / "fftw_wisdom").string(), comm_);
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
  if (slab_.rank == 0) {
    atomic_write(out_ / "scene.toml",
                 [&](const std::filesystem::path& tmp) { std::ofstream(tmp) << to_toml(scene_); });
  }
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

void Simulation::write_checkpoint(const std::filesystem::path& path) {
  std::vector<double> fields[4];
  for (Variable v : {0, 1, 2, kPressure}) fields[v + 1] = gather(v);
  if (slab_.rank != 0) return;
  const Domain& d = scene_.domain;
  const std::vector<hsize_t> dims = {static_cast<hsize_t>(d.cells[2]), static_cast<hsize_t>(d.cells[1]),
                                     static_cast<hsize_t>(d.cells[0])};
  atomic_write(path, [&](const std::filesystem::path& tmp) {
    h5::Id file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
                "create " + tmp.string());
    h5::write_attribute(file, "schema_version", 1LL);
    h5::write_attribute(file, "time_s", time_);
    h5::write_attribute(file, "step", static_cast<long long>(step_));
    h5::write_attribute(file, "body_force_x", fluid_->forcing());
    h5::write_attribute(file, "cells", std::vector<long long>{d.cells[0], d.cells[1], d.cells[2]});
    h5::write_attribute(file, "scene", to_toml(scene_));
    h5::write_attribute(file, "provenance", provenance());
    for (Variable v : {0, 1, 2, kPressure})
      h5::write_dataset(file, variable_name(v), dims, fields[v + 1].data());
    std::vector<double> rows;
    for (const auto& r : series_) rows.insert(rows.end(), r.begin(), r.end());
    h5::write_dataset(file, "series", {series_.size(), static_cast<hsize_t>(kSeriesWidth)}, rows.data());
    std::vector<double> snaps;
    for (const auto& [s, t] : snapshots_) {
      snaps.push_back(static_cast<double>(s));
      snaps.push_back(t);
    }
    h5::write_dataset(file, "snapshots", {snapshots_.size(), 2}, snaps.data());
    h5::check(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush");
  });
  write_series();
}

void Simulation::restart(const std::filesystem::path& path) {
  std::vector<double> fields[4];
  double header[3] = {0, 0, 0};  // time, step, forcing
  long long ok = 1;
  std::string error;
  if (slab_.rank == 0) {
    try {
      if (!std::filesystem::is_regular_file(path)) throw std::runtime_error("not a file");
      h5::Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "not an HDF5 checkpoint");
      const auto cells = h5::read_attribute<long long>(file, "cells");
      const Domain& d = scene_.domain;
      if (cells != std::vector<long long>{d.cells[0], d.cells[1], d.cells[2]})
        throw std::runtime_error("its grid differs from the scene's domain.cells");
      header[0] = h5::read_attribute<double>(file, "time_s").at(0);
      header[1] = static_cast<double>(h5::read_attribute<long long>(file, "step").at(0));
      header[2] = h5::read_attribute<double>(file, "body_force_x").at(0);
      for (Variable v : {0, 1, 2, kPressure}) fields[v + 1] = h5::read_dataset(file, variable_name(v));
      std::vector<hsize_t> sd;
      const auto rows = h5::read_dataset(file, "series", &sd);
      series_.clear();
      for (std::size_t r = 0; r < (sd.empty() ? 0 : sd[0]); ++r)
        series_.emplace_back(rows.begin() + static_cast<std::ptrdiff_t>(r * kSeriesWidth),
                             rows.begin() + static_cast<std::ptrdiff_t>((r + 1) * kSeriesWidth));
      const auto snaps = h5::read_dataset(file, "snapshots", &sd);
      snapshots_.clear();
      for (std::size_t r = 0; r < (sd.empty() ? 0 : sd[0]); ++r)
        snapshots_.emplace_back(static_cast<std::int64_t>(snaps[2 * r]), snaps[2 * r + 1]);
    } catch (const std::exception& e) {
      ok = 0;
      error = path.string() + ": cannot restart: " + e.what();
    }
  }
  MPI_Bcast(&ok, 1, MPI_LONG_LONG, 0, comm_);
  if (!ok) {
    int n = static_cast<int>(error.size());
    MPI_Bcast(&n, 1, MPI_INT, 0, comm_);
    error.resize(static_cast<std::size_t>(n));
    MPI_Bcast(error.data(), n, MPI_CHAR, 0, comm_);
    throw SceneError(error);
  }
  MPI_Bcast(header, 3, MPI_DOUBLE, 0, comm_);
  time_ = header[0];
  step_ = static_cast<std::int64_t>(header[1]);
  fluid_->set_forcing(header[2]);
  for (Variable v : {0, 1, 2, kPressure}) scatter(v, fields[v + 1]);
  fluid_->fill_all_ghosts();
}

void Simulation::record_series(double dt, const FluidDiagnostics& g) {
  if (slab_.rank == 0)
    series_.push_back({static_cast<double>(step_), time_, dt, g.flow_rate, g.wall_shear_lower,
                       g.wall_shear_upper, g.kinetic_energy, g.max_divergence, fluid_->forcing()});
}

void Simulation::write_series() const {
  if (slab_.rank != 0) return;
  atomic_write(out_ / "series.h5", [&](const std::filesystem::path& tmp) {
    h5::Id file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, "create series");
    h5::write_attribute(file, "schema_version", 1LL);
    h5::write_attribute(file, "scene", to_toml(scene_));
    h5::write_attribute(file, "provenance", provenance());
    for (int c = 0; c < kSeriesWidth; ++c) {
      std::vector<double> col;
      for (const auto& r : series_) col.push_back(r[static_cast<std::size_t>(c)]);
      h5::write_dataset(file, kSeriesColumns[c], {col.size()}, col.data());
      h5::Id set(H5Dopen2(file, kSeriesColumns[c], H5P_DEFAULT), H5Dclose, "open");
      h5::write_attribute(set, "unit", std::string(kSeriesUnits[c]));
    }
  });
}

void Simulation::write_snapshot() {
  std::vector<double> fields[4];
  for (Variable v : {0, 1, 2, kPressure}) fields[v + 1] = gather(v);
  if (slab_.rank != 0) return;
  const Domain& d = scene_.domain;
  char name[64];
  std::snprintf(name, sizeof name, "snap_%08lld.h5", static_cast<long long>(step_));
  const std::vector<hsize_t> dims = {static_cast<hsize_t>(d.cells[2]), static_cast<hsize_t>(d.cells[1]),
                                     static_cast<hsize_t>(d.cells[0])};
  atomic_write(out_ / "snapshots" / name, [&](const std::filesystem::path& tmp) {
    h5::Id file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, "create snapshot");
    h5::write_attribute(file, "schema_version", 1LL);
    h5::write_attribute(file, "time_s", time_);
    h5::write_attribute(file, "step", static_cast<long long>(step_));
    h5::write_attribute(file, "domain_m", std::vector<double>{d.length(0), d.length(1), d.length(2)});
    h5::write_attribute(file, "cells", std::vector<long long>{d.cells[0], d.cells[1], d.cells[2]});
    h5::write_attribute(file, "periodic", std::vector<long long>{!d.wall(0), !d.wall(1), !d.wall(2)});
    h5::write_attribute(file, "gravity_m_s2", std::vector<double>{0, 0, 0});
    h5::write_attribute(file, "fluid_density", scene_.fluid.density);
    h5::write_attribute(file, "fluid_viscosity", scene_.fluid.viscosity);
    h5::write_attribute(file, "body_force_x", fluid_->forcing());
    h5::write_attribute(file, "scene", to_toml(scene_));
    h5::write_attribute(file, "provenance", provenance());
    h5::Id group(H5Gcreate2(file, "fluid", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, "group fluid");
    const std::vector<double> offsets[4] = {{0.5, 0.5, 0.5}, {0, 0.5, 0.5}, {0.5, 0, 0.5}, {0.5, 0.5, 0}};
    for (Variable v : {0, 1, 2, kPressure}) {
      // p is kinematic in the solver; snapshots store p_f = rho p [Pa].
      std::vector<double>& data = fields[v + 1];
      if (v == kPressure)
        for (double& x : data) x *= scene_.fluid.density;
      h5::write_dataset(group, variable_name(v), dims, data.data());
      h5::Id set(H5Dopen2(group, variable_name(v), H5P_DEFAULT), H5Dclose, "open");
      h5::write_attribute(set, "offset_cells", offsets[v + 1]);
      h5::write_attribute(set, "unit", std::string(v == kPressure ? "Pa" : "m/s"));
    }
  });
  snapshots_.emplace_back(step_, time_);
  write_xdmf();
}

void Simulation::write_xdmf() const {
  const Domain& d = scene_.domain;
  std::ostringstream x;
  x.precision(17);
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n"
    << "<Grid Name=\"" << scene_.name << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& [s, t] : snapshots_) {
    char name[64];
    std::snprintf(name, sizeof name, "snapshots/snap_%08lld.h5", static_cast<long long>(s));
    x << " <Grid Name=\"step " << s << "\" GridType=\"Uniform\">\n  <Time Value=\"" << t << "\"/>\n"
      << "  <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" << d.cells[2] + 1 << ' ' << d.cells[1] + 1
      << ' ' << d.cells[0] + 1 << "\"/>\n  <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
      << "   <DataItem Dimensions=\"3\" Format=\"XML\">0 0 0</DataItem>\n   <DataItem Dimensions=\"3\" "
         "Format=\"XML\">"
      << d.spacing << ' ' << d.spacing << ' ' << d.spacing << "</DataItem>\n  </Geometry>\n";
    for (const char* v : {"u", "v", "w", "p"})
      x << "  <Attribute Name=\"" << v
        << "\" AttributeType=\"Scalar\" Center=\"Cell\">\n   <DataItem Dimensions=\"" << d.cells[2] << ' '
        << d.cells[1] << ' ' << d.cells[0] << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">"
        << name << ":/fluid/" << v << "</DataItem>\n  </Attribute>\n";
    x << " </Grid>\n";
  }
  x << "</Grid>\n</Domain>\n</Xdmf>\n";
  atomic_write(out_ / "snapshots.xmf",
               [&](const std::filesystem::path& tmp) { std::ofstream(tmp) << x.str(); });
}

Simulation::Outcome Simulation::run() {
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
    double dt = scene_.dt ? *scene_.dt : std::min(fluid_->stable_dt(scene_.cfl, g), scene_.max_dt);
    if (scene_.end_time) dt = std::min(dt, *scene_.end_time - time_);
    fluid_->step(dt);
    time_ += dt;
    ++step_;
    g = fluid_->diagnostics();
    if (!std::isfinite(g.kinetic_energy))
      throw std::runtime_error("the flow diverged at step " + std::to_string(step_));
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
    if (!quiet_ && slab_.rank == 0 && scene_.progress_every > 0 && step_ % scene_.progress_every == 0) {
      const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
      const double rate = static_cast<double>(step_ - start_step) / elapsed;
      double eta = 0;
      if (scene_.end_time && time_ > start_time)
        eta = elapsed * (*scene_.end_time - time_) / (time_ - start_time);
      else if (scene_.max_steps)
        eta = static_cast<double>(*scene_.max_steps - step_) / rate;
      std::fprintf(stderr, "run-dns: step %lld  t = %.6g s  dt = %.3g s  %.1f steps/s  ETA %02d:%02d:%02d\n",
                   static_cast<long long>(step_), time_, dt, rate, static_cast<int>(eta / 3600),
                   static_cast<int>(eta / 60) % 60, static_cast<int>(eta) % 60);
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
