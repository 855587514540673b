#include "rheobed/dns/scene.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <vector>

namespace rheobed::dns {
namespace {

// The keys each table accepts.
const std::map<std::string, std::set<std::string>>& known_keys() {
  static const std::map<std::string, std::set<std::string>> keys = {
      {"",
       {"name", "domain", "walls", "fluid", "driving", "time", "solver", "initial", "output", "particles",
        "dem", "bed"}},
      {"particles", {"initial", "relax_overlaps"}},
      {"bed",
       {"mobile", "fixed", "diameter_m", "density_kg_m3", "drag_rate_1_s", "kinetic_energy_j", "max_time_s",
        "seed"}},
      {"dem",
       {"normal", "restitution", "collision_time_s", "min_impact_speed_m_s", "overlap_fraction",
        "youngs_modulus_pa", "poisson_ratio", "tangential", "friction", "lubrication_viscosity_pa_s",
        "lubrication_range_m", "min_gap_fraction", "skin_m", "gravity_m_s2", "fluid_density_kg_m3",
        "split_axis"}},
      {"solver", {"fft_planning"}},
      {"domain", {"cells", "spacing_m", "boundaries"}},
      {"walls", {"lower_velocity_m_s", "upper_velocity_m_s"}},
      {"fluid", {"density_kg_m3", "viscosity_pa_s"}},
      {"driving", {"body_force_n_m3", "flow_rate_m2_s"}},
      {"time", {"diffusion", "cfl", "dt_s", "max_dt_s", "end_time_s", "max_steps"}},
      {"initial", {"kind", "amplitude_m_s", "periods"}},
      {"output",
       {"series_every", "snapshot_every", "checkpoint_every", "checkpoint_wall_s", "progress_every"}},
  };
  return keys;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

class Reader {
 public:
  Reader(const toml::table& root, std::string source) : root_(root), source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw SceneError(source_ + ": key '" + key + "': " + what);
  }

  void check_unknown() const {
    check_table(root_, "");
    for (const auto& [k, v] : root_)
      if (v.is_table()) check_table(*v.as_table(), std::string(k.str()));
  }

  const toml::node* node(const std::string& table, const std::string& key) const {
    const toml::table* t = table.empty() ? &root_ : root_[table].as_table();
    if (!t) return nullptr;
    return t->get(key);
  }

  template <typename T>
  std::optional<T> get(const std::string& table, const std::string& key) const {
    const toml::node* n = node(table, key);
    if (!n) return std::nullopt;
    const std::string full = table.empty() ? key : table + "." + key;
    if constexpr (std::is_same_v<T, double>) {
      if (auto v = n->value<double>()) return *v;  // integers convert too
      fail(full, "expected a number");
    } else if constexpr (std::is_same_v<T, std::int64_t>) {
      if (n->is_integer()) return n->as_integer()->get();
      fail(full, "expected an integer");
    } else if constexpr (std::is_same_v<T, bool>) {
      if (n->is_boolean()) return n->as_boolean()->get();
      fail(full, "expected true or false");
    } else {
      if (n->is_string()) return n->as_string()->get();
      fail(full, "expected a string");
    }
  }

  template <typename T>
  std::optional<std::array<T, 3>> get3(const std::string& table, const std::string& key) const {
    const toml::node* n = node(table, key);
    if (!n) return std::nullopt;
    const std::string full = table + "." + key;
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) fail(full, "expected an array of 3 values");
    std::array<T, 3> out{};
    for (std::size_t i = 0; i < 3; ++i) {
      if constexpr (std::is_same_v<T, std::string>) {
        if (!(*a)[i].is_string()) fail(full, "expected 3 strings");
        out[i] = (*a)[i].as_string()->get();
      } else if constexpr (std::is_same_v<T, std::int64_t>) {
        if (!(*a)[i].is_integer()) fail(full, "expected 3 integers");
        out[i] = (*a)[i].as_integer()->get();
      } else {
        const auto v = (*a)[i].value<double>();
        if (!v) fail(full, "expected 3 numbers");
        out[i] = *v;
      }
    }
    return out;
  }

