// run-dns: runs a DNS scene (DESIGN.md §3, §5).
//
//   run-dns SCENE.toml --out DIR [--restart DIR/checkpoint.h5 [--accept-scene-changes]]   (also mpirun -np N)
//   run-dns SCENE.toml --print-scene        (the resolved scene, every default)
//   run-dns SCENE.toml --set table.key=value ...   (overrides, repeatable; recorded in the resolved scene)
//   run-dns --scene-reference               (every scene key: type, unit, default, bound, meaning; Markdown)
// Outputs in DIR: series.h5, snapshots/ + snapshots.xmf (or particles.xmf), checkpoint.h5, scene.toml
// (simulation.hpp, model.hpp). Everything is validated before anything is written.
// Exit codes (base/program.hpp): 0 finished; 2 bad scene, checkpoint or usage, or an output that cannot be
// written (one line on stderr naming the file and key); 1 internal failure; 128 + N stopped by signal N
// (SIGTERM 143, SIGINT 130) after writing a checkpoint: restart from it to continue.
#include <mpi.h>

#include <unistd.h>
#include <CLI/CLI.hpp>

#include <csignal>
#include <cstdio>
#include <iostream>

#include "rheobed/base/config.hpp"
#include "rheobed/base/error.hpp"
#include "rheobed/base/paths.hpp"
#include "rheobed/base/program.hpp"
#include "rheobed/base/reporter.hpp"
#include "rheobed/base/text_file.hpp"
#include "rheobed/dns/scene.hpp"
#include "rheobed/dns/simulation.hpp"

namespace fs = std::filesystem;
namespace base = rheobed::base;
using namespace rheobed::dns;

#if defined(__has_feature)
#if __has_feature(address_sanitizer)  // clang
#define RHEOBED_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)  // gcc
#define RHEOBED_ASAN 1
#endif
#if defined(RHEOBED_ASAN)
// OpenMPI's MPI_Init/MPI_Finalize leave allocations (in its own, partly dlopen'ed, libraries) that
// LeakSanitizer reports at exit; rheobed's own leaks are still caught by the suites that do not use MPI.
extern "C" const char* __asan_default_options() {
  return "detect_leaks=0";
}
#endif

namespace {
extern "C" void on_signal(int signal) {
  request_stop(signal);
}

std::string read_scene_text(const fs::path& path) {
  return base::read_text_file(path, "a scene file (TOML)");
}

int finish(int code) {
  MPI_Finalize();
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  base::quiet_libraries();
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  CLI::App app{"Run a DNS scene of the rheobed engine"};
  fs::path scene_path, out, restart;
  std::vector<std::string> sets;
  bool print_scene = false, reference = false, accept_changes = false;
  app.add_option("scene", scene_path, "scene file (TOML)");
  app.add_option("--out", out, "output directory");
  app.add_option("--restart", restart, "continue from this checkpoint");
  app.add_option("--set", sets,
                 "override a scene key, table.key=value (repeatable; e.g. --set time.max_steps=10 "
                 "--set fluid.viscosity_pa_s=0.2); the resolved scene records it");
  app.add_flag("--accept-scene-changes", accept_changes,
               "restart even though the scene's physics differ from the checkpoint's (e.g. a new forcing)");
  app.add_flag("--print-scene", print_scene, "print the resolved scene (every default filled in) and exit");
  app.add_flag("--scene-reference", reference,
               "print every scene key with its unit, default and bound, and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (rank != 0) return finish(e.get_exit_code() == 0 ? 0 : 2);
    if (e.get_exit_code() == 0) return finish(app.exit(e));
    base::print_failure("run-dns", std::string(e.what()) + " (see --help)");
    return finish(base::kExitInput);
  }
  base::StderrReporter reporter("run-dns");
  base::SilentReporter silent;
  base::Reporter& report = rank == 0 ? static_cast<base::Reporter&>(reporter) : silent;
  bool running = false;  // from here on a failure may reach one rank only
  try {
    if (reference) {
      if (rank == 0) std::cout << scene_reference();
      return finish(0);
    }
    if (scene_path.empty()) throw base::UsageError("scene", "expected a scene file (see --help)");
    std::string text = read_scene_text(scene_path);
    if (!sets.empty()) text = base::config::apply_overrides(text, sets, scene_path.string());
    const Scene scene = parse_scene(text, scene_path.string());
    if (print_scene) {
      if (rank == 0) std::cout << to_toml(scene);
      return finish(0);
    }
    if (out.empty())
      throw base::UsageError("--out", "expected the output directory: --out DIR is required to run");
    base::check_outputs({{"--out", out, true, false}}, {scene_path, restart});
    if (scene.has_fluid) {  // before any allocation: a grid beyond this machine is a scene error, not a crash
      const double cells =
          static_cast<double>(scene.domain.cells[0]) * scene.domain.cells[1] * scene.domain.cells[2];
      const double need =
          cells * fluid_bytes_per_cell(scene.fluid.diffusion) / ranks + cells * kOutputBytesPerCell;
      const double have =
          static_cast<double>(::sysconf(_SC_PHYS_PAGES)) * static_cast<double>(::sysconf(_SC_PAGESIZE));
      if (have > 0 && need > have) {
        char what[320];
        std::snprintf(
            what, sizeof what,
            "the grid of %.3g cells needs about %.3g GB on rank 0 of %d, more than this machine's %.3g GB: "
            "reduce it, or run on more ranks (or nodes)",
            cells, need / 1e9, ranks, have / 1e9);
        throw base::InputError(scene_path.string(), "domain.cells", what);
      }
    }
    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);
    int code = 0;
    {  // every scene kind (a flow, a dry DEM, both coupled: model.hpp); the simulation (and its FFTW MPI
       // plans) must be gone before MPI_Finalize
      // A restart into another directory starts from the first run's FFTW wisdom (the same plans: bit for
      // bit).
      const fs::path wisdom = restart.empty() ? fs::path() : restart.parent_path() / "fftw_wisdom";
      Simulation sim(scene, MPI_COMM_WORLD, out, report, wisdom, scene_path.parent_path());
      if (accept_changes) sim.accept_scene_changes();
      if (!restart.empty()) sim.restart(restart);
      running = true;
      const auto outcome = sim.run();
      const std::size_t contacts = sim.dem() ? sim.dem()->contacts() : 0;
      char particles[96] = "";
      if (sim.dem())
        std::snprintf(particles, sizeof particles, ", %zu particles, %zu contacts", sim.dem()->global_size(),
                      contacts);
      if (rank == 0)
        std::printf(
            "run-dns: %s at step %lld, t = %.9g s%s, %d rank(s); outputs in %s\n",
            outcome == Simulation::Outcome::kStopped ? "stopped by signal (checkpoint written)" : "finished",
            static_cast<long long>(sim.step()), sim.time(), particles, ranks, out.string().c_str());
      if (outcome == Simulation::Outcome::kStopped) code = base::kExitSignalBase + stop_signal();
    }
    return finish(code);
  } catch (...) {
    const base::Failure f = base::describe_failure(std::current_exception());
    if (rank == 0) base::print_failure("run-dns", f.message);
    if (f.code == base::kExitInternal || (running && ranks > 1)) {
      std::fflush(stderr);
      MPI_Abort(MPI_COMM_WORLD, f.code);  // another rank may be waiting in a collective
      return f.code;
    }
    return finish(f.code);
  }
}
