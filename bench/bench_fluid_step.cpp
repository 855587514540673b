// bench-fluid-step: time per RK3 step of the DNS fluid core on a channel (periodic x, z; walls in y),
// runnable under mpirun (DESIGN.md §8; issue "DNS fluid core").
//
//   bench-fluid-step --cells NX NY NZ --steps N [--diffusion explicit|cn]
// Prints the split between Poisson, Helmholtz and the rest, then, as its last line,
//   fluid_step cells=NX*NY*NZ ranks=R diffusion=D s_per_step=S mcell_steps_per_s=M peak_rss_mb=P
// (S: median over the timed steps of the slowest rank; P: the largest peak resident set of any rank).
#include <mpi.h>
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "rheobed/dns/fluid.hpp"

using namespace rheobed::dns;

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  int code = 0;
  {
    CLI::App app{"Time the DNS fluid step"};
    std::vector<int> cells = {128, 192, 64};
    int steps = 10;
    std::string diffusion = "explicit";
    app.add_option("--cells", cells, "NX NY NZ")->expected(3);
    app.add_option("--steps", steps, "timed steps (after one warm-up step)");
    app.add_option("--diffusion", diffusion, "explicit or cn")->check(CLI::IsMember({"explicit", "cn"}));
    std::string planning = "measure";
    app.add_option("--fft-planning", planning,
                   "FFTW planning: estimate or measure (as the scene key solver.fft_planning)")
        ->check(CLI::IsMember({"estimate", "measure"}));
    try {
      app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
      code = rank == 0 ? app.exit(e) : 2;
      MPI_Finalize();
      return code == 0 ? 0 : 2;
    }
    Domain d;
    d.cells = {cells[0], cells[1], cells[2]};
    d.spacing = 1.0 / cells[1];
    d.boundary = {Boundary::kPeriodic, Boundary::kWall, Boundary::kPeriodic};
    FluidOptions o;
    o.density = 1.0;
    o.viscosity = 1.0 / 1000.0;  // a laminar channel at Re ~ 1000 on the centreline speed
    o.body_force = 8.0 / 1000.0;
    o.diffusion = diffusion == "cn" ? Diffusion::kCrankNicolson : Diffusion::kExplicit;
    o.fft_planning = planning == "measure" ? FftPlanning::kMeasure : FftPlanning::kEstimate;
    Fluid f(d, decompose(d, MPI_COMM_WORLD), o);
    const Slab& s = f.slab();
    for (int c = 0; c < 3; ++c)  // Poiseuille plus a 3-D perturbation, so that every term works
      for (int k = 0; k < s.nz; ++k)
        for (int j = f.first(c, 1); j < d.cells[1]; ++j)
          for (int i = 0; i < d.cells[0]; ++i) {
            const double y = (j + 0.5) * d.spacing;
            f.u[c](i, j, k) = (c == 0 ? 4.0 * y * (1 - y) : 0.0) +
                              0.01 * std::sin(0.3 * i + 0.7 * j + 1.1 * (k + s.z_begin) + c);
          }
    f.fill_all_ghosts();
    const double dt = 0.5 * d.spacing / 1.0;  // CFL 0.5 on the unit centreline speed
    f.step(dt);                               // warm-up
    const FluidTimers before = f.timers();
    std::vector<double> times;
    for (int n = 0; n < steps; ++n) {
      MPI_Barrier(MPI_COMM_WORLD);
      const double t0 = MPI_Wtime();
      f.step(dt);
      double t = MPI_Wtime() - t0;
      MPI_Allreduce(MPI_IN_PLACE, &t, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
      times.push_back(t);
    }
    std::sort(times.begin(), times.end());
    const double per_step = times[times.size() / 2];
    FluidTimers t = f.timers();
    double split[3] = {(t.poisson - before.poisson) / steps, (t.helmholtz - before.helmholtz) / steps,
                       (t.total - before.total) / steps};
    MPI_Allreduce(MPI_IN_PLACE, split, 3, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    struct rusage ru {};
    getrusage(RUSAGE_SELF, &ru);
    double rss_mb = static_cast<double>(ru.ru_maxrss) / 1024.0, rss_sum = rss_mb;
    MPI_Allreduce(MPI_IN_PLACE, &rss_mb, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    MPI_Allreduce(MPI_IN_PLACE, &rss_sum, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    const double cells_total = static_cast<double>(d.total_cells());
    if (rank == 0) {
      std::printf(
          "per step (slowest rank, mean): Poisson %.4f s (3 solves), Helmholtz %.4f s (%d solves), rest %.4f "
          "s\n",
          split[0], split[1], o.diffusion == Diffusion::kCrankNicolson ? 9 : 0,
          split[2] - split[0] - split[1]);
      std::printf("median %.4f s per step over %d steps; memory %.0f bytes per cell (all ranks' peak RSS)\n",
                  per_step, steps, rss_sum * 1024 * 1024 / cells_total);
      std::printf(
          "fluid_step cells=%d*%d*%d ranks=%d diffusion=%s s_per_step=%.4f mcell_steps_per_s=%.2f "
          "peak_rss_mb=%.1f\n",
          cells[0], cells[1], cells[2], ranks, diffusion.c_str(), per_step, cells_total / per_step / 1e6,
          rss_mb);
    }
  }
  MPI_Finalize();
  return code;
}