 private:
  void check_table(const toml::table& t, const std::string& name) const {
    const auto it = known_keys().find(name);
    if (it == known_keys().end()) {
      std::string hint;
      fail(name, "unknown table" + suggestion(name, known_keys().at("")));
    }
    for (const auto& [k, v] : t) {
      const std::string key(k.str());
      if (!it->second.count(key))
        fail(name.empty() ? key : name + "." + key, "unknown key" + suggestion(key, it->second));
      if (name.empty() && key != "name" && !v.is_table()) fail(key, "expected a table [" + key + "]");
    }
  }

  static std::string suggestion(const std::string& key, const std::set<std::string>& candidates) {
    std::string best;
    std::size_t best_d = 1000;
    for (const auto& c : candidates) {
      const std::size_t d = edit_distance(key, c);
      if (d < best_d) {
        best_d = d;
        best = c;
      }
    }
    if (best_d <= std::max<std::size_t>(2, key.size() / 3)) return " (did you mean '" + best + "'?)";
    std::string all;
    for (const auto& c : candidates) all += (all.empty() ? "" : ", ") + c;
    return " (expected one of: " + all + ")";
  }

  const toml::table& root_;
  std::string source_;
};

Boundary parse_boundary(const Reader& r, const std::string& s) {
  if (s == "periodic") return Boundary::kPeriodic;
  if (s == "wall") return Boundary::kWall;
  r.fail("domain.boundaries", "expected \"periodic\" or \"wall\", got \"" + s + "\"");
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  std::string t = s.str();
  if (t.find_first_of(".eEn") == std::string::npos) t += ".0";  // keep TOML floats floats
  return t;
}

void parse_particles(const Reader& r, const toml::table& root, Scene& sc) {
  const bool has_particles = root.contains("particles"), has_bed = root.contains("bed");
  if (!has_particles && !has_bed) {
    if (root.contains("dem"))
      r.fail("dem", "contact laws need particles: add [particles] initial = ... or [bed]");
    return;
  }
  if (has_particles && has_bed) r.fail("bed", "give [particles] initial = ... or [bed], not both");
  sc.has_fluid = root.contains("fluid");
  if (sc.has_fluid)
    r.fail("fluid",
           "particles in a fluid need the IBM coupling, not built yet: remove [fluid] for a dry scene");
  const Domain& d = sc.domain;
  if (d.boundary[0] != Boundary::kPeriodic || d.boundary[1] != Boundary::kWall ||
      d.boundary[2] != Boundary::kPeriodic)
    r.fail("domain.boundaries", "particle scenes need [\"periodic\", \"wall\", \"periodic\"]");
  if (!sc.dt) r.fail("time.dt_s", "required for a particle scene: the DEM step [s]");
  Scene::Particles p;
  DemOptions& o = p.dem;
  o.length_x = d.length(0), o.height = d.length(1), o.length_z = d.length(2);
  auto num = [&](const char* key, double& out, double lo, bool inclusive, const char* what) {
    if (auto v = r.get<double>("dem", key)) {
      if (!(inclusive ? *v >= lo : *v > lo) || !std::isfinite(*v)) r.fail(std::string("dem.") + key, what);
      out = *v;
    }
  };
  if (auto v = r.get<std::string>("dem", "normal")) {
    if (*v == "adaptive")
      o.normal = NormalLaw::kAdaptive;
    else if (*v == "hertz")
      o.normal = NormalLaw::kMaterialHertz;
    else
      r.fail("dem.normal", "expected \"adaptive\" or \"hertz\", got \"" + *v + "\"");
  }
  num("restitution", o.restitution, 0, false, "expected 0 < e <= 1");
  if (o.restitution > 1) r.fail("dem.restitution", "expected 0 < e <= 1");
  num("collision_time_s", o.collision_time, 0, false, "expected a time > 0");
  num("min_impact_speed_m_s", o.min_impact_speed, 0, false, "expected a speed > 0");
  num("overlap_fraction", o.overlap_fraction, 0, false, "expected a number > 0");
  num("youngs_modulus_pa", o.youngs_modulus, 0, false, "expected a modulus > 0");
  num("poisson_ratio", o.poisson_ratio, -1, false, "expected -1 < nu < 0.5");
  if (o.poisson_ratio >= 0.5) r.fail("dem.poisson_ratio", "expected -1 < nu < 0.5");
  double friction = *o.friction;
  num("friction", friction, 0, true, "expected mu_f >= 0");
  o.friction = friction;
  if (auto v = r.get<bool>("dem", "tangential"); v && !*v) o.friction.reset();
  double eta = 0;
  num("lubrication_viscosity_pa_s", eta, 0, true, "expected a viscosity >= 0");
  if (eta > 0) o.lubrication_viscosity = eta;
  num("lubrication_range_m", o.lubrication_range, 0, true, "expected a length >= 0");
  num("min_gap_fraction", o.min_gap_fraction, 0, false, "expected a number > 0");
  num("skin_m", o.skin, 0, true, "expected a length >= 0");
  if (auto v = r.get<std::string>("dem", "split_axis")) {
    if (*v == "z")
      o.split_axis = 2;
    else if (*v == "x")
      o.split_axis = 0;
    else
      r.fail("dem.split_axis", "expected \"z\" (the fluid's slabs) or \"x\"");
  }
  num("fluid_density_kg_m3", o.fluid_density, 0, true, "expected a density >= 0");
  if (auto g = r.get3<double>("dem", "gravity_m_s2")) o.gravity = {(*g)[0], (*g)[1], (*g)[2]};
  if (has_particles) {
    const auto f = r.get<std::string>("particles", "initial");
    if (!f || f->empty())
      r.fail("particles.initial", "required: the particles file (a snapshot or bed, .h5)");
    p.initial = *f;
    if (auto v = r.get<bool>("particles", "relax_overlaps")) o.relax_overlaps = *v;
  } else {
    BedOptions b;
    auto count = [&](const char* key, int& out, int lo) {
      if (auto v = r.get<std::int64_t>("bed", key)) {
        if (*v < lo || *v > 10000000)
          r.fail(std::string("bed.") + key, "expected an integer >= " + std::to_string(lo));
        out = static_cast<int>(*v);
      }
    };
    count("mobile", b.mobile, 1);
    count("fixed", b.fixed, 0);
    auto pos = [&](const char* key, double& out, bool zero_ok) {
      if (auto v = r.get<double>("bed", key)) {
        if (!(zero_ok ? *v >= 0 : *v > 0))
          r.fail(std::string("bed.") + key, zero_ok ? "expected >= 0" : "expected > 0");
        out = *v;
      }
    };
    pos("diameter_m", b.diameter, false);
    pos("density_kg_m3", b.density, false);
    pos("drag_rate_1_s", b.drag_rate, true);
    pos("kinetic_energy_j", b.kinetic_energy_per_particle, false);
    pos("max_time_s", b.max_time, false);
    if (auto v = r.get<std::int64_t>("bed", "seed")) b.seed = static_cast<std::uint64_t>(*v);
    b.dt = *sc.dt;
    p.bed = b;
  }
  sc.particles = p;
}

}  // namespace

