#include "rheobed/dns/dem_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

#include "rheobed/base/atomic_file.hpp"
#include "rheobed/base/constants.hpp"
#include "rheobed/base/h5.hpp"
#include "rheobed/base/xdmf.hpp"
#include "rheobed/dns/bed.hpp"
#include "rheobed/dns/contact.hpp"
#include "rheobed/dns/particle_io.hpp"
#include "rheobed/dns/simulation.hpp"
#include "rheobed/version.hpp"

#include "collective.hpp"

namespace rheobed::dns {
namespace h5 = base::h5;
namespace {

std::vector<base::TimeSeries::Column> series_columns() {
  return {{"step", "1"},     {"time_s", "s"},         {"kinetic_energy_j", "J"}, {"potential_energy_j", "J"},
          {"contacts", "1"}, {"max_speed_m_s", "m/s"}};
}

std::string snap_name(std::int64_t step) {
  char b[32];
  std::snprintf(b, sizeof b, "snap_%08lld.h5", static_cast<long long>(step));
  return b;
}

// The fewest DEM steps a collision may take: velocity Verlet on a spring is stable below 2/omega (T_c/pi
// for an undamped contact of duration T_c); ten steps keep a margin and restitution within a few per cent
// (DESIGN.md §5: ~100 for 0.5 %).
constexpr double kMinStepsPerCollision = 10;

// The shortest collision of the scene's normal law for these particles: T_c for the adaptive law, the
// Hertz contact time of the smallest pair at a 1 m/s impact for the material law (it shortens as v^-1/5).
double shortest_collision(const DemOptions& o, const ParticleSet& p) {
  if (o.normal == NormalLaw::kAdaptive) return o.collision_time;
  double shortest = base::kInf;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double R = p.radius[i], m = p.mass(i);
    const double k = hertz_stiffness(o.youngs_modulus, o.poisson_ratio, 0.5 * R);
    shortest = std::min(shortest, hertz_contact_time(k, 0.5 * m, 1.0));
  }
  return shortest;
}

}  // namespace

DemRun::DemRun(const Scene& scene, const std::filesystem::path& scene_dir, std::filesystem::path out_dir,
               MPI_Comm comm, base::Reporter& reporter)
    : scene_(scene),
      comm_(comm),
      out_(std::move(out_dir)),
      reporter_(reporter),
      series_(series_columns()),
      tracks_(scene.track) {
  if (!scene_.particles)
    throw SceneError(scene_.source, "particles", "the scene has no particles ([particles] or [bed])");
  validate(scene_, scene_.source);
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (initialised) {
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &ranks_);
  }
  const auto& p = *scene_.particles;
  if (!p.spheres.empty()) {  // spheres given in the scene
    const ParticleSet given = scene_spheres(p);
    check_step(given);
    check_slabs(given);
    try {
      dem_ = std::make_unique<Dem>(given, p.dem, comm_);
      dem_->record_contacts(true);  // /contacts in the snapshots
    } catch (const std::invalid_argument& e) {
      throw SceneError(scene_.source, "particles.spheres", e.what());
    }
    check_tracks();
    return;
  }
  if (!p.initial) {
    ParticleSet sphere;
    sphere.add(0, {0, 0, 0}, 0.5 * p.bed->diameter, p.bed->density);
    check_step(sphere);
    check_slabs(sphere);
    return;
  }
  std::filesystem::path file = *p.initial;
  if (file.is_relative()) file = scene_dir / file;
  if (std::error_code ec; !std::filesystem::is_regular_file(file, ec))
    throw SceneError(scene_.source, "particles.initial",
                     "expected a particles file (a snapshot, bed or checkpoint .h5): " + file.string() +
                         " does not exist");
  // A bed (or checkpoint) file carries the contact history: keep it, so resting contacts stay as they were
  // (and their overlaps, deeper at the bottom of a deep bed, are known contacts, not refused). The file is
  // read once, as a state or as plain particles.
  std::optional<DemState> state;
  ParticleSet particles;
  if (has_contact_history(file)) {
    std::int64_t ignored_step = 0;
    double ignored_time = 0;
    state = read_dem_checkpoint(file, ignored_step, ignored_time);
  } else {
    particles = read_particles(file);
  }
  const ParticleSet& loaded = state ? state->particles : particles;
  if (loaded.size() == 0) throw SceneError(file.string(), "particles.initial", "holds no particles");
  check_step(loaded);
  check_slabs(loaded);
  try {
    dem_ =
        state ? std::make_unique<Dem>(*state, p.dem, comm_) : std::make_unique<Dem>(particles, p.dem, comm_);
    dem_->record_contacts(true);              // /contacts in the snapshots
  } catch (const std::invalid_argument& e) {  // the particles do not fit the box, the ranks or each other
    throw SceneError(file.string(), "particles.initial", e.what());
  }
  check_tracks();
}

