// Google Benchmark micro-benchmarks of the immersed-boundary kernels (issue 13 §6): interpolation, spreading
// and one direct forcing of one velocity component, per marker, for spheres of d_p/lambda = 8, 16 and 25.6
// (the paper's) in a periodic box, and at a bed's scale (BM_*Bed: 90 k markers, beyond the caches). Memory:
// the IBM holds ~380 bytes per marker (3 stencils of 112 bytes, position, volume, body, owner lists), i.e.
// ~0.8 MB for a d_p/lambda = 25.6 sphere's 2060 markers (~710 bytes before the stencils were compact).
// Compact stencils (2026-12-24, medians of three alternating runs): BM_InterpolateBed 10.6 -> 19.1 M
// markers/s, BM_SpreadBed 7.9 -> 20.2 M/s; one sphere's (in cache) unchanged.
//   bench-ibm-kernels [--benchmark_filter=...]
// Measured (2026-12-18, 1 core, median of Google Benchmark's repetitions): interpolation 141 M markers/s,
// spreading 65 M/s, one forcing 39 M/s, independent of the sphere's size; before the stencils were resolved
// once in place() (boundary rules per point and call) they were 7.4, 7.3 and 3.6 M/s.
// Placement (2026-12-23, same way): 5.9 M markers/s with two delta triples per axis serving the three
// components, 4.3 M/s with a triple per component and axis. Inner-fluid integrals: 39 us per sphere of
// d_p/lambda = 8 (25 k spheres/s), 200 us at 16, 670 us at 25.6.
// 2026-12-24 (medians of three alternating runs on a loaded machine, against the day's starting binary):
// placement 4.8 -> 9.4 M markers/s (one root per weight triple, the wrap without divisions, no zeroing);
// inner-fluid integrals 56 -> 31 us per sphere at d_p/lambda = 8, 250 -> 150 at 16, 720 -> 500 at 25.6
// (the lattice vectorised).
#include <benchmark/benchmark.h>
#include <mpi.h>

#include <cmath>
#include <memory>
#include <vector>

#include "rheobed/dns/fluid.hpp"
#include "rheobed/dns/ibm.hpp"
#include "rheobed/dns/inner_fluid.hpp"

using namespace rheobed::dns;

namespace {
// A periodic box of nx x ny x nz unit cells, a field of varied values and the given spheres placed.
struct Setup {
  Domain domain;
  Slab slab;
  Field field;
  std::unique_ptr<ImmersedBoundary> ibm;
  Setup(int nx, int ny, int nz, const std::vector<ImmersedBody>& bodies) {
    domain.cells = {nx, ny, nz};
    domain.spacing = 1.0;
    domain.boundary = {Boundary::kPeriodic, Boundary::kPeriodic, Boundary::kPeriodic};
    slab.nz = nz;
    field = Field(nx, ny, nz);
    for (std::size_t i = 0; i < field.storage().size(); ++i)
      field.storage()[i] = 1e-3 * static_cast<double>(i % 97);
    ibm = std::make_unique<ImmersedBoundary>(domain, slab, IbmOptions{});
    ibm->place(bodies);
  }
};

// One sphere of d_p/lambda = cells_per_diameter in a box 8 cells wider than it.
Setup sphere_setup(double cells_per_diameter) {
  const int n = static_cast<int>(cells_per_diameter * 2 + 8);
  return Setup(n, n, n, {{{0.5 * n + 0.3, 0.5 * n + 0.1, 0.5 * n - 0.2}, {}, {}, 0.5 * cells_per_diameter}});
}

void BM_Interpolate(benchmark::State& state) {
  Setup s = sphere_setup(static_cast<double>(state.range(0)) / 10.0);
  std::vector<double> out;
  for (auto _ : state) {
    s.ibm->interpolate(s.field, 0, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.ibm->markers()));
  state.counters["markers"] = static_cast<double>(s.ibm->markers());
}

void BM_Spread(benchmark::State& state) {
  Setup s = sphere_setup(static_cast<double>(state.range(0)) / 10.0);
  std::vector<double> values(s.ibm->markers(), 1e-3);
  for (auto _ : state) {
    s.ibm->spread(values, 0, 1e-6, s.field);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.ibm->markers()));
}