Scene parse_scene(const std::string& text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << source << ": TOML syntax error at line " << e.source().begin.line << ": " << e.description();
    throw SceneError(s.str());
  }
  const Reader r(root, source);
  r.check_unknown();
  Scene sc;
  if (auto v = r.get<std::string>("", "name")) sc.name = *v;

  const auto cells = r.get3<std::int64_t>("domain", "cells");
  if (!cells) r.fail("domain.cells", "required: cells per axis, e.g. [16, 32, 8]");
  for (int a = 0; a < 3; ++a) {
    if ((*cells)[a] < 1 || (*cells)[a] > 1 << 20) r.fail("domain.cells", "expected >= 1 cell on every axis");
    sc.domain.cells[a] = static_cast<int>((*cells)[a]);
  }
  const auto spacing = r.get<double>("domain", "spacing_m");
  if (!spacing) r.fail("domain.spacing_m", "required: the cubic cell size [m]");
  if (!(*spacing > 0) || !std::isfinite(*spacing)) r.fail("domain.spacing_m", "expected a number > 0");
  sc.domain.spacing = *spacing;
  if (auto b = r.get3<std::string>("domain", "boundaries"))
    for (int a = 0; a < 3; ++a) sc.domain.boundary[a] = parse_boundary(r, (*b)[a]);
  for (int a = 0; a < 3; ++a)
    if (sc.domain.wall(a) && sc.domain.cells[a] < 2) r.fail("domain.cells", "a wall axis needs >= 2 cells");
  for (const char* side : {"lower_velocity_m_s", "upper_velocity_m_s"}) {
    if (auto v = r.get3<double>("walls", side)) {
      if ((*v)[1] != 0.0) r.fail(std::string("walls.") + side, "the wall-normal (y) component must be 0");
      if (!sc.domain.wall(1))
        r.fail(std::string("walls.") + side, "moving walls need domain.boundaries[1] = \"wall\"");
      (std::string(side) == "lower_velocity_m_s" ? sc.domain.lower_wall_velocity
                                                 : sc.domain.upper_wall_velocity) = *v;
    }
  }

  if (auto v = r.get<double>("fluid", "density_kg_m3")) sc.fluid.density = *v;
  if (auto v = r.get<double>("fluid", "viscosity_pa_s")) sc.fluid.viscosity = *v;
  if (!(sc.fluid.density > 0) || !std::isfinite(sc.fluid.density))
    r.fail("fluid.density_kg_m3", "expected a number > 0");
  if (!(sc.fluid.viscosity > 0) || !std::isfinite(sc.fluid.viscosity))
    r.fail("fluid.viscosity_pa_s", "expected a number > 0 (a viscosity is positive)");

  const auto force = r.get<double>("driving", "body_force_n_m3");
  const auto flux = r.get<double>("driving", "flow_rate_m2_s");
  if (force && flux) r.fail("driving", "give body_force_n_m3 or flow_rate_m2_s, not both");
  if (force) sc.fluid.body_force = *force;
  if (flux) {
    if (!sc.domain.wall(1)) r.fail("driving.flow_rate_m2_s", "needs walls in y");
    sc.fluid.flow_rate = *flux;
  }

  if (auto v = r.get<std::string>("time", "diffusion")) {
    if (*v == "crank-nicolson")
      sc.fluid.diffusion = Diffusion::kCrankNicolson;
    else if (*v == "explicit")
      sc.fluid.diffusion = Diffusion::kExplicit;
    else
      r.fail("time.diffusion", "expected \"crank-nicolson\" or \"explicit\", got \"" + *v + "\"");
  }
  if (auto v = r.get<double>("time", "cfl")) sc.cfl = *v;
  if (!(sc.cfl > 0 && sc.cfl <= 1.5)) r.fail("time.cfl", "expected a number in (0, 1.5]");
  const double nu = sc.fluid.viscosity / sc.fluid.density;
  const double limit = viscous_step_limit(sc.domain.spacing, nu);
  if (auto v = r.get<double>("time", "dt_s")) {
    if (!(*v > 0)) r.fail("time.dt_s", "expected a number > 0");
    if (sc.fluid.diffusion == Diffusion::kExplicit && *v > limit) {
      std::ostringstream s;
      s << "dt = " << *v << " s exceeds the explicit viscous limit 1.65 lambda^2/(12 nu) = " << limit
        << " s; use diffusion = \"crank-nicolson\" or a smaller step";
      r.fail("time.dt_s", s.str());
    }
    sc.dt = *v;
  }
  sc.max_dt = 0.1 * std::pow(sc.domain.length(1), 2) / nu;
  if (auto v = r.get<double>("time", "max_dt_s")) {
    if (!(*v > 0)) r.fail("time.max_dt_s", "expected a number > 0");
    sc.max_dt = *v;
  }
  if (auto v = r.get<double>("time", "end_time_s")) {
    if (!(*v >= 0)) r.fail("time.end_time_s", "expected a number >= 0");
    sc.end_time = *v;
  }
  if (auto v = r.get<std::int64_t>("time", "max_steps")) {
    if (*v < 0) r.fail("time.max_steps", "expected an integer >= 0");
    sc.max_steps = *v;
  }
  const bool bed_scene = root.contains("bed");
  if (!sc.end_time && !sc.max_steps && !bed_scene) r.fail("time.end_time_s", "required (or time.max_steps)");

  if (auto v = r.get<std::string>("solver", "fft_planning")) {
    if (*v == "estimate")
      sc.fluid.fft_planning = FftPlanning::kEstimate;
    else if (*v == "measure")
      sc.fluid.fft_planning = FftPlanning::kMeasure;
    else
      r.fail("solver.fft_planning", "expected \"estimate\" or \"measure\", got \"" + *v + "\"");
  }
  if (auto v = r.get<std::string>("initial", "kind")) {
    if (*v == "rest")
      sc.initial = InitialKind::kRest;
    else if (*v == "poiseuille")
      sc.initial = InitialKind::kPoiseuille;
    else if (*v == "couette")
      sc.initial = InitialKind::kCouette;
    else if (*v == "shear_wave")
      sc.initial = InitialKind::kShearWave;
    else
      r.fail("initial.kind", "expected rest, poiseuille, couette or shear_wave, got \"" + *v + "\"");
  }
  if ((sc.initial == InitialKind::kPoiseuille || sc.initial == InitialKind::kCouette) && !sc.domain.wall(1))
    r.fail("initial.kind", "poiseuille and couette need walls in y");
  if (sc.initial == InitialKind::kShearWave && sc.domain.wall(1))
    r.fail("initial.kind", "shear_wave needs a periodic y");
  if (auto v = r.get<double>("initial", "amplitude_m_s")) sc.amplitude = *v;
  if (auto v = r.get<std::int64_t>("initial", "periods")) {
    if (*v < 1) r.fail("initial.periods", "expected an integer >= 1");
    sc.periods = static_cast<int>(*v);
  }
  auto every = [&](const char* key, int& out) {
    if (auto v = r.get<std::int64_t>("output", key)) {
      if (*v < 0 || *v > 1 << 30) r.fail(std::string("output.") + key, "expected an integer >= 0");
      out = static_cast<int>(*v);
    }
  };
  every("series_every", sc.series_every);
  every("snapshot_every", sc.snapshot_every);
  every("checkpoint_every", sc.checkpoint_every);
  every("progress_every", sc.progress_every);
  if (auto v = r.get<double>("output", "checkpoint_wall_s")) {
    if (!(*v >= 0)) r.fail("output.checkpoint_wall_s", "expected a number >= 0");
    sc.checkpoint_wall_s = *v;
  }
  parse_particles(r, root, sc);
  return sc;
}

