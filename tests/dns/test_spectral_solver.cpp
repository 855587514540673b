// The FFT Poisson and Helmholtz solvers: ||lap x - f|| < 1e-12 ||f|| for every combination of periodic and
// wall axes and every variable (pressure and the three velocity components).
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "rheobed/dns/halo.hpp"
#include "rheobed/dns/spectral_solver.hpp"

using namespace rheobed::dns;

namespace {

// (lap x) at the unknowns of `var`, after filling ghosts with homogeneous walls.
double residual(const Domain& d, const Slab& s, Variable var, Field x, const Field& f, double c, bool poisson,
                const SpectralSolver& solver, double& norm_f) {
  fill_ghosts(x, var, d, s);
  const double il2 = 1.0 / (d.spacing * d.spacing);
  double r2 = 0, f2 = 0;
  const auto& first = solver.first();
  const auto& count = solver.count();
  for (int k = first[2]; k < first[2] + count[2]; ++k)
    for (int j = first[1]; j < first[1] + count[1]; ++j)
      for (int i = first[0]; i < first[0] + count[0]; ++i) {
        const double lap = (x(i + 1, j, k) + x(i - 1, j, k) + x(i, j + 1, k) + x(i, j - 1, k) +
                            x(i, j, k + 1) + x(i, j, k - 1) - 6.0 * x(i, j, k)) *
                           il2;
        const double lhs = poisson ? lap : x(i, j, k) - c * lap;
        r2 += std::pow(lhs - f(i, j, k), 2);
        f2 += f(i, j, k) * f(i, j, k);
      }
  norm_f = std::sqrt(f2);
  return std::sqrt(r2);
}

// A random right-hand side at the unknowns of `solver`, with zero mean when the Poisson problem is singular.
Field random_rhs(const Domain& d, const SpectralSolver& solver, bool zero_mean, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> U(-1, 1);
  Field f(d.cells[0], d.cells[1], d.cells[2]);
  const auto& first = solver.first();
  const auto& count = solver.count();
  double mean = 0;
  for (int k = first[2]; k < first[2] + count[2]; ++k)
    for (int j = first[1]; j < first[1] + count[1]; ++j)
      for (int i = first[0]; i < first[0] + count[0]; ++i) mean += (f(i, j, k) = U(rng));
  if (zero_mean) {
    mean /= count[0] * count[1] * count[2];
    for (int k = first[2]; k < first[2] + count[2]; ++k)
      for (int j = first[1]; j < first[1] + count[1]; ++j)
        for (int i = first[0]; i < first[0] + count[0]; ++i) f(i, j, k) -= mean;
  }
  return f;
}

// Poisson and the Helmholtz problems for each c in `cs`: residual < 1e-12 |f|.
void expect_solved(const Domain& d, const Slab& s, Variable var, SpectralSolver& solver, const Field& f,
                   std::initializer_list<double> cs, const std::string& what) {
  double nf = 0;
  Field x = f;
  solver.solve_poisson(f, x);
  const double rp = residual(d, s, var, x, f, 0, true, solver, nf);  // (sets nf)
  EXPECT_LT(rp, 1e-12 * nf) << what << " var " << var << " Poisson";
  for (double c : cs) {
    Field h = f;
    solver.solve_helmholtz(f, h, c);
    const double rh = residual(d, s, var, h, f, c, false, solver, nf);
    EXPECT_LT(rh, 1e-12 * nf) << what << " var " << var << " c " << c;
  }
}

}  // namespace

TEST(SpectralSolver, EveryBoundaryCombinationAndVariable) {
  std::mt19937_64 rng(3);
  for (int combo = 0; combo < 8; ++combo) {
    Domain d;
    d.cells = {6, 5, 4};  // even and odd sizes
    d.spacing = 0.1;
    for (int a = 0; a < 3; ++a) d.boundary[a] = (combo >> a) & 1 ? Boundary::kWall : Boundary::kPeriodic;
    const Slab s = decompose(d, MPI_COMM_SELF);
    for (Variable var : {kPressure, 0, 1, 2}) {
      SpectralSolver solver(d, s, var);
      // Singular Poisson problems (no Dirichlet axis) need a zero-mean right-hand side.
      const bool singular = var == kPressure || !(d.wall(0) || d.wall(1) || d.wall(2));
      expect_solved(d, s, var, solver, random_rhs(d, solver, singular, rng), {0.37},
                    "combo " + std::to_string(combo));
    }
  }
}

