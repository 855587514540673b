// Scenes with particles in a fluid through run-dns's machinery (simulation.hpp, coupling.hpp): the scene
// rules of the one source of truth, outputs, and a checkpoint that restarts bit for bit (fields, particles
// with their contact history, the inner-fluid integrals).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "rheobed/base/h5.hpp"
#include "rheobed/dns/particle_io.hpp"
#include "rheobed/dns/scene.hpp"
#include "rheobed/dns/simulation.hpp"
#include "scratch_dir.hpp"

using namespace rheobed::dns;
namespace fs = std::filesystem;
namespace h5 = rheobed::base::h5;

namespace {

struct Dir : ScratchDir {
  explicit Dir(const std::string& name) : ScratchDir("coupled", name) {}
};

// A Poiseuille flow over three spheres of d_p = 8 lambda: one resting on the bottom wall, one just above it
// (they touch within a few steps), one higher up in the shear.
std::string coupled_scene(int steps, const std::string& extra = "") {
  return R"(
name = "coupled"
[domain]
cells = [16, 24, 16]
spacing_m = 1e-4
boundaries = ["periodic", "wall", "periodic"]
[fluid]
density_kg_m3 = 1000
viscosity_pa_s = 0.03
[driving]
body_force_n_m3 = 2000
[time]
cfl = 0.5
max_steps = )" +
         std::to_string(steps) +
         R"(
[initial]
kind = "poiseuille"
[particles]
initial = "spheres.h5"
[output]
series_every = 1
snapshot_every = 10
progress_every = 0
track = [2, 1]
)" + extra;
}

void write_spheres(const fs::path& file) {
  ParticleSet p;
  const double R = 4e-4;
  p.add(0, {0.8e-3, R * 1.0005, 0.8e-3}, R, 2100);
  p.add(1, {0.85e-3, 3 * R + 0.3e-4, 0.75e-3}, R, 2100);
  p.add(2, {0.4e-3, 1.75e-3, 1.3e-3}, R, 2100);
  SnapshotInfo info;
  write_particle_snapshot(file, p, info);
}