std::string to_toml(const Scene& s) {
  std::ostringstream o;
  auto b = [](Boundary x) { return x == Boundary::kWall ? "\"wall\"" : "\"periodic\""; };
  auto v3 = [](const std::array<double, 3>& v) {
    return "[" + fmt(v[0]) + ", " + fmt(v[1]) + ", " + fmt(v[2]) + "]";
  };
  o << "name = \"" << s.name << "\"\n\n[domain]\ncells = [" << s.domain.cells[0] << ", " << s.domain.cells[1]
    << ", " << s.domain.cells[2] << "]\nspacing_m = " << fmt(s.domain.spacing) << "\nboundaries = ["
    << b(s.domain.boundary[0]) << ", " << b(s.domain.boundary[1]) << ", " << b(s.domain.boundary[2]) << "]\n";
  if (s.domain.wall(1))
    o << "\n[walls]\nlower_velocity_m_s = " << v3(s.domain.lower_wall_velocity)
      << "\nupper_velocity_m_s = " << v3(s.domain.upper_wall_velocity) << "\n";
  if (s.has_fluid) {
    o << "\n[fluid]\ndensity_kg_m3 = " << fmt(s.fluid.density)
      << "\nviscosity_pa_s = " << fmt(s.fluid.viscosity) << "\n";
    o << "\n[driving]\n";
    if (s.fluid.flow_rate)
      o << "flow_rate_m2_s = " << fmt(*s.fluid.flow_rate) << "\n";
    else
      o << "body_force_n_m3 = " << fmt(s.fluid.body_force) << "\n";
  }
  o << "\n[time]\ndiffusion = \""
    << (s.fluid.diffusion == Diffusion::kExplicit ? "explicit" : "crank-nicolson")
    << "\"\ncfl = " << fmt(s.cfl) << "\n";
  if (s.dt) o << "dt_s = " << fmt(*s.dt) << "\n";
  o << "max_dt_s = " << fmt(s.max_dt) << "\n";
  if (s.end_time) o << "end_time_s = " << fmt(*s.end_time) << "\n";
  if (s.max_steps) o << "max_steps = " << *s.max_steps << "\n";
  o << "\n[solver]\nfft_planning = \""
    << (s.fluid.fft_planning == FftPlanning::kMeasure ? "measure" : "estimate") << "\"\n";
  const char* kinds[] = {"rest", "poiseuille", "couette", "shear_wave"};
  o << "\n[initial]\nkind = \"" << kinds[static_cast<int>(s.initial)]
    << "\"\namplitude_m_s = " << fmt(s.amplitude) << "\nperiods = " << s.periods << "\n";
  o << "\n[output]\nseries_every = " << s.series_every << "\nsnapshot_every = " << s.snapshot_every
    << "\ncheckpoint_every = " << s.checkpoint_every << "\ncheckpoint_wall_s = " << fmt(s.checkpoint_wall_s)
    << "\nprogress_every = " << s.progress_every << "\n";
  if (s.particles) {
    const auto& p = *s.particles;
    if (p.initial)
      o << "\n[particles]\ninitial = \"" << *p.initial
        << "\"\nrelax_overlaps = " << (p.dem.relax_overlaps ? "true" : "false") << "\n";
    if (p.bed) {
      const BedOptions& bo = *p.bed;
      o << "\n[bed]\nmobile = " << bo.mobile << "\nfixed = " << bo.fixed
        << "\ndiameter_m = " << fmt(bo.diameter) << "\ndensity_kg_m3 = " << fmt(bo.density)
        << "\ndrag_rate_1_s = " << fmt(bo.drag_rate)
        << "\nkinetic_energy_j = " << fmt(bo.kinetic_energy_per_particle)
        << "\nmax_time_s = " << fmt(bo.max_time) << "\nseed = " << bo.seed << "\n";
    }
    const DemOptions& d = p.dem;
    o << "\n[dem]\nnormal = \"" << (d.normal == NormalLaw::kMaterialHertz ? "hertz" : "adaptive")
      << "\"\nrestitution = " << fmt(d.restitution) << "\ncollision_time_s = " << fmt(d.collision_time)
      << "\nmin_impact_speed_m_s = " << fmt(d.min_impact_speed)
      << "\noverlap_fraction = " << fmt(d.overlap_fraction)
      << "\nyoungs_modulus_pa = " << fmt(d.youngs_modulus) << "\npoisson_ratio = " << fmt(d.poisson_ratio)
      << "\ntangential = " << (d.friction ? "true" : "false")
      << "\nfriction = " << fmt(d.friction.value_or(0.15))
      << "\nlubrication_viscosity_pa_s = " << fmt(d.lubrication_viscosity.value_or(0.0))
      << "\nlubrication_range_m = " << fmt(d.lubrication_range)
      << "\nmin_gap_fraction = " << fmt(d.min_gap_fraction) << "\nskin_m = " << fmt(d.skin)
      << "\ngravity_m_s2 = " << v3({d.gravity.x, d.gravity.y, d.gravity.z})
      << "\nfluid_density_kg_m3 = " << fmt(d.fluid_density) << "\nsplit_axis = \""
      << (d.split_axis == 0 ? "x" : "z") << "\"\n";
  }
  return o.str();
}

}  // namespace rheobed::dns
