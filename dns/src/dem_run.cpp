#include "rheobed/dns/dem_run.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>

#include "atomic.hpp"
#include "h5.hpp"
#include "rheobed/dns/bed.hpp"
#include "rheobed/dns/particle_io.hpp"
#include "rheobed/dns/simulation.hpp"
#include "rheobed/version.hpp"

namespace rheobed::dns {
namespace {

const char* const kColumns[] = {"step",     "time_s",       "kinetic_energy_j", "potential_energy_j",
                                "contacts", "max_speed_m_s"};
const char* const kUnits[] = {"1", "s", "J", "J", "1", "m/s"};
constexpr std::size_t kWidth = 6;

std::string snap_name(std::int64_t step) {
  char b[32];
  std::snprintf(b, sizeof b, "snap_%08lld.h5", static_cast<long long>(step));
  return b;
}

}  // namespace

DemRun::DemRun(const Scene& scene, const std::filesystem::path& scene_dir, std::filesystem::path out_dir,
               bool quiet, MPI_Comm comm)
    : scene_(scene), comm_(comm), out_(std::move(out_dir)), quiet_(quiet) {
  if (!scene_.particles) throw SceneError("the scene has no particles ([particles] or [bed])");
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (initialised) {
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &ranks_);
  }
  if (rank_ == 0) {
    std::filesystem::create_directories(out_ / "snapshots");
    atomic_write(out_ / "scene.toml",
                 [&](const std::filesystem::path& tmp) { std::ofstream(tmp) << to_toml(scene_); });
  }
  const auto& p = *scene_.particles;
  if (p.initial) {
    std::filesystem::path file = *p.initial;
    if (file.is_relative()) file = scene_dir / file;
    // A bed (or checkpoint) file carries the contact history: keep it, so resting contacts stay as they
    // were (and their overlaps, deeper at the bottom of a deep bed, are known contacts, not refused).
    // The file is read once, as a state or as plain particles.
    std::optional<DemState> state;
    ParticleSet particles;
    try {
      if (has_contact_history(file)) {
        std::int64_t ignored_step = 0;
        double ignored_time = 0;
        state = read_dem_checkpoint(file, ignored_step, ignored_time);
      } else {
        particles = read_particles(file);
      }
    } catch (const std::runtime_error& e) {
      throw SceneError(std::string("particles.initial: ") + e.what());
    }
    if ((state ? state->particles : particles).size() == 0)
      throw SceneError(file.string() + ": particles.initial holds no particles");
    dem_ =
        state ? std::make_unique<Dem>(*state, p.dem, comm_) : std::make_unique<Dem>(particles, p.dem, comm_);
  }
}

DemRun::~DemRun() = default;

std::string DemRun::provenance() const {
  std::ostringstream s;
  s << "rheobed " << kVersion << " (" << kGitSha << "); DEM, " << ranks_
    << (ranks_ == 1 ? " rank" : " ranks (z-slabs)");
  return s.str();
}

SnapshotInfo DemRun::snapshot_info() const {
  SnapshotInfo info;
  info.time = time_;
  info.step = step_;
  const DemOptions& o = scene_.particles->dem;
  info.domain = {o.length_x, o.height, o.length_z};
  info.cells = scene_.domain.cells;
  info.gravity = o.gravity;
  info.fluid_density = o.fluid_density;
  info.provenance = provenance();
  return info;
}

void DemRun::record_series() {
  const DemEnergy en = dem_->energy();
  const double contacts = static_cast<double>(dem_->contacts()), vmax = dem_->max_speed();
  series_.push_back({static_cast<double>(step_), time_, en.kinetic, en.potential, contacts, vmax});
}