void BM_Force(benchmark::State& state) {
  Setup s = sphere_setup(static_cast<double>(state.range(0)) / 10.0);
  for (auto _ : state) {
    s.ibm->force(s.field, 1, 1e-3, s.field);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.ibm->markers()));
}
// The inner-fluid integrals (inner_fluid.hpp): the three components' cell volume fractions and sums, per
// sphere, over 64 spheres at scattered sub-cell offsets (one sphere repeated would let the branch
// predictor learn its cells: it ran 19 % faster here than in a bed).
void BM_InnerIntegrals(benchmark::State& state) {
  const double dp = static_cast<double>(state.range(0)) / 10.0;
  Setup s = sphere_setup(dp);
  Fluid fluid(s.domain, s.slab, FluidOptions{});
  for (int c = 0; c < 3; ++c) fluid.u[c] = s.field;
  std::vector<ImmersedBody> bodies;
  const double centre = 0.5 * s.domain.cells[0];
  for (int b = 0; b < 64; ++b)  // offsets from a low-discrepancy sequence in [0, 1)^3
    bodies.push_back({{centre + std::fmod(0.618034 * b, 1.0), centre + std::fmod(0.754878 * b, 1.0),
                       centre + std::fmod(0.569840 * b, 1.0)},
                      {},
                      {},
                      0.5 * dp});
  std::vector<Vec3> linear, angular;
  for (auto _ : state) {
    inner_fluid_integrals(fluid, bodies, linear, angular);
    benchmark::DoNotOptimize(linear.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(bodies.size()));
}

// Interpolation and spreading at a bed's scale: the reduced bed's grid (80 x 128 x 40, periodic here) and
// 445 spheres of d_p/lambda = 8 at scattered places (~90 k markers: the scene of bench-coupled-step), so
// that the stencils (~30 MB) and the field do not sit in cache as one sphere's do. Interpolation and
// spreading stream the stencils 27 times a coupled step; this is what their size costs.
Setup bed_setup() {
  std::vector<ImmersedBody> bodies;
  for (int b = 0; b < 445; ++b)  // a low-discrepancy sequence over the box
    bodies.push_back({{80 * std::fmod(0.618034 * b, 1.0), 128 * std::fmod(0.754878 * b, 1.0),
                       40 * std::fmod(0.569840 * b, 1.0)},
                      {},
                      {},
                      4.0});
  return Setup(80, 128, 40, bodies);
}

void BM_InterpolateBed(benchmark::State& state) {
  Setup s = bed_setup();
  std::vector<double> out;
  for (auto _ : state)
    for (int c = 0; c < 3; ++c) {
      s.ibm->interpolate(s.field, c, out);
      benchmark::DoNotOptimize(out.data());
    }
  state.SetItemsProcessed(3 * state.iterations() * static_cast<std::int64_t>(s.ibm->markers()));
  state.counters["markers"] = static_cast<double>(s.ibm->markers());
}

void BM_SpreadBed(benchmark::State& state) {
  Setup s = bed_setup();
  std::vector<double> values(s.ibm->markers(), 1e-3);
  for (auto _ : state)
    for (int c = 0; c < 3; ++c) {
      s.ibm->spread(values, c, 1e-6, s.field);
      benchmark::ClobberMemory();
    }
  state.SetItemsProcessed(3 * state.iterations() * static_cast<std::int64_t>(s.ibm->markers()));
}

// Placing one sphere's markers with their three stencils.
void BM_Place(benchmark::State& state) {
  Setup s = sphere_setup(static_cast<double>(state.range(0)) / 10.0);
  const std::vector<ImmersedBody> bodies = s.ibm->bodies();
  for (auto _ : state) {
    s.ibm->place(bodies);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.ibm->markers()));
}
}  // namespace

// Argument: d_p/lambda x 10.
BENCHMARK(BM_Interpolate)->Arg(80)->Arg(160)->Arg(256);
BENCHMARK(BM_Spread)->Arg(80)->Arg(160)->Arg(256);
BENCHMARK(BM_Force)->Arg(80)->Arg(160)->Arg(256);
BENCHMARK(BM_InterpolateBed);
BENCHMARK(BM_SpreadBed);
BENCHMARK(BM_InnerIntegrals)->Arg(80)->Arg(160)->Arg(256);
BENCHMARK(BM_Place)->Arg(80)->Arg(160)->Arg(256);

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  MPI_Finalize();
  return 0;
}