void DemRun::check_tracks() const {
  if (tracks_.empty()) return;
  if (const std::int64_t id = tracks_.missing(dem_->gather()); id >= 0)
    throw SceneError(scene_.source, "output.track",
                     "particle " + std::to_string(id) + " is not in the scene");
}

DemRun::~DemRun() = default;

void DemRun::check_step(const ParticleSet& particles) const {
  const DemOptions& o = scene_.particles->dem;
  const double collision = shortest_collision(o, particles);
  if (*scene_.dt > collision / kMinStepsPerCollision) {
    std::ostringstream s;
    s << "expected a DEM step <= " << collision / kMinStepsPerCollision << " s (" << kMinStepsPerCollision
      << " steps per collision of " << collision << " s with dem.normal = \""
      << (o.normal == NormalLaw::kAdaptive ? "adaptive" : "hertz") << "\"), got " << *scene_.dt << " s";
    throw SceneError(scene_.source, "time.dt_s", s.str());
  }
}

void DemRun::check_slabs(const ParticleSet& particles) const {
  double r_max = 0;
  for (double r : particles.radius) r_max = std::max(r_max, r);
  if (const std::string e = slab_width_error(scene_.particles->dem, r_max, ranks_); !e.empty())
    throw SceneError(scene_.source, "domain.cells", e);
}

std::string DemRun::provenance() const {
  std::ostringstream s;
  s << "rheobed " << kVersion << " (" << kGitSha << "); DEM, " << ranks_
    << (ranks_ == 1 ? " rank" : " ranks (z-slabs)");
  return s.str();
}

SnapshotInfo DemRun::snapshot_info() const {
  SnapshotInfo info;
  info.time_s = time_;
  info.step = step_;
  const DemOptions& o = scene_.particles->dem;
  info.domain_m = {o.length_x, o.height, o.length_z};
  info.cells = {scene_.domain.cells[0], scene_.domain.cells[1], scene_.domain.cells[2]};
  info.gravity_m_s2 = {o.gravity.x, o.gravity.y, o.gravity.z};
  info.fluid_density = o.fluid_density;
  info.provenance = provenance();
  return info;
}

void DemRun::open_outputs() {
  open_run_directory(out_, to_toml(scene_), rank_, comm_);
}

void DemRun::record_series() {
  const DemEnergy en = dem_->energy();
  const double contacts = static_cast<double>(dem_->contacts()), vmax = dem_->max_speed();
  series_.append({static_cast<double>(step_), time_, en.kinetic, en.potential, contacts, vmax});
}

void DemRun::write_series() const {
  if (rank_ == 0)
    series_.write(out_ / "series.h5", {{"scene", to_toml(scene_)}, {"provenance", provenance()}});
}

void DemRun::write_xdmf() const {
  if (rank_ != 0) return;
  std::vector<base::xdmf::Step> steps;
  for (const Output& o : snapshots_)
    steps.push_back({o.step, o.time_s, "snapshots/" + snap_name(o.step), o.particles});
  base::write_text_atomically(
      out_ / "particles.xmf",
      base::xdmf::point_series("particles", steps, "/particles/x", particle_xdmf_fields()));
}

void DemRun::write_snapshot() {
  const ParticleSet all = dem_->gather();
  const std::vector<Dem::ContactForce> contacts = dem_->gather_contacts();
  if (rank_ == 0)
    write_particle_snapshot(out_ / "snapshots" / snap_name(step_), all, snapshot_info(), &contacts);
  if (snapshots_.empty() || snapshots_.back().step != step_) snapshots_.push_back({step_, time_, all.size()});
  write_xdmf();
}

void DemRun::write_checkpoint(const std::filesystem::path& path) const {
  const DemState state = dem_->state();
  if (rank_ != 0) return;
  // The series and the snapshot list so far, and the scene, beside the state (a restart appends to them).
  write_dem_checkpoint(path, state, snapshot_info(), [&](hid_t file) {
    series_.store(file, "series");
    std::vector<double> snaps;
    for (const Output& o : snapshots_)
      snaps.insert(snaps.end(), {static_cast<double>(o.step), o.time_s, static_cast<double>(o.particles)});
    h5::write_dataset(file, "snapshots", {static_cast<hsize_t>(snapshots_.size()), 3}, snaps.data());
    h5::write_attribute(file, "scene", to_toml(scene_));
    tracks_.store(file);
  });
  if (!tracks_.empty()) tracks_.write(out_ / "tracks.h5", provenance());
}

