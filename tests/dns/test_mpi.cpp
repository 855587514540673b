// Run under mpirun -np 2 (label mpi): the same run on 1 rank (rank 0 alone, MPI_COMM_SELF) and on 2 ranks
// (MPI_COMM_WORLD) agrees to 1e-12.
#include <gtest/gtest.h>

#include <cmath>

#include "rheobed/dns/fluid.hpp"
#include "rheobed/dns/halo.hpp"

using namespace rheobed::dns;

namespace {
void initialise(Fluid& f) {
  const Slab& s = f.slab();
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < s.nz; ++k)
      for (int j = f.first(c, 1); j < f.u[c].ny(); ++j)
        for (int i = 0; i < f.u[c].nx(); ++i)
          f.u[c](i, j, k) = 0.1 * std::sin(0.7 + 1.3 * i + 0.9 * j + 2.1 * (k + s.z_begin) + c);
  f.fill_all_ghosts();
}

std::vector<double> gather_u(const Fluid& f, MPI_Comm comm) {
  const Slab& s = f.slab();
  std::vector<double> local;
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < s.nz; ++k)
      for (int j = 0; j < f.u[c].ny(); ++j)
        for (int i = 0; i < f.u[c].nx(); ++i) local.push_back(f.u[c](i, j, k));
  std::vector<double> all(local.size() * s.ranks);
  MPI_Gather(local.data(), static_cast<int>(local.size()), MPI_DOUBLE, all.data(),
             static_cast<int>(local.size()), MPI_DOUBLE, 0, comm);
  return all;  // [rank][component][k][j][i]
}
}  // namespace

TEST(Mpi, OneAndTwoRanksAgree) {
  int ranks = 0, rank = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  ASSERT_EQ(ranks, 2) << "run with mpirun -np 2";
  Domain d;
  d.cells = {8, 10, 8};
  d.spacing = 0.1;
  d.boundary = {Boundary::kPeriodic, Boundary::kWall, Boundary::kPeriodic};
  d.upper_wall_velocity = {0.3, 0, 0.1};
  for (Diffusion diffusion : {Diffusion::kCrankNicolson, Diffusion::kExplicit}) {
    FluidOptions o;
    o.density = 1;
    o.viscosity = 0.01;
    o.body_force = 0.2;
    o.diffusion = diffusion;
    Fluid parallel(d, decompose(d, MPI_COMM_WORLD), o);
    initialise(parallel);
    for (int n = 0; n < 10; ++n) parallel.step(0.01);
    const auto p = gather_u(parallel, MPI_COMM_WORLD);
    if (rank == 0) {
      Fluid serial(d, decompose(d, MPI_COMM_SELF), o);
      initialise(serial);
      for (int n = 0; n < 10; ++n) serial.step(0.01);
      // Reorder the parallel gather ([rank][c][k][j][i]) to the serial layout ([c][k][j][i]).
      const int nx = 8, ny = 10, nzl = 4;
      double worst = 0;
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 3; ++c)
          for (int k = 0; k < nzl; ++k)
            for (int j = 0; j < ny; ++j)
              for (int i = 0; i < nx; ++i) {
                const double pv = p[static_cast<std::size_t>((((r * 3 + c) * nzl + k) * ny + j) * nx + i)];
                worst = std::max(worst, std::abs(pv - serial.u[c](i, j, k + r * nzl)));
              }
      EXPECT_LT(worst, 1e-12) << (diffusion == Diffusion::kExplicit ? "explicit" : "crank-nicolson");
      std::printf("1 vs 2 ranks, max |difference| = %.2e\n", worst);
    }
  }
}

// The channel solver on every rank count it runs with (2, and 3 in dns_mpi_dem_three_ranks): nx = 2 has
// nx/2 + 1 = 2 wavenumbers, so on 3 ranks one rank holds none after the transpose. Residual of Poisson and
// Helmholtz < 1e-12 |f| over all ranks, for every variable.
TEST(MpiSolver, ChannelResidualOnEveryRankCount) {
  int ranks = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  for (int nx : {2, 6}) {
    Domain d;
    d.cells = {nx, 5, 2 * ranks};
    d.spacing = 0.1;
    d.boundary = {Boundary::kPeriodic, Boundary::kWall, Boundary::kPeriodic};
    const Slab s = decompose(d, MPI_COMM_WORLD);
    for (Variable var : {kPressure, 0, 1, 2}) {
      SpectralSolver solver(d, s, var);
      const auto& first = solver.first();
      const auto& count = solver.count();
      Field f(d.cells[0], d.cells[1], s.nz), x = f, h = f;
      // A smooth global right-hand side (its mean removed for the pressure: the compatibility condition).
      for (int k = 0; k < count[2]; ++k)
        for (int j = first[1]; j < first[1] + count[1]; ++j)
          for (int i = 0; i < count[0]; ++i)
            f(i, j, k) =
                std::sin(1.0 + 2.0 * i + 0.3 * (k + s.z_begin)) * (j - first[1] - 0.5 * (count[1] - 1)) +
                std::cos(0.4 * j + 1.7 * i * (k + s.z_begin));
      double sum[2] = {0, 0};
      for (int k = 0; k < count[2]; ++k)
        for (int j = first[1]; j < first[1] + count[1]; ++j)
          for (int i = 0; i < count[0]; ++i) sum[0] += f(i, j, k), sum[1] += 1;
      MPI_Allreduce(MPI_IN_PLACE, sum, 2, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
      if (var == kPressure)
        for (int k = 0; k < count[2]; ++k)
          for (int j = first[1]; j < first[1] + count[1]; ++j)
            for (int i = 0; i < count[0]; ++i) f(i, j, k) -= sum[0] / sum[1];
      solver.solve_poisson(f, x);
      solver.solve_helmholtz(f, h, 0.37);
      fill_ghosts(x, var, d, s);
      fill_ghosts(h, var, d, s);
      const double il2 = 1.0 / (d.spacing * d.spacing);
      double r[3] = {0, 0, 0};  // Poisson, Helmholtz residual^2, |f|^2
      for (int k = 0; k < count[2]; ++k)
        for (int j = first[1]; j < first[1] + count[1]; ++j)
          for (int i = 0; i < count[0]; ++i) {
            auto lap = [&](const Field& v) {
              return (v(i + 1, j, k) + v(i - 1, j, k) + v(i, j + 1, k) + v(i, j - 1, k) + v(i, j, k + 1) +
                      v(i, j, k - 1) - 6.0 * v(i, j, k)) *
                     il2;
            };
            r[0] += std::pow(lap(x) - f(i, j, k), 2);
            r[1] += std::pow(h(i, j, k) - 0.37 * lap(h) - f(i, j, k), 2);
            r[2] += f(i, j, k) * f(i, j, k);
          }
      MPI_Allreduce(MPI_IN_PLACE, r, 3, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
      EXPECT_LT(std::sqrt(r[0]), 1e-12 * std::sqrt(r[2])) << "nx " << nx << " var " << var;
      EXPECT_LT(std::sqrt(r[1]), 1e-12 * std::sqrt(r[2])) << "nx " << nx << " var " << var;
    }
  }
}
