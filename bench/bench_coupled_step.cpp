// bench-coupled-step: the cost of the particles in a coupled scene (issue 13 §6): the scene's step with its
// particles (DEM sub-steps, immersed boundaries, inner-fluid integrals) against the same grid, fluid and
// diffusion without them, at the scene's fixed step time.dt_s (or --dt). Runnable under mpirun.
//
//   bench-coupled-step SCENE.toml --steps N [--dt S] [--set table.key=value ...]
// (--set as run-dns's: e.g. the grid of another resolution, domain.cells and domain.spacing_m.)
// Prints the split, then, as its last line,
//   coupled_step cells=NX*NY*NZ particles=P markers=M ranks=R fluid_s_per_step=A coupled_s_per_step=B
//   ratio=B/A
// (A, B: medians over the timed steps, after one warm-up step, of the slowest rank; M: markers of all
// spheres, before any exclusion; also peak_rss_mb, the largest peak resident set of any rank).
#include <mpi.h>
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "rheobed/base/config.hpp"
#include "rheobed/base/error.hpp"
#include "rheobed/base/program.hpp"
#include "rheobed/dns/ibm.hpp"
#include "rheobed/dns/scene.hpp"
#include "rheobed/dns/simulation.hpp"

using namespace rheobed::dns;
namespace fs = std::filesystem;

namespace {
// Median over the steps of the slowest rank's time per step.
double median_step(Simulation& sim, double dt, int steps) {
  sim.advance(dt);  // warm-up (first-touch of the buffers, the first marker placement)
  std::vector<double> t;
  for (int n = 0; n < steps; ++n) {
    MPI_Barrier(MPI_COMM_WORLD);
    const double t0 = MPI_Wtime();
    sim.advance(dt);
    double s = MPI_Wtime() - t0;
    MPI_Allreduce(MPI_IN_PLACE, &s, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    t.push_back(s);
  }
  std::nth_element(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(t.size() / 2), t.end());
  return t[t.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  std::string scene_path;
  int steps = 10;
  double dt_option = 0;
  std::vector<std::string> sets;
  CLI::App app{"Time a coupled scene's step with and without its particles"};
  app.add_option("scene", scene_path, "a scene with [fluid] and [particles]")->required();
  app.add_option("--steps", steps, "timed steps (after one warm-up step)")->check(CLI::Range(1, 100000));
  app.add_option("--dt", dt_option, "the step [s] (default: the scene's time.dt_s)");
  app.add_option("--set", sets, "override a scene key, table.key=value (repeatable), as run-dns --set");
  const int code = rheobed::base::run_program("bench-coupled-step", app, argc, argv, [&] {
    std::ifstream in(scene_path);
    if (!in) throw rheobed::base::InputError(scene_path, "", "expected a scene file (TOML)");
    std::stringstream text;
    text << in.rdbuf();
    const std::string resolved =
        sets.empty() ? text.str() : rheobed::base::config::apply_overrides(text.str(), sets, scene_path);
    const Scene scene = parse_scene(resolved, scene_path);
    if (!scene.coupled())
      throw rheobed::base::InputError(scene_path, "particles",
                                      "expected a scene with [fluid] and [particles]");
    const double dt = dt_option > 0 ? dt_option : scene.dt.value_or(0.0);
    if (!(dt > 0)) throw rheobed::base::InputError(scene_path, "time.dt_s", "a fixed step (or --dt)");
    const fs::path scratch = fs::temp_directory_path() / "rheobed_bench_coupled_step";  // never written
    Scene fluid_only = scene;
    fluid_only.particles.reset();
    fluid_only.ibm.reset();
    Simulation coupled(scene, MPI_COMM_WORLD, scratch, rheobed::base::silent_reporter(), {},
                       fs::path(scene_path).parent_path());
    Simulation fluid(fluid_only, MPI_COMM_WORLD, scratch);
    const double a = median_step(fluid, dt, steps);
    const double b = median_step(coupled, dt, steps);
    const ParticleSet& p = coupled.dem()->particles();
    std::size_t markers = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      markers +=
          sphere_markers(p.radius[i], scene.domain.spacing, scene.ibm->ibm.retraction).directions.size();
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    double rss = static_cast<double>(usage.ru_maxrss) / 1024.0;
    MPI_Allreduce(MPI_IN_PLACE, &rss, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    const auto& n = coupled.coupling()->substeps();
    if (rank == 0) {
      const Domain& d = scene.domain;
      std::printf("dt %.4g s, DEM sub-steps per step %d (%d/%d/%d), peak_rss_mb=%.1f\n", dt,
                  n[0] + n[1] + n[2], n[0], n[1], n[2], rss);
      std::printf(
          "coupled_step cells=%d*%d*%d particles=%zu markers=%zu ranks=%d fluid_s_per_step=%.4g "
          "coupled_s_per_step=%.4g ratio=%.3f\n",
          d.cells[0], d.cells[1], d.cells[2], p.size(), markers, ranks, a, b, b / a);
    }
    return 0;
  });
  MPI_Finalize();
  return code;
}
