// One model and one run driver for every scene kind (model.hpp, simulation.hpp; issue 13 §1): a flow, dry
// particles and particles in a flow each build only their physics, and every run writes the same
// checkpoint format with exactly the parts its scene has.
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>
#include <string>

#include "rheobed/base/h5.hpp"
#include "rheobed/dns/scene.hpp"
#include "rheobed/dns/simulation.hpp"
#include "scratch_dir.hpp"

using namespace rheobed::dns;
namespace fs = std::filesystem;
namespace h5 = rheobed::base::h5;

namespace {

struct Dir : ScratchDir {
  explicit Dir(const std::string& name) : ScratchDir("model", name) {}
};

const std::string kOutput = R"(
[output]
series_every = 1
snapshot_every = 2
progress_every = 0
)";

// A Couette-Poiseuille flow.
const std::string kFlow = R"(
[domain]
cells = [8, 12, 4]
spacing_m = 0.1
boundaries = ["periodic", "wall", "periodic"]
[walls]
upper_velocity_m_s = [0.2, 0.0, 0.0]
[fluid]
density_kg_m3 = 1.0
viscosity_pa_s = 0.01
[driving]
body_force_n_m3 = 0.1
[time]
max_steps = 4
[initial]
kind = "couette"
)" + kOutput;

// Two spheres falling onto the bottom wall, dry.
const std::string kDry = R"(
[domain]
cells = [8, 30, 4]
spacing_m = 1e-3
boundaries = ["periodic", "wall", "periodic"]
[time]
dt_s = 2e-5
max_steps = 4
[particles]
spheres = [[4e-3, 0.8e-3, 2e-3, 0.5e-3, 2500], [4e-3, 3e-3, 2e-3, 0.5e-3, 2500]]
[dem]
collision_time_s = 4e-4
)" + kOutput;

// One sphere of d_p = 8 lambda in a channel flow.
const std::string kCoupled = R"(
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
max_steps = 4
[particles]
spheres = [[8e-4, 1.2e-3, 8e-4, 4e-4, 1200]]
)" + kOutput;

struct Parts {
  bool fields, particles, coupling;
};

// The checkpoint's common part, and which optional parts it holds.
Parts checkpoint_parts(const fs::path& file, std::int64_t steps) {
  h5::Handle f = h5::open_file_readonly(file);
  for (const char* a : {"schema_version", "time_s", "step", "cells", "scene", "provenance", "body_force_x"})
    EXPECT_TRUE(h5::has_attribute(f, a)) << file << " lacks the attribute " << a;
  EXPECT_EQ(h5::read_int_attribute(f, "step"), steps);
  EXPECT_TRUE(h5::exists(f, "series"));
  std::vector<hsize_t> dims;
  h5::read_dataset<double>(f, "snapshots", &dims);
  EXPECT_EQ(dims, (std::vector<hsize_t>{2, 3}));  // snapshots at steps 2 and 4: (step, t, particles)
  return {h5::exists(f, "u") && h5::exists(f, "p"), h5::exists(f, "particles") && h5::exists(f, "dem"),
          h5::exists(f, "coupling")};
}

}  // namespace

