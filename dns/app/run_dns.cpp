// run-dns: runs a DNS scene (DESIGN.md §3, §5).
//
//   run-dns SCENE.toml --out DIR [--restart DIR/checkpoint.h5]     (also under mpirun -np N)
//   run-dns SCENE.toml --print-scene                              (the resolved scene, every default)
// Outputs in DIR: series.h5, snapshots/ + snapshots.xmf, checkpoint.h5, scene.toml (simulation.hpp).
// SIGTERM/SIGINT: checkpoint at the end of the current step and exit 0. Exit 2 on a bad scene or usage
// (one line on stderr naming the file and key), 1 on an internal failure.
#include <mpi.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "rheobed/dns/dem_run.hpp"
#include "rheobed/dns/scene.hpp"
#include "rheobed/dns/simulation.hpp"

namespace fs = std::filesystem;
using namespace rheobed::dns;

#if defined(__SANITIZE_ADDRESS__)
// OpenMPI's MPI_Init/MPI_Finalize leave allocations (in its own, partly dlopen'ed, libraries) that
// LeakSanitizer reports at exit; rheobed's own leaks are still caught by the suites that do not use MPI.
extern "C" const char* __asan_default_options() {
  return "detect_leaks=0";
}
#endif

namespace {
extern "C" void on_signal(int) {
  request_stop();
}

int finish(int code) {
  MPI_Finalize();
  return code;
}
}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  auto error = [&](const std::string& message) {
    if (rank == 0) std::cerr << "run-dns: " << message << '\n';
  };
  CLI::App app{"Run a DNS scene of the rheobed engine"};
  fs::path scene_path, out, restart;
  bool print_scene = false;
  app.add_option("scene", scene_path, "scene file (TOML)")->required();
  app.add_option("--out", out, "output directory");
  app.add_option("--restart", restart, "continue from this checkpoint");
  app.add_flag("--print-scene", print_scene, "print the resolved scene (every default filled in) and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = rank == 0 ? app.exit(e) : (e.get_exit_code() == 0 ? 0 : 2);
    return finish(code == 0 ? 0 : 2);
  }
  try {
    std::ifstream in(scene_path);
    if (!in) throw SceneError(scene_path.string() + ": cannot be read");
    std::stringstream text;
    text << in.rdbuf();
    const Scene scene = parse_scene(text.str(), scene_path.string());
    if (print_scene) {
      if (rank == 0) std::cout << to_toml(scene);
      return finish(0);
    }
    if (out.empty()) throw SceneError("--out DIR is required to run");
    if (scene.particles) {  // a dry particle scene: the DEM alone, no fluid is built
      std::signal(SIGTERM, on_signal);
      std::signal(SIGINT, on_signal);
      DemRun run(scene, scene_path.parent_path(), out, false, MPI_COMM_WORLD);
      if (!restart.empty()) run.restart(restart);
      const auto outcome = run.run();
      const std::size_t contacts = run.dem()->contacts();
      if (rank == 0)
        std::printf(
            "run-dns: %s at step %lld, t = %.9g s, %zu particles, %zu contacts, %d rank(s); outputs in %s\n",
            outcome == DemRun::Outcome::kStopped ? "stopped by signal (checkpoint written)" : "finished",
            static_cast<long long>(run.step()), run.time(), run.dem()->global_size(), contacts, ranks,
            out.string().c_str());
      return finish(0);
    }
    try {
      decompose(scene.domain, MPI_COMM_WORLD);
    } catch (const std::invalid_argument& e) {
      throw SceneError(scene_path.string() + ": " + e.what());
    }
    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);
    // A restart into another directory takes the run's FFTW wisdom along (the same plans: bit for bit).
    if (!restart.empty() && rank == 0) {
      const fs::path wisdom = restart.parent_path() / "fftw_wisdom";
      fs::create_directories(out);
      if (fs::exists(wisdom) && !fs::exists(out / "fftw_wisdom")) fs::copy_file(wisdom, out / "fftw_wisdom");
    }
    MPI_Barrier(MPI_COMM_WORLD);
    {  // the simulation (and its FFTW MPI plans) must be gone before MPI_Finalize
      Simulation sim(scene, MPI_COMM_WORLD, out);
      if (!restart.empty()) sim.restart(restart);
      const auto outcome = sim.run();
      if (rank == 0)
        std::printf(
            "run-dns: %s at step %lld, t = %.9g s, %d rank(s); outputs in %s\n",
            outcome == Simulation::Outcome::kStopped ? "stopped by signal (checkpoint written)" : "finished",
            static_cast<long long>(sim.step()), sim.time(), ranks, out.string().c_str());
    }
    return finish(0);
  } catch (const SceneError& e) {
    error(e.what());
    return finish(2);
  } catch (const std::invalid_argument& e) {  // e.g. initially overlapping particles, named
    error(scene_path.string() + ": " + e.what());
    return finish(2);
  } catch (const std::exception& e) {
    error(std::string("internal error: ") + e.what());
    MPI_Abort(MPI_COMM_WORLD, 1);
    return 1;
  }
}
