#include "rheobed/dns/scene.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "rheobed/base/config.hpp"

namespace rheobed::dns {
namespace {

using namespace base::config;  // Document, Table, Key, Range, IntRange, Fail, Presence

constexpr IntRange kEvery{0, 1 << 30};

std::string num(double v) {
  return base::config::toml_number(v);
}

// A Vec3 key (three numbers).
template <class T>
Key<T> vec3_key(std::string name, std::string unit, std::string doc, std::function<Vec3&(T&)> at) {
  Key<T> k;
  k.name = std::move(name), k.type = "3 numbers", k.unit = std::move(unit), k.doc = std::move(doc);
  k.bound = "finite numbers";
  k.read = [at](const toml::node& n, T& t, const Fail& fail) {
    const toml::array* a = n.as_array();
    if (!a || a->size() != 3) fail("expected an array of 3 numbers");
    Vec3& v = at(t);
    v = {Table<T>::read_number((*a)[0], fail), Table<T>::read_number((*a)[1], fail),
         Table<T>::read_number((*a)[2], fail)};
  };
  k.print = [at](const T& t) {
    const Vec3& v = at(const_cast<T&>(t));
    return std::optional<std::string>("[" + num(v.x) + ", " + num(v.y) + ", " + num(v.z) + "]");
  };
  k.check = [at](const T& t, const Fail& fail) {
    const Vec3& v = at(const_cast<T&>(t));
    for (double c : {v.x, v.y, v.z}) Table<T>::check_number(c, Range::any(), fail);
  };
  return k;
}

Table<Scene> top_table() {
  Table<Scene> t("", "");
  t.string("name", "free text naming the run", [](Scene& s) -> std::string& { return s.name; });
  return t;
}

Table<Domain> domain_table() {
  Table<Domain> t("domain",
                  "The box of cubic cells (spacing lambda); each axis periodic or bounded by walls.");
  t.integers3<int>(
       "cells", "cells per axis", [](Domain& d) -> std::array<int, 3>& { return d.cells; },
       IntRange{1, 1 << 20})
      .required();
  t.number(
       "spacing_m", "m", "the cubic cell size lambda", [](Domain& d) -> double& { return d.spacing; },
       Range::greater_than(0))
      .required();
  t.choices3<Boundary>("boundaries", "per axis: periodic or no-slip walls",
                       [](Domain& d) -> std::array<Boundary, 3>& { return d.boundary; },
                       {{"periodic", Boundary::kPeriodic}, {"wall", Boundary::kWall}});
  t.rule([](const Domain& d, const Fail& fail) {
    for (int a = 0; a < 3; ++a)
      if (d.wall(a) && d.cells[a] < 2) fail.at("domain.cells", "a wall axis needs >= 2 cells");
  });
  return t;
}

Table<Domain> walls_table() {
  Table<Domain> t("walls", "Velocities of the y walls (tangential components x and z only).");
  t.numbers3("lower_velocity_m_s", "m/s", "velocity of the wall at y = 0",
             [](Domain& d) -> std::array<double, 3>& { return d.lower_wall_velocity; });
  t.numbers3("upper_velocity_m_s", "m/s", "velocity of the wall at y = L_y",
             [](Domain& d) -> std::array<double, 3>& { return d.upper_wall_velocity; });
  t.rule([](const Domain& d, const Fail& fail) {
    for (const auto* side : {"lower_velocity_m_s", "upper_velocity_m_s"}) {
      const auto& v =
          std::string(side) == "lower_velocity_m_s" ? d.lower_wall_velocity : d.upper_wall_velocity;
      if (v[1] != 0.0) fail.at(std::string("walls.") + side, "the wall-normal (y) component must be 0");
      if ((v[0] != 0.0 || v[2] != 0.0) && !d.wall(1))
        fail.at(std::string("walls.") + side, "moving walls need domain.boundaries[1] = \"wall\"");
    }
  });
  return t;
}

Table<FluidOptions> fluid_table() {
  Table<FluidOptions> t("fluid", "The fluid (its presence builds the flow solver).");
  t.number(
      "density_kg_m3", "kg/m^3", "rho_f", [](FluidOptions& f) -> double& { return f.density; },
      Range::greater_than(0));
  t.number(
      "viscosity_pa_s", "Pa s", "eta_f (a viscosity is positive)",
      [](FluidOptions& f) -> double& { return f.viscosity; }, Range::greater_than(0));
  return t;
}

Table<FluidOptions> driving_table() {
  Table<FluidOptions> t("driving", "At most one of the two (default: no driving).");
  Key<FluidOptions> force;
  force.name = "body_force_n_m3", force.type = "number", force.unit = "N/m^3";
  force.doc = "F_x per unit volume, > 0 drives +x";
  force.bound = Range::any().describe();
  force.read = [](const toml::node& n, FluidOptions& f, const Fail& fail) {
    f.body_force = Table<FluidOptions>::read_number(n, fail);
  };
  force.print = [](const FluidOptions& f) -> std::optional<std::string> {
    if (f.flow_rate) return std::nullopt;  // the resolved scene names the driving it uses
    return num(f.body_force);
  };
  force.check = [](const FluidOptions& f, const Fail& fail) {
    Table<FluidOptions>::check_number(f.body_force, Range::any(), fail);
  };
  t.custom(force);
  t.number("flow_rate_m2_s", "m^2/s", "held flux per unit width <int u dy> (needs y walls)",
           [](FluidOptions& f) -> std::optional<double>& { return f.flow_rate; });
  t.rule([](const FluidOptions& f, const Fail& fail) {
    if (f.flow_rate && f.body_force != 0)
      fail.at("driving", "give body_force_n_m3 or flow_rate_m2_s, not both");
  });
  return t;
}

Table<PaperDriving> paper_run_table() {
  Table<PaperDriving> t(
      "paper_run",
      "The body force of a row of the paper's tab:bed_runs instead of [driving] (scene.hpp PaperDriving; "
      "docs/reference-runs.md): F from Re_ref or from Sh_ref, which the table cannot both satisfy.");
  t.choice<PaperRun>("run", "the row: its forcing is x1, 1/4, 1/2, 1/8 of Re67's",
                     [](PaperDriving& d) -> PaperRun& { return d.run; },
                     {{"Re67", PaperRun::kRe67},
                      {"Re17", PaperRun::kRe17},
                      {"Re33", PaperRun::kRe33},
                      {"Re8", PaperRun::kRe8}})
      .required();
  t.choice<PaperMatch>(
       "match",
       "the number kept: \"Re\": F = 12 eta^2 Re_ref/(rho_f y_ref^3); \"Sh\": F = 2 Sh_ref (rho_p - rho_f) "
       "g d_p/y_ref (Sh of Re17 and Re33 unswapped)",
       [](PaperDriving& d) -> PaperMatch& { return d.match; },
       {{"Re", PaperMatch::kReynolds}, {"Sh", PaperMatch::kShields}})
      .required();
  t.number(
      "reference_height_m", "m", "y_ref (default L_y/3, the paper's 10 of 30 d_p)",
      [](PaperDriving& d) -> std::optional<double>& { return d.reference_height; }, Range::greater_than(0));
  return t;
}

Table<Scene> time_table() {
  Table<Scene> t("time", "Time stepping.");
  t.choice<Diffusion>("diffusion", "viscous terms", [](Scene& s) -> Diffusion& { return s.fluid.diffusion; },
                      {{"crank-nicolson", Diffusion::kCrankNicolson}, {"explicit", Diffusion::kExplicit}});
  t.number(
      "cfl", "1", "convective CFL number", [](Scene& s) -> double& { return s.cfl; },
      Range::left_open(0, 1.5));
  t.number(
      "dt_s", "s",
      "fixed step (default: from the CFL number, and with explicit diffusion the viscous limit "
      "1.65 lambda^2/(12 nu)); the DEM step of a particle scene (required there)",
      [](Scene& s) -> std::optional<double>& { return s.dt; }, Range::greater_than(0));
  t.number(
      "max_dt_s", "s", "cap of the CFL step (default: 0.1 L_y^2/nu)",
      [](Scene& s) -> std::optional<double>& { return s.max_dt; }, Range::greater_than(0));
  t.number(
      "end_time_s", "s", "stop at this time (required unless max_steps is given)",
      [](Scene& s) -> std::optional<double>& { return s.end_time; }, Range::at_least(0));
  t.integer<std::int64_t>(
      "max_steps", "stop after this many steps",
      [](Scene& s) -> std::optional<std::int64_t>& { return s.max_steps; }, IntRange{0});
  return t;
}

Table<FluidOptions> solver_table() {
  Table<FluidOptions> t("solver", "FFT solvers.");
  t.choice<FftPlanning>(
      "fft_planning",
      "FFTW planning: measure is faster; its plans are stored as DIR/fftw_wisdom and reused on "
      "restart so that restarts stay bit for bit",
      [](FluidOptions& f) -> FftPlanning& { return f.fft_planning; },
      {{"estimate", FftPlanning::kEstimate}, {"measure", FftPlanning::kMeasure}});
  return t;
}

Table<Scene> initial_table() {
  Table<Scene> t("initial", "The initial flow.");
  t.choice<InitialKind>("kind", "the initial velocity field",
                        [](Scene& s) -> InitialKind& { return s.initial; },
                        {{"rest", InitialKind::kRest},
                         {"poiseuille", InitialKind::kPoiseuille},
                         {"couette", InitialKind::kCouette},
                         {"shear_wave", InitialKind::kShearWave}});
  t.number("amplitude_m_s", "m/s", "shear_wave: u = A sin(2 pi n y/L_y)",
           [](Scene& s) -> double& { return s.amplitude; });
  t.integer<int>(
      "periods", "shear_wave: n", [](Scene& s) -> int& { return s.periods; }, IntRange{1, 1 << 20});
  return t;
}

Table<Scene> output_table() {
  Table<Scene> t("output", "Outputs in DIR.");
  t.integer<int>(
      "series_every", "time-series row every N steps (and the last step)",
      [](Scene& s) -> int& { return s.series_every; }, kEvery);
  t.integer<int>(
      "snapshot_every", "snapshot every N steps (0: only the last step)",
      [](Scene& s) -> int& { return s.snapshot_every; }, kEvery);
  t.integer<int>(
      "checkpoint_every", "checkpoint every N steps (0: only at the end)",
      [](Scene& s) -> int& { return s.checkpoint_every; }, kEvery);
  t.number(
      "checkpoint_wall_s", "s", "and/or every S seconds of wall time (0: off)",
      [](Scene& s) -> double& { return s.checkpoint_wall_s; }, Range::at_least(0));
  t.integer<int>(
      "progress_every", "progress line every N steps (0: none)",
      [](Scene& s) -> int& { return s.progress_every; }, kEvery);
  {
    Key<Scene> k;
    k.name = "track", k.type = "array of integers", k.unit = "";
    k.doc =
        "particle ids whose trajectories (t, x, u, omega, F_hydro, F_contact) go to DIR/tracks.h5 every step";
    k.bound = "ids of the scene's particles";
    k.read = [](const toml::node& n, Scene& s, const Fail& fail) {
      const toml::array* a = n.as_array();
      if (!a) fail("expected an array of particle ids");
      s.track.clear();
      for (const toml::node& v : *a) s.track.push_back(Table<Scene>::read_integer(v, fail));
    };
    k.print = [](const Scene& s) -> std::optional<std::string> {
      if (s.track.empty()) return std::nullopt;
      std::string out = "[";
      for (std::size_t i = 0; i < s.track.size(); ++i) out += (i ? ", " : "") + std::to_string(s.track[i]);
      return out + "]";
    };
    k.check = [](const Scene& s, const Fail& fail) {
      for (std::int64_t id : s.track)
        if (id < 0) fail("expected particle ids >= 0, got " + std::to_string(id));
    };
    t.custom(k);
  }
  return t;
}

Table<Scene::Particles> particles_table() {
  Table<Scene::Particles> t("particles",
                            "Particles loaded from a file (a snapshot, bed or checkpoint), or given here.");
  t.string("initial", "the particles file (.h5), relative to the scene",
           [](Scene::Particles& p) -> std::optional<std::string>& { return p.initial; });
  {
    Key<Scene::Particles> k;
    k.name = "spheres", k.type = "array of [x, y, z, radius, density(, fixed)]", k.unit = "m, kg/m^3";
    k.doc = "spheres given in the scene instead of a file (ids 0, 1, ...; a 6th entry 1 makes one fixed)";
    k.bound = "radius > 0, density > 0, finite positions";
    k.read = [](const toml::node& n, Scene::Particles& p, const Fail& fail) {
      const toml::array* rows = n.as_array();
      if (!rows) fail("expected an array of [x, y, z, radius, density] arrays");
      p.spheres.clear();
      for (const toml::node& row : *rows) {
        const toml::array* a = row.as_array();
        if (!a || (a->size() != 5 && a->size() != 6))
          fail("expected an array of [x, y, z, radius, density] arrays (a 6th entry 1 for fixed)");
        std::array<double, 6> s{0, 0, 0, 0, 0, 0};
        for (std::size_t i = 0; i < a->size(); ++i)
          s[i] = Table<Scene::Particles>::read_number((*a)[i], fail);
        p.spheres.push_back(s);
      }
    };
    k.print = [](const Scene::Particles& p) -> std::optional<std::string> {
      if (p.spheres.empty()) return std::nullopt;
      std::string out = "[";
      for (std::size_t i = 0; i < p.spheres.size(); ++i) {
        const auto& s = p.spheres[i];
        out += (i ? ", [" : "[") + num(s[0]) + ", " + num(s[1]) + ", " + num(s[2]) + ", " + num(s[3]) + ", " +
               num(s[4]) + (s[5] != 0 ? ", 1" : "") + "]";
      }
      return out + "]";
    };
    k.check = [](const Scene::Particles& p, const Fail& fail) {
      for (const auto& s : p.spheres) {
        for (int i = 0; i < 3; ++i) Table<Scene::Particles>::check_number(s[i], Range::any(), fail);
        Table<Scene::Particles>::check_number(s[3], Range::greater_than(0), fail);
        Table<Scene::Particles>::check_number(s[4], Range::greater_than(0), fail);
        if (s[5] != 0 && s[5] != 1) fail("expected the 6th entry (fixed) to be 0 or 1");
      }
    };
    t.custom(k);
  }
  t.boolean("relax_overlaps", "true: push initially overlapping spheres apart (else they are refused)",
            [](Scene::Particles& p) -> bool& { return p.dem.relax_overlaps; });
  return t;
}

Table<BedOptions> bed_table() {
  Table<BedOptions> t("bed", "Generate a settled bed (bed.hpp) and write DIR/bed.h5.");
  t.integer<int>(
      "mobile", "mobile spheres", [](BedOptions& b) -> int& { return b.mobile; }, IntRange{1, 10000000});
  t.integer<int>(
      "fixed", "spheres of the rough bottom layer", [](BedOptions& b) -> int& { return b.fixed; },
      IntRange{0, 10000000});
  t.number(
      "diameter_m", "m", "d_p", [](BedOptions& b) -> double& { return b.diameter; }, Range::greater_than(0));
  t.number(
      "density_kg_m3", "kg/m^3", "rho_p", [](BedOptions& b) -> double& { return b.density; },
      Range::greater_than(0));
  t.number(
      "drag_rate_1_s", "1/s", "settling drag (generation only; 0: none)",
      [](BedOptions& b) -> double& { return b.drag_rate; }, Range::at_least(0));
  t.number(
      "kinetic_energy_j", "J", "settled below this mean kinetic energy per sphere",
      [](BedOptions& b) -> double& { return b.kinetic_energy_per_particle; }, Range::greater_than(0));
  t.number(
      "max_time_s", "s", "give up after this simulated time",
      [](BedOptions& b) -> double& { return b.max_time; }, Range::greater_than(0));
  t.integer<std::uint64_t>(
      "seed", "random seed of the start lattice", [](BedOptions& b) -> std::uint64_t& { return b.seed; },
      IntRange{0});
  return t;
}

Table<DemOptions> dem_table() {
  Table<DemOptions> t("dem", "Contact laws (dem.hpp DemOptions).");
  t.choice<NormalLaw>("normal", "normal law: adaptive collision time, or the material Hertz law from E, nu",
                      [](DemOptions& o) -> NormalLaw& { return o.normal; },
                      {{"adaptive", NormalLaw::kAdaptive}, {"hertz", NormalLaw::kMaterialHertz}});
  t.number(
      "restitution", "1", "e_dry", [](DemOptions& o) -> double& { return o.restitution; },
      Range::left_open(0, 1));
  t.number(
      "collision_time_s", "s", "T_c (adaptive law)",
      [](DemOptions& o) -> double& { return o.collision_time; }, Range::greater_than(0));
  t.number(
      "min_impact_speed_m_s", "m/s", "impact-speed floor of dry contacts",
      [](DemOptions& o) -> double& { return o.min_impact_speed; }, Range::greater_than(0));
  t.number(
      "overlap_fraction", "1", "k_n floor: the submerged weight overlaps at most this x R",
      [](DemOptions& o) -> double& { return o.overlap_fraction; }, Range::greater_than(0));
  t.number(
      "youngs_modulus_pa", "Pa", "E (Hertz law)", [](DemOptions& o) -> double& { return o.youngs_modulus; },
      Range::greater_than(0));
  t.number(
      "poisson_ratio", "1", "nu_P (Hertz law and k_t)",
      [](DemOptions& o) -> double& { return o.poisson_ratio; }, Range::open(-1, 0.5));
  {
    Key<DemOptions> k;  // tangential on/off and mu_f share DemOptions::friction (absent: no tangential law)
    k.name = "tangential", k.type = "boolean", k.doc = "false: no tangential law", k.bound = "true or false";
    k.read = [](const toml::node& n, DemOptions& o, const Fail& fail) {
      if (!n.is_boolean()) fail("expected true or false");
      if (!n.as_boolean()->get()) o.friction.reset();
    };
    k.print = [](const DemOptions& o) { return std::optional<std::string>(o.friction ? "true" : "false"); };
    k.check = [](const DemOptions&, const Fail&) {};
    Key<DemOptions> f;
    f.name = "friction", f.type = "number", f.unit = "1", f.doc = "mu_f, the Coulomb coefficient";
    f.bound = Range::at_least(0).describe();
    f.read = [](const toml::node& n, DemOptions& o, const Fail& fail) {
      const double v = Table<DemOptions>::read_number(n, fail);
      if (o.friction) o.friction = v;  // read after `tangential`: kept off when that is false
    };
    f.print = [](const DemOptions& o) { return std::optional<std::string>(num(o.friction.value_or(0.15))); };
    f.check = [](const DemOptions& o, const Fail& fail) {
      if (o.friction) Table<DemOptions>::check_number(*o.friction, Range::at_least(0), fail);
    };
    Key<DemOptions> st;
    st.name = "static_friction", st.type = "number", st.unit = "1";
    st.doc = "mu_s while a contact sticks (PARTIES' sticking coefficient: 0.8 there); absent: friction";
    st.bound = Range::at_least(0).describe();
    st.read = [](const toml::node& n, DemOptions& o, const Fail& fail) {
      o.static_friction = Table<DemOptions>::read_number(n, fail);
    };
    st.print = [](const DemOptions& o) -> std::optional<std::string> {
      if (!o.static_friction || !o.friction) return std::nullopt;
      return num(*o.static_friction);
    };
    st.check = [](const DemOptions& o, const Fail& fail) {
      if (o.static_friction) Table<DemOptions>::check_number(*o.static_friction, Range::at_least(0), fail);
    };
    t.custom(k).custom(f).custom(st);
  }
  t.choice<TangentialStiffness>(
      "tangential_stiffness",
      "k_t = kappa m_eff pi^2/T^2 with T the normal spring's duration (shorter than T_c where the k_n floor "
      "binds), or T = T_c always (adaptive law only; the rule before 2026-12-24, and of a checkpoint without "
      "this key)",
      [](DemOptions& o) -> TangentialStiffness& { return o.tangential_stiffness; },
      {{"contact-duration", TangentialStiffness::kContactDuration},
       {"collision-time", TangentialStiffness::kCollisionTime}});
  t.number(
      "rolling_friction", "1",
      "mu_r: rolling resistance, a torque mu_r R_eff F_n against the relative rolling (absent: none)",
      [](DemOptions& o) -> std::optional<double>& { return o.rolling_friction; }, Range::at_least(0));
  {
    Key<DemOptions> k;  // 0 (the default) leaves lubrication out of the pair kernel
    k.name = "lubrication_viscosity_pa_s", k.type = "number", k.unit = "Pa s";
    k.doc = "> 0: lubrication on, for gaps in (0, lubrication_range_m]";
    k.bound = Range::at_least(0).describe();
    k.read = [](const toml::node& n, DemOptions& o, const Fail& fail) {
      const double v = Table<DemOptions>::read_number(n, fail);
      Table<DemOptions>::check_number(v, Range::at_least(0), fail);
      if (v > 0)
        o.lubrication_viscosity = v;
      else
        o.lubrication_viscosity.reset();
    };
    k.print = [](const DemOptions& o) {
      return std::optional<std::string>(num(o.lubrication_viscosity.value_or(0.0)));
    };
    k.check = [](const DemOptions& o, const Fail& fail) {
      if (o.lubrication_viscosity)
        Table<DemOptions>::check_number(*o.lubrication_viscosity, Range::greater_than(0), fail);
    };
    t.custom(k);
  }
  t.number(
      "lubrication_range_m", "m", "largest gap with lubrication",
      [](DemOptions& o) -> double& { return o.lubrication_range; }, Range::at_least(0));
  t.number(
      "min_gap_fraction", "1", "zeta_min / R", [](DemOptions& o) -> double& { return o.min_gap_fraction; },
      Range::greater_than(0));
  t.choice<bool>(
      "lubrication_model",
      "the film: the paper's Cox-Brenner force below the range, or that minus its value at the range "
      "(Breugem 2010: rises from 0 there)",
      [](DemOptions& o) -> bool& { return o.lubrication_subtract_range; },
      {{"cox-brenner", false}, {"subtract-range", true}});
  t.number(
      "skin_m", "m", "Verlet skin (0: 0.1 R_max)", [](DemOptions& o) -> double& { return o.skin; },
      Range::at_least(0));
  t.custom(vec3_key<DemOptions>("gravity_m_s2", "m/s^2", "gravity",
                                [](DemOptions& o) -> Vec3& { return o.gravity; }));
  t.number(
      "fluid_density_kg_m3", "kg/m^3", "buoyancy of a dry scene (0: none)",
      [](DemOptions& o) -> double& { return o.fluid_density; }, Range::at_least(0));
  t.choice<int>("split_axis", "MPI slabs along z (the fluid's slabs) or x (dry scenes)",
                [](DemOptions& o) -> int& { return o.split_axis; }, {{"z", 2}, {"x", 0}});
  return t;
}

Table<Scene::Ibm> ibm_table() {
  Table<Scene::Ibm> t(
      "ibm",
      "Immersed boundaries coupling particles and fluid (coupling.hpp; a scene with [fluid] and "
      "[particles] has them with these defaults).");
  t.integer<int>(
      "forcing_iterations", "direct forcings per RK stage (1: Uhlmann 2005)",
      [](Scene::Ibm& b) -> int& { return b.ibm.forcing_iterations; }, IntRange{1, 10});
  t.number(
      "retraction_cells", "1", "markers retracted into the sphere by this x lambda (Breugem 2012: 0.3)",
      [](Scene::Ibm& b) -> double& { return b.ibm.retraction; }, Range::right_open(0, 1));
  t.integer<int>(
      "substeps",
      "DEM sub-steps per fluid step (15: 8, 2, 5 over the stages; more where lubrication needs them)",
      [](Scene::Ibm& b) -> int& { return b.coupling.substeps; }, IntRange{1, 100000});
  t.number(
      "exclusion_gap_cells", "1", "markers are left out between surfaces closer than this x lambda",
      [](Scene::Ibm& b) -> double& { return b.coupling.exclusion_gap_cells; }, Range::at_least(0));
  t.number(
      "virtual_mass", "1", "C_v: stabilises light and near-neutral spheres (Schwarz et al. 2015; 0: off)",
      [](Scene::Ibm& b) -> double& { return b.virtual_mass; }, Range::right_open(0, 1));
  t.boolean("dry_collisions",
            "true: no hydrodynamic force on a sphere while a contact that started above St_crit lasts "
            "(PARTIES' DRY_COLLISION; coupling.hpp)",
            [](Scene::Ibm& b) -> bool& { return b.coupling.dry_collisions; });
  t.boolean("wall_exclusion",
            "true: a sphere closer than exclusion_gap_cells to a wall leaves out its markers within 1.5 "
            "lambda of it (PARTIES' LAG_MARKER_FLAG; coupling.hpp)",
            [](Scene::Ibm& b) -> bool& { return b.coupling.wall_exclusion; });
  t.number(
      "collision_steps", "1", "N_c: the collision time T_c = N_c dt of the step taken",
      [](Scene::Ibm& b) -> double& { return b.collision_steps; }, Range::greater_than(0));
  return t;
}

// A target present exactly when the scene has a fluid.
template <class Sub>
Document<Scene>::Target<Sub> with_fluid(Sub Scene::*member) {
  return [member](Scene& s, bool create) -> Sub* {
    if (create) s.has_fluid = true;
    return s.has_fluid ? &(s.*member) : nullptr;
  };
}

Scene::Particles* particles_of(Scene& s, bool create) {
  if (create && !s.particles) s.particles.emplace();
  return s.particles ? &*s.particles : nullptr;
}

void scene_rules(const Scene& sc, const Fail& fail) {
  const Domain& d = sc.domain;
  const bool fluid = sc.has_fluid || !sc.particles;  // a scene without particles is a flow
  const double nu = sc.fluid.viscosity / sc.fluid.density;
  for (int a = 0; a < 3; ++a)  // what derives from the lengths (max_dt, the DEM box) must stay finite
    if (!(d.length(a) <= 1e6))
      fail.at("domain.spacing_m", "expected a domain of at most 1e6 m per axis, got " +
                                      base::config::toml_number(d.length(a)) + " m along " + "xyz"[a]);
  if (!sc.max_dt && !(std::isfinite(0.1 * d.length(1) * d.length(1) / nu)))
    fail.at("time.max_dt_s", "required here: the default 0.1 L_y^2/nu is not finite");
  if (sc.fluid.flow_rate && !sc.domain.wall(1)) fail.at("driving.flow_rate_m2_s", "needs walls in y");
  if (sc.dt && sc.fluid.diffusion == Diffusion::kExplicit && fluid) {
    const double limit = viscous_step_limit(sc.domain.spacing, nu);
    if (*sc.dt > limit) {
      std::ostringstream s;
      s << "dt = " << *sc.dt << " s exceeds the explicit viscous limit 1.65 lambda^2/(12 nu) = " << limit
        << " s; use diffusion = \"crank-nicolson\" or a smaller step";
      fail.at("time.dt_s", s.str());
    }
  }
  const bool bed_scene = sc.particles && sc.particles->bed;
  if (!sc.end_time && !sc.max_steps && !bed_scene) fail.at("time.end_time_s", "required (or time.max_steps)");
  if ((sc.initial == InitialKind::kPoiseuille || sc.initial == InitialKind::kCouette) && !sc.domain.wall(1))
    fail.at("initial.kind", "poiseuille and couette need walls in y");
  if (sc.initial == InitialKind::kShearWave && sc.domain.wall(1))
    fail.at("initial.kind", "shear_wave needs a periodic y");
  if (sc.ibm && !sc.coupled()) fail.at("ibm", "immersed boundaries need [fluid] and [particles]");
  if (const auto& pr = sc.paper_run) {
    if (!fluid) fail.at("paper_run", "drives a fluid: add [fluid]");
    if (sc.fluid.body_force != 0 || sc.fluid.flow_rate)
      fail.at("paper_run", "gives the body force: remove [driving]");
    if (pr->match == PaperMatch::kShields && !sc.particles)
      fail.at("paper_run.match", "\"Sh\" needs particles (their submerged weight d_p); use \"Re\"");
    if (pr->reference_height && !(*pr->reference_height < d.length(1)))
      fail.at("paper_run.reference_height_m", "expected a height below L_y = " + num(d.length(1)) + " m");
    if (sc.initial == InitialKind::kPoiseuille)
      fail.at("initial.kind", "a poiseuille start would fill the bed: start a [paper_run] from rest");
  }
  if (!sc.track.empty() && !sc.particles) fail.at("output.track", "tracks need particles");
  if (!sc.particles) return;
  const Scene::Particles& p = *sc.particles;
  if (!p.initial && p.spheres.empty() && !p.bed)
    fail.at("dem", "contact laws need particles: add [particles] initial = ... (or spheres = ...) or [bed]");
  if ((p.initial || !p.spheres.empty()) && p.bed)
    fail.at("bed", "give [particles] (initial or spheres) or [bed], not both");
  if (p.initial && !p.spheres.empty())
    fail.at("particles.spheres", "give particles.initial or particles.spheres, not both");
  if (sc.has_fluid) {
    if (p.bed) fail.at("bed", "bed generation is dry: remove [fluid] (then load the bed into a fluid scene)");
    const DemOptions defaults;
    if (p.dem.fluid_density != defaults.fluid_density)
      fail.at("dem.fluid_density_kg_m3", "comes from fluid.density_kg_m3 in a scene with a fluid: remove it");
    if (p.dem.lubrication_viscosity)
      fail.at("dem.lubrication_viscosity_pa_s",
              "comes from fluid.viscosity_pa_s in a scene with a fluid: remove it");
    if (p.dem.collision_time != defaults.collision_time)
      fail.at("dem.collision_time_s", "follows the step in a scene with a fluid: set ibm.collision_steps");
  }
  // The DEM has walls in y only. In a fluid, x and z may be walls too: the fluid and the immersed boundaries
  // see them, the DEM does not, and the run stops if a sphere comes within 2 lambda of one (model.cpp).
  if (d.boundary[1] != Boundary::kWall ||
      (!sc.has_fluid && (d.boundary[0] != Boundary::kPeriodic || d.boundary[2] != Boundary::kPeriodic)))
    fail.at("domain.boundaries", sc.has_fluid
                                     ? "particles in a fluid need walls in y"
                                     : "dry particle scenes need [\"periodic\", \"wall\", \"periodic\"]");
  if (!sc.dt && !sc.has_fluid) fail.at("time.dt_s", "required for a particle scene: the DEM step [s]");
}

const Document<Scene>& scene_document() {
  static const Document<Scene> doc = [] {
    Document<Scene> d("scene");
    d.table(top_table(), Document<Scene>::root(), Presence::kOptional);
    d.table(domain_table(), Document<Scene>::member(&Scene::domain), Presence::kRequired);
    d.table(walls_table(), Document<Scene>::member(&Scene::domain));
    d.table(fluid_table(), with_fluid(&Scene::fluid));
    d.table(driving_table(), with_fluid(&Scene::fluid));
    d.table(paper_run_table(), Document<Scene>::optional_member(&Scene::paper_run));
    d.table(time_table(), Document<Scene>::root());
    d.table(solver_table(), Document<Scene>::member(&Scene::fluid));
    d.table(initial_table(), Document<Scene>::root());
    d.table(output_table(), Document<Scene>::root());
    d.table(particles_table(), Document<Scene>::Target<Scene::Particles>([](Scene& s, bool create) {
              Scene::Particles* p = particles_of(s, create);
              return p && (create || p->initial || !p->spheres.empty()) ? p : nullptr;
            }));
    d.table(bed_table(), Document<Scene>::Target<BedOptions>([](Scene& s, bool create) -> BedOptions* {
              Scene::Particles* p = particles_of(s, create);
              if (!p) return nullptr;
              if (create && !p->bed) p->bed.emplace();
              return p->bed ? &*p->bed : nullptr;
            }));
    d.table(dem_table(), Document<Scene>::Target<DemOptions>([](Scene& s, bool create) -> DemOptions* {
              Scene::Particles* p = particles_of(s, create);
              return p ? &p->dem : nullptr;
            }));
    d.table(ibm_table(), Document<Scene>::Target<Scene::Ibm>([](Scene& s, bool create) -> Scene::Ibm* {
              if (create && !s.ibm) s.ibm.emplace();
              return s.ibm ? &*s.ibm : nullptr;
            }));
    d.rule(scene_rules);
    return d;
  }();
  return doc;
}

// What follows from the keys: the derived defaults, the DEM's box and the bed's step.
void resolve(Scene& sc) {
  const double nu = sc.fluid.viscosity / sc.fluid.density;
  if (!sc.max_dt) sc.max_dt = 0.1 * std::pow(sc.domain.length(1), 2) / nu;
  if (sc.particles) {
    DemOptions& o = sc.particles->dem;
    o.length_x = sc.domain.length(0), o.height = sc.domain.length(1), o.length_z = sc.domain.length(2);
    if (sc.particles->bed) sc.particles->bed->dt = *sc.dt;
  }
}

}  // namespace

const PaperRunRow& paper_run_row(PaperRun run) {
  // tab:bed_runs as printed, but the Sh of Re17 and Re33 swapped back (Re and Sh both scale with F).
  static const PaperRunRow rows[] = {{"Re67", 66.7, 11.1, 1.0, 0.0, 10.0, 0.0, 0.0},
                                     {"Re17", 16.7, 2.77, 0.25, 10.0, 47.2, 16.0, 47.2},
                                     {"Re33", 33.3, 5.53, 0.5, 10.0, 58.8, 44.0, 52.15},
                                     {"Re8", 8.33, 1.38, 0.125, 47.2, 92.05, 77.0, 92.05}};
  return rows[static_cast<int>(run)];
}

PaperDrivingFigures paper_driving(const Scene& scene, std::optional<double> particle_density,
                                  std::optional<double> particle_diameter, double gravity) {
  const PaperDriving& pr = scene.paper_run.value();
  const double rho = scene.fluid.density, eta = scene.fluid.viscosity;
  const double y = pr.reference_height.value_or(scene.domain.length(1) / 3);
  const PaperRunRow& base = paper_run_row(PaperRun::kRe67);
  const bool weight = particle_density && particle_diameter;
  const double submerged = weight ? (*particle_density - rho) * std::abs(gravity) * *particle_diameter
                                  : std::numeric_limits<double>::quiet_NaN();
  if (pr.match == PaperMatch::kShields && !(submerged > 0))
    throw SceneError(scene.source, "paper_run.match",
                     "\"Sh\" needs one density above the fluid's and one diameter of the mobile spheres, "
                     "and gravity");
  // Re67's force under the match; every run is a fraction of it (x1, 1/4, 1/2, 1/8, as the paper states:
  // the printed Re and Sh of the other rows are these fractions rounded to three figures).
  const double f_base = pr.match == PaperMatch::kReynolds ? 12 * eta * eta * base.reynolds / (rho * y * y * y)
                                                          : 2 * base.shields * submerged / y;
  PaperDrivingFigures f;
  f.y_ref = y;
  f.body_force = paper_run_row(pr.run).forcing_fraction * f_base;
  f.u_ref = f.body_force * y * y / (12 * eta);
  f.reynolds = rho * f.u_ref * y / eta;
  f.shields = f.body_force * y / 2 / submerged;
  f.t_base = y / (1.5 * f_base * y * y / (12 * eta));
  return f;
}

ParticleSet scene_spheres(const Scene::Particles& particles) {
  ParticleSet p;
  for (std::size_t i = 0; i < particles.spheres.size(); ++i) {
    const auto& s = particles.spheres[i];
    p.add(static_cast<std::int64_t>(i), {s[0], s[1], s[2]}, s[3], s[4], s[5] != 0);
  }
  return p;
}

DemOptions dem_options(const Scene& scene, double dt) {
  DemOptions o = scene.particles ? scene.particles->dem : DemOptions{};
  if (!scene.coupled()) return o;
  o.fluid_density = scene.fluid.density;
  o.lubrication_viscosity = scene.fluid.viscosity;
  o.virtual_mass = scene.ibm->virtual_mass;
  if (o.lubrication_range == 0) o.lubrication_range = 2 * scene.domain.spacing;
  o.collision_time = scene.ibm->collision_steps * dt;
  return o;
}

void validate(const Domain& domain, const std::string& source) {
  static const Table<Domain> domain_keys = domain_table(), wall_keys = walls_table();
  base::config::validate_table(domain_keys, domain, source);
  base::config::validate_table(wall_keys, domain, source);
}

void validate(const FluidOptions& fluid, const std::string& source) {
  static const Table<FluidOptions> fluid_keys = fluid_table(), driving_keys = driving_table();
  base::config::validate_table(fluid_keys, fluid, source);
  base::config::validate_table(driving_keys, fluid, source);
}

void validate(const DemOptions& dem, const std::string& source) {
  static const Table<DemOptions> keys = dem_table();
  base::config::validate_table(keys, dem, source);
  for (const double L : {dem.length_x, dem.height, dem.length_z})
    if (!(L > 0) || !std::isfinite(L))
      throw base::InputError(source, "domain", "expected box lengths > 0 [m]");
  if (!(dem.st_crit > 0)) throw base::InputError(source, "dem.st_crit", "expected a number > 0");
}

void validate(const BedOptions& bed, const std::string& source) {
  static const Table<BedOptions> keys = bed_table();
  base::config::validate_table(keys, bed, source);
}

Scene parse_scene(const std::string& text, const std::string& source) {
  Scene start;
  start.has_fluid = false;  // [fluid] builds the fluid; a scene without particles needs no [fluid] table
  Scene sc = scene_document().parse(text, source, start);
  if (!sc.particles) sc.has_fluid = true;         // a fluid scene with the default fluid
  if (sc.coupled() && !sc.ibm) sc.ibm.emplace();  // particles in a fluid: the coupling's defaults
  sc.source = source;
  resolve(sc);
  return sc;
}

void validate(const Scene& scene, const std::string& source) {
  scene_document().validate(scene, source);
}

std::string to_toml(const Scene& s) {
  return scene_document().to_toml(s);
}

std::string scene_changes(const Scene& before, const Scene& after) {
  // What may change at a restart: the name, the stop conditions, the step control and the outputs.
  Scene a = before, b = after;
  for (Scene* s : {&a, &b}) {
    s->name = after.name;
    s->end_time = after.end_time, s->max_steps = after.max_steps;
    s->cfl = after.cfl, s->dt = after.dt, s->max_dt = after.max_dt;
    s->series_every = after.series_every, s->snapshot_every = after.snapshot_every;
    s->checkpoint_every = after.checkpoint_every, s->checkpoint_wall_s = after.checkpoint_wall_s;
    s->progress_every = after.progress_every;
    s->track = after.track;
    s->fluid.fft_planning = after.fluid.fft_planning;
    if (s->particles && after.particles) s->particles->initial = after.particles->initial;
  }
  std::istringstream ta(to_toml(a)), tb(to_toml(b));
  std::string la, lb, table;
  while (true) {
    const bool ga = static_cast<bool>(std::getline(ta, la)), gb = static_cast<bool>(std::getline(tb, lb));
    if (!ga && !gb) return "";
    if (ga && !la.empty() && la.front() == '[') table = la.substr(1, la.size() - 2);
    if (ga != gb || la != lb) {
      const std::string line = ga ? la : lb;
      const auto eq = line.find(" = ");
      const std::string key = eq == std::string::npos ? line : line.substr(0, eq);
      auto value = [](const std::string& l) {
        const auto e = l.find(" = ");
        return e == std::string::npos ? std::string("(absent)") : l.substr(e + 3);
      };
      return (table.empty() ? "" : table + ".") + key + " = " + (ga ? value(la) : "(absent)") +
             " in the checkpoint, " + (gb ? value(lb) : "(absent)") + " now";
    }
  }
}

std::string restart_refusal(const std::string& stored_scene, const Scene& now,
                            const std::string& checkpoint) {
  Scene stored = parse_scene(stored_scene, checkpoint + " (its scene)");
  // A checkpoint written before `[dem] tangential_stiffness` existed ran the old rule: read its absence as
  // that, so that a restart into the new default is a change it must accept.
  if (stored.particles && stored.particles->dem.friction &&
      stored_scene.find("tangential_stiffness") == std::string::npos)
    stored.particles->dem.tangential_stiffness = TangentialStiffness::kCollisionTime;
  const std::string change = scene_changes(stored, now);
  if (change.empty()) return "";
  return "the scene changed the physics since the checkpoint (" + change +
         "); pass --accept-scene-changes to continue with the new scene";
}

std::string scene_reference() {
  return "# Scene keys of run-dns\n\nGenerated by `run-dns --scene-reference` from the schema tables of "
         "dns/src/scene.cpp (the same tables parse, validate and print scenes); do not edit by hand.\n\n" +
         scene_document().reference();
}

}  // namespace rheobed::dns