void DemRun::restart(const std::filesystem::path& path) {
  if (!dem_)
    throw SceneError(path.string(), "--restart",
                     "a bed-generation scene cannot restart: it writes bed.h5 in one go");
  std::string stored_scene;
  DemState s = read_dem_checkpoint(path, step_, time_, [&](hid_t file) {
    series_.load(file, "series");
    snapshots_.clear();
    if (h5::exists(file, "snapshots")) {
      const auto snaps = h5::read_dataset<double>(file, "snapshots");
      for (std::size_t r = 0; 3 * r + 2 < snaps.size(); ++r)
        snapshots_.push_back({static_cast<std::int64_t>(snaps[3 * r]), snaps[3 * r + 1],
                              static_cast<std::size_t>(snaps[3 * r + 2])});
    }
    if (h5::has_attribute(file, "scene")) stored_scene = h5::read_string_attribute(file, "scene");
    tracks_.load(file);
  });
  if (!stored_scene.empty() && !accept_scene_changes_)
    if (const std::string refusal = restart_refusal(stored_scene, scene_, path.string()); !refusal.empty())
      throw SceneError(path.string(), "--restart", refusal);
  if (s.particles.size() != dem_->global_size())
    throw SceneError(path.string(), "--restart",
                     "the checkpoint holds " + std::to_string(s.particles.size()) +
                         " particles, the scene's initial file " + std::to_string(dem_->global_size()));
  dem_->restore(s);
}

DemRun::Outcome DemRun::generate() {
  const auto& p = *scene_.particles;
  BedResult bed;
  try {
    bed = generate_bed(
        p.dem, *p.bed,
        [&](std::int64_t steps, double t) {
          if (rank_ == 0 && scene_.progress_every > 0 && steps % (10 * scene_.progress_every) == 0) {
            char line[96];
            std::snprintf(line, sizeof line, "bed generation step %lld, kinetic energy %.3g J",
                          static_cast<long long>(steps), t);
            reporter_.progress(line);
          }
        },
        comm_);
  } catch (const base::InputError& e) {  // the bed does not fit the scene's box
    throw SceneError(scene_.source, e.field(), e.expected());
  }
  open_outputs();  // only now: a bed that cannot be built leaves nothing behind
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
    throw SceneError(scene_.source, "bed.max_time_s",
                     "the bed did not settle within " + std::to_string(p.bed->max_time) +
                         " s (bed.h5 written anyway): raise it, or bed.drag_rate_1_s");
  return Outcome::kFinished;
}

DemRun::Outcome DemRun::run() {
  if (!dem_) return generate();
  open_outputs();
  using Clock = std::chrono::steady_clock;
  auto last_checkpoint = Clock::now();
  const double dt = *scene_.dt;
  const std::int64_t max_steps = scene_.max_steps.value_or(INT64_MAX);
  auto done = [&] {
    if (step_ >= max_steps) return true;
    return scene_.end_time && time_ >= *scene_.end_time - 0.5 * dt;
  };
  if (series_.empty()) record_series();
  Outcome outcome = Outcome::kFinished;
  // Steps to the next output event (series, snapshot, checkpoint, progress, the end), at most kChunk so
  // that a stop request or the wall-time checkpoint is seen soon: advance() runs them with one pass less
  // per step than step().
  const std::int64_t kChunk = tracks_.empty() ? 64 : 1;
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
    if (!tracks_.empty()) {
      const ParticleSet all = dem_->gather();
      if (rank_ == 0) tracks_.record(step_, time_, all);
    }
    const bool last = done();
    if (scene_.series_every > 0 && (step_ % scene_.series_every == 0 || last)) record_series();
    if (scene_.snapshot_every > 0 && step_ % scene_.snapshot_every == 0) write_snapshot();
    // Stop requests and wall-clock checkpoints are decided together: every rank writes the same checkpoint.
    int flags[2] = {stop_requested() ? 1 : 0, 0};
    if (rank_ == 0 && scene_.checkpoint_wall_s > 0 &&
        std::chrono::duration<double>(Clock::now() - last_checkpoint).count() >= scene_.checkpoint_wall_s)
      flags[1] = 1;
    if (ranks_ > 1) MPI_Allreduce(MPI_IN_PLACE, flags, 2, MPI_INT, MPI_MAX, comm_);
    if ((scene_.checkpoint_every > 0 && step_ % scene_.checkpoint_every == 0) || flags[1]) {
      write_series();
      write_checkpoint(out_ / "checkpoint.h5");
      last_checkpoint = Clock::now();
    }
    if (scene_.progress_every > 0 && step_ % scene_.progress_every == 0) {
      const std::size_t contacts = dem_->contacts();
      if (rank_ == 0) {
        char line[96];
        std::snprintf(line, sizeof line, "step %lld, t = %.6g s, %zu contacts", static_cast<long long>(step_),
                      time_, contacts);
        reporter_.progress(line);
      }
    }
    if (flags[0]) {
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