void DemRun::write_series() const {
  if (rank_ != 0) return;
  atomic_write(out_ / "series.h5", [&](const std::filesystem::path& tmp) {
    h5::Id file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, "create series");
    h5::write_attribute(file, "provenance", provenance());
    for (std::size_t c = 0; c < kWidth; ++c) {
      std::vector<double> col;
      for (const auto& row : series_) col.push_back(row[c]);
      h5::write_dataset(file, kColumns[c], {static_cast<hsize_t>(col.size())}, col.data());
      h5::Id set(H5Dopen2(file, kColumns[c], H5P_DEFAULT), H5Dclose, "open");
      h5::write_attribute(set, "unit", std::string(kUnits[c]));
    }
  });
}

void DemRun::write_xdmf() const {
  if (rank_ != 0) return;
  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n"
    << "<Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& [step, n] : snapshots_) {
    const std::string f = "snapshots/" + snap_name(step);
    x << "<Grid Name=\"step " << step << "\" GridType=\"Uniform\">\n"
      << "<Time Value=\"" << step << "\"/>\n"
      << "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\"/>\n"
      << "<Geometry GeometryType=\"XYZ\"><DataItem Dimensions=\"" << n
      << " 3\" NumberType=\"Float\" Precision=\"8\" "
      << "Format=\"HDF\">" << f << ":/particles/x</DataItem></Geometry>\n"
      << "<Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\"><DataItem Dimensions=\"" << n
      << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << f
      << ":/particles/radius</DataItem></Attribute>\n"
      << "<Attribute Name=\"u\" AttributeType=\"Vector\" Center=\"Node\"><DataItem Dimensions=\"" << n
      << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << f
      << ":/particles/u</DataItem></Attribute>\n"
      << "</Grid>\n";
  }
  x << "</Grid>\n</Domain>\n</Xdmf>\n";
  atomic_write(out_ / "particles.xmf",
               [&](const std::filesystem::path& tmp) { std::ofstream(tmp) << x.str(); });
}

void DemRun::write_snapshot() {
  const ParticleSet all = dem_->gather();
  if (rank_ == 0) write_particle_snapshot(out_ / "snapshots" / snap_name(step_), all, snapshot_info());
  if (snapshots_.empty() || snapshots_.back().first != step_) snapshots_.emplace_back(step_, all.size());
  write_xdmf();
}

void DemRun::write_checkpoint(const std::filesystem::path& path) const {
  const DemState state = dem_->state();
  if (rank_ != 0) return;
  write_dem_checkpoint(path, state, snapshot_info());
  // The series so far, beside the state (a restart appends to it).
  h5::Id file(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose, "reopen checkpoint");
  std::vector<double> flat;
  for (const auto& row : series_) flat.insert(flat.end(), row.begin(), row.end());
  h5::write_dataset(file, "series", {static_cast<hsize_t>(series_.size()), kWidth}, flat.data());
}

void DemRun::restart(const std::filesystem::path& path) {
  if (!dem_) throw SceneError("a bed-generation scene cannot restart: it writes bed.h5 in one go");
  DemState s;
  try {
    s = read_dem_checkpoint(path, step_, time_);
  } catch (const std::runtime_error& e) {
    throw SceneError(std::string("--restart: ") + e.what());
  }
  if (s.particles.size() != dem_->global_size())
    throw SceneError(path.string() + ": the checkpoint holds " + std::to_string(s.particles.size()) +
                     " particles, the scene's initial file " + std::to_string(dem_->global_size()));
  dem_->restore(s);
  h5::Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "open " + path.string());
  std::vector<hsize_t> dims;
  const auto flat = h5::read_dataset(file, "series", &dims);
  series_.clear();
  for (std::size_t r = 0; r + 1 <= flat.size() / kWidth; ++r)
    series_.emplace_back(flat.begin() + static_cast<std::ptrdiff_t>(r * kWidth),
                         flat.begin() + static_cast<std::ptrdiff_t>((r + 1) * kWidth));
}