TEST(Model, EachSceneKindBuildsOnlyItsPhysicsAndWritesOneCheckpointFormat) {
  Dir dir("kinds");
  struct Kind {
    const char* name;
    const std::string& text;
    bool fluid, particles;
  };
  for (const Kind& k : {Kind{"flow", kFlow, true, false}, Kind{"dry", kDry, false, true},
                        Kind{"coupled", kCoupled, true, true}}) {
    SCOPED_TRACE(k.name);
    const Scene scene = parse_scene(k.text, std::string(k.name) + ".toml");
    Simulation sim(scene, MPI_COMM_SELF, dir.path / k.name);
    // Absent physics is absent: no grid for dry particles, no DEM for a flow, a coupling only with both.
    EXPECT_EQ(sim.model().fluid() != nullptr, k.fluid);
    EXPECT_EQ(sim.model().dem() != nullptr, k.particles);
    EXPECT_EQ(sim.model().coupling() != nullptr, k.fluid && k.particles);
    EXPECT_EQ(sim.run(), Simulation::Outcome::kFinished);
    EXPECT_EQ(sim.step(), 4);
    // Mutation tried: /coupling written whenever there are particles: the dry checkpoint holds it, and this
    // fails.
    const Parts parts = checkpoint_parts(dir.path / k.name / "checkpoint.h5", 4);
    EXPECT_EQ(parts.fields, k.fluid);
    EXPECT_EQ(parts.particles, k.particles);
    EXPECT_EQ(parts.coupling, k.fluid && k.particles);
    EXPECT_EQ(fs::exists(dir.path / k.name / "snapshots.xmf"), k.fluid);
    EXPECT_EQ(fs::exists(dir.path / k.name / "particles.xmf"), k.particles);
    // Every kind restarts from its checkpoint through the same reader.
    Scene longer = scene;
    longer.max_steps = 6;
    Simulation next(longer, MPI_COMM_SELF, dir.path / (std::string(k.name) + "_next"));
    next.restart(dir.path / k.name / "checkpoint.h5");
    EXPECT_EQ(next.step(), 4);
    next.run();
    EXPECT_EQ(next.step(), 6);
  }
}

TEST(Model, AFlowAdvancesOneStepAtATimeAndADryRunInChunks) {
  const Scene flow = parse_scene(kFlow, "flow.toml");
  Model f(flow, MPI_COMM_SELF);
  EXPECT_THROW(f.advance(0.01, 2), std::logic_error);
  f.advance(0.01);
  f.advance(0.02);
  EXPECT_EQ(f.step(), 2);
  EXPECT_DOUBLE_EQ(f.time(), 0.03);
  // A dry run's clock is step x dt, however the steps were grouped (six additions of 2e-5 give
  // 0.00012 and 6 x 2e-5 = 0.00012000000000000002: mutation tried, the time accumulated: this fails).
  const Scene dry = parse_scene(kDry, "dry.toml");
  Model a(dry, MPI_COMM_SELF), b(dry, MPI_COMM_SELF);
  a.advance(2e-5, 6);
  for (int i = 0; i < 6; ++i) b.advance(2e-5);
  EXPECT_EQ(a.time(), 6 * 2e-5);
  EXPECT_EQ(b.time(), 6 * 2e-5);
  EXPECT_EQ(a.dem()->particles().x[1].y, b.dem()->particles().x[1].y);  // Dem::advance: bit for bit
}

// A dry run's clock across restarts: the same step continues t = n dt bit for bit (the origin is in the
// checkpoint); a new step starts from the checkpoint's time (before the origin was stored, t = n dt_new
// jumped back: 6 x 2e-5 then 10 x 1e-5 = 1e-4 < 1.2e-4; mutation tried, the stored origin ignored on a
// dt change: this fails). A flow's files carry no gravity it does not have.
TEST(Model, ADryClockSurvivesRestartsAndAStepChange) {
  Dir dir("clock");
  const Scene dry = parse_scene(kDry, "dry.toml");
  Scene first = dry, same = dry, finer = dry;
  first.max_steps = 6;
  same.max_steps = 13;
  finer.max_steps = 10;
  finer.dt = 1e-5;
  Simulation a(first, MPI_COMM_SELF, dir.path / "a");
  a.run();
  Simulation b(same, MPI_COMM_SELF, dir.path / "b");
  b.restart(dir.path / "a" / "checkpoint.h5");
  b.run();
  EXPECT_EQ(b.time(), 13 * 2e-5);  // what one run of 13 steps reads
  Simulation c(finer, MPI_COMM_SELF, dir.path / "c");
  c.restart(dir.path / "a" / "checkpoint.h5");
  c.run();
  EXPECT_DOUBLE_EQ(c.time(), 6 * 2e-5 + 4 * 1e-5);
  Simulation flow(parse_scene(kFlow, "flow.toml"), MPI_COMM_SELF, dir.path / "flow");
  flow.run();
  h5::Handle f = h5::open_file_readonly(dir.path / "flow" / "checkpoint.h5");
  EXPECT_EQ(h5::read_double_attributes(f, "gravity_m_s2"), (std::vector<double>{0, 0, 0}));
}