std::string error_of(const std::string& text) {
  try {
    parse_scene(text, "c.toml");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// The coupled scene parses with [ibm]'s defaults, round-trips, and takes the fluid's density and viscosity
// for the DEM; the DEM keys that would duplicate them are refused, and so are [ibm] without particles and
// bed generation in a fluid. Mutation tried: dem_options() without the fluid's viscosity (no lubrication:
// the EXPECT on lubrication_viscosity fails).
TEST(CoupledScene, ParsesWithOneSourceOfTruth) {
  const Scene s = parse_scene(coupled_scene(10), "c.toml");
  ASSERT_TRUE(s.coupled());
  ASSERT_TRUE(s.ibm.has_value());
  EXPECT_EQ(s.ibm->coupling.substeps, 15);
  EXPECT_EQ(s.ibm->ibm.forcing_iterations, 3);
  EXPECT_EQ(to_toml(parse_scene(to_toml(s), "resolved")), to_toml(s));
  const DemOptions o = dem_options(s, 1e-4);
  EXPECT_EQ(o.fluid_density, 1000);
  ASSERT_TRUE(o.lubrication_viscosity.has_value());
  EXPECT_EQ(*o.lubrication_viscosity, 0.03);
  EXPECT_DOUBLE_EQ(o.lubrication_range, 2e-4);
  EXPECT_DOUBLE_EQ(o.collision_time, 10 * 1e-4);
  EXPECT_NE(
      error_of(coupled_scene(10, "[dem]\nfluid_density_kg_m3 = 1000\n")).find("dem.fluid_density_kg_m3"),
      std::string::npos);
  EXPECT_NE(error_of(coupled_scene(10, "[dem]\nlubrication_viscosity_pa_s = 0.03\n"))
                .find("dem.lubrication_viscosity_pa_s"),
            std::string::npos);
  EXPECT_NE(error_of(coupled_scene(10, "[dem]\ncollision_time_s = 2e-3\n")).find("ibm.collision_steps"),
            std::string::npos);
  std::string no_particles = coupled_scene(10, "[ibm]\nsubsteps = 30\n");
  no_particles.replace(no_particles.find("[particles]\ninitial = \"spheres.h5\"\n"), 35, "");
  EXPECT_NE(error_of(no_particles).find("field 'ibm'"), std::string::npos);
  EXPECT_NE(error_of(coupled_scene(10, "[ibm]\nvirtual_mass = 1.5\n")).find("ibm.virtual_mass"),
            std::string::npos);
}

// 40 steps straight, or 20, a checkpoint and 20 more from it: the same bits in every field and particle.
// The spheres touch (contacts counted in the series), so the contact history and the coupling's state in
// the checkpoint matter. Mutations tried: the coupling state not restored (restore() skipped: particle
// velocities differ after the restart); the series' particle columns; the particle snapshot file.
TEST(CoupledRun, OutputsAndRestartBitForBit) {
  Dir dir("restart");
  write_spheres(dir.path / "spheres.h5");
  const Scene full = parse_scene(coupled_scene(40), (dir.path / "full.toml").string());
  const Scene half = parse_scene(coupled_scene(20), (dir.path / "half.toml").string());
  Simulation a(full, MPI_COMM_SELF, dir.path / "a", rheobed::base::silent_reporter(), {}, dir.path);
  a.run();
  Simulation b(half, MPI_COMM_SELF, dir.path / "b", rheobed::base::silent_reporter(), {}, dir.path);
  b.run();
  Simulation c(full, MPI_COMM_SELF, dir.path / "c", rheobed::base::silent_reporter(), {}, dir.path);
  c.restart(dir.path / "b" / "checkpoint.h5");
  EXPECT_EQ(c.step(), 20);
  c.run();
  ASSERT_NE(a.dem(), nullptr);
  const ParticleSet& pa = a.dem()->particles();
  const ParticleSet& pc = c.dem()->particles();
  ASSERT_EQ(pa.size(), 3u);
  int differ = 0;
  for (std::size_t i = 0; i < pa.size(); ++i)
    for (int k = 0; k < 3; ++k)
      differ += !(pa.x[i][k] == pc.x[i][k] && pa.u[i][k] == pc.u[i][k] && pa.omega[i][k] == pc.omega[i][k]);
  EXPECT_EQ(differ, 0) << "particle components differing after the restart";
  EXPECT_EQ(a.time(), c.time());
  const auto ua = a.gather(0), uc = c.gather(0);
  ASSERT_EQ(ua.size(), uc.size());
  std::size_t field_differ = 0;
  for (std::size_t i = 0; i < ua.size(); ++i) field_differ += ua[i] != uc[i];
  EXPECT_EQ(field_differ, 0u);
  // The spheres moved with the flow and touched.
  EXPECT_GT(pa.u[2].x, 1e-4);
  h5::Handle series = h5::open_file_readonly(dir.path / "a" / "series.h5");
  const auto contacts = h5::read_vector(series, "contacts");
  ASSERT_EQ(contacts.size(), 41u);
  double most = 0;
  for (double n : contacts) most = std::max(most, n);
  EXPECT_GE(most, 1.0);
  // At nu dt/lambda^2 ~ 3 the lubrication damper needs more than 15 sub-steps (stage_substeps).
  const auto n =
      stage_substeps(15, h5::read_vector(series, "dt_s").back(), a.dem()->lubrication_step_limit());
  EXPECT_EQ(h5::read_vector(series, "dem_substeps").back(), n[0] + n[1] + n[2]);
  EXPECT_GT(n[0] + n[1] + n[2], 15);
  // /particles in the fluid's snapshot (one file per output time), with the step-averaged forces; ParaView's
  // series of them.
  EXPECT_TRUE(fs::exists(dir.path / "a" / "snapshots" / "snap_00000040.h5"));
  EXPECT_TRUE(fs::exists(dir.path / "a" / "particles.xmf"));
  {  // every per-particle dataset of the snapshot, the force moments included (mutation tried: the moments
     // left out of particles.xmf: this fails)
    std::ifstream in(dir.path / "a" / "particles.xmf");
    std::ostringstream text;
    text << in.rdbuf();
    const std::string xmf = text.str();
    for (const char* name : {"F_hydro", "T_contact", "D_hydro", "Q_hydro_yy", "fixed"})
      EXPECT_NE(xmf.find(std::string("<Attribute Name=\"") + name + "\""), std::string::npos) << name;
  }
  const ParticleSet snap = read_particles(dir.path / "a" / "snapshots" / "snap_00000040.h5");
  ASSERT_EQ(snap.size(), 3u);
  EXPECT_GT(std::abs(snap.f_hydro[2].x), 0.0);  // the shear drags the upper sphere
  // The tracks: every step of both tracked spheres, continued across the restart bit for bit, and their last
  // row is the snapshot's (the same step-averaged forces).
  h5::Handle ta = h5::open_file_readonly(dir.path / "a" / "tracks.h5");
  h5::Handle tc = h5::open_file_readonly(dir.path / "c" / "tracks.h5");
  for (const char* id : {"particle_1", "particle_2"}) {
    h5::Handle ga = h5::open_group(ta, id), gc = h5::open_group(tc, id);
    EXPECT_EQ(h5::read_vector(ga, "time_s").size(), 40u) << id;
    for (const char* d : {"x", "u", "F_hydro", "F_contact"})
      EXPECT_EQ(h5::read_dataset<double>(ga, d), h5::read_dataset<double>(gc, d)) << id << " " << d;
  }
  const auto fh = h5::read_dataset<double>(h5::open_group(ta, "particle_2"), "F_hydro");
  EXPECT_EQ(fh[fh.size() - 3], snap.f_hydro[2].x);
  // A tracked id the scene does not hold is refused, naming the key.
  const Scene bad = parse_scene(
      coupled_scene(4, "").replace(coupled_scene(4, "").find("track = [2, 1]"), 14, "track = [7]"),
      (dir.path / "bad.toml").string());
  try {
    Simulation s(bad, MPI_COMM_SELF, dir.path / "bad", rheobed::base::silent_reporter(), {}, dir.path);
    FAIL() << "an unknown tracked id was accepted";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("output.track"), std::string::npos);
  }
}

// Spheres given in the scene (particles.spheres), and walls in x or z, which the fluid and the immersed
// boundaries see but the DEM does not: a sphere within 2 lambda of one is refused, naming the key, and
// one well inside runs (ten Cate's box, datasets/scenes/tencate_*.toml). Mutation tried: check_side_walls()
// not called at construction (the first case constructs).
TEST(CoupledScene, InlineSpheresAndSideWalls) {
  Dir dir("inline");
  auto scene = [](double x) {
    return "[domain]\ncells = [16, 24, 16]\nspacing_m = 1e-4\nboundaries = [\"wall\", \"wall\", "
           "\"periodic\"]\n"
           "[fluid]\nviscosity_pa_s = 0.03\n[time]\nmax_dt_s = 1e-3\nmax_steps = 3\n[particles]\nspheres = "
           "[[" +
           std::to_string(x) + ", 1.2e-3, 0.8e-3, 4e-4, 2100]]\n[output]\nprogress_every = 0\n";
  };
  const Scene near = parse_scene(scene(4.5e-4), "near.toml");
  ASSERT_EQ(near.particles->spheres.size(), 1u);
  EXPECT_EQ(to_toml(parse_scene(to_toml(near), "resolved")), to_toml(near));
  try {
    Simulation s(near, MPI_COMM_SELF, dir.path / "near");
    FAIL() << "a sphere 0.5 lambda from an x wall was accepted";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("domain.boundaries"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("x wall"), std::string::npos) << e.what();
  }
  Simulation ok(parse_scene(scene(8e-4), "ok.toml"), MPI_COMM_SELF, dir.path / "ok");
  ok.run();
  EXPECT_EQ(ok.step(), 3);
  EXPECT_LT(ok.dem()->particles().u[0].y, 0.0);  // it settles
  // A dry scene keeps periodic x and z (the DEM's walls are in y only).
  std::string dry =
      "[domain]\ncells = [16, 24, 16]\nspacing_m = 1e-4\nboundaries = [\"wall\", \"wall\", \"periodic\"]\n"
      "[time]\ndt_s = 1e-5\nmax_steps = 3\n[particles]\nspheres = [[8e-4, 1.2e-3, 8e-4, 4e-4, 2100]]\n";
  EXPECT_NE(error_of(dry).find("domain.boundaries"), std::string::npos);
  EXPECT_NE(error_of(coupled_scene(3, "").replace(coupled_scene(3, "").find("initial = \"spheres.h5\""), 22,
                                                  "initial = \"s.h5\"\nspheres = [[1, 1, 1, 1, 1]]"))
                .find("particles.spheres"),
            std::string::npos);
}

// [paper_run]: the body force of a row of tab:bed_runs. The expected forces are written out by hand from the
// definitions (scene.hpp), not taken from paper_driving(): y_ref = L_y/3 = 0.8 mm, d_p = 0.8 mm, Re17 is a
// quarter of Re67's forcing. Match "Re": F = 12 eta^2 66.7/(rho y^3)/4; match "Sh": F = 2 11.1 (2100 -
// 1000) 9.81 d_p/y/4. A chain continues with a new row: the restart takes the new row's force.
// Mutations tried: the restart's set_forcing(checkpoint's force) kept for body forces (the restarted run
// keeps Re67's force: the two forcing EXPECTs after the restart fail); Re17's forcing fraction 1/2 instead of
// 1/4 in paper_run_row (every force EXPECT fails). The rows' printed Re and Sh of Re17 and Re33 are not used
// for the force (Re67's times the fraction), so swapping them back changes only the table.
TEST(CoupledScene, PaperRunDrivesTheForceOfItsRow) {
  Dir dir("paper_run");
  write_spheres(dir.path / "spheres.h5");
  auto scene = [&](const std::string& run, const std::string& match, int steps,
                   const std::string& extra = "") {
    std::string s = coupled_scene(steps, extra);
    s.replace(s.find("[driving]\nbody_force_n_m3 = 2000\n"), 33,
              "[paper_run]\nrun = \"" + run + "\"\nmatch = \"" + match + "\"\n");
    s.replace(s.find("kind = \"poiseuille\""), 19, "kind = \"rest\"");
    s.replace(s.find("cfl = 0.5\n"), 10, "cfl = 0.5\nmax_dt_s = 2e-6\n");  // Re67 here: u_ref ~ 2.5 m/s
    return s;
  };
  const double eta = 0.03, rho = 1000, y = 8e-4, d_p = 8e-4;
  const double f_re = 12 * eta * eta * 66.7 / (rho * y * y * y) / 4;
  const double f_sh = 2 * 11.1 * (2100 - 1000) * 9.81 * d_p / y / 4;
  for (const auto& [match, force] : {std::pair<std::string, double>{"Re", f_re}, {"Sh", f_sh}}) {
    const Scene s = parse_scene(scene("Re17", match, 2), (dir.path / "p.toml").string());
    ASSERT_TRUE(s.paper_run.has_value());
    EXPECT_EQ(to_toml(parse_scene(to_toml(s), "resolved")), to_toml(s));
    Simulation sim(s, MPI_COMM_SELF, dir.path / ("p" + match), rheobed::base::silent_reporter(), {},
                   dir.path);
    EXPECT_NEAR(sim.fluid().forcing(), force, 1e-12 * force) << match;
    const PaperDrivingFigures f = paper_driving(s, 2100, d_p, 9.81);
    EXPECT_NEAR(f.reynolds, rho * (force * y * y / (12 * eta)) * y / eta, 1e-9) << match;
    EXPECT_NEAR(f.shields, force * y / 2 / ((2100 - 1000) * 9.81 * d_p), 1e-9) << match;
  }
  // Refused, naming the key: a [driving] beside it, "Sh" without particles, y_ref above L_y, a poiseuille
  // start.
  const std::string with_force = scene("Re17", "Re", 2, "[driving]\nbody_force_n_m3 = 1\n");
  EXPECT_NE(error_of(with_force).find("field 'paper_run'"), std::string::npos) << error_of(with_force);
  std::string flow = scene("Re67", "Sh", 2);
  flow.replace(flow.find("[particles]\ninitial = \"spheres.h5\"\n"), 35, "");
  flow.replace(flow.find("track = [2, 1]\n"), 15, "");
  EXPECT_NE(error_of(flow).find("paper_run.match"), std::string::npos) << error_of(flow);
  std::string high = scene("Re67", "Re", 2);
  high.replace(high.find("match = \"Re\"\n"), 13, "match = \"Re\"\nreference_height_m = 0.01\n");
  EXPECT_NE(error_of(high).find("paper_run.reference_height_m"), std::string::npos) << error_of(high);
  std::string poiseuille = scene("Re67", "Re", 2);
  poiseuille.replace(poiseuille.find("kind = \"rest\""), 13, "kind = \"poiseuille\"");
  EXPECT_NE(error_of(poiseuille).find("initial.kind"), std::string::npos) << error_of(poiseuille);
  // The chain: Re67 for 4 steps, then Re17 from its checkpoint (a new row is a physics change to accept).
  Simulation first(parse_scene(scene("Re67", "Re", 4), (dir.path / "a.toml").string()), MPI_COMM_SELF,
                   dir.path / "a", rheobed::base::silent_reporter(), {}, dir.path);
  first.run();
  EXPECT_NEAR(first.fluid().forcing(), 4 * f_re, 1e-12 * f_re);
  const Scene next = parse_scene(scene("Re17", "Re", 8), (dir.path / "b.toml").string());
  Simulation refused(next, MPI_COMM_SELF, dir.path / "r", rheobed::base::silent_reporter(), {}, dir.path);
  try {
    refused.restart(dir.path / "a" / "checkpoint.h5");
    ADD_FAILURE() << "a restart into another row must be accepted explicitly";
  } catch (const rheobed::base::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("paper_run.run"), std::string::npos) << e.what();
  }
  Simulation second(next, MPI_COMM_SELF, dir.path / "b", rheobed::base::silent_reporter(), {}, dir.path);
  second.accept_scene_changes();
  second.restart(dir.path / "a" / "checkpoint.h5");
  EXPECT_EQ(second.step(), 4);
  EXPECT_NEAR(second.fluid().forcing(), f_re, 1e-12 * f_re);
  second.run();
  h5::Handle series = h5::open_file_readonly(dir.path / "b" / "series.h5");
  const auto forcing = h5::read_vector(series, "body_force_n_m3");
  EXPECT_NEAR(forcing.back(), f_re, 1e-12 * f_re);
}