DemRun::Outcome DemRun::generate() {
  const auto& p = *scene_.particles;
  BedResult bed = generate_bed(
      p.dem, *p.bed,
      [&](std::int64_t steps, double t) {
        if (!quiet_ && rank_ == 0 && scene_.progress_every > 0 && steps % (10 * scene_.progress_every) == 0)
          std::printf("run-dns: bed generation step %lld, kinetic energy %.3g J\n",
                      static_cast<long long>(steps), t);
      },
      comm_);
  step_ = bed.steps;
  time_ = bed.time;
  // The bed with its contact history: the resting contacts of a settled bed must survive the load (a
  // contact starts only while approaching; without its history a resting overlap would pop).
  dem_ = std::make_unique<Dem>(bed.state, p.dem, comm_);
  record_series();
  write_series();
  write_snapshot();
  SnapshotInfo info = snapshot_info();
  info.provenance += bed.settled ? "; settled" : "; NOT settled within bed.max_time_s";
  const DemState state = dem_->state();
  if (rank_ == 0) write_dem_checkpoint(out_ / "bed.h5", state, info);
  if (!bed.settled)
    throw std::runtime_error("the bed did not settle within bed.max_time_s = " +
                             std::to_string(p.bed->max_time) + " s (bed.h5 written anyway)");
  return Outcome::kFinished;
}

DemRun::Outcome DemRun::run() {
  if (!dem_) return generate();
  const double dt = *scene_.dt;
  const std::int64_t max_steps = scene_.max_steps.value_or(INT64_MAX);
  auto done = [&] {
    if (step_ >= max_steps) return true;
    return scene_.end_time && time_ >= *scene_.end_time - 0.5 * dt;
  };
  if (series_.empty()) record_series();
  Outcome outcome = Outcome::kFinished;
  // Steps to the next output event (series, snapshot, checkpoint, progress, the end), at most kChunk so
  // that a stop request is seen soon: advance() runs them with one pass less per step than step().
  constexpr std::int64_t kChunk = 64;
  auto steps_to_event = [&] {
    std::int64_t n = std::min<std::int64_t>(kChunk, max_steps - step_);
    for (const int every :
         {scene_.series_every, scene_.snapshot_every, scene_.checkpoint_every, scene_.progress_every})
      if (every > 0) n = std::min<std::int64_t>(n, every - step_ % every);
    if (scene_.end_time)  // the first step count at which done() holds
      while (n > 1 && static_cast<double>(step_ + n - 1) * dt >= *scene_.end_time - 0.5 * dt) --n;
    return std::max<std::int64_t>(n, 1);
  };
  while (!done()) {
    const std::int64_t n = steps_to_event();
    dem_->advance(dt, n);
    step_ += n;
    time_ = static_cast<double>(step_) * dt;  // not accumulated: a restart reproduces it exactly
    const bool last = done();
    if (scene_.series_every > 0 && (step_ % scene_.series_every == 0 || last)) record_series();
    if (scene_.snapshot_every > 0 && step_ % scene_.snapshot_every == 0) write_snapshot();
    if (scene_.checkpoint_every > 0 && step_ % scene_.checkpoint_every == 0) {
      write_series();
      write_checkpoint(out_ / "checkpoint.h5");
    }
    if (!quiet_ && scene_.progress_every > 0 && step_ % scene_.progress_every == 0) {
      const std::size_t contacts = dem_->contacts();
      if (rank_ == 0)
        std::printf("run-dns: step %lld, t = %.6g s, %zu contacts\n", static_cast<long long>(step_), time_,
                    contacts);
    }
    int stop = stop_requested() ? 1 : 0;  // decided together: every rank writes the same checkpoint
    if (ranks_ > 1) MPI_Allreduce(MPI_IN_PLACE, &stop, 1, MPI_INT, MPI_MAX, comm_);
    if (stop) {
      outcome = Outcome::kStopped;
      break;
    }
  }
  write_series();
  write_snapshot();
  write_checkpoint(out_ / "checkpoint.h5");
  return outcome;
}

}  // namespace rheobed::dns
