#include "rheobed/dns/model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "rheobed/base/constants.hpp"
#include "rheobed/dns/contact.hpp"
#include "rheobed/dns/particle_io.hpp"

namespace rheobed::dns {
namespace {

using base::kPi;

// The fewest DEM steps a dry collision may take: velocity Verlet on a spring is stable below 2/omega (T_c/pi
// for an undamped contact of duration T_c); ten steps keep a margin and restitution within a few per cent
// (DESIGN.md §5: ~100 for 0.5 %). (A coupled scene's sub-steps follow from N_c instead: T_c = N_c dt.)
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

// The particles of a scene's file: a bed or checkpoint with its contact history (resting contacts stay
// as they were, and their overlaps, deeper at the bottom of a deep bed, are known contacts, not refused),
// or plain particles. Read once.
struct LoadedParticles {
  std::optional<DemState> state;
  ParticleSet plain;
  const ParticleSet& particles() const { return state ? state->particles : plain; }
};
LoadedParticles load_particles(const Scene& scene, const std::filesystem::path& scene_dir,
                               std::filesystem::path& file) {
  file = *scene.particles->initial;
  if (file.is_relative()) file = scene_dir / file;
  if (std::error_code ec; !std::filesystem::is_regular_file(file, ec))
    throw SceneError(scene.source, "particles.initial",
                     "expected a particles file (a snapshot, bed or checkpoint .h5): " + file.string() +
                         " does not exist");
  LoadedParticles l;
  if (has_contact_history(file)) {
    std::int64_t ignored_step = 0;
    double ignored_time = 0;
    l.state = read_dem_checkpoint(file, ignored_step, ignored_time);
  } else {
    l.plain = read_particles(file);
  }
  if (l.particles().size() == 0) throw SceneError(file.string(), "particles.initial", "holds no particles");
  return l;
}

}  // namespace

Model::Model(const Scene& scene, MPI_Comm comm, const std::filesystem::path& scene_dir,
             const std::filesystem::path& wisdom)
    : scene_(scene), comm_(comm) {
  validate(scene_, scene_.source);
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (initialised) {
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &ranks_);
  }
  if (scene_.has_fluid) build_fluid(wisdom);
  if (scene_.particles) build_particles(scene_dir);
  if (fluid_ && dem_) couple();
  if (scene_.paper_run) drive_paper_run();
}

Model::~Model() = default;

void Model::build_fluid(const std::filesystem::path& wisdom) {
  const Slab slab = decompose(scene_.domain, comm_, scene_.source);
  // Measured FFT plans come from stored wisdom when there is some, so restarts reuse the same plans.
  if (scene_.fluid.fft_planning == FftPlanning::kMeasure && !wisdom.empty() &&
      std::filesystem::exists(wisdom))
    load_fft_wisdom(wisdom.string(), comm_);
  fluid_ = std::make_unique<Fluid>(scene_.domain, slab, scene_.fluid);
  // Initial condition (cell-face values of u; v = w = 0).
  const Domain& d = scene_.domain;
  const double L = d.length(1), eta = scene_.fluid.viscosity;
  for (int k = 0; k < slab.nz; ++k)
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
}