// The channel (x, z periodic, walls in y) has its own path (r2c and DFT in x, z, Thomas along y): odd and
// even sizes, the thinnest wall-normal grid (two cells: one interior face for v), a Helmholtz coefficient
// from the Stokes limit (c/l^2 = 1e4) to a tiny one.
TEST(SpectralSolver, ChannelPathOddEvenThinAndStiff) {
  std::mt19937_64 rng(5);
  for (const std::array<int, 3> cells : {std::array<int, 3>{7, 9, 6}, {8, 2, 3}, {5, 12, 1}}) {
    Domain d;
    d.cells = cells;
    d.spacing = 0.1;
    d.boundary = {Boundary::kPeriodic, Boundary::kWall, Boundary::kPeriodic};
    const Slab s = decompose(d, MPI_COMM_SELF);
    for (Variable var : {kPressure, 0, 1, 2}) {
      SpectralSolver solver(d, s, var);
      expect_solved(
          d, s, var, solver, random_rhs(d, solver, var == kPressure, rng), {1e-8, 0.37, 1e2},
          std::to_string(cells[0]) + "x" + std::to_string(cells[1]) + "x" + std::to_string(cells[2]));
    }
  }
}

// Solvers of one grid sharing their work array, as the fluid's four do: created in any order (v, whose
// system is one row shorter, first), every right-hand side written into the inputs before any solve.
// A workspace sized for a smaller grid is refused.
TEST(SpectralSolver, SharedWorkspace) {
  std::mt19937_64 rng(11);
  Domain d;
  d.cells = {6, 7, 4};
  d.spacing = 0.1;
  d.boundary = {Boundary::kPeriodic, Boundary::kWall, Boundary::kPeriodic};
  const Slab s = decompose(d, MPI_COMM_SELF);
  const auto workspace = std::make_shared<FftWorkspace>();
  std::vector<std::unique_ptr<SpectralSolver>> solvers;
  std::vector<Field> rhs;
  const Variable vars[4] = {1, kPressure, 0, 2};
  for (Variable var : vars) {
    solvers.push_back(std::make_unique<SpectralSolver>(d, s, var, FftPlanning::kEstimate, workspace));
    rhs.push_back(random_rhs(d, *solvers.back(), var == kPressure, rng));
  }
  for (std::size_t n = 0; n < 4; ++n) {  // the inputs, all written first (zero-copy use)
    const auto in = solvers[n]->input_layout();
    const auto& first = solvers[n]->first();
    const auto& count = solvers[n]->count();
    for (int k = first[2]; k < first[2] + count[2]; ++k)
      for (int j = first[1]; j < first[1] + count[1]; ++j)
        for (int i = first[0]; i < first[0] + count[0]; ++i)
          in.data[in.offset + i + j * in.stride_y + k * in.stride_z] = rhs[n](i, j, k);
  }
  for (std::size_t n = 0; n < 4; ++n) {
    Field h = rhs[n];
    solvers[n]->solve_helmholtz_input(h, 0.37);
    double nf = 0;
    const double r = residual(d, s, vars[n], h, rhs[n], 0.37, false, *solvers[n], nf);
    EXPECT_LT(r, 1e-12 * nf) << "var " << vars[n];
  }
  Domain bigger = d;
  bigger.cells = {6, 9, 4};
  EXPECT_THROW(
      SpectralSolver(bigger, decompose(bigger, MPI_COMM_SELF), kPressure, FftPlanning::kEstimate, workspace),
      std::logic_error);
}