void Model::build_particles(const std::filesystem::path& scene_dir) {
  const Scene::Particles& p = *scene_.particles;
  if (!fluid_ && !p.initial && p.spheres.empty()) {  // bed generation: check its step and slabs now
    ParticleSet sphere;
    sphere.add(0, {0, 0, 0}, 0.5 * p.bed->diameter, p.bed->density);
    check_dry_step(sphere);
    check_dry_slabs(sphere);
    return;
  }
  // In a fluid the DEM is replicated and its T_c is N_c x the step (the first step's: a fixed step, or the
  // cap; advance() sets it before every step); dry, it is split over the communicator.
  const DemOptions options = fluid_ ? dem_options(scene_, scene_.dt ? *scene_.dt : *scene_.max_dt) : p.dem;
  const MPI_Comm dem_comm = fluid_ ? MPI_COMM_SELF : comm_;
  std::filesystem::path file;
  const std::string key = p.spheres.empty() ? "particles.initial" : "particles.spheres";
  LoadedParticles loaded;
  if (p.spheres.empty())
    loaded = load_particles(scene_, scene_dir, file);
  else
    loaded.plain = scene_spheres(p);
  if (!fluid_) {
    check_dry_step(loaded.particles());
    check_dry_slabs(loaded.particles());
  }
  try {
    dem_ = loaded.state ? std::make_unique<Dem>(*loaded.state, options, dem_comm)
                        : std::make_unique<Dem>(loaded.plain, options, dem_comm);
  } catch (const std::invalid_argument& e) {  // the particles do not fit the box, the ranks or each other
    throw SceneError(p.spheres.empty() ? file.string() : scene_.source, key, e.what());
  }
  dem_->record_contacts(true);  // /contacts in the snapshots (the last DEM sub-step's)
}

void Model::couple() {
  // Walls in x or z are the fluid's and the IBM's, not the DEM's: spheres must keep away from them.
  for (int a : {0, 2})
    if (scene_.domain.wall(a)) side_walls_.push_back(a);
  check_side_walls();
  ibm_ = std::make_unique<ImmersedBoundary>(scene_.domain, fluid_->slab(), scene_.ibm->ibm);
  coupling_ = std::make_unique<ParticleCoupling>(*fluid_, *ibm_, *dem_, scene_.ibm->coupling);
}

void Model::adopt_bed(const DemState& bed) {
  if (fluid_) throw std::logic_error("Model::adopt_bed: bed generation is dry");
  dem_ = std::make_unique<Dem>(bed, scene_.particles->dem, comm_);
  dem_->record_contacts(true);
}

void Model::drive_paper_run() {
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
  paper_ = dns::paper_driving(scene_, density, diameter, gravity);
  fluid_->set_forcing(paper_->body_force);
}

void Model::check_dry_step(const ParticleSet& particles) const {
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

void Model::check_dry_slabs(const ParticleSet& particles) const {
  double r_max = 0;
  for (double r : particles.radius) r_max = std::max(r_max, r);
  if (const std::string e = slab_width_error(scene_.particles->dem, r_max, ranks_); !e.empty())
    throw SceneError(scene_.source, "domain.cells", e);
}

void Model::check_side_walls() const {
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

void Model::advance(double dt, std::int64_t steps) {
  if (!fluid_ && !dem_)
    throw std::logic_error("Model::advance: a bed scene's particles come from bed generation");
  if (!fluid_) {  // dry: the DEM's fixed step
    dem_->advance(dt, steps);
    step_ += steps;
    time_ = origin_time_ + static_cast<double>(step_ - origin_step_) * dt;  // not accumulated (model.hpp)
    return;
  }
  if (steps != 1) throw std::logic_error("Model::advance: a flow advances one step at a time");
  if (dem_) dem_->set_collision_time(scene_.ibm->collision_steps * dt);  // T_c = N_c dt of the step taken
  fluid_->step(dt);
  ++step_;
  time_ += dt;  // the step may change from one step to the next
  if (!side_walls_.empty()) check_side_walls();
}

double Model::step_limit(const FluidDiagnostics* flow) const {
  if (scene_.dt) return *scene_.dt;
  double dt = fluid_->stable_dt(scene_.cfl, *flow);
  if (dem_)  // the particles obey the same CFL number
    if (const double fastest = dem_->max_speed(); fastest > 0)
      dt = std::min(dt, scene_.cfl * scene_.domain.spacing / fastest);
  return std::min(dt, *scene_.max_dt);
}

ParticleSet Model::output_particles() const {
  if (coupling_) return coupling_->step_averaged();
  return dem_ ? dem_->gather() : ParticleSet{};
}

}  // namespace rheobed::dns
